#include "client/commands/experiment_command.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_files.h"

#include "common/io/file.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
using proc::Scratch;
using proc::WriteSpec;



// The rows of a CSV file, each split at commas, the header first.
std::vector<std::vector<std::string>> Csv(const fs::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(*ReadTextFile(path));
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row;
    std::istringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) row.push_back(field);
    rows.push_back(row);
  }
  return rows;
}

std::size_t Column(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << name;
  return static_cast<std::size_t>(it - header.begin());
}

TEST(ExperimentCommandTest, CrossEnvironmentsTestEveryGenerationsBest) {
  const fs::path dir = Scratch("cross");
  ExperimentArgs args;
  args.spec_paths = {
      WriteSpec(dir, "water",
                R"(name: "water" population_size: 12 generations: 3
                   initial_population: RANDOM evaluation { seconds: 3 })")
          .string(),
      WriteSpec(dir, "both",
                R"(name: "both" population_size: 12 generations: 3 initial_population: RANDOM
                   evaluation { seconds: 3 environments { name: "water" }
                                environments { name: "sea-floor" } })")
          .string()};
  args.seeds = 2;
  args.threads = 2;
  args.cross_environments = {"water", "sea-floor"};
  args.out = (dir / "out").string();
  std::ostringstream out, err;
  ASSERT_EQ(RunExperiment(args, out, err), 0) << err.str();

  for (const char* config : {"water", "both"}) {
    for (const char* seed : {"seed_1", "seed_2"}) {
      const fs::path run = dir / "out" / config / seed;
      const auto cross = Csv(run / "cross_environments.csv");
      const auto generations = Csv(run / "generations.csv");
      ASSERT_EQ(cross.size(), 4u) << run;  // header + 3 generations
      EXPECT_THAT(cross[0], ::testing::ElementsAre("generation", "fitness_water",
                                                   "fitness_sea-floor", "minimum"));
      const std::size_t best = Column(generations[0], "best_fitness");
      for (std::size_t g = 1; g < cross.size(); ++g) {
        const double water = std::stod(cross[g][1]);
        const double floor = std::stod(cross[g][2]);
        const double minimum = std::stod(cross[g][3]);
        EXPECT_DOUBLE_EQ(minimum, std::min(water, floor));
        const double recorded = std::stod(generations[g][best]);
        if (std::string(config) == "both") {
          // The same environments with the same seeds: the recorded fitness again.
          EXPECT_NEAR(minimum, recorded, 1e-6 * (1.0 + recorded)) << run << " generation " << g;
        } else {
          // Evolved in water alone: its water fitness is the recorded one.
          EXPECT_NEAR(water, recorded, 1e-6 * (1.0 + recorded)) << run << " generation " << g;
        }
      }
    }
  }
  // With two environments, individuals.csv has each one's fitness and volume; the fitness is
  // their minimum (3.4).
  const auto individuals = Csv(dir / "out" / "both" / "seed_1" / "individuals.csv");
  const std::size_t fitness = Column(individuals[0], "fitness");
  const std::size_t water = Column(individuals[0], "fitness_water");
  const std::size_t floor = Column(individuals[0], "fitness_sea-floor");
  Column(individuals[0], "volume_m3_sea-floor");
  ASSERT_EQ(individuals.size(), 1u + 12u * 3u);
  int different = 0;
  for (std::size_t i = 1; i < individuals.size(); ++i) {
    const double w = std::stod(individuals[i][water]);
    const double f = std::stod(individuals[i][floor]);
    EXPECT_NEAR(std::stod(individuals[i][fitness]), std::min(w, f), 1e-6);
    different += std::abs(w - f) > 1e-6;
  }
  EXPECT_GT(different, 0);
  // (15 columns and the 6 of the body and gait; no per-environment pair with one environment.)
  EXPECT_EQ(Csv(dir / "out" / "water" / "seed_1" / "individuals.csv")[0].size(), 21u);

  const auto summary = Csv(dir / "out" / "summary.csv");
  ASSERT_EQ(summary.size(), 3u);
  const std::size_t mean = Column(summary[0], "cross_minimum_mean");
  EXPECT_FALSE(summary[1][mean].empty());
  EXPECT_THAT(*ReadTextFile(dir / "out" / "summary.md"),
              HasSubstr("minimum over water, sea-floor"));
}

TEST(ExperimentCommandTest, UnknownCrossEnvironmentIsNamed) {
  const fs::path dir = Scratch("unknown");
  ExperimentArgs args;
  args.spec_paths = {WriteSpec(dir, "s", R"(population_size: 8 generations: 1
                                                  evaluation { seconds: 1 })")
                         .string()};
  args.seeds = 1;
  args.cross_environments = {"lava"};
  args.out = (dir / "out").string();
  std::ostringstream out, err;
  EXPECT_EQ(RunExperiment(args, out, err), 1);
  EXPECT_THAT(err.str(), HasSubstr("--cross-environments: unknown environment 'lava'"));
}

