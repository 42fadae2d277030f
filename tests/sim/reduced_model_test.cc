// The reduced model as the solver sees it: units, structure, trim, continuity.
#include "sim/reduced/reduced_model.h"

#include <cmath>
#include <random>
#include <set>

#include "gtest/gtest.h"
#include "sim/aircraft/trim.h"
#include "solver/bounds.h"
#include "solver/feedback.h"
#include "solver/problem.h"
#include "solver/solver.h"
#include "tests/sim/aircraft_test_kernel.h"

namespace viab {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::unique_ptr<ReducedAircraft> Model(const Parameters& p = {}) {
  absl::StatusOr<std::unique_ptr<ReducedAircraft>> m = ReducedAircraft::Create(p);
  EXPECT_TRUE(m.ok()) << m.status();
  return *std::move(m);
}

std::vector<double> F(const Dynamics& m, std::vector<double> x, std::vector<double> u,
                      std::vector<double> v) {
  std::vector<double> dx(7);
  m.Evaluate(x, u, v, absl::MakeSpan(dx));
  return dx;
}

// A shipped spec from examples/, parsed as viabsolve parses it.
absl::StatusOr<v1::ProblemSpec> ExampleSpec(const std::string& name) {
  const std::string path = std::string(VIAB_EXAMPLES_DIR) + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) return absl::NotFoundError(path + ": cannot open");
  std::string json;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) json.append(buf, n);
  std::fclose(f);
  return ParseSpecJson(json);
}

// The paper's game (box, candidates) on a coarse 4x5x3x3x4x3x3 grid: small enough for the
// reference scheme.
absl::StatusOr<v1::ProblemSpec> CoarsePaperSpec() {
  absl::StatusOr<v1::ProblemSpec> spec = ExampleSpec("reduced_aircraft_paper.json");
  if (!spec.ok()) return spec;
  const int nodes[7] = {4, 5, 3, 3, 4, 3, 3};
  for (int i = 0; i < 7; ++i) spec->mutable_axes(i)->set_nodes(nodes[i]);
  return spec;
}

// Builds and solves a spec; a failure is the calling test's.
Kernel MustSolve(const v1::ProblemSpec& spec) {
  absl::StatusOr<Problem> problem = BuildProblem(spec, sim::Registry());
  EXPECT_TRUE(problem.ok()) << problem.status();
  if (!problem.ok()) return Kernel{};
  absl::StatusOr<Kernel> kernel = Solve(*problem);
  EXPECT_TRUE(kernel.ok()) << kernel.status();
  return kernel.ok() ? *std::move(kernel) : Kernel{};
}

// Two kernels on one grid, node by node.
struct KernelDifference {
  double max_abs = 0;  // max |V_a - V_b|
  int64_t sign = 0;    // nodes inside one kernel and not the other
  int64_t inside = 0;  // nodes inside a
};
KernelDifference Compare(const Kernel& a, const Kernel& b) {
  KernelDifference d;
  for (size_t n = 0; n < a.values.size(); ++n) {
    const double x = a.values[n], y = b.values[n];
    d.max_abs = std::max(d.max_abs, std::abs(x - y));
    d.sign += (x <= 0) != (y <= 0);
    d.inside += x <= 0;
  }
  return d;
}

// Table 1-3 box: h, V_K, gamma, chi, alpha, mu, delta_T; commands; wind.
const std::vector<double> kLo = {9955, 170, -5.2, -1.5, -3.9, -13, 70};
const std::vector<double> kHi = {10045, 230, 5.2, 1.5, 14.9, 13, 110};

TEST(ReducedModelTest, DeclaredStructureHolds) {
  auto m = Model();
  const absl::Status s = CheckStructure(*m, kLo, kHi, {-3, 0, -10, 80}, {11.5, 0, 10, 100},
                                        {-3, -3, -3}, {3, 3, 3}, 300);
  EXPECT_TRUE(s.ok()) << s;
}

