#include "server/project/project.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <unordered_map>

#include "common/random/seed.h"

namespace ero {
namespace {

constexpr std::uint64_t kEvaluationStream = 0xe7a1;
constexpr std::uint64_t kLearningStream = 0x1ea4;

// The record's individuals stopped by the validity test or the watchdog (by their worst
// evaluation), and its evaluations given up.
void CountStops(GenerationRecord& record) {
  for (const IndividualResult& r : record.results) {
    const StopReason reason = WorstEvaluation(r).stop_reason;
    record.invalid += reason == StopReason::kInvalid;
    record.watchdog_stops += reason != StopReason::kInvalid && reason != StopReason::kFinished;
    for (const EvaluationResult& e : r.evaluations) record.failed += e.stop_reason == StopReason::kFailed;
  }
}

}  // namespace

std::uint64_t TaskSeed(std::uint64_t individual_seed, std::size_t environment) {
  return DeriveSeed(individual_seed, {environment});
}

EvaluationSeed TaskSeed(const EvaluationSeed& individual, std::size_t environment) {
  return EvaluationSeed(TaskSeed(individual.physics, environment),
                        TaskSeed(individual.learning, environment));
}

Project::Project(ProjectOptions options)
    : options_(std::move(options)), evolution_(options_.evolution, options_.seed) {
  // The archive starts with the start itself: staying put is the first behaviour known.
  if (options_.search.novelty) search_.archive.push_back(Eigen::Vector3d::Zero());
  ResetResults();
}

Project::Project(ProjectOptions options, ProjectState state)
    : options_(std::move(options)),
      evolution_(options_.evolution, options_.seed, std::move(state.evolution)),
      search_(std::move(static_cast<SearchState&>(state))) {
  ResetResults();
  // (One that does not fit this generation, from a damaged checkpoint, is evaluated instead.)
  for (CarriedResult& c : state.carried) Carry(c.individual, c.environment, std::move(c.result));
}

ProjectState Project::State() const {
  ProjectState state;
  static_cast<SearchState&>(state) = search_;
  state.evolution = evolution_.State();
  for (const auto& [i, e] : carried_) state.carried.push_back({i, e, *results_[i][e]});
  return state;
}

void Project::ResetResults() {
  const std::size_t environments = options_.evaluation.environments.size();
  results_.assign(evolution_.population().size(),
                  std::vector<std::optional<EvaluationResult>>(environments));
  missing_ = static_cast<int>(evolution_.population().size() * environments);
  carried_.clear();
}

double Novelty(const Eigen::Vector3d& behaviour, const std::vector<Eigen::Vector3d>& archive,
               int k) {
  if (archive.empty() || k <= 0) return 0.0;
  thread_local std::vector<double> distances;
  distances.clear();
  for (const Eigen::Vector3d& other : archive) distances.push_back((behaviour - other).norm());
  const std::size_t nearest = std::min<std::size_t>(static_cast<std::size_t>(k), distances.size());
  std::nth_element(distances.begin(), distances.begin() + (nearest - 1), distances.end());
  double sum = 0.0;
  for (std::size_t i = 0; i < nearest; ++i) sum += distances[i];
  return sum / static_cast<double>(nearest);
}

const EvaluationResult& WorstEvaluation(const std::vector<EvaluationResult>& evaluations) {
  const EvaluationResult* worst = &evaluations.front();
  for (const EvaluationResult& e : evaluations) {
    if (e.fitness < worst->fitness) worst = &e;
  }
  return *worst;
}

const EvaluationResult& WorstEvaluation(const IndividualResult& result) {
  return WorstEvaluation(result.evaluations);
}

EvaluationSeed Project::SeedOf(const Individual& individual) const {
  return EvaluationSeed(DeriveSeed(options_.seed, {kEvaluationStream}),
                        DeriveSeed(options_.seed, {kLearningStream, individual.id}));
}

std::vector<Task> Project::Tasks() const {
  std::vector<Task> tasks;
  const auto& population = evolution_.population();
  for (std::size_t i = 0; i < population.size(); ++i) {
    const EvaluationSeed seed = SeedOf(population[i]);
    for (std::size_t e = 0; e < options_.evaluation.environments.size(); ++e) {
      if (results_[i][e]) continue;  // carried over
      tasks.push_back(Task{evolution_.generation(), static_cast<int>(i), static_cast<int>(e),
                           TaskSeed(seed, e)});
    }
  }
  return tasks;
}

const Genome& Project::GenomeOf(const Task& task) const {
  return evolution_.population()[task.individual].genome;
}

bool Project::Record(const Task& task, EvaluationResult result) {
  if (search_.finished || task.generation != evolution_.generation()) return false;
  return Take(task.individual, task.environment, std::move(result));
}

bool Project::Take(int individual, int environment, EvaluationResult result) {
  if (individual < 0 || individual >= static_cast<int>(results_.size()) || environment < 0 ||
      environment >= static_cast<int>(results_[individual].size()) ||
      !std::isfinite(result.fitness) || result.fitness < 0.0) {
    return false;
  }
  auto& slot = results_[individual][environment];
  if (slot) return false;
  slot = std::move(result);
  --missing_;
  return true;
}

void Project::Carry(int individual, int environment, EvaluationResult result) {
  if (!search_.finished && Take(individual, environment, std::move(result))) {
    carried_.emplace_back(individual, environment);
  }
}

bool Project::GenerationComplete() const { return missing_ == 0; }

std::vector<Project::Recorded> Project::RecordedResults() const {
  std::vector<Recorded> out;
  for (std::size_t i = 0; i < results_.size(); ++i) {
    for (std::size_t e = 0; e < results_[i].size(); ++e) {
      if (results_[i][e]) out.push_back({static_cast<int>(i), static_cast<int>(e), *results_[i][e]});
    }
  }
  return out;
}

GenerationRecord Project::FinishGeneration(Speciation speciation, const ChildReady& ready) {
  assert(GenerationComplete());
  evolution_.Speciate();  // (one left pending: this generation's species are read below)
  GenerationRecord record;
  record.generation = evolution_.generation();
  // (The population goes into the record when the next one replaces it, or as a copy.)
  const std::vector<Individual>& population = evolution_.population();
  record.threshold = evolution_.split_threshold();
  const std::size_t n = population.size();
  std::vector<double> fitness(n);
  for (std::size_t i = 0; i < n; ++i) {
    IndividualResult r;
    r.seed = SeedOf(population[i]);
    for (auto& e : results_[i]) r.evaluations.push_back(std::move(*e));
    // 3.4: an individual must do well in every environment: the minimum counts. The behaviour
    // (4.1) is the displacement in the first environment; a creature the watchdog stopped or
    // the validity test refused stays at the start, so that novelty never rewards a blow-up.
    const EvaluationResult& first = r.evaluations[0];
    r.fitness = first.fitness;
    for (const EvaluationResult& e : r.evaluations) r.fitness = std::min(r.fitness, e.fitness);
    if (first.stop_reason == StopReason::kFinished) {
      r.behaviour = first.final_centre - first.start_centre;
    }
    search_.visited.insert({std::lround(r.behaviour.x()), std::lround(r.behaviour.y()),
                     std::lround(r.behaviour.z())});
    fitness[i] = r.fitness;
    record.results.push_back(std::move(r));
    record.evaluations += static_cast<int>(record.results.back().evaluations.size());
  }
  record.carried = static_cast<int>(carried_.size());
  record.coverage = static_cast<int>(search_.visited.size());
  // 4.1: novelty, individual by individual against the archive, which takes the novel ones
  // (Algorithm 4.1.1); selection uses it until the switch to fitness (4.3.2).
  const SearchOptions& search = options_.search;
  record.novelty = search.novelty &&
                   (search.switch_generation < 0 || record.generation < search.switch_generation);
  std::vector<double> scores = fitness;
  if (search.novelty) {
    for (std::size_t i = 0; i < n; ++i) {
      IndividualResult& r = record.results[i];
      r.novelty = Novelty(r.behaviour, search_.archive, search.k);
      if (r.novelty > search.threshold) {
        search_.archive.push_back(r.behaviour);
        if (search.archive_limit > 0 &&
            search_.archive.size() > static_cast<std::size_t>(search.archive_limit)) {
          search_.archive.erase(search_.archive.begin());
        }
      }
      if (record.novelty) scores[i] = r.novelty;
    }
  }
  for (std::size_t i = 0; i < n; ++i) record.results[i].score = scores[i];
  record.archive_size = static_cast<int>(search_.archive.size());
  CountStops(record);
  record.best = static_cast<int>(std::max_element(fitness.begin(), fitness.end()) - fitness.begin());
  record.best_fitness = fitness[record.best];
  search_.best_so_far = std::max(search_.best_so_far, record.best_fitness);
  record.best_so_far = search_.best_so_far;
  for (double f : fitness) record.mean_fitness += f / static_cast<double>(n);

  const bool last = last_generation();
  if (last) {
    // The final population stays; report the species as they are, without an allocation (the
    // results folder computes their fitness from the individuals).
    for (const Species& s : evolution_.species()) {
      record.species.push_back(
          SpeciesReport{s.id, static_cast<int>(s.members.size()), s.age, s.stagnation, 0, 0});
    }
    search_.finished = true;
    record.population = population;
  } else {
    // Each child handed on with its tasks while the rest are made.
    record.species = evolution_.Reproduce(scores, &record.population,
                                          ready ? WithTasks(ready, record) : IndividualReady{});
    if (speciation == Speciation::kNow) evolution_.Speciate();
  }
  ResetResults();
  if (!last) CarryElites(record);
  return record;
}

void Project::CarryElites(const GenerationRecord& record) {
  if (!CarriesElites(options_)) return;
  std::unordered_map<std::uint64_t, std::size_t> index;  // id -> index in the record
  for (std::size_t k = 0; k < record.population.size(); ++k) index[record.population[k].id] = k;
  const std::vector<Individual>& population = evolution_.population();
  for (std::size_t i = 0; i < population.size(); ++i) {
    const IndividualResult* carried = CarriedFrom(population[i], record, record.population, index);
    if (!carried) continue;
    for (std::size_t e = 0; e < carried->evaluations.size(); ++e) {
      Carry(static_cast<int>(i), static_cast<int>(e), carried->evaluations[e]);
    }
  }
}

IndividualReady Project::WithTasks(const ChildReady& ready, const GenerationRecord& record) const {
  std::unordered_map<std::uint64_t, std::size_t> index;  // the generation replaced, by id
  const std::vector<Individual>& parents = evolution_.population();
  for (std::size_t k = 0; k < parents.size(); ++k) index[parents[k].id] = k;
  // On the brood's thread: what this reads stays as it is until Reproduce returns (the
  // evolution's population is the generation replaced until then).
  return [this, &ready, &record, index = std::move(index)](std::size_t k, const Individual& child) {
    std::vector<Task> tasks;
    if (!CarriedFrom(child, record, evolution_.population(), index)) {
      const EvaluationSeed seed = SeedOf(child);
      for (std::size_t e = 0; e < options_.evaluation.environments.size(); ++e) {
        tasks.push_back(Task{record.generation + 1, static_cast<int>(k), static_cast<int>(e),
                             TaskSeed(seed, e)});
      }
    }
    ready(static_cast<int>(k), child, std::move(tasks));
  };
}

const IndividualResult* Project::CarriedFrom(
    const Individual& child, const GenerationRecord& record, const std::vector<Individual>& parents,
    const std::unordered_map<std::uint64_t, std::size_t>& index) const {
  if (!CarriesElites(options_) || child.origin != Origin::kElite) return nullptr;
  const auto it = index.find(child.parents[0]);
  if (it == index.end() || parents[it->second].genome != child.genome) return nullptr;
  const IndividualResult& theirs = record.results[it->second];
  if (theirs.evaluations.size() != options_.evaluation.environments.size()) return nullptr;
  // A result the scheduler gave up on (every attempt lost) is a stand-in: evaluated again.
  const auto given_up = [](const EvaluationResult& r) {
    return r.stop_reason == StopReason::kFailed;
  };
  if (std::any_of(theirs.evaluations.begin(), theirs.evaluations.end(), given_up)) return nullptr;
  return &theirs;
}

}  // namespace ero
