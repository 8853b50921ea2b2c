// An event model of how the server hands a generation's tasks to workers (efficiency_bench,
// and pool_bench for several projects):
// the lease protocol's rules (prefetch, longest first, ready tasks from the back, generations
// streamed, long polls answered in full and in the order they came, idle threads first, the
// prefetch's taper, hand-overs) replayed on W
// one-thread workers with tasks of known seconds, to see what each rule costs or gains at a
// generation's boundary without a pool of that size.
#pragma once

#include <vector>

namespace ero::bench {

// How the server hands out a generation's tasks in the model.
struct Policy {
  int prefetch = 0;  // tasks a one-thread worker holds ready beside the one it runs
  // A worker that holds nothing (at a generation's start) gets its ready tasks from the back
  // of the queue, the shortest predicted, so that the longest go to as many workers as possible;
  // with idle_first, any worker does while more is coming.
  bool ready_from_back = false;
  // Ready places filled only while enough is left: a worker holds no more ready tasks than
  // the tasks not yet leased (queued or still to come) per worker (Scheduler::PrefetchLocked).
  bool taper = false;
  // An idle worker whose call finds nothing queued and nothing coming takes over the task leased
  // last to the worker holding the most tasks waiting behind its running one. The holder learns
  // it in the answer to its next results, a round trip after its running task ends; a task it
  // starts before then (the only one it had waiting) it runs as well, and the first result
  // counts.
  bool hand_over = false;
  // While more is coming, a call from a worker whose thread is idle is answered as soon as a
  // task is queued, not only in full (Scheduler::Options::idle_first).
  bool idle_first = false;
  // Not the server's: a worker calls a round trip before its running task ends, that thread
  // counted free, when the task runs its full length (a worker sees its simulation's steps; a
  // watchdog's stop it does not foresee), so that no thread waits on the network for its next
  // task under the taper.
  bool ends_foreseen = false;
};

// A task as the model queues it: its seconds, and when it is queued (0: with the others).
struct QueuedTask {
  double seconds = 0.0;
  double queued = 0.0;
  bool runs_to_end = true;  // not stopped early by the watchdog (Policy::ends_foreseen)
};

// The tasks in queue order, all queued at once.
std::vector<QueuedTask> AtOnce(const std::vector<double>& tasks);

// The workers' time in one generation that is not its work, in worker-seconds: the three add up
// to workers × makespan − the tasks' seconds.
struct Idle {
  double start = 0.0;  // before each worker's first task (the first child, the first round trip);
                       // a worker that runs nothing, the whole generation
  double tail = 0.0;   // after each worker's last task whose result counted, until the
                       // generation's last result, a task run twice after it included (0 for
                       // a worker none of whose results counted)
  double between = 0.0;  // the rest: waits between a worker's tasks, tasks run twice before
                         // its last result that counted
};

// The seconds from the first lease to the last result of one generation whose tasks, in queue
// order, are `tasks`, on `workers` one-thread workers: each worker leases as many tasks as its
// thread and its prefetch have room for, in one call that takes `latency` seconds, whenever it
// has room and no call under way; its thread runs the tasks in the order they came. Without
// prefetch this is greedy list scheduling with a round trip per task. A task queued later than
// the others takes its place in the queue when it comes; while more is coming, a worker's call
// is answered only with all it has room for (or 32; with idle_first, a worker whose thread is
// idle as soon as a task is queued), and a worker that could not be is answered when enough has
// come (the server answers its long poll: the answer takes half a round trip), the long polls
// in the order they came, one that cannot be answered yet holding up those behind it.
// `idle`, if given, is told where the workers' time not spent on the generation's work went.
double Makespan(const std::vector<QueuedTask>& tasks, int workers, double latency, Policy policy,
                Idle* idle = nullptr);

// Several projects on one pool of workers, each for `generations` generations of the same
// tasks: a generation begins when the project's last result before it is in (at 0 for the
// first), each task queued at its `queued` seconds after that; a worker's call takes each task
// from the project with the fewest tasks in flight, then the one served longest ago
// (Scheduler::TakeQueuedLocked); the rules above are the server's, for all projects together
// (the prefetch's taper, the whole answers while any is streamed) or for a task's own (its
// ready places from the back while more of its project is coming). Returns the seconds until
// the last result of all.
// `pool`, if given, is told when each project ended and how busy the workers were until the
// first did: while every project still has a generation to give.
struct Project {
  std::vector<QueuedTask> generation;  // in queue order
  int generations = 1;
};
struct Pool {
  std::vector<double> ended;  // each project's last result
  double first_ended = 0.0;   // the earliest of them
  double work_before = 0.0;   // worker-seconds of tasks that counted, run before first_ended
};
double PoolMakespan(const std::vector<Project>& projects, int workers, double latency,
                    Policy policy, Idle* idle = nullptr, Pool* pool = nullptr);

// The shortest a generation of `tasks` could take on `workers` one-thread workers, whatever the
// order and with no round trips: no task starts before it is queued, and no worker runs two at
// once, so the work queued at or after any moment t ends no earlier than t + its sum / W; and
// no task is divided, so of the k·W + 1 longest some worker runs k + 1 one after another, no
// shorter together than the k + 1 shortest of them.
double Bound(const std::vector<QueuedTask>& tasks, int workers);

}  // namespace ero::bench