TEST(ReducedModelTest, KinematicsInThePapersUnits) {
  auto m = Model();
  // gamma = 5.2 deg at 186 m/s climbs at 16.9 m/s (flight-model.md check 4).
  auto dx = F(*m, {9980, 186, 5.2, 0, 2.4, 0, 84}, {2.4, 0, 0, 84}, {0, 0, 0});
  EXPECT_NEAR(dx[0], 186 * std::sin(5.2 * kDeg), 1e-9);
  EXPECT_NEAR(dx[0], 16.9, 0.05);
  // The reference model (32), in deg/s: K_alpha (alpha_c - alpha).
  auto gains = m->Gains(9980, 186);
  dx = F(*m, {9980, 186, 0, 0, 2.0, 5.0, 84}, {6.0, 0, -5.0, 84}, {0, 0, 0});
  EXPECT_NEAR(dx[4], gains.k_alpha * 4.0, 1e-9);
  EXPECT_NEAR(dx[5], gains.k_mu * -10.0, 1e-9);
  // Banked 13 deg, the course turns at ~0.70 deg/s (check 4), sign with mu.
  dx = F(*m, {9980, 186, 0, 0, 2.4, 13, 84}, {2.4, 0, 13, 84}, {0, 0, 0});
  EXPECT_GT(dx[3], 0.55);
  EXPECT_LT(dx[3], 0.85);
}

TEST(ReducedModelTest, PapersTrimIsAnEquilibrium) {
  auto m = Model();
  const aircraft::TrimPoint trim = aircraft::TrimLongitudinal(m->aircraft(), 9980, 186, 0);
  ASSERT_TRUE(trim.status.ok()) << trim.status;
  const double alpha = trim.alpha / kDeg, dt = 100 * trim.delta_t;
  EXPECT_NEAR(alpha, 2.36, 0.1);
  EXPECT_NEAR(dt, 84.36, 1.0);
  auto dx = F(*m, {9980, 186, 0, 0.7, alpha, 0, dt}, {alpha, 0, 0, dt}, {0, 0, 0});
  // Surface deflections do not act on the reduced model's forces (paper, section 4): the
  // trim elevator's small lift share is the only residual.
  EXPECT_NEAR(dx[0], 0, 1e-9);
  EXPECT_NEAR(dx[1], 0, 0.05);  // m/s^2
  EXPECT_NEAR(dx[2], 0, 0.05);  // deg/s
  EXPECT_NEAR(dx[3], 0, 1e-9);
  EXPECT_NEAR(dx[4], 0, 1e-9);
  EXPECT_NEAR(dx[6], 0, 1e-6);
  // A head wind of 3 m/s (u_W = -3 in B) raises the airspeed: more lift, gamma climbs.
  auto head = F(*m, {9980, 186, 0, 0, alpha, 0, dt}, {alpha, 0, 0, dt}, {-3, 0, 0});
  EXPECT_GT(head[2], dx[2] + 0.01);
}

TEST(ReducedModelTest, ContinuousAcrossTheBox) {
  auto m = Model();
  // Along each axis, 2000 steps: no jump larger than a smooth function allows.
  for (int axis = 0; axis < 7; ++axis) {
    std::vector<double> x = {10000, 200, 0, 0, 5.5, 0, 90};
    std::vector<double> prev;
    double max_jump = 0;
    for (int k = 0; k <= 2000; ++k) {
      x[axis] = kLo[axis] + (kHi[axis] - kLo[axis]) * k / 2000.0;
      auto dx = F(*m, x, {5, 0, 0, 90}, {1, -2, 3});
      for (double d : dx) ASSERT_TRUE(std::isfinite(d));
      if (!prev.empty()) {
        for (int i = 0; i < 7; ++i) max_jump = std::max(max_jump, std::abs(dx[i] - prev[i]));
      }
      prev = dx;
    }
    EXPECT_LT(max_jump, 0.05) << "axis " << axis;
  }
}

TEST(ReducedModelTest, ParametersAreChecked) {
  EXPECT_FALSE(ReducedAircraft::Create({{"gain_scale", -1}}).ok());
  EXPECT_FALSE(ReducedAircraft::Create({{"mass", 3}}).ok());
  auto fixed = Model({{"k_alpha", 5}, {"k_mu", 4}});
  EXPECT_DOUBLE_EQ(fixed->Gains(9980, 186).k_alpha, 5);
  EXPECT_DOUBLE_EQ(fixed->Gains(9980, 186).k_mu, 4);
}

TEST(ReducedModelTest, ShippedSpecsBuild) {
  for (const char* path : {"reduced_aircraft_demo.json", "reduced_aircraft_horizon.json",
                           "reduced_aircraft_paper.json"}) {
    auto spec = ExampleSpec(path);
    ASSERT_TRUE(spec.ok()) << spec.status();
    auto problem = BuildProblem(*spec, sim::Registry());
    ASSERT_TRUE(problem.ok()) << path << ": " << problem.status();
    EXPECT_EQ(problem->grid.dims(), 7);
  }
}

