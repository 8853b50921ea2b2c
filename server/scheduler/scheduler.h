// The scheduler of the coordinating server (thesis 2.3), and of `ero run`: it owns any number
// of projects, turns each generation into tasks, leases them to workers, takes their results,
// finishes generations and starts the next. The gRPC services (server/rpc) only translate
// between the wire and this class; `ero run` drives the same class with in-process workers.
//
// Its parts: a task table per project's generation (task_table.h), the worker registry
// (worker_registry.h), the lease policy (lease_policy.h: pure), replay tasks (replay_jobs.h)
// and result checks (result_check.h); this class holds the lock over all of them and runs the
// callbacks they make due once it is released.
//
// Leases: a leased task belongs to its worker until its deadline (lease_seconds after the
// lease, extended by heartbeats); past it, the task is queued again for anyone. The first
// result for a task wins; later ones — duplicates, results for cancelled tasks or finished
// generations — are ignored and counted. Evaluation is deterministic, so which worker's result
// wins never changes the run.
//
// Fairness: each leased task goes to the running project with the fewest tasks in flight (and
// among equals to the one served least recently), so projects share the workers evenly
// whatever their sizes.
//
// Long polls: Lease() with a wait keeps the request until tasks appear, the wait runs out (at
// the next Tick()), or Shutdown().
//
// Thread-safe: every public function may be called from any thread. Callbacks (lease
// completions, watchers) are called without the scheduler's lock held, on the calling thread
// of whichever call made them due. Finishing a generation (speciation, reproduction, the sink's
// writes) also runs outside the lock; the next generation's tasks are queued child by child as
// the reproduction makes them (on the thread that checks its children, server/neat/brood.h),
// and their results are taken into the project once it is made.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/evaluation/evaluation_options.h"
#include "common/evaluation/evaluation_result.h"
#include "common/genome/genome.h"
#include "common/status/status.h"
#include "ero/v1/service.pb.h"
#include "server/neat/compatibility.h"
#include "server/project/project.h"
#include "server/scheduler/project_sink.h"
#include "server/scheduler/replay_jobs.h"
#include "server/scheduler/result_check.h"
#include "server/scheduler/task_table.h"
#include "server/scheduler/tasks.h"
#include "server/scheduler/worker_registry.h"

