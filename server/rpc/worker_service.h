// WorkerService (proto/ero/v1/service.proto) over the scheduler: registration with the
// protocol check, leases with long polls, heartbeats, results. Callback API.
#pragma once

#include <grpcpp/support/message_allocator.h>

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

  // Each LeaseTasks and SubmitResults call's request and response on a protobuf arena of its
  // own: a lease response holds hundreds of small messages (every task's genome), a submit
  // request one result each, made without a malloc each and freed at once when the call ends
  // (docs/performance.md).
  template <class Request, class Response>
  class ArenaAllocator final : public grpc::MessageAllocator<Request, Response> {
   public:
    grpc::MessageHolder<Request, Response>* AllocateMessages() override;
  };

  ArenaAllocator<v1::LeaseRequest, v1::LeaseResponse> lease_allocator_;
  ArenaAllocator<v1::SubmitResultsRequest, v1::SubmitResultsResponse> submit_allocator_;
  Scheduler& scheduler_;
  Scheduler::Options options_;
  Tokens tokens_;
};

}  // namespace ero
