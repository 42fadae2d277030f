// What one closed-loop decision of `viabsolve verify` costs (issue 25, section 3: 2,000 +
// 2,000 starts x 100 s on the demo kernel in <= 2 min on 2 cores), on one core:
//  - BM_Decision: plain eq. (12)/(13) at 256 seeded states of the kernel's box, read three
//    ways: `before` (every entry interpolated, the model called pair by pair: the code before
//    the bound), `model_table` (the model's table in one call, Dynamics::EvaluateTable, every
//    entry interpolated) and `bound` (the table and branch and bound: what verify runs);
//  - BM_ModelTable: the 64-pair model table alone, pair by pair and in one call;
//  - BM_Flight: one 20 s flight under plain eq. (12) against the first held vertex from the
//    viable node nearest the box's centre (decisions and RK4 steps as verify flies them), with its
//    counters.
//
//   VIAB_BENCH_KERNEL=/tmp/demo.h5 build/bench/verify_bench --benchmark_repetitions=5
//     --benchmark_report_aggregates_only=true
//
// Without VIAB_BENCH_KERNEL the bench solves examples/reduced_aircraft_small.json itself.
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "base/file.h"
#include "benchmark/benchmark.h"
#include "sim/reduced/reduced_model.h"
#include "solver/feedback.h"
#include "solver/kernel_io.h"
#include "solver/problem.h"
#include "solver/rollout.h"
#include "solver/solver.h"

namespace viab {
namespace {

// The same model with Dynamics' default EvaluateTable (Evaluate pair by pair).
class PairByPair : public Dynamics {
 public:
  explicit PairByPair(const Dynamics& m) : m_(m) {}
  const std::vector<Variable>& states() const override { return m_.states(); }
  const std::vector<Variable>& controls() const override { return m_.controls(); }
  const std::vector<Variable>& disturbances() const override { return m_.disturbances(); }
  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    m_.Evaluate(x, u, v, dx);
  }
  Structure structure() const override { return m_.structure(); }
  int held_state(int control) const override { return m_.held_state(control); }

