// viabd over loopback: Feedback RPC latency (p50, p99) and throughput with 1 and 16
// concurrent clients against a 7-D kernel, the same over FeedbackStream, and Value batch
// throughput (states per second). The server runs in this process (viab_server) on a free
// port, so client and server share the machine's cores as they would on one box; the kernel
// is linear_chain with 7 states (7^7 nodes, 27 x 8 vertex candidates like the aircraft),
// solved here for a few sweeps (its values only need to be a kernel file, not converged).
// Not Google Benchmark: the figures wanted are percentiles of single calls under a given
// concurrency, which a plain timed loop reports directly.
//
//   server_bench [--seconds S] [--compare-http]     results: docs/performance.md, "Kernel service"
//
// --compare-http: only the unary Feedback and Value (batch 1) rows, first with the HTTP/JSON
// listener off, then on (--http-listen 127.0.0.1:0, idle), twice, in the same run: what the
// listener costs a gRPC query.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "client/viab_client.h"
#include "server/server.h"
#include "solver/kernel_io.h"
#include "solver/models/examples.h"
#include "solver/problem.h"
#include "solver/solver.h"

namespace viab {
namespace {

using Clock = std::chrono::steady_clock;

constexpr char kSpec[] = R"json({
  "name": "linear chain 7-D (bench)", "model": "linear_chain", "parameters": {"states": 7},
  "axes": [
    {"name": "x0", "lower": -1, "upper": 1, "nodes": 7}, {"name": "x1", "lower": -1, "upper": 1, "nodes": 7},
    {"name": "x2", "lower": -1, "upper": 1, "nodes": 7}, {"name": "x3", "lower": -1, "upper": 1, "nodes": 7},
    {"name": "x4", "lower": -1, "upper": 1, "nodes": 7}, {"name": "x5", "lower": -1, "upper": 1, "nodes": 7},
    {"name": "x6", "lower": -1, "upper": 1, "nodes": 7}],
  "controls": [{"name": "u0", "lower": -1, "upper": 1, "count": 3},
               {"name": "u1", "lower": -1, "upper": 1, "count": 3},
               {"name": "u2", "lower": -1, "upper": 1, "count": 3}],
  "disturbances": [{"name": "v0", "lower": -0.2, "upper": 0.2, "count": 2},
                   {"name": "v1", "lower": -0.2, "upper": 0.2, "count": 2},
                   {"name": "v2", "lower": -0.2, "upper": 0.2, "count": 2}],
  "solver": {"max_iterations": 10}
})json";

struct Result {
  std::vector<double> latencies_us;
  double seconds = 0;
  uint64_t items = 0;
  int errors = 0;
};

double Percentile(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))];
}

std::vector<double> RandomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> d(-0.9, 0.9);
  std::vector<double> x(7);
  for (double& xi : x) xi = d(rng);
  return x;
}

// `clients` threads, each with its own channel, calling `call` back to back for `seconds`.
template <typename Call>
Result Run(const std::string& target, int clients, double seconds, Call call) {
  std::vector<Result> per(clients);
  std::vector<std::thread> threads;
  std::atomic<bool> go{false};
  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::duration<double>(seconds);
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      client::ClientOptions o;
      o.target = target;
      auto cl = client::ViabClient::Connect(o);
      std::mt19937 rng(c + 1);
      (void)call(**cl, rng, nullptr);  // connect and warm up outside the timing
      while (!go.load()) std::this_thread::yield();
      while (Clock::now() < end) {
        const auto s = Clock::now();
        uint64_t items = 0;
        if (!call(**cl, rng, &items)) ++per[c].errors;
        per[c].latencies_us.push_back(
            std::chrono::duration<double, std::micro>(Clock::now() - s).count());
        per[c].items += items;
      }
    });
  }
  go.store(true);
  for (auto& t : threads) t.join();
  Result all;
  all.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  for (auto& r : per) {
    all.latencies_us.insert(all.latencies_us.end(), r.latencies_us.begin(), r.latencies_us.end());
    all.items += r.items;
    all.errors += r.errors;
  }
  return all;
}

void Report(const char* what, int clients, Result r, const char* unit) {
  const double calls = static_cast<double>(r.latencies_us.size());
  std::printf(
      "%-34s %2d clients  p50 %7.1f us  p99 %7.1f us  %9.0f calls/s  %11.0f %s/s  %d errors\n",
      what, clients, Percentile(r.latencies_us, 0.50), Percentile(r.latencies_us, 0.99),
      calls / r.seconds, r.items / r.seconds, unit, r.errors);
}

}  // namespace
}  // namespace viab

