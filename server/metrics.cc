#include "server/metrics.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "grpcpp/support/status.h"

namespace viab::server {

namespace {

const char* CodeName(int code) {
  static const char* const kNames[] = {"OK",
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
  return code >= 0 && code <= 16 ? kNames[code] : "UNKNOWN";
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Label values escape backslash, quote and newline (the exposition format's rule).
std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\' || c == '"') out.push_back('\\');
    if (c == '\n') {
      out.append("\\n");
      continue;
    }
    out.push_back(c);
  }
  return out;
}

void Header(std::string* out, const std::string& name, const std::string& type,
            const std::string& help) {
  absl::StrAppend(out, "# HELP ", name, " ", help, "\n# TYPE ", name, " ", type, "\n");
}

class MetricsInterceptor final : public grpc::experimental::Interceptor {
 public:
  MetricsInterceptor(Metrics* metrics, std::string service, std::string method)
      : metrics_(metrics),
        service_(std::move(service)),
        method_(std::move(method)),
        start_(std::chrono::steady_clock::now()) {}

  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(
            grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      metrics_->RecordCall(service_, method_, methods->GetSendStatus().error_code(), seconds);
    }
    methods->Proceed();
  }

 private:
  Metrics* const metrics_;
  const std::string service_, method_;
  const std::chrono::steady_clock::time_point start_;
};

class MetricsInterceptorFactoryImpl final
    : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit MetricsInterceptorFactoryImpl(Metrics* metrics) : metrics_(metrics) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(
      grpc::experimental::ServerRpcInfo* info) override {
    // info->method() is "/package.Service/Method".
    std::string path = info->method() ? info->method() : "";
    if (!path.empty() && path[0] == '/') path.erase(0, 1);
    const size_t slash = path.find('/');
    std::string service = slash == std::string::npos ? "" : path.substr(0, slash);
    std::string method = slash == std::string::npos ? path : path.substr(slash + 1);
    return new MetricsInterceptor(metrics_, std::move(service), std::move(method));
  }

 private:
  Metrics* const metrics_;
};

}  // namespace

void Metrics::RecordCall(const std::string& service, const std::string& method, int code,
                         double seconds) {
  const bool timed =
      service == "viab.v1.KernelService" && (method == "Value" || method == "Feedback");
  std::lock_guard<std::mutex> lock(mu_);
  ++calls_[{service, method, code}];
  if (!timed) return;
  Histogram& h = latencies_[{service, method}];
  size_t b = 0;
  while (b < kLatencyBuckets.size() && seconds > kLatencyBuckets[b]) ++b;
  if (b < kLatencyBuckets.size()) ++h.buckets[b];
  ++h.count;
  h.sum += seconds;
}

void Metrics::AddGauge(Gauge g) {
  std::lock_guard<std::mutex> lock(mu_);
  gauges_.push_back(std::move(g));
}

std::string Metrics::Render() const {
  std::map<std::tuple<std::string, std::string, int>, uint64_t> calls;
  std::map<std::pair<std::string, std::string>, Histogram> latencies;
  std::vector<Gauge> gauges;
  {
    std::lock_guard<std::mutex> lock(mu_);
    calls = calls_;
    latencies = latencies_;
    gauges = gauges_;
  }
  std::string out;
  Header(&out, "viabd_grpc_requests_total", "counter",
         "gRPC calls handled, by service, method and status code.");
  for (const auto& [key, n] : calls) {
    const auto& [service, method, code] = key;
    absl::StrAppend(&out, "viabd_grpc_requests_total{service=\"", Escape(service), "\",method=\"",
                    Escape(method), "\",code=\"", CodeName(code), "\"} ", n, "\n");
  }
  Header(&out, "viabd_grpc_request_duration_seconds", "histogram",
         "Latency of unary Value and Feedback calls, from the call's arrival to its status.");
  for (const auto& [key, h] : latencies) {
    const std::string labels =
        absl::StrCat("service=\"", Escape(key.first), "\",method=\"", Escape(key.second), "\"");
    uint64_t cumulative = 0;
    for (size_t b = 0; b < kLatencyBuckets.size(); ++b) {
      cumulative += h.buckets[b];
      char le[32];
      std::snprintf(le, sizeof le, "%g", kLatencyBuckets[b]);
      absl::StrAppend(&out, "viabd_grpc_request_duration_seconds_bucket{", labels, ",le=\"", le,
                      "\"} ", cumulative, "\n");
    }
    absl::StrAppend(&out, "viabd_grpc_request_duration_seconds_bucket{", labels, ",le=\"+Inf\"} ",
                    h.count, "\n");
    absl::StrAppend(&out, "viabd_grpc_request_duration_seconds_sum{", labels, "} ", Num(h.sum),
                    "\n");
    absl::StrAppend(&out, "viabd_grpc_request_duration_seconds_count{", labels, "} ", h.count,
                    "\n");
  }
  Header(&out, "viabd_resident_memory_bytes", "gauge",
         "Resident set size of viabd (/proc/self/statm).");
  absl::StrAppend(&out, "viabd_resident_memory_bytes ", ResidentBytes(), "\n");
  for (const Gauge& g : gauges) {
    Header(&out, g.name, g.type, g.help);
    for (const Sample& s : g.read()) {
      absl::StrAppend(&out, g.name, s.labels.empty() ? "" : "{", s.labels,
                      s.labels.empty() ? "" : "}", " ", Num(s.value), "\n");
    }
  }
  return out;
}

