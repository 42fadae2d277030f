#include "server/metrics.h"

#include <arpa/inet.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <fstream>
#include <map>
#include <mutex>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "prometheus/collectable.h"
#include "prometheus/counter.h"
#include "prometheus/exposer.h"
#include "prometheus/family.h"
#include "prometheus/histogram.h"
#include "prometheus/metric_family.h"
#include "prometheus/registry.h"
#include "prometheus/text_serializer.h"

namespace viab::server {

namespace {

constexpr int kCodes = 17;  // grpc::StatusCode OK .. UNAUTHENTICATED

const char* CodeName(int code) {
  static const char* const kNames[kCodes] = {"OK",
                                             "CANCELLED",
                                             "UNKNOWN",
                                             "INVALID_ARGUMENT",
                                             "DEADLINE_EXCEEDED",
                                             "NOT_FOUND",
                                             "ALREADY_EXISTS",
                                             "PERMISSION_DENIED",
                                             "RESOURCE_EXHAUSTED",
                                             "FAILED_PRECONDITION",
                                             "ABORTED",
                                             "OUT_OF_RANGE",
                                             "UNIMPLEMENTED",
                                             "INTERNAL",
                                             "UNAVAILABLE",
                                             "DATA_LOSS",
                                             "UNAUTHENTICATED"};
  return kNames[code];
}

bool Timed(const std::string& service, const std::string& method) {
  return service == "viab.v1.KernelService" && (method == "Value" || method == "Feedback");
}

prometheus::MetricFamily Family(const std::string& name, const std::string& help,
                                Metrics::Type type) {
  prometheus::MetricFamily f;
  f.name = name;
  f.help = help;
  f.type = type == Metrics::Type::kCounter ? prometheus::MetricType::Counter
                                           : prometheus::MetricType::Gauge;
  return f;
}

void AddSample(prometheus::MetricFamily& f, const Metrics::Sample& s) {
  prometheus::ClientMetric m;
  for (const auto& [name, value] : s.labels) m.label.push_back({name, value});
  if (f.type == prometheus::MetricType::Counter) {
    m.counter.value = s.value;
  } else {
    m.gauge.value = s.value;
  }
  f.metric.push_back(std::move(m));
}

// The families whose values live with their owners, read when a scrape asks. Registered with
// the exposer next to the registry; the callbacks run on the scraping thread.
class ScrapeTimeFamilies final : public prometheus::Collectable {
 public:
  void Add(Metrics::Gauge g) {
    std::lock_guard<std::mutex> lock(mu_);
    gauges_.push_back(std::move(g));
  }

  std::vector<prometheus::MetricFamily> Collect() const override {
    std::vector<Metrics::Gauge> gauges;
    {
      // Copied, so that a slow callback never holds the lock AddGauge takes.
      std::lock_guard<std::mutex> lock(mu_);
      gauges = gauges_;
    }
    std::vector<prometheus::MetricFamily> out;
    out.push_back(Family("viabd_resident_memory_bytes",
                         "Resident set size of viabd (/proc/self/statm).", Metrics::Type::kGauge));
    AddSample(out.back(), {{}, static_cast<double>(ResidentBytes())});
    for (const Metrics::Gauge& g : gauges) {
      out.push_back(Family(g.name, g.help, g.type));
      for (const Metrics::Sample& s : g.read()) AddSample(out.back(), s);
    }
    return out;
  }

 private:
  mutable std::mutex mu_;
  std::vector<Metrics::Gauge> gauges_;  // guarded by mu_
};

}  // namespace

class Metrics::Method {
 public:
  Method(std::string service, std::string method)
      : service_(std::move(service)), method_(std::move(method)) {}

  const std::string service_, method_;
  prometheus::Histogram* latency_ = nullptr;  // the timed methods only
  // Filled on the first call with each code; Family::Add returns the same counter for the
  // same labels, so two threads that race here store the same pointer.
  std::array<std::atomic<prometheus::Counter*>, kCodes> by_code_{};
};

struct Metrics::Impl {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  prometheus::Family<prometheus::Counter>& requests =
      prometheus::BuildCounter()
          .Name("viabd_grpc_requests_total")
          .Help("gRPC calls handled, by service, method and status code.")
          .Register(*registry);
  prometheus::Family<prometheus::Histogram>& latency =
      prometheus::BuildHistogram()
          .Name("viabd_grpc_request_duration_seconds")
          .Help("Latency of unary Value and Feedback calls, from the call's arrival to its status.")
          .Register(*registry);
  std::shared_ptr<ScrapeTimeFamilies> scraped = std::make_shared<ScrapeTimeFamilies>();

  std::mutex mu;
  std::map<std::string, std::unique_ptr<Method>, std::less<>> methods;  // guarded by mu
};

Metrics::Metrics() : impl_(std::make_shared<Impl>()) {}
Metrics::~Metrics() = default;

Metrics::Method* Metrics::ForMethod(const std::string& path) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  auto it = impl_->methods.find(path);
  if (it != impl_->methods.end()) return it->second.get();
  std::string p = path;
  if (!p.empty() && p[0] == '/') p.erase(0, 1);
  const size_t slash = p.find('/');
  std::string service = slash == std::string::npos ? "" : p.substr(0, slash);
  std::string method = slash == std::string::npos ? p : p.substr(slash + 1);
  auto m = std::make_unique<Method>(std::move(service), std::move(method));
  if (Timed(m->service_, m->method_)) {
    m->latency_ = &impl_->latency.Add(
        {{"service", m->service_}, {"method", m->method_}},
        prometheus::Histogram::BucketBoundaries(kLatencyBuckets.begin(), kLatencyBuckets.end()));
  }
  Method* raw = m.get();
  impl_->methods.emplace(path, std::move(m));
  return raw;
}

