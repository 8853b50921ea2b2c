// WorkerService (proto/ero/v1/service.proto) over the scheduler: registration with the
// protocol check, leases with long polls, heartbeats, results. Callback API.
#pragma once

#include "common/rpc/auth.h"
#include "ero/v1/service.grpc.pb.h"
#include "server/scheduler/scheduler.h"

namespace ero {

class WorkerServiceImpl final : public v1::WorkerService::CallbackService {
 public:
  // `tokens.worker`: the token every call must carry (none when empty).
  WorkerServiceImpl(Scheduler& scheduler, Scheduler::Options options, Tokens tokens = {});

  grpc::ServerUnaryReactor* Register(grpc::CallbackServerContext* context,
                                     const v1::RegisterRequest* request,
                                     v1::RegisterResponse* response) override;
  grpc::ServerUnaryReactor* LeaseTasks(grpc::CallbackServerContext* context,
                                       const v1::LeaseRequest* request,
                                       v1::LeaseResponse* response) override;
  grpc::ServerUnaryReactor* Heartbeat(grpc::CallbackServerContext* context,
                                      const v1::HeartbeatRequest* request,
                                      v1::HeartbeatResponse* response) override;
  grpc::ServerUnaryReactor* SubmitResults(grpc::CallbackServerContext* context,
                                          const v1::SubmitResultsRequest* request,
                                          v1::SubmitResultsResponse* response) override;
  grpc::ServerUnaryReactor* ReleaseTasks(grpc::CallbackServerContext* context,
                                         const v1::ReleaseTasksRequest* request,
                                         v1::ReleaseTasksResponse* response) override;

 private:
  Status Allowed(grpc::CallbackServerContext* context) const;

  Scheduler& scheduler_;
  Scheduler::Options options_;
  Tokens tokens_;
};

}  // namespace ero
