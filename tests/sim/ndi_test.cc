// Closed-loop checks of the NDI controller on the 6-DOF plant at the paper's point
// (9980 m, 186 m/s), perfect measurements, the paper's plant dt 1e-4 s, controller 100 Hz.
#include "sim/control/ndi.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gtest/gtest.h"
#include "sim/control/closed_loop.h"

namespace viab::sim {
namespace {

using aircraft::kDegToRad;
using aircraft::kRadToDeg;

constexpr double kH = 9980.0;
constexpr double kV = 186.0;

const aircraft::GainSchedule& Schedule() {
  static const aircraft::GainSchedule* schedule = [] {
    absl::StatusOr<aircraft::GainSchedule> s = aircraft::GainSchedule::Build(aircraft::Aircraft{});
    if (!s.ok()) std::abort();
    return new aircraft::GainSchedule(*std::move(s));
  }();
  return *schedule;
}

struct StepResult {
  Vec3 max_tracking_error = Vec3::Zero();  // max |x - x_RM| over the run, rad
  Vec3 max_attitude_integral = Vec3::Zero();
  Vec3 max_rate_integral = Vec3::Zero();
  Vec3 final_attitude = Vec3::Zero();
  Vec3 final_rm = Vec3::Zero();
  double max_abs_aileron = 0.0;
  bool aileron_hit_stop = false;
};

// A step of (d_alpha, d_beta, d_mu) from trim at t = 0.5 s, for `seconds`.
StepResult RunStep(double d_alpha, double d_beta, double d_mu, bool hedging, double seconds) {
  ClosedLoopOptions options;
  options.plant.dt = 1e-4;
  options.ndi.hedging = hedging;
  absl::StatusOr<ClosedLoop> loop =
      ClosedLoop::CreateTrimmed(aircraft::Aircraft{}, kH, kV, Schedule(), options);
  EXPECT_TRUE(loop.ok()) << loop.status();
  StepResult r;
  const int steps = static_cast<int>(seconds / options.plant.dt);
  const double stop = aircraft::Aircraft{}.limits.aileron_max;
  for (int k = 0; k < steps; ++k) {
    NdiCommand c = loop->trim_command();
    if (k * options.plant.dt >= 0.5) {
      c.alpha_k += d_alpha;
      c.beta_k += d_beta;
      c.mu_k += d_mu;
    }
    loop->Step(c, Vec3::Zero());
    const aircraft::ReducedState x = loop->plant().ReducedView();
    const NdiSignals& s = loop->controller().signals();
    const Vec3 att(x.alpha_k, x.beta_k, x.mu_k);
    r.max_tracking_error = r.max_tracking_error.cwiseMax((att - s.attitude_rm).cwiseAbs());
    r.max_attitude_integral = r.max_attitude_integral.cwiseMax(s.attitude_integral.cwiseAbs());
    r.max_rate_integral = r.max_rate_integral.cwiseMax(s.rate_integral.cwiseAbs());
    const double xi = loop->plant().surfaces().aileron;
    r.max_abs_aileron = std::max(r.max_abs_aileron, std::abs(xi));
    if (std::abs(xi) >= stop - 1e-9) r.aileron_hit_stop = true;
    r.final_attitude = att;
    r.final_rm = s.attitude_rm;
  }
  std::printf(
      "step (%.1f, %.1f, %.1f) deg, hedging %d: max |x - x_RM| = (%.3f, %.3f, %.3f) deg, "
      "max |int e_att| = (%.4f, %.4f, %.4f) rad s, max |int e_rate| = (%.4f, %.4f, %.4f) "
      "rad, final (%.3f, %.3f, %.3f) deg, max |xi| %.2f deg\n",
      d_alpha * kRadToDeg, d_beta * kRadToDeg, d_mu * kRadToDeg, hedging,
      r.max_tracking_error.x() * kRadToDeg, r.max_tracking_error.y() * kRadToDeg,
      r.max_tracking_error.z() * kRadToDeg, r.max_attitude_integral.x(),
      r.max_attitude_integral.y(), r.max_attitude_integral.z(), r.max_rate_integral.x(),
      r.max_rate_integral.y(), r.max_rate_integral.z(), r.final_attitude.x() * kRadToDeg,
      r.final_attitude.y() * kRadToDeg, r.final_attitude.z() * kRadToDeg,
      r.max_abs_aileron * kRadToDeg);
  return r;
}

TEST(NdiTest, HoldsTrim) {
  const StepResult r = RunStep(0.0, 0.0, 0.0, true, 10.0);
  EXPECT_LT(r.max_tracking_error.maxCoeff(), 1e-3 * kDegToRad);
}

TEST(NdiTest, AlphaStepTracksReferenceModel) {
  const aircraft::TrimPoint trim = aircraft::TrimLongitudinal(aircraft::Aircraft{}, kH, kV, 0.0);
  const StepResult r = RunStep(2.0 * kDegToRad, 0.0, 0.0, true, 10.0);
  EXPECT_LT(r.max_tracking_error.x(), 0.2 * kDegToRad);
  EXPECT_LT(r.max_tracking_error.y(), 0.05 * kDegToRad);
  EXPECT_LT(r.max_tracking_error.z(), 0.05 * kDegToRad);
  // Reached: within 0.05 deg of the command after 9.5 s (K_alpha ~ 1 1/s).
  EXPECT_NEAR(r.final_attitude.x(), trim.alpha + 2.0 * kDegToRad, 0.05 * kDegToRad);
}

TEST(NdiTest, BankStepTracksReferenceModelWithBetaHeld) {
  const StepResult r = RunStep(0.0, 0.0, 10.0 * kDegToRad, true, 15.0);
  EXPECT_LT(r.max_tracking_error.z(), 0.2 * kDegToRad);
  EXPECT_LT(r.max_tracking_error.y(), 0.2 * kDegToRad);
  EXPECT_LT(r.max_tracking_error.x(), 0.2 * kDegToRad);
  EXPECT_NEAR(r.final_attitude.z(), 10.0 * kDegToRad, 0.2 * kDegToRad);
  EXPECT_LT(std::abs(r.final_attitude.y()), 0.1 * kDegToRad);
}

TEST(NdiTest, WithoutHedgingSmallStepsStillTrack) {
  // Fig. 6: a good following behaviour even without the hedge, as long as the surfaces stay
  // off their limits (0.3 deg of bank already takes 7.5 deg of aileron on this 747 model).
  const StepResult r = RunStep(0.5 * kDegToRad, 0.0, 0.3 * kDegToRad, false, 10.0);
  EXPECT_LT(r.max_abs_aileron, 10.0 * kDegToRad);
  EXPECT_LT(r.max_tracking_error.x(), 0.1 * kDegToRad);
  EXPECT_LT(r.max_tracking_error.z(), 0.1 * kDegToRad);
  EXPECT_NEAR(r.final_attitude.z(), 0.3 * kDegToRad, 0.02 * kDegToRad);
}

TEST(NdiTest, CombinedLargeStepTracksWithHedging) {
  // Fig. 7: alpha +2 deg and mu +10 deg at once; both surfaces saturate for a while.
  const StepResult r = RunStep(2.0 * kDegToRad, 0.0, 10.0 * kDegToRad, true, 15.0);
  EXPECT_TRUE(r.aileron_hit_stop);
  EXPECT_LT(r.max_tracking_error.maxCoeff(), 0.2 * kDegToRad);
  EXPECT_NEAR(r.final_attitude.z(), 10.0 * kDegToRad, 0.1 * kDegToRad);
}

TEST(NdiTest, HedgeStopsIntegratorWindUpWhenTheAileronSaturates) {
  // 30 deg of bank asks for far more roll acceleration than the 747's ailerons give.
  const StepResult hedged = RunStep(0.0, 0.0, 30.0 * kDegToRad, true, 15.0);
  const StepResult bare = RunStep(0.0, 0.0, 30.0 * kDegToRad, false, 15.0);
  EXPECT_TRUE(hedged.aileron_hit_stop);
  EXPECT_TRUE(bare.aileron_hit_stop);
  // With the hedge the RM waits for the aircraft: small tracking error, bounded integrators.
  EXPECT_LT(hedged.max_tracking_error.z(), 0.5 * kDegToRad);
  EXPECT_LT(hedged.max_attitude_integral.z(), 0.01);
  // Without it the RM runs away from the saturated aircraft and the integrator winds up.
  EXPECT_GT(bare.max_attitude_integral.z(), 5.0 * hedged.max_attitude_integral.z());
  EXPECT_GT(bare.max_tracking_error.z(), 3.0 * kDegToRad);
}

}  // namespace
}  // namespace viab::sim