void Metrics::RecordCall(Method* m, int code, double seconds) {
  if (code < 0 || code >= kCodes) code = 2;  // UNKNOWN
  prometheus::Counter* counter = m->by_code_[code].load(std::memory_order_acquire);
  if (counter == nullptr) {
    counter = &impl_->requests.Add(
        {{"service", m->service_}, {"method", m->method_}, {"code", CodeName(code)}});
    m->by_code_[code].store(counter, std::memory_order_release);
  }
  counter->Increment();
  if (m->latency_ != nullptr) m->latency_->Observe(seconds);
}

void Metrics::RecordCall(const std::string& service, const std::string& method, int code,
                         double seconds) {
  RecordCall(ForMethod(absl::StrCat("/", service, "/", method)), code, seconds);
}

void Metrics::AddGauge(Gauge g) { impl_->scraped->Add(std::move(g)); }

std::string Metrics::Render() const {
  std::vector<prometheus::MetricFamily> families = impl_->registry->Collect();
  for (prometheus::MetricFamily& f : impl_->scraped->Collect()) families.push_back(std::move(f));
  return prometheus::TextSerializer().Serialize(families);
}

uint64_t ResidentBytes() {
  std::ifstream in("/proc/self/statm");
  uint64_t size = 0, resident = 0;
  if (!(in >> size >> resident)) return 0;
  return resident * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
}

namespace {

class MetricsInterceptor final : public grpc::experimental::Interceptor {
 public:
  MetricsInterceptor(Metrics* metrics, Metrics::Method* method)
      : metrics_(metrics), method_(method), start_(std::chrono::steady_clock::now()) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    using grpc::experimental::InterceptionHookPoints;
    // A handler that returned OK with an answer gRPC cannot send (it does not serialise, or it
    // is over the send limit) reaches the client as an error: count that, not the OK.
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_MESSAGE)) {
      if (!methods->GetSendMessageStatus()) {
        send_failure_ = grpc::StatusCode::INTERNAL;
      } else if (const grpc::ByteBuffer* buffer = methods->GetSerializedSendMessage();
                 buffer != nullptr && buffer->Length() > kMaxMessageBytes) {
        send_failure_ = grpc::StatusCode::RESOURCE_EXHAUSTED;
      }
    }
    if (methods->QueryInterceptionHookPoint(InterceptionHookPoints::PRE_SEND_STATUS)) {
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      grpc::StatusCode code = methods->GetSendStatus().error_code();
      if (code == grpc::StatusCode::OK && send_failure_ != grpc::StatusCode::OK) {
        code = send_failure_;
      }
      metrics_->RecordCall(method_, code, seconds);
    }
    methods->Proceed();
  }

 private:
  Metrics* const metrics_;
  Metrics::Method* const method_;
  const std::chrono::steady_clock::time_point start_;
  grpc::StatusCode send_failure_ = grpc::StatusCode::OK;
};

class MetricsInterceptorFactoryImpl final
    : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit MetricsInterceptorFactoryImpl(Metrics* metrics) : metrics_(metrics) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    return new MetricsInterceptor(metrics_,
                                  metrics_->ForMethod(info->method() ? info->method() : ""));
  }

 private:
  Metrics* const metrics_;
};

}  // namespace

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MetricsInterceptorFactory(
    Metrics* metrics) {
  return std::make_unique<MetricsInterceptorFactoryImpl>(metrics);
}

struct MetricsHttpServer::Exposer {
  std::unique_ptr<prometheus::Exposer> exposer;
};

absl::StatusOr<std::unique_ptr<MetricsHttpServer>> MetricsHttpServer::Start(
    const std::string& listen, const Metrics* metrics) {
  const size_t colon = listen.rfind(':');
  int port = -1;
  if (colon == std::string::npos || !absl::SimpleAtoi(listen.substr(colon + 1), &port) ||
      port < 0 || port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("--metrics-listen ", listen, ": expected HOST:PORT"));
  }
  std::string host = listen.substr(0, colon);
  if (host == "localhost") host = "127.0.0.1";
  if (host.empty() || host == "*") host = "0.0.0.0";
  in_addr addr;
  // civetweb takes a numeric address; checking it here gives the flag's own message.
  if (inet_pton(AF_INET, host.c_str(), &addr) != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("--metrics-listen ", listen, ": host must be an IPv4 address"));
  }
  std::unique_ptr<MetricsHttpServer> s(new MetricsHttpServer());
  s->exposer_ = std::make_unique<Exposer>();
  try {
    // Two threads: one slow scraper does not hold up another. A connection that says nothing
    // is dropped after 2 s.
    s->exposer_->exposer = std::make_unique<prometheus::Exposer>(
        std::vector<std::string>{"listening_ports", absl::StrCat(host, ":", port), "num_threads",
                                 "2", "request_timeout_ms", "2000"});
  } catch (const std::exception& e) {
    return absl::UnavailableError(
        absl::StrCat("--metrics-listen ", listen, ": cannot listen: ", e.what()));
  }
  s->exposer_->exposer->RegisterCollectable(metrics->impl_->registry);
  s->exposer_->exposer->RegisterCollectable(metrics->impl_->scraped);
  const std::vector<int> ports = s->exposer_->exposer->GetListeningPorts();
  s->port_ = ports.empty() ? port : ports[0];
  return s;
}

MetricsHttpServer::~MetricsHttpServer() = default;

}  // namespace viab::server
