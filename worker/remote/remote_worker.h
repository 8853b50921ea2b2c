// ero-worker's work: register with a server; one thread leases, in one call, as many tasks as
// keep the simulation threads busy with `prefetch` more ready (a thread that finishes finds its
// next task in hand, not on the network); the threads evaluate; one thread sends the results
// finished meanwhile in one call; heartbeats keep the leases and say which tasks to drop. Stateless
// between tasks. When the server is away it retries with back-off (0.5 s doubling to 30 s) and
// registers again when the server no longer knows it (after a restart).
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include <grpcpp/security/credentials.h>

namespace ero {

struct RemoteWorkerOptions {
  std::string server = "127.0.0.1:50051";
  int threads = 1;             // simulation threads
  int prefetch = 2;            // tasks held ready beyond one per thread (the server allows 2)
  std::string name;            // shown by `ero workers`; default: host name and process id
  double wait_seconds = 5.0;   // long poll per lease
  double max_backoff = 30.0;   // longest wait between attempts to reach the server
  double stop_grace_seconds = 30.0;  // after `stop`, tasks still running then are given back
  std::string token;           // the worker token, when the server wants one
  std::shared_ptr<grpc::ChannelCredentials> credentials;  // TLS; null: plaintext
};

// Runs until `stop` becomes true (then finishes and sends the tasks in hand; those still running
// after stop_grace_seconds are given back to the server and the process exits 0). Returns 0, or 1
// when the server refuses this worker for good (another protocol version, a missing or wrong
// token).
int RunRemoteWorker(const RemoteWorkerOptions& options, const std::atomic<bool>& stop);

}  // namespace ero
