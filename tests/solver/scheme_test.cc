// The grid scheme: the double integrator's closed-form kernel, the reference and fast
// implementations agreeing, and the invariants of (9).
#include "solver/scheme.h"

#include <cmath>
#include <iostream>

#include "absl/strings/substitute.h"
#include "gtest/gtest.h"
#include "solver/sets.h"
#include "solver/solver.h"
#include "tests/solver/test_specs.h"

namespace viab {
namespace {

using testing::DoubleIntegratorJson;
using testing::MustBuild;

// Nodes whose sign of V disagrees with the closed-form kernel, as fractions of the grid:
// numerically viable but not viable (unsafe), and the converse (conservative).
struct Misclassification {
  double unsafe = 0, conservative = 0;
};

Misclassification Misclassified(const Kernel& k, double a_minus_b) {
  int64_t unsafe = 0, conservative = 0;
  std::vector<double> x(2);
  for (int64_t n = 0; n < k.grid.size(); ++n) {
    k.grid.Coordinates(n, absl::MakeSpan(x));
    const bool numeric = k.values[n] <= 0;
    const bool exact = DoubleIntegratorViable(x[0], x[1], a_minus_b);
    unsafe += numeric && !exact;
    conservative += !numeric && exact;
  }
  const double total = static_cast<double>(k.grid.size());
  return {unsafe / total, conservative / total};
}

// Two kernels on one grid, node by node.
struct Agreement {
  int64_t sign = 0;     // nodes inside one kernel and not the other
  int64_t inside = 0;   // nodes inside a
  double max_diff = 0;  // max |V_a - V_b|
};
Agreement Compare(const Kernel& a, const Kernel& b) {
  Agreement d;
  for (size_t n = 0; n < a.values.size() && n < b.values.size(); ++n) {
    d.sign += (a.values[n] <= 0) != (b.values[n] <= 0);
    d.inside += a.values[n] <= 0;
    d.max_diff = std::max(d.max_diff, std::abs(double(a.values[n]) - b.values[n]));
  }
  return d;
}

Kernel MustSolve(const Problem& p) {
  absl::StatusOr<Kernel> k = Solve(p);
  EXPECT_TRUE(k.ok()) << k.status();
  return *std::move(k);
}

TEST(DoubleIntegratorTest, MisclassificationShrinksUnderRefinement) {
  std::vector<double> errors;
  for (int nodes : {21, 41, 81, 161}) {
    Kernel k = MustSolve(MustBuild(DoubleIntegratorJson(nodes)));
    EXPECT_EQ(k.stats.stop_reason, StopReason::kConverged) << nodes;
    const Misclassification m = Misclassified(k, 0.5);
    std::printf(
        "double integrator %3d x %3d: misclassified %.4f unsafe + %.4f conservative, "
        "kernel %.3f (exact 0.833), %llu sweeps\n",
        nodes, nodes, m.unsafe, m.conservative, k.stats.kernel_fraction,
        static_cast<unsigned long long>(k.stats.iterations));
    // An inner approximation: no node outside the exact kernel is called viable.
    EXPECT_EQ(m.unsafe, 0.0) << nodes;
    errors.push_back(m.unsafe + m.conservative);
  }
  for (size_t i = 1; i < errors.size(); ++i) EXPECT_LT(errors[i], errors[i - 1]) << i;
  EXPECT_LT(errors.back(), 0.6 * errors.front());
}

TEST(DoubleIntegratorTest, ReferenceAndFastGiveTheSameKernel) {
  for (const char* step : {"LOCAL_CFL", "GLOBAL_CFL", "LOCAL_SOLVE"}) {
    const std::string opt = absl::StrFormat(", \"time_step\": \"%s\"", step);
    Kernel ref = MustSolve(MustBuild(DoubleIntegratorJson(41, 1.0, 0.5, "REFERENCE", opt)));
    Kernel fast = MustSolve(MustBuild(DoubleIntegratorJson(41, 1.0, 0.5, "FAST", opt)));
    ASSERT_EQ(ref.values.size(), fast.values.size());
    int64_t sign = 0;
    double max_diff = 0;
    for (size_t n = 0; n < ref.values.size(); ++n) {
      sign += (ref.values[n] <= 0) != (fast.values[n] <= 0);
      max_diff = std::max(max_diff, std::abs(double(ref.values[n]) - fast.values[n]));
    }
    // Both stop at the tolerance, not at the fixed point: the iterates differ by less
    // than the distance left to go, here a few 1e-3.
    EXPECT_LE(sign, ref.values.size() / 200) << step;
    EXPECT_LT(max_diff, 2e-2) << step;
  }
}

// Converged on a 4-D chain, where the fast scheme's sweep orders (each outer axis inside a
// slab forwards or backwards, cycling), its near-CFL local step (LOCAL_CFL) and its local
// solves (LOCAL_SOLVE) act: each reaches the reference scheme's kernel (eq. 9 literally,
// Jacobi, LOCAL_CFL steps), and the local solves take fewer sweeps than the steps.
TEST(SchemeAgreementTest, ConvergedKernelAgreesOnAFourStateChain) {
  const std::string json = R"({"model": "linear_chain", "parameters": {"states": 4, "damping": 1},
      "axes": [{"lower": -1, "upper": 1, "nodes": 6}, {"lower": -1, "upper": 1, "nodes": 6},
               {"lower": -1, "upper": 1, "nodes": 6}, {"lower": -1, "upper": 1, "nodes": 7}],
      "controls": [{"lower": -1, "upper": 1, "count": 3}, {"values": [-0.3, 0.3]},
                   {"values": [-0.3, 0.3]}],
      "disturbances": [{"lower": -0.3, "upper": 0.3, "count": 2}, {"values": [-0.5, 0.5]},
                       {"values": [0.05]}],
      "solver": {"scheme": "$0", "time_step": "$1", "tolerance": 1e-7, "acceleration": "$2"}})";
  Kernel ref = MustSolve(
      MustBuild(absl::Substitute(json, "REFERENCE", "LOCAL_CFL", "ACCELERATION_UNSPECIFIED")));
  ASSERT_EQ(ref.stats.stop_reason, StopReason::kConverged);
  // Plain LOCAL_CFL, then (the default) with tail extrapolation, LOCAL_CFL and LOCAL_SOLVE.
  uint64_t sweeps[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const char* step = k < 2 ? "LOCAL_CFL" : "LOCAL_SOLVE";
    const char* acceleration = k == 0 ? "NO_ACCELERATION" : "TAIL_EXTRAPOLATION";
    Kernel fast = MustSolve(MustBuild(absl::Substitute(json, "FAST", step, acceleration)));
    EXPECT_EQ(fast.stats.extrapolation_undone, 0u) << step;
    ASSERT_EQ(fast.stats.stop_reason, StopReason::kConverged) << step;
    const auto [sign, inside, max_diff] = Compare(ref, fast);
    EXPECT_GT(inside, 0);
    EXPECT_LT(inside, static_cast<int64_t>(ref.values.size()));
    EXPECT_EQ(sign, 0) << step;
    EXPECT_LT(max_diff, 1e-3) << step;
    sweeps[k] = fast.stats.iterations;
    std::cerr << "reference " << ref.stats.iterations << " sweeps, fast " << step << " "
              << acceleration << " " << fast.stats.iterations << " ("
              << fast.stats.extrapolation_jumps << " jumps), kernel " << inside << " of "
              << ref.values.size() << ", max |dV| " << max_diff << "\n";
  }
  EXPECT_LT(sweeps[1], sweeps[0]);
  EXPECT_LT(sweeps[2], sweeps[0]);
}

