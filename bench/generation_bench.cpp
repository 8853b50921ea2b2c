// The serial part of a generation on the server: speciation, allocation, reproduction (with
// validity tests) for a population of 300, HierarchicalNEAT with the thesis's parameters.
//
// The genomes are those of a real run's final population (--from, e.g. the
// final_population.json of `ero run examples/swimming.txtpb`), or else random creatures grown
// for a number of generations. Scores are random, so sizes drift but do not grow. Every
// Advance() is timed on one thread; the median and the 90th percentile are printed with the
// genome sizes they were measured on. Evolution::Advance is the whole serial part: it is pure
// and needs no simulation.
//
//   generation_bench [--from FINAL_POPULATION.json] [--population N] [--warmup G]
//                    [--generations G]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <memory>

#include "bench/population_file.h"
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

}  // namespace

int main(int argc, char** argv) {
  int population = 300;
  int warmup = 60;
  int generations = 30;
  std::string from;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--from") from = argv[i + 1];
    const int value = std::atoi(argv[i + 1]);
    if (flag == "--population") population = value;
    if (flag == "--warmup") warmup = value;
    if (flag == "--generations") generations = value;
  }
  ero::EvolutionConfig config;
  config.population_size = population;
  std::unique_ptr<ero::Evolution> owned;
  if (from.empty()) {
    owned = std::make_unique<ero::Evolution>(config, 1);
  } else {
    std::vector<ero::Genome> genomes = ero::bench::LoadPopulationGenomes(from);
    if (genomes.empty()) {
      std::fprintf(stderr, "%s: not a population file\n", from.c_str());
      return 1;
    }
    owned = std::make_unique<ero::Evolution>(config, 1, std::move(genomes));
    warmup = 0;
  }
  ero::Evolution& evolution = *owned;
  ero::Random rng(2);
  for (int g = 0; g < warmup; ++g) evolution.Advance(Scores(evolution, rng));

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
              from.empty() ? fmt_grown(warmup).c_str() : ("from " + from).c_str());
  std::printf("genomes: %.1f nodes, %.1f connections, %.1f neurons on average; %zu species\n",
              nodes / count, connections / count, neurons / count, evolution.species().size());
  std::printf("serial part per generation: median %.2f ms, 90th percentile %.2f ms, max %.2f ms\n",
              ms[ms.size() / 2], ms[ms.size() * 9 / 10], ms.back());
  return 0;
}
