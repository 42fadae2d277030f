// viabd's Prometheus metrics, kept and served by prometheus-cpp (Debian's prometheus-cpp-dev):
// a server interceptor counts every RPC with the code it actually returned, without touching
// the handlers, and times the unary queries; gauges (jobs by state, kernels, memory) are read at
// scrape time from the callbacks their owners hand in (a prometheus::Collectable), so the store
// and the solve manager need no pointer to the metrics. A call pays a map lookup under a short
// mutex for its method and then atomic increments (prometheus::Counter) and, for a timed
// method, the histogram's own short mutex; a scrape copies the families.
//
// prometheus-cpp stays behind this header (pimpl): viab_server links it privately.
#ifndef VIAB_SERVER_METRICS_H_
#define VIAB_SERVER_METRICS_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "grpcpp/support/server_interceptor.h"

namespace viab::server {

// viabd's gRPC message limit, received and sent (server.cc sets it; the metrics count an
// answer over it as the RESOURCE_EXHAUSTED the client gets).
constexpr size_t kMaxMessageBytes = size_t{64} << 20;

class Metrics {
 public:
  // Upper bounds (seconds) of the latency buckets: 50 us to 10 s, a query's range from a
  // single Value to a 4096-query Feedback batch on a busy machine.
  static constexpr std::array<double, 16> kLatencyBuckets = {
      0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01,
      0.025,   0.05,   0.1,     0.25,   0.5,   1,      2.5,   10};

  Metrics();
  ~Metrics();
  Metrics(const Metrics&) = delete;
  Metrics& operator=(const Metrics&) = delete;

  // One method's counters, created on its first call and kept for the process's life (the
  // interceptor holds the pointer for its call).
  class Method;
  // `path` is gRPC's "/package.Service/Method".
  Method* ForMethod(const std::string& path);
  // code: a grpc::StatusCode number (anything else counts as UNKNOWN).
  void RecordCall(Method* method, int code, double seconds);
  // The same by name (tests, and calls without an interceptor).
  void RecordCall(const std::string& service, const std::string& method, int code, double seconds);

  // Families read at scrape time from their owner (the store, the solve manager).
  enum class Type { kGauge, kCounter };
  struct Sample {
    std::vector<std::pair<std::string, std::string>> labels;  // e.g. {{"state", "RUNNING"}}
    double value = 0;
  };
  struct Gauge {
    std::string name;
    Type type = Type::kGauge;
    std::string help;
    std::function<std::vector<Sample>()> read;
  };
  void AddGauge(Gauge g);

  // The whole exposition text (what a scrape of /metrics returns).
  std::string Render() const;

 private:
  friend class MetricsHttpServer;
  struct Impl;
  std::shared_ptr<Impl> impl_;
};

// Resident set size of this process in bytes, from /proc/self/statm (0 if unreadable).
uint64_t ResidentBytes();

// Counts every call into `metrics` (code and latency); latencies are kept for the methods
// whose speed matters to a simulator: Value and Feedback (unary).
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MetricsInterceptorFactory(
    Metrics* metrics);

// GET /metrics over HTTP: prometheus-cpp's Exposer (civetweb) serving `metrics`.
class MetricsHttpServer {
 public:
  // `listen` is HOST:PORT (an IPv4 address or "localhost"); port 0 picks a free one.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(const std::string& listen,
                                                                  const Metrics* metrics);
  ~MetricsHttpServer();
  int port() const { return port_; }

 private:
  struct Exposer;
  MetricsHttpServer() = default;
  std::unique_ptr<Exposer> exposer_;
  int port_ = 0;
};

}  // namespace viab::server

#endif  // VIAB_SERVER_METRICS_H_
