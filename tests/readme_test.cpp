// Issue 14: the README tells the truth about what it shows. Its samples are written by
// scripts/readme_samples.sh from real runs; this test reruns the quick look and compares every
// line but the timings, and holds run.sh's sample (a 9-minute run) to its spec and to itself.
#include <cmath>
#include <regex>
#include <set>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/genome/genome_io.h"
#include "server/project/project.h"
#include "tests/process_helpers.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// The lines of the README's block "<!-- sample NAME -->", without its ``` fences.
std::vector<std::string> Sample(const std::string& name) {
  std::istringstream in(proc::Read(fs::path(ERO_SOURCE_DIR) / "README.md"));
  std::vector<std::string> lines;
  bool inside = false;
  for (std::string line; std::getline(in, line);) {
    if (line == "<!-- sample " + name + " -->") {
      inside = true;
    } else if (inside && line == "<!-- /sample -->") {
      break;
    } else if (inside && line.rfind("```", 0) != 0) {
      lines.push_back(line);
    }
  }
  return lines;
}

// Timings differ from run to run: "evals/s   150.1" -> "evals/s X".
std::string Untimed(const std::string& line) {
  return std::regex_replace(line, std::regex(R"(evals/s +[0-9.]+)"), "evals/s X");
}

TEST(ReadmeTest, TheQuickLookSampleIsWhatItsCommandPrints) {
  const fs::path dir = proc::Scratch("readme_quick");
  const fs::path out = dir / "quick_look";
  const proc::Output run =
      proc::Ero(dir, {"run", std::string(ERO_SOURCE_DIR) + "/examples/quick_look.txtpb",
                      "--threads", "2", "--out", out.string(), "--overwrite"});
  ASSERT_EQ(run.code, 0) << run.text;
  std::vector<std::string> printed;
  std::istringstream in(run.text);
  for (std::string line; std::getline(in, line);) {
    for (std::size_t at; (at = line.find(out.string())) != std::string::npos;) {
      line.replace(at, out.string().size(), "results/quick_look");
    }
    printed.push_back(Untimed(line));
  }
  std::vector<std::string> sample = Sample("quick");
  for (std::string& line : sample) line = Untimed(line);
  ASSERT_FALSE(sample.empty()) << "README.md has no quick sample";
  // An alarm line comes when its check is done, while a later generation runs: the same
  // alarms, in any place among the generation lines.
  const auto split = [](const std::vector<std::string>& lines) {
    std::pair<std::vector<std::string>, std::multiset<std::string>> parts;
    for (const std::string& line : lines) {
      if (line.rfind("alarm: ", 0) == 0) {
        parts.second.insert(line);
      } else {
        parts.first.push_back(line);
      }
    }
    return parts;
  };
  EXPECT_EQ(split(sample), split(printed)) << "regenerate with scripts/readme_samples.sh quick";
}

TEST(ReadmeTest, RunShsSampleAgreesWithItsSpecAndWithItself) {
  const std::vector<std::string> sample = Sample("run.sh");
  ASSERT_GE(sample.size(), 10u) << "README.md has no run.sh sample";
  EXPECT_THAT(sample[0], HasSubstr("swimming_short: population 300, 50 generations, "));
  const std::regex gen(R"(^gen +(\d+)  best +([0-9.]+) )");
  std::smatch m;
  std::string last_best;
  int last = -1;
  for (const std::string& line : sample) {
    if (std::regex_search(line, m, gen)) {
      last = std::stoi(m[1]);
      last_best = m[2];
    }
  }
  EXPECT_EQ(last, 49);
  // The re-evaluation of generation 49's best reproduces the fitness its line shows: to the gen
  // line's 3 decimals (0.0005), plus the rounding of the other line (6 significant digits).
  const double rounding = 0.0005 + 0.0001;
  const std::regex fitness(R"(^fitness +([0-9.]+) m$)");
  const std::regex recorded(R"(^recorded +([0-9.]+) in generation 49: reproduced exactly$)");
  bool found_fitness = false, found_recorded = false;
  for (const std::string& line : sample) {
    if (std::regex_search(line, m, fitness)) {
      found_fitness = true;
      EXPECT_NEAR(std::stod(m[1]), std::stod(last_best), rounding) << line;
    }
    if (std::regex_search(line, m, recorded)) {
      found_recorded = true;
      EXPECT_NEAR(std::stod(m[1]), std::stod(last_best), rounding) << line;
    }
  }
  EXPECT_TRUE(found_fitness);
  EXPECT_TRUE(found_recorded);
}

// The table of example creatures: each one's distance in 60 s of water, as `ero simulate
// examples/creatures/NAME.json` gives it (seed 0), to the table's 0.1 m.
TEST(ReadmeTest, TheExampleCreaturesTableIsWhatSimulateGives) {
  std::istringstream in(proc::Read(fs::path(ERO_SOURCE_DIR) / "README.md"));
  const std::regex row(R"(^\| `(\w+)\.json` \|.*\| ([0-9.]+) m \|$)");
  int rows = 0;
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (!std::regex_search(line, m, row)) continue;
    ++rows;
    const StatusOr<Genome> genome = LoadGenomeFile(
        fs::path(ERO_SOURCE_DIR) / "examples" / "creatures" / (m[1].str() + ".json"));
    ASSERT_TRUE(genome.ok()) << m[1] << ": " << genome.status().message();
    // As `ero simulate` evaluates it: the default plan (water, 60 s), seed 0, environment 0.
    const EvaluationResult r = Evaluate(*genome, EvaluationOptions{}, TaskSeed(EvaluationSeed(0), 0));
    EXPECT_LE(std::abs(r.fitness - std::stod(m[2])), 0.05) << m[1] << ": " << r.fitness;
  }
  EXPECT_GE(rows, 5);
}

}  // namespace
}  // namespace ero
