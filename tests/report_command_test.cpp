#include "client/commands/report_command.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "client/commands/run_command.h"
#include "common/io/csv.h"
#include "tests/test_files.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
using proc::Read;
using proc::Scratch;
using proc::WriteSpec;

fs::path NoveltyRun(const fs::path& dir) {
  const fs::path spec = WriteSpec(dir, "spec", R"(
    name: "report_run"
    population_size: 12
    generations: 4
    evaluation { seconds: 2 }
    search { objective: NOVELTY }
  )");
  RunArgs run;
  run.spec_path = spec.string();
  run.out = (dir / "run").string();
  run.quiet = true;
  std::ostringstream out, err;
  EXPECT_EQ(RunProject(run, out, err), 0) << err.str();
  return dir / "run";
}

TEST(ReportCommandTest, WritesOneFileWithTheDataAndTheChosenReplays) {
  const fs::path dir = Scratch("report_write");
  const fs::path run = NoveltyRun(dir);
  ReportArgs args;
  args.results_dir = run.string();
  args.replays = 3;
  std::ostringstream out, err;
  ASSERT_EQ(RunReport(args, out, err), 0) << err.str();
  EXPECT_THAT(out.str(), HasSubstr("4 generations, 48 individuals"));
  const std::string page = Read(run / "report.html");
  EXPECT_THAT(page, HasSubstr("id=\"ero-run-data\""));
  EXPECT_THAT(page, HasSubstr("EroReport.mount"));
  EXPECT_THAT(page, HasSubstr("Chart.js v3"));
  // The last generation's best is always replayed.
  EXPECT_THAT(page, HasSubstr("\"generation\":3,\"data\""));

  // Exactly the generations asked for.
  args.generations = {1};
  args.output = (dir / "one.html").string();
  std::ostringstream out1, err1;
  ASSERT_EQ(RunReport(args, out1, err1), 0) << err1.str();
  EXPECT_THAT(out1.str(), HasSubstr("replays of the best of generation 1\n"));
}

// A folder written before the units went into the column names (behaviour_x, volume) still
// makes its report.
TEST(ReportCommandTest, AFolderWithTheOldColumnNamesStillReports) {
  const fs::path dir = Scratch("report_old_names");
  const fs::path run = NoveltyRun(dir);
  std::string csv = Read(run / "individuals.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  std::string old = header;
  for (const char* unit : {"_m,", "_m3,"}) {
    for (std::size_t at; (at = old.find(unit)) != std::string::npos;) {
      old.erase(at, std::string(unit).size() - 1);
    }
  }
  ASSERT_NE(old, header);
  ASSERT_EQ(old.find("behaviour_x,"), header.find("behaviour_x_m,"));
  csv.replace(0, header.size(), old);
  std::ofstream(run / "individuals.csv") << csv;
  ReportArgs args;
  args.results_dir = run.string();
  args.replays = 0;
  std::ostringstream out, err;
  EXPECT_EQ(RunReport(args, out, err), 0) << err.str();
}

TEST(ReportCommandTest, BadInputGivesAClearError) {
  const fs::path dir = Scratch("report_bad");
  const fs::path run = NoveltyRun(dir);
  struct Case {
    ReportArgs args;
    std::string message;
    int code;  // the exit code (common/cli/exit_codes.h)
  };
  std::vector<Case> cases;
  ReportArgs a;
  a.results_dir = (dir / "nothing").string();
  cases.push_back({a, "not a results folder", 2});
  a.results_dir = run.string();
  a.generations = {7};
  cases.push_back({a, "--generations: the run has generations 0 to 3, got 7", 1});
  a.generations.clear();
  a.steps_per_frame = 0;
  cases.push_back({a, "--frame-steps", 1});
  a.steps_per_frame = 4;
  a.output = "/nonexistent/dir/report.html";
  cases.push_back({a, "-o:", 2});
  for (const Case& c : cases) {
    std::ostringstream out, err;
    EXPECT_EQ(RunReport(c.args, out, err), c.code) << c.message;
    EXPECT_THAT(err.str(), HasSubstr(c.message));
  }
  // A damaged table is named, with its row and column, and nothing is written.
  std::string csv = Read(run / "generations.csv");
  csv.replace(csv.find('\n') + 3, 1, "x");
  std::ofstream(run / "generations.csv") << csv;
  a.output = (dir / "damaged.html").string();
  std::ostringstream out, err;
  EXPECT_EQ(RunReport(a, out, err), 2);
  EXPECT_THAT(err.str(), HasSubstr("generations.csv: row 1"));
  EXPECT_FALSE(fs::exists(dir / "damaged.html"));
}

TEST(CsvTableTest, ReadsColumnsAndNamesDamage) {
  const auto table = CsvTable::Parse("a,b\n1,2.5\n3,-4e-3\n", "t.csv");
  ASSERT_TRUE(table.ok());
  EXPECT_EQ(table->rows(), 2);
  EXPECT_EQ(*table->Numbers("b"), (std::vector<double>{2.5, -4e-3}));
  EXPECT_THAT(table->Column("c").status().message(), HasSubstr("t.csv: no column 'c'"));
  const auto bad = CsvTable::Parse("a,b\n1,x\n", "t.csv");
  ASSERT_TRUE(bad.ok());
  EXPECT_THAT(bad->Numbers("b").status().message(),
              HasSubstr("row 1: column 'b' holds 'x', not a number"));
  EXPECT_THAT(CsvTable::Parse("a,b\n1\n", "t.csv").status().message(),
              HasSubstr("line 2: 1 cells, the header has 2"));
  EXPECT_FALSE(CsvTable::Parse("", "t.csv").ok());
}

}  // namespace
}  // namespace ero