// The double integrator of examples/double_integrator.json, converged with and without tail
// extrapolation: the same kernel at every node, V within the distance the tolerance leaves,
// nothing above the value bound, no jump undone. Its tail rises by ~100 ulps of V a window,
// under what a ratio of rises is trusted at (solver/acceleration.cc), so it is not shorter:
// the aircraft's is (ReducedModelTest.TailExtrapolationKeepsTheKernel).
TEST(SchemeAgreementTest, TailExtrapolationKeepsTheKernel) {
  Kernel plain = MustSolve(MustBuild(
      DoubleIntegratorJson(101, 1.0, 0.5, "FAST", ", \"acceleration\": \"NO_ACCELERATION\"")));
  Kernel fast = MustSolve(MustBuild(DoubleIntegratorJson(101)));
  ASSERT_EQ(plain.stats.stop_reason, StopReason::kConverged);
  ASSERT_EQ(fast.stats.stop_reason, StopReason::kConverged);
  EXPECT_EQ(plain.stats.acceleration, AccelerationKind::kNone);
  EXPECT_EQ(fast.stats.acceleration, AccelerationKind::kTailExtrapolation);
  EXPECT_EQ(fast.stats.extrapolation_undone, 0u);
  const auto [sign, inside, max_diff] = Compare(plain, fast);
  std::printf("double integrator 101 x 101: %llu sweeps plain, %llu with %llu jumps, max |dV| %g\n",
              static_cast<unsigned long long>(plain.stats.iterations),
              static_cast<unsigned long long>(fast.stats.iterations),
              static_cast<unsigned long long>(fast.stats.extrapolation_jumps), max_diff);
  EXPECT_GT(inside, 0);
  EXPECT_EQ(sign, 0);
  EXPECT_LT(max_diff, 2e-4);
  for (float v : fast.values) ASSERT_LE(v, 1.0f);
}

