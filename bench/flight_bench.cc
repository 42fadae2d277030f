// 100 simulated seconds of the whole closed loop at delta_s = 1e-4 s (1e6 plant steps; sensors,
// EKF, NDI at 100 Hz, eq. (12) every 0.02 s against an in-process kernel), on one core. The
// target (issue 4): at least 20x faster than real time, i.e. under 5 s per flight.
//
//   build/bench/flight_bench --benchmark_repetitions=5
#include <memory>

#include "benchmark/benchmark.h"
#include "sim/flight/flight.h"
#include "sim/reduced/reduced_model.h"
#include "solver/problem.h"
#include "solver/solver.h"

namespace viab::sim {
namespace {

// A small reduced-aircraft kernel (the flight's cost hardly depends on the grid: one
// interpolation per query corner).
constexpr char kSpec[] = R"({
  "name": "flight bench", "model": "reduced_aircraft",
  "axes": [
    {"name": "h", "unit": "m", "lower": 9955, "upper": 10045, "nodes": 5},
    {"name": "V_K", "unit": "m/s", "lower": 170, "upper": 230, "nodes": 5},
    {"name": "gamma_K", "unit": "deg", "lower": -2, "upper": 2, "nodes": 5},
    {"name": "chi_K", "unit": "deg", "lower": -1.5, "upper": 1.5, "nodes": 5},
    {"name": "alpha_K", "unit": "deg", "lower": -1.5, "upper": 8.5, "nodes": 9},
    {"name": "mu_K", "unit": "deg", "lower": -5, "upper": 5, "nodes": 5},
    {"name": "delta_T", "unit": "%", "lower": 70, "upper": 110, "nodes": 5}],
  "controls": [
    {"name": "alpha_K_c", "unit": "deg", "lower": -3, "upper": 11.5, "count": 3},
    {"name": "beta_K_c", "unit": "deg", "values": [0]},
    {"name": "mu_K_c", "unit": "deg", "lower": -10, "upper": 10, "count": 3},
    {"name": "delta_T_c", "unit": "%", "lower": 80, "upper": 100, "count": 3}],
  "disturbances": [
    {"name": "u_W", "unit": "m/s", "lower": -3, "upper": 3, "count": 2},
    {"name": "v_W", "unit": "m/s", "lower": -3, "upper": 3, "count": 2},
    {"name": "w_W", "unit": "m/s", "lower": -3, "upper": 3, "count": 2}],
  "solver": {"horizon_s": 1.0, "threads": 1}
})";

LocalKernelOracle& Kernel() {
  static LocalKernelOracle* oracle = [] {
    RegisterAircraftModels();
    absl::StatusOr<Problem> problem = BuildProblem(*ParseSpecJson(kSpec));
    absl::StatusOr<viab::Kernel> kernel = Solve(*problem);
    return LocalKernelOracle::FromKernel(*std::move(kernel))->release();
  }();
  return *oracle;
}

void BM_Flight100s(benchmark::State& state, const char* wind) {
  FlightConfig config;
  config.wind = *ParseWindCase(wind);
  config.duration = 100.0;
  config.initial_h = 9980;
  config.initial_v_k = 186;
  LocalKernelOracle& kernel = Kernel();
  for (auto _ : state) {
    absl::StatusOr<FlightResult> r = Fly(config, kernel);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(r->summary.max_value);
  }
  state.counters["x_real_time"] =
      benchmark::Counter(100.0 * state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_Flight100s, none, "none")->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Flight100s, optimal, "optimal")->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Flight100s, dryden3, "dryden:3")->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace
}  // namespace viab::sim

BENCHMARK_MAIN();
