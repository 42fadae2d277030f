// viabd as a library: the kernel store, the job database, the solve workers and the gRPC
// server wired together, so that tests and benchmarks can run a server in-process and
// main() stays a flag parser.
#ifndef VIAB_SERVER_SERVER_H_
#define VIAB_SERVER_SERVER_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "grpcpp/server.h"
#include "server/grpc_services.h"
#include "server/http_api.h"
#include "server/job_store.h"
#include "server/kernel_store.h"
#include "server/metrics.h"
#include "server/services.h"
#include "server/solve_launcher.h"
#include "server/solve_manager.h"

namespace viab::server {

struct ServerOptions {
  std::string listen = "127.0.0.1:50051";  // port 0: any free port (see Server::port)
  std::string store = "kernels";
  int workers = 1;
  int threads = 0;
  double checkpoint_seconds = 30;
  int max_batch = 4096;
  int max_pollers = 16;       // gRPC polling threads kept alive (sync server)
  int solve_nice = 10;        // niceness of solve threads, so queries preempt sweeps
  double rescan_seconds = 5;  // how often the store directory is rescanned (0: only at start)
  std::string token;          // empty: no authentication
  // A listen address beyond loopback without a token is refused unless this is set (then the
  // network in front, a firewall, a published port or a Kubernetes Service, decides).
  bool allow_unauthenticated = false;
  std::string tls_cert, tls_key;  // PEM files; both or neither
  std::string metrics_listen;     // HOST:PORT of the Prometheus endpoint; empty: none
  // The largest memory budget a job may ask for (solver.memory_budget_mib), MiB; 0: no cap.
  // viabd's default: the machine's RAM.
  uint64_t max_job_memory_mib = 0;
  // HOST:PORT of the HTTP/JSON API and the web page (server/http_api.h); empty: none. The same
  // token and TLS as the gRPC listener, and the same refusal beyond loopback without a token.
  std::string http_listen;
  std::string http_allow_origin;  // CORS: one origin allowed; empty: none
  // The models kernels and solves are built with (required; the caller's, e.g. viabd's main
  // registers the example and aircraft models). Must outlive the server.
  const ModelRegistry* models = nullptr;
  std::string launcher = "in-process";  // or "mpirun" (server/solve_launcher.h)
  MpirunOptions mpirun;                 // with launcher "mpirun"
};

// Whether a --listen address reaches this machine only: 127.0.0.0/8, ::1, localhost, a unix
// socket. Anything else (0.0.0.0, [::], an interface's address, a host name) is the network.
bool IsLoopbackListen(const std::string& listen);

class Server {
 public:
  static absl::StatusOr<std::unique_ptr<Server>> Start(const ServerOptions& options);
  ~Server();

  int port() const { return port_; }
  int kernels_loaded() const { return kernels_loaded_; }
  // How jobs run, for the log: "in-process" or the mpirun command's shape.
  const std::string& launcher() const { return launcher_; }
  // The metrics endpoint's port (0 when --metrics-listen is off).
  int metrics_port() const { return metrics_http_ ? metrics_http_->port() : 0; }
  // The HTTP API's port (0 when --http-listen is off).
  int http_port() const { return http_ ? http_->port() : 0; }
  // Health turns NOT_SERVING, running jobs checkpoint (they resume on the next start), and
  // calls in flight get until `grace` to finish before they are cancelled.
  void Shutdown(std::chrono::milliseconds grace);

 private:
  Server() = default;

  std::atomic<bool> stopping_{false};
  std::unique_ptr<KernelStore> kernels_;
  std::unique_ptr<JobStore> jobs_;
  std::unique_ptr<SolveManager> manager_;
  std::unique_ptr<Authorizer> auth_;
  std::unique_ptr<KernelServiceImpl> kernel_service_;
  std::unique_ptr<SolveServiceImpl> solve_service_;
  std::unique_ptr<HealthServiceImpl> health_service_;
  std::unique_ptr<GrpcKernelService> grpc_kernel_service_;
  std::unique_ptr<GrpcSolveService> grpc_solve_service_;
  std::unique_ptr<GrpcHealthService> grpc_health_service_;
  std::unique_ptr<Metrics> metrics_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<MetricsHttpServer> metrics_http_;
  std::unique_ptr<HttpApi> http_;
  void RescanLoop();

  std::thread rescanner_;
  std::mutex rescan_mu_;
  std::condition_variable rescan_cv_;
  double rescan_seconds_ = 0;
  int lock_fd_ = -1;
  int port_ = 0;
  int kernels_loaded_ = 0;
  std::string launcher_;
  bool shut_down_ = false;
};

}  // namespace viab::server

#endif  // VIAB_SERVER_SERVER_H_
