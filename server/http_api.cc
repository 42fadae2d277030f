#include "server/http_api.h"

#include <httplib.h>

#include <chrono>
#include <functional>
#include <optional>
#include <thread>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "base/echo.h"
#include "google/protobuf/struct.pb.h"
#include "google/protobuf/util/json_util.h"
#include "server/log.h"
#include "server/server.h"
#include "server/web_assets.h"

namespace viab::server {

namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using Clock = std::chrono::system_clock;

// A client's value (a path, a header) quoted in an error is cut short, as the services' are.
using base::Echo;

// The page's own scripts and styles, and nothing else: no inline script, no other origin,
// no framing, no form posting anywhere.
constexpr char kContentSecurityPolicy[] =
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self'; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

// google.rpc.Status's JSON, its fields in their order; protobuf escapes the message.
std::string StatusJson(int code, absl::string_view message) {
  google::protobuf::Value m;
  m.set_string_value(std::string(message));
  std::string quoted;
  // A string Value always prints.
  (void)google::protobuf::util::MessageToJsonString(m, &quoted);
  return absl::StrCat("{\"code\":", code, ",\"message\":", quoted, ",\"details\":[]}");
}

void Reply(httplib::Response& res, int code, absl::string_view message) {
  res.status = HttpStatusForCode(code);
  res.set_header("Cache-Control", "no-store");
  res.set_content(StatusJson(code, message), "application/json");
}

void Reply(httplib::Response& res, const grpc::Status& s) {
  Reply(res, s.error_code(), s.error_message());
}

grpc::Status Invalid(std::string message) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, std::move(message));
}

// The Grpc-Timeout header (grpc-gateway's and gRPC's own form: digits and a unit H M S m u n)
// as a deadline; none without the header.
grpc::Status ParseDeadline(const httplib::Request& req, Clock::time_point* deadline) {
  *deadline = Clock::time_point::max();
  if (!req.has_header("Grpc-Timeout")) return grpc::Status::OK;
  const std::string v = req.get_header_value("Grpc-Timeout");
  int64_t n = 0;
  if (v.size() < 2 || v.size() > 9 || !absl::SimpleAtoi(v.substr(0, v.size() - 1), &n) || n < 0) {
    return Invalid(
        absl::StrCat("Grpc-Timeout header: expected digits and a unit (H, M, S, m, u, "
                     "n), e.g. 3S, got '",
                     Echo(v), "'"));
  }
  double unit_s;
  switch (v.back()) {
    case 'H':
      unit_s = 3600;
      break;
    case 'M':
      unit_s = 60;
      break;
    case 'S':
      unit_s = 1;
      break;
    case 'm':
      unit_s = 1e-3;
      break;
    case 'u':
      unit_s = 1e-6;
      break;
    case 'n':
      unit_s = 1e-9;
      break;
    default:
      return Invalid(absl::StrCat("Grpc-Timeout header: unit '", std::string(1, v.back()),
                                  "': expected H, M, S, m, u or n"));
  }
  // Eight digits of hours overflow a clock's nanoseconds: beyond ten years is no deadline.
  const double seconds = static_cast<double>(n) * unit_s;
  if (seconds > 3.2e8) return grpc::Status::OK;
  const auto d = std::chrono::duration<double>(seconds);
  *deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(d);
  return grpc::Status::OK;
}

// An HTTP request as the handlers see it. cpp-httplib does not tell a handler that its client
// has gone; the deadline (Grpc-Timeout) and, for a stream, a failed write end the call.
class HttpCall : public Call {
 public:
  HttpCall(const httplib::Request& req, Clock::time_point deadline)
      : peer_(absl::StrCat(
            absl::StrContains(req.remote_addr, ':') ? "ipv6:[" : "ipv4:", req.remote_addr,
            absl::StrContains(req.remote_addr, ':') ? "]" : "", ":", req.remote_port)),
        deadline_(deadline) {
    if (req.has_header("Authorization")) authorization_ = req.get_header_value("Authorization");
  }
  std::string Peer() const override { return peer_; }
  std::optional<std::string> Authorization() const override { return authorization_; }
  bool IsCancelled() const override { return DeadlinePassed(); }
  bool DeadlinePassed() const override { return Clock::now() >= deadline_; }