namespace ero {

struct SubmitSummary {
  int accepted = 0;
  int ignored = 0;
  // Results refused: for a task never leased to the worker, or that no evaluation gives
  // (result_check.h); `refusals` says why for each (task id first).
  int refused = 0;
  std::vector<std::string> refusals;
  std::vector<std::string> disagreements;  // with Options::verify: proof of a wrong worker
  // Tasks the worker held waiting that another took over since its last call (TakeOverLocked):
  // it is not to start them.
  std::vector<std::uint64_t> handed_over;
};

class Scheduler {
 public:
  struct Options {
    double lease_seconds = 60.0;      // a lease's life without heartbeats
    double heartbeat_seconds = 10.0;  // what workers are told to keep to
    double worker_timeout = 180.0;    // a worker silent this long is forgotten
    double max_wait_seconds = 30.0;   // longest long poll
    int max_tasks_per_lease = 256;  // kMaxTasksPerLease (task_codec.h), what workers ask at most
    // A worker holds at most its declared threads plus this many tasks at once (issue 12: one
    // worker leasing everything and letting it expire failed a whole project).
    int prefetch = 2;
    // ... and those ready places are filled only while the tasks not yet leased (queued, or
    // still to be made in a streamed generation) leave each worker its share, by its threads,
    // so that at a generation's end no task waits behind another on one worker while another
    // worker's thread is idle (docs/performance.md, goal 2: the taper); false: always filled.
    bool taper_prefetch = true;
    // Hand-overs: when nothing is queued, a worker with an idle thread takes over the task leased
    // last to the worker holding the most waiting behind its threads, which is told to drop it
    // in the answer to its next results (SubmitSummary::handed_over); one it started already
    // runs on both, and the first result counts. Not while verifying.
    bool hand_over = true;
    // While a generation is streamed, a long poll is answered only with all it has room for
    // (or 32), not a task at a time as the children come, and in the order they came; but a
    // worker with idle threads is answered once there is a task for each of them (its ready
    // places filled by its next call, from the back of the queue: ReadyFromBackLocked); false:
    // it too waits for all its room.
    bool idle_first = true;
    // A task lost this many times (its lease ran out, or its result was unusable) is recorded
    // as failed with zero fitness and the project goes on (a poison task); 0: never give up.
    int max_attempts = 3;
    // A lease older than this is taken back even while heartbeats keep it (a hung
    // evaluation); 0: never.
    double task_timeout = 600.0;
    // Stragglers: when a project's generation waits only on tasks in flight, an idle worker is
    // given a copy of the task leased longest, once it has run backup_factor times the
    // generation's mean task time (and at least backup_min_seconds); the first result wins.
    bool backups = true;
    // Untrusted pools (docs/reliability.md, "Hostile workers"): every task is evaluated by two
    // different workers and taken only when both results are the same (evaluation is
    // deterministic, so a difference proves one of them wrong); on a difference it goes to a
    // third, and so on, until two agree or max_attempts + 1 opinions disagree (then it fails).
    // Needs two workers at least; no straggler copies then.
    bool verify = false;
    // A finished generation that its sink could not save (a full disk, a damaged file) pauses
    // the project with the reason, and Resume saves it again before going on (the server);
    // false: it fails the project (`ero run`, which stops with the error).
    bool pause_on_save_error = false;
    // A generation's tasks are queued longest predicted first (task_order.h: by phenotype
    // parts), so that it does not end waiting on a slow evaluation started last; false: in the
    // project's order (individual, environment). Either gives the same results.
    bool longest_first = true;
    // A generation's tasks are queued child by child as the reproduction makes them, so that
    // the workers start on the first while the rest are made (docs/performance.md, goal 2);
    // false: once the whole generation is made. Either gives the same results.
    bool stream_generations = true;
    // For tests: called after each child of a streamed generation is queued (outside the lock,
    // on the thread that made it final), with its index.
    std::function<void(int individual)> on_child_queued;
    double backup_factor = 3.0;
    double backup_min_seconds = 1.0;
    std::uint64_t first_project_id = 1;  // the server continues after its data dir's last
    // Seconds on a monotonic clock; tests pass their own.
    std::function<double()> clock;
  };
  using LeaseCallback = std::function<void(StatusOr<std::vector<LeasedTask>>)>;
  using WatchCallback = std::function<void(const v1::WatchEvent&)>;
  using ReplayCallback = ReplayJobs::Callback;

  explicit Scheduler(Options options);
  ~Scheduler();
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  // Projects ---------------------------------------------------------------------------------

  // An id for a project about to be added (so that its sink can be made first).
  std::uint64_t ReserveProjectId();
  // Starts a project; returns its id: `id` when given (from ReserveProjectId), else the next
  // (1, 2, ...). `unix_now` is recorded as its submission time.
  std::uint64_t AddProject(ProjectOptions options, std::unique_ptr<ProjectSink> sink,
                           double unix_now = 0.0, std::uint64_t id = 0);
  // Takes back a project from disk: running ones queue their current generation, paused ones
  // wait for Resume, finished and failed ones are listed with their results.
  void Restore(RestoredProject restored);
  // A project whose state could not be read: listed as failed with `error`, nothing runs.
  void AddBroken(std::uint64_t id, const std::string& name, const std::string& error,
                 double submitted_unix);
  StatusOr<v1::ProjectStatus> Get(std::uint64_t project) const;
  std::vector<v1::ProjectStatus> List() const;
  // Without `activity`, the activity samples are left out (the metrics scrape has no use for
  // them).
  StatusOr<v1::ProjectStatistics> Statistics(std::uint64_t project, bool activity = true) const;
  // The compatibility map (Fig. 2.16) of the project's population now (the generation in
  // progress, or the last one), at most `max_individuals` rows; computed outside the lock.
  // FailedPrecondition while a generation is being finished (ask again) and for a project that
  // could not be read.
  // `generation`, when given, receives the generation of that population.
  StatusOr<CompatibilityMap> Compatibility(std::uint64_t project, int max_individuals,
                                           int* generation = nullptr) const;
  // FailedPrecondition for a finished or failed project.
  StatusOr<v1::ProjectStatus> Pause(std::uint64_t project);
  StatusOr<v1::ProjectStatus> Resume(std::uint64_t project);
  // Cancels its tasks and forgets it; its watchers get a last event.
  StatusOr<v1::ProjectStatus> Remove(std::uint64_t project);
  // Calls `callback` with the current status at once, then at every finished generation and
  // change of state; returns an id for Unwatch. NotFound for an unknown project.
  StatusOr<std::uint64_t> Watch(std::uint64_t project, WatchCallback callback);
  void Unwatch(std::uint64_t watch_id);

