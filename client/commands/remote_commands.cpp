#include "client/commands/remote_commands.h"

#include <fmt/format.h>
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <ostream>
#include <thread>

#include "common/cli/exit_codes.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/rpc/auth.h"
#include "common/rpc/project_state.h"
#include "common/rpc/task_codec.h"
#include "ero/v1/service.grpc.pb.h"
#include "server/project/project_spec.h"

namespace ero {
namespace {

namespace fs = std::filesystem;

std::unique_ptr<v1::ProjectService::Stub> Connect(const RemoteArgs& remote) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(kMaxMessageBytes);
  args.SetMaxSendMessageSize(kMaxMessageBytes);
  return v1::ProjectService::NewStub(grpc::CreateCustomChannel(
      remote.server, remote.credentials ? remote.credentials : grpc::InsecureChannelCredentials(),
      args));
}

// A call's token and its deadline, `seconds` from now (none when 0: a stream that lasts as long
// as the project).
void Prepare(grpc::ClientContext& context, const RemoteArgs& remote, double seconds) {
  AddToken(context, remote.token);
  if (seconds > 0.0) {
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::milliseconds(static_cast<long>(seconds * 1000)));
  }
}

void Prepare(grpc::ClientContext& context, const RemoteArgs& remote) {
  Prepare(context, remote, remote.timeout);
}

// The message and exit code of a failed call (common/cli/exit_codes.h).
int Fail(const RemoteArgs& remote, const grpc::Status& status, std::ostream& err) {
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      err << fmt::format("error: cannot reach server at {}: {}\n", remote.server,
                         status.error_message());
      return exit_code::kUnreachable;
    case grpc::StatusCode::PERMISSION_DENIED:
    case grpc::StatusCode::UNAUTHENTICATED:
      err << fmt::format("error: server at {} refused this client: {}\n", remote.server,
                         status.error_message());
      return exit_code::kUnreachable;
    case grpc::StatusCode::NOT_FOUND:
      err << "error: " << status.error_message() << "\n";
      return exit_code::kNoProject;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
      err << "error: " << status.error_message() << "\n";
      return exit_code::kRefused;
    default:
      err << fmt::format("error: server at {}: {}\n", remote.server, status.error_message());
      return exit_code::kServerError;
  }
}

std::string Duration(double seconds) {
  const long s = static_cast<long>(seconds);
  return s >= 3600 ? fmt::format("{}h{:02}m{:02}s", s / 3600, s / 60 % 60, s % 60)
                   : fmt::format("{}m{:02}s", s / 60, s % 60);
}

std::string StatusText(const v1::ProjectStatus& s) {
  std::string text = fmt::format(
      "project     {} '{}'\n"
      "state       {}{}\n"
      "generation  {} of {}\n",
      s.id(), s.name(), ProjectStateName(s.state()), s.error().empty() ? "" : ": " + s.error(),
      s.generation(), s.generations());
  if (s.has_last()) {
    text += fmt::format("best        {:.3f} (generation {})\nmean        {:.3f}\nspecies     {}\n",
                        s.last().best_fitness(), s.last().generation(), s.last().mean_fitness(),
                        s.last().species());
  }
  // What "workers 0" means depends on the state.
  std::string workers = fmt::format("{}", s.workers());
  if (s.workers() == 0 && s.state() == v1::PROJECT_PAUSED) {
    workers += fmt::format(" (paused: no task is handed out until `ero resume {}`)", s.id());
  } else if (s.workers() == 0 && s.state() == v1::PROJECT_RUNNING) {
    workers += " (no worker holds a task of it now: are any connected? `ero workers`)";
  } else if (s.state() != v1::PROJECT_RUNNING && s.state() != v1::PROJECT_PAUSED) {
    workers += " (the project has ended)";
  }
  text += fmt::format(
      "tasks       {} done, {} in flight, {} queued ({} made{})\n"
      "workers     {}\n"
      "runtime     {}\n",
      s.tasks_finished(), s.tasks_in_flight(), s.tasks_queued(), s.tasks_generated(),
      s.tasks_carried() > 0 ? fmt::format("; {} elites' results carried over", s.tasks_carried())
                            : std::string(),
      workers, Duration(s.runtime_seconds()));
  if (s.tasks_failed() > 0) {
    text += fmt::format("given up    {} tasks: every attempt was lost; recorded as failed, fitness 0\n",
                        s.tasks_failed());
  }
  if (s.alarms() > 0) {
    text += fmt::format("alarms      {} best{} lost distance at the integration check; the last: {}\n",
                        s.alarms(), s.alarms() == 1 ? "" : "s", s.last_alarm());
  }
  return text;
}