TEST(ExperimentCommandTest, SummaryHasEveryConfigurationAndPValues) {
  const fs::path dir = Scratch("summary");
  ExperimentArgs args;
  args.spec_paths = {WriteSpec(dir, "s", R"(name: "s" population_size: 10 generations: 2
                                                  initial_population: RANDOM
                                                  evaluation { seconds: 2 })")
                         .string()};
  args.algorithms = {"neat", "random"};
  args.seeds = 3;
  args.threads = 2;
  args.out = (dir / "out").string();
  std::ostringstream out, err;
  ASSERT_EQ(RunExperiment(args, out, err), 0) << err.str();
  const auto summary = Csv(dir / "out" / "summary.csv");
  ASSERT_EQ(summary.size(), 3u);
  EXPECT_EQ(summary[1][0], "s-neat");
  EXPECT_EQ(summary[2][0], "s-random");
  EXPECT_EQ(summary[1][Column(summary[0], "runs")], "3");
  // The mean of the final best, and of the best found in the run (each generation's
  // best_so_far the running maximum of best_fitness), equal those over the runs' own
  // generations.csv.
  double sum = 0.0;
  double sum_so_far = 0.0;
  for (int seed = 1; seed <= 3; ++seed) {
    const auto g = Csv(dir / "out" / "s-random" / ("seed_" + std::to_string(seed)) /
                       "generations.csv");
    sum += std::stod(g.back()[Column(g[0], "best_fitness")]);
    double running = 0.0;
    for (std::size_t row = 1; row < g.size(); ++row) {
      running = std::max(running, std::stod(g[row][Column(g[0], "best_fitness")]));
      EXPECT_NEAR(std::stod(g[row][Column(g[0], "best_so_far")]), running, 1e-6 * (1.0 + running));
    }
    sum_so_far += running;
  }
  EXPECT_NEAR(std::stod(summary[2][Column(summary[0], "final_best_mean")]), sum / 3.0,
              1e-4 * (1.0 + sum));
  EXPECT_NEAR(std::stod(summary[2][Column(summary[0], "best_so_far_mean")]), sum_so_far / 3.0,
              1e-4 * (1.0 + sum_so_far));
  EXPECT_THAT(*ReadTextFile(dir / "out" / "summary.md"),
              HasSubstr("Welch's t-test on the best fitness found in the run"));
  args.algorithms = {"annealing"};
  EXPECT_EQ(RunExperiment(args, out, err), 1);
  EXPECT_THAT(err.str(), HasSubstr("unknown algorithm 'annealing'"));
}

// Three seeds of a spec `name` of 12 random creatures, 2 s tests, `generations` generations,
// on 2 threads.
ExperimentArgs SmallExperiment(const fs::path& dir, const std::string& name, int generations) {
  ExperimentArgs args;
  args.spec_paths = {WriteSpec(dir, name,
                               "name: \"" + name + "\" population_size: 12 generations: " +
                                   std::to_string(generations) +
                                   " initial_population: RANDOM evaluation { seconds: 2 }")
                         .string()};
  args.seeds = 3;
  args.threads = 2;
  return args;
}

// --parallel: runs side by side, sharing the threads, write the same folders and summary as one
// after another; more runners than threads is a usage error that names the flag.
TEST(ExperimentCommandTest, RunsSideBySideWriteWhatRunsOneAfterAnotherWrite) {
  const fs::path dir = Scratch("parallel");
  ExperimentArgs args = SmallExperiment(dir, "p", 3);
  args.algorithms = {"neat", "ga"};
  std::ostringstream out, err;
  args.out = (dir / "one_after_another").string();
  ASSERT_EQ(RunExperiment(args, out, err), 0) << err.str();
  args.parallel = 2;
  args.out = (dir / "side_by_side").string();
  std::ostringstream side;
  ASSERT_EQ(RunExperiment(args, side, err), 0) << err.str();
  const auto folder = proc::Folder(dir / "side_by_side");
  EXPECT_EQ(folder.size(), proc::Folder(dir / "one_after_another").size());
  EXPECT_EQ(folder, proc::Folder(dir / "one_after_another"));
  EXPECT_TRUE(folder.count("p-ga/seed_3/generations.csv"));
  // Every run said its line, in whatever order they ended.
  for (const char* run : {"p-neat seed 1: best", "p-neat seed 3: best", "p-ga seed 2: best"}) {
    EXPECT_THAT(side.str(), HasSubstr(run));
  }
  args.parallel = 3;
  args.out = (dir / "three").string();
  std::ostringstream bad;
  EXPECT_EQ(RunExperiment(args, out, bad), 1);
  EXPECT_THAT(bad.str(), HasSubstr("--parallel: must be in [1, 2]"));
  EXPECT_FALSE(fs::exists(dir / "three"));
}