  // Workers ----------------------------------------------------------------------------------

  std::uint64_t RegisterWorker(const std::string& name, int threads);
  // Up to `max_tasks` tasks; with none queued, waits up to `wait_seconds` (long poll) and then
  // answers with none. NotFound for an unknown (or forgotten) worker, Unavailable after
  // Shutdown(). `cancelled`, when given, says whether the caller has gone (a worker that died
  // with its long poll open): such a poll is answered Cancelled, not given tasks nobody would
  // run (and charge them an attempt when their leases ran out).
  void Lease(std::uint64_t worker, int max_tasks, double wait_seconds, LeaseCallback done,
             std::function<bool()> cancelled = {});
  // Extends the leases of `tasks` that `worker` holds; returns those it should drop.
  StatusOr<std::vector<std::uint64_t>> Heartbeat(std::uint64_t worker,
                                                 const std::vector<std::uint64_t>& tasks);
  // Takes results; those of tasks no longer pending are ignored. A result is refused unless
  // `worker` was leased that task (its holder now, one before whose lease ran out, or a backup
  // copy's), and when it is not one an evaluation of the task can give (result_check.h); a
  // refused result of a worker it was leased to costs the task an attempt (once per worker).
  SubmitSummary Submit(std::uint64_t worker, std::vector<TaskOutcome> results);
  // Takes back tasks `worker` holds and will not evaluate (it is stopping): queued again, first
  // in line, without counting as a lost attempt. Returns how many it held. Ends the worker's
  // waiting lease first (answered with no tasks), so that a stopping worker is leased no more.
  int Release(std::uint64_t worker, const std::vector<std::uint64_t>& tasks);
  std::vector<v1::WorkerInfo> Workers() const;

  // Replays (replay_jobs.h) ------------------------------------------------------------------

  // Queues a replay task: `genome` tested in the project's environment `environment` with the
  // individual seed `seed` (split per environment as its tasks are, TaskSeed), recorded every
  // `steps_per_frame` steps (1..60). `done` is called once with the recording (environment set,
  // nothing else added) or why there is none (the project removed, the server stopping, no
  // worker able to record it). NotFound for an unknown project, InvalidArgument for an
  // environment or frame step out of range, FailedPrecondition for a project that could not
  // be read, Unavailable after Shutdown(); `done` is not called then.
  Status RequestReplay(std::uint64_t project, const Genome& genome, int environment,
                       const EvaluationSeed& seed, int steps_per_frame, ReplayCallback done);

  // Time passes: expired leases go back to the queue, long polls past their wait answer
  // empty, silent workers are forgotten, activity is sampled (once a second). Call it often
  // (the server: every 100 ms).
  void Tick();
  // Answers every waiting long poll with Unavailable and refuses new ones.
  void Shutdown();
  // Gives every unfinished project's sink the current generation's results (OnStop). Call
  // after Shutdown(), once no result can arrive any more.
  void SaveProgress();

  // Counters over all projects, for tests, logs and metrics.
  struct Counters {
    long leased = 0;          // tasks handed out, retries included
    long accepted = 0;        // results applied
    long lease_calls = 0;     // Lease calls of registered workers (batches: fewer than leased)
    long submit_calls = 0;    // Submit calls (batches: fewer than results)
    long expired = 0;         // leases that ran out
    long ignored = 0;         // results not applied
    long failed = 0;          // tasks given up after max_attempts
    long backups = 0;         // copies of straggling tasks handed out
    long handed_over = 0;     // tasks waiting on one worker taken over by an idle one
    long suspects = 0;        // tasks lost together with others of one worker: not charged
    long refused = 0;         // results refused (Submit)
    long disagreements = 0;   // with verify: results that differed from another worker's
    long checks = 0;          // results of bests' integration checks (among `accepted`)
    // Generation boundaries: from a generation's last result to the next generation's first
    // task queued (novelty, the reproduction up to its first child: the rest is queued child
    // by child while the workers evaluate; without stream_generations, the whole reproduction
    // and the tasks prepared), what the workers wait for; and the writing (the rows, the next
    // generation's speciation, the checkpoint), which the next generation's evaluation
    // overlaps.
    long boundaries = 0;
    double boundary_seconds = 0.0;
    double checkpoint_write_seconds = 0.0;
  };
  Counters counters() const;

