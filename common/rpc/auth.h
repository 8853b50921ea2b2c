// Token authentication and transport security of ERO's gRPC services (docs/reliability.md).
//
// Two tokens: the client token opens ProjectService (submit, pause, download, ...), the worker
// token WorkerService (register, lease, heartbeat, results). Each call carries its token in
// the `authorization` metadata as "Bearer TOKEN". A server given no token for a service leaves
// that service open (the default listen address is loopback). Tokens are read from files or
// environment variables, never from the command line (which `ps` shows), and never logged.
#pragma once

#include <map>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "common/status/status.h"

namespace ero {

struct Tokens {
  std::string client;  // empty: ProjectService is open
  std::string worker;  // empty: WorkerService is open
};

enum class Role { kClient, kWorker };

// Ok when `metadata` carries the token `role` needs (or that role needs none); Unauthenticated
// when it carries none or a wrong one; PermissionDenied when it carries the other role's token.
Status CheckToken(const std::multimap<grpc::string_ref, grpc::string_ref>& metadata,
                  const Tokens& tokens, Role role);

// Adds `token` to a call (nothing when empty).
void AddToken(grpc::ClientContext& context, const std::string& token);

// The token in `file` (surrounding whitespace dropped) when `file` is given, else the value
// of the environment variable `env` (empty when unset). InvalidArgument naming the file when
// it cannot be read or holds no token.
StatusOr<std::string> ReadToken(const std::string& file, const char* env);

// TLS files: a certificate chain and key (the server's, or a client's for mutual TLS) and the
// CA bundle to trust (a client's: the server's CA; the server's: its clients' CA, which makes
// client certificates required).
struct TlsFiles {
  std::string cert;
  std::string key;
  std::string ca;
};

// The server's credentials: TLS with `files.cert` and `files.key` (both needed), or plaintext
// when `plaintext`. InvalidArgument naming the file that cannot be read.
StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(const TlsFiles& files,
                                                                     bool plaintext);
// A client's or worker's: TLS trusting `files.ca` (the system's roots when empty), with a
// client certificate when `files.cert` is given; plaintext when `plaintext`.
StatusOr<std::shared_ptr<grpc::ChannelCredentials>> ChannelCredentials(const TlsFiles& files,
                                                                       bool plaintext);

// What a client or worker sends with every call: its token and its channel's credentials.
struct Connection {
  std::string token;
  std::shared_ptr<grpc::ChannelCredentials> credentials;
};
// The token from `token_file` (else the environment variable `env`) and the credentials: TLS
// when `use_tls` or any TLS file is given, plaintext otherwise. InvalidArgument naming the
// file that cannot be read.
StatusOr<Connection> ConnectionFrom(const std::string& token_file, const char* env,
                                    const TlsFiles& tls, bool use_tls);

// Whether `address` (host:port) is on this machine only.
bool IsLoopback(const std::string& address);

}  // namespace ero
