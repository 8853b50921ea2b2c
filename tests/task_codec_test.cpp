// The task codec: what the server's lease responses carry.
#include "common/rpc/task_codec.h"

#include <google/protobuf/arena.h>
#include <gtest/gtest.h>

#include "tests/test_genomes.h"

namespace ero {
namespace {

EvaluationOptions TwoSecondTest() {
  EvaluationOptions options;
  options.seconds = 2.0;
  return options;
}

// On an arena (the server's lease responses) a borrowing task points at the settings it was
// given, not a copy, and its bytes on the wire are a copying task's.
TEST(TaskCodecTest, ABorrowingTaskOnAnArenaPointsAtItsSettingsAndSerializesAsACopy) {
  const Genome genome = testing::Flapper();
  const v1::EvaluationSpec evaluation = EncodeEvaluation(TwoSecondTest());
  const EvaluationSeed seed(11, 12);
  const v1::Task copied = EncodeTask(7, 3, 5, 2, 0, genome, evaluation, seed, 4);

  google::protobuf::Arena arena;
  auto* borrowed = google::protobuf::Arena::CreateMessage<v1::Task>(&arena);
  EncodeTaskBorrowing(*borrowed, 7, 3, 5, 2, 0, genome, evaluation, seed, 4);
  EXPECT_EQ(&borrowed->evaluation(), &evaluation);
  EXPECT_EQ(borrowed->SerializeAsString(), copied.SerializeAsString());

  StatusOr<DecodedTask> decoded = DecodeTask(*borrowed);
  ASSERT_TRUE(decoded.ok()) << decoded.status().message();
  EXPECT_EQ(decoded->task_id, 7u);
  EXPECT_EQ(decoded->genome, genome);
  EXPECT_EQ(decoded->options.seconds, 2.0);
  EXPECT_EQ(decoded->seed.physics, 11u);
  EXPECT_EQ(decoded->replay_steps_per_frame, 4);
}

// Off an arena the task would own (and delete) what it pointed at, so it copies.
TEST(TaskCodecTest, ABorrowingTaskOffAnArenaCopies) {
  const Genome genome = testing::Flapper();
  const v1::EvaluationSpec evaluation = EncodeEvaluation(TwoSecondTest());
  v1::Task task;
  EncodeTaskBorrowing(task, 7, 3, 5, 2, 0, genome, evaluation, EvaluationSeed(11, 12));
  EXPECT_NE(&task.evaluation(), &evaluation);
  EXPECT_EQ(task.SerializeAsString(),
            EncodeTask(7, 3, 5, 2, 0, genome, evaluation, EvaluationSeed(11, 12)).SerializeAsString());
}

}  // namespace
}  // namespace ero