// Run to the same finite horizon (a fixed number of Jacobi steps of the same delta), the
// two implementations compute the same iterate to float precision.
TEST(SchemeAgreementTest, SameIterateAtAFiniteHorizon) {
  const std::string opt = ", \"time_step\": \"GLOBAL_CFL\", \"horizon_s\": 2.0";
  for (const std::string& json :
       {DoubleIntegratorJson(31, 1.0, 0.5, "%s", opt),
        std::string(R"({"model": "linear_chain", "parameters": {"states": 3},
          "axes": [{"lower": -1, "upper": 1, "nodes": 9}, {"lower": -1, "upper": 1, "nodes": 11},
                   {"lower": -1, "upper": 1, "nodes": 13}],
          "controls": [{"lower": -1, "upper": 1, "count": 3}, {"values": [-0.2, 0.2]}, {"values": [-0.3, 0.3]}],
          "disturbances": [{"lower": -0.3, "upper": 0.3, "count": 2}, {"values": [-0.1, 0.1]}, {"values": [0.1]}],
          "solver": {"scheme": "%s", "time_step": "GLOBAL_CFL", "horizon_s": 2.0}})")}) {
    auto with = [&](const char* scheme) {
      std::string j = json;
      j.replace(j.find("%s"), 2, scheme);
      return MustSolve(MustBuild(j));
    };
    Kernel ref = with("REFERENCE");
    Kernel fast = with("FAST");
    EXPECT_EQ(ref.stats.iterations, fast.stats.iterations);
    EXPECT_EQ(ref.stats.stop_reason, StopReason::kHorizon);
    double max_diff = 0;
    int64_t sign = 0;
    for (size_t n = 0; n < ref.values.size(); ++n) {
      max_diff = std::max(max_diff, std::abs(double(ref.values[n]) - fast.values[n]));
      sign += (ref.values[n] <= 0) != (fast.values[n] <= 0);
    }
    EXPECT_LT(max_diff, 1e-5);
    EXPECT_EQ(sign, 0);
  }
}

TEST(InvariantsTest, IteratesNeverDecreaseAndStayAboveG) {
  for (const char* scheme : {"REFERENCE", "FAST"}) {
    Problem p = MustBuild(DoubleIntegratorJson(25, 1.0, 0.5, scheme));
    auto made = MakeScheme(p);
    ASSERT_TRUE(made.ok()) << made.status();
    ConstraintFunction g(p.grid, nullptr);
    std::vector<float> prev = (*made)->Values();
    std::vector<double> x(2);
    for (int it = 0; it < 60; ++it) {
      (*made)->Sweep();
      std::vector<float> cur = (*made)->Values();
      for (size_t n = 0; n < cur.size(); ++n) {
        ASSERT_GE(cur[n], prev[n]) << scheme << " node " << n << " sweep " << it;
        p.grid.Coordinates(n, absl::MakeSpan(x));
        ASSERT_GE(cur[n], static_cast<float>(g(x)) - 1e-7f) << scheme;
      }
      prev = cur;
    }
  }
}

TEST(InvariantsTest, SymmetricProblemGivesSymmetricKernel) {
  // (x, y) -> (-x, -y) maps the double integrator with symmetric sets onto itself.
  for (const char* scheme : {"REFERENCE", "FAST"}) {
    Kernel k = MustSolve(MustBuild(DoubleIntegratorJson(33, 1.0, 0.5, scheme)));
    const int n = 33;
    double asym = 0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        asym = std::max(
            asym, std::abs(double(k.values[i * n + j]) - k.values[(n - 1 - i) * n + (n - 1 - j)]));
      }
    }
    EXPECT_LT(asym, 1e-3) << scheme;
  }
}

