// WorkerService (proto/ero/v1/service.proto) over the scheduler: registration with the
// protocol check, leases with long polls, heartbeats, results. Callback API.
#pragma once

#include "ero/v1/service.grpc.pb.h"
#include "scheduler/scheduler.h"

namespace ero {

class WorkerServiceImpl final : public v1::WorkerService::CallbackService {
 public:
  explicit WorkerServiceImpl(Scheduler& scheduler, Scheduler::Options options);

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

 private:
  Scheduler& scheduler_;
  Scheduler::Options options_;
};

}  // namespace ero
