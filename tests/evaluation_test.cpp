#include "worker/sim/evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>

#include "common/genome/genome_io.h"
#include "common/phenotype/phenotype.h"
#include "common/random/random.h"
#include "tests/test_genomes.h"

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

// The watchdog's thresholds mark where ODE's 60 Hz integration stops being trustworthy
// (docs/physics.md): a good swimmer stays well inside them, and what it does at 60 Hz is what
// it does at 16 ODE steps per step, to the integration's error at low speeds.
TEST(EvaluationTest, TheWatchdogPassesAGoodSwimmerWhoseIntegrationHolds) {
  const auto paddler =
      LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/paddler.json");
  ASSERT_TRUE(paddler.ok()) << paddler.status().message();
  EvaluationOptions options;
  options.seconds = 30.0;
  const EvaluationResult coarse = Evaluate(*paddler, options, 1);
  ASSERT_EQ(coarse.stop_reason, StopReason::kFinished) << coarse.stop_detail;
  options.physics.substeps = 16;
  const EvaluationResult fine = Evaluate(*paddler, options, 1);
  ASSERT_EQ(fine.stop_reason, StopReason::kFinished) << fine.stop_detail;
  EXPECT_GT(fine.fitness, 0.5 * options.seconds);  // 0.5 m/s in the reference too
  EXPECT_NEAR(coarse.fitness, fine.fitness, 0.3 * fine.fitness);
}

