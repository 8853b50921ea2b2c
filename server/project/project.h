// One project's run, generation by generation: it turns the current population into
// evaluation tasks, takes their results in any order, and, once all are in, combines them
// (minimum over environments, 3.4), records the generation and lets evolution make the next.
// The scheduling shared by `ero run` (one process, local threads) and the server (remote
// workers): neither where nor in which order tasks run changes the outcome.
//
// Pure: no clocks, threads or files. Not thread-safe; one thread drives a Project.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "common/evaluation/evaluation_options.h"
#include "common/evaluation/evaluation_result.h"
#include "server/neat/evolution.h"
#include "server/project/project_spec.h"

namespace ero {

// The seed of an evaluation in environment `index`, from the individual's seed.
std::uint64_t TaskSeed(std::uint64_t individual_seed, std::size_t environment);
// Both of an individual's seeds for environment `index`: what every evaluation of it there
// uses (the project, `ero simulate`, `ero experiment`), so that fitness reproduces exactly.
EvaluationSeed TaskSeed(const EvaluationSeed& individual, std::size_t environment);

// One evaluation: an individual of the current generation in one environment.
struct Task {
  int generation = 0;
  int individual = 0;    // index into the current population
  int environment = 0;   // index into the evaluation plan
  EvaluationSeed seed;
};

// Eq. 4.1: the mean distance from `behaviour` to its k nearest neighbours in `archive` (all of
// them when there are fewer).
double Novelty(const Eigen::Vector3d& behaviour, const std::vector<Eigen::Vector3d>& archive,
               int k);

// What one individual scored in the generation just evaluated.
struct IndividualResult {
  double fitness = 0.0;                  // minimum over the environments (3.4)
  double novelty = 0.0;                  // Eq. 4.1, in novelty search
  double score = 0.0;                    // what selection used: fitness or novelty
  Eigen::Vector3d behaviour = Eigen::Vector3d::Zero();  // displacement of the centre of mass
  EvaluationSeed seed;                   // its evaluation seeds (per environment: TaskSeed)
  std::vector<EvaluationResult> evaluations;  // one per environment
};

// The evaluation that set an individual's fitness (the first of the lowest): its stop reason
// is the individual's.
const EvaluationResult& WorstEvaluation(const std::vector<EvaluationResult>& evaluations);
const EvaluationResult& WorstEvaluation(const IndividualResult& result);

// A finished generation, for the results folder and the progress line.
struct GenerationRecord {
  int generation = 0;
  std::vector<Individual> population;    // as evaluated
  std::vector<IndividualResult> results; // aligned with `population`
  std::vector<SpeciesReport> species;    // with the allocation for the next generation
  double threshold = 0.0;                // the compatibility threshold the population was split with
  int best = 0;                          // index of the fittest individual
  double best_fitness = 0.0;
  // 4.3's "maximum fitness": the best fitness found in this generation or any before it.
  double best_so_far = 0.0;
  double mean_fitness = 0.0;
  int evaluations = 0;     // results, the elites' carried over included
  int carried = 0;         // ... of which carried over (not evaluated this generation)
  int invalid = 0;         // individuals whose worst evaluation failed the validity test
  int watchdog_stops = 0;  // ... was stopped by the watchdog
  int failed = 0;          // evaluations given up by the scheduler (StopReason::kFailed)
  // 4.3.1: 1 m cubes holding the behaviour of at least one individual so far, this run. The
  // cubes are centred on the start, so a creature that stays put is in the start's own cube
  // however its rounding falls.
  int coverage = 0;
  bool novelty = false;    // whether selection used novelty this generation
  int archive_size = 0;    // the novelty archive after this generation
};

// What a Project keeps from one generation to the next besides its evolution's state. It is
// the Project's member itself, so a checkpoint (ProjectState) cannot miss a field of it.
struct SearchState {
  bool finished = false;                  // the last generation has been finished
  std::vector<Eigen::Vector3d> archive;   // novelty search's past behaviours (4.1)
  std::set<std::array<long, 3>> visited;  // cells of the behaviour space seen (4.3.1)
  double best_so_far = 0.0;               // the best fitness of every generation finished so far
};

// A result of the current generation carried over from an elite's parent (CarryElites).
struct CarriedResult {
  int individual = 0;
  int environment = 0;
  EvaluationResult result;
};

// Everything a Project holds between two generations besides its options (checkpoints).
struct ProjectState : SearchState {
  EvolutionState evolution;
  std::vector<CarriedResult> carried;  // the current generation's, not evaluated again
};

class Project {
 public:
  explicit Project(ProjectOptions options);
  // Continues from the State() of a Project with the same options, taken between generations.
  Project(ProjectOptions options, ProjectState state);

