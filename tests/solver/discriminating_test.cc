// The outer and inner kernel algorithms (solver/discriminating_scheme.h) against kernels known
// in closed form, and their fixed point, bounds, spec checks and file record.
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "gtest/gtest.h"
#include "solver/bounds.h"
#include "solver/discriminating_scheme.h"
#include "solver/kernel_io.h"
#include "solver/models/examples.h"
#include "solver/solver.h"
#include "test_specs.h"

namespace viab {
namespace {

using testing::DoubleIntegratorAlgorithmJson;
using testing::MustBuild;

Kernel MustSolve(const Problem& p) {
  absl::StatusOr<Kernel> k = Solve(p);
  EXPECT_TRUE(k.ok()) << k.status();
  return *std::move(k);
}

struct Classified {
  int64_t exact = 0;
  int64_t outside_exact = 0;  // called viable, not in the exact kernel
  int64_t missed = 0;         // in the exact kernel, not called viable
};

// Against a closed-form kernel of a 2-state game (the double integrator's by default).
Classified Classify(
    const Kernel& k, const std::function<bool(double, double)>& in_exact = [](double x, double y) {
      return DoubleIntegratorViable(x, y, 0.5);
    }) {
  Classified c;
  std::vector<double> x(2);
  for (int64_t node = 0; node < k.grid.size(); ++node) {
    k.grid.Coordinates(node, absl::MakeSpan(x));
    const bool exact = in_exact(x[0], x[1]);
    const bool viable = k.values[node] <= 0;
    c.exact += exact;
    c.outside_exact += viable && !exact;
    c.missed += exact && !viable;
  }
  return c;
}

TEST(DiscriminatingTest, InnerInsideExactInsideOuterAtFourResolutions) {
  double last_outer_excess = 1, last_inner_miss = 1;
  for (int nodes : {51, 101, 201, 401}) {
    SCOPED_TRACE(nodes);
    const Kernel outer = MustSolve(MustBuild(DoubleIntegratorAlgorithmJson(nodes, "OUTER")));
    const Kernel inner = MustSolve(MustBuild(DoubleIntegratorAlgorithmJson(nodes, "INNER")));
    EXPECT_EQ(outer.stats.stop_reason, StopReason::kFixedPoint);
    EXPECT_EQ(inner.stats.stop_reason, StopReason::kFixedPoint);
    EXPECT_EQ(outer.stats.soundness, Soundness::kOuter);
    EXPECT_EQ(inner.stats.soundness, Soundness::kInner);
    EXPECT_EQ(outer.stats.bounds, "declared");
    const Classified o = Classify(outer), i = Classify(inner);
    EXPECT_EQ(o.missed, 0) << "exact kernel nodes the outer kernel misses";
    EXPECT_EQ(i.outside_exact, 0) << "inner kernel nodes outside the exact kernel";
    const double n = static_cast<double>(outer.grid.size());
    const double outer_excess = o.outside_exact / n, inner_miss = i.missed / n;
    // Both misclassified fractions fall under refinement (docs/validation.md's table).
    EXPECT_LT(outer_excess, last_outer_excess);
    EXPECT_LT(inner_miss, last_inner_miss);
    last_outer_excess = outer_excess;
    last_inner_miss = inner_miss;
  }
  // At the finest grid both bounds are close enough to mean something.
  EXPECT_LT(last_outer_excess, 0.10);
  EXPECT_LT(last_inner_miss, 0.25);
}

TEST(DiscriminatingTest, VertexControlsStayOuter) {
  // With only u = +-1 the quantisation term covers the whole control range: looser, still
  // outer.
  const Kernel outer = MustSolve(MustBuild(DoubleIntegratorAlgorithmJson(101, "OUTER", 2)));
  EXPECT_EQ(Classify(outer).missed, 0);
}

TEST(DiscriminatingTest, TheFixedPointIsExact) {
  for (const char* algorithm : {"OUTER", "INNER"}) {
    SCOPED_TRACE(algorithm);
    const Problem p = MustBuild(DoubleIntegratorAlgorithmJson(101, algorithm));
    const Kernel k = MustSolve(p);
    ASSERT_EQ(k.stats.stop_reason, StopReason::kFixedPoint);
    // One more sweep from the result changes no node, and the values are levels of g (or
    // the exit value): the finite set the iteration lives in.
    absl::StatusOr<std::unique_ptr<Scheme>> again = MakeScheme(p, &k.values);
    ASSERT_TRUE(again.ok()) << again.status();
    const SweepStats s = (*again)->Sweep();
    EXPECT_EQ(s.changed_nodes, 0);
    EXPECT_EQ((*again)->Values(), k.values);
    EXPECT_GT(s.kernel_nodes, 0);
  }
}

TEST(DiscriminatingTest, NestedLevelSetsAreKernelsOfScaledBoxes) {
  // {V <= lambda} of the outer solve on the box equals the outer kernel of G_lambda, which
  // grows with lambda: check the sets are nested and the largest holds the smallest.
  const Kernel k = MustSolve(MustBuild(DoubleIntegratorAlgorithmJson(101, "OUTER")));
  int64_t previous = 0;
  for (double lambda : {-0.6, -0.4, -0.2, 0.0}) {
    int64_t count = 0;
    for (float v : k.values) count += v <= lambda;
    EXPECT_GE(count, previous);
    previous = count;
  }
  EXPECT_GT(previous, 0);
}

TEST(DiscriminatingTest, LinearChainInnerInsideOuter) {
  // The inner kernel is sensitive to delta (its windows are whole cells): the preset, tuned
  // for the outer margins, leaves it empty on this grid; 0.2 s holds 37 % of the nodes.
  auto spec = [](const char* algorithm) {
    return absl::StrFormat(R"({
    "model": "linear_chain", "parameters": {"states": 3, "damping": 0.5},
    "axes": [{"lower": -1, "upper": 1, "nodes": 41}, {"lower": -1, "upper": 1, "nodes": 41},
             {"lower": -1, "upper": 1, "nodes": 41}],
    "controls": [{"lower": -1, "upper": 1, "count": 11}, {"lower": -0.2, "upper": 0.2, "count": 3},
                 {"lower": -0.2, "upper": 0.2, "count": 3}],
    "disturbances": [{"lower": -0.2, "upper": 0.2, "count": 2}, {"values": [0]}, {"values": [0]}],
    "solver": {"algorithm": "%s", "time_step": "FIXED", "fixed_delta_s": 0.2}
  })",
                           algorithm);
  };
  const Kernel outer = MustSolve(MustBuild(spec("OUTER")));
  const Kernel inner = MustSolve(MustBuild(spec("INNER")));
  int64_t in = 0, out = 0, in_not_out = 0;
  for (size_t k = 0; k < outer.values.size(); ++k) {
    in += inner.values[k] <= 0;
    out += outer.values[k] <= 0;
    in_not_out += inner.values[k] <= 0 && outer.values[k] > 0;
  }
  EXPECT_EQ(in_not_out, 0);
  EXPECT_GT(in, 0);
  EXPECT_LT(in, out);
}

