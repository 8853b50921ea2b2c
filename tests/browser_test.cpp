// The pages in real headless Chromium (tests/browser.h): they load without a console error, and
// the 3D canvas draws the creature and changes as the replay plays.
#include <filesystem>
#include <iostream>
#include <sstream>

#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "client/commands/report_command.h"
#include "client/commands/run_command.h"
#include "client/commands/view_command.h"
#include "common/io/csv.h"
#include "common/io/proto_json.h"
#include "ero/v1/replay.pb.h"
#include "tests/browser.h"
#include "tests/test_files.h"

namespace ero {
namespace {

namespace fs = std::filesystem;
using proc::Read;
using proc::Scratch;
using proc::WriteSpec;

const std::string kPaddler = std::string(ERO_SOURCE_DIR) + "/examples/creatures/paddler.json";

TEST(BrowserTest, TheCreaturePageDrawsTheCreatureAndPlaysIt) {
  ASSERT_TRUE(browser::ChromiumFound())
      << browser::Chromium() << " not found: the browser tests need Chromium "
      << "(scripts/setup.sh --test installs it; ERO_CHROMIUM names another binary)";
  const fs::path dir = Scratch("browser_creature");
  ViewArgs view;
  view.genome_path = kPaddler;
  view.evaluation.seconds = 6.0;
  view.output = (dir / "paddler.html").string();
  view.replay_path = (dir / "paddler.json").string();
  std::ostringstream out, err;
  ASSERT_EQ(RunView(view, out, err), 0) << err.str();
  v1::Replay replay;
  ASSERT_TRUE(ParseJson(Read(dir / "paddler.json"), &replay).ok());

  const std::string dom = browser::DumpDom("file://" + view.output + "#selftest", dir);
  const std::string json = browser::PreText(dom, "ero-selftest");
  ASSERT_FALSE(json.empty()) << "no self-test in the page; Chromium said:\n"
                             << Read(dir / "chromium.log").substr(0, 4000);
  google::protobuf::Struct report;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(json, &report).ok()) << json;
  const auto& f = report.fields();
  EXPECT_EQ(f.at("errors").list_value().values_size(), 0) << json;
  EXPECT_EQ(f.at("frames").number_value(), replay.time_size());
  EXPECT_EQ(f.at("parts").number_value(), replay.parts_size());
  // The creature covers part of the canvas, and moves between the first and middle frames.
  const double pixels = f.at("pixels").number_value();
  EXPECT_GT(f.at("creature_pixels").number_value(), 0.005 * pixels) << json;
  EXPECT_LT(f.at("creature_pixels").number_value(), 0.9 * pixels) << json;
  EXPECT_GT(f.at("changed_pixels").number_value(), 0.001 * pixels) << json;
  // The page's last centre of mass is the replay's.
  const auto& last = f.at("last_centre_of_mass").list_value();
  ASSERT_EQ(last.values_size(), 3);
  const int n = replay.centre_of_mass_size();
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(last.values(a).number_value(), replay.centre_of_mass(n - 3 + a), 1e-6);
  }
}

// Reads the self-test the page at `path` leaves (#selftest), or fails.
google::protobuf::Struct SelfTest(const fs::path& path, const fs::path& dir, std::string* text) {
  const std::string dom = browser::DumpDom("file://" + path.string() + "#selftest", dir);
  const std::string json = browser::PreText(dom, "ero-selftest");
  *text = json;
  google::protobuf::Struct report;
  EXPECT_FALSE(json.empty()) << "no self-test in " << path << "; Chromium said:\n"
                             << Read(dir / "chromium.log").substr(0, 4000);
  EXPECT_TRUE(json.empty() || google::protobuf::util::JsonStringToMessage(json, &report).ok())
      << json;
  return report;
}

std::vector<double> Numbers(const google::protobuf::Value& list) {
  std::vector<double> out;
  for (const auto& v : list.list_value().values()) out.push_back(v.number_value());
  return out;
}