  ProjectState State() const;

  const ProjectOptions& options() const { return options_; }
  int generation() const { return evolution_.generation(); }
  // True once the last generation has been finished.
  bool finished() const { return search_.finished; }
  // Whether the current generation is the last (FinishGeneration makes no next one).
  bool last_generation() const { return evolution_.generation() + 1 >= options_.generations; }
  const Evolution& evolution() const { return evolution_; }

  // Every task of the current generation, in a fixed order: but those whose results an elite
  // carried over (ProjectOptions::carry_elites).
  std::vector<Task> Tasks() const;
  // The genome a task evaluates.
  const Genome& GenomeOf(const Task& task) const;
  // The evaluation seeds of an individual. The physics seed follows from the project seed
  // alone, so without learning a genome's fitness is a function of the genome: an elite copied
  // into the next generation scores what it scored before. Learning's stream is the
  // individual's own (3.2: the thesis never resets it between evaluations). Neither depends on
  // the order or the place of evaluation.
  EvaluationSeed SeedOf(const Individual& individual) const;
  const std::vector<Eigen::Vector3d>& archive() const { return search_.archive; }

  // Takes the result of one of Tasks(). A result for another generation, for a task that does
  // not exist, a second result for the same task, or a fitness that is not a finite number
  // >= 0 is ignored; returns whether the result was taken.
  bool Record(const Task& task, EvaluationResult result);
  // The results recorded so far in the current generation: (individual, environment, result).
  struct Recorded {
    int individual = 0;
    int environment = 0;
    EvaluationResult result;
  };
  std::vector<Recorded> RecordedResults() const;
  bool GenerationComplete() const;

  // Once GenerationComplete(): records the generation, then replaces it with the next unless
  // it was the last. With kLater the next generation's speciation is left to Speciate(), to
  // be done while it is evaluated: its tasks (Tasks, GenomeOf) and its results (Record) do not
  // depend on it; State() and the next FinishGeneration need it done.
  // `ready`, when given, is called with each individual of the next generation and its tasks
  // (as Tasks() will list them) as soon as the individual is made, while the rest are: on
  // another thread, in order, before FinishGeneration returns (a server queues the tasks then;
  // their results wait until it has returned: Record them after).
  enum class Speciation { kNow, kLater };
  using ChildReady =
      std::function<void(int individual, const Individual& child, std::vector<Task> tasks)>;
  GenerationRecord FinishGeneration(Speciation speciation = Speciation::kNow,
                                    const ChildReady& ready = {});
  void Speciate() { evolution_.Speciate(); }
  bool speciation_pending() const { return evolution_.speciation_pending(); }

 private:
  // The results of the elites of the generation just made, from `record` (their parents').
  void CarryElites(const GenerationRecord& record);
  // Reproduce's `ready` for FinishGeneration's: each child with its tasks, made from `record`
  // (the generation replaced, still the evolution's population).
  IndividualReady WithTasks(const ChildReady& ready, const GenerationRecord& record) const;
  // The parent's results `child` carries over from `record`, the generation before (whose
  // population is `parents`, `index` its index by id), or none: evaluated.
  const IndividualResult* CarriedFrom(const Individual& child, const GenerationRecord& record,
                                      const std::vector<Individual>& parents,
                                      const std::unordered_map<std::uint64_t, std::size_t>& index) const;
  // A result of the current generation into its empty slot, if it fits one (as Record's);
  // Carry also counts it as carried over.
  bool Take(int individual, int environment, EvaluationResult result);
  void Carry(int individual, int environment, EvaluationResult result);

  ProjectOptions options_;
  Evolution evolution_;
  // Per individual, per environment.
  std::vector<std::vector<std::optional<EvaluationResult>>> results_;
  int missing_ = 0;
  std::vector<std::pair<int, int>> carried_;  // (individual, environment) of those carried over
  SearchState search_;
  void ResetResults();
};

}  // namespace ero
