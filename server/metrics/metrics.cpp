#include "server/metrics/metrics.h"

#include <prometheus/collectable.h>
#include <prometheus/exposer.h>
#include <prometheus/metric_family.h>
#include <prometheus/text_serializer.h>

#include <array>
#include <deque>
#include <iterator>
#include <exception>
#include <limits>
#include <fmt/format.h>

#include "common/rpc/project_state.h"
#include "common/rpc/task_codec.h"
#include "common/rpc/version.h"

namespace ero {
namespace {

using prometheus::ClientMetric;
using prometheus::MetricFamily;
using prometheus::MetricType;
using Labels = std::vector<ClientMetric::Label>;

// Generation durations, seconds: from a quick test's to a long evaluation's on a small pool.
constexpr std::array kGenerationBuckets = {0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0,
                                           60.0, 120.0, 300.0, 600.0, 1800.0, 3600.0};

MetricFamily Family(std::string name, std::string help, MetricType type) {
  MetricFamily f;
  f.name = std::move(name);
  f.help = std::move(help);
  f.type = type;
  return f;
}

void Add(MetricFamily& f, double value, Labels labels = {}) {
  ClientMetric m;
  m.label = std::move(labels);
  if (f.type == MetricType::Counter) {
    m.counter.value = value;
  } else {
    m.gauge.value = value;
  }
  f.metric.push_back(std::move(m));
}

Labels ProjectLabels(const v1::ProjectStatus& p) {
  return {{"project", std::to_string(p.id())}, {"name", p.name()}};
}

// The families of one scrape; push_back keeps references to those already made.
class Families {
 public:
  MetricFamily& Make(std::string name, std::string help, MetricType type) {
    out_.push_back(Family(std::move(name), std::move(help), type));
    return out_.back();
  }
  std::vector<MetricFamily> Take() {
    return {std::make_move_iterator(out_.begin()), std::make_move_iterator(out_.end())};
  }

