// viabd's metrics in the Prometheus text exposition format (version 0.0.4), and the tiny
// HTTP/1.1 listener that serves them on GET /metrics (--metrics-listen, off by default).
//
// Per-call counters and latencies come from a gRPC server interceptor, so every method is
// counted with the code it actually returned, without touching the handlers. Gauges (jobs by
// state, kernels, memory) are read at scrape time from the callbacks given to the registry:
// a scrape costs a few map copies, a query nothing but one short mutex.
#ifndef VIAB_SERVER_METRICS_H_
#define VIAB_SERVER_METRICS_H_

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "absl/status/statusor.h"
#include "grpcpp/support/server_interceptor.h"

namespace viab::server {

class Metrics {
 public:
  // Upper bounds (seconds) of the latency buckets: 50 us to 10 s, a query's range from a
  // single Value to a 4096-query Feedback batch on a busy machine.
  static constexpr std::array<double, 16> kLatencyBuckets = {
      0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01,
      0.025,   0.05,   0.1,     0.25,   0.5,   1,      2.5,   10};

  // `service` and `method` as in the gRPC path /service/method; code a grpc::StatusCode.
  void RecordCall(const std::string& service, const std::string& method, int code, double seconds);

  // Families read at scrape time from their owner (the store, the solve manager), so those
  // need no pointer to the metrics. type is "gauge" or "counter".
  struct Sample {
    std::string labels;  // e.g. state="RUNNING" (without braces), or empty
    double value = 0;
  };
  struct Gauge {
    std::string name, type, help;
    std::function<std::vector<Sample>()> read;
  };
  void AddGauge(Gauge g);

  // The whole exposition text.
  std::string Render() const;

 private:
  struct Histogram {
    std::array<uint64_t, kLatencyBuckets.size()> buckets{};  // non-cumulative counts
    uint64_t count = 0;
    double sum = 0;
  };
  mutable std::mutex mu_;
  std::map<std::tuple<std::string, std::string, int>, uint64_t> calls_;  // guarded by mu_
  std::map<std::pair<std::string, std::string>, Histogram> latencies_;   // guarded by mu_
  std::vector<Gauge> gauges_;                                            // guarded by mu_
};

// Resident set size of this process in bytes, from /proc/self/statm (0 if unreadable).
uint64_t ResidentBytes();

// Counts every call into `metrics` (code and latency); latencies are kept for the methods
// whose speed matters to a simulator: Value and Feedback (unary).
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MetricsInterceptorFactory(
    Metrics* metrics);

// A minimal HTTP/1.1 server: one accept thread, one request per connection, GET /metrics
// (and / with a pointer to it, 404 otherwise). Enough for Prometheus, curl and a probe; not a
// general web server.
class MetricsHttpServer {
 public:
  // `listen` is HOST:PORT (IPv4 literal or "localhost"); port 0 picks a free one.
  static absl::StatusOr<std::unique_ptr<MetricsHttpServer>> Start(const std::string& listen,
                                                                  const Metrics* metrics);
  ~MetricsHttpServer();
  int port() const { return port_; }

 private:
  MetricsHttpServer() = default;
  void Loop();
  void Serve(int fd);

  const Metrics* metrics_ = nullptr;
  int listen_fd_ = -1;
  int wake_fd_[2] = {-1, -1};  // a pipe: writing to it ends Loop()
  int port_ = 0;
  std::thread thread_;
};

}  // namespace viab::server

#endif  // VIAB_SERVER_METRICS_H_