int main(int argc, char** argv) {
  using namespace viab;  // NOLINT: main of a benchmark
  double seconds = 3;
  bool compare_http = false;
  for (int i = 1; i < argc; ++i) {
    if (i + 1 < argc && std::strcmp(argv[i], "--seconds") == 0) seconds = std::atof(argv[i + 1]);
    if (std::strcmp(argv[i], "--compare-http") == 0) compare_http = true;
  }
  ModelRegistry models;
  if (!RegisterExampleModels(models).ok()) return 1;
  const std::string store =
      (std::filesystem::temp_directory_path() / ("viab-bench-" + std::to_string(getpid())))
          .string();
  std::filesystem::create_directories(store);
  {
    auto spec = ParseSpecJson(kSpec);
    auto problem = spec.ok() ? BuildProblem(*spec, models) : absl::StatusOr<Problem>(spec.status());
    if (!problem.ok()) {
      std::fprintf(stderr, "server_bench: %s\n", std::string(problem.status().message()).c_str());
      return 1;
    }
    auto kernel = Solve(*problem);
    if (!kernel.ok() || !WriteKernel(*kernel, store + "/chain7.h5").ok()) {
      std::fprintf(stderr, "server_bench: solving the 7-D kernel failed\n");
      return 1;
    }
    std::printf("kernel: linear_chain 7-D, %lld nodes, %lld x %lld candidates\n",
                static_cast<long long>(problem->grid.size()),
                static_cast<long long>(problem->controls.size()),
                static_cast<long long>(problem->disturbances.size()));
  }
  server::ServerOptions options;
  options.listen = "127.0.0.1:0";
  options.store = store;
  options.max_batch = 4096;
  options.models = &models;
  auto feedback = [](client::ViabClient& c, std::mt19937& rng, uint64_t* items) {
    auto r = c.Feedback("chain7", {{RandomState(rng), 0.05, {}, {}}});
    if (items) *items = 1;
    return r.ok();
  };
  if (compare_http) {
    auto value = [](client::ViabClient& c, std::mt19937& rng, uint64_t* items) {
      auto r = c.Value("chain7", {RandomState(rng)});
      if (items) *items = 1;
      return r.ok();
    };
    // Off, on, off, on: on a busy machine the spread between the two "off" rounds is the noise
    // any difference has to exceed.
    for (const char* http : {"", "127.0.0.1:0", "", "127.0.0.1:0"}) {
      options.http_listen = http;
      auto srv = server::Server::Start(options);
      if (!srv.ok()) {
        std::fprintf(stderr, "server_bench: %s\n", std::string(srv.status().message()).c_str());
        return 1;
      }
      const std::string target = "127.0.0.1:" + std::to_string((*srv)->port());
      std::printf(
          "server: in-process viabd on %s, HTTP listener %s, %u hardware threads, %.0f s "
          "per row\n",
          target.c_str(), *http ? "on" : "off", std::thread::hardware_concurrency(), seconds);
      for (int clients : {1, 16}) {
        Report("Feedback (unary, 1 query)", clients, Run(target, clients, seconds, feedback),
               "queries");
        Report("Value (batch of 1)", clients, Run(target, clients, seconds, value), "states");
      }
      (*srv)->Shutdown(std::chrono::milliseconds(100));
    }
    std::filesystem::remove_all(store);
    return 0;
  }
  auto srv = server::Server::Start(options);
  if (!srv.ok()) {
    std::fprintf(stderr, "server_bench: %s\n", std::string(srv.status().message()).c_str());
    return 1;
  }
  const std::string target = "127.0.0.1:" + std::to_string((*srv)->port());
  std::printf("server: in-process viabd on %s, %u hardware threads, %.0f s per row\n",
              target.c_str(), std::thread::hardware_concurrency(), seconds);

  for (int clients : {1, 16}) {
    Report("Feedback (unary, 1 query)", clients, Run(target, clients, seconds, feedback),
           "queries");
  }
  for (int clients : {1, 16}) {
    // One stream per client, opened on first use and kept (a simulator's 50 Hz loop).
    struct Streams {
      std::mutex mu;
      std::map<client::ViabClient*, std::unique_ptr<client::FeedbackStream>> by_client;
    } streams;
    auto stream_call = [&](client::ViabClient& c, std::mt19937& rng, uint64_t* items) {
      client::FeedbackStream* s;
      {
        std::lock_guard<std::mutex> lock(streams.mu);
        auto& slot = streams.by_client[&c];
        if (!slot) slot = *c.OpenFeedbackStream("chain7");
        s = slot.get();
      }
      auto r = s->Query({{RandomState(rng), 0.05, {}, {}}});
      if (items) *items = 1;
      return r.ok();
    };
    Report("FeedbackStream (1 query / message)", clients,
           Run(target, clients, seconds, stream_call), "queries");
    for (auto& [c, s] : streams.by_client) (void)s->Close();
  }
  for (int batch : {1, 64, 4096}) {
    auto value = [batch](client::ViabClient& c, std::mt19937& rng, uint64_t* items) {
      std::vector<std::vector<double>> states(batch);
      for (auto& x : states) x = RandomState(rng);
      auto r = c.Value("chain7", states);
      if (items) *items = batch;
      return r.ok();
    };
    char label[64];
    std::snprintf(label, sizeof label, "Value (batch of %d)", batch);
    for (int clients : {1, 16})
      Report(label, clients, Run(target, clients, seconds, value), "states");
  }
  (*srv)->Shutdown(std::chrono::milliseconds(100));
  std::filesystem::remove_all(store);
  return 0;
}
