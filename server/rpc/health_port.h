// `ero-server --health-listen ADDR`: a second, plaintext port that serves nothing but the standard
// gRPC health service (grpc.health.v1.Health), saying what the main port's does. For probes that
// cannot speak TLS (Kubernetes' grpc probes) while the main port has TLS: no project, task or
// token passes through it. It closes last, so that probes see NOT_SERVING through the whole stop.
#pragma once

#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>

#include <grpcpp/grpcpp.h>

#include "common/status/status.h"
#include "grpc/health/v1/health.grpc.pb.h"

namespace ero {

class HealthPort : public grpc::health::v1::Health::Service {
 public:
  // FailedPrecondition when it cannot listen there.
  static StatusOr<std::unique_ptr<HealthPort>> Start(const std::string& listen);
  ~HealthPort() override;

  int port() const { return port_; }
  void SetServing(bool serving);
  // Ends Watch streams and closes the port.
  void Shutdown();

  // "" (the server as a whole), ero.v1.ProjectService and ero.v1.WorkerService; NOT_FOUND for
  // any other name, as the protocol says.
  grpc::Status Check(grpc::ServerContext* context,
                     const grpc::health::v1::HealthCheckRequest* request,
                     grpc::health::v1::HealthCheckResponse* response) override;
  // The status now, then each change, until the client goes or the port closes.
  grpc::Status Watch(grpc::ServerContext* context,
                     const grpc::health::v1::HealthCheckRequest* request,
                     grpc::ServerWriter<grpc::health::v1::HealthCheckResponse>* writer) override;

 private:
  HealthPort() = default;

  int port_ = 0;
  std::mutex mutex_;
  std::condition_variable changed_;
  bool serving_ = false;
  bool closing_ = false;
  std::unique_ptr<grpc::Server> server_;  // last: its handlers use the members above
};

}  // namespace ero
