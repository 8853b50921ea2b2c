#include "server/http/dashboard.h"

#include <httplib.h>

#include <algorithm>
#include <chrono>

#include <fmt/format.h>

#include "common/genome/genome_proto.h"
#include "common/io/csv.h"
#include "common/io/file.h"
#include "common/io/proto_json.h"
#include "common/rpc/task_codec.h"
#include "common/spec/spec_text.h"
#include "common/web/dashboard_page.h"
#include "common/web/html.h"
#include "common/web/replay_page.h"
#include "common/web/report_page.h"
#include "ero/v1/results.pb.h"
#include "server/project/project_spec.h"
#include "server/project/results_writer.h"

namespace ero {
namespace {

constexpr const char* kJson = "application/json";

// Every string compared in full, so the time taken says nothing of where they differ.
bool SameToken(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return diff == 0;
}

void Error(httplib::Response& res, int code, const std::string& message) {
  res.status = code;
  res.set_content(fmt::format("{{\"error\":{}}}\n", web::JsonString(message)), kJson);
}

// The id in the path (digits, by the route's pattern); 0, no project, when out of range.
std::uint64_t ProjectId(const httplib::Request& req) {
  try {
    return std::stoull(req.matches[1].str());
  } catch (const std::exception&) {
    return 0;
  }
}

// Counts itself in `counter` while it lives.
struct Counted {
  explicit Counted(std::atomic<int>& c) : counter(c) { ++counter; }
  ~Counted() { --counter; }
  std::atomic<int>& counter;
};

double UnixMillis() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

Dashboard::Dashboard(DashboardOptions options, Scheduler& scheduler, FolderOf folder_of)
    : options_(std::move(options)), scheduler_(scheduler), folder_of_(std::move(folder_of)) {}

Dashboard::~Dashboard() { Stop(); }

StatusOr<std::unique_ptr<Dashboard>> Dashboard::Start(DashboardOptions options,
                                                     Scheduler& scheduler, FolderOf folder_of) {
  const std::size_t colon = options.listen.rfind(':');
  int port = -1;
  if (colon != std::string::npos) {
    try {
      std::size_t used = 0;
      port = std::stoi(options.listen.substr(colon + 1), &used);
      if (used != options.listen.size() - colon - 1) port = -1;
    } catch (const std::exception&) {
      port = -1;
    }
  }
  if (colon == std::string::npos || colon == 0 || port < 0 || port > 65535) {
    return InvalidArgumentError(
        fmt::format("--http: '{}' is not host:port (e.g. 127.0.0.1:8080)", options.listen));
  }
  std::string host = options.listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);

