// viabd: the kernel service. Serves the kernels of a store directory over gRPC
// (viab.v1.KernelService), runs remote solves (viab.v1.SolveService), health and reflection.
//
//   viabd --store DIR [--listen 127.0.0.1:50051] [--workers 1] [--threads 0]
//         [--token TOKEN | --token-file FILE] [--allow-unauthenticated]
//         [--tls-cert PEM --tls-key PEM]
//         [--max-batch 4096] [--checkpoint-every 30] [--max-pollers 16] [--rescan-every 5]
//         [--solve-nice 10] [--port-file FILE] [--log-format text|json]
//         [--metrics-listen 127.0.0.1:9464] [--max-job-memory-mib RAM]
//         [--http-listen 127.0.0.1:8080 [--http-port-file FILE] [--http-allow-origin ORIGIN]]
//         [--launcher in-process|mpirun [--mpi-ranks 2] [--mpirun PATH] [--mpirun-args "ARGS"]
//          [--viabsolve PATH]]
//
// SIGTERM / SIGINT drain: running jobs checkpoint, calls in flight finish (5 s grace), exit 0.
#include <pthread.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <optional>
#include <tuple>

#include "CLI/CLI.hpp"
#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "server/log.h"
#include "server/server.h"
#include "sim/reduced/reduced_model.h"
#include "solver/models/examples.h"

