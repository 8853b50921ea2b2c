// The real binaries on loopback: ero-server, ero-worker processes and the ero client.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "io/file.h"

extern char** environ;

namespace ero {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

// A child process with its output in a log file.
class Process {
 public:
  Process(const std::vector<std::string>& argv, const fs::path& log,
          const std::vector<std::string>& env = {}) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    std::vector<std::string> environment(env);
    for (char** e = environ; *e; ++e) environment.emplace_back(*e);
    std::vector<char*> envp;
    for (std::string& e : environment) envp.push_back(e.data());
    envp.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), envp.data()) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Process() {
    if (pid_ > 0 && !waited_) {
      kill(pid_, SIGKILL);
      Wait();
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  void Signal(int signal) const { kill(pid_, signal); }
  // The exit code, or 128 + the signal that ended it.
  int Wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    waited_ = true;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  bool ok() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
  bool waited_ = false;
};

std::string Read(const fs::path& path) {
  StatusOr<std::string> text = ReadTextFile(path);
  return text.ok() ? *text : std::string();
}

struct Output {
  int code = -1;
  std::string text;  // stdout and stderr
};

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("ero_system_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Runs `ero ARGS...` to its end.
Output Ero(const fs::path& dir, const std::vector<std::string>& args,
           const std::vector<std::string>& env = {}) {
  static int calls = 0;
  const fs::path log = dir / ("ero_" + std::to_string(calls++) + ".log");
  std::vector<std::string> argv{ERO_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  Process p(argv, log, env);
  Output out;
  out.code = p.Wait();
  out.text = Read(log);
  return out;
}

// An ero-server on a free loopback port.
class Server {
 public:
  Server(const fs::path& dir, const std::string& name,
         const std::vector<std::string>& extra = {})
      : log_(dir / (name + ".log")) {
    std::vector<std::string> argv{ERO_SERVER_BIN, "--listen", "127.0.0.1:0", "--data-dir",
                                  (dir / (name + "-data")).string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    process_ = std::make_unique<Process>(argv, log_);
    const std::regex listening(R"(listening on (127\.0\.0\.1:[0-9]+))");
    for (int i = 0; i < 200 && address_.empty(); ++i) {
      std::smatch m;
      const std::string text = Read(log_);
      if (std::regex_search(text, m, listening)) address_ = m[1];
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  const std::string& address() const { return address_; }
  Process& process() { return *process_; }
  std::string log() const { return Read(log_); }

 private:
  fs::path log_;
  std::unique_ptr<Process> process_;
  std::string address_;
};

std::unique_ptr<Process> Worker(const fs::path& dir, const std::string& name,
                                const std::string& server) {
  return std::make_unique<Process>(
      std::vector<std::string>{ERO_WORKER_BIN, "--server", server, "--threads", "1", "--name", name},
      dir / (name + ".log"));
}

std::map<std::string, std::string> Folder(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file()) {
      files[fs::relative(entry.path(), dir).generic_string()] = *ReadTextFile(entry.path());
    }
  }
  return files;
}

fs::path WriteSpec(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path path = dir / (name + ".txtpb");
  std::ofstream(path) << text;
  return path;
}

const char* kSpec = R"(name: "system" population_size: 16 generations: 4
                       initial_population: RANDOM evaluation { seconds: 4 })";

// Submits, watches to the end, downloads; returns the folder.
fs::path RunOnServer(const fs::path& dir, const std::string& server, const fs::path& spec,
                     const std::string& name) {
  const Output submitted = Ero(dir, {"submit", spec.string(), "--server", server});
  EXPECT_EQ(submitted.code, 0) << submitted.text;
  const std::string id = submitted.text.substr(0, submitted.text.find('\n'));
  const Output watched = Ero(dir, {"--server", server, "watch", id});
  EXPECT_EQ(watched.code, 0) << watched.text;
  EXPECT_THAT(watched.text, HasSubstr("finished"));
  const fs::path out = dir / name;
  const Output downloaded = Ero(dir, {"download", id, "-o", out.string(), "--server", server});
  EXPECT_EQ(downloaded.code, 0) << downloaded.text;
  return out;
}

TEST(SystemTest, OneSpecGivesOneFolderThroughEroRunAndServersWithOneAndThreeWorkers) {
  const fs::path dir = Scratch("determinism");
  const fs::path spec = WriteSpec(dir, "spec", kSpec);
  const Output local = Ero(dir, {"run", spec.string(), "--out", (dir / "local").string(), "--quiet"});
  ASSERT_EQ(local.code, 0) << local.text;

  Server one(dir, "one");
  ASSERT_FALSE(one.address().empty()) << one.log();
  auto w = Worker(dir, "w", one.address());
  const fs::path by_one = RunOnServer(dir, one.address(), spec, "by_one");

  Server three(dir, "three");
  ASSERT_FALSE(three.address().empty()) << three.log();
  auto a = Worker(dir, "a", three.address());
  auto b = Worker(dir, "b", three.address());
  auto c = Worker(dir, "c", three.address());
  const fs::path by_three = RunOnServer(dir, three.address(), spec, "by_three");
  const Output workers = Ero(dir, {"workers", "--server", three.address()});
  EXPECT_THAT(workers.text, HasSubstr("a"));

  const auto expected = Folder(dir / "local");
  EXPECT_EQ(expected.size(), 9u);  // spec, 3 CSV, 4 best, final population
  EXPECT_EQ(Folder(by_one), expected);
  EXPECT_EQ(Folder(by_three), expected);

  // Workers stop on SIGTERM; the server too.
  a->Signal(SIGTERM);
  EXPECT_EQ(a->Wait(), 0);
  three.process().Signal(SIGTERM);
  EXPECT_EQ(three.process().Wait(), 0);
  EXPECT_THAT(three.log(), HasSubstr("ero-server stopped"));
}

TEST(SystemTest, TwoProjectsAtOnceOnePausedAndResumed) {
  const fs::path dir = Scratch("two");
  const std::string body = R"(population_size: 16 generations: 4 initial_population: RANDOM
                               evaluation { seconds: 4 })";
  const fs::path first = WriteSpec(dir, "first", body + " name: \"first\" seed: 11");
  const fs::path second = WriteSpec(dir, "second", body + " name: \"second\" seed: 12");
  Server server(dir, "server");
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  // Both submitted before any worker comes; the first paused at once.
  ASSERT_EQ(Ero(dir, {"submit", first.string(), "--server", s}).text, "1\n");
  ASSERT_EQ(Ero(dir, {"submit", second.string(), "--server", s}).text, "2\n");
  const Output paused = Ero(dir, {"pause", "1", "--server", s});
  ASSERT_EQ(paused.code, 0) << paused.text;
  EXPECT_THAT(paused.text, HasSubstr("project 1: paused"));
  auto w1 = Worker(dir, "w1", s);
  auto w2 = Worker(dir, "w2", s);
  const Output second_done = Ero(dir, {"watch", "2", "--server", s});
  EXPECT_EQ(second_done.code, 0) << second_done.text;
  // The first has not moved.
  const Output status = Ero(dir, {"status", "1", "--json", "--server", s});
  EXPECT_THAT(status.text, HasSubstr("\"state\": \"PROJECT_PAUSED\""));
  EXPECT_THAT(status.text, HasSubstr("\"tasks_queued\": 16"));
  const Output listed = Ero(dir, {"list", "--server", s});
  EXPECT_THAT(listed.text, HasSubstr("paused"));
  EXPECT_THAT(listed.text, HasSubstr("finished"));
  ASSERT_EQ(Ero(dir, {"resume", "1", "--server", s}).code, 0);
  const Output first_done = Ero(dir, {"watch", "1", "--server", s});
  EXPECT_EQ(first_done.code, 0) << first_done.text;
  // Both downloaded, each what `ero run` makes of its spec.
  for (const auto& [id, spec] : {std::pair{"1", first}, std::pair{"2", second}}) {
    const fs::path got = dir / ("got_" + std::string(id));
    ASSERT_EQ(Ero(dir, {"download", id, "-o", got.string(), "--server", s}).code, 0);
    const fs::path local = dir / ("local_" + std::string(id));
    ASSERT_EQ(Ero(dir, {"run", spec.string(), "--out", local.string(), "--quiet"}).code, 0);
    EXPECT_EQ(Folder(got), Folder(local)) << id;
  }
  // The efficiency data: tasks in flight over time.
  const Output stats = Ero(dir, {"stats", "2", "--server", s});
  EXPECT_EQ(stats.code, 0);
  EXPECT_THAT(stats.text, HasSubstr("seconds,in_flight,queued"));
}

TEST(SystemTest, ClientErrorsSayWhatToDo) {
  const fs::path dir = Scratch("errors");
  Server server(dir, "server");
  ASSERT_FALSE(server.address().empty()) << server.log();
  Output o = Ero(dir, {"status", "7", "--server", server.address()});
  EXPECT_EQ(o.code, 4);
  EXPECT_THAT(o.text, HasSubstr("error: no project 7"));
  // The address from the environment.
  o = Ero(dir, {"list"}, {"ERO_SERVER=" + server.address()});
  EXPECT_EQ(o.code, 0) << o.text;
  EXPECT_THAT(o.text, HasSubstr("state"));
  o = Ero(dir, {"list", "--server", "127.0.0.1:1"});
  EXPECT_EQ(o.code, 3);
  EXPECT_THAT(o.text, HasSubstr("cannot reach server at 127.0.0.1:1"));
  const fs::path bad = WriteSpec(dir, "bad", "population_size: 1");
  o = Ero(dir, {"submit", bad.string(), "--server", server.address()});
  EXPECT_EQ(o.code, 1);
  EXPECT_THAT(o.text, HasSubstr("population_size: must be in [2, 100000], got 1"));
  const fs::path typo = WriteSpec(dir, "typo", "populaton_size: 10");
  o = Ero(dir, {"submit", typo.string(), "--server", server.address()});
  EXPECT_EQ(o.code, 1);
  EXPECT_THAT(o.text, HasSubstr("populaton_size"));
  // A finished project cannot be paused.
  const fs::path tiny = WriteSpec(dir, "tiny", "population_size: 4 generations: 1 evaluation { seconds: 1 }");
  auto w = Worker(dir, "w", server.address());
  ASSERT_EQ(Ero(dir, {"submit", tiny.string(), "--server", server.address()}).code, 0);
  ASSERT_EQ(Ero(dir, {"watch", "1", "--server", server.address()}).code, 0);
  o = Ero(dir, {"pause", "1", "--server", server.address()});
  EXPECT_EQ(o.code, 5);
  EXPECT_THAT(o.text, HasSubstr("project 1 is finished"));
  // Downloading into a folder with files in it.
  const fs::path full = dir / "full";
  fs::create_directories(full);
  std::ofstream(full / "keep.txt") << "x";
  o = Ero(dir, {"download", "1", "-o", full.string(), "--server", server.address()});
  EXPECT_EQ(o.code, 1);
  EXPECT_THAT(o.text, HasSubstr("is not empty"));
  EXPECT_TRUE(fs::exists(full / "keep.txt"));
  // Wrong flags.
  o = Ero(dir, {"status", "--server", server.address()});
  EXPECT_NE(o.code, 0);
  EXPECT_THAT(o.text, HasSubstr("id is required"));
}

TEST(SystemTest, AWorkerKilledMidRunLosesItsTasksToAnother) {
  const fs::path dir = Scratch("killed");
  const fs::path spec = WriteSpec(dir, "spec", R"(name: "killed" population_size: 16 generations: 4
                                   initial_population: RANDOM evaluation { seconds: 30 })");
  Server server(dir, "server", {"--lease-seconds", "2", "--heartbeat-seconds", "0.5"});
  ASSERT_FALSE(server.address().empty()) << server.log();
  const std::string& s = server.address();
  ASSERT_EQ(Ero(dir, {"submit", spec.string(), "--server", s}).code, 0);
  // A worker frozen while it holds a task, then killed.
  auto doomed = Worker(dir, "doomed", s);
  bool holding = false;
  for (int i = 0; i < 100 && !holding; ++i) {
    doomed->Signal(SIGSTOP);
    holding = Ero(dir, {"status", "1", "--server", s}).text.find(" 1 in flight") != std::string::npos;
    if (!holding) {
      doomed->Signal(SIGCONT);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  ASSERT_TRUE(holding) << "the worker never held a task";
  doomed->Signal(SIGKILL);
  doomed->Wait();
  auto survivor = Worker(dir, "survivor", s);
  const Output watched = Ero(dir, {"watch", "1", "--server", s});
  EXPECT_EQ(watched.code, 0) << watched.text;
  EXPECT_THAT(server.log(), HasSubstr("leases expired"));
  const fs::path got = dir / "got";
  ASSERT_EQ(Ero(dir, {"download", "1", "-o", got.string(), "--server", s}).code, 0);
  ASSERT_EQ(Ero(dir, {"run", spec.string(), "--out", (dir / "local").string(), "--quiet"}).code, 0);
  EXPECT_EQ(Folder(got), Folder(dir / "local"));
}

}  // namespace
}  // namespace ero