 private:
  std::deque<MetricFamily> out_;
};

// The build and the scheduler's counters, over all projects since the server started.
void CollectCounters(const Scheduler& scheduler, Families& families) {
  Add(families.Make("ero_build_info", "The server's release, git commit and protocol",
                    MetricType::Gauge),
      1,
      {{"version", std::string(ReleaseVersion())},
       {"commit", std::string(GitCommit())},
       {"protocol", std::to_string(kProtocolVersion)}});
  const Scheduler::Counters c = scheduler.counters();
  const std::pair<const char*, std::pair<long, const char*>> counters[] = {
      {"ero_tasks_leased_total",
       {c.leased,
        "Tasks handed to workers, retries included (backup copies: "
        "ero_tasks_duplicated_total)"}},
      {"ero_results_accepted_total",
       {c.accepted,
        "Results taken from workers (tasks completed; replays, checks and second opinions "
        "included)"}},
      {"ero_checks_total",
       {c.checks, "Integration checks of generations' bests answered by workers"}},
      {"ero_lease_calls_total",
       {c.lease_calls, "Lease calls of workers (each may carry several tasks)"}},
      {"ero_submit_calls_total",
       {c.submit_calls, "Result submissions of workers (each may carry several results)"}},
      {"ero_tasks_expired_total",
       {c.expired, "Leases that ran out: their tasks were queued again"}},
      {"ero_tasks_suspected_total",
       {c.suspects,
        "Tasks lost together with others of one worker: not charged an attempt, "
        "evaluated alone from then on"}},
      {"ero_tasks_failed_total",
       {c.failed, "Tasks given up after every attempt was lost (recorded with fitness 0)"}},
      {"ero_tasks_duplicated_total",
       {c.backups, "Backup copies of straggling tasks handed to idle workers"}},
      {"ero_tasks_handed_over_total",
       {c.handed_over,
        "Tasks waiting on one worker taken over by an idle one at a generation's end"}},
      {"ero_results_ignored_total",
       {c.ignored, "Results not applied: their task was done already (a backup's twin) or gone"}},
      {"ero_results_refused_total",
       {c.refused, "Results refused: never leased to the worker, or not an evaluation's"}},
      {"ero_results_disagreed_total",
       {c.disagreements, "With --verify-results: results that differed from another worker's"}},
  };
  for (const auto& [name, value] : counters) {
    Add(families.Make(name, value.second, MetricType::Counter), static_cast<double>(value.first));
  }
  Add(families.Make("ero_generation_boundaries_total",
                    "Generations followed by another: the boundaries timed below",
                    MetricType::Counter),
      static_cast<double>(c.boundaries));
  Add(families.Make("ero_generation_boundary_seconds_total",
                    "From a generation's last result to the next generation's first task "
                    "queued (novelty, the reproduction up to its first child): what the workers "
                    "wait for",
                    MetricType::Counter),
      c.boundary_seconds);
  Add(families.Make("ero_checkpoint_write_seconds_total",
                    "Writing generations' rows, the next generation's speciation and the "
                    "checkpoints, while the next generation is evaluated (not the last "
                    "generation's, written before its project finishes)",
                    MetricType::Counter),
      c.checkpoint_write_seconds);
}

void CollectWorkers(const Scheduler& scheduler, Families& families) {
  const std::vector<v1::WorkerInfo> workers = scheduler.Workers();
  Add(families.Make("ero_workers_connected", "Workers registered and heard from recently",
                    MetricType::Gauge),
      static_cast<double>(workers.size()));
  double threads = 0;
  for (const v1::WorkerInfo& w : workers) threads += w.threads();
  Add(families.Make("ero_worker_threads", "Simulation threads of the workers connected, together",
                    MetricType::Gauge),
      threads);
  MetricFamily& done = families.Make("ero_worker_tasks_done_total", "Tasks a worker has evaluated",
                                     MetricType::Counter);
  MetricFamily& held =
      families.Make("ero_worker_tasks_in_flight", "Tasks a worker holds now", MetricType::Gauge);
  MetricFamily& idle = families.Make("ero_worker_idle_seconds",
                                     "Seconds since a worker's last call", MetricType::Gauge);
  for (const v1::WorkerInfo& w : workers) {
    const Labels labels = {{"worker", std::to_string(w.id())}, {"name", w.name()}};
    Add(done, static_cast<double>(w.tasks_done()), labels);
    Add(held, w.tasks_in_flight(), labels);
    Add(idle, w.idle_seconds(), labels);
  }
}

// One histogram sample per finished generation, its wall time; the buckets cumulative.
ClientMetric GenerationDurations(const v1::ProjectStatistics& stats, Labels labels) {
  ClientMetric m;
  m.label = std::move(labels);
  for (const double bound : kGenerationBuckets) m.histogram.bucket.push_back({0, bound});
  m.histogram.bucket.push_back({0, std::numeric_limits<double>::infinity()});
  for (const v1::GenerationStats& g : stats.generations()) {
    ++m.histogram.sample_count;
    m.histogram.sample_sum += g.seconds();
    for (ClientMetric::Bucket& b : m.histogram.bucket) {
      if (g.seconds() <= b.upper_bound) ++b.cumulative_count;
    }
  }
  return m;
}

void CollectProjects(const Scheduler& scheduler, Families& families) {
  MetricFamily& state = families.Make("ero_project_state",
                                      "1 for the project's state (label state)", MetricType::Gauge);
  MetricFamily& generation = families.Make(
      "ero_project_generation", "The generation being evaluated (= generations when finished)",
      MetricType::Gauge);
  MetricFamily& queued =
      families.Make("ero_project_tasks_queued", "Tasks waiting for a worker (the queue depth)",
                    MetricType::Gauge);
  MetricFamily& in_flight = families.Make("ero_project_tasks_in_flight",
                                          "Tasks leased to workers now", MetricType::Gauge);
  MetricFamily& finished = families.Make("ero_project_tasks_finished_total",
                                         "Tasks finished since submission", MetricType::Counter);
  MetricFamily& carried = families.Make(
      "ero_project_tasks_carried_total",
      "Results carried over since submission instead of evaluated (elites')", MetricType::Counter);
  MetricFamily& failed = families.Make("ero_project_tasks_failed_total",
                                       "Tasks given up since submission", MetricType::Counter);
  MetricFamily& task_seconds =
      families.Make("ero_project_task_seconds_total",
                    "Worker seconds spent evaluating the project's tasks", MetricType::Counter);
  MetricFamily& best =
      families.Make("ero_project_best_fitness",
                    "The best fitness found so far (4.3's maximum fitness)", MetricType::Gauge);
  MetricFamily& durations = families.Make(
      "ero_project_generation_seconds", "Wall time of each finished generation, first lease to end",
      MetricType::Histogram);
  for (const v1::ProjectStatus& listed : scheduler.List()) {
    const StatusOr<v1::ProjectStatistics> stats = scheduler.Statistics(listed.id(), false);
    if (!stats.ok()) continue;  // removed since List()
    const v1::ProjectStatus& p = stats->status();
    const Labels labels = ProjectLabels(p);
    Labels with_state = labels;
    with_state.push_back({"state", std::string(ProjectStateName(p.state()))});
    Add(state, 1, with_state);
    Add(generation, p.generation(), labels);
    Add(queued, p.tasks_queued(), labels);
    Add(in_flight, p.tasks_in_flight(), labels);
    Add(finished, static_cast<double>(p.tasks_finished()), labels);
    Add(carried, static_cast<double>(p.tasks_carried()), labels);
    Add(failed, static_cast<double>(p.tasks_failed()), labels);
    Add(task_seconds, stats->simulating_seconds(), labels);
    if (p.has_last()) Add(best, p.last().best_so_far(), labels);
    durations.metric.push_back(GenerationDurations(*stats, labels));
  }
}

std::vector<MetricFamily> Collect(const Scheduler& scheduler) {
  Families families;
  CollectCounters(scheduler, families);
  CollectWorkers(scheduler, families);
  CollectProjects(scheduler, families);
  return families.Take();
}

}  // namespace

class SchedulerMetrics : public prometheus::Collectable {
 public:
  explicit SchedulerMetrics(const Scheduler& scheduler) : scheduler_(scheduler) {}
  std::vector<MetricFamily> Collect() const override { return ero::Collect(scheduler_); }

