// The viability controller (eq. 12 over Table 4's candidates) against a real kernel of the
// reduced aircraft, solved here on a small grid.
#include "sim/viability/viability_controller.h"

#include <cmath>

#include "gtest/gtest.h"
#include "sim/aircraft/trim.h"
#include "tests/sim/aircraft_test_kernel.h"

namespace viab::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

aircraft::ReducedState Trim() {
  const aircraft::Aircraft plane;
  const aircraft::TrimPoint trim = aircraft::TrimLongitudinal(plane, 9980, 186, 0);
  EXPECT_TRUE(trim.status.ok()) << trim.status;
  aircraft::ReducedState x;
  x.h = 9980;
  x.v_k = 186;
  x.alpha_k = trim.alpha;
  x.delta_t = trim.delta_t;
  return x;
}

bool IsOneOf(double value, std::initializer_list<double> candidates) {
  for (double c : candidates) {
    if (std::abs(value - c) < 1e-9) return true;
  }
  return false;
}

TEST(ViabilityControllerTest, ChoosesAmongLowerCurrentUpperAtTrim) {
  absl::StatusOr<ViabilityController> controller =
      ViabilityController::Create({}, AircraftKernel());
  ASSERT_TRUE(controller.ok()) << controller.status();
  aircraft::ReducedState x = Trim();
  x.mu_k = 2.0 * kDeg;
  absl::StatusOr<ViabilityDecision> d = controller->Decide(x);
  ASSERT_TRUE(d.ok()) << d.status();
  // Table 4: {0, alpha_K, 6} deg, {-7.5, mu_K, 7.5} deg, {80, delta_T, 100} %; beta_K,c = 0.
  EXPECT_TRUE(IsOneOf(d->alpha_k_c / kDeg, {0.0, x.alpha_k / kDeg, 6.0})) << d->alpha_k_c;
  EXPECT_TRUE(IsOneOf(d->mu_k_c / kDeg, {-7.5, 2.0, 7.5})) << d->mu_k_c;
  EXPECT_TRUE(IsOneOf(d->delta_t_c, {0.8, x.delta_t, 1.0})) << d->delta_t_c;
  EXPECT_EQ(d->beta_k_c, 0.0);
  // The trim is deep inside this short-horizon kernel, and the worst wind is a vertex of Q.
  EXPECT_LT(d->value, 0.0);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(std::abs(d->worst_wind_b[i]), 3.0) << i;
  // min_u max_v is attained by u*, so it is no larger than the value after keeping the state.
  EXPECT_LE(d->minmax, d->value + 0.5);
}

TEST(ViabilityControllerTest, BankedAwayFromTheCourseItRollsBack) {
  absl::StatusOr<ViabilityController> controller =
      ViabilityController::Create({}, AircraftKernel());
  ASSERT_TRUE(controller.ok()) << controller.status();
  aircraft::ReducedState x = Trim();
  x.chi_k = 1.2 * kDeg;  // near the course bound and turning further out
  x.mu_k = 5.0 * kDeg;
  absl::StatusOr<ViabilityDecision> d = controller->Decide(x);
  ASSERT_TRUE(d.ok()) << d.status();
  EXPECT_DOUBLE_EQ(d->mu_k_c / kDeg, -7.5);
}

TEST(ViabilityControllerTest, RefusesBadConfigurationsAndKernels) {
  ViabilityControllerConfig bad_tau;
  bad_tau.tau = 0;
  absl::StatusOr<ViabilityController> c = ViabilityController::Create(bad_tau, AircraftKernel());
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(c.status().message().find("tau"), std::string::npos) << c.status();

  ViabilityControllerConfig bad_bounds;
  bad_bounds.mu_lower = 8;
  c = ViabilityController::Create(bad_bounds, AircraftKernel());
  EXPECT_NE(c.status().message().find("mu_lower"), std::string::npos) << c.status();

  c = ViabilityController::Create({}, nullptr);
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);

  // A kernel of another game (2 states) is refused by name.
  constexpr char kDoubleIntegrator[] = R"({"name": "di", "model": "double_integrator",
    "axes": [{"name": "x", "unit": "m", "lower": -1, "upper": 1, "nodes": 21},
             {"name": "y", "unit": "m/s", "lower": -1, "upper": 1, "nodes": 21}],
    "controls": [{"name": "u", "unit": "m/s^2", "lower": -1, "upper": 1, "count": 2}],
    "disturbances": [{"name": "v", "unit": "m/s^2", "lower": -0.5, "upper": 0.5, "count": 2}]})";
  c = ViabilityController::Create({}, SolveKernel(kDoubleIntegrator));
  EXPECT_EQ(c.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(c.status().message().find("7-state"), std::string::npos) << c.status();
}

TEST(ViabilityControllerTest, OracleRefusesNonFiniteAndWrongSizedStates) {
  std::shared_ptr<KernelOracle> kernel = AircraftKernel();
  std::vector<double> x = {9980, 186, 0, 0, 2.4, 0, NAN};
  EXPECT_EQ(kernel->Value(x).status().code(), absl::StatusCode::kInvalidArgument);
  x.pop_back();
  EXPECT_EQ(kernel->Value(x).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace viab::sim