TEST(BrowserTest, TheReportHoldsTheRunsNumbersAndDrawsItsReplay) {
  ASSERT_TRUE(browser::ChromiumFound()) << browser::Chromium() << " not found";
  const fs::path dir = Scratch("browser_report");
  const fs::path spec = WriteSpec(dir, "spec", R"(
    name: "browser_report"
    population_size: 16
    generations: 5
    evaluation { seconds: 3 }
    search { objective: NOVELTY }
  )");
  RunArgs run;
  run.spec_path = spec.string();
  run.out = (dir / "run").string();
  run.quiet = true;
  std::ostringstream out, err;
  ASSERT_EQ(RunProject(run, out, err), 0) << err.str();
  ReportArgs report;
  report.results_dir = run.out;
  ASSERT_EQ(RunReport(report, out, err), 0) << err.str();

  // Software WebGL under a fully loaded machine once left the report's replay canvas (far below
  // the fold) blank for its first frames in a full parallel ctest; a blank replay is loaded
  // again, up to three times in all, and must be drawn in one of them.
  std::string json;
  google::protobuf::Struct test;
  for (int attempt = 0; attempt < 3; ++attempt) {
    test = SelfTest(dir / "run" / "report.html", dir, &json);
    const auto& fields = test.fields();
    if (!fields.count("replay") ||
        fields.at("replay").struct_value().fields().at("creature_pixels").number_value() > 0) {
      break;
    }
    std::cerr << "the report's replay drew nothing (attempt " << attempt + 1 << "): " << json << "\n";
  }
  const auto& f = test.fields();
  ASSERT_TRUE(f.count("fitness")) << "no self-test";
  EXPECT_EQ(f.at("errors").list_value().values_size(), 0);
  // The fitness graph holds generations.csv's numbers, and every individual is a mark.
  const auto generations = CsvTable::Read(dir / "run" / "generations.csv");
  ASSERT_TRUE(generations.ok());
  const auto& fitness = f.at("fitness").struct_value().fields();
  EXPECT_EQ(Numbers(fitness.at("best")), *generations->Numbers("best_fitness"));
  EXPECT_EQ(Numbers(fitness.at("best_so_far")), *generations->Numbers("best_so_far"));
  EXPECT_EQ(Numbers(fitness.at("mean")), *generations->Numbers("mean_fitness"));
  EXPECT_EQ(fitness.at("points").number_value(), 16 * 5);
  // ... and each best's integration check (robustness.csv), and the bodies' graph generations.csv's.
  const auto checks = CsvTable::Read(dir / "run" / "robustness.csv");
  ASSERT_TRUE(checks.ok()) << checks.status().message();
  EXPECT_EQ(Numbers(fitness.at("robust")), *checks->Numbers("robust_fitness"));
  const auto& morphology = f.at("morphology").struct_value().fields();
  EXPECT_EQ(Numbers(morphology.at("best_parts")), *generations->Numbers("best_parts"));
  std::vector<double> rotors = *generations->Numbers("rotors");  // (a share of 16, in %)
  for (double& r : rotors) r = 100 * r / 16;
  EXPECT_EQ(Numbers(morphology.at("rotors")), rotors);
  EXPECT_EQ(Numbers(f.at("coverage")), *generations->Numbers("coverage"));
  EXPECT_EQ(f.at("positions").number_value(), 16 * 5);
  // The speciation graph: a row per generation, each the whole population.
  const auto& speciation = f.at("speciation").struct_value().fields();
  EXPECT_EQ(speciation.at("rows").number_value(), 5);
  for (double total : Numbers(speciation.at("totals"))) EXPECT_EQ(total, 16);
  // The compatibility map of the final population: a row per individual, zero on the
  // diagonal, and individuals that differ.
  ASSERT_TRUE(f.count("compatibility") && f.at("compatibility").has_struct_value()) << json;
  const auto& map = f.at("compatibility").struct_value().fields();
  EXPECT_EQ(map.at("rows").number_value(), 16);
  EXPECT_EQ(map.at("cells").number_value(), 16 * 16);
  EXPECT_EQ(map.at("diagonal").number_value(), 0);
  EXPECT_GT(map.at("largest").number_value(), 0);
  // The replay of the last generation's best draws the creature.
  EXPECT_GE(f.at("replays").number_value(), 2);
  const auto& replay = f.at("replay").struct_value().fields();
  EXPECT_GT(replay.at("creature_pixels").number_value(), 0) << "no creature drawn: " << json;
}

}  // namespace
}  // namespace ero
