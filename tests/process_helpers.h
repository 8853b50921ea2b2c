// Helpers of the tests that start the real binaries (system_test.cpp, fault_test.cpp): child
// processes with their output in log files, an ero-server on a free loopback port, workers,
// the ero client, folders compared file by file.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_files.h"

extern char** environ;

namespace ero::proc {

namespace fs = std::filesystem;

// Polls `done` every `every` until it holds or `seconds` have passed: a deadline, not a count of
// polls (each poll may start a process, whose time a loaded machine stretches). Returns whether
// it held.
template <typename Done>
bool WaitUntil(double seconds, Done done,
               std::chrono::milliseconds every = std::chrono::milliseconds(100)) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(seconds * 1000));
  while (true) {
    if (done()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(every);
  }
}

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
  // Whether it has ended (reaped then; Wait() is not needed).
  bool Exited() {
    if (waited_) return true;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) != pid_) return false;
    waited_ = true;
    return true;
  }

 private:
  pid_t pid_ = -1;
  bool waited_ = false;
};


struct Output {
  int code = -1;
  std::string text;  // stdout and stderr
};

// Runs `argv` to its end, its output in `log`.
inline Output RunToEnd(const std::vector<std::string>& argv, const fs::path& log) {
  Process p(argv, log);
  Output out;
  out.code = p.Wait();
  out.text = Read(log);
  return out;
}

// Runs `ero ARGS...` to its end.
inline Output Ero(const fs::path& dir, const std::vector<std::string>& args,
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
  // `listen`: an address to take again after a restart; `data`: the data dir (default
  // DIR/NAME-data).
  Server(const fs::path& dir, const std::string& name,
         const std::vector<std::string>& extra = {}, const std::string& listen = "127.0.0.1:0",
         const fs::path& data = {})
      : log_(dir / (name + ".log")) {
    std::vector<std::string> argv{ERO_SERVER_BIN, "--listen", listen, "--data-dir",
                                  (data.empty() ? dir / (name + "-data") : data).string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    process_ = std::make_unique<Process>(argv, log_);
    const std::regex listening(R"(listening on (127\.0\.0\.1:[0-9]+))");
    WaitUntil(
        30.0,
        [&] {
          std::smatch m;
          const std::string text = Read(log_);
          if (std::regex_search(text, m, listening)) address_ = m[1];
          return !address_.empty();
        },
        std::chrono::milliseconds(50));
  }
  const std::string& address() const { return address_; }
  Process& process() { return *process_; }
  std::string log() const { return Read(log_); }

 private:
  fs::path log_;
  std::unique_ptr<Process> process_;
  std::string address_;
};

inline std::unique_ptr<Process> Worker(const fs::path& dir, const std::string& name,
                                const std::string& server,
                                const std::vector<std::string>& extra = {},
                                const std::vector<std::string>& env = {}) {
  std::vector<std::string> argv{ERO_WORKER_BIN, "--server", server, "--threads", "1", "--name", name};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return std::make_unique<Process>(argv, dir / (name + ".log"), env);
}

}  // namespace ero::proc