 private:
  const Scheduler& scheduler_;
};

StatusOr<std::unique_ptr<MetricsExporter>> MetricsExporter::Start(const std::string& listen,
                                                                  const Scheduler& scheduler) {
  std::unique_ptr<MetricsExporter> exporter(new MetricsExporter());
  try {
    exporter->exposer_ = std::make_unique<prometheus::Exposer>(listen, 1);
  } catch (const std::exception& e) {
    return FailedPreconditionError(fmt::format(
        "--metrics {}: cannot listen there (in use by another process, or not an address of "
        "this machine): {}",
        listen, e.what()));
  }
  const std::vector<int> ports = exporter->exposer_->GetListeningPorts();
  if (ports.empty()) {
    return FailedPreconditionError(fmt::format("--metrics {}: cannot listen there", listen));
  }
  exporter->port_ = ports.front();
  exporter->metrics_ = std::make_shared<SchedulerMetrics>(scheduler);
  exporter->exposer_->RegisterCollectable(exporter->metrics_);
  const std::size_t colon = listen.rfind(':');
  exporter->url_ = fmt::format("http://{}:{}/metrics",
                               colon == std::string::npos ? listen : listen.substr(0, colon),
                               exporter->port_);
  return exporter;
}

MetricsExporter::~MetricsExporter() {
  // Scrapes in progress end before the scheduler they read goes.
  if (exposer_ && metrics_) exposer_->RemoveCollectable(metrics_);
  exposer_.reset();
}

std::string MetricsText(const Scheduler& scheduler) {
  return prometheus::TextSerializer().Serialize(Collect(scheduler));
}

}  // namespace ero