std::string Bar(double fraction, int width) {
  const int full = static_cast<int>(fraction * width + 0.5);
  return std::string(static_cast<std::size_t>(std::clamp(full, 0, width)), '#') +
         std::string(static_cast<std::size_t>(width - std::clamp(full, 0, width)), '.');
}

}  // namespace

int RunSubmit(const RemoteArgs& remote, const std::string& spec_path,
              const SpecOverrides& overrides, std::ostream& out, std::ostream& err) {
  StatusOr<v1::ProjectSpec> spec = LoadSpecWithOverrides(spec_path, overrides);
  if (!spec.ok()) {
    err << "error: " << spec.status().message() << "\n";
    return exit_code::OfInput(spec.status());
  }
  // Checked here too, so that a mistake is named before anything is sent.
  if (StatusOr<ProjectOptions> options = ProjectFromSpec(*spec); !options.ok()) {
    err << "error: " << spec_path << ": " << options.status().message() << "\n";
    return exit_code::kBadInput;
  }
  v1::SubmitProjectRequest request;
  *request.mutable_spec() = *std::move(spec);
  v1::SubmitProjectResponse response;
  grpc::ClientContext context;
  Prepare(context, remote);
  const grpc::Status status = Connect(remote)->SubmitProject(&context, request, &response);
  if (!status.ok()) return Fail(remote, status, err);
  out << response.project_id() << "\n";
  return 0;
}

int RunList(const RemoteArgs& remote, std::ostream& out, std::ostream& err) {
  v1::ListProjectsResponse response;
  grpc::ClientContext context;
  Prepare(context, remote);
  const grpc::Status status =
      Connect(remote)->ListProjects(&context, v1::ListProjectsRequest(), &response);
  if (!status.ok()) return Fail(remote, status, err);
  if (remote.json) {
    out << ToScriptJson(response);
    return 0;
  }
  // Columns as wide as their widest cell: ids of any length stay aligned.
  std::size_t id = 2, name = 4;
  for (const v1::ProjectStatus& s : response.projects()) {
    id = std::max(id, std::to_string(s.id()).size());
    name = std::max(name, std::min<std::size_t>(s.name().size(), 40));
  }
  out << fmt::format("{:>{}}  {:<{}}  {:<9} {:>11} {:>10} {:>10}\n", "id", id, "name", name,
                     "state", "generation", "best", "runtime");
  for (const v1::ProjectStatus& s : response.projects()) {
    out << fmt::format("{:>{}}  {:<{}}  {:<9} {:>5}/{:<5} {:>10} {:>10}\n", s.id(), id,
                       s.name().substr(0, 40), name, ProjectStateName(s.state()), s.generation(),
                       s.generations(),
                       s.has_last() ? fmt::format("{:.3f}", s.last().best_fitness()) : "-",
                       Duration(s.runtime_seconds()));
  }
  return 0;
}

int RunStatus(const RemoteArgs& remote, std::uint64_t project, std::ostream& out,
              std::ostream& err) {
  v1::ProjectRequest request;
  request.set_project_id(project);
  v1::ProjectStatus response;
  grpc::ClientContext context;
  Prepare(context, remote);
  const auto stub = Connect(remote);
  const grpc::Status status = stub->GetProject(&context, request, &response);
  if (!status.ok()) return Fail(remote, status, err);
  // The workers of the whole server, for the summary line.
  v1::ListWorkersResponse workers;
  grpc::ClientContext workers_context;
  Prepare(workers_context, remote);
  stub->ListWorkers(&workers_context, v1::ListWorkersRequest(), &workers).ok();
  if (remote.json) {
    out << ToScriptJson(response);
    return 0;
  }
  out << StatusText(response);
  out << fmt::format("server      {} workers connected\n", workers.workers_size());
  return 0;
}

