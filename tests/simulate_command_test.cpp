#include "commands/simulate_command.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include "ero/v1/evaluation.pb.h"

namespace ero {
namespace {

using ::testing::HasSubstr;

const std::string kSnake = std::string(ERO_SOURCE_DIR) + "/examples/creatures/snake.json";

TEST(SimulateCommandTest, PrintsFitnessAndStopReason) {
  SimulateArgs args;
  args.genome_path = kSnake;
  args.seconds = 2.0;
  std::ostringstream out, err;
  ASSERT_EQ(RunSimulate(args, out, err), 0) << err.str();
  EXPECT_THAT(out.str(), HasSubstr("fitness"));
  EXPECT_THAT(out.str(), HasSubstr("steps        120 of 120"));
  EXPECT_THAT(out.str(), HasSubstr("stopped      finished"));
}

TEST(SimulateCommandTest, JsonOutputIsTheResultMessage) {
  SimulateArgs args;
  args.genome_path = kSnake;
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

TEST(SimulateCommandTest, WritesTheTrajectory) {
  const auto path = std::filesystem::temp_directory_path() / "ero_trajectory_test.csv";
  SimulateArgs args;
  args.genome_path = kSnake;
  args.seconds = 1.0;
  args.trajectory_path = path.string();
  std::ostringstream out, err;
  ASSERT_EQ(RunSimulate(args, out, err), 0) << err.str();
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "step,time,part,x,y,z,qw,qx,qy,qz");
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 61 * 6);  // the start and 60 steps, six parts each
  std::filesystem::remove(path);
}

TEST(SimulateCommandTest, BadInputGivesAClearError) {
  struct Case {
    SimulateArgs args;
    const char* message;
  };
  std::vector<Case> cases;
  SimulateArgs a;
  a.genome_path = "/nonexistent.json";
  cases.push_back({a, "/nonexistent.json: no such file"});
  a.genome_path = kSnake;
  a.environment = "lava";
  cases.push_back({a, "--env: unknown environment 'lava'"});
  a.environment = "water";
  a.seconds = -1;
  cases.push_back({a, "--seconds"});
  a.seconds = 1;
  a.fitness = "beauty";
  cases.push_back({a, "--fitness"});
  a.fitness = "distance";
  a.trajectory_path = "/nonexistent/dir/t.csv";
  cases.push_back({a, "--trajectory"});
  for (const Case& c : cases) {
    std::ostringstream out, err;
    EXPECT_EQ(RunSimulate(c.args, out, err), 1);
    EXPECT_THAT(err.str(), HasSubstr(c.message));
  }
}

}  // namespace
}  // namespace ero