TEST(DiscriminatingTest, DeclaredBoundsHold) {
  for (const std::string& json :
       {DoubleIntegratorAlgorithmJson(11, "OUTER"),
        std::string(R"({"model": "linear_chain", "parameters": {"states": 4},
          "axes": [{"lower": -1, "upper": 1, "nodes": 3}, {"lower": -2, "upper": 1, "nodes": 3},
                   {"lower": -1, "upper": 3, "nodes": 3}, {"lower": -1, "upper": 1, "nodes": 3}],
          "controls": [{"lower": -1, "upper": 1, "count": 2}, {"lower": -1, "upper": 0.5, "count": 2},
                       {"lower": -1, "upper": 1, "count": 2}],
          "disturbances": [{"lower": -0.3, "upper": 0.3, "count": 2}, {"values": [0]}, {"values": [0.1]}]
        })")}) {
    const Problem p = MustBuild(json);
    const BoundsBox box = BoxOf(p.grid, p.controls, p.disturbances);
    EXPECT_TRUE(CheckDeclaredBounds(*p.model, box).ok()) << CheckDeclaredBounds(*p.model, box);
  }
}

// A model that under-declares its speed: the check must catch it.
class Underdeclared : public Dynamics {
 public:
  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return inputs_; }
  const std::vector<Variable>& disturbances() const override { return inputs_; }
  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    dx[0] = 2 * x[0] + u[0] + v[0];
  }
  bool DeclaredBounds(const BoundsBox&, DynamicsBounds* out) const override {
    *out = {{1.0}, {{2.0}}, {{1.0}}, {{1.0}}, {}};  // |f| reaches 2 + 1 + 1 on [-1, 1]
    return true;
  }

 private:
  std::vector<Variable> states_ = {{"x", "1"}};
  std::vector<Variable> inputs_ = {{"w", "1"}};
};

