// How many tasks the server can hand out and take back per second: a real ero-server
// (ServerApp, in this process) and many simulated workers (threads of a child process, each
// registered as its own worker, making real RPCs over loopback) that answer every task at
// once with a zero result. A task round trip is one task leased and its result accepted.
// Also the server process's own CPU time per round trip.
//
//   dispatch_bench [--workers 10,100,1000] [--seconds 5] [--batch 1] [--per-channel 10]
//   dispatch_bench --soak 600 --workers 1000 --batch 8
//   WHOLE_GENERATIONS=1 dispatch_bench ...   (each generation queued once made whole, as
//                                            ero-server --whole-generations)
//   NO_PREFETCH_TAPER=1 dispatch_bench ...   (every ready place filled, as ero-server
//                                            --no-prefetch-taper)
//   NO_HAND_OVER=1 dispatch_bench ...        (as ero-server --no-hand-over)
//   NO_IDLE_FIRST=1 dispatch_bench ...       (as ero-server --no-idle-first)
//   DEBUG_LOCK_CHECKS=1 dispatch_bench ...   (abseil's lock-order checks on, as every binary
//                                            before they were turned off: common/rpc/locks.h)
//
// --soak S (issue 16, goal 5): one run of S seconds with the first worker count; every S/10
// seconds the server's resident memory, its tasks/s and its leases in hand are printed, and at
// the end whether every task is accounted for: no task left in flight once the workers have
// stopped, every task handed out answered (accepted, ignored or refused) or expired, and the
// project's tasks made = finished + queued. Then, to tell a leak from the genomes' growth (every
// result is the same, so selection is blind and genomes grow with mutation), the same
// generations are made again without server or workers in a fresh process (--replay G1,G2,..):
// its resident memory and the genomes' mean size at the generations the soak reported.
//
// The project is a population of single boxes (no simulation is done), so what is measured is
// the scheduler, the services and gRPC — and the generation boundaries: every `population`
// tasks the server finishes a generation (speciation, reproduction, validity tests). The
// boundaries' share is measured apart, after the run: the generations the server finished,
// finished again on one thread from the same seed with the same results (every result is the
// same, so the genomes are the server's own, grown as they grew there), without server or
// workers ("of which boundaries"); the rest is the dispatch's ("dispatch").
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include "bench/resident_memory.h"
#include "common/evaluation/evaluation_result.h"
#include "common/rpc/locks.h"
#include "common/rpc/task_codec.h"
#include "ero/v1/service.grpc.pb.h"
#include "server/project/project.h"
#include "server/project/project_spec.h"
#include "server/rpc/server_app.h"

namespace {

double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
         static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e6;
}

double ThreadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_nsec) / 1e9;
}

ero::v1::ProjectSpec Spec(int population) {
  ero::v1::ProjectSpec spec;
  spec.set_name("dispatch");
  spec.set_population_size(population);
  spec.set_generations(100000);
  spec.mutable_evaluation()->set_seconds(1);
  return spec;
}

// The CPU seconds of the generation boundaries alone: `generations` generations of the
// benchmark's project, every task given the workers' result (an invalid creature), finished on
// this thread.
double BoundaryCpu(int population, int generations) {
  auto options = ero::ProjectFromSpec(Spec(population));
  if (!options.ok()) std::exit(1);
  ero::Project project(*std::move(options));
  ero::EvaluationResult invalid;
  invalid.stop_reason = ero::StopReason::kInvalid;
  double cpu = 0.0;
  for (int g = 0; g < generations; ++g) {
    const double start = ThreadCpuSeconds();
    for (const ero::Task& task : project.Tasks()) project.Record(task, invalid);
    project.FinishGeneration();
    cpu += ThreadCpuSeconds() - start;
  }
  return cpu;
}

