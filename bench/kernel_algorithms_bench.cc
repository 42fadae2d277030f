// One sweep of each kernel algorithm (eq. 9's UPWIND, OUTER, INNER) on the paper's box (Table
// 1-3, vertex candidates) at 16x16x8x6x8x8x6 = 4.7 M nodes, from V_0 = g each time (a fresh
// scheme per iteration, built outside the timing: no node has reached the exit value yet, so
// every node does its whole min-max). Run: build/bench/kernel_algorithms_bench (results in
// docs/performance.md).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "base/file.h"
#include "sim/reduced/reduced_model.h"
#include "solver/problem.h"
#include "solver/scheme.h"

namespace viab {
namespace {

Problem PaperBox(const char* algorithm) {
  static const ModelRegistry* models = [] {
    auto* m = new ModelRegistry;
    if (!RegisterAircraftModels(*m).ok()) std::abort();
    return m;
  }();
  absl::StatusOr<std::string> text =
      base::ReadFile(std::string(VIAB_EXAMPLES_DIR) + "/reduced_aircraft_paper.json");
  if (!text.ok()) std::abort();
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(*text);
  if (!spec.ok()) std::abort();
  const int nodes[] = {16, 16, 8, 6, 8, 8, 6};
  for (int i = 0; i < spec->axes_size(); ++i) spec->mutable_axes(i)->set_nodes(nodes[i]);
  spec->mutable_solver()->set_tolerance(0);
  viab::v1::Algorithm a = viab::v1::UPWIND;
  (void)viab::v1::Algorithm_Parse(algorithm, &a);
  spec->mutable_solver()->set_algorithm(a);
  if (a != viab::v1::UPWIND) spec->mutable_solver()->clear_tolerance();
  absl::StatusOr<Problem> p = BuildProblem(*spec, *models);
  if (!p.ok()) std::abort();
  return *std::move(p);
}

void BM_AircraftSweep(benchmark::State& state, const char* algorithm) {
  const Problem p = PaperBox(algorithm);
  int threads = 0;
  for (auto _ : state) {
    state.PauseTiming();
    absl::StatusOr<std::unique_ptr<Scheme>> scheme = MakeScheme(p);
    if (!scheme.ok()) {
      state.SkipWithError(std::string(scheme.status().message()).c_str());
      return;
    }
    threads = (*scheme)->threads();
    state.ResumeTiming();
    benchmark::DoNotOptimize((*scheme)->Sweep());
  }
  state.counters["nodes"] = static_cast<double>(p.grid.size());
  state.counters["node_updates_per_s"] = benchmark::Counter(
      static_cast<double>(p.grid.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["threads"] = threads;
}

BENCHMARK_CAPTURE(BM_AircraftSweep, upwind, "UPWIND")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);
BENCHMARK_CAPTURE(BM_AircraftSweep, outer, "OUTER")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);
BENCHMARK_CAPTURE(BM_AircraftSweep, inner, "INNER")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);

}  // namespace
}  // namespace viab

BENCHMARK_MAIN();