// The fast scheme tabulates f at fewer (u, v) points than there are columns (each model
// evaluation fills every column it matches): on the paper's game at a coarse grid both
// schemes must compute the same iterate over a finite horizon (the same Jacobi steps).
TEST(ReducedModelTest, FastAndReferenceAgreeAtAFiniteHorizon) {
  auto spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  spec->mutable_solver()->set_time_step(v1::GLOBAL_CFL);
  spec->mutable_solver()->set_horizon_s(1.0);
  std::vector<Kernel> kernels;
  for (v1::Scheme scheme : {v1::REFERENCE, v1::FAST}) {
    spec->mutable_solver()->set_scheme(scheme);
    kernels.push_back(MustSolve(*spec));
  }
  ASSERT_EQ(kernels[0].stats.iterations, kernels[1].stats.iterations);
  const KernelDifference d = Compare(kernels[0], kernels[1]);
  EXPECT_GT(d.inside, 0);
  EXPECT_EQ(d.sign, 0);
  EXPECT_LT(d.max_abs, 1e-5);
}

// Converged on a small grid of the paper's box: the fast scheme's local solves (LOCAL_SOLVE)
// and its local steps (LOCAL_CFL, the default) reach the reference scheme's fixed point of
// eq. (9) (Jacobi, LOCAL_CFL steps), the local solves in fewer sweeps. The aircraft's split
// min-max (four groups, controls in three) is what the local solves' pieces come from.
TEST(ReducedModelTest, LocalSolvesReachTheReferenceFixedPoint) {
  auto spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  spec->mutable_solver()->set_tolerance(1e-5);
  std::vector<Kernel> kernels;
  for (auto [scheme, step] :
       {std::pair{v1::REFERENCE, v1::LOCAL_CFL}, std::pair{v1::FAST, v1::LOCAL_CFL},
        std::pair{v1::FAST, v1::LOCAL_SOLVE}}) {
    spec->mutable_solver()->set_scheme(scheme);
    spec->mutable_solver()->set_time_step(step);
    kernels.push_back(MustSolve(*spec));
    ASSERT_EQ(kernels.back().stats.stop_reason, StopReason::kConverged);
  }
  for (int k = 1; k < 3; ++k) {
    const KernelDifference d = Compare(kernels[0], kernels[k]);
    EXPECT_EQ(d.sign, 0) << k;
    // All three stop at the tolerance, not at the fixed point: within the distance left.
    EXPECT_LT(d.max_abs, 5e-3) << k;
    std::cerr << "reference " << kernels[0].stats.iterations << " sweeps; fast "
              << TimeStepName(kernels[k].stats.time_step) << " " << kernels[k].stats.iterations
              << ", max |dV| " << d.max_abs << "\n";
  }
  EXPECT_LT(kernels[2].stats.iterations, kernels[1].stats.iterations);
}

// The paper's box at 8x8x4x5x4x5x5 (the smallest grid of bench/scale.sh), converged with and
// without tail extrapolation (the default): the same values within the distance the
// tolerance leaves, in fewer sweeps, no jump undone, and none above the value bound (1:
// the ghost value), which the fixed point of this empty kernel reaches everywhere.
TEST(ReducedModelTest, TailExtrapolationKeepsTheKernel) {
  auto spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  const int nodes[7] = {8, 8, 4, 5, 4, 5, 5};
  for (int i = 0; i < 7; ++i) spec->mutable_axes(i)->set_nodes(nodes[i]);
  std::vector<Kernel> kernels;
  for (v1::Acceleration a : {v1::NO_ACCELERATION, v1::ACCELERATION_UNSPECIFIED}) {
    spec->mutable_solver()->set_acceleration(a);
    kernels.push_back(MustSolve(*spec));
    ASSERT_EQ(kernels.back().stats.stop_reason, StopReason::kConverged);
  }
  const Kernel &plain = kernels[0], &fast = kernels[1];
  EXPECT_EQ(fast.stats.acceleration, AccelerationKind::kTailExtrapolation);
  EXPECT_GT(fast.stats.extrapolation_jumps, 0u);
  EXPECT_EQ(fast.stats.extrapolation_undone, 0u);
  const KernelDifference d = Compare(plain, fast);
  EXPECT_EQ(d.sign, 0);
  EXPECT_LT(d.max_abs, 1e-3);
  float vmax = -1;
  for (float v : fast.values) vmax = std::max(vmax, v);
  EXPECT_LE(vmax, 1.0f);
  EXPECT_LT(fast.stats.iterations * 10, plain.stats.iterations * 7);
  std::cerr << "plain " << plain.stats.iterations << " sweeps, extrapolated "
            << fast.stats.iterations << " (" << fast.stats.extrapolation_jumps
            << " jumps), max |dV| " << d.max_abs << ", max V " << vmax << "\n";
}

}  // namespace
}  // namespace viab