// The child: `workers` threads until `seconds` pass; writes the number of results accepted.
int Workers(const std::string& address, int workers, double seconds, int batch, int per_channel,
            int out_fd) {
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (int i = 0; i < (workers + per_channel - 1) / per_channel; ++i) {
    grpc::ChannelArguments args;
    args.SetInt("grpc.channel_id", i);  // distinct connections
    channels.push_back(grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
  }
  std::atomic<long> accepted{0};
  std::atomic<long> rpcs{0};
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  std::vector<std::thread> threads;
  for (int w = 0; w < workers; ++w) {
    threads.emplace_back([&, w] {
      auto stub = ero::v1::WorkerService::NewStub(channels[static_cast<std::size_t>(w / per_channel)]);
      std::uint64_t id = 0;
      {
        grpc::ClientContext context;
        ero::v1::RegisterRequest request;
        request.set_protocol_version(ero::kProtocolVersion);
        request.set_name("bench-" + std::to_string(w));
        request.set_threads(batch);  // (the server leases a worker at most its threads + 2)
        ero::v1::RegisterResponse response;
        if (!stub->Register(&context, request, &response).ok()) return;
        id = response.worker_id();
      }
      ero::v1::TaskResult zero;
      // An invalid creature, never simulated: a result the server's checks accept without
      // the worker having built anything (result_check.h).
      zero.mutable_result()->set_stop_reason(ero::v1::INVALID);
      while (std::chrono::steady_clock::now() < end) {
        grpc::ClientContext lease_context;
        ero::v1::LeaseRequest lease;
        lease.set_worker_id(id);
        lease.set_max_tasks(static_cast<std::uint32_t>(batch));
        lease.set_wait_seconds(1.0);
        ero::v1::LeaseResponse tasks;
        if (!stub->LeaseTasks(&lease_context, lease, &tasks).ok()) break;
        rpcs.fetch_add(1);
        if (tasks.tasks_size() == 0) continue;
        ero::v1::SubmitResultsRequest submit;
        submit.set_worker_id(id);
        for (const ero::v1::Task& t : tasks.tasks()) {
          ero::v1::TaskResult* r = submit.add_results();
          *r = zero;
          r->set_task_id(t.task_id());
        }
        grpc::ClientContext submit_context;
        ero::v1::SubmitResultsResponse response;
        if (!stub->SubmitResults(&submit_context, submit, &response).ok()) break;
        rpcs.fetch_add(1);
        accepted.fetch_add(response.accepted());
      }
    });
  }
  for (std::thread& t : threads) t.join();
  const std::string line = std::to_string(accepted.load()) + " " + std::to_string(rpcs.load()) + "\n";
  if (write(out_fd, line.data(), line.size()) < 0) return 1;
  return 0;
}

constexpr int kPopulation = 5000;

struct Row {
  int workers = 0;
  double per_second = 0.0;
  double rpcs_per_second = 0.0;
  double cpu_us = 0.0;
  double boundary_us = 0.0;  // of which the generation boundaries
};

double ResidentMegabytes() { return ero::bench::ResidentBytes() / 1e6; }

// The benchmark's project made again up to each generation of `marks` (ascending), without
// server or workers: the resident memory and the genomes' mean size there.
void Replay(const std::vector<int>& marks) {
  auto options = ero::ProjectFromSpec(Spec(kPopulation));
  if (!options.ok()) std::exit(1);
  ero::Project project(*std::move(options));
  ero::EvaluationResult invalid;
  invalid.stop_reason = ero::StopReason::kInvalid;
  std::printf("%12s %12s %12s %12s\n", "generation", "resident MB", "mean nodes", "neurons");
  for (int mark : marks) {
    while (project.generation() < mark) {
      for (const ero::Task& task : project.Tasks()) project.Record(task, invalid);
      project.FinishGeneration();
    }
    double nodes = 0.0, neurons = 0.0;
    for (const ero::Individual& i : project.evolution().population()) {
      nodes += static_cast<double>(i.genome.nodes.size());
      for (const ero::MorphNode& n : i.genome.nodes) {
        neurons += static_cast<double>(n.network.neurons.size());
      }
    }
    const double n = static_cast<double>(project.evolution().population().size());
    std::printf("%12d %12.1f %12.2f %12.2f\n", mark, ResidentMegabytes(), nodes / n, neurons / n);
    std::fflush(stdout);
  }
}

// While the workers run: every tenth of the run, the server's memory and throughput. Returns
// the generations it saw.
std::vector<int> SoakReport(ero::ServerApp& server, std::uint64_t id, int from_child,
                            double seconds) {
  std::vector<int> marks;
  std::printf("%8s %12s %10s %10s %12s\n", "seconds", "resident MB", "tasks/s", "in flight",
              "generation");
  const auto start = std::chrono::steady_clock::now();
  long accepted_before = 0;
  for (int tenth = 0; tenth <= 10; ++tenth) {
    if (tenth > 0) {
      // Sleeps until the next tenth, or until the child is done (its pipe becomes readable).
      pollfd wait{from_child, POLLIN, 0};
      const auto due = start + std::chrono::duration<double>(seconds * tenth / 10.0);
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          due - std::chrono::steady_clock::now());
      if (poll(&wait, 1, static_cast<int>(std::max<long>(0, left.count()))) > 0) break;
    }
    const long accepted = server.scheduler().counters().accepted;
    const auto status = server.scheduler().Get(id);
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (status.ok() && status->generation() > 0) marks.push_back(static_cast<int>(status->generation()));
    std::printf("%8.0f %12.1f %10.0f %10u %12u\n", elapsed, ResidentMegabytes(),
                tenth == 0 ? 0.0 : static_cast<double>(accepted - accepted_before) / (seconds / 10.0),
                status.ok() ? status->tasks_in_flight() : 0u, status.ok() ? status->generation() : 0u);
    std::fflush(stdout);
    accepted_before = accepted;
  }
  return marks;
}

