// Solver throughput: node-updates per second of the reference and the fast scheme on 6-D
// and 7-D grids (the same grids for both), the fast scheme on a large 7-D grid, and the
// latency of one feedback query on a 7-D kernel with 27 control x 8 disturbance
// candidates. Run: build/bench/solver_bench (results in docs/performance.md).
#include <benchmark/benchmark.h>

#include <random>

#include "absl/strings/str_cat.h"
#include "solver/feedback.h"
#include "solver/kernel.h"
#include "solver/models/examples.h"
#include "solver/scheme.h"
#include "solver/solver.h"

namespace viab {
namespace {

// linear_chain with `dims` states of `nodes` nodes each, 27 control x 8 disturbance
// vertex candidates.
Problem ChainProblem(int dims, int nodes, const char* scheme) {
  static const ModelRegistry* models = [] {
    auto* m = new ModelRegistry;
    if (!RegisterExampleModels(*m).ok()) std::abort();
    return m;
  }();
  std::string axes;
  for (int i = 0; i < dims; ++i) {
    absl::StrAppend(&axes, i ? "," : "", "{\"lower\": -1, \"upper\": 1, \"nodes\": ", nodes, "}");
  }
  const std::string json = absl::StrCat(
      R"({"model": "linear_chain", "parameters": {"states": )", dims, R"(}, "axes": [)", axes,
      R"(], "controls": [{"lower": -1, "upper": 1, "count": 3}, {"lower": -0.3, "upper": 0.3, "count": 3},
          {"lower": -0.3, "upper": 0.3, "count": 3}],
         "disturbances": [{"lower": -0.3, "upper": 0.3, "count": 2}, {"lower": -0.1, "upper": 0.1, "count": 2},
          {"lower": -0.1, "upper": 0.1, "count": 2}],
         "solver": {"scheme": ")",
      scheme, R"("}})");
  auto spec = ParseSpecJson(json);
  auto problem = BuildProblem(*spec, *models);
  if (!problem.ok()) std::abort();
  return *std::move(problem);
}

void BM_Sweep(benchmark::State& state, int dims, int nodes, const char* scheme) {
  Problem p = ChainProblem(dims, nodes, scheme);
  auto made = MakeScheme(p);
  if (!made.ok()) {
    state.SkipWithError(std::string(made.status().message()).c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize((*made)->Sweep());
  state.counters["nodes"] = static_cast<double>(p.grid.size());
  state.counters["node_updates_per_s"] = benchmark::Counter(
      static_cast<double>(p.grid.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = (*made)->threads();
}

BENCHMARK_CAPTURE(BM_Sweep, reference_6d_8, 6, 8, "REFERENCE")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Sweep, fast_6d_8, 6, 8, "FAST")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Sweep, reference_7d_6, 7, 6, "REFERENCE")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Sweep, fast_7d_6, 7, 6, "FAST")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Sweep, fast_6d_16, 6, 16, "FAST")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Sweep, fast_7d_10, 7, 10, "FAST")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Feedback7d(benchmark::State& state) {
  Problem p = ChainProblem(7, 8, "FAST");
  p.settings.max_iterations = 30;
  absl::StatusOr<Kernel> k = Solve(p);
  if (!k.ok()) {
    state.SkipWithError("solve failed");
    return;
  }
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> unit(-0.8, 0.8);
  std::vector<std::vector<double>> states(256, std::vector<double>(7));
  for (auto& x : states) {
    for (double& c : x) c = unit(rng);
  }
  size_t i = 0;
  for (auto _ : state) {
    auto r = ComputeFeedback(*k, *p.model, states[i++ % states.size()], 0.2);
    benchmark::DoNotOptimize(r);
  }
  state.counters["candidates"] = static_cast<double>(p.controls.size() * p.disturbances.size());
}
BENCHMARK(BM_Feedback7d)->Unit(benchmark::kMicrosecond);

void BM_Value7d(benchmark::State& state) {
  Problem p = ChainProblem(7, 8, "FAST");
  p.settings.max_iterations = 5;
  absl::StatusOr<Kernel> k = Solve(p);
  std::vector<double> x(7, 0.123);
  for (auto _ : state) benchmark::DoNotOptimize(k->Value(x));
}
BENCHMARK(BM_Value7d)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace viab

BENCHMARK_MAIN();
