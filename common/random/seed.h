// Seed derivation: every random stream comes from the project seed and an identity, never from
// time or threads (docs/distributed.md, "Determinism").
#pragma once

#include <cstdint>
#include <initializer_list>

namespace ero {

// SplitMix64's finaliser: a bijective mix of 64 bits.
constexpr std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// A seed for the stream identified by `ids` under `seed`, e.g. DeriveSeed(project_seed,
// {generation, individual, purpose}). Different identities give unrelated seeds.
constexpr std::uint64_t DeriveSeed(std::uint64_t seed, std::initializer_list<std::uint64_t> ids) {
  std::uint64_t h = SplitMix64(seed);
  for (std::uint64_t id : ids) h = SplitMix64(h ^ SplitMix64(id + 0x632be59bd9b4e019ull));
  return h;
}

}  // namespace ero