// After the workers: is every task accounted for?
void SoakAccounts(ero::ServerApp& server, std::uint64_t id, long child_accepted) {
  const ero::Scheduler::Counters c = server.scheduler().counters();
  const auto status = server.scheduler().Get(id);
  if (!status.ok()) return;
  const long handed = c.leased + c.backups;
  const long answered = c.accepted + c.ignored + c.refused;
  const bool in_hand_none = status->tasks_in_flight() == 0;
  const bool all_answered = handed == answered + c.expired;
  const bool made = status->tasks_generated() ==
                    status->tasks_finished() + status->tasks_queued() + status->tasks_failed();
  const bool workers_agree = child_accepted == c.accepted;
  std::printf("tasks handed out %ld (leased %ld, straggler copies %ld); answered %ld (accepted "
              "%ld, ignored %ld, refused %ld); leases expired %ld\n",
              handed, c.leased, c.backups, answered, c.accepted, c.ignored, c.refused, c.expired);
  std::printf("made %lu = finished %lu + queued %u + failed %lu: %s; in flight after the workers "
              "stopped: %u; every task handed out answered or expired: %s; accepted by the "
              "server %ld, by the workers' count %ld: %s\n",
              static_cast<unsigned long>(status->tasks_generated()),
              static_cast<unsigned long>(status->tasks_finished()), status->tasks_queued(),
              static_cast<unsigned long>(status->tasks_failed()), made ? "yes" : "NO",
              status->tasks_in_flight(), all_answered ? "yes" : "NO", c.accepted, child_accepted,
              workers_agree ? "the same" : "DIFFERENT");
  std::printf("%s\n", in_hand_none && all_answered && made && workers_agree
                          ? "every task accounted for"
                          : "NOT every task accounted for");
}