 private:
  struct Entry;
  struct NextGeneration;
  struct Unsaved;
  struct FailedWrite;
  struct Waiter;
  struct Deferred;  // callbacks to run once the lock is released

  double Now() const;
  Entry* Find(std::uint64_t project) const;
  // Runs the callbacks made due under the lock; call without it.
  void RunDeferred(Deferred& deferred);
  v1::ProjectStatus StatusLocked(const Entry& e) const;
  void NotifyLocked(Entry& e, Deferred& deferred, std::vector<v1::GenerationStats> generations);
  // Tells the project's sink of its new state, once the lock is released.
  void StateChangedLocked(const std::shared_ptr<Entry>& e, Deferred& deferred);
  StatusOr<v1::ProjectStatus> SetPaused(std::uint64_t project, bool paused);

  // Integration checks of generations' bests (scheduler_checks.cpp; EvaluationPlan::check).
  void RequestCheckLocked(const std::shared_ptr<Entry>& e, CheckRequest request,
                          Deferred& deferred);
  void CheckDone(const std::weak_ptr<Entry>& e, int generation, int environment,
                 StatusOr<EvaluationResult> result);
  // The check's report handed to the sink, once the lock is released.
  void ReportCheckLocked(const std::shared_ptr<Entry>& e, CheckReport report, Deferred& deferred);
  // Whether no check of the project is in flight nor its report on the way to the sink; the
  // project whose last generation waited for that finishes (finish_when_checked).
  bool ChecksDoneLocked(const Entry& e) const;
  void FinishCheckedLocked(const std::shared_ptr<Entry>& e, Deferred& deferred);