TEST(EvaluationTest, OptionsOutOfRangeAreNamed) {
  EXPECT_TRUE(ValidateEvaluationOptions(EvaluationOptions{}).ok());
  EvaluationOptions o;
  o.seconds = 0.001;  // less than one step
  EXPECT_THAT(ValidateEvaluationOptions(o).message(), HasSubstr("seconds: must be in"));
  o = EvaluationOptions{};
  o.physics.substeps = 0;
  EXPECT_THAT(ValidateEvaluationOptions(o).message(), HasSubstr("physics.substeps"));
  o = EvaluationOptions{};
  o.physics.joint_limit = 3.5;  // beyond what ODE can hold; 0 means no stop
  EXPECT_THAT(ValidateEvaluationOptions(o).message(), HasSubstr("physics.joint_limit"));
  o.physics.joint_limit = 0.0;
  EXPECT_TRUE(ValidateEvaluationOptions(o).ok());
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

// Sets a stop flag once the test has run `at` steps, as ero-worker's other threads do when the
// task is taken over or back while it runs.
class StopAt : public StepObserver {
 public:
  StopAt(int at, std::atomic<bool>& stop) : at_(at), stop_(stop) {}
  void OnStep(const Simulation& simulation) override {
    if (simulation.steps() >= at_) stop_.store(true);
  }

 private:
  int at_;
  std::atomic<bool>& stop_;
};

TEST(EvaluationTest, AStopEndsTheTestAtItsNextStepAndLeftUnsetChangesNothing) {
  EvaluationOptions options;
  options.seconds = 5.0;  // 300 steps
  std::atomic<bool> stop{false};
  StopAt observer(30, stop);
  EXPECT_EQ(Evaluate(Flapper(), options, 7, &observer, &stop).steps, 30);
  std::atomic<bool> unset{false};
  const EvaluationResult with = Evaluate(Flapper(), options, 7, nullptr, &unset);
  const EvaluationResult without = Evaluate(Flapper(), options, 7);
  EXPECT_EQ(with.steps, 300);
  EXPECT_EQ(with.fitness, without.fitness);
  EXPECT_EQ(with.final_centre, without.final_centre);
}

EvaluationOptions WithLearning(double seconds = 4.0) {
  EvaluationOptions options;
  options.seconds = seconds;
  options.learning.enabled = true;
  options.learning.steps = 4;
  options.learning.step_seconds = 1.0;
  return options;
}

TEST(EvaluationTest, LearningNeverChangesTheGenomeAndStaysInBounds) {
  const auto snake = LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/snake.json");
  ASSERT_TRUE(snake.ok());
  // Darwinian (3.4): Evaluate takes the genome as const; what learning finds lives only in the
  // result, and the same genome evaluated afterwards without learning scores as before.
  EvaluationOptions plain = WithLearning();
  plain.learning.enabled = false;
  const double untouched = Evaluate(*snake, plain, 1).fitness;
  const EvaluationResult r = Evaluate(*snake, WithLearning(), EvaluationSeed(1, 2));
  EXPECT_EQ(Evaluate(*snake, plain, 1).fitness, untouched);
  ASSERT_EQ(r.learned_sizes.size(), snake->nodes.size());
  bool changed = false;
  for (std::size_t i = 0; i < r.learned_sizes.size(); ++i) {
    EXPECT_LE(r.learned_sizes[i].maxCoeff(), 1.0);
    EXPECT_GE(r.learned_sizes[i].prod(), 0.008 - 1e-12);
    // Four steps of at most 0.05 per side.
    EXPECT_LE((r.learned_sizes[i] - snake->nodes[i].size).cwiseAbs().maxCoeff(), 4 * 0.05 + 1e-12);
    changed |= r.learned_sizes[i] != snake->nodes[i].size;
  }
  // 4 steps of 1 s and the 4 s test, all simulated (3.3: learning adds its steps to the cost).
  EXPECT_EQ(r.simulated_steps, 4 * 60 + 240);
  EXPECT_EQ(r.steps, 240);
  // With this seed the hill climber accepts a step, and the learned body scores differently.
  ASSERT_TRUE(changed);
  EXPECT_NE(r.fitness, untouched);
}

TEST(EvaluationTest, AStopEndsLearningBeforeItsNextTrial) {
  const auto snake = LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/snake.json");
  ASSERT_TRUE(snake.ok());
  std::atomic<bool> stop{true};  // set before it starts: no trial, and the full test not run
  const EvaluationResult r = Evaluate(*snake, WithLearning(), EvaluationSeed(1, 2), nullptr, &stop);
  EXPECT_EQ(r.simulated_steps, 0);
  EXPECT_EQ(r.steps, 0);
}

TEST(EvaluationTest, LearnedSizesReachEveryCopyOfANode) {
  // The snake's five segments are copies of one node: the phenotype built with the learned
  // sizes gives all five that node's learned size.
  const auto snake = LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/snake.json");
  ASSERT_TRUE(snake.ok());
  // The first learning seed whose hill climber accepts a change of the segment.
  EvaluationResult r;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    r = Evaluate(*snake, WithLearning(), EvaluationSeed(1, seed));
    if (r.learned_sizes[1] != snake->nodes[1].size) break;
  }
  ASSERT_NE(r.learned_sizes[1], snake->nodes[1].size);  // learning changed the segment
  const Phenotype p = BuildPhenotype(*snake, 40, &r.learned_sizes);
  int segments = 0;
  for (const PhenotypePart& part : p.parts) {
    if (part.node == 1) {
      ++segments;
      EXPECT_TRUE((part.half_extents * 2.0 / part.scale).isApprox(r.learned_sizes[1]));
    }
  }
  EXPECT_EQ(segments, 5);
}

TEST(EvaluationTest, TheSameSeedLearnsTheSameSizes) {
  const auto snake = LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/snake.json");
  ASSERT_TRUE(snake.ok());
  const EvaluationResult a = Evaluate(*snake, WithLearning(), EvaluationSeed(1, 7));
  const EvaluationResult b = Evaluate(*snake, WithLearning(), EvaluationSeed(1, 7));
  const EvaluationResult c = Evaluate(*snake, WithLearning(), EvaluationSeed(1, 8));
  EXPECT_EQ(a.learned_sizes, b.learned_sizes);
  EXPECT_EQ(a.fitness, b.fitness);
  EXPECT_NE(a.learned_sizes, c.learned_sizes);
}

