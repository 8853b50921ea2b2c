// What every handler of the callback services does first and last: check the caller's token
// (and log a refusal with its peer, never the token), and finish a unary call with a Status.
#pragma once

#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include "common/rpc/auth.h"
#include "common/rpc/grpc_status.h"
#include "common/status/status.h"

namespace ero {

inline grpc::ServerUnaryReactor* Reply(grpc::CallbackServerContext* context,
                                       const Status& status) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(ToGrpc(status));
  return reactor;
}

inline Status Authorize(grpc::CallbackServerContext* context, const Tokens& tokens, Role role) {
  Status status = CheckToken(context->client_metadata(), tokens, role);
  if (!status.ok()) {
    spdlog::warn("refused a {} call from {}: {}", role == Role::kClient ? "client" : "worker",
                 context->peer(), status.message());
  }
  return status;
}

}  // namespace ero