  // Leases (scheduler_take.cpp: what a lease gives; scheduler_leases.cpp: the calls).
  std::vector<LeasedTask> TakeLocked(std::uint64_t worker, int max_tasks);
  // One queued task for `worker` from the project the lease policy picks, or none.
  // `alone`: the worker holds nothing and this lease has nothing yet, so a suspect task
  // (task_table.h) may be taken; `suspect` is set when one was. `ready_place`: the task is for
  // one of the worker's ready places, not an idle thread; `held_nothing`: the worker held
  // nothing when it called.
  std::optional<LeasedTask> TakeQueuedLocked(std::uint64_t worker, double now, bool alone,
                                             bool ready_place, bool held_nothing, bool* suspect);
  // Whether a ready place is filled from the back of `e`'s queue rather than its front.
  bool ReadyFromBackLocked(const Entry& e, bool held_nothing) const;
  // Whether `w` holds a suspect task now.
  bool HoldsSuspectLocked(const WorkerRecord& w) const;
  // Whether any running project has a task queued.
  bool AnyQueuedLocked() const;
  // The queue position of the first (or last) task of `e` that `worker` may take, or -1.
  int QueuedIndexLocked(const Entry& e, std::uint64_t worker, bool alone, bool from_back) const;
  // A copy of the straggler the lease policy picks, or none.
  std::optional<LeasedTask> TakeBackupLocked(std::uint64_t worker, double now);
  // Answers the long polls that can be served now, in the order they came; with `only`, that
  // worker's alone (its own results just made room in its hands). While a generation is
  // streamed, only while what is queued answers the next in line with all it asked for.
  void ServeWaitersLocked(Deferred& deferred, std::optional<std::uint64_t> only = std::nullopt);
  // The tasks `w` may hold more (its threads and the prefetch, less what it holds).
  int RoomLocked(std::uint64_t worker, const WorkerRecord& w) const;
  // Its threads less what it holds, replays included (negative while it holds ready tasks).
  int IdleThreadsLocked(std::uint64_t worker, const WorkerRecord& w) const;
  // The ready places `w` may fill now (Options::taper_prefetch).
  int PrefetchLocked(const WorkerRecord& w) const;
  // A task waiting on another worker, taken over for `worker` (Options::hand_over), or none.
  std::optional<LeasedTask> TakeOverLocked(std::uint64_t worker, double now);
  // Whether some worker holds tasks waiting that an idle one could take over.
  bool MayHandOverLocked() const;
  // The tasks of the projects leasing now not yet leased: queued, and still to be made in a
  // streamed generation.
  struct Unleased {
    long queued = 0;
    long coming = 0;
  };
  Unleased UnleasedLocked() const;
  // Whether the tasks queued for leasing could answer `w`'s call for `max_tasks` in full (or
  // with 32 tasks at least).
  bool WholeAnswerLocked(std::uint64_t worker, const WorkerRecord& w, int max_tasks) const;
  // Whether a running project's next generation is being queued child by child.
  bool AnyStreamingLocked() const;
  LeasedTask LeasedTaskLocked(const Entry& e, const TaskSlot& slot) const;
  // One result of Submit: recorded, ignored or refused (counted in `summary`). Returns whether
  // the task was queued again (refused, or waiting for another worker's opinion).
  bool AcceptLocked(std::uint64_t worker, TaskOutcome& outcome, SubmitSummary& summary,
                    std::vector<std::shared_ptr<Entry>>& complete);
  // A lost attempt at a slot's task by `worker`: queued again, or failed after max_attempts
  // lost by as many different workers (one worker's losses count once). Returns whether that
  // completed the generation.
  bool LoseAttemptLocked(Entry& e, int index, const std::string& why, std::uint64_t worker);
  // Records slot `index`'s task as failed (fitness 0, `why`); returns whether that completed
  // the generation.
  bool GiveUpLocked(Entry& e, int index, const std::string& why);
  // Slot `index`'s result into its project, with the task's share of the progress; while the
  // generation is streamed (the project being finished outside the lock) kept in Entry::early
  // until it is queued (QueueStreamedLocked). Returns whether the project took it.
  bool RecordLocked(Entry& e, int index, EvaluationResult result, double wall_seconds);
  // Whether `e`'s generation has every result (never while it is being finished).
  static bool CompleteLocked(const Entry& e);
  // The workers holding slot's task (its holder, a copy's) let go of it in the registry.
  void DropHoldersLocked(const TaskSlot& slot);
  // Every task of `e`'s table forgotten and out of its holders' hands (the project removed or
  // failed); the long polls held for want of room are served, as those hands have room now.
  void ForgetTasksLocked(const Entry& e, Deferred& deferred);
  // Slot `index` queued again, at the front or the back, out of its holders' hands.
  void RequeueLocked(Entry& e, int index, bool front);
  // Slot `index` done, off the queue or out of its holders' hands.
  void FinishLocked(Entry& e, int index);
  // With Options::verify, for slot `index`'s result `mine` from `worker` (checked, not yet
  // recorded): true when another worker's result is the same (record it); else it is kept as
  // an opinion and the task queued again for another worker (disagreements go to `summary`).
  bool SecondOpinionLocked(Entry& e, int index, std::uint64_t worker,
                           const EvaluationResult& mine, SubmitSummary& summary,
                           std::vector<std::shared_ptr<Entry>>& complete);
  // Expired leases, and leases held past the task timeout: queued again, first in line, or
  // given up after max_attempts.
  void ExpireLeasesLocked(double now, std::vector<std::shared_ptr<Entry>>& complete);
  // Activity, once a second (Fig. 2.15).
  void SampleActivityLocked(double now);

