#include "common/evaluation/evaluation_spec.h"

#include <google/protobuf/text_format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ero {
namespace {

using ::testing::HasSubstr;

v1::EvaluationSpec Parse(const std::string& text) {
  v1::EvaluationSpec spec;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(text, &spec)) << text;
  return spec;
}

TEST(EvaluationSpecTest, DefaultsAreTheThesisValues) {
  const StatusOr<EvaluationPlan> plan = EvaluationFromSpec(v1::EvaluationSpec());
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  ASSERT_EQ(plan->environments.size(), 1u);
  EXPECT_EQ(plan->environments[0].name, "water");
  EXPECT_EQ(plan->base.seconds, 60.0);
  EXPECT_EQ(plan->base.physics.steps_per_second, 60);
  EXPECT_EQ(plan->base.learning.steps, 8);
}

TEST(EvaluationSpecTest, RoundTripsEveryField) {
  const StatusOr<EvaluationPlan> plan = EvaluationFromSpec(Parse(R"(
      seconds: 48 fitness: SPEED
      environments { name: "sea-floor" gravity: 3 }
      environments { name: "barrier" barrier { wall: 0.5 floor_gap: 3 } }
      learning { enabled: true steps: 4 step_seconds: 1.5 }
      physics { drag: 2 effector_window: 5 }
      watchdog { max_linear_speed: 30 }
      validity { max_parts: 20 })"));
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  EXPECT_EQ(plan->environments[0].gravity, 3.0);
  EXPECT_EQ(plan->environments[1].barrier->wall, 0.5);
  EXPECT_EQ(plan->base.learning.steps, 4);
  EXPECT_EQ(plan->base.physics.effector_window, 5);
  const v1::EvaluationSpec written = SpecFromEvaluation(*plan);
  const StatusOr<EvaluationPlan> back = EvaluationFromSpec(written);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(SpecFromEvaluation(*back).SerializeAsString(), written.SerializeAsString());
  EXPECT_EQ(back->base.fitness, FitnessMeasure::kSpeed);
  EXPECT_EQ(back->environments[1].barrier->floor_gap, 3.0);
  EXPECT_EQ(back->base.watchdog.max_linear_speed, 30.0);
}

TEST(EvaluationSpecTest, ErrorsNameTheFieldUnderThePath) {
  auto error = [](const std::string& text) {
    const StatusOr<EvaluationPlan> plan = EvaluationFromSpec(Parse(text), "task.evaluation");
    EXPECT_FALSE(plan.ok()) << text;
    return plan.ok() ? std::string() : std::string(plan.status().message());
  };
  EXPECT_THAT(error("physics { drag: -1 }"), HasSubstr("task.evaluation.physics.drag: must be in"));
  EXPECT_THAT(error("environments { name: \"lava\" }"),
              HasSubstr("task.evaluation.environments[0].name: unknown environment 'lava'"));
  EXPECT_THAT(error("environments { name: \"water\" barrier { wall: 1 } }"),
              HasSubstr("task.evaluation.environments[0].barrier: only the barrier"));
  EXPECT_THAT(error("seconds: 0.001"), HasSubstr("task.evaluation."));
}

}  // namespace
}  // namespace ero