TEST(InvariantsTest, FixedPointDoesNotDependOnDelta) {
  Kernel local = MustSolve(MustBuild(DoubleIntegratorJson(41)));
  Kernel global = MustSolve(
      MustBuild(DoubleIntegratorJson(41, 1.0, 0.5, "FAST", ", \"time_step\": \"GLOBAL_CFL\"")));
  Kernel fixed = MustSolve(MustBuild(DoubleIntegratorJson(
      41, 1.0, 0.5, "FAST", ", \"time_step\": \"FIXED\", \"fixed_delta_s\": 0.01")));
  EXPECT_GT(local.stats.delta_max, local.stats.delta_min);
  EXPECT_LT(local.stats.iterations, fixed.stats.iterations);
  for (const Kernel* other : {&global, &fixed}) {
    int64_t sign = 0;
    for (size_t n = 0; n < local.values.size(); ++n) {
      sign += (local.values[n] <= 0) != (other->values[n] <= 0);
    }
    EXPECT_LE(sign, local.values.size() / 200);
  }
}

// Refused twice: BuildProblem at its sampled nodes (SubmitSolve refuses it there, issue 26),
// and the scheme over every node (a step that BuildProblem's sample let through).
TEST(SolverTest, FixedDeltaAboveCflIsRefused) {
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(DoubleIntegratorJson(
      41, 1.0, 0.5, "FAST", ", \"time_step\": \"FIXED\", \"fixed_delta_s\": 1.0"));
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> refused = BuildProblem(*spec, testing::ExampleModels());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument) << refused.status();
  EXPECT_NE(refused.status().message().find("solver.fixed_delta_s: 1 s violates the CFL"),
            absl::string_view::npos)
      << refused.status();
  Problem p = MustBuild(DoubleIntegratorJson(
      41, 1.0, 0.5, "FAST", ", \"time_step\": \"FIXED\", \"fixed_delta_s\": 0.001"));
  p.settings.fixed_delta = 1.0;
  absl::StatusOr<Kernel> k = Solve(p);
  ASSERT_FALSE(k.ok());
  EXPECT_NE(k.status().message().find("CFL"), absl::string_view::npos) << k.status();
}

TEST(SolverTest, StopsAtMaxIterationsAndResumesToTheSameKernel) {
  Problem p = MustBuild(DoubleIntegratorJson(41));
  Kernel full = MustSolve(p);
  Problem capped =
      MustBuild(DoubleIntegratorJson(41, 1.0, 0.5, "FAST", ", \"max_iterations\": 20"));
  Kernel part = MustSolve(capped);
  EXPECT_EQ(part.stats.stop_reason, StopReason::kMaxIterations);
  EXPECT_EQ(part.stats.iterations, 20u);
  absl::StatusOr<Kernel> resumed = Solve(p, {}, &part);
  ASSERT_TRUE(resumed.ok()) << resumed.status();
  EXPECT_EQ(resumed->stats.stop_reason, StopReason::kConverged);
  EXPECT_GT(resumed->stats.iterations, 20u);
  int64_t sign = 0;
  for (size_t n = 0; n < full.values.size(); ++n) {
    sign += (full.values[n] <= 0) != (resumed->values[n] <= 0);
  }
  EXPECT_LE(sign, full.values.size() / 200);
}

TEST(SolverTest, ResumeRefusesAnotherProblem) {
  Kernel part =
      MustSolve(MustBuild(DoubleIntegratorJson(21, 1.0, 0.5, "FAST", ", \"max_iterations\": 5")));
  absl::StatusOr<Kernel> k = Solve(MustBuild(DoubleIntegratorJson(23)), {}, &part);
  ASSERT_FALSE(k.ok());
  EXPECT_NE(k.status().message().find("another grid"), absl::string_view::npos);
}

TEST(SolverTest, StopFlagInterrupts) {
  std::atomic<bool> stop{true};
  SolveControl control;
  control.stop = &stop;
  absl::StatusOr<Kernel> k = Solve(MustBuild(DoubleIntegratorJson(41)), control);
  ASSERT_TRUE(k.ok());
  EXPECT_EQ(k->stats.stop_reason, StopReason::kInterrupted);
  EXPECT_FALSE(k->complete);
  EXPECT_EQ(k->stats.iterations, 1u);
}

}  // namespace
}  // namespace viab
