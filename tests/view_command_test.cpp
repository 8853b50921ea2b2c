#include "client/commands/view_command.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "client/commands/run_command.h"
#include "client/commands/simulate_command.h"
#include "common/io/proto_json.h"
#include "ero/v1/evaluation.pb.h"
#include "ero/v1/replay.pb.h"
#include "tests/test_files.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
using proc::Read;
using proc::Scratch;
using proc::WriteSpec;

const std::string kPaddler = std::string(ERO_SOURCE_DIR) + "/examples/creatures/paddler.json";

// A small barrier run whose last best the tests replay.
fs::path SmallRun(const fs::path& dir) {
  const fs::path spec = WriteSpec(dir, "spec", R"(
    name: "small"
    population_size: 12
    generations: 2
    evaluation { seconds: 3 fitness: TARGET environments { name: "barrier" } }
  )");
  RunArgs run;
  run.spec_path = spec.string();
  run.out = (dir / "run").string();
  run.quiet = true;
  std::ostringstream out, err;
  EXPECT_EQ(RunProject(run, out, err), 0) << err.str();
  return dir / "run";
}

v1::Replay ReadReplay(const fs::path& path) {
  v1::Replay replay;
  EXPECT_TRUE(ParseJson(Read(path), &replay).ok()) << path;
  return replay;
}

// The acceptance of issue 11: the replay of a recorded best ends where `ero simulate --project`
// says it ends, and with the recorded fitness.
TEST(ViewCommandTest, TheReplayOfARecordedBestEndsWhereSimulateSays) {
  const fs::path dir = Scratch("view_recorded");
  const fs::path run = SmallRun(dir);
  const std::string best = (run / "best" / "gen_0001.json").string();

  ViewArgs view;
  view.genome_path = best;
  view.evaluation.project = run.string();
  view.output = (dir / "best.html").string();
  view.replay_path = (dir / "best.json").string();
  std::ostringstream out, err;
  ASSERT_EQ(RunView(view, out, err), 0) << err.str() << out.str();
  EXPECT_THAT(out.str(), HasSubstr("reproduced exactly"));
  const v1::Replay replay = ReadReplay(dir / "best.json");
  EXPECT_EQ(replay.environment(), "barrier");
  EXPECT_TRUE(replay.has_recorded_fitness());
  EXPECT_EQ(replay.recorded_fitness(), replay.result().fitness());

  SimulateArgs simulate;
  simulate.genome_paths = {best};
  simulate.project = run.string();
  simulate.json = true;
  std::ostringstream sim_out, sim_err;
  ASSERT_EQ(RunSimulate(simulate, sim_out, sim_err), 0) << sim_err.str();
  v1::EvaluationResult simulated;
  ASSERT_TRUE(ParseJson(sim_out.str(), &simulated).ok()) << sim_out.str();
  EXPECT_EQ(replay.result().final_centre().x(), simulated.final_centre().x());
  EXPECT_EQ(replay.result().final_centre().y(), simulated.final_centre().y());
  EXPECT_EQ(replay.result().final_centre().z(), simulated.final_centre().z());
  EXPECT_EQ(replay.result().fitness(), simulated.fitness());
  // The last frame of the trace is that centre, to float precision.
  const int n = replay.centre_of_mass_size();
  ASSERT_GE(n, 3);
  EXPECT_NEAR(replay.centre_of_mass(n - 1), simulated.final_centre().z(), 1e-5);
  EXPECT_FLOAT_EQ(replay.time(replay.time_size() - 1), 3.0f);

  // The page holds the data and the libraries, and nothing that could close its scripts early.
  const std::string page = Read(dir / "best.html");
  EXPECT_THAT(page, HasSubstr("<script type=\"application/json\" id=\"ero-replay-data\">"));
  EXPECT_THAT(page, HasSubstr("EroReplay.mount"));
  EXPECT_THAT(page, HasSubstr("OrbitControls"));
  EXPECT_GT(page.size(), 500000u);  // three.js inlined
}

TEST(ViewCommandTest, BinaryReplayAndDefaultOutputName) {
  const fs::path dir = Scratch("view_binary");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  ViewArgs view;
  view.genome_path = kPaddler;
  view.evaluation.seconds = 1.0;
  view.replay_path = "paddler.pb";
  std::ostringstream out, err;
  const int rc = RunView(view, out, err);
  fs::current_path(cwd);
  ASSERT_EQ(rc, 0) << err.str();
  EXPECT_TRUE(fs::exists(dir / "paddler.html"));
  v1::Replay replay;
  ASSERT_TRUE(replay.ParseFromString(Read(dir / "paddler.pb")));
  EXPECT_EQ(replay.time_size(), 31);  // 60 steps, a frame every 2
  EXPECT_EQ(replay.environment(), "water");
  EXPECT_FALSE(replay.has_recorded_fitness());
}

TEST(ViewCommandTest, BadInputGivesAClearError) {
  const fs::path dir = Scratch("view_bad");
  struct Case {
    ViewArgs args;
    std::string message;
    int code;  // the exit code (common/cli/exit_codes.h)
  };
  std::vector<Case> cases;
  ViewArgs a;
  a.genome_path = (dir / "missing.json").string();
  cases.push_back({a, "missing.json", 2});
  a.genome_path = kPaddler;
  a.evaluation.environment = "lava";
  cases.push_back({a, "--env: unknown environment 'lava'", 1});
  a.evaluation.environment.reset();
  a.steps_per_frame = 0;
  cases.push_back({a, "--frame-steps: must be at least 1", 1});
  a.steps_per_frame = 2;
  a.evaluation.seconds = 0.5;
  a.output = "/nonexistent/dir/page.html";
  cases.push_back({a, "-o:", 2});
  a.output = (dir / "page.html").string();
  a.replay_path = "/nonexistent/dir/replay.json";
  cases.push_back({a, "--replay:", 2});
  a.replay_path.clear();
  a.evaluation.project = (dir / "no_such_run").string();
  cases.push_back({a, "--project", 2});
  std::ofstream(dir / "broken.json") << "{\"nodes\": [";
  a.evaluation.project.clear();
  a.genome_path = (dir / "broken.json").string();
  cases.push_back({a, "broken.json", 2});
  for (const Case& c : cases) {
    std::ostringstream out, err;
    EXPECT_EQ(RunView(c.args, out, err), c.code) << c.message;
    EXPECT_THAT(err.str(), HasSubstr(c.message));
  }
}

}  // namespace
}  // namespace ero
