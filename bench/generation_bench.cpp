// The serial part of a generation on the server: speciation, allocation, reproduction (with
// validity tests) for a population of 300 (or --population), HierarchicalNEAT with the thesis's
// parameters.
//
// The genomes are those of a real run's final population (--from, e.g. the
// final_population.json of `ero run examples/swimming.txtpb`; copied round to fill a larger
// --population), or else random creatures evolved for --warmup generations. With
// --grow NODES:NEURONS the warm-up selects for size instead: a genome scores the higher the
// closer its morphology nodes and local neurons are to NODES and NEURONS, until the population's
// means reach both (at most 400 generations), so that the serial part is timed on genomes of an
// evolved run's size. The timed generations have random scores, so sizes drift but do not grow.
// Every Advance() is timed on one thread; the median and the 90th percentile are printed with
// the genome sizes they were measured on, and the process's resident memory per individual.
// Evolution::Advance is the whole serial part: it is pure and needs no simulation. The checksum
// of the last population printed tells whether a change to the operators changed the evolution.
//
//   generation_bench [--from FINAL_POPULATION.json] [--population N] [--warmup G]
//                    [--grow NODES:NEURONS] [--generations G]
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "bench/population_file.h"
#include "bench/resident_memory.h"
#include "common/genome/genome_proto.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/random/random.h"
#include "ero/v1/results.pb.h"
#include "server/neat/evolution.h"

namespace {

std::vector<double> Scores(const ero::Evolution& e, ero::Random& rng) {
  std::vector<double> scores;
  for (std::size_t i = 0; i < e.population().size(); ++i) scores.push_back(rng.Uniform(0.0, 10.0));
  return scores;
}

std::string fmt_grown(int warmup) {
  return "random, grown for " + std::to_string(warmup) + " generations";
}

struct Size {
  double nodes = 0.0;
  double neurons = 0.0;  // in the morphology nodes' local networks
};

Size SizeOf(const ero::Genome& g) {
  Size s;
  s.nodes = static_cast<double>(g.nodes.size());
  for (const ero::MorphNode& n : g.nodes) s.neurons += static_cast<double>(n.network.neurons.size());
  return s;
}

Size MeanSize(const ero::Evolution& e) {
  Size mean;
  for (const ero::Individual& i : e.population()) {
    const Size s = SizeOf(i.genome);
    mean.nodes += s.nodes;
    mean.neurons += s.neurons;
  }
  const double n = static_cast<double>(e.population().size());
  return Size{mean.nodes / n, mean.neurons / n};
}

// Warm-up generations that select for genomes of `target`'s size; returns how many it took.
int Grow(ero::Evolution& evolution, Size target, ero::Random& rng) {
  int g = 0;
  for (; g < 400; ++g) {
    const Size mean = MeanSize(evolution);
    if (mean.nodes >= target.nodes && mean.neurons >= target.neurons) break;
    std::vector<double> scores;
    for (const ero::Individual& i : evolution.population()) {
      const Size s = SizeOf(i.genome);
      const double distance = std::max(0.0, target.nodes - s.nodes) +
                              std::max(0.0, target.neurons - s.neurons) / 2.0;
      scores.push_back(std::max(0.1, 20.0 - distance) + rng.Uniform(0.0, 0.1));
    }
    evolution.Advance(scores);
  }
  return g;
}

// A population of random creatures, or of `from`'s genomes copied round to fill `population`;
// null (said) when `from` is no population file.
std::unique_ptr<ero::Evolution> MakeEvolution(int population, const std::string& from) {
  ero::EvolutionConfig config;
  config.population_size = population;
  if (from.empty()) return std::make_unique<ero::Evolution>(config, 1);
  std::vector<ero::Genome> genomes = ero::bench::LoadPopulationGenomes(from);
  if (genomes.empty()) {
    std::fprintf(stderr, "%s: not a population file\n", from.c_str());
    return nullptr;
  }
  const std::size_t read = genomes.size();
  genomes.reserve(static_cast<std::size_t>(std::max(population, 1)));
  for (std::size_t i = 0; static_cast<int>(genomes.size()) < population; ++i) {
    genomes.push_back(genomes[i % read]);
  }
  genomes.resize(static_cast<std::size_t>(population));
  return std::make_unique<ero::Evolution>(config, 1, std::move(genomes));
}

// FNV-1a over every individual's genome (its encoding), id, parents, origin, validity and
// species: two builds that print the same checksum for the same flags made the same evolution.
std::uint64_t Checksum(const ero::Evolution& evolution) {
  std::uint64_t h = 1469598103934665603ULL;
  auto mix = [&h](const void* data, std::size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) h = (h ^ bytes[i]) * 1099511628211ULL;
  };
  for (const ero::Individual& i : evolution.population()) {
    const std::string genome = ero::ToProto(i.genome).SerializeAsString();
    const std::int64_t fields[] = {static_cast<std::int64_t>(i.id),
                                   static_cast<std::int64_t>(i.parents[0]),
                                   static_cast<std::int64_t>(i.parents[1]),
                                   static_cast<std::int64_t>(i.origin), i.valid ? 1 : 0, i.species};
    mix(genome.data(), genome.size());
    mix(fields, sizeof fields);
  }
  return h;
}

