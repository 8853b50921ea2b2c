// Issue 14: docs/data.md describes every column of every CSV file ERO writes, and nothing else;
// the headers come from a real run, experiment and trajectory. And an elite's parent1 links it
// to the individual it copies, so lineage can be followed across generations.
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "client/commands/experiment_command.h"
#include "client/commands/simulate_command.h"
#include "common/io/csv.h"
#include "tests/test_files.h"

namespace ero {
namespace {

namespace fs = std::filesystem;
using proc::Read;
using proc::Scratch;
using proc::WriteSpec;

// Per section of docs/data.md (its heading's first `name`): the `names` of its table's first
// column.
std::map<std::string, std::set<std::string>> Documented() {
  std::map<std::string, std::set<std::string>> sections;
  std::istringstream in(Read(fs::path(ERO_SOURCE_DIR) / "docs/data.md"));
  const std::regex quoted("`([^`]+)`");
  std::string section;
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (line.rfind("## ", 0) == 0 && std::regex_search(line, m, quoted)) {
      section = m[1];
    } else if (!section.empty() && line.rfind("| `", 0) == 0) {
      const std::string cell = line.substr(1, line.find('|', 1) - 1);
      for (std::sregex_iterator it(cell.begin(), cell.end(), quoted), end; it != end; ++it) {
        sections[section].insert((*it)[1]);
      }
    }
  }
  return sections;
}

// A file's header, per-environment columns as the page writes them (fitness_ENV).
std::set<std::string> Header(const fs::path& file, const std::vector<std::string>& environments) {
  const StatusOr<CsvTable> table = CsvTable::Read(file);
  EXPECT_TRUE(table.ok()) << file;
  std::set<std::string> columns;
  if (!table.ok()) return columns;
  for (std::string c : table->header()) {
    for (const std::string& e : environments) {
      if (c.size() > e.size() && c.compare(c.size() - e.size(), e.size(), e) == 0 &&
          c[c.size() - e.size() - 1] == '_') {
        c = c.substr(0, c.size() - e.size()) + "ENV";
      }
    }
    columns.insert(c);
  }
  return columns;
}

TEST(DataDictionaryTest, EveryColumnOfEveryFileIsDescribedAndNothingElse) {
  const fs::path dir = Scratch("data_dictionary");
  ExperimentArgs args;
  args.spec_paths = {WriteSpec(dir, "s", R"(name: "s" population_size: 12 generations: 3
      initial_population: RANDOM
      evaluation { seconds: 2 environments { name: "water" } environments { name: "sea-floor" } })")
                         .string()};
  args.seeds = 1;
  args.threads = 2;
  args.cross_environments = {"water", "low-viscosity"};
  args.out = (dir / "out").string();
  std::ostringstream out, err;
  ASSERT_EQ(RunExperiment(args, out, err), 0) << err.str();
  const fs::path run = dir / "out" / "s" / "seed_1";
  SimulateArgs sim;
  sim.genome_paths = {std::string(ERO_SOURCE_DIR) + "/examples/creatures/snake.json"};
  sim.seconds = 0.1;
  sim.trajectory_path = (dir / "trajectory.csv").string();
  ASSERT_EQ(RunSimulate(sim, out, err), 0) << err.str();

  const std::vector<std::string> envs{"water", "sea-floor", "low-viscosity"};
  const std::map<std::string, fs::path> files{
      {"generations.csv", run / "generations.csv"},
      {"individuals.csv", run / "individuals.csv"},
      {"species.csv", run / "species.csv"},
      {"robustness.csv", run / "robustness.csv"},
      {"ero simulate --trajectory FILE.csv", dir / "trajectory.csv"},
      {"summary.csv", dir / "out" / "summary.csv"},
      {"cross_environments.csv", run / "cross_environments.csv"}};
  const auto documented = Documented();
  for (const auto& [section, file] : files) {
    ASSERT_TRUE(documented.count(section)) << "docs/data.md has no section `" << section << "`";
    EXPECT_EQ(documented.at(section), Header(file, envs)) << section;
  }
  EXPECT_EQ(documented.size(), files.size());
}

TEST(DataDictionaryTest, AnEliteLinksToTheIndividualItCopies) {
  const fs::path dir = Scratch("elite_links");
  ExperimentArgs args;
  args.spec_paths = {WriteSpec(dir, "s", R"(name: "s" population_size: 16 generations: 4
      initial_population: RANDOM evaluation { seconds: 2 })")
                         .string()};
  args.seeds = 1;
  args.threads = 2;
  args.out = (dir / "out").string();
  std::ostringstream out, err;
  ASSERT_EQ(RunExperiment(args, out, err), 0) << err.str();
  const StatusOr<CsvTable> t = CsvTable::Read(dir / "out" / "s" / "seed_1" / "individuals.csv");
  ASSERT_TRUE(t.ok());
  const int generation = *t->Column("generation"), id = *t->Column("id"),
            parent = *t->Column("parent1"), origin = *t->Column("origin");
  std::map<std::string, int> generation_of;
  for (int r = 0; r < t->rows(); ++r) generation_of[t->Cell(r, id)] = std::stoi(t->Cell(r, generation));
  int elites = 0;
  for (int r = 0; r < t->rows(); ++r) {
    if (t->Cell(r, origin) != "elite") continue;
    ++elites;
    ASSERT_TRUE(generation_of.count(t->Cell(r, parent))) << "row " << r;
    EXPECT_EQ(generation_of[t->Cell(r, parent)], std::stoi(t->Cell(r, generation)) - 1);
  }
  EXPECT_GE(elites, 3);  // the superchampion of each generation after the first, at least
}

}  // namespace
}  // namespace ero