namespace viab::server {
namespace {

// The command line. Most flags set ServerOptions directly; the others are main's own (the port
// file, the log format) or are checked and turned into options by ResolveFlags.
struct Flags {
  ServerOptions server;
  std::string token_file, port_file, http_port_file;
  std::string log_format = "text";
  // Strings, checked in ResolveFlags: a bad value must exit 2 naming the flag, like every start
  // error.
  std::string mpi_ranks, mpirun_args;
  // The mpirun launcher's own flags, to refuse them with another launcher.
  CLI::Option *ranks_opt = nullptr, *mpirun_opt = nullptr, *args_opt = nullptr,
              *viabsolve_opt = nullptr;
};

// The models viabd builds kernels and solves with: the example games and the aircraft.
absl::Status RegisterModels(ModelRegistry& models) {
  for (const absl::Status& s : {RegisterExampleModels(models), RegisterAircraftModels(models)}) {
    RETURN_IF_ERROR(s);
  }
  return absl::OkStatus();
}

// The machine's RAM in MiB (0 when unknown): the default cap of a job's memory budget.
uint64_t MachineMemoryMib() {
  const long pages = sysconf(_SC_PHYS_PAGES), page_size = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page_size <= 0) return 0;
  return static_cast<uint64_t>(pages) * static_cast<uint64_t>(page_size) >> 20;
}

// What is served, to whom, and how the server reports.
void DeclareServingFlags(CLI::App& app, Flags& f) {
  ServerOptions& o = f.server;
  app.add_option("--listen", o.listen, "address to listen on (port 0: any free port)")
      ->capture_default_str();
  app.add_option("--store", o.store, "kernel store directory")->required();
  app.add_option("--workers", o.workers, "concurrent solves")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--threads", o.threads, "threads per solve when the spec gives none (0: all)")
      ->check(CLI::Range(0, 1024));
  auto* tok = app.add_option("--token", o.token, "bearer token for submit, cancel and delete");
  app.add_option("--token-file", f.token_file, "read the bearer token from a file")->excludes(tok);
  app.add_flag("--allow-unauthenticated", o.allow_unauthenticated,
               "listen beyond loopback without a token (the network in front decides who "
               "connects); refused otherwise");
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
  app.add_option("--port-file", f.port_file, "write the port listened on to this file");
  app.add_option("--log-format", f.log_format,
                 "text (key=value) or json (one object per line), on stderr")
      ->check(CLI::IsMember({"text", "json"}))
      ->capture_default_str();
  app.add_option("--metrics-listen", o.metrics_listen,
                 "serve Prometheus metrics on http://HOST:PORT/metrics (default: off)");
  app.add_option("--http-listen", o.http_listen,
                 "serve the HTTP/JSON API and the web page on HOST:PORT (default: off; the same "
                 "token, TLS and loopback rule as --listen; port 0: any free port)");
  app.add_option("--http-port-file", f.http_port_file,
                 "write the HTTP port listened on to this file");
  app.add_option("--http-allow-origin", o.http_allow_origin,
                 "CORS: let scripts of this one origin (e.g. https://app.example) call the HTTP "
                 "API (default: none)");
  o.max_job_memory_mib = MachineMemoryMib();
  app.add_option("--max-job-memory-mib", o.max_job_memory_mib,
                 "largest solver.memory_budget_mib a job may ask for (default: this machine's "
                 "RAM; 0: no cap)")
      ->capture_default_str();
}

// How a job's solve runs. Declared after the serving flags: --help lists them in this order.
void DeclareLauncherFlags(CLI::App& app, Flags& f) {
  ServerOptions& o = f.server;
  app.add_option("--launcher", o.launcher,
                 "how a job's solve runs: in-process (worker threads of viabd) or mpirun "
                 "(MPIRUN ARGS -n RANKS VIABSOLVE ..., a process group per job)")
      ->capture_default_str();
  f.ranks_opt =
      app.add_option("--mpi-ranks", f.mpi_ranks, "mpirun launcher: MPI ranks per job (default 2)");
  f.mpirun_opt = app.add_option("--mpirun", o.mpirun.mpirun,
                                "mpirun launcher: the launcher program (default: mpirun on "
                                "PATH)");
  f.args_opt = app.add_option("--mpirun-args", f.mpirun_args,
                              "mpirun launcher: extra arguments before -n, split on spaces "
                              "(e.g. --mpirun-args=\"--oversubscribe --bind-to none\")");
  f.viabsolve_opt = app.add_option(
      "--viabsolve", o.mpirun.viabsolve,
      "mpirun launcher: the viabsolve to run (default: beside viabd, in its build tree, or on "
      "PATH)");
}

// argv with every "--mpirun-args VALUE" as one "--mpirun-args=VALUE" word: "--mpirun-args
// --oversubscribe" would read as a flag of viabd's own; the value of this option is always the
// next word. args points into joined, whose strings stay put when the struct moves.
struct JoinedArgs {
  std::vector<std::string> joined;
  std::vector<char*> args;
};

JoinedArgs JoinMpirunArgs(int argc, char** argv) {
  JoinedArgs a;
  a.joined.reserve(static_cast<size_t>(argc));  // args keeps pointers into it
  a.args.assign(argv, argv + argc);
  std::vector<char*>& args = a.args;
  for (size_t i = 1; i + 1 < args.size(); ++i) {
    if (std::string(args[i]) == "--mpirun-args") {
      a.joined.push_back(std::string("--mpirun-args=") + args[i + 1]);
      args.erase(args.begin() + static_cast<std::ptrdiff_t>(i),
                 args.begin() + static_cast<std::ptrdiff_t>(i) + 2);
      args.insert(args.begin() + static_cast<std::ptrdiff_t>(i), a.joined.back().data());
    }
  }
  return a;
}

// A start error found in the flags: logged with the flag, exit 2 like CLI11's own usage errors.
int UsageError(const std::string& flag, const std::string& msg) {
  LogError("start_failed", msg, {{"flag", flag}});
  return 2;
}

// The launcher and its flags into ServerOptions; the exit code when they are refused.
std::optional<int> ResolveLauncher(Flags& f) {
  ServerOptions& o = f.server;
  if (o.launcher != "in-process" && o.launcher != "mpirun") {
    return UsageError("--launcher", "--launcher " + o.launcher + ": expected in-process or mpirun");
  }
  if (o.launcher != "mpirun") {
    // A flag that would be ignored is refused: the job would not run as the operator asked.
    for (auto [opt, flag] : {std::pair{f.ranks_opt, "--mpi-ranks"},
                             {f.mpirun_opt, "--mpirun"},
                             {f.args_opt, "--mpirun-args"},
                             {f.viabsolve_opt, "--viabsolve"}}) {
      if (opt->count() > 0) {
        return UsageError(flag, std::string(flag) + ": only with --launcher=mpirun");
      }
    }
  }
  if (!f.mpi_ranks.empty() && (!absl::SimpleAtoi(f.mpi_ranks, &o.mpirun.ranks) ||
                               o.mpirun.ranks < 1 || o.mpirun.ranks > 4096)) {
    return UsageError("--mpi-ranks",
                      "--mpi-ranks " + f.mpi_ranks + ": expected a whole number from 1 to 4096");
  }
  o.mpirun.mpirun_args = absl::StrSplit(f.mpirun_args, ' ', absl::SkipEmpty());
  return std::nullopt;
}

// The options that need more than parsing: the launcher, then the token file; the exit code
// when the server must not start.
std::optional<int> ResolveFlags(Flags& f) {
  if (std::optional<int> refused = ResolveLauncher(f)) return refused;
  if (!f.token_file.empty()) {
    absl::StatusOr<std::string> token = base::ReadFile(f.token_file);
    if (!token.ok()) {
      LogError("start_failed", absl::StrCat("--token-file ", token.status().message()),
               {{"flag", "--token-file"}, {"path", f.token_file}});
      return 2;
    }
    // An editor's trailing newline is not part of the token.
    f.server.token = std::string(absl::StripAsciiWhitespace(*token));
  }
  return std::nullopt;
}

// Blocks the stop signals in every thread (gRPC and the workers inherit the mask, so this runs
// before the server starts), to take them synchronously in ServeUntilStopSignal: no work
// happens in a signal handler.
sigset_t BlockStopSignals() {
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  return stop_signals;
}

// The "listening" line and the port file: what scripts wait for before their first call.
void AnnounceServing(const Flags& f, const Server& server) {
  const ServerOptions& o = f.server;
  // The sentence keeps "listening on port N": scripts (demo.sh) read the port from it.
  LogInfo("listening",
          absl::StrCat("listening on port ", server.port(), " (", o.listen, "), store ", o.store,
                       ": ", server.kernels_loaded(), " kernels",
                       o.token.empty() ? "" : ", token required for mutating calls",
                       o.tls_cert.empty() ? "" : ", TLS"),
          {{"port", server.port()},
           {"listen", o.listen},
           {"store", o.store},
           {"kernels", server.kernels_loaded()},
           {"token", !o.token.empty()},
           {"tls", !o.tls_cert.empty()},
           {"launcher", server.launcher()},
           {"metrics_port", server.metrics_port()},
           {"http_port", server.http_port()}});
  if (server.http_port() > 0) {
    // The page's address, for a person: the host as given, the port as bound.
    std::string host = o.http_listen.substr(0, o.http_listen.rfind(':'));
    if (host == "0.0.0.0" || host == "[::]") host = "localhost";
    const std::string url = absl::StrCat(o.tls_cert.empty() ? "http" : "https", "://", host, ":",
                                         server.http_port(), "/");
    LogInfo("http_listening", absl::StrCat("web page and HTTP API on ", url),
            {{"http_port", server.http_port()}, {"url", url}});
  }
  // Scripts poll for these files and read them at once: they must appear whole (the HTTP
  // port's first: a script that waits for the gRPC one may then read both). A failure is
  // reported but does not stop a server that is already serving.
  for (auto [path, flag, port] :
       {std::tuple{f.http_port_file, "--http-port-file", server.http_port()},
        std::tuple{f.port_file, "--port-file", server.port()}}) {
    if (path.empty()) continue;
    if (absl::Status s = base::WriteFileAtomically(path, absl::StrCat(port, "\n")); !s.ok()) {
      LogError("port_file_failed", absl::StrCat(flag, " ", s.message()),
               {{"flag", flag}, {"path", path}});
    }
  }
}

// Serves until SIGTERM or SIGINT, then drains: running jobs checkpoint, calls in flight get 5 s.
void ServeUntilStopSignal(Server& server, const sigset_t& stop_signals) {
  int sig = 0;
  sigwait(&stop_signals, &sig);
  const char* sig_name = sig == SIGTERM ? "SIGTERM" : "SIGINT";
  LogInfo("draining", absl::StrCat(sig_name, ": draining"), {{"signal", sig_name}});
  server.Shutdown(std::chrono::seconds(5));
  LogInfo("stopped", "stopped");
}

}  // namespace
}  // namespace viab::server

int main(int argc, char** argv) {
  using namespace viab::server;  // NOLINT: a main() of this namespace's tool
  viab::ModelRegistry models;
  if (absl::Status s = RegisterModels(models); !s.ok()) {
    std::fprintf(stderr, "viabd: %s\n", std::string(s.message()).c_str());
    return 1;
  }
  CLI::App app{"viabd: the viability kernel service (gRPC)"};
  Flags f;
  f.server.models = &models;
  DeclareServingFlags(app, f);
  DeclareLauncherFlags(app, f);
  JoinedArgs joined = JoinMpirunArgs(argc, argv);
  try {
    app.parse(static_cast<int>(joined.args.size()), joined.args.data());
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // The log format first: every line from here on, start errors included, is in it.
  SetLogFormat(*ParseLogFormat(f.log_format));
  if (std::optional<int> refused = ResolveFlags(f)) return *refused;

  const sigset_t stop_signals = BlockStopSignals();
  absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(f.server);
  if (!server.ok()) {
    LogError("start_failed", server.status().message(),
             {{"code", absl::StatusCodeToString(server.status().code())}});
    return server.status().code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
  }
  AnnounceServing(f, **server);
  ServeUntilStopSignal(**server, stop_signals);
  return 0;
}
