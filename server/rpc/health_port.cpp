#include "server/rpc/health_port.h"

#include <fmt/format.h>
#include <grpcpp/ext/health_check_service_server_builder_option.h>

#include <chrono>

namespace ero {
namespace {

using grpc::health::v1::HealthCheckRequest;
using grpc::health::v1::HealthCheckResponse;

bool Known(const std::string& service) {
  return service.empty() || service == "ero.v1.ProjectService" ||
         service == "ero.v1.WorkerService";
}

}  // namespace

StatusOr<std::unique_ptr<HealthPort>> HealthPort::Start(const std::string& listen) {
  std::unique_ptr<HealthPort> health(new HealthPort());
  grpc::ServerBuilder builder;
  builder.AddListeningPort(listen, grpc::InsecureServerCredentials(), &health->port_);
  builder.RegisterService(health.get());
  // Not gRPC's default health service as well (enabled process-wide for the main port).
  builder.SetOption(std::make_unique<grpc::HealthCheckServiceServerBuilderOption>(nullptr));
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  health->server_ = builder.BuildAndStart();
  if (!health->server_ || health->port_ == 0) {
    return FailedPreconditionError(fmt::format(
        "--health-listen {}: cannot listen there (in use by another process, or not an address "
        "of this machine)",
        listen));
  }
  return health;
}

HealthPort::~HealthPort() { Shutdown(); }

void HealthPort::SetServing(bool serving) {
  {
    std::lock_guard lock(mutex_);
    serving_ = serving;
  }
  changed_.notify_all();
}

void HealthPort::Shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (closing_) return;
    closing_ = true;
    serving_ = false;
  }
  changed_.notify_all();
  if (server_) server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
}

grpc::Status HealthPort::Check(grpc::ServerContext*, const HealthCheckRequest* request,
                               HealthCheckResponse* response) {
  if (!Known(request->service())) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND,
                        fmt::format("no service named '{}'", request->service()));
  }
  std::lock_guard lock(mutex_);
  response->set_status(serving_ ? HealthCheckResponse::SERVING : HealthCheckResponse::NOT_SERVING);
  return grpc::Status::OK;
}

grpc::Status HealthPort::Watch(grpc::ServerContext* context, const HealthCheckRequest* request,
                               grpc::ServerWriter<HealthCheckResponse>* writer) {
  HealthCheckResponse response;
  if (!Known(request->service())) {
    response.set_status(HealthCheckResponse::SERVICE_UNKNOWN);
    writer->Write(response);
    return grpc::Status::OK;
  }
  std::unique_lock lock(mutex_);
  bool sent = false;
  bool last = false;
  while (!closing_ && !context->IsCancelled()) {
    if (!sent || serving_ != last) {
      last = serving_;
      sent = true;
      response.set_status(last ? HealthCheckResponse::SERVING : HealthCheckResponse::NOT_SERVING);
      lock.unlock();
      const bool written = writer->Write(response);
      lock.lock();
      if (!written) break;
    }
    // A client gone is noticed at the next wake-up.
    changed_.wait_for(lock, std::chrono::milliseconds(200));
  }
  if (closing_ && sent && last) {
    response.set_status(HealthCheckResponse::NOT_SERVING);
    lock.unlock();
    writer->Write(response);
  }
  return grpc::Status::OK;
}

}  // namespace ero