Row Measure(int workers, double seconds, int batch, int per_channel, bool soak = false) {
  // The child is forked before any gRPC object exists in this process.
  int to_child[2], from_child[2];
  if (pipe(to_child) != 0 || pipe(from_child) != 0) std::exit(1);
  const pid_t child = fork();
  if (child == 0) {
    close(to_child[1]);
    close(from_child[0]);
    char buffer[128] = {};
    if (read(to_child[0], buffer, sizeof buffer - 1) <= 0) std::_Exit(1);
    std::_Exit(Workers(buffer, workers, seconds, batch, per_channel, from_child[1]));
  }
  close(to_child[0]);
  close(from_child[1]);

  ero::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.data_dir = std::filesystem::temp_directory_path() / "ero_dispatch_bench";
  std::filesystem::remove_all(options.data_dir);
  options.scheduler.max_tasks_per_lease = 256;
  options.scheduler.stream_generations = std::getenv("WHOLE_GENERATIONS") == nullptr;
  options.scheduler.taper_prefetch = std::getenv("NO_PREFETCH_TAPER") == nullptr;
  options.scheduler.hand_over = std::getenv("NO_HAND_OVER") == nullptr;
  options.scheduler.idle_first = std::getenv("NO_IDLE_FIRST") == nullptr;
  auto server = ero::ServerApp::Start(options);
  if (!server.ok()) {
    std::fprintf(stderr, "%s\n", std::string(server.status().message()).c_str());
    std::exit(1);
  }
  auto project = ero::ProjectFromSpec(Spec(kPopulation));
  const std::uint64_t id = (*server)->scheduler().AddProject(*project, nullptr);

  const double cpu_before = CpuSeconds();
  const std::string address = (*server)->address();
  if (write(to_child[1], address.data(), address.size()) < 0) std::exit(1);
  close(to_child[1]);
  std::string reply;
  char buffer[128];
  std::vector<int> marks;
  if (soak) marks = SoakReport(**server, id, from_child[0], seconds);
  for (ssize_t n; (n = read(from_child[0], buffer, sizeof buffer)) > 0;) reply.append(buffer, static_cast<std::size_t>(n));
  const double cpu = CpuSeconds() - cpu_before;
  int status = 0;
  waitpid(child, &status, 0);
  const auto finished = (*server)->scheduler().Get(id);
  const int generations = finished.ok() ? static_cast<int>(finished->generation()) : 0;
  if (soak) {
    SoakAccounts(**server, id, std::atol(reply.c_str()));
    std::string list;
    for (int m : marks) list += (list.empty() ? "" : ",") + std::to_string(m);
    std::printf("the same generations made again in a fresh process, without server or workers:\n");
    std::fflush(stdout);
    const std::string command =
        std::filesystem::read_symlink("/proc/self/exe").string() + " --replay " + list;
    if (!list.empty() && std::system(command.c_str()) != 0) std::fprintf(stderr, "replay failed\n");
  }
  (*server)->Shutdown(1.0);
  long accepted = 0, rpcs = 0;
  std::istringstream(reply) >> accepted >> rpcs;
  Row row;
  row.workers = workers;
  row.per_second = static_cast<double>(accepted) / seconds;
  row.rpcs_per_second = static_cast<double>(rpcs) / seconds;
  row.cpu_us = accepted > 0 ? cpu / static_cast<double>(accepted) * 1e6 : 0.0;
  row.boundary_us =
      accepted > 0 && !soak ? BoundaryCpu(kPopulation, generations) / static_cast<double>(accepted) * 1e6
                   : 0.0;
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  // DEBUG_LOCK_CHECKS=1: abseil's lock-order checks left on, as before (common/rpc/locks.h).
  if (std::getenv("DEBUG_LOCK_CHECKS") == nullptr) ero::UseReleaseLockChecks();
  spdlog::set_level(spdlog::level::warn);
  std::vector<int> counts{10, 100, 1000};
  int one = 0;  // measure this many workers and print one line (a fresh process per count)
  double soak = 0.0;
  double seconds = 5.0;
  int batch = 1;
  int per_channel = 10;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--workers") {
      counts.clear();
      std::stringstream list(argv[i + 1]);
      for (std::string item; std::getline(list, item, ',');) counts.push_back(std::atoi(item.c_str()));
    }
    if (flag == "--seconds") seconds = std::atof(argv[i + 1]);
    if (flag == "--batch") batch = std::atoi(argv[i + 1]);
    if (flag == "--per-channel") per_channel = std::max(1, std::atoi(argv[i + 1]));
    if (flag == "--one") one = std::atoi(argv[i + 1]);
    if (flag == "--soak") soak = std::atof(argv[i + 1]);
    if (flag == "--replay") {
      std::vector<int> marks;
      std::stringstream list(argv[i + 1]);
      for (std::string item; std::getline(list, item, ',');) marks.push_back(std::atoi(item.c_str()));
      Replay(marks);
      return 0;
    }
  }
  if (soak > 0.0) {
    std::printf("soak: %d workers for %.0f s, %d task(s) per lease, %u hardware threads\n",
                counts.front(), soak, batch, std::thread::hardware_concurrency());
    const Row row = Measure(counts.front(), soak, batch, per_channel, /*soak=*/true);
    std::printf("%.0f round trips/s, %.1f us of server CPU per round trip\n", row.per_second,
                row.cpu_us);
    return 0;
  }
  if (one > 0) {
    const Row row = Measure(one, seconds, batch, per_channel);
    std::printf("%8d %14.0f %10.0f %19.1f us %18.1f us %10.1f us\n", row.workers,
                row.per_second, row.rpcs_per_second, row.cpu_us, row.boundary_us,
                row.cpu_us - row.boundary_us);
    return 0;
  }
  std::printf("task round trips over loopback, %.0f s each, %d task(s) per lease, %d workers per "
              "connection, %u hardware threads\n",
              seconds, batch, per_channel, std::thread::hardware_concurrency());
  std::printf("%8s %14s %10s %22s %21s %13s\n", "workers", "round trips/s", "RPCs/s",
              "server CPU/round trip", "of which boundaries", "dispatch");
  std::fflush(stdout);
  // Each count in a fresh process: a child forked after gRPC has started would not work.
  for (int workers : counts) {
    const std::string command =
        std::filesystem::read_symlink("/proc/self/exe").string() + " --one " + std::to_string(workers) + " --seconds " + std::to_string(seconds) +
        " --batch " + std::to_string(batch) + " --per-channel " + std::to_string(per_channel);
    if (std::system(command.c_str()) != 0) std::fprintf(stderr, "%d workers: failed\n", workers);
  }
  return 0;
}