uint64_t ResidentBytes() {
  std::ifstream in("/proc/self/statm");
  uint64_t size = 0, resident = 0;
  if (!(in >> size >> resident)) return 0;
  return resident * static_cast<uint64_t>(sysconf(_SC_PAGESIZE));
}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MetricsInterceptorFactory(
    Metrics* metrics) {
  return std::make_unique<MetricsInterceptorFactoryImpl>(metrics);
}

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
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("--metrics-listen ", listen, ": host must be an IPv4 address"));
  }
  std::unique_ptr<MetricsHttpServer> s(new MetricsHttpServer());
  s->metrics_ = metrics;
  s->listen_fd_ = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  setsockopt(s->listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (s->listen_fd_ < 0 || bind(s->listen_fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) ||
      ::listen(s->listen_fd_, 16) != 0) {
    return absl::UnavailableError(
        absl::StrCat("--metrics-listen ", listen, ": cannot listen: ", std::strerror(errno)));
  }
  socklen_t len = sizeof addr;
  getsockname(s->listen_fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  s->port_ = ntohs(addr.sin_port);
  if (pipe2(s->wake_fd_, O_CLOEXEC) != 0) {
    return absl::InternalError(absl::StrCat("metrics: pipe: ", std::strerror(errno)));
  }
  s->thread_ = std::thread([p = s.get()] { p->Loop(); });
  return s;
}

MetricsHttpServer::~MetricsHttpServer() {
  if (thread_.joinable()) {
    const char c = 0;
    (void)!write(wake_fd_[1], &c, 1);
    thread_.join();
  }
  for (int fd : {listen_fd_, wake_fd_[0], wake_fd_[1]}) {
    if (fd >= 0) close(fd);
  }
}

void MetricsHttpServer::Loop() {
  for (;;) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {wake_fd_[0], POLLIN, 0}};
    if (poll(fds, 2, -1) < 0) {
      if (errno == EINTR) continue;
      return;
    }
    if (fds[1].revents) return;
    if (!(fds[0].revents & POLLIN)) continue;
    const int fd = accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (fd < 0) continue;
    Serve(fd);
    close(fd);
  }
}

void MetricsHttpServer::Serve(int fd) {
  // A scraper that opens a connection and says nothing must not hang the listener.
  timeval tv{2, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  std::string request;
  char buf[1024];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 8192) {
    const ssize_t n = read(fd, buf, sizeof buf);
    if (n <= 0) break;
    request.append(buf, static_cast<size_t>(n));
  }
  const size_t line_end = request.find("\r\n");
  const std::string line = request.substr(0, line_end);
  std::string status = "200 OK", type = "text/plain; version=0.0.4; charset=utf-8", body;
  const bool get = line.rfind("GET ", 0) == 0, head = line.rfind("HEAD ", 0) == 0;
  std::string target;
  if (get || head) {
    const size_t a = line.find(' ') + 1, b = line.find(' ', a);
    target = line.substr(a, b == std::string::npos ? std::string::npos : b - a);
  }
  if (line_end == std::string::npos || (!get && !head)) {
    status = "400 Bad Request";
    type = "text/plain";
    body = "only GET /metrics\n";
  } else if (target == "/metrics" || target.rfind("/metrics?", 0) == 0) {
    body = metrics_->Render();
  } else if (target == "/") {
    type = "text/html";
    body = "<html><body><a href=\"/metrics\">/metrics</a></body></html>\n";
  } else {
    status = "404 Not Found";
    type = "text/plain";
    body = "not found; try /metrics\n";
  }
  std::string response =
      absl::StrCat("HTTP/1.1 ", status, "\r\nContent-Type: ", type,
                   "\r\nContent-Length: ", body.size(), "\r\nConnection: close\r\n\r\n");
  if (!head) response += body;
  size_t done = 0;
  while (done < response.size()) {
    const ssize_t n = send(fd, response.data() + done, response.size() - done, MSG_NOSIGNAL);
    if (n <= 0) return;
    done += static_cast<size_t>(n);
  }
}

}  // namespace viab::server