using ero::bench::ResidentBytes;

}  // namespace

int main(int argc, char** argv) {
  int population = 300;
  int warmup = 60;
  int generations = 30;
  std::string from;
  Size grow;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--from") from = argv[i + 1];
    if (flag == "--grow" && std::sscanf(argv[i + 1], "%lf:%lf", &grow.nodes, &grow.neurons) != 2) {
      std::fprintf(stderr, "--grow: NODES:NEURONS expected, got '%s'\n", argv[i + 1]);
      return 1;
    }
    const int value = std::atoi(argv[i + 1]);
    if (flag == "--population") population = value;
    if (flag == "--warmup") warmup = value;
    if (flag == "--generations") generations = value;
  }
  const double resident_at_start = ResidentBytes();
  std::unique_ptr<ero::Evolution> owned = MakeEvolution(population, from);
  if (!owned) return 1;
  if (!from.empty()) warmup = 0;
  ero::Evolution& evolution = *owned;
  ero::Random rng(2);
  std::string origin = from.empty() ? fmt_grown(warmup) : "from " + from;
  if (grow.nodes > 0.0 || grow.neurons > 0.0) {
    const int grown = Grow(evolution, grow, rng);
    origin = "grown towards " + std::to_string(static_cast<int>(grow.nodes)) + " nodes and " +
             std::to_string(static_cast<int>(grow.neurons)) + " neurons in " +
             std::to_string(grown) + " generations";
  } else {
    for (int g = 0; g < warmup; ++g) evolution.Advance(Scores(evolution, rng));
  }

  std::vector<double> ms;
  double nodes = 0, connections = 0, neurons = 0;
  for (int g = 0; g < generations; ++g) {
    const std::vector<double> scores = Scores(evolution, rng);
    for (const ero::Individual& i : evolution.population()) {
      nodes += static_cast<double>(i.genome.nodes.size());
      connections += static_cast<double>(i.genome.connections.size());
      for (const ero::MorphNode& n : i.genome.nodes) {
        neurons += static_cast<double>(n.network.neurons.size());
      }
    }
    const auto start = std::chrono::steady_clock::now();
    evolution.Advance(scores);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count());
  }
  const double count = static_cast<double>(population) * generations;
  std::sort(ms.begin(), ms.end());
  std::printf("population %d, %d generations timed, genomes %s\n", population, generations,
              origin.c_str());
  std::printf("genomes: %.1f nodes, %.1f connections, %.1f neurons on average; %zu species\n",
              nodes / count, connections / count, neurons / count, evolution.species().size());
  std::printf("serial part per generation: median %.2f ms, 90th percentile %.2f ms, max %.2f ms\n",
              ms[ms.size() / 2], ms[ms.size() * 9 / 10], ms.back());
  std::printf("population checksum: %016llx\n",
              static_cast<unsigned long long>(Checksum(evolution)));
  const double resident = ResidentBytes();
  std::printf("resident memory: %.1f MB, %.1f kB per individual (%.1f MB at the start)\n",
              resident / 1e6, (resident - resident_at_start) / population / 1e3,
              resident_at_start / 1e6);
  return 0;
}
