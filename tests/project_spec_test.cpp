#include "common/spec/spec_text.h"
#include "server/project/project_spec.h"

#include <filesystem>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ero {
namespace {

using ::testing::HasSubstr;

ProjectOptions FromText(const std::string& text) {
  StatusOr<v1::ProjectSpec> spec = ParseSpec(text);
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  StatusOr<ProjectOptions> options = ProjectFromSpec(*spec);
  EXPECT_TRUE(options.ok()) << options.status().message();
  return *options;
}

std::string Error(const std::string& text) {
  StatusOr<v1::ProjectSpec> spec = ParseSpec(text);
  if (!spec.ok()) return spec.status().message();
  StatusOr<ProjectOptions> options = ProjectFromSpec(*spec);
  EXPECT_FALSE(options.ok()) << text;
  return options.ok() ? "" : options.status().message();
}

TEST(ProjectSpecTest, AnEmptySpecMeansTheThesisDefaults) {
  const ProjectOptions o = FromText("");
  EXPECT_EQ(o.evolution.population_size, 300);
  EXPECT_EQ(o.generations, 150);
  EXPECT_EQ(o.evolution.algorithm, Algorithm::kHierarchicalNeat);
  EXPECT_EQ(o.evolution.initial, InitialPopulation::kMinimal);  // 2.4.2, 4.2.3
  EXPECT_EQ(o.evaluation.base.seconds, 60.0);
  ASSERT_EQ(o.evaluation.environments.size(), 1u);
  EXPECT_EQ(o.evaluation.environments[0].name, "water");
  const SpeciationParameters& s = o.evolution.neat.speciation;  // Table 2.3
  EXPECT_EQ(s.interspecies_probability, 0.1);
  EXPECT_EQ(s.mutation_only_fraction, 0.25);
  EXPECT_EQ(s.mutation_after_recombination, 0.8);
  EXPECT_EQ(s.max_stagnation, 15);
  EXPECT_EQ(s.youth_age, 10);
  EXPECT_EQ(s.youth_bonus, 1.5);
  EXPECT_EQ(s.initial_threshold, 0.5);
  EXPECT_TRUE(s.dynamic_threshold);
  EXPECT_EQ(s.desired_species, 10);
  EXPECT_EQ(o.evolution.neat.morphology_mutation.structure_amount, 5.0);  // Table A.2
  EXPECT_EQ(o.evolution.neat.network_mutation.weight_mutation_probability, 0.3);  // Table A.4
  EXPECT_EQ(o.evolution.neat.network.saturation, 0.6);  // Table A.3
  EXPECT_EQ(o.evolution.neat.creature.terminal_probability, 0.2);  // Table A.1
}

TEST(ProjectSpecTest, TextFormatAndJsonWithComments) {
  const ProjectOptions text = FromText(R"(
    # a comment
    name: "demo"
    population_size: 40   # another
    algorithm: STANDARD_GA
    evaluation { seconds: 20 environments { name: "sea-floor" } environments { name: "water" } }
    speciation { youth_bonus: 2 }
    network_mutation { functions: [SIGMOID, OSC_WAVE] }
  )");
  EXPECT_EQ(text.name, "demo");
  EXPECT_EQ(text.evolution.population_size, 40);
  EXPECT_EQ(text.evolution.algorithm, Algorithm::kStandardGa);
  EXPECT_EQ(text.evaluation.base.seconds, 20.0);
  ASSERT_EQ(text.evaluation.environments.size(), 2u);
  EXPECT_EQ(text.evaluation.environments[0].gravity, 2.0);  // the sea floor's (3.4)
  EXPECT_TRUE(text.evaluation.environments[0].floor);
  EXPECT_EQ(text.evolution.neat.speciation.youth_bonus, 2.0);
  EXPECT_EQ(text.evolution.neat.network_mutation.functions.size(), 2u);

  const ProjectOptions commented = FromText("// JSON may begin with a comment\n{\"generations\": 3}");
  EXPECT_EQ(commented.generations, 3);
  const ProjectOptions json = FromText(R"({
    // a comment
    "population_size": 40, /* and another */
    "evaluation": {"environments": [{"name": "low-viscosity"}]}
  })");
  EXPECT_EQ(json.evolution.population_size, 40);
  EXPECT_EQ(json.evaluation.environments[0].drag_factor, 0.5);
}