TEST(DiscriminatingTest, UnderdeclaredBoundsAreCaught) {
  const BoundsBox box{{-1}, {1}, {-1}, {1}, {-1}, {1}};
  const absl::Status s = CheckDeclaredBounds(Underdeclared(), box);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("|f_x|"), std::string::npos) << s;
  // Sampled estimates come close to the true supremum (4) from below.
  const DynamicsBounds seen = SampleBounds(Underdeclared(), box);
  EXPECT_GT(seen.speed[0], 3.5);
  EXPECT_LE(seen.speed[0], 4.0 + 1e-9);
  EXPECT_NEAR(seen.state[0][0], 2.0, 1e-6);
}

// A wind that enters f quadratically: x' = u + v^2 on [-1, 1]^2, v's candidates -1, 0, 1.
class QuadraticWind : public Dynamics {
 public:
  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return inputs_; }
  const std::vector<Variable>& disturbances() const override { return inputs_; }
  void Evaluate(absl::Span<const double>, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    dx[0] = u[0] + v[0] * v[0];
  }

 private:
  std::vector<Variable> states_ = {{"x", "1"}};
  std::vector<Variable> inputs_ = {{"w", "1"}};
};

// INNER's wind margin between candidates: f lies within gap^2 / 8 times its curvature of its
// interpolation between neighbouring candidates (which lies in their hull), four times less
// here than the slope's gap / 2 (2 x 1/2 against 2 x 1/8), and the sampled curvature is the
// true one (central second differences of a quadratic are exact).
TEST(DiscriminatingTest, TheWindMarginUsesTheCurvature) {
  const BoundsBox box{{-1}, {1}, {-1}, {1}, {-1}, {1}};
  const DynamicsBounds seen = SampleBounds(QuadraticWind(), box);
  ASSERT_EQ(seen.disturbance_curvature.size(), 1u);
  EXPECT_NEAR(seen.disturbance_curvature[0][0], 2.0, 1e-6);
  EXPECT_NEAR(seen.disturbance[0][0], 2.0, 1e-3);
  Problem p;
  p.model = std::make_shared<QuadraticWind>();
  p.grid = Grid({GridAxis{"x", "1", -1, 1, 21, Boundary::kNotViable}});
  p.controls = CandidateSet({{-1, 1}});
  p.disturbances = CandidateSet({{-1, 0, 1}});
  p.settings.algorithm = AlgorithmKind::kInner;
  const double delta = 0.05;
  const KernelGeometry geo = ComputeKernelGeometry(p, delta);
  const double wind = (geo.margin[0] - p.grid.spacing(0) / 2) / delta;  // no L terms: f(u, v)
  EXPECT_NEAR(wind, kBoundsSafetyFactor * 2.0 / 8, 1e-4);
}

