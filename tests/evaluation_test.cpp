#include "sim/evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "genome/genome_io.h"
#include "test_genomes.h"

namespace ero {
namespace {

using ::testing::HasSubstr;
using namespace ero::testing;

TEST(EvaluationTest, InvalidCreaturesAreNeverSimulated) {
  Genome g = Figure211(1);
  g.connections[0].reflect = {false, true, false};  // the mirror lands inside the original
  const EvaluationResult r = Evaluate(g, EvaluationOptions{}, 1);
  EXPECT_EQ(r.stop_reason, StopReason::kInvalid);
  EXPECT_THAT(r.stop_detail, HasSubstr("overlap"));
  EXPECT_EQ(r.fitness, 0.0);
  EXPECT_EQ(r.steps, 0);
}

TEST(EvaluationTest, DistanceAndSpeedFitness) {
  EvaluationOptions options;
  options.seconds = 10.0;
  const EvaluationResult distance = Evaluate(Flapper(), options, 1);
  EXPECT_EQ(distance.stop_reason, StopReason::kFinished);
  EXPECT_EQ(distance.steps, 600);
  EXPECT_EQ(distance.max_steps, 600);
  EXPECT_DOUBLE_EQ(distance.fitness, (distance.final_centre - distance.start_centre).norm());
  EXPECT_GT(distance.fitness, 0.1);
  options.fitness = FitnessMeasure::kSpeed;
  const EvaluationResult speed = Evaluate(Flapper(), options, 1);
  EXPECT_DOUBLE_EQ(speed.fitness, distance.fitness / 10.0);
}

TEST(EvaluationTest, WatchdogStopsScoreZero) {
  EvaluationOptions options;
  options.seconds = 5.0;
  options.physics.torque_per_mass = 1e6;
  const EvaluationResult r = Evaluate(Flapper(), options, 1);
  EXPECT_NE(r.stop_reason, StopReason::kFinished);
  EXPECT_NE(r.stop_reason, StopReason::kInvalid);
  EXPECT_EQ(r.fitness, 0.0);
  EXPECT_LT(r.steps, r.max_steps);
}

TEST(EvaluationTest, OptionsOutOfRangeAreNamed) {
  EXPECT_TRUE(ValidateEvaluationOptions(EvaluationOptions{}).ok());
  EvaluationOptions o;
  o.seconds = 0.001;  // less than one step
  EXPECT_THAT(ValidateEvaluationOptions(o).message(), HasSubstr("seconds: must be in"));
  o = EvaluationOptions{};
  o.physics.effector_window = 33;
  EXPECT_THAT(ValidateEvaluationOptions(o).message(), HasSubstr("physics.effector_window"));
  o = EvaluationOptions{};
  o.physics.density = 0.0;
  EXPECT_THAT(ValidateEvaluationOptions(o).message(), HasSubstr("physics.density"));
  o = EvaluationOptions{};
  o.watchdog.oscillation_window = 65;
  EXPECT_THAT(ValidateEvaluationOptions(o).message(), HasSubstr("watchdog.oscillation_window"));
}

TEST(EvaluationTest, SameSeedSameResult) {
  EvaluationOptions options;
  options.seconds = 5.0;
  const EvaluationResult a = Evaluate(Flapper(), options, 7);
  const EvaluationResult b = Evaluate(Flapper(), options, 7);
  EXPECT_EQ(a.fitness, b.fitness);
  EXPECT_EQ(a.final_centre, b.final_centre);
}

// The example creatures of examples/creatures: the box stays, the others swim.
TEST(EvaluationTest, ExampleCreaturesSwim) {
  struct Example {
    const char* file;
    double at_least;  // metres in 20 s
  };
  const Example examples[] = {
      {"snake.json", 10.0}, {"squid.json", 2.0}, {"eel_with_brain.json", 10.0}};
  EvaluationOptions options;
  options.seconds = 20.0;
  for (const Example& e : examples) {
    const auto genome =
        LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/" + e.file);
    ASSERT_TRUE(genome.ok()) << genome.status().message();
    const EvaluationResult r = Evaluate(*genome, options, 0);
    EXPECT_EQ(r.stop_reason, StopReason::kFinished) << e.file << ": " << r.stop_detail;
    EXPECT_GT(r.fitness, e.at_least) << e.file;
  }
  const auto box = LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/box.json");
  ASSERT_TRUE(box.ok());
  EXPECT_EQ(Evaluate(*box, options, 0).fitness, 0.0);
}

}  // namespace
}  // namespace ero