// Issue 13: the top level and the search are bound from one table like the nested messages, and
// integer ranges print in full.
TEST(ProjectSpecTest, TopLevelAndSearchRangesComeFromTheTable) {
  EXPECT_EQ(Error("generations: 0"), "generations: must be in [1, 1000000], got 0");
  EXPECT_EQ(Error("validity_attempts: 5000"), "validity_attempts: must be in [1, 1000], got 5000");
  EXPECT_EQ(Error("search { objective: NOVELTY novelty_k: 0 }"),
            "search.novelty_k: must be in [1, 1000], got 0");
  EXPECT_EQ(Error("search { archive_limit: -1 }"),
            "search.archive_limit: must be in [0, 10000000], got -1");
  EXPECT_EQ(Error("speciation { max_stagnation: -1 }"),
            "speciation.max_stagnation: must be in [0, 1000000], got -1");
  // And written back from the same table.
  v1::ProjectSpec spec = *ParseSpec("population_size: 7 generations: 9 validity_attempts: 3 "
                                    "search { novelty_k: 4 archive_limit: 50 }");
  const v1::ProjectSpec back = SpecFromProject(*ProjectFromSpec(spec));
  EXPECT_EQ(back.population_size(), 7u);
  EXPECT_EQ(back.generations(), 9u);
  EXPECT_EQ(back.validity_attempts(), 3u);
  EXPECT_EQ(back.search().novelty_k(), 4);
  EXPECT_EQ(back.search().archive_limit(), 50);
}

TEST(ProjectSpecTest, ErrorsNameTheField) {
  EXPECT_THAT(Error("populaton_size: 3"), HasSubstr("populaton_size"));
  EXPECT_THAT(Error("population_size: 1"), HasSubstr("population_size: must be in [2, 100000]"));
  EXPECT_THAT(Error("speciation { youth_bonus: -1 }"), HasSubstr("speciation.youth_bonus"));
  EXPECT_THAT(Error("evaluation { physics { drag: -2 } }"),
              HasSubstr("evaluation.physics.drag: must be in"));
  // Issue 12: the range said is the field's own, and a huge integer is not wrapped.
  EXPECT_THAT(Error("evaluation { physics { drag: nan } }"),
              HasSubstr("evaluation.physics.drag: must be in [0, 1e+06], got nan"));
  EXPECT_THAT(Error("evaluation { physics { steps_per_second: 2147483647 } }"),
              HasSubstr("must be in [1, 1000], got 2147483647"));
  EXPECT_THAT(Error("evaluation { seconds: 0.001 }"), HasSubstr("evaluation.seconds"));
  EXPECT_THAT(Error("evaluation { environments { name: \"lava\" } }"),
              HasSubstr("evaluation.environments[0].name: unknown environment 'lava'"));
  EXPECT_THAT(Error("evaluation { environments { name: \"water\" drag_factor: -1 } }"),
              HasSubstr("evaluation.environments[0].drag_factor"));
  EXPECT_THAT(Error("creature_generation { min_side: 0.9 max_side: 0.5 }"),
              HasSubstr("creature_generation.min_side"));
  EXPECT_THAT(Error("evaluation { watchdog { oscillation_window: 100 } }"),
              HasSubstr("evaluation.watchdog.oscillation_window"));
  EXPECT_THAT(Error("speciation { bogus: 1 }"), HasSubstr("bogus"));
  EXPECT_THAT(Error("{\"speciation\": {\"bogus\": 1}}"), HasSubstr("bogus"));
  EXPECT_THAT(Error("population_size: \"many\""), HasSubstr("line 1"));
  EXPECT_THAT(Error("name: \"a/b\""), HasSubstr("name"));
  EXPECT_THAT(Error("name: \"..\""), HasSubstr("name"));
  EXPECT_THAT(Error("speciation { initial_threshold: 0 }"),
              HasSubstr("speciation.initial_threshold"));
  EXPECT_THAT(Error("distance { w_p: 0 w_m: 0 w_c: 0 }"), HasSubstr("distance.w_p"));
  EXPECT_THAT(Error("distance { network_n_max: 0 }"), HasSubstr("distance.network_n_max"));
  EXPECT_THAT(Error("limits { max_neurons: 100000 }"), HasSubstr("limits.max_neurons"));
}

TEST(ProjectSpecTest, LearningNoveltyAndTheBarrier) {
  const ProjectOptions o = FromText(R"(
    evaluation {
      seconds: 48
      fitness: TARGET
      learning { enabled: true }
      environments { name: "barrier" barrier { wall: 0.5 container { x: 30 y: 30 z: 40 } } }
    }
    search { objective: NOVELTY switch_to_fitness_at: 60 }
  )");
  EXPECT_TRUE(o.evaluation.base.learning.enabled);
  EXPECT_EQ(o.evaluation.base.learning.steps, 8);          // 3.3
  EXPECT_EQ(o.evaluation.base.learning.step_seconds, 2.0);  // 3.3
  EXPECT_EQ(o.evaluation.base.learning.adjustment, 0.05);   // 3.4.1
  EXPECT_EQ(o.evaluation.base.fitness, FitnessMeasure::kTarget);
  ASSERT_TRUE(o.evaluation.environments[0].barrier);
  EXPECT_EQ(o.evaluation.environments[0].barrier->wall, 0.5);
  EXPECT_EQ(o.evaluation.environments[0].barrier->container.z(), 40.0);
  EXPECT_EQ(o.evaluation.environments[0].barrier->barrier.x(), 10.0);  // Fig. 4.1
  EXPECT_TRUE(o.search.novelty);
  EXPECT_EQ(o.search.k, 15);             // 4.2.3
  EXPECT_EQ(o.search.threshold, 0.1);    // 4.2.3
  EXPECT_EQ(o.search.archive_limit, 0);  // 4.2.3: unlimited
  EXPECT_EQ(o.search.switch_generation, 60);
  EXPECT_THAT(Error("evaluation { fitness: TARGET }"), HasSubstr("needs an environment with a target"));
  EXPECT_THAT(Error("search { switch_to_fitness_at: 3 }"), HasSubstr("needs objective NOVELTY"));
  EXPECT_THAT(Error("evaluation { environments { name: \"water\" barrier { wall: 1 } } }"),
              HasSubstr("only the barrier environment has one"));
  EXPECT_THAT(Error("evaluation { learning { steps: -1 } }"), HasSubstr("evaluation.learning.steps"));
}