TEST(DiscriminatingTest, SpecsThatCannotWorkAreRefused) {
  struct Case {
    std::string solver, field;
  };
  for (const Case& c :
       {Case{R"("algorithm": "OUTER", "horizon_s": 5)", "solver.horizon_s"},
        Case{R"("algorithm": "INNER", "scheme": "REFERENCE")", "solver.scheme"},
        Case{R"("algorithm": "OUTER", "time_step": "LOCAL_CFL")", "solver.time_step"},
        Case{R"("algorithm": "OUTER", "acceleration": "TAIL_EXTRAPOLATION")",
             "solver.acceleration"}}) {
    std::string json = DoubleIntegratorAlgorithmJson(11, "OUTER");
    json.replace(json.find(R"("algorithm": "OUTER")"), 20, c.solver);
    absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(json);
    ASSERT_TRUE(spec.ok()) << spec.status();
    absl::StatusOr<Problem> p = BuildProblem(*spec, testing::ExampleModels());
    ASSERT_FALSE(p.ok()) << c.solver;
    EXPECT_NE(p.status().message().find(c.field), std::string::npos) << p.status();
  }
  // air3d's capture disk is a MODEL constraint.
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(R"({
    "model": "air3d", "constraint": "MODEL",
    "axes": [{"lower": -6, "upper": 20, "nodes": 5, "boundary": "EXTRAPOLATE"},
             {"lower": -10, "upper": 10, "nodes": 5, "boundary": "EXTRAPOLATE"},
             {"lower": 0, "upper": 6.283185307179586, "nodes": 5, "boundary": "PERIODIC"}],
    "controls": [{"lower": -1, "upper": 1, "count": 2}],
    "disturbances": [{"lower": -1, "upper": 1, "count": 2}],
    "solver": {"algorithm": "INNER"}})");
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> p = BuildProblem(*spec, testing::ExampleModels());
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("constraint"), std::string::npos) << p.status();
}

TEST(DiscriminatingTest, TheFileRecordsAlgorithmAndSoundness) {
  const Kernel k = MustSolve(MustBuild(DoubleIntegratorAlgorithmJson(21, "INNER")));
  const std::string path = ::testing::TempDir() + "/inner.h5";
  ASSERT_TRUE(WriteKernel(k, path).ok());
  absl::StatusOr<Kernel> back = ReadKernel(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->stats.algorithm, AlgorithmKind::kInner);
  EXPECT_EQ(back->stats.soundness, Soundness::kInner);
  EXPECT_EQ(back->stats.bounds, "declared");
  EXPECT_EQ(back->stats.stop_reason, StopReason::kFixedPoint);
  EXPECT_EQ(back->stats.time_step, TimeStepKind::kPreset);
}

TEST(DiscriminatingTest, GeometryFollowsItsFormulas) {
  // Double integrator, 101 nodes (h = 0.02), M = (1, 1.5), L_xy = 1, |df_y/du| = 1, control
  // gap 0.1; at delta = 0.1: rho_x = h + delta h / 2 + delta^2 M_y / 2, rho_y = h + delta 0.05.
  Problem p = MustBuild(DoubleIntegratorAlgorithmJson(101, "OUTER"));
  const KernelGeometry g = ComputeKernelGeometry(p, 0.1);
  EXPECT_NEAR(g.margin[0], 0.02 + 0.1 * 0.01 + 0.01 * 1.5 / 2, 1e-12);
  EXPECT_NEAR(g.margin[1], 0.02 + 0.1 * 0.05, 1e-12);
  p.settings.algorithm = AlgorithmKind::kInner;
  const KernelGeometry i = ComputeKernelGeometry(p, 0.1);
  EXPECT_NEAR(i.margin[0], 0.01 + 0.1 * 0.01 + 0.01 * 1.5 / 2, 1e-12);
  EXPECT_NEAR(i.margin[1], 0.01, 1e-12);  // f_y is affine in v: no wind margin
  // The preset delta balances h / delta against delta L M: between the two extremes.
  const KernelGeometry preset = ComputeKernelGeometry(p);
  EXPECT_GT(preset.delta, 0.02);
  EXPECT_LT(preset.delta, 1.0);
}

