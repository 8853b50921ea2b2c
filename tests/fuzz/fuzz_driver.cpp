// Runs a fuzz target without libFuzzer (for CI, where clang may be absent): every file of the
// corpus folders as it is, then deterministic mutations of them — bytes flipped, inserted,
// deleted, runs duplicated, halves of two inputs spliced — for a number of iterations.
//
//   fuzz_driver [--iterations N] [--seed S] CORPUS_DIR...
//
// A crash or an assertion in the target ends the process, as under libFuzzer; the last input
// tried is written to fuzz-crash-input first, to reproduce it.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/random/random.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

std::string Mutate(const std::string& a, const std::string& b, ero::Random& rng) {
  std::string s = a;
  const int edits = 1 + static_cast<int>(rng.Next() % 4);
  static const char* tokens[] = {"{", "}", "[", "]", ":", ",", "\"", "-1", "1e308", "nan",
                                 "0", "99999999999", "true", "null", "#", "\n", "\\u0000"};
  for (int e = 0; e < edits; ++e) {
    const std::size_t at = s.empty() ? 0 : rng.Next() % (s.size() + 1);
    switch (rng.Next() % 6) {
      case 0:
        if (!s.empty() && at < s.size()) s[at] = static_cast<char>(s[at] ^ (1u << (rng.Next() % 8)));
        break;
      case 1:
        s.insert(at, 1, static_cast<char>(rng.Next()));
        break;
      case 2:
        if (at < s.size()) s.erase(at, 1 + rng.Next() % 8);
        break;
      case 3:
        s.insert(at, tokens[rng.Next() % (sizeof tokens / sizeof *tokens)]);
        break;
      case 4:
        if (at < s.size()) s.insert(at, s.substr(at, 1 + rng.Next() % 16));
        break;
      default:
        s = s.substr(0, at) + b.substr(b.empty() ? 0 : rng.Next() % b.size());
        break;
    }
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  long iterations = 20000;
  std::uint64_t seed = 1;
  std::vector<std::string> corpus;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--iterations" && i + 1 < argc) {
      iterations = std::atol(argv[++i]);
    } else if (arg == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else {
      for (const auto& entry : std::filesystem::recursive_directory_iterator(arg)) {
        if (!entry.is_regular_file()) continue;
        std::ifstream in(entry.path(), std::ios::binary);
        std::stringstream text;
        text << in.rdbuf();
        corpus.push_back(text.str());
      }
    }
  }
  if (corpus.empty()) {
    std::fprintf(stderr, "usage: fuzz_driver [--iterations N] [--seed S] CORPUS_DIR...\n");
    return 2;
  }
  const auto run = [](const std::string& input) {
    std::ofstream("fuzz-crash-input", std::ios::binary | std::ios::trunc) << input;
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
  };
  for (const std::string& input : corpus) run(input);
  ero::Random rng(seed);
  for (long i = 0; i < iterations; ++i) {
    const std::string& a = corpus[rng.Next() % corpus.size()];
    const std::string& b = corpus[rng.Next() % corpus.size()];
    run(Mutate(a, b, rng));
  }
  std::filesystem::remove("fuzz-crash-input");
  std::printf("%zu corpus inputs and %ld mutations: no crash\n", corpus.size(), iterations);
  return 0;
}