TEST(EvaluationTest, AdjustedSizesRespectTheLimits) {
  LearningOptions learning;
  Random rng(3);
  std::vector<Eigen::Vector3d> sizes = {{1.0, 1.0, 1.0}, {0.2, 0.2, 0.2}, {0.9, 0.1, 0.1}};
  for (int step = 0; step < 2000; ++step) {
    const std::vector<Eigen::Vector3d> next = AdjustSizes(sizes, learning, rng);
    for (std::size_t i = 0; i < next.size(); ++i) {
      ASSERT_LE(next[i].maxCoeff(), learning.max_side);
      ASSERT_GE(next[i].prod(), learning.min_volume - 1e-15);
      ASSERT_LE((next[i] - sizes[i]).cwiseAbs().maxCoeff(), learning.adjustment + 1e-15);
    }
    sizes = next;
  }
}

TEST(EvaluationTest, TargetFitnessOfEquation42) {
  EvaluationOptions options;
  options.environment = *Environment::Named("barrier");
  options.fitness = FitnessMeasure::kTarget;
  EvaluationResult r;  // starts at the origin; the target is 20 m above it
  const std::pair<Eigen::Vector3d, double> cases[] = {
      {{0, 0, 0}, 0.0},  {{0, 0, 10}, 10.0}, {{0, 0, 20}, 20.0},
      {{0, 0, -5}, 0.0}, {{3, 0, 16}, 15.0}, {{6, 0, 12}, 10.0}};
  for (const auto& [final, expected] : cases) {
    r.final_centre = final;
    EXPECT_NEAR(FitnessOf(r, options), expected, 1e-12) << final.transpose();
  }
}

TEST(EvaluationTest, TheBarrierContainerHoldsTheCreature) {
  // 4.2.2: the creature's centre of mass starts at the origin, inside the cup's open bottom. A
  // passive box pushed upwards (gravity reversed) rises until the cup's roof stops it at 5 m;
  // in open water it keeps rising.
  Genome box;
  box.root = 1;
  box.nodes = {Box(1, 0.5, 0.5, 0.5)};
  EvaluationOptions options;
  options.seconds = 6.0;
  options.environment = *Environment::Named("barrier");
  options.environment.gravity = -4.0;
  EXPECT_EQ(EnvironmentBoxes(options.environment).size(), 11u);
  const EvaluationResult trapped = Evaluate(box, options, 1);
  EXPECT_EQ(trapped.stop_reason, StopReason::kFinished) << trapped.stop_detail;
  EXPECT_NEAR(trapped.start_centre.norm(), 0.0, 1e-12);
  EXPECT_GT(trapped.final_centre.z(), 4.0);
  EXPECT_LT(trapped.final_centre.z(), 5.0 - 0.2 - 0.25 + 0.02);
  options.environment.barrier.reset();
  EXPECT_GT(Evaluate(box, options, 1).final_centre.z(), 5.0);
}

TEST(EvaluationTest, CreaturesStartingInsideTheWallsAreInvalid) {
  // Two chains of five 1 m boxes either side of a 0.6 m one reach 5.3 m from the centre, past
  // the cup's walls (their inner faces are 4.8 m out).
  Genome chain = Figure211(5);
  chain.nodes[1].size = {1.0, 0.3, 0.3};
  chain.connections[0].reflect = {true, false, false};
  EvaluationOptions options;
  options.seconds = 1.0;
  options.environment = *Environment::Named("barrier");
  const EvaluationResult r = Evaluate(chain, options, 1);
  EXPECT_EQ(r.stop_reason, StopReason::kInvalid);
  EXPECT_THAT(r.stop_detail, HasSubstr("walls"));
}