// Issue 25, D1: OUTER rises towards its least fixed point and stops at the first sweep that
// changes nothing, so a start above it (eq. 9's kernel of the same spec: 77.10 % against
// 94.63 %, 63 exact-kernel nodes lost) stops at a smaller, unsound set. A resume across
// algorithms or deltas is refused by name; one of the same iteration reaches the fresh result.
TEST(DiscriminatingTest, ResumeContinuesOnlyTheSameIteration) {
  const Problem outer = MustBuild(DoubleIntegratorAlgorithmJson(101, "OUTER"));
  const Kernel upwind = MustSolve(MustBuild(DoubleIntegratorAlgorithmJson(101, "UPWIND")));
  absl::StatusOr<Kernel> across = Solve(outer, {}, &upwind);
  ASSERT_FALSE(across.ok());
  EXPECT_NE(across.status().message().find("algorithm upwind"), std::string::npos)
      << across.status();
  const Kernel inner = MustSolve(MustBuild(DoubleIntegratorAlgorithmJson(101, "INNER")));
  EXPECT_FALSE(Solve(outer, {}, &inner).ok());

  Problem other_delta = outer;
  other_delta.settings.time_step = TimeStepKind::kFixed;
  other_delta.settings.fixed_delta = 0.05;
  Problem early = outer;
  early.settings.max_iterations = 3;
  const Kernel part = MustSolve(early);
  absl::StatusOr<Kernel> moved = Solve(other_delta, {}, &part);
  ASSERT_FALSE(moved.ok());
  EXPECT_NE(moved.status().message().find("delta"), std::string::npos) << moved.status();

  const Kernel fresh = MustSolve(outer);
  absl::StatusOr<Kernel> resumed = Solve(outer, {}, &part);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->stats.stop_reason, StopReason::kFixedPoint);
  EXPECT_EQ(resumed->stats.soundness, Soundness::kOuter);
  EXPECT_EQ(resumed->values, fresh.values);
  EXPECT_EQ(Classify(*resumed).missed, 0);
}

// Issue 25, D2: an INNER stopped by max_iterations after 5 sweeps held 71.75 % of the nodes
// against 38.97 % at its fixed point, 12 of them outside the exact kernel, and still said
// "inner". Only the fixed point keeps the claim, in the kernel and in its file.
TEST(DiscriminatingTest, OnlyTheFixedPointKeepsTheClaim) {
  for (const char* algorithm : {"OUTER", "INNER"}) {
    SCOPED_TRACE(algorithm);
    Problem p = MustBuild(DoubleIntegratorAlgorithmJson(101, algorithm));
    p.settings.max_iterations = 5;
    const Kernel k = MustSolve(p);
    ASSERT_EQ(k.stats.stop_reason, StopReason::kMaxIterations);
    EXPECT_EQ(k.stats.soundness, Soundness::kNone);
    EXPECT_NE(k.stats.soundness_note.find("not a fixed point"), std::string::npos);
    const std::string path = ::testing::TempDir() + "/early.h5";
    ASSERT_TRUE(WriteKernel(k, path).ok());
    absl::StatusOr<Kernel> back = ReadKernel(path);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->stats.soundness, Soundness::kNone);
    EXPECT_EQ(back->stats.soundness_note, k.stats.soundness_note);
    // A file written before the rule, claiming INNER at an early stop, reads as none.
    Kernel old = k;
    old.stats.soundness = std::string(algorithm) == "INNER" ? Soundness::kInner : Soundness::kOuter;
    old.stats.soundness_note.clear();
    ASSERT_TRUE(WriteKernel(old, path).ok());
    back = ReadKernel(path);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->stats.soundness, Soundness::kNone);
  }
  // The same stop by wall time, and a checkpoint handed out during the solve.
  Problem p = MustBuild(DoubleIntegratorAlgorithmJson(101, "INNER"));
  p.settings.max_wall_time = 1e-9;
  const Kernel k = MustSolve(p);
  EXPECT_EQ(k.stats.stop_reason, StopReason::kMaxWallTime);
  EXPECT_EQ(k.stats.soundness, Soundness::kNone);
}