namespace viab {
namespace {

// The hold candidate (Candidates.hold): the command equal to the node's own alpha_K, mu_K,
// delta_T, clamped into the command range.
TEST(ReducedModelTest, HoldCandidatesHoldTheirStates) {
  absl::StatusOr<v1::ProblemSpec> spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  for (int j : {0, 2, 3}) spec->mutable_controls(j)->set_hold(true);
  absl::StatusOr<Problem> p = BuildProblem(*spec, sim::Registry());
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_EQ(p->controls.size(), 3 * 1 * 3 * 3);
  // The last combination is hold on every held component: alpha_K and mu_K stand still.
  std::vector<double> u(4);
  p->controls.Combination(p->controls.size() - 1, absl::MakeSpan(u));
  EXPECT_TRUE(IsHold(u[0]) && IsHold(u[2]) && IsHold(u[3]));
  const std::vector<double> x = {9980, 186, 0, 0, 2.36, 4, 84.36}, calm = {0, 0, 0};
  std::vector<double> dx(7);
  p->model->Evaluate(x, u, calm, absl::MakeSpan(dx));
  EXPECT_NEAR(dx[4], 0, 1e-12);
  EXPECT_NEAR(dx[5], 0, 1e-12);
  EXPECT_NEAR(dx[6], 0, 1e-9);  // the engine's lag: only the wind's Mach term moves it
  // Beyond the command range the hold clamps: alpha_K 14 deg holds at alpha_K,c = 11.5 deg.
  std::vector<double> high = x;
  high[4] = 14;
  p->model->Evaluate(high, u, calm, absl::MakeSpan(dx));
  EXPECT_LT(dx[4], 0);
  // A kernel's feedback reports the command itself, never the marker.
  const Kernel k = MustSolve(*spec);
  absl::StatusOr<FeedbackResult> fb = ComputeFeedback(k, *Model(), x, 0.2);
  ASSERT_TRUE(fb.ok()) << fb.status();
  for (double c : fb->u) EXPECT_FALSE(IsHold(c));
}

TEST(ReducedModelTest, HoldIsRefusedWhereNothingIsHeld) {
  absl::StatusOr<v1::ProblemSpec> spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  v1::ProblemSpec beta = *spec;
  beta.mutable_controls(1)->set_hold(true);  // beta_K is no state of the reduced model
  absl::StatusOr<Problem> p = BuildProblem(beta, sim::Registry());
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("controls[1].hold"), std::string::npos) << p.status();
  v1::ProblemSpec wind = *spec;
  wind.mutable_disturbances(0)->set_hold(true);
  p = BuildProblem(wind, sim::Registry());
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.status().message().find("disturbances[0].hold"), std::string::npos) << p.status();
}

}  // namespace
}  // namespace viab

