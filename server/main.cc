// viabd: the kernel service. Serves the kernels of a store directory over gRPC
// (viab.v1.KernelService), runs remote solves (viab.v1.SolveService), health and reflection.
//
//   viabd --store DIR [--listen 127.0.0.1:50051] [--workers 1] [--threads 0]
//         [--token TOKEN | --token-file FILE] [--tls-cert PEM --tls-key PEM]
//         [--max-batch 4096] [--checkpoint-every 30] [--max-pollers 16] [--rescan-every 5]
//         [--solve-nice 10] [--port-file FILE]
//
// SIGTERM / SIGINT drain: running jobs checkpoint, calls in flight finish (5 s grace), exit 0.
#include <pthread.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "CLI/CLI.hpp"
#include "absl/strings/ascii.h"
#include "server/server.h"
#include "sim/reduced/reduced_model.h"
#include "solver/models/examples.h"

int main(int argc, char** argv) {
  viab::RegisterExampleModels();
  viab::RegisterAircraftModels();
  CLI::App app{"viabd: the viability kernel service (gRPC)"};
  viab::server::ServerOptions o;
  std::string token_file, port_file;
  app.add_option("--listen", o.listen, "address to listen on (port 0: any free port)")
      ->capture_default_str();
  app.add_option("--store", o.store, "kernel store directory")->required();
  app.add_option("--workers", o.workers, "concurrent solves")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--threads", o.threads, "threads per solve when the spec gives none (0: all)")
      ->check(CLI::Range(0, 1024));
  auto* tok = app.add_option("--token", o.token, "bearer token for submit, cancel and delete");
  app.add_option("--token-file", token_file, "read the bearer token from a file")->excludes(tok);
  app.add_option("--tls-cert", o.tls_cert, "TLS certificate chain (PEM)");
  app.add_option("--tls-key", o.tls_key, "TLS private key (PEM)");
  app.add_option("--max-batch", o.max_batch, "most states or queries in one call")
      ->check(CLI::Range(1, 1 << 20))
      ->capture_default_str();
  app.add_option("--checkpoint-every", o.checkpoint_seconds,
                 "seconds between checkpoints of a running job")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--max-pollers", o.max_pollers, "gRPC polling threads kept alive")
      ->check(CLI::Range(2, 256))
      ->capture_default_str();
  app.add_option("--solve-nice", o.solve_nice,
                 "niceness of solve threads, so that queries preempt sweeps (0: none)")
      ->check(CLI::Range(0, 19))
      ->capture_default_str();
  app.add_option("--rescan-every", o.rescan_seconds,
                 "seconds between scans of the store for new, changed or removed files (0: off)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--port-file", port_file, "write the port listened on to this file");
  CLI11_PARSE(app, argc, argv);

  if (!token_file.empty()) {
    std::ifstream in(token_file);
    if (!in) {
      std::fprintf(stderr, "viabd: error: --token-file %s: cannot open\n", token_file.c_str());
      return 2;
    }
    std::stringstream ss;
    ss << in.rdbuf();
    o.token = std::string(absl::StripAsciiWhitespace(ss.str()));
  }

  // Block the stop signals in every thread (gRPC and the workers inherit the mask), and take
  // them synchronously below: no work happens in a signal handler.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  absl::StatusOr<std::unique_ptr<viab::server::Server>> server = viab::server::Server::Start(o);
  if (!server.ok()) {
    std::fprintf(stderr, "viabd: error: %s\n", std::string(server.status().message()).c_str());
    return server.status().code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
  }
  std::printf("viabd: listening on port %d (%s), store %s: %d kernels%s%s\n", (*server)->port(),
              o.listen.c_str(), o.store.c_str(), (*server)->kernels_loaded(),
              o.token.empty() ? "" : ", token required for mutating calls",
              o.tls_cert.empty() ? "" : ", TLS");
  std::fflush(stdout);
  if (!port_file.empty()) {
    const std::string tmp = port_file + ".tmp";
    std::ofstream(tmp) << (*server)->port() << "\n";
    std::rename(tmp.c_str(), port_file.c_str());
  }
  int sig = 0;
  sigwait(&stop_signals, &sig);
  std::printf("viabd: %s: draining\n", sig == SIGTERM ? "SIGTERM" : "SIGINT");
  std::fflush(stdout);
  (*server)->Shutdown(std::chrono::seconds(5));
  std::printf("viabd: stopped\n");
  return 0;
}