int RunWatch(const RemoteArgs& remote, std::uint64_t project, std::ostream& out,
             std::ostream& err) {
  v1::ProjectRequest request;
  request.set_project_id(project);
  std::mutex mutex;            // `out` is shared with the progress line's thread
  bool transient = false;      // a progress line is on the terminal now
  auto line = [&](const std::string& text) {
    std::lock_guard lock(mutex);
    if (transient) out << "\r" << std::string(79, ' ') << "\r";
    transient = false;
    out << text << "\n";
    out.flush();
  };
  v1::ProjectState state = v1::PROJECT_STATE_UNSPECIFIED;
  long last = -1;              // the last generation printed
  bool header = false;
  bool connected_once = false;
  bool away = false;           // the server went away; reconnecting
  std::uint64_t finished_at_start = 0;  // tasks done when the generation in progress began
  for (;;) {
    grpc::ClientContext context;
    Prepare(context, remote, 0.0);
    const auto stub = Connect(remote);
    std::unique_ptr<grpc::ClientReader<v1::WatchEvent>> reader =
        stub->WatchProject(&context, request);
    // On a terminal, the generation in progress: its tasks done of all, every second.
    std::atomic<bool> reading{true};
    std::thread progress;
    if (remote.tty) {
      progress = std::thread([&] {
        while (reading) {
          for (int i = 0; i < 10 && reading; ++i) {
            std::this_thread::sleep_for(std::chrono::milliseconds(100));
          }
          if (!reading) break;
          v1::ProjectStatus s;
          grpc::ClientContext c;
          Prepare(c, remote, 5.0);
          if (!stub->GetProject(&c, request, &s).ok() || s.state() != v1::PROJECT_RUNNING) continue;
          std::lock_guard lock(mutex);
          const std::uint64_t done = s.tasks_finished() - std::min(s.tasks_finished(), finished_at_start);
          const std::uint64_t total = done + s.tasks_in_flight() + s.tasks_queued();
          out << "\r" << fmt::format("gen {:4} [{}] {:>6}/{:<6} tasks, {} in flight", s.generation(),
                                     Bar(total ? static_cast<double>(done) / static_cast<double>(total) : 0.0, 30),
                                     done, total, s.tasks_in_flight()).substr(0, 79);
          out.flush();
          transient = true;
        }
      });
    }
    v1::WatchEvent event;
    while (reader->Read(&event)) {
      const v1::ProjectStatus& s = event.status();
      connected_once = true;
      if (away) {
        line("reconnected");
        away = false;
      }
      if (!header) {
        line(fmt::format("project {} '{}': population {}, {} generations", s.id(),
                         s.name().substr(0, 30), s.population_size(), s.generations()));
        header = true;
      }
      for (const v1::GenerationStats& g : event.generations()) {
        if (static_cast<long>(g.generation()) <= last) continue;
        if (last >= 0 && static_cast<long>(g.generation()) > last + 1) {
          line(fmt::format("gen {}-{} finished while the server was away (ero stats {})", last + 1,
                           g.generation() - 1, project));
        }
        // 80 columns: 12 + 5 + 13 + 12 + 8 + 14 + up to 16.
        const double done = static_cast<double>(g.generation() + 1) / std::max(1u, s.generations());
        line(fmt::format("[{}] gen {:4} best {:8.3f} mean {:8.3f} species {:3} evals/s {:6.1f}",
                         Bar(done, 10), g.generation(), g.best_fitness(), g.mean_fitness(),
                         g.species(), g.evaluations_per_second()));
        last = g.generation();
      }
      // A generation ended (or this is the first news): its successor's tasks count from here.
      if (!event.generations().empty() || finished_at_start == 0) {
        std::lock_guard lock(mutex);
        finished_at_start = s.tasks_finished();
      }
      if (s.state() != state) {
        state = s.state();
        if (state != v1::PROJECT_RUNNING || event.generations_size() == 0) {
          line(fmt::format("{}: {} ({} tasks done, {} in flight, {} workers)",
                           ProjectStateName(state),
                           s.error().empty() ? Duration(s.runtime_seconds()) : s.error(),
                           s.tasks_finished(), s.tasks_in_flight(), s.workers()));
        }
      }
    }
    const grpc::Status status = reader->Finish();
    reading = false;
    if (progress.joinable()) progress.join();
    if (status.ok()) break;
    // A server that went away after we had its stream: wait for it to come back.
    if (connected_once && status.error_code() == grpc::StatusCode::UNAVAILABLE) {
      if (!away) line(fmt::format("server at {} unavailable: reconnecting", remote.server));
      away = true;
      std::this_thread::sleep_for(std::chrono::seconds(1));
      continue;
    }
    return Fail(remote, status, err);
  }
  {
    std::lock_guard lock(mutex);
    if (transient) out << "\r" << std::string(79, ' ') << "\r";
    out.flush();
  }
  return state == v1::PROJECT_FINISHED ? exit_code::kOk : exit_code::kServerError;
}