TEST(ProjectSpecTest, TheSpecAsRunRoundTrips) {
  ProjectOptions o = FromText(
      "name: \"x\" seed: 7 evaluation { environments { name: \"sea-floor\" } environments "
      "{ name: \"barrier\" } learning { enabled: true } } search { objective: NOVELTY "
      "switch_to_fitness_at: 5 }");
  o.evolution.neat.distance.w_c = 3.0;
  const v1::ProjectSpec complete = SpecFromProject(o);
  const StatusOr<ProjectOptions> back = ProjectFromSpec(complete);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(SpecToText(SpecFromProject(*back)), SpecToText(complete));
  EXPECT_EQ(back->seed, 7u);
  EXPECT_EQ(back->evolution.neat.distance.w_c, 3.0);
  // And the text itself parses back to the same message.
  const StatusOr<v1::ProjectSpec> reparsed = ParseSpec(SpecToText(complete));
  ASSERT_TRUE(reparsed.ok());
  EXPECT_EQ(SpecToText(*reparsed), SpecToText(complete));
}

// Every experiment of the thesis as a file (examples/thesis), each what its name says.
TEST(ProjectSpecTest, TheThesisExperimentsLoad) {
  int count = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(ERO_SOURCE_DIR) + "/examples/thesis")) {
    if (entry.path().extension() != ".txtpb") continue;
    ++count;
    const std::string name = entry.path().stem().string();
    SCOPED_TRACE(name);
    const StatusOr<v1::ProjectSpec> spec = LoadSpecFile(entry.path());
    ASSERT_TRUE(spec.ok()) << spec.status().message();
    const StatusOr<ProjectOptions> o = ProjectFromSpec(*spec);
    ASSERT_TRUE(o.ok()) << o.status().message();
    EXPECT_EQ(o->name, name);
    EXPECT_EQ(o->evolution.population_size, 300);
    const auto has = [&](const char* part) { return name.find(part) != std::string::npos; };
    std::vector<std::string> environments;
    for (const Environment& e : o->evaluation.environments) environments.push_back(e.name);
    if (has("ch3_")) {
      EXPECT_EQ(o->generations, 200);
      EXPECT_EQ(o->evaluation.base.seconds, 48.0);
      EXPECT_EQ(o->evaluation.base.fitness, FitnessMeasure::kSpeed);
      EXPECT_EQ(o->evaluation.base.learning.enabled, !has("no_learning"));
      std::vector<std::string> expected;
      if (has("water")) expected.push_back("water");
      if (has("seafloor")) expected.push_back("sea-floor");
      if (has("lowvisc")) expected.push_back("low-viscosity");
      EXPECT_EQ(environments, expected);
    } else {
      EXPECT_EQ(o->generations, 150);
      EXPECT_EQ(o->evaluation.base.seconds, 60.0);
      EXPECT_EQ(o->evolution.initial, InitialPopulation::kMinimal);
      EXPECT_FALSE(o->evaluation.base.learning.enabled);
      EXPECT_EQ(environments, std::vector<std::string>{has("barrier") ? "barrier" : "water"});
      EXPECT_EQ(o->evaluation.base.fitness,
                has("barrier") ? FitnessMeasure::kTarget : FitnessMeasure::kDistance);
      EXPECT_EQ(o->evolution.algorithm,
                has("random") ? Algorithm::kRandomSearch : Algorithm::kHierarchicalNeat);
      EXPECT_EQ(o->search.novelty, has("novelty") || has("switch"));
      for (int g : {20, 40, 60, 80}) {
        if (has(("switch_" + std::to_string(g)).c_str())) {
          EXPECT_EQ(o->search.switch_generation, g);
        }
      }
      if (!has("switch")) {
        EXPECT_EQ(o->search.switch_generation, -1);
      }
    }
  }
  EXPECT_EQ(count, 18);  // 8 of chapter 3, 10 of chapter 4
}

}  // namespace
}  // namespace ero
