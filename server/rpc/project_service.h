// ProjectService (proto/ero/v1/service.proto) over the server's core (server/core): translation
// between the wire and it, nothing else. Callback API.
#pragma once

#include <functional>

#include "common/rpc/auth.h"
#include "ero/v1/service.grpc.pb.h"
#include "server/core/server_core.h"
#include "server/scheduler/scheduler.h"

namespace ero {

class ProjectServiceImpl final : public v1::ProjectService::CallbackService {
 public:
  // `unix_clock`: seconds since 1970, for submission times.
  // `tokens.client`: the token every call must carry (none when empty).
  ProjectServiceImpl(ServerCore& core, std::function<double()> unix_clock, Tokens tokens = {});

  grpc::ServerUnaryReactor* SubmitProject(grpc::CallbackServerContext* context,
                                          const v1::SubmitProjectRequest* request,
                                          v1::SubmitProjectResponse* response) override;
  grpc::ServerUnaryReactor* ListProjects(grpc::CallbackServerContext* context,
                                         const v1::ListProjectsRequest* request,
                                         v1::ListProjectsResponse* response) override;
  grpc::ServerUnaryReactor* GetProject(grpc::CallbackServerContext* context,
                                       const v1::ProjectRequest* request,
                                       v1::ProjectStatus* response) override;
  grpc::ServerUnaryReactor* PauseProject(grpc::CallbackServerContext* context,
                                         const v1::ProjectRequest* request,
                                         v1::ProjectStatus* response) override;
  grpc::ServerUnaryReactor* ResumeProject(grpc::CallbackServerContext* context,
                                          const v1::ProjectRequest* request,
                                          v1::ProjectStatus* response) override;
  grpc::ServerUnaryReactor* RemoveProject(grpc::CallbackServerContext* context,
                                          const v1::ProjectRequest* request,
                                          v1::ProjectStatus* response) override;
  grpc::ServerWriteReactor<v1::FileChunk>* DownloadResults(
      grpc::CallbackServerContext* context, const v1::ProjectRequest* request) override;
  grpc::ServerWriteReactor<v1::WatchEvent>* WatchProject(grpc::CallbackServerContext* context,
                                                         const v1::ProjectRequest* request) override;
  grpc::ServerUnaryReactor* GetStatistics(grpc::CallbackServerContext* context,
                                          const v1::ProjectRequest* request,
                                          v1::ProjectStatistics* response) override;
  grpc::ServerUnaryReactor* ListWorkers(grpc::CallbackServerContext* context,
                                        const v1::ListWorkersRequest* request,
                                        v1::ListWorkersResponse* response) override;

 private:
  Status Allowed(grpc::CallbackServerContext* context) const;

  ServerCore& core_;
  Scheduler& scheduler_;
  std::function<double()> unix_clock_;
  Tokens tokens_;
};

}  // namespace ero
