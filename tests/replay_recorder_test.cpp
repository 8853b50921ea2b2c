#include "worker/sim/replay_recorder.h"

#include <gtest/gtest.h>

#include "common/genome/genome_io.h"
#include "tests/test_genomes.h"
#include "worker/sim/evaluation.h"

namespace ero {
namespace {

using namespace ero::testing;

const std::string kPaddler = std::string(ERO_SOURCE_DIR) + "/examples/creatures/paddler.json";

Eigen::Vector3d LastCentre(const v1::Replay& replay) {
  const int n = replay.centre_of_mass_size();
  return {replay.centre_of_mass(n - 3), replay.centre_of_mass(n - 2),
          replay.centre_of_mass(n - 1)};
}

TEST(ReplayRecorderTest, RecordsEveryPartAtEveryFrameAndTheLastStep) {
  const auto paddler = LoadGenomeFile(kPaddler);
  ASSERT_TRUE(paddler.ok()) << paddler.status().message();
  EvaluationOptions options;
  options.seconds = 2.0;  // 120 steps
  // A frame every 7 steps: 0, 7, ..., 119, and the last step, 120.
  ReplayRecorder recorder(7);
  const EvaluationResult result = Evaluate(*paddler, options, 5, &recorder);
  const v1::Replay replay = recorder.Finish(result, "paddler");
  const int parts = result.parts;
  ASSERT_EQ(replay.parts_size(), parts);
  ASSERT_EQ(replay.time_size(), 19);
  EXPECT_FLOAT_EQ(replay.time(1), 7.0f / 60.0f);
  EXPECT_FLOAT_EQ(replay.time(18), 2.0f);
  EXPECT_EQ(replay.poses_size(), 19 * parts * 7);
  EXPECT_EQ(replay.centre_of_mass_size(), 19 * 3);
  EXPECT_EQ(replay.steps_per_frame(), 7);
  EXPECT_DOUBLE_EQ(replay.seconds_per_step(), 1.0 / 60.0);
  EXPECT_EQ(replay.title(), "paddler");
  // The trace ends at the result's final centre (to float precision), which moved.
  EXPECT_LT((LastCentre(replay) - result.final_centre).norm(), 1e-5);
  EXPECT_GT((result.final_centre - result.start_centre).norm(), 0.3);
  EXPECT_EQ(replay.result().fitness(), result.fitness);
  // Every orientation is a unit quaternion.
  for (int i = 0; i < replay.poses_size(); i += 7) {
    const double norm2 = replay.poses(i + 3) * replay.poses(i + 3) +
                         replay.poses(i + 4) * replay.poses(i + 4) +
                         replay.poses(i + 5) * replay.poses(i + 5) +
                         replay.poses(i + 6) * replay.poses(i + 6);
    EXPECT_NEAR(norm2, 1.0, 1e-5);
  }
}

TEST(ReplayRecorderTest, RecordingDoesNotChangeTheTest) {
  const auto paddler = LoadGenomeFile(kPaddler);
  ASSERT_TRUE(paddler.ok());
  EvaluationOptions options;
  options.seconds = 3.0;
  ReplayRecorder recorder;
  const EvaluationResult recorded = Evaluate(*paddler, options, 9, &recorder);
  const EvaluationResult plain = Evaluate(*paddler, options, 9);
  EXPECT_EQ(recorded.final_centre, plain.final_centre);
  EXPECT_EQ(recorded.fitness, plain.fitness);
}

TEST(ReplayRecorderTest, NumbersCopiesAndMarksMirroredParts) {
  // Fig. 2.11's chain with a reflection: each copy of node B is mirrored once.
  Genome g = Figure211(2);
  g.connections[0].reflect = {true, false, false};
  EvaluationOptions options;
  options.seconds = 0.5;
  ReplayRecorder recorder;
  const EvaluationResult result = Evaluate(g, options, 1, &recorder);
  ASSERT_EQ(result.stop_reason, StopReason::kFinished) << result.stop_detail;
  const v1::Replay replay = recorder.Finish(result, "");
  ASSERT_EQ(replay.parts_size(), result.parts);
  ASSERT_GT(replay.parts_size(), 2);
  std::map<int, int> copies;
  int mirrored = 0;
  for (const v1::ReplayPart& part : replay.parts()) {
    EXPECT_EQ(part.copy(), copies[part.node()]++);
    EXPECT_EQ(part.joint().empty(), part.parent() < 0);
    mirrored += part.mirrored();
  }
  EXPECT_GT(mirrored, 0);
  EXPECT_LT(mirrored, replay.parts_size());
  EXPECT_EQ(replay.parts(0).parent(), -1);
}

TEST(ReplayRecorderTest, TheBarrierBringsItsWallsAndTarget) {
  Genome box;
  box.root = 1;
  box.nodes = {Box(1, 0.5, 0.5, 0.5)};
  EvaluationOptions options;
  options.seconds = 0.5;
  options.environment = *Environment::Named("barrier");
  ReplayRecorder recorder;
  const v1::Replay replay = recorder.Finish(Evaluate(box, options, 1, &recorder), "box");
  EXPECT_EQ(replay.environment(), "barrier");
  EXPECT_EQ(replay.scenery_size(), 11);
  EXPECT_DOUBLE_EQ(replay.target().z(), 20.0);
  for (const v1::ReplayBox& wall : replay.scenery()) EXPECT_EQ(wall.rotation_size(), 4);
}

TEST(ReplayRecorderTest, AnInvalidCreatureGivesAReplayWithoutFrames) {
  Genome g = Figure211(1);
  g.connections[0].reflect = {false, true, false};  // the mirror lands inside the original
  ReplayRecorder recorder;
  const EvaluationResult result = Evaluate(g, EvaluationOptions{}, 1, &recorder);
  const v1::Replay replay = recorder.Finish(result, "invalid");
  EXPECT_EQ(replay.time_size(), 0);
  EXPECT_EQ(replay.parts_size(), 0);
  EXPECT_EQ(replay.result().stop_reason(), v1::INVALID);
}

}  // namespace
}  // namespace ero