  std::unique_ptr<Dashboard> d(new Dashboard(std::move(options), scheduler, std::move(folder_of)));
  d->host_ = host;
  const TlsFiles& tls = d->options_.tls;
  if (!tls.cert.empty() || !tls.key.empty()) {
    auto ssl = std::make_unique<httplib::SSLServer>(tls.cert.c_str(), tls.key.c_str());
    if (!ssl->is_valid()) {
      return FailedPreconditionError(fmt::format(
          "--http: cannot use the TLS certificate {} with the key {}", tls.cert, tls.key));
    }
    d->server_ = std::move(ssl);
    d->https_ = true;
  } else {
    d->server_ = std::make_unique<httplib::Server>();
  }
  d->Routes();
  if (port == 0) {
    d->port_ = d->server_->bind_to_any_port(host);
  } else {
    d->port_ = d->server_->bind_to_port(host, port) ? port : -1;
  }
  if (d->port_ <= 0) {
    return FailedPreconditionError(
        fmt::format("--http: cannot listen on {} (in use, or not an address of this machine)",
                    d->options_.listen));
  }
  Dashboard* raw = d.get();
  d->thread_ = std::thread([raw] { raw->server_->listen_after_bind(); });
  return d;
}

void Dashboard::Stop() {
  if (stopping_.exchange(true)) return;
  if (server_) server_->stop();
  if (thread_.joinable()) thread_.join();
}

std::string Dashboard::url() const {
  const bool v6 = host_.find(':') != std::string::npos;
  return fmt::format("{}://{}{}{}:{}/", https_ ? "https" : "http", v6 ? "[" : "", host_,
                     v6 ? "]" : "", port_);
}

std::string Dashboard::ProjectsJson(std::string* signature) const {
  std::string out = "[";
  std::string sig;
  bool first = true;
  for (const v1::ProjectStatus& p : scheduler_.List()) {
    out += (first ? "" : ",") + ToJson(p, false, true);
    first = false;
    sig += fmt::format("{}:{}:{}:{}:{};", p.id(), static_cast<int>(p.state()), p.generation(),
                       p.tasks_finished(), p.tasks_in_flight());
  }
  if (signature) *signature = sig;
  return out + "]";
}

StatusOr<std::shared_future<StatusOr<std::string>>> Dashboard::Replay(std::uint64_t project,
                                                                      int generation,
                                                                      int environment) {
  const ReplayKey key{project, generation, environment};
  {
    std::lock_guard lock(replays_mutex_);
    const auto cached = replays_.find(key);
    if (cached != replays_.end()) return cached->second;
  }
  // The individual as the run recorded it: its genome and seeds.
  const std::filesystem::path file = folder_of_(project) / "best" / BestFileName(generation);
  const StatusOr<std::string> text = ReadTextFile(file);
  if (!text.ok()) {
    return NotFoundError(fmt::format("project {} has no best individual of generation {} yet",
                                     project, generation));
  }
  v1::IndividualRecord record;
  if (Status parsed = ParseJson(*text, &record); !parsed.ok()) return parsed.WithPrefix(file.string());
  StatusOr<Genome> genome = FromProto(record.genome(), WireLimits());
  if (!genome.ok()) return genome.status().WithPrefix(file.string() + ": genome");
  ERO_ASSIGN_OR_RETURN(const v1::ProjectStatus status, scheduler_.Get(project));

  auto promise = std::make_shared<std::promise<StatusOr<std::string>>>();
  std::shared_future<StatusOr<std::string>> future = promise->get_future().share();
  const std::string title = fmt::format("{}, generation {}: the best ({:.3f})", status.name(),
                                        generation, record.fitness());
  // The recorded fitness is the replayed test's own only with one environment (else their
  // minimum, 3.4).
  const bool comparable = record.evaluations_size() == 1;
  const double fitness = record.fitness();
  {
    // In the cache before the task is asked for, so that viewers asking at once share it.
    std::lock_guard lock(replays_mutex_);
    const auto [it, added] = replays_.emplace(key, future);
    if (!added) return it->second;
    replay_order_.push_back(key);
    while (static_cast<int>(replay_order_.size()) > std::max(1, options_.replay_cache)) {
      replays_.erase(replay_order_.front());
      replay_order_.pop_front();
    }
  }
  Status asked = scheduler_.RequestReplay(
      project, *genome, environment, EvaluationSeed(record.seed(), record.learning_seed()),
      /*steps_per_frame=*/2,
      [promise, title, comparable, fitness](StatusOr<v1::Replay> replay) {
        if (!replay.ok()) {
          promise->set_value(replay.status());
          return;
        }
        replay->set_title(title);
        if (comparable) {
          replay->set_recorded_fitness(fitness);
          replay->set_has_recorded_fitness(true);
        }
        promise->set_value(web::ReplayData(*replay));
      });
  if (!asked.ok()) {
    // Not asked: a later request tries again. (A viewer that shared the entry meanwhile gets
    // this error through the future.)
    promise->set_value(asked);
    std::lock_guard lock(replays_mutex_);
    replays_.erase(key);
    replay_order_.erase(std::remove(replay_order_.begin(), replay_order_.end(), key),
                        replay_order_.end());
    return asked;
  }
  return future;
}

std::string Dashboard::CompatibilityOf(std::uint64_t project) {
  const StatusOr<v1::ProjectStatus> status = scheduler_.Get(project);
  if (!status.ok()) return "";
  const int generation = static_cast<int>(status->generation());
  {
    std::lock_guard lock(compatibility_mutex_);
    const auto it = compatibility_.find(project);
    if (it != compatibility_.end() && it->second.first == generation) return it->second.second;
  }
  // None while a generation is being finished or split into species: the next drawing has it.
  int of = 0;
  const StatusOr<CompatibilityMap> map = scheduler_.Compatibility(project, 150, &of);
  if (!map.ok()) return "";
  std::string json = web::CompatibilityJson(map->population, of, map->species, map->distance);
  std::lock_guard lock(compatibility_mutex_);
  compatibility_[project] = {generation, json};  // as the status said: at worst computed again
  return json;
}

void Dashboard::Routes() {
  httplib::Server& s = *server_;
  // The token, on every request: a header for programs, ?token= for a browser's page.
  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    if (options_.token.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::string given;
    const std::string header = req.get_header_value("Authorization");
    if (header.rfind("Bearer ", 0) == 0) given = header.substr(7);
    if (given.empty() && req.has_param("token")) given = req.get_param_value("token");
    if (!given.empty() && SameToken(given, options_.token)) {
      return httplib::Server::HandlerResponse::Unhandled;
    }
    Error(res, 401,
          given.empty() ? "this server needs its client token: open the dashboard as "
                          "URL/?token=TOKEN, or send 'Authorization: Bearer TOKEN'"
                        : "wrong token");
    return httplib::Server::HandlerResponse::Handled;
  });