 private:
  const Dynamics& m_;
};

struct Setup {
  Kernel kernel;
  std::unique_ptr<Dynamics> model;
  std::unique_ptr<PairByPair> pair_by_pair;
  std::vector<std::vector<double>> states;
  std::vector<double> viable_start;
};

const Setup& Bench() {
  static Setup* s = [] {
    auto* out = new Setup;
    static ModelRegistry models;
    if (!RegisterAircraftModels(models).ok()) std::abort();
    if (const char* path = std::getenv("VIAB_BENCH_KERNEL")) {
      absl::StatusOr<Kernel> k = ReadKernel(path);
      if (!k.ok()) std::abort();
      out->kernel = *std::move(k);
    } else {
      absl::StatusOr<std::string> spec =
          base::ReadFile(std::string(VIAB_EXAMPLES_DIR) + "/reduced_aircraft_small.json");
      if (!spec.ok()) std::abort();
      absl::StatusOr<Problem> problem = BuildProblem(*ParseSpecJson(*spec), models);
      if (!problem.ok()) std::abort();
      absl::StatusOr<Kernel> k = Solve(*problem);
      if (!k.ok()) std::abort();
      out->kernel = *std::move(k);
    }
    absl::StatusOr<std::unique_ptr<Dynamics>> m =
        models.Create(out->kernel.model, out->kernel.parameters);
    if (!m.ok()) std::abort();
    out->model = *std::move(m);
    out->pair_by_pair = std::make_unique<PairByPair>(*out->model);
    const Grid& g = out->kernel.grid;
    std::mt19937_64 rng(1);
    for (int i = 0; i < 256; ++i) {
      std::vector<double> x(g.dims());
      for (int j = 0; j < g.dims(); ++j) {
        x[j] = std::uniform_real_distribution<double>(g.axis(j).lower, g.axis(j).upper)(rng);
      }
      out->states.push_back(x);
    }
    // The viable node nearest the box's centre (in cells): a start that stays a while.
    out->viable_start.resize(g.dims());
    int64_t start = -1;
    double nearest = 1e300;
    std::vector<double> x(g.dims());
    for (int64_t node = 0; node < g.size(); ++node) {
      if (out->kernel.values[node] > 0) continue;
      g.Coordinates(node, absl::MakeSpan(x));
      double d = 0;
      for (int j = 0; j < g.dims(); ++j) {
        const GridAxis& a = g.axis(j);
        d += std::abs(x[j] - 0.5 * (a.lower + a.upper)) / g.spacing(j);
      }
      if (d < nearest) nearest = d, start = node;
    }
    if (start < 0) std::abort();  // no viable node: no flight to time
    g.Coordinates(start, absl::MakeSpan(out->viable_start));
    return out;
  }();
  return *s;
}

double Tau(const Kernel& k) {
  return k.stats.algorithm != AlgorithmKind::kUpwind && k.stats.delta_max > 0 ? k.stats.delta_max
                                                                              : 0.2;
}

void BM_Decision(benchmark::State& state, bool model_table, FeedbackTable table) {
  const Setup& s = Bench();
  const Dynamics& model = model_table ? *s.model : *s.pair_by_pair;
  const double tau = Tau(s.kernel);
  size_t i = 0;
  for (auto _ : state) {
    absl::StatusOr<FeedbackResult> r =
        ComputeFeedback(s.kernel, model, s.states[i++ % s.states.size()], tau, nullptr, nullptr,
                        nullptr, nullptr, table);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(r->u.data());
  }
}
BENCHMARK_CAPTURE(BM_Decision, before, false, FeedbackTable::kFullTable);
BENCHMARK_CAPTURE(BM_Decision, model_table, true, FeedbackTable::kFullTable);
BENCHMARK_CAPTURE(BM_Decision, bound, true, FeedbackTable::kBranchAndBound);

void BM_ModelTable(benchmark::State& state, bool one_call) {
  const Setup& s = Bench();
  const Dynamics& model = one_call ? *s.model : *s.pair_by_pair;
  const CandidateSet& P = s.kernel.controls;
  const CandidateSet& Q = s.kernel.disturbances;
  const size_t n = model.states().size(), nu = model.controls().size(),
               nv = model.disturbances().size();
  std::vector<double> u(P.size() * nu), v(Q.size() * nv), out(P.size() * Q.size() * n);
  for (int64_t a = 0; a < P.size(); ++a) P.Combination(a, absl::MakeSpan(u).subspan(a * nu, nu));
  for (int64_t b = 0; b < Q.size(); ++b) Q.Combination(b, absl::MakeSpan(v).subspan(b * nv, nv));
  size_t i = 0;
  for (auto _ : state) {
    model.EvaluateTable(s.states[i++ % s.states.size()], u, v, absl::MakeSpan(out));
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK_CAPTURE(BM_ModelTable, pair_by_pair, false);
BENCHMARK_CAPTURE(BM_ModelTable, one_call, true);

void BM_Flight(benchmark::State& state) {
  const Setup& s = Bench();
  RolloutOptions o;
  o.horizon = 20;
  o.tau = Tau(s.kernel);
  o.max_step = 0.02;
  o.wind = {WindKind::kHeldVertex, 0};
  o.record = false;
  int64_t decisions = 0, steps = 0;
  double flown = 0;
  for (auto _ : state) {
    absl::StatusOr<Rollout> r = Fly(s.kernel, *s.model, s.viable_start, o);
    if (!r.ok()) {
      state.SkipWithError(std::string(r.status().message()).c_str());
      return;
    }
    decisions += r->decisions;
    steps += r->steps;
    flown += r->final_time;
  }
  state.counters["decisions"] =
      benchmark::Counter(static_cast<double>(decisions), benchmark::Counter::kAvgIterations);
  state.counters["flown_s"] = benchmark::Counter(flown, benchmark::Counter::kAvgIterations);
  // Seconds per decision (printed with an SI prefix: 40u is 40 us).
  state.counters["s_per_decision"] = benchmark::Counter(
      static_cast<double>(decisions), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  benchmark::DoNotOptimize(steps);
}
BENCHMARK(BM_Flight)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace viab

BENCHMARK_MAIN();