// Issue 25, D3: with a fixed candidate set OUTER's quantisation term never shrinks (vertex
// controls: 97.88 / 95.60 / 95.10 / 94.75 % viable at 101 / 401 / 801 / 1601 nodes, toward a
// floor of 94.4 %; the exact kernel is 83.3 %). The interval control has no such floor: it
// stays outer and its excess falls under refinement, below the 21 candidates' at 401 nodes.
TEST(DiscriminatingTest, IntervalControlsStayOuterAndTighten) {
  auto interval = [](int nodes) {
    std::string json = DoubleIntegratorAlgorithmJson(nodes, "OUTER", 2);
    json.replace(json.find(R"("algorithm": "OUTER")"), 20,
                 R"("algorithm": "OUTER", "interval_controls": true)");
    return json;
  };
  const Kernel coarse = MustSolve(MustBuild(interval(101)));
  const Kernel fine = MustSolve(MustBuild(interval(401)));
  const Kernel candidates = MustSolve(MustBuild(DoubleIntegratorAlgorithmJson(401, "OUTER", 21)));
  for (const Kernel* k : {&coarse, &fine}) {
    EXPECT_EQ(k->stats.soundness, Soundness::kOuter);
    EXPECT_EQ(k->stats.stop_reason, StopReason::kFixedPoint);
    EXPECT_NE(k->stats.description.find("interval controls [u]"), std::string::npos)
        << k->stats.description;
    EXPECT_EQ(Classify(*k).missed, 0) << "exact kernel nodes the outer kernel misses";
  }
  const double excess_coarse = Classify(coarse).outside_exact / double(coarse.grid.size());
  const double excess_fine = Classify(fine).outside_exact / double(fine.grid.size());
  const double excess_candidates =
      Classify(candidates).outside_exact / double(candidates.grid.size());
  EXPECT_LT(excess_fine, 0.8 * excess_coarse);
  EXPECT_LT(excess_fine, excess_candidates);

  // Only OUTER takes them, and a resume keeps the choice.
  std::string upwind = DoubleIntegratorAlgorithmJson(21, "UPWIND");
  upwind.replace(upwind.find(R"("algorithm": "UPWIND")"), 21,
                 R"("algorithm": "UPWIND", "interval_controls": true)");
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(upwind);
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> refused = BuildProblem(*spec, testing::ExampleModels());
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("solver.interval_controls"), std::string::npos)
      << refused.status();
  const Problem plain = MustBuild(DoubleIntegratorAlgorithmJson(101, "OUTER", 2));
  absl::StatusOr<Kernel> resumed = Solve(plain, {}, &coarse);
  ASSERT_FALSE(resumed.ok());
  EXPECT_NE(resumed.status().message().find("interval_controls"), std::string::npos)
      << resumed.status();
}

// The exact lags' margins (docs/solver.md, "Exact lags") on the smallest game with a declared
// lag and a closed-form kernel: x' = y + v, y' = k (u - y). Inner inside exact inside outer,
// node by node, with interval controls and without, at two resolutions.
TEST(DiscriminatingTest, ExactLagsKeepInnerInsideExactInsideOuter) {
  auto spec = [](int nodes, const char* algorithm, bool interval) {
    return absl::StrFormat(R"({
    "model": "lag_integrator", "parameters": {"k": 2},
    "axes": [{"name": "x", "lower": -1, "upper": 1, "nodes": %d},
             {"name": "y", "lower": -1, "upper": 1, "nodes": %d}],
    "controls": [{"name": "u", "lower": -1, "upper": 1, "count": 21}],
    "disturbances": [{"name": "v", "lower": -0.5, "upper": 0.5, "count": 2}],
    "solver": {"algorithm": "%s", "interval_controls": %s}
  })",
                           nodes, nodes, algorithm, interval ? "true" : "false");
  };
  const auto exact = [](double x, double y) { return LagIntegratorViable(x, y, 0.5, 2.0); };
  for (int nodes : {101, 201}) {
    SCOPED_TRACE(nodes);
    const Kernel inner = MustSolve(MustBuild(spec(nodes, "INNER", false)));
    EXPECT_NE(inner.stats.description.find("one-step error"), std::string::npos);
    const Classified i = Classify(inner, exact);
    EXPECT_EQ(inner.stats.soundness, Soundness::kInner);
    EXPECT_EQ(i.outside_exact, 0) << "inner kernel nodes outside the exact kernel";
    EXPECT_GT(i.exact - i.missed, 0) << "the inner kernel is empty";
    for (bool interval : {false, true}) {
      SCOPED_TRACE(interval);
      const Kernel outer = MustSolve(MustBuild(spec(nodes, "OUTER", interval)));
      EXPECT_EQ(outer.stats.soundness, Soundness::kOuter);
      EXPECT_EQ(Classify(outer, exact).missed, 0) << "exact kernel nodes the outer kernel misses";
    }
  }
}