  const std::string page = web::DashboardPage();
  s.Get("/", [page](const httplib::Request&, httplib::Response& res) {
    res.set_content(page, "text/html; charset=utf-8");
  });
  s.Get("/api/projects", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(fmt::format("{{\"projects\":{}}}\n", ProjectsJson(nullptr)), kJson);
  });
  s.Get("/api/workers", [this](const httplib::Request&, httplib::Response& res) {
    std::string out = "{\"workers\":[";
    bool first = true;
    for (const v1::WorkerInfo& w : scheduler_.Workers()) {
      out += (first ? "" : ",") + ToJson(w, false, true);
      first = false;
    }
    res.set_content(out + "]}\n", kJson);
  });
  // The statistics the scheduler keeps: every finished generation, and the activity samples
  // of the efficiency graph (Fig. 2.15).
  s.Get(R"(/api/projects/(\d+))", [this](const httplib::Request& req, httplib::Response& res) {
    const StatusOr<v1::ProjectStatistics> stats = scheduler_.Statistics(ProjectId(req));
    if (!stats.ok()) return Error(res, 404, stats.status().message());
    res.set_content(ToJson(*stats, false, true) + "\n", kJson);
  });
  // The graphs' data of a project, from its results folder (web/report_page.h).
  s.Get(R"(/api/projects/(\d+)/run)", [this](const httplib::Request& req, httplib::Response& res) {
    const std::uint64_t id = ProjectId(req);
    if (!scheduler_.Get(id).ok()) return Error(res, 404, fmt::format("no project {}", id));
    const std::filesystem::path folder = folder_of_(id);
    const StatusOr<v1::ProjectSpec> spec = LoadSpecFile(folder / "spec.txtpb");
    if (!spec.ok()) return Error(res, 404, spec.status().message());
    StatusOr<web::RunTables> read = web::ReadRunTables(folder);
    if (!read.ok()) return Error(res, 503, read.status().message());
    web::RunTables tables = *std::move(read);
    tables.compatibility = CompatibilityOf(id);
    StatusOr<web::RunData> data = web::MakeRunData(*spec, tables);
    if (!data.ok()) return Error(res, 503, data.status().message());
    res.set_content(data->json + "\n", kJson);
  });
  // A long poll: the project's status once generation G has finished (without G: the
  // generation in progress now), or it stopped, or after `timeout` seconds (at most 60) as it
  // is then; `delay` seconds (at most 5) later still, when asked (the browser tests give the
  // page that long to show it).
  s.Get(R"(/api/projects/(\d+)/wait)", [this](const httplib::Request& req, httplib::Response& res) {
    const std::uint64_t id = ProjectId(req);
    const StatusOr<v1::ProjectStatus> now = scheduler_.Get(id);
    if (!now.ok()) return Error(res, 404, now.status().message());
    long generation = static_cast<long>(now->generation());
    double timeout = 30.0;
    double delay = 0.0;
    try {
      if (req.has_param("delay")) delay = std::clamp(std::stod(req.get_param_value("delay")), 0.0, 5.0);
      if (req.has_param("generation")) generation = std::stol(req.get_param_value("generation"));
      if (req.has_param("timeout")) timeout = std::stod(req.get_param_value("timeout"));
    } catch (const std::exception&) {
      return Error(res, 400, "generation and timeout must be numbers");
    }
    timeout = std::clamp(timeout, 0.0, 60.0);
    const Counted waiting(waits_);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout);
    for (;;) {
      const StatusOr<v1::ProjectStatus> status = scheduler_.Get(id);
      if (!status.ok()) return Error(res, 404, status.status().message());
      const bool done = static_cast<long>(status->generation()) > generation ||
                        status->state() != v1::PROJECT_RUNNING;
      if (done || stopping_ || std::chrono::steady_clock::now() >= deadline) {
        if (delay > 0.0 && !stopping_) std::this_thread::sleep_for(std::chrono::duration<double>(delay));
        res.set_content(ToJson(*status, false, true) + "\n", kJson);
        return;
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(options_.poll_seconds));
    }
  });
  // The 3D replay of a generation's best individual (default: the last finished generation's),
  // in one of its environments (default 0), recorded by a worker: the viewer's data
  // (docs/replay.md). Waits up to `timeout` seconds (default 60, at most 300) for a worker.
  s.Get(R"(/api/projects/(\d+)/replay)", [this](const httplib::Request& req, httplib::Response& res) {
    const std::uint64_t id = ProjectId(req);
    const StatusOr<v1::ProjectStatus> status = scheduler_.Get(id);
    if (!status.ok()) return Error(res, 404, status.status().message());
    long generation = status->has_last() ? static_cast<long>(status->last().generation()) : -1;
    long environment = 0;
    double timeout = 60.0;
    try {
      if (req.has_param("generation")) generation = std::stol(req.get_param_value("generation"));
      if (req.has_param("environment")) environment = std::stol(req.get_param_value("environment"));
      if (req.has_param("timeout")) timeout = std::stod(req.get_param_value("timeout"));
    } catch (const std::exception&) {
      return Error(res, 400, "generation, environment and timeout must be numbers");
    }
    if (generation < 0 || generation > 1000000) {
      return Error(res, 404, status->has_last()
                                 ? fmt::format("generation: {} is not one of project {}'s", generation, id)
                                 : fmt::format("project {} has no finished generation yet", id));
    }
    if (environment < 0 || environment > 1000) {
      return Error(res, 400, fmt::format("environment: {} is out of range", environment));
    }
    StatusOr<std::shared_future<StatusOr<std::string>>> replay =
        Replay(id, static_cast<int>(generation), static_cast<int>(environment));
    if (!replay.ok()) {
      const int code = replay.status().code() == StatusCode::kNotFound          ? 404
                       : replay.status().code() == StatusCode::kInvalidArgument ? 400
                                                                                 : 503;
      return Error(res, code, replay.status().message());
    }
    const Counted waiting(waits_);
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration<double>(std::clamp(timeout, 0.0, 300.0));
    while (replay->wait_for(std::chrono::milliseconds(200)) != std::future_status::ready) {
      if (stopping_ || std::chrono::steady_clock::now() >= deadline) {
        return Error(res, 503, fmt::format("no worker has recorded the replay yet ({} connected); "
                                           "it stays queued: ask again",
                                           scheduler_.Workers().size()));
      }
    }
    const StatusOr<std::string>& data = replay->get();
    if (!data.ok()) {
      // Not kept: the next request asks the workers again.
      const ReplayKey key{id, static_cast<int>(generation), static_cast<int>(environment)};
      std::lock_guard lock(replays_mutex_);
      replays_.erase(key);
      replay_order_.erase(std::remove(replay_order_.begin(), replay_order_.end(), key),
                          replay_order_.end());
      return Error(res, 503, data.status().message());
    }
    res.set_content(*data + "\n", kJson);
  });
  // Server-sent events: every project's status at once, then again whenever one changes
  // (state, generation, tasks done), with the server's clock (unix ms) when it saw the change;
  // a comment every 15 s keeps proxies from closing the stream.
  s.Get("/api/events", [this](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-cache");
    auto last = std::make_shared<std::string>();
    auto quiet = std::make_shared<double>(0.0);
    auto counted = std::make_shared<Counted>(streams_);
    res.set_chunked_content_provider(
        "text/event-stream", [this, last, quiet, counted](std::size_t, httplib::DataSink& sink) {
          if (stopping_) return false;
          std::string signature;
          const std::string projects = ProjectsJson(&signature);
          if (signature != *last) {
            *last = signature;
            *quiet = 0.0;
            const std::string event = fmt::format(
                "retry: 1000\ndata: {{\"server_ms\":{:.0f},\"projects\":{}}}\n\n", UnixMillis(),
                projects);
            if (!sink.write(event.data(), event.size())) return false;
          } else if ((*quiet += options_.poll_seconds) >= 15.0) {
            *quiet = 0.0;
            if (!sink.write(": still here\n\n", 14)) return false;
          }
          std::this_thread::sleep_for(std::chrono::duration<double>(options_.poll_seconds));
          return !stopping_.load();
        });
  });
}

}  // namespace ero
