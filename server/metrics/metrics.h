// Prometheus metrics for `ero-server --metrics ADDR`: the scheduler's counters, its projects'
// queues and generations, and the workers connected to it, read from the scheduler when
// Prometheus scrapes http://ADDR/metrics (nothing is counted twice and the server's hot paths
// are untouched). docs/deploy.md lists every metric.
#pragma once

#include <memory>
#include <string>

#include "common/status/status.h"
#include "server/scheduler/scheduler.h"

namespace prometheus {
class Exposer;
}

namespace ero {

class MetricsExporter {
 public:
  // Serves http://LISTEN/metrics (host:port; port 0 picks one). FailedPrecondition when it cannot
  // listen there.
  static StatusOr<std::unique_ptr<MetricsExporter>> Start(const std::string& listen,
                                                          const Scheduler& scheduler);
  ~MetricsExporter();

  int port() const { return port_; }
  // http://host:port/metrics
  std::string url() const { return url_; }

 private:
  MetricsExporter() = default;
  std::unique_ptr<prometheus::Exposer> exposer_;
  std::shared_ptr<class SchedulerMetrics> metrics_;
  int port_ = 0;
  std::string url_;
};

// The text exposition Prometheus reads, of everything above (what /metrics answers).
std::string MetricsText(const Scheduler& scheduler);

}  // namespace ero