namespace viab {
namespace {

// The reduced aircraft declares no bounds: OUTER and INNER estimate them from 2,000 samples
// times kBoundsSafetyFactor. A sample ten times denser, drawn with another seed (the same
// seed would only see the estimate's own 2,000 points again) and a quarter of it at the box's
// corners and a quarter on its faces (where the aircraft's |f| peaks), must not find a larger
// value anywhere (else the soundness claims' constants would be too small).
// alpha_K and mu_K are declared eq. (32)'s lags (the kernel algorithms move them by their
// exact transition): f = K (u - x) at random points of Table 1's box, K independent of them.
TEST(ReducedModelTest, LagsAreExactlyLinear) {
  absl::StatusOr<v1::ProblemSpec> spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> p = BuildProblem(*spec, sim::Registry());
  ASSERT_TRUE(p.ok()) << p.status();
  const BoundsBox box = BoxOf(p->grid, p->controls, p->disturbances);
  const absl::Status s = CheckLinearLags(*p->model, box, 500);
  EXPECT_TRUE(s.ok()) << s;
  std::vector<double> x(7, 0.0);
  x[0] = 10000, x[1] = 200;
  double k = 0;
  EXPECT_EQ(p->model->LinearLag(4, x, &k), 0);  // alpha_K, alpha_K,c
  EXPECT_GT(k, 0.5);
  EXPECT_EQ(p->model->LinearLag(5, x, &k), 2);   // mu_K, mu_K,c
  EXPECT_EQ(p->model->LinearLag(6, x, &k), -1);  // delta_T sees the airspeed too
}

// The model's whole table at once (the forces once per wind) gives Evaluate's values bit for
// bit, at random states of Table 1's box with random commands and winds.
TEST(ReducedModelTest, EvaluateTableIsEvaluateBitForBit) {
  absl::StatusOr<v1::ProblemSpec> spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> p = BuildProblem(*spec, sim::Registry());
  ASSERT_TRUE(p.ok()) << p.status();
  const BoundsBox box = BoxOf(p->grid, p->controls, p->disturbances);
  const absl::Status s = CheckEvaluateTable(*p->model, box, 200, 5);
  EXPECT_TRUE(s.ok()) << s;
}

// Plain eq. (12)/(13) by branch and bound decides what the full table decides, value for
// value, at random states in and around Table 1's box on a solved aircraft kernel (its V
// varies, so the bound cuts and the commands differ from state to state).
TEST(ReducedModelTest, BranchAndBoundDecidesAsTheFullTable) {
  absl::StatusOr<v1::ProblemSpec> spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  const Kernel k = MustSolve(*spec);
  std::unique_ptr<Dynamics> model = Model();
  std::mt19937_64 rng(11);
  std::set<std::vector<double>> commands, winds;
  for (int i = 0; i < 400; ++i) {
    std::vector<double> x(7);
    for (int j = 0; j < 7; ++j) {
      const GridAxis& a = k.grid.axis(j);
      const double margin = 0.1 * (a.upper - a.lower);
      x[j] = std::uniform_real_distribution<double>(a.lower - margin, a.upper + margin)(rng);
    }
    const double tau = i % 2 ? 0.2 : 0.5;
    absl::StatusOr<FeedbackResult> bound =
        ComputeFeedback(k, *model, x, tau, nullptr, nullptr, nullptr, nullptr);
    absl::StatusOr<FeedbackResult> full = ComputeFeedback(
        k, *model, x, tau, nullptr, nullptr, nullptr, nullptr, FeedbackTable::kFullTable);
    ASSERT_TRUE(bound.ok() && full.ok()) << bound.status() << full.status();
    EXPECT_EQ(bound->u, full->u) << "state " << i;
    EXPECT_EQ(bound->v, full->v) << "state " << i;
    EXPECT_EQ(bound->minmax, full->minmax);
    EXPECT_EQ(bound->maxmin, full->maxmin);
    EXPECT_EQ(bound->tied_controls, full->tied_controls);
    EXPECT_EQ(bound->value, full->value);
    commands.insert(full->u);
    winds.insert(full->v);
  }
  EXPECT_GT(commands.size(), 2u);  // the states ask for different commands ...
  EXPECT_GT(winds.size(), 2u);     // ... and different winds
}

TEST(ReducedModelTest, EstimatedBoundsCoverADenserSample) {
  absl::StatusOr<v1::ProblemSpec> spec = CoarsePaperSpec();
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<Problem> p = BuildProblem(*spec, sim::Registry());
  ASSERT_TRUE(p.ok()) << p.status();
  const BoundsBox box = BoxOf(p->grid, p->controls, p->disturbances);
  const ResolvedBounds used = ResolveBounds(*p->model, box);
  ASSERT_EQ(used.source, "estimated");
  const uint64_t independent_seed = kBoundsSeed + 1;
  const DynamicsBounds dense = SampleBounds(*p->model, box, 20000, independent_seed);
  const auto& names = p->model->states();
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_GE(used.bounds.speed[i], dense.speed[i]) << "|f| of " << names[i].name;
    for (size_t j = 0; j < names.size(); ++j) {
      EXPECT_GE(used.bounds.state[i][j], dense.state[i][j])
          << "d f_" << names[i].name << " / d " << names[j].name;
    }
    for (size_t j = 0; j < dense.control[i].size(); ++j) {
      EXPECT_GE(used.bounds.control[i][j], dense.control[i][j])
          << names[i].name << " control " << j;
    }
    for (size_t k = 0; k < dense.disturbance[i].size(); ++k) {
      EXPECT_GE(used.bounds.disturbance[i][k], dense.disturbance[i][k])
          << names[i].name << " wind " << k;
    }
  }
}

}  // namespace
}  // namespace viab
