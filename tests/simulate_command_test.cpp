#include "client/commands/simulate_command.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "ero/v1/evaluation.pb.h"
#include "tests/test_files.h"

namespace ero {
namespace {

using ::testing::HasSubstr;

const std::string kSnake = std::string(ERO_SOURCE_DIR) + "/examples/creatures/snake.json";

TEST(SimulateCommandTest, PrintsFitnessAndStopReason) {
  SimulateArgs args;
  args.genome_paths = {kSnake};
  args.seconds = 2.0;
  std::ostringstream out, err;
  ASSERT_EQ(RunSimulate(args, out, err), 0) << err.str();
  EXPECT_THAT(out.str(), HasSubstr("fitness"));
  EXPECT_THAT(out.str(), HasSubstr("steps        120 of 120"));
  EXPECT_THAT(out.str(), HasSubstr("stopped      finished"));
}

TEST(SimulateCommandTest, JsonOutputIsTheResultMessage) {
  SimulateArgs args;
  args.genome_paths = {kSnake};
  args.seconds = 2.0;
  args.json = true;
  std::ostringstream out, err;
  ASSERT_EQ(RunSimulate(args, out, err), 0) << err.str();
  v1::EvaluationResult result;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(out.str(), &result).ok()) << out.str();
  EXPECT_EQ(result.steps(), 120);
  EXPECT_EQ(result.stop_reason(), v1::FINISHED);
  EXPECT_EQ(result.parts(), 6);
  EXPECT_GT(result.fitness(), 0.0);
}

TEST(SimulateCommandTest, SeveralGenomesMakeATable) {
  SimulateArgs args;
  const std::string box = std::string(ERO_SOURCE_DIR) + "/examples/creatures/box.json";
  args.genome_paths = {box, kSnake};
  args.seconds = 1.0;
  std::ostringstream out, err;
  ASSERT_EQ(RunSimulate(args, out, err), 0) << err.str();
  const std::string text = out.str();
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 3);  // header and two rows
  EXPECT_THAT(text, HasSubstr("box.json"));
  EXPECT_THAT(text, HasSubstr("60/60"));
  // --json: one result message per line.
  args.json = true;
  std::ostringstream json;
  ASSERT_EQ(RunSimulate(args, json, err), 0);
  std::istringstream lines(json.str());
  std::string line;
  int count = 0;
  while (std::getline(lines, line)) {
    v1::EvaluationResult result;
    EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(line, &result).ok()) << line;
    ++count;
  }
  EXPECT_EQ(count, 2);
}

TEST(SimulateCommandTest, WritesTheTrajectory) {
  const auto path = proc::Scratch("trajectory") / "trajectory.csv";
  SimulateArgs args;
  args.genome_paths = {kSnake};
  args.seconds = 1.0;
  args.trajectory_path = path.string();
  std::ostringstream out, err;
  ASSERT_EQ(RunSimulate(args, out, err), 0) << err.str();
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "step,time_s,part,x_m,y_m,z_m,qw,qx,qy,qz");
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 61 * 6);  // the start and 60 steps, six parts each
  std::filesystem::remove(path);
}

TEST(SimulateCommandTest, BadInputGivesAClearError) {
  struct Case {
    SimulateArgs args;
    const char* message;
    int code;  // the exit code (common/cli/exit_codes.h)
  };
  std::vector<Case> cases;
  SimulateArgs a;
  a.genome_paths = {"/nonexistent.json"};
  cases.push_back({a, "/nonexistent.json: no such file", 2});
  a.genome_paths = {kSnake};
  a.environment = "lava";
  cases.push_back({a, "--env: unknown environment 'lava'", 1});
  a.environment = "water";
  a.seconds = -1;
  cases.push_back({a, "--seconds", 1});
  a.seconds = 0.001;  // not even one step
  cases.push_back({a, "--seconds: must be in", 1});
  a.seconds = 1;
  a.fitness = "beauty";
  cases.push_back({a, "--fitness", 1});
  a.fitness = "distance";
  a.trajectory_path = "/nonexistent/dir/t.csv";
  cases.push_back({a, "--trajectory", 2});
  a.genome_paths = {kSnake, kSnake};
  cases.push_back({a, "--trajectory: needs exactly one genome and one environment, got 2", 1});
  a.trajectory_path.clear();
  a.genome_paths.clear();
  cases.push_back({a, "no genome file given", 1});
  for (const Case& c : cases) {
    std::ostringstream out, err;
    EXPECT_EQ(RunSimulate(c.args, out, err), c.code) << c.message;
    EXPECT_THAT(err.str(), HasSubstr(c.message));
  }
}

}  // namespace
}  // namespace ero