 private:
  std::string peer_;
  std::optional<std::string> authorization_;
  Clock::time_point deadline_;
};

// A Server-Sent Events stream: it writes a comment line when it has been quiet for a while,
// so that a client that has gone is noticed (the write fails) even while the job is quiet.
class SseCall final : public HttpCall {
 public:
  SseCall(const httplib::Request& req, Clock::time_point deadline, httplib::DataSink* sink)
      : HttpCall(req, deadline), sink_(sink) {}
  bool IsCancelled() const override {
    if (gone_ || DeadlinePassed()) return true;
    if (std::chrono::steady_clock::now() - last_write_ > std::chrono::seconds(2)) {
      Write(": keep-alive\n\n");
    }
    return gone_;
  }
  bool Write(const std::string& text) const {
    if (gone_) return false;
    gone_ = !sink_->write(text.data(), text.size());
    last_write_ = std::chrono::steady_clock::now();
    return !gone_;
  }

 private:
  httplib::DataSink* const sink_;
  mutable bool gone_ = false;
  mutable std::chrono::steady_clock::time_point last_write_ = std::chrono::steady_clock::now();
};

std::string ToJson(const Message& m) {
  google::protobuf::util::JsonPrintOptions o;
  // Zeros and empty strings too: a client reads every field the message has.
  o.always_print_primitive_fields = true;
  std::string out;
  // Only a message with an unknown enum number fails to print; ours are built by the server.
  if (!google::protobuf::util::MessageToJsonString(m, &out, o).ok()) out = "{}";
  return out;
}