// Node-local windows (solver.local_bounds, docs/solver.md "Node-local windows") on the two
// closed-form games: each node's window is at most the global one, so the local kernel holds
// the global one node by node, and it stays inside the exact kernel. Only INNER takes them,
// and a resume keeps the choice.
TEST(DiscriminatingTest, LocalWindowsStayInsideTheExactKernel) {
  auto local = [](std::string json) {
    json.replace(json.find(R"("algorithm": "INNER")"), 20,
                 R"("algorithm": "INNER", "local_bounds": true)");
    return json;
  };
  const std::string lag = R"({
    "model": "lag_integrator", "parameters": {"k": 2},
    "axes": [{"name": "x", "lower": -1, "upper": 1, "nodes": 101},
             {"name": "y", "lower": -1, "upper": 1, "nodes": 101}],
    "controls": [{"name": "u", "lower": -1, "upper": 1, "count": 21}],
    "disturbances": [{"name": "v", "lower": -0.5, "upper": 0.5, "count": 2}],
    "solver": {"algorithm": "INNER"}})";
  struct Game {
    std::string json;
    std::function<bool(double, double)> exact;
  };
  for (const Game& g :
       {Game{DoubleIntegratorAlgorithmJson(101, "INNER"),
             [](double x, double y) { return DoubleIntegratorViable(x, y, 0.5); }},
        Game{lag, [](double x, double y) { return LagIntegratorViable(x, y, 0.5, 2.0); }}}) {
    const Kernel global = MustSolve(MustBuild(g.json));
    const Kernel k = MustSolve(MustBuild(local(g.json)));
    SCOPED_TRACE(k.stats.description);
    EXPECT_EQ(k.stats.soundness, Soundness::kInner);
    EXPECT_EQ(k.stats.stop_reason, StopReason::kFixedPoint);
    EXPECT_NE(k.stats.description.find("node-local windows"), std::string::npos);
    const Classified c = Classify(k, g.exact);
    EXPECT_EQ(c.outside_exact, 0) << "local inner kernel nodes outside the exact kernel";
    int64_t lost = 0;
    for (int64_t node = 0; node < k.grid.size(); ++node) {
      lost += global.values[node] <= 0 && k.values[node] > 0;
    }
    EXPECT_EQ(lost, 0) << "global inner nodes the local kernel drops";
    EXPECT_GE(k.stats.kernel_nodes, global.stats.kernel_nodes);
    EXPECT_GT(k.stats.kernel_nodes, 0);
    // Resumes continue only the same windows.
    absl::StatusOr<Kernel> resumed = Solve(MustBuild(g.json), {}, &k);
    ASSERT_FALSE(resumed.ok());
    EXPECT_NE(resumed.status().message().find("local_bounds"), std::string::npos)
        << resumed.status();
  }
  for (const char* other : {"OUTER", "UPWIND"}) {
    std::string json = DoubleIntegratorAlgorithmJson(21, other);
    const std::string was = absl::StrCat(R"("algorithm": ")", other, R"(")");
    json.replace(json.find(was), was.size(), absl::StrCat(was, R"(, "local_bounds": true)"));
    absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(json);
    ASSERT_TRUE(spec.ok()) << spec.status();
    absl::StatusOr<Problem> refused = BuildProblem(*spec, testing::ExampleModels());
    ASSERT_FALSE(refused.ok()) << other;
    EXPECT_NE(refused.status().message().find("solver.local_bounds"), std::string::npos)
        << refused.status();
  }
}

}  // namespace
}  // namespace viab