// Side by side, a run that fails stops the one under way, which keeps its state (the same
// command goes on from there), and no more are begun; the failure's code is the command's and
// both runs' lines are printed. Two configurations of one name are refused before any runs.
TEST(ExperimentCommandTest, ARunThatFailsSideBySideStopsTheOthersWithTheirStateKept) {
  const fs::path dir = Scratch("parallel_failure");
  ExperimentArgs args = SmallExperiment(dir, "q", 400);
  args.parallel = 2;
  args.out = (dir / "out").string();
  // Seed 2's folder holds something else: it is refused at once, while seed 1 runs.
  fs::create_directories(dir / "out" / "q" / "seed_2");
  std::ofstream(dir / "out" / "q" / "seed_2" / "notes.txt") << "mine\n";
  std::ostringstream out, err;
  EXPECT_EQ(RunExperiment(args, out, err), 2) << err.str();
  EXPECT_THAT(err.str(), HasSubstr("q seed 2: " + (dir / "out" / "q" / "seed_2").string() +
                                   " is not empty and holds no run"));
  EXPECT_THAT(err.str(), HasSubstr("q seed 1: interrupted in generation"));
  EXPECT_TRUE(fs::exists(dir / "out" / "q" / "seed_1" / ".ero"));
  EXPECT_FALSE(fs::exists(dir / "out" / "q" / "seed_3"));

  args.spec_paths.push_back(args.spec_paths.front());
  args.out = (dir / "twice").string();
  std::ostringstream twice;
  EXPECT_EQ(RunExperiment(args, out, twice), 2);
  EXPECT_THAT(twice.str(), HasSubstr("two configurations are named 'q'"));
  EXPECT_FALSE(fs::exists(dir / "twice"));
}

// Issue 14's resumption: a finished seed is read back, not run again, and gives the same
// summary; a folder holding another spec's run is refused, not reused.
TEST(ExperimentCommandTest, FinishedRunsAreReadBackNotRunAgain) {
  const fs::path dir = Scratch("resume");
  ExperimentArgs args;
  args.spec_paths = {WriteSpec(dir, "s", R"(name: "s" population_size: 10 generations: 3
                                                  initial_population: RANDOM
                                                  evaluation { seconds: 2 })")
                         .string()};
  args.seeds = 2;
  args.threads = 2;
  args.out = (dir / "out").string();
  std::ostringstream out, err;
  ASSERT_EQ(RunExperiment(args, out, err), 0) << err.str();
  const std::string first = *ReadTextFile(dir / "out" / "summary.csv");
  EXPECT_THAT(out.str(), ::testing::Not(HasSubstr("not run again")));

  // Seed 2 never ran (an experiment stopped after seed 1): it runs, seed 1 does not.
  fs::remove_all(dir / "out" / "s" / "seed_2");
  std::ostringstream again, err2;
  ASSERT_EQ(RunExperiment(args, again, err2), 0) << err2.str();
  EXPECT_THAT(again.str(), HasSubstr("s seed 1: finished in"));
  EXPECT_THAT(again.str(), ::testing::Not(HasSubstr("s seed 2: finished in")));
  EXPECT_EQ(*ReadTextFile(dir / "out" / "summary.csv"), first);

  // A damaged generations.csv: the folder is refused, naming the file and the cell (exit 2).
  const fs::path csv = dir / "out" / "s" / "seed_1" / "generations.csv";
  const std::string good = *ReadTextFile(csv);
  std::string bad = good;  // the last row's best_fitness (second column) made unreadable
  const std::size_t cell = bad.find(',', bad.rfind('\n', bad.size() - 2)) + 1;
  bad.replace(cell, bad.find(',', cell) - cell, "x");
  ASSERT_TRUE(WriteTextFileAtomically(csv, bad).ok());
  std::ostringstream damaged, err4;
  EXPECT_EQ(RunExperiment(args, damaged, err4), 2);
  EXPECT_THAT(err4.str(), HasSubstr("seed_1 holds a finished run that cannot be read: "));
  EXPECT_THAT(err4.str(), HasSubstr("generations.csv: row 3: column 'best_fitness' holds 'x'"));
  ASSERT_TRUE(WriteTextFileAtomically(csv, good).ok());

  // Another spec in the same folder: not the same run.
  args.generations = 2;
  std::ostringstream other, err3;
  EXPECT_EQ(RunExperiment(args, other, err3), 2);
  EXPECT_THAT(
      err3.str(),
      HasSubstr("seed_1 already holds a finished run of another spec (generations: 3 → 2)"));
}

}  // namespace
}  // namespace ero
