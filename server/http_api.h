// viabd's HTTP/JSON API and web page (`--http-listen`): the gRPC API over HTTP/1.1, one endpoint
// per gRPC method, google.api.http-style paths (those of grpc-gateway and Envoy's transcoder),
// requests and answers in protobuf's canonical JSON mapping, errors as google.rpc.Status JSON
// with the HTTP status grpc-gateway maps each code to. Every endpoint calls the same handler as
// its gRPC method (server/services.h): one implementation, two transports. The page
// (server/web/, embedded at build time) is served from / under a Content-Security-Policy that
// allows only its own scripts. cpp-httplib (Debian's libcpp-httplib-dev) stays behind this
// header; docs/server.md "HTTP and the web page" says why that library.
#ifndef VIAB_SERVER_HTTP_API_H_
#define VIAB_SERVER_HTTP_API_H_

#include <atomic>
#include <cstddef>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "server/metrics.h"
#include "server/services.h"

namespace viab::server {

struct HttpOptions {
  std::string listen;                // HOST:PORT, [V6]:PORT; port 0: any free port
  std::string tls_cert, tls_key;     // PEM files: HTTPS when given (both or neither)
  int threads = 16;                  // connections served at once (an SSE stream holds one)
  size_t max_body_bytes = 64 << 20;  // as gRPC's receive limit
  // CORS: the one origin allowed to call from another page's scripts; empty: none (default).
  std::string allow_origin;
};

// The handlers the endpoints call, and what they report to.
struct HttpServices {
  KernelServiceImpl* kernels = nullptr;
  SolveServiceImpl* solves = nullptr;
  HealthServiceImpl* health = nullptr;
  Metrics* metrics = nullptr;
};

class HttpApi {
 public:
  static absl::StatusOr<std::unique_ptr<HttpApi>> Start(const HttpOptions& options,
                                                        const HttpServices& services);
  ~HttpApi();  // Stop()
  int port() const { return port_; }
  // Stops listening and waits for the requests in flight (an SSE stream ends within 250 ms
  // once the server is stopping).
  void Stop();

 private:
  struct Impl;
  HttpApi() = default;
  std::unique_ptr<Impl> impl_;
  int port_ = 0;
};

// grpc-gateway's HTTP status for a canonical status code (google.rpc.Code).
int HttpStatusForCode(int code);

}  // namespace viab::server

#endif  // VIAB_SERVER_HTTP_API_H_