int RunProjectAction(const RemoteArgs& remote, const std::string& action, std::uint64_t project,
                     std::ostream& out, std::ostream& err) {
  v1::ProjectRequest request;
  request.set_project_id(project);
  v1::ProjectStatus response;
  grpc::ClientContext context;
  Prepare(context, remote);
  auto stub = Connect(remote);
  grpc::Status status;
  if (action == "pause") {
    status = stub->PauseProject(&context, request, &response);
  } else if (action == "resume") {
    status = stub->ResumeProject(&context, request, &response);
  } else if (action == "remove") {
    status = stub->RemoveProject(&context, request, &response);
  } else {
    err << "error: unknown action '" << action << "'\n";
    return exit_code::kUsage;
  }
  if (!status.ok()) return Fail(remote, status, err);
  out << fmt::format("project {}: {}\n", project, ProjectStateName(response.state()));
  return 0;
}

int RunDownload(const RemoteArgs& remote, std::uint64_t project, const std::string& folder,
                bool overwrite, std::ostream& out, std::ostream& err) {
  std::error_code ec;
  if (fs::exists(folder, ec) && !fs::is_directory(folder, ec)) {
    err << fmt::format("error: -o {}: a file, not a folder\n", folder);
    return exit_code::kBadInput;
  }
  const bool occupied = fs::exists(folder, ec) && !fs::is_empty(folder, ec);
  if (occupied && !overwrite) {
    err << fmt::format("error: {} is not empty (--overwrite replaces it)\n", folder);
    return exit_code::kBadInput;
  }
  // --overwrite replaces the whole folder, so it must be a results folder: never a home.
  if (occupied && !fs::exists(fs::path(folder) / "spec.txtpb", ec)) {
    err << fmt::format("error: {} holds no run (no spec.txtpb): --overwrite replaces results "
                       "folders only\n", folder);
    return exit_code::kBadInput;
  }
  v1::ProjectRequest request;
  request.set_project_id(project);
  grpc::ClientContext context;
  Prepare(context, remote, std::max(remote.timeout, 600.0));
  std::unique_ptr<grpc::ClientReader<v1::FileChunk>> reader =
      Connect(remote)->DownloadResults(&context, request);
  // Files are gathered whole, then written, so a broken download leaves no half file behind.
  std::map<std::string, std::string> files;
  v1::FileChunk chunk;
  long bytes = 0;
  while (reader->Read(&chunk)) {
    const fs::path path(chunk.path());
    if (chunk.path().empty() || path.is_absolute() ||
        std::any_of(path.begin(), path.end(), [](const fs::path& p) { return p == ".."; })) {
      err << fmt::format("error: the server sent a file outside the folder: '{}'\n", chunk.path());
      context.TryCancel();
      reader->Finish();
      return exit_code::kServerError;
    }
    files[chunk.path()] += chunk.data();
    bytes += static_cast<long>(chunk.data().size());
  }
  const grpc::Status status = reader->Finish();
  if (!status.ok()) return Fail(remote, status, err);
  // Written beside it, then swapped in whole: no file of an older download stays behind, and
  // a failure leaves the old folder as it was.
  fs::path target_dir = fs::path(folder).lexically_normal();
  if (target_dir.filename().empty()) target_dir = target_dir.parent_path();  // "dir/"
  const fs::path fresh = target_dir.string() + ".download";
  const fs::path old = target_dir.string() + ".replaced";
  fs::remove_all(fresh, ec);
  for (const auto& [path, data] : files) {
    const fs::path target = fresh / path;
    fs::create_directories(target.parent_path(), ec);
    if (Status s = WriteTextFileAtomically(target, data); !s.ok()) {
      err << "error: " << s.message() << "\n";
      fs::remove_all(fresh, ec);
      return exit_code::kBadInput;
    }
  }
  fs::create_directories(fresh, ec);  // (a project without files yet)
  fs::remove_all(old, ec);
  const bool had = fs::exists(target_dir, ec);
  if (had) fs::rename(target_dir, old, ec);
  if (!ec) {
    fs::rename(fresh, target_dir, ec);
    if (ec && had) {
      std::error_code back;
      fs::rename(old, target_dir, back);  // the old folder as it was
    }
  }
  if (ec) {
    err << fmt::format("error: -o {}: {}\n", folder, ec.message());
    fs::remove_all(fresh, ec);
    return exit_code::kBadInput;
  }
  fs::remove_all(old, ec);
  out << fmt::format("{} files, {:.1f} MB in {}\n", files.size(), static_cast<double>(bytes) / 1e6, folder);
  return 0;
}