// One scalar field set from a query parameter's text.
grpc::Status SetFromText(Message* m, const FieldDescriptor* f, const std::string& name,
                         const std::string& text) {
  const auto* r = m->GetReflection();
  const auto bad = [&](const char* what) {
    return Invalid(
        absl::StrCat("query parameter ", name, ": expected ", what, ", got '", Echo(text), "'"));
  };
  if (f->is_repeated() || f->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
    return Invalid(absl::StrCat("query parameter ", name, ": not a scalar field"));
  }
  switch (f->cpp_type()) {
    case FieldDescriptor::CPPTYPE_STRING:
      r->SetString(m, f, text);
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      if (text != "true" && text != "false") return bad("true or false");
      r->SetBool(m, f, text == "true");
      break;
    case FieldDescriptor::CPPTYPE_INT32: {
      int32_t v;
      if (!absl::SimpleAtoi(text, &v)) return bad("an integer");
      r->SetInt32(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_INT64: {
      int64_t v;
      if (!absl::SimpleAtoi(text, &v)) return bad("an integer");
      r->SetInt64(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_UINT32: {
      uint32_t v;
      if (!absl::SimpleAtoi(text, &v)) return bad("a whole number");
      r->SetUInt32(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_UINT64: {
      uint64_t v;
      if (!absl::SimpleAtoi(text, &v)) return bad("a whole number");
      r->SetUInt64(m, f, v);
      break;
    }
    case FieldDescriptor::CPPTYPE_DOUBLE:
    case FieldDescriptor::CPPTYPE_FLOAT: {
      double v;
      if (!absl::SimpleAtod(text, &v)) return bad("a number");
      if (f->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) {
        r->SetDouble(m, f, v);
      } else {
        r->SetFloat(m, f, static_cast<float>(v));
      }
      break;
    }
    case FieldDescriptor::CPPTYPE_ENUM: {
      const auto* e = f->enum_type()->FindValueByName(text);
      if (e == nullptr) return bad("one of the enum's names");
      r->SetEnum(m, f, e);
      break;
    }
    default:
      return Invalid(absl::StrCat("query parameter ", name, ": unsupported field type"));
  }
  return grpc::Status::OK;
}

// How one endpoint fills its gRPC request: the JSON body (POST) or the query string (GET,
// DELETE), then the path's {name} / {id} into `path_field`.
struct Endpoint {
  const char* service;  // "viab.v1.KernelService", for the metrics
  const char* method;   // "Value"
  const char* path_field;
  bool body;
};

grpc::Status Decode(const httplib::Request& req, const Endpoint& e, Message* m) {
  if (e.body) {
    // A JSON content type makes every cross-origin POST preflighted, and CORS is off: a page
    // of another site cannot make a browser submit or cancel a job here (no "simple" request).
    const std::string type = req.get_header_value("Content-Type");
    if (!absl::StartsWith(absl::AsciiStrToLower(type), "application/json")) {
      return Invalid(
          absl::StrCat("Content-Type header: expected application/json, got '", Echo(type), "'"));
    }
    if (!absl::StripAsciiWhitespace(req.body).empty()) {
      google::protobuf::util::JsonParseOptions o;
      o.ignore_unknown_fields = false;
      const auto s = google::protobuf::util::JsonStringToMessage(req.body, m, o);
      if (!s.ok()) {
        return Invalid(absl::StrCat("body: not a JSON ", m->GetDescriptor()->full_name(), ": ",
                                    Echo(std::string(s.message()))));
      }
    }
  }
  for (const auto& [key, value] : req.params) {
    const auto* d = m->GetDescriptor();
    const FieldDescriptor* f = d->FindFieldByName(key);
    if (f == nullptr) f = d->FindFieldByCamelcaseName(key);
    if (f == nullptr) {
      return Invalid(
          absl::StrCat("query parameter ", Echo(key), ": ", d->full_name(), " has no such field"));
    }
    if (e.body) {
      return Invalid(absl::StrCat("query parameter ", Echo(key), ": give it in the JSON body"));
    }
    if (grpc::Status s = SetFromText(m, f, key, value); !s.ok()) return s;
  }
  if (e.path_field != nullptr) {
    const FieldDescriptor* f = m->GetDescriptor()->FindFieldByName(e.path_field);
    const std::string from_path = req.matches[1];
    const std::string in_body = m->GetReflection()->GetString(*m, f);
    if (!in_body.empty() && in_body != from_path) {
      return Invalid(absl::StrCat(e.path_field, ": the path names '", Echo(from_path),
                                  "', the body '", Echo(in_body), "'"));
    }
    m->GetReflection()->SetString(m, f, from_path);
  }
  return grpc::Status::OK;
}

// A path segment: a store name or a job id. The colon ends it (the google.api.http verb).
constexpr char kSegment[] = "([^/:]+)";

}  // namespace

int HttpStatusForCode(int code) {
  // grpc-gateway's runtime.HTTPStatusFromCode.
  switch (code) {
    case 0:
      return 200;  // OK
    case 1:
      return 499;  // CANCELLED
    case 2:
      return 500;  // UNKNOWN
    case 3:
      return 400;  // INVALID_ARGUMENT
    case 4:
      return 504;  // DEADLINE_EXCEEDED
    case 5:
      return 404;  // NOT_FOUND
    case 6:
      return 409;  // ALREADY_EXISTS
    case 7:
      return 403;  // PERMISSION_DENIED
    case 8:
      return 429;  // RESOURCE_EXHAUSTED
    case 9:
      return 400;  // FAILED_PRECONDITION
    case 10:
      return 409;  // ABORTED
    case 11:
      return 400;  // OUT_OF_RANGE
    case 12:
      return 501;  // UNIMPLEMENTED
    case 13:
      return 500;  // INTERNAL
    case 14:
      return 503;  // UNAVAILABLE
    case 15:
      return 500;  // DATA_LOSS
    case 16:
      return 401;  // UNAUTHENTICATED
    default:
      return 500;
  }
}

struct HttpApi::Impl {
  HttpServices services;
  HttpOptions options;
  bool loopback = true;
  // Open watch streams, each holding a pool thread: at most half the pool, so that streams
  // never starve the unary calls (and the page) of threads.
  std::atomic<int> streams{0};
  int max_streams = 8;
  std::unique_ptr<httplib::Server> server;
  std::thread thread;

  void Record(const Endpoint& e, int code, std::chrono::steady_clock::time_point start) const {
    if (services.metrics == nullptr) return;
    services.metrics->RecordCall(
        e.service, e.method, code,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }

  // A unary gRPC method at METHOD PATTERN.
  template <typename Req, typename Resp, typename Service>
  void Unary(const char* http_method, const std::string& pattern, Endpoint e, Service* service,
             grpc::Status (Service::*method)(const Call&, const Req*, Resp*)) {
    httplib::Server::Handler h = [this, e, service, method](const httplib::Request& req,
                                                            httplib::Response& res) {
      const auto start = std::chrono::steady_clock::now();
      Req request;
      Resp response;
      Clock::time_point deadline;
      grpc::Status s = Decode(req, e, &request);
      if (s.ok()) s = ParseDeadline(req, &deadline);
      if (s.ok()) s = (service->*method)(HttpCall(req, deadline), &request, &response);
      Record(e, s.error_code(), start);
      if (!s.ok()) return Reply(res, s);
      res.status = 200;
      res.set_header("Cache-Control", "no-store");
      res.set_content(ToJson(response), "application/json");
    };
    const std::string m = http_method;
    if (m == "GET") server->Get(pattern, h);
    if (m == "POST") server->Post(pattern, h);
    if (m == "DELETE") server->Delete(pattern, h);
  }

  // WatchJob as Server-Sent Events: one `job` event per change, the last one final; a failure
  // after the stream began is an `error` event with the google.rpc.Status JSON.
  void WatchJob(const std::string& pattern) {
    server->Get(pattern, [this](const httplib::Request& req, httplib::Response& res) {
      const Endpoint e{"viab.v1.SolveService", "WatchJob", "id", false};
      const auto start = std::chrono::steady_clock::now();
      auto request = std::make_shared<v1::GetJobRequest>();
      Clock::time_point deadline;
      grpc::Status s = Decode(req, e, request.get());
      if (s.ok()) s = ParseDeadline(req, &deadline);
      // A job that does not exist is a plain 404, before the stream's 200 is sent.
      v1::Job job;
      if (s.ok()) s = services.solves->GetJob(HttpCall(req, deadline), request.get(), &job);
      if (s.ok() && streams.fetch_add(1) >= max_streams) {
        streams.fetch_sub(1);
        s = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                         absl::StrCat("watch: ", max_streams,
                                      " streams are open, the most this server keeps; poll GET "
                                      "/v1/jobs/{id} or try again later"));
      }
      if (!s.ok()) {
        Record(e, s.error_code(), start);
        return Reply(res, s);
      }
      res.set_header("Cache-Control", "no-store");
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, e, start, request, deadline, &req](size_t, httplib::DataSink& sink) {
            SseCall call(req, deadline, &sink);
            grpc::Status st = services.solves->WatchJob(call, request.get(), [&](const v1::Job& j) {
              return call.Write(absl::StrCat("event: job\ndata: ", ToJson(j), "\n\n"));
            });
            if (!st.ok()) {
              call.Write(absl::StrCat(
                  "event: error\ndata: ", StatusJson(st.error_code(), st.error_message()), "\n\n"));
            }
            Record(e, st.error_code(), start);
            sink.done();
            return true;
          },
          [this](bool) { streams.fetch_sub(1); });
    });
  }

  void Routes() {
    KernelServiceImpl* k = services.kernels;
    SolveServiceImpl* j = services.solves;
    const std::string name = kSegment;
    const char* ks = "viab.v1.KernelService";
    const char* ss = "viab.v1.SolveService";
    Unary("GET", "/v1/kernels", {ks, "ListKernels", nullptr, false}, k,
          &KernelServiceImpl::ListKernels);
    Unary("GET", "/v1/kernels/" + name, {ks, "GetKernel", "name", false}, k,
          &KernelServiceImpl::GetKernel);
    Unary("DELETE", "/v1/kernels/" + name, {ks, "DeleteKernel", "name", false}, k,
          &KernelServiceImpl::DeleteKernel);
    Unary("POST", "/v1/kernels/" + name + ":value", {ks, "Value", "kernel", true}, k,
          &KernelServiceImpl::Value);
    Unary("POST", "/v1/kernels/" + name + ":feedback", {ks, "Feedback", "kernel", true}, k,
          &KernelServiceImpl::Feedback);
    Unary("POST", "/v1/kernels/" + name + ":slice", {ks, "GetSlice", "kernel", true}, k,
          &KernelServiceImpl::GetSlice);
    Unary("POST", "/v1/kernels/" + name + ":rollout", {ks, "Rollout", "kernel", true}, k,
          &KernelServiceImpl::Rollout);
    Unary("POST", "/v1/jobs", {ss, "SubmitSolve", nullptr, true}, j,
          &SolveServiceImpl::SubmitSolve);
    Unary("GET", "/v1/jobs", {ss, "ListJobs", nullptr, false}, j, &SolveServiceImpl::ListJobs);
    Unary("GET", "/v1/jobs/" + name, {ss, "GetJob", "id", false}, j, &SolveServiceImpl::GetJob);
    Unary("POST", "/v1/jobs/" + name + ":cancel", {ss, "CancelJob", "id", true}, j,
          &SolveServiceImpl::CancelJob);
    Unary("DELETE", "/v1/jobs/" + name, {ss, "DeleteJob", "id", false}, j,
          &SolveServiceImpl::DeleteJob);
    WatchJob("/v1/jobs/" + name + ":watch");
    Unary("GET", "/v1/health", {"grpc.health.v1.Health", "Check", nullptr, false}, services.health,
          &HealthServiceImpl::Check);
    server->Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      res.set_content(services.metrics ? services.metrics->Render() : "",
                      "text/plain; version=0.0.4");
    });
    // The page.
    server->Get("/|/web/(examples/)?[A-Za-z0-9_.-]+",
                [](const httplib::Request& req, httplib::Response& res) {
                  const WebAsset* a = FindWebAsset(req.path == "/" ? "/web/index.html" : req.path);
                  if (a == nullptr)
                    return Reply(res, 5, absl::StrCat("no such file: ", Echo(req.path)));
                  res.set_header("Cache-Control", "no-cache");
                  res.set_content(reinterpret_cast<const char*>(a->data), a->size, a->content_type);
                });
  }

  // Rules that hold for every request, before routing.
  httplib::Server::HandlerResponse PreRouting(const httplib::Request& req,
                                              httplib::Response& res) const {
    // DNS rebinding: a page of another site whose name was re-pointed at 127.0.0.1 is
    // same-origin for the browser, but its requests carry that name as Host.
    if (loopback) {
      std::string host = req.get_header_value("Host");
      if (absl::StartsWith(host, "[")) {
        host = host.substr(0, host.find(']') + 1);
      } else {
        host = host.substr(0, host.rfind(':'));
      }
      const std::string lower = absl::AsciiStrToLower(host);
      if (lower != "localhost" && lower != "[::1]" && !IsLoopbackListen(lower + ":0")) {
        Reply(res, 7,
              absl::StrCat("Host header '", Echo(req.get_header_value("Host")),
                           "': a loopback listener answers only localhost, 127.x.x.x or [::1]"));
        return httplib::Server::HandlerResponse::Handled;
      }
    }
    if (!options.allow_origin.empty() && req.method == "OPTIONS") {
      res.status = 204;
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  }

  // cpp-httplib's own refusals (no route, a body over the limit, a malformed request) as
  // google.rpc.Status JSON like every other error.
  httplib::Server::HandlerResponse Error(const httplib::Request& req,
                                         httplib::Response& res) const {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    const int status = res.status;
    if (status == 404) {
      Reply(res, 5, absl::StrCat("no endpoint ", Echo(req.method), " ", Echo(req.path)));
    } else if (status == 413) {
      Reply(res, 8,
            absl::StrCat("request body over the limit of ", options.max_body_bytes, " bytes"));
    } else if (status == 414) {
      Reply(res, 3,
            absl::StrCat("request URI over the limit of ", CPPHTTPLIB_REQUEST_URI_MAX_LENGTH,
                         " bytes"));
    } else if (status == 405) {
      Reply(res, 12, absl::StrCat("method ", Echo(req.method), " not allowed"));
    } else if (status == 400) {
      Reply(res, 3, "malformed HTTP request");
    } else {
      Reply(res, 2, absl::StrCat("HTTP ", status));
    }
    res.status = status;
    return httplib::Server::HandlerResponse::Handled;
  }
};

absl::StatusOr<std::unique_ptr<HttpApi>> HttpApi::Start(const HttpOptions& options,
                                                        const HttpServices& services) {
  if (options.tls_cert.empty() != options.tls_key.empty()) {
    return absl::InvalidArgumentError("--tls-cert and --tls-key: give both or neither");
  }
  std::string host;
  int port = -1;
  const std::string& l = options.listen;
  const size_t colon = l.rfind(':');
  if (colon == std::string::npos || !absl::SimpleAtoi(l.substr(colon + 1), &port) || port < 0 ||
      port > 65535) {
    return absl::InvalidArgumentError(
        absl::StrCat("--http-listen ", Echo(l), ": expected HOST:PORT (port 0: any free port)"));
  }
  host = l.substr(0, colon);
  if (absl::StartsWith(host, "[") && absl::EndsWith(host, "]")) {
    host = host.substr(1, host.size() - 2);
  }
  if (host.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("--http-listen ", Echo(l), ": no host"));
  }
  std::unique_ptr<HttpApi> api(new HttpApi());
  api->impl_ = std::make_unique<Impl>();
  Impl& impl = *api->impl_;
  impl.services = services;
  impl.options = options;
  impl.loopback = IsLoopbackListen(options.listen);
  if (!options.tls_cert.empty()) {
    auto ssl =
        std::make_unique<httplib::SSLServer>(options.tls_cert.c_str(), options.tls_key.c_str());
    if (!ssl->is_valid()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--tls-cert ", options.tls_cert, " / --tls-key ", options.tls_key,
          ": not a usable certificate and key for HTTPS (PEM files, the key matching)"));
    }
    impl.server = std::move(ssl);
  } else {
    impl.server = std::make_unique<httplib::Server>();
  }
  httplib::Server& svr = *impl.server;
  const int threads = std::max(2, options.threads);
  impl.max_streams = std::max(1, threads / 2);
  svr.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  svr.set_payload_max_length(options.max_body_bytes);
  svr.set_keep_alive_max_count(1000);
  svr.set_tcp_nodelay(true);
  httplib::Headers headers = {{"Content-Security-Policy", kContentSecurityPolicy},
                              {"X-Content-Type-Options", "nosniff"},
                              {"Referrer-Policy", "no-referrer"},
                              {"X-Frame-Options", "DENY"}};
  if (!options.allow_origin.empty()) {
    headers.emplace("Access-Control-Allow-Origin", options.allow_origin);
    headers.emplace("Access-Control-Allow-Methods", "GET, POST, DELETE");
    headers.emplace("Access-Control-Allow-Headers", "Authorization, Content-Type, Grpc-Timeout");
    headers.emplace("Access-Control-Max-Age", "600");
    headers.emplace("Vary", "Origin");
  }
  svr.set_default_headers(headers);
  Impl* p = &impl;
  svr.set_pre_routing_handler(httplib::Server::HandlerWithResponse(
      [p](const httplib::Request& req, httplib::Response& res) {
        return p->PreRouting(req, res);
      }));
  svr.set_error_handler(httplib::Server::HandlerWithResponse(
      [p](const httplib::Request& req, httplib::Response& res) { return p->Error(req, res); }));
  svr.set_exception_handler([](const httplib::Request&, httplib::Response& res,
                               std::exception_ptr) { Reply(res, 13, "internal error"); });
  impl.Routes();
  if (port == 0) {
    port = svr.bind_to_any_port(host);
    if (port < 0) port = 0;
  } else if (!svr.bind_to_port(host, port)) {
    port = 0;
  }
  if (port == 0) {
    return absl::UnavailableError(absl::StrCat("--http-listen ", Echo(l), ": cannot listen"));
  }
  api->port_ = port;
  impl.thread = std::thread([p] { p->server->listen_after_bind(); });
  return api;
}

void HttpApi::Stop() {
  if (!impl_ || !impl_->server) return;
  impl_->server->stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

HttpApi::~HttpApi() { Stop(); }

}  // namespace viab::server
