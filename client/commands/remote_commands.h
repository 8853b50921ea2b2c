// The client side of ero-server (thesis 2.3): `ero submit | list | status | watch | pause |
// resume | remove | download | workers | stats`. Each returns the process's exit code:
//   0  done
//   1  a local problem: unreadable spec, bad flag, a folder that cannot be written
//   3  cannot reach the server
//   4  no such project
//   5  the server refused (a bad spec, pausing a finished project, ...)
//   6  any other server error
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>

#include <grpcpp/security/credentials.h>

#include "common/spec/spec_overrides.h"
#include "ero/v1/service.pb.h"

namespace ero {

struct RemoteArgs {
  std::string server = "127.0.0.1:50051";
  bool json = false;          // list, status, workers: one JSON document instead of a table
  double timeout = 30.0;      // seconds per call (not for watch)
  std::string token;          // the client token, when the server wants one
  std::shared_ptr<grpc::ChannelCredentials> credentials;  // TLS; null: plaintext
  bool tty = false;           // watch: output is a terminal (a progress line within generations)
};

int RunSubmit(const RemoteArgs& remote, const std::string& spec_path,
              const SpecOverrides& overrides, std::ostream& out, std::ostream& err);
int RunList(const RemoteArgs& remote, std::ostream& out, std::ostream& err);
int RunStatus(const RemoteArgs& remote, std::uint64_t project, std::ostream& out,
              std::ostream& err);
// Until the project ends (exit 0 when finished, 6 when it failed or was removed) or the
// process is interrupted; a line per generation, at most 80 columns; on a terminal also the
// generation in progress. A server that goes away mid-watch is waited for (reconnecting every
// second) and the watch goes on once it is back.
int RunWatch(const RemoteArgs& remote, std::uint64_t project, std::ostream& out,
             std::ostream& err);
// `action`: pause, resume or remove.
int RunProjectAction(const RemoteArgs& remote, const std::string& action, std::uint64_t project,
                     std::ostream& out, std::ostream& err);
// Writes the results folder into `folder` (refused if it holds files, unless `overwrite`).
int RunDownload(const RemoteArgs& remote, std::uint64_t project, const std::string& folder,
                bool overwrite, std::ostream& out, std::ostream& err);
int RunWorkers(const RemoteArgs& remote, std::ostream& out, std::ostream& err);
// `ero workers`' table: its columns as wide as their widest cell.
std::string WorkersTable(const v1::ListWorkersResponse& response);
// The project's activity over time (Fig. 2.15) and generation times, as CSV.
int RunStats(const RemoteArgs& remote, std::uint64_t project, std::ostream& out,
             std::ostream& err);

}  // namespace ero