// The example creatures of examples/creatures under the default physics: the box stays, the
// wave swimmers (snake, eel), the reflected squid and the paddler swim (README's table).
TEST(EvaluationTest, ExampleCreaturesSwim) {
  struct Example {
    const char* file;
    double at_least;  // metres in 20 s
  };
  const Example examples[] = {
      {"snake.json", 8.0}, {"squid.json", 0.7}, {"eel_with_brain.json", 5.0},
      {"paddler.json", 10.0}};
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

// The measures of docs/data.md on creatures whose bodies and gaits are known: the snake's wave
// runs down its five joints, the paddler's two mirrored blades sweep and return, a hinge held at
// a constant torque is a rotor.
TEST(EvaluationTest, TheBodyAndGaitOfKnownCreaturesAreMeasured) {
  const auto load = [](const char* file) {
    auto genome = LoadGenomeFile(std::string(ERO_SOURCE_DIR) + "/examples/creatures/" + file);
    EXPECT_TRUE(genome.ok()) << genome.status().message();
    return *genome;
  };
  EvaluationOptions options;
  options.seconds = 30.0;
  const EvaluationResult snake = Evaluate(load("snake.json"), options, 0);
  EXPECT_EQ(snake.parts, 6);
  EXPECT_EQ(snake.driven_joints, 5);
  EXPECT_TRUE(snake.recursion);
  EXPECT_FALSE(snake.reflection);
  EXPECT_GE(snake.wave_joints, 4);
  EXPECT_LT(snake.max_turn, kRotorTurn);

  const EvaluationResult paddler = Evaluate(load("paddler.json"), options, 0);
  EXPECT_TRUE(paddler.reflection);
  EXPECT_FALSE(paddler.recursion);
  EXPECT_EQ(paddler.driven_joints, 2);
  EXPECT_EQ(paddler.wave_joints, 0);
  EXPECT_LT(paddler.max_turn, kRotorTurn);
  EXPECT_GT(paddler.max_gap, 0.0);
  EXPECT_LT(paddler.max_gap, options.watchdog.max_separation);

  Genome rotor = Flapper();
  rotor.nodes[1].network.neurons.clear();
  rotor.nodes[1].network.connections = {
      Wire(In(EndpointKind::kConstant), Out(EndpointKind::kEffector), 1.0)};
  options.physics.torque_per_mass = 4.0;
  options.physics.joint_limit = 0.0;  // free joints (Table 2.1 read without stops)
  options.physics.max_joint_speed = 0.0;
  const EvaluationResult spun = Evaluate(rotor, options, 0);
  ASSERT_EQ(spun.stop_reason, StopReason::kFinished) << spun.stop_detail;
  EXPECT_GT(spun.max_turn, kRotorTurn);
  EXPECT_EQ(spun.driven_joints, 1);
  EXPECT_EQ(spun.wave_joints, 0);

  // A motor's torque-speed line holds the same rotor under its speed: 3 rad/s, 30 s.
  options.physics.max_joint_speed = 3.0;
  const EvaluationResult slow = Evaluate(rotor, options, 0);
  ASSERT_EQ(slow.stop_reason, StopReason::kFinished) << slow.stop_detail;
  EXPECT_GT(slow.max_turn, kRotorTurn);
  EXPECT_LT(slow.max_turn, 3.0 * 30.0);
  EXPECT_LT(slow.max_turn, spun.max_turn);
  options.physics.max_joint_speed = 0.0;

  // The face-centre reading of the drag resists no box's turning about its own centre: the
  // same rotor turns farther.
  options.physics.spin_drag = 0.0;
  const EvaluationResult free_spin = Evaluate(rotor, options, 0);
  ASSERT_EQ(free_spin.stop_reason, StopReason::kFinished) << free_spin.stop_detail;
  EXPECT_GT(free_spin.max_turn, spun.max_turn);
  options.physics.spin_drag = 1.0;
  // ODE's finite rotation mode is another integration of the same rotor, as repeatable.
  options.physics.finite_rotation = true;
  const EvaluationResult finite = Evaluate(rotor, options, 0);
  EXPECT_NE(finite.max_turn, spun.max_turn);
  EXPECT_EQ(Evaluate(rotor, options, 0).max_turn, finite.max_turn);
  options.physics.finite_rotation = false;

  // With Sims's soft limits the same joint swings back: no rotor.
  options.physics.joint_limit = 1.0;
  options.physics.limit_spring = 10.0;
  const EvaluationResult held = Evaluate(rotor, options, 0);
  ASSERT_EQ(held.stop_reason, StopReason::kFinished) << held.stop_detail;
  EXPECT_GT(held.max_turn, 1.0) << "the limit is soft";
  EXPECT_LT(held.max_turn, 1.0 + 0.5);
}

}  // namespace
}  // namespace ero
