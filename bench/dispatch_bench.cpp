// How many tasks the server can hand out and take back per second: a real ero-server
// (ServerApp, in this process) and many simulated workers (threads of a child process, each
// registered as its own worker, making real RPCs over loopback) that answer every task at
// once with a zero result. A task round trip is one task leased and its result accepted.
// Also the server process's own CPU time per round trip.
//
//   dispatch_bench [--workers 10,100,1000] [--seconds 5] [--batch 1] [--per-channel 10]
//
// The project is a population of single boxes (no simulation is done), so what is measured is
// the scheduler, the services and gRPC — and the generation boundaries: every `population`
// tasks the server finishes a generation (speciation, reproduction, validity tests). The
// boundaries' share is measured apart, after the run: the generations the server finished,
// finished again on one thread from the same seed with the same results (every result is the
// same, so the genomes are the server's own, grown as they grew there), without server or
// workers ("of which boundaries"); the rest is the dispatch's ("dispatch").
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

#include "common/evaluation/evaluation_result.h"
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

Row Measure(int workers, double seconds, int batch, int per_channel) {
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
  for (ssize_t n; (n = read(from_child[0], buffer, sizeof buffer)) > 0;) reply.append(buffer, static_cast<std::size_t>(n));
  const double cpu = CpuSeconds() - cpu_before;
  int status = 0;
  waitpid(child, &status, 0);
  const auto finished = (*server)->scheduler().Get(id);
  const int generations = finished.ok() ? static_cast<int>(finished->generation()) : 0;
  (*server)->Shutdown(1.0);
  long accepted = 0, rpcs = 0;
  std::istringstream(reply) >> accepted >> rpcs;
  Row row;
  row.workers = workers;
  row.per_second = static_cast<double>(accepted) / seconds;
  row.rpcs_per_second = static_cast<double>(rpcs) / seconds;
  row.cpu_us = accepted > 0 ? cpu / static_cast<double>(accepted) * 1e6 : 0.0;
  row.boundary_us =
      accepted > 0 ? BoundaryCpu(kPopulation, generations) / static_cast<double>(accepted) * 1e6
                   : 0.0;
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  std::vector<int> counts{10, 100, 1000};
  int one = 0;  // measure this many workers and print one line (a fresh process per count)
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
