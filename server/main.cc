// viabd: the kernel service. Serves the kernels of a store directory over gRPC
// (viab.v1.KernelService), runs remote solves (viab.v1.SolveService), health and reflection.
//
//   viabd --store DIR [--listen 127.0.0.1:50051] [--workers 1] [--threads 0]
//         [--token TOKEN | --token-file FILE] [--tls-cert PEM --tls-key PEM]
//         [--max-batch 4096] [--checkpoint-every 30] [--max-pollers 16] [--rescan-every 5]
//         [--solve-nice 10] [--port-file FILE] [--log-format text|json]
//         [--metrics-listen 127.0.0.1:9464]
//         [--launcher in-process|mpirun [--mpi-ranks 2] [--mpirun PATH] [--mpirun-args "ARGS"]
//          [--viabsolve PATH]]
//
// SIGTERM / SIGINT drain: running jobs checkpoint, calls in flight finish (5 s grace), exit 0.
#include <pthread.h>

#include <csignal>
#include <cstdio>

#include "CLI/CLI.hpp"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "base/file.h"
#include "server/log.h"
#include "server/server.h"
#include "sim/reduced/reduced_model.h"
#include "solver/models/examples.h"

int main(int argc, char** argv) {
  // The models viabd builds kernels and solves with: the example games and the aircraft.
  viab::ModelRegistry models;
  for (const absl::Status& s :
       {viab::RegisterExampleModels(models), viab::RegisterAircraftModels(models)}) {
    if (!s.ok()) {
      std::fprintf(stderr, "viabd: %s\n", std::string(s.message()).c_str());
      return 1;
    }
  }
  CLI::App app{"viabd: the viability kernel service (gRPC)"};
  viab::server::ServerOptions o;
  o.models = &models;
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
  std::string log_format = "text";
  app.add_option("--log-format", log_format,
                 "text (key=value) or json (one object per line), on stderr")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app.add_option("--metrics-listen", o.metrics_listen,
                 "serve Prometheus metrics on http://HOST:PORT/metrics (default: off)");
  app.add_option("--launcher", o.launcher,
                 "how a job's solve runs: in-process (worker threads of viabd) or mpirun "
                 "(MPIRUN ARGS -n RANKS VIABSOLVE ..., a process group per job)")
      ->capture_default_str();
  // Strings, checked below: a bad value must exit 2 naming the flag, like every start error.
  std::string mpi_ranks, mpirun_args;
  auto* ranks_opt =
      app.add_option("--mpi-ranks", mpi_ranks, "mpirun launcher: MPI ranks per job (default 2)");
  auto* mpirun_opt = app.add_option("--mpirun", o.mpirun.mpirun,
                                    "mpirun launcher: the launcher program (default: mpirun on "
                                    "PATH)");
  auto* args_opt = app.add_option("--mpirun-args", mpirun_args,
                                  "mpirun launcher: extra arguments before -n, split on spaces "
                                  "(e.g. --mpirun-args=\"--oversubscribe --bind-to none\")");
  auto* viabsolve_opt = app.add_option(
      "--viabsolve", o.mpirun.viabsolve,
      "mpirun launcher: the viabsolve to run (default: beside viabd, in its build tree, or on "
      "PATH)");
  // "--mpirun-args --oversubscribe" would read as a flag of viabd's own; the value of this
  // option is always the next word.
  std::vector<std::string> joined;
  joined.reserve(static_cast<size_t>(argc));  // args keeps pointers into it
  std::vector<char*> args(argv, argv + argc);
  for (size_t i = 1; i + 1 < args.size(); ++i) {
    if (std::string(args[i]) == "--mpirun-args") {
      joined.push_back(std::string("--mpirun-args=") + args[i + 1]);
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i),
                 args.begin() + static_cast<std::ptrdiff_t>(i) + 2);
      args.insert(args.begin() + static_cast<std::ptrdiff_t>(i), joined.back().data());
    }
  }
  try {
    app.parse(static_cast<int>(args.size()), args.data());
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  viab::server::SetLogFormat(*viab::server::ParseLogFormat(log_format));
  using viab::server::LogError;
  using viab::server::LogInfo;
  auto usage_error = [](const std::string& flag, const std::string& msg) {
    LogError("start_failed", msg, {{"flag", flag}});
    return 2;
  };
  if (o.launcher != "in-process" && o.launcher != "mpirun") {
    return usage_error("--launcher",
                       "--launcher " + o.launcher + ": expected in-process or mpirun");
  }
  if (o.launcher != "mpirun") {
    for (auto [opt, flag] : {std::pair{ranks_opt, "--mpi-ranks"},
                             {mpirun_opt, "--mpirun"},
                             {args_opt, "--mpirun-args"},
                             {viabsolve_opt, "--viabsolve"}}) {
      if (opt->count() > 0) {
        return usage_error(flag, std::string(flag) + ": only with --launcher=mpirun");
      }
    }
  }
  if (!mpi_ranks.empty() && (!absl::SimpleAtoi(mpi_ranks, &o.mpirun.ranks) || o.mpirun.ranks < 1 ||
                             o.mpirun.ranks > 4096)) {
    return usage_error("--mpi-ranks",
                       "--mpi-ranks " + mpi_ranks + ": expected a whole number from 1 to 4096");
  }
  o.mpirun.mpirun_args = absl::StrSplit(mpirun_args, ' ', absl::SkipEmpty());

  if (!token_file.empty()) {
    absl::StatusOr<std::string> token = viab::base::ReadFile(token_file);
    if (!token.ok()) {
      LogError("start_failed", absl::StrCat("--token-file ", token.status().message()),
               {{"flag", "--token-file"}, {"path", token_file}});
      return 2;
    }
    o.token = std::string(absl::StripAsciiWhitespace(*token));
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
    LogError("start_failed", server.status().message(),
             {{"code", absl::StatusCodeToString(server.status().code())}});
    return server.status().code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
  }
  // The sentence keeps "listening on port N": scripts (demo.sh) read the port from it.
  LogInfo("listening",
          absl::StrCat("listening on port ", (*server)->port(), " (", o.listen, "), store ",
                       o.store, ": ", (*server)->kernels_loaded(), " kernels",
                       o.token.empty() ? "" : ", token required for mutating calls",
                       o.tls_cert.empty() ? "" : ", TLS"),
          {{"port", (*server)->port()},
           {"listen", o.listen},
           {"store", o.store},
           {"kernels", (*server)->kernels_loaded()},
           {"token", !o.token.empty()},
           {"tls", !o.tls_cert.empty()},
           {"launcher", (*server)->launcher()},
           {"metrics_port", (*server)->metrics_port()}});
  if (!port_file.empty()) {
    // Scripts poll for this file and read it at once: it must appear whole. A failure is
    // reported but does not stop a server that is already serving.
    if (absl::Status s =
            viab::base::WriteFileAtomically(port_file, absl::StrCat((*server)->port(), "\n"));
        !s.ok()) {
      LogError("port_file_failed", absl::StrCat("--port-file ", s.message()),
               {{"flag", "--port-file"}, {"path", port_file}});
    }
  }
  int sig = 0;
  sigwait(&stop_signals, &sig);
  const char* sig_name = sig == SIGTERM ? "SIGTERM" : "SIGINT";
  LogInfo("draining", absl::StrCat(sig_name, ": draining"), {{"signal", sig_name}});
  (*server)->Shutdown(std::chrono::seconds(5));
  LogInfo("stopped", "stopped");
  return 0;
}
