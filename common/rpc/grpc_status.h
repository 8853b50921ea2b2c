// Our Status and gRPC's, both ways: the codes are the same numbers (status/status.h follows
// gRPC's), the message travels as is.
#pragma once

#include <grpcpp/support/status.h>

#include "common/status/status.h"

namespace ero {

inline grpc::Status ToGrpc(const Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return {static_cast<grpc::StatusCode>(status.code()), std::string(status.message())};
}

inline Status FromGrpc(const grpc::Status& status) {
  if (status.ok()) return Status::Ok();
  return {static_cast<StatusCode>(status.error_code()), status.error_message()};
}

}  // namespace ero