  // Generations (scheduler_generations.cpp).
  // The project's current generation as tasks, all queued.
  void QueueGenerationLocked(Entry& e);
  // The project's current generation, its tasks in `e.tasks`, becomes the entry's: its number,
  // and its tasks counted, made or carried over.
  void CountGenerationLocked(Entry& e);
  // The generation being made goes out child by child (Options::stream_generations): the one
  // finished gives up its tasks and genomes.
  void StartStreamingLocked(Entry& e, Deferred& deferred);
  // One child of a streamed generation: its genome, and its tasks queued by predicted `cost`.
  void QueueChildLocked(Entry& e, int individual, std::shared_ptr<const Genome> genome,
                        const std::vector<Task>& tasks, double cost, double boundary_start,
                        Deferred& deferred);
  // A streamed generation, made: it becomes the project's current one, with the results that
  // came while it was made.
  void QueueStreamedLocked(Entry& e);
  // What `e`'s project calls with each child of the generation it makes (QueueChildLocked);
  // `e` outlives the call of FinishGeneration that uses it.
  Project::ChildReady StreamTo(Entry& e, double boundary_start);
  // Entry::next for `project`'s current generation (its costs empty without longest_first).
  NextGeneration PrepareGeneration(const Project& project) const;
  // Marks `e`'s generation as being finished; FinishGenerations(complete) does it.
  void MarkFinishingLocked(const std::shared_ptr<Entry>& e,
                           std::vector<std::shared_ptr<Entry>>& complete);
  // Speciation, reproduction and saving of each generation marked as finishing, outside the
  // lock.
  void FinishGenerations(std::vector<std::shared_ptr<Entry>> entries);
  // Hands a finished generation to the project's sink (what of it was not handed before) and
  // goes on: the next generation queued, the project finished, or (the sink failing) paused or
  // failed as Options::pause_on_save_error says; then writes its rows and the checkpoint
  // (WriteCheckpoint).
  // Outside the lock, with `finishing` set. Returns the projects to finish next.
  std::vector<std::shared_ptr<Entry>> SaveGeneration(const std::shared_ptr<Entry>& e,
                                                     Unsaved unsaved);
  // The sink's checkpoint of `e`, with `progress`: PrepareCheckpoint, then its writing
  // (prepared again after a failure to prepare).
  static ProjectSink::CheckpointWrite Checkpoint(Entry& e, ProjectProgress progress);
  // `then` (none: nothing) preceded by the speciation of the generation just queued
  // (Project::Speciation::kLater), which a run again after a failure does not do again.
  ProjectSink::CheckpointWrite SpeciationFirst(Entry& e, ProjectSink::CheckpointWrite then);
  // `checkpoint` preceded by the rows of a generation other than the last (OnGeneration), which
  // a run again after a failure writes only if they were not written.
  static ProjectSink::CheckpointWrite RowsFirst(ProjectSink& sink, GenerationRecord record,
                                                double seconds,
                                                ProjectSink::CheckpointWrite checkpoint);
  // Why a project is paused whose generation could not be saved.
  static std::string SaveError(int generation, const Status& status);
  // A checkpoint's writing (the rows first), while the next generation is evaluated, then that
  // generation returned if it was complete meanwhile. Outside the lock, with `writing` set.
  std::vector<std::shared_ptr<Entry>> WriteCheckpoint(const std::shared_ptr<Entry>& e,
                                                      ProjectSink::CheckpointWrite write,
                                                      int generation);
  // A project paused because what it finished could not be saved (`error` says what and how to
  // go on); the caller keeps what Resume is to save.
  void PauseUnsavedLocked(const std::shared_ptr<Entry>& e, std::string error, Deferred& deferred);
  // After SaveGeneration's writing: the generation in the history, and the next queued (or the
  // project ended by `written`'s error or its last generation).
  void GoOnLocked(const std::shared_ptr<Entry>& e, const Status& written, bool last,
                  const v1::GenerationStats& stats, Deferred& deferred);

  Options options_;
  mutable std::mutex mutex_;
  std::map<std::uint64_t, std::shared_ptr<Entry>> projects_;
  // Task id -> project, slot (looked up for every result; never walked in order).
  std::unordered_map<std::uint64_t, std::pair<std::uint64_t, int>> tasks_;
  WorkerRegistry workers_;
  std::deque<Waiter> waiters_;
  std::map<std::uint64_t, std::pair<std::uint64_t, WatchCallback>> watchers_;  // id -> project
  std::uint64_t next_project_ = 1;
  std::uint64_t next_task_ = 1;
  std::uint64_t next_watch_ = 1;
  std::uint64_t lease_sequence_ = 0;
  double last_sample_ = -1.0;
  bool shutdown_ = false;
  Counters counters_;
  ReplayJobs replays_;
};

}  // namespace ero