std::string WorkersTable(const v1::ListWorkersResponse& response) {
  std::string out;
  // Columns as wide as their widest cell: ids of 12 digits, long host names stay aligned.
  std::size_t id = 2, name = 4;
  for (const v1::WorkerInfo& w : response.workers()) {
    id = std::max(id, std::to_string(w.id()).size());
    name = std::max(name, std::min<std::size_t>(w.name().size(), 48));
  }
  out += fmt::format("{:>{}}  {:<{}}  {:>7} {:>9} {:>10} {:>10} {:>8}\n", "id", id, "name", name,
                     "threads", "in flight", "done", "connected", "idle");
  for (const v1::WorkerInfo& w : response.workers()) {
    out += fmt::format("{:>{}}  {:<{}}  {:>7} {:>9} {:>10} {:>10} {:>7.1f}s\n", w.id(), id,
                       w.name().substr(0, 48), name, w.threads(), w.tasks_in_flight(),
                       w.tasks_done(), Duration(w.connected_seconds()), w.idle_seconds());
  }
  return out;
}

int RunWorkers(const RemoteArgs& remote, std::ostream& out, std::ostream& err) {
  v1::ListWorkersResponse response;
  grpc::ClientContext context;
  Prepare(context, remote);
  const grpc::Status status =
      Connect(remote)->ListWorkers(&context, v1::ListWorkersRequest(), &response);
  if (!status.ok()) return Fail(remote, status, err);
  if (remote.json) {
    out << ToScriptJson(response);
    return 0;
  }
  out << WorkersTable(response);
  return 0;
}

int RunStats(const RemoteArgs& remote, std::uint64_t project, std::ostream& out,
             std::ostream& err) {
  v1::ProjectRequest request;
  request.set_project_id(project);
  v1::ProjectStatistics response;
  grpc::ClientContext context;
  Prepare(context, remote);
  const grpc::Status status = Connect(remote)->GetStatistics(&context, request, &response);
  if (!status.ok()) return Fail(remote, status, err);
  if (remote.json) {
    out << ToScriptJson(response);
    return 0;
  }
  out << "seconds,in_flight,queued\n";
  for (const v1::ActivitySample& a : response.activity()) {
    out << fmt::format("{:.1f},{},{}\n", a.seconds(), a.in_flight(), a.queued());
  }
  return 0;
}

}  // namespace ero
