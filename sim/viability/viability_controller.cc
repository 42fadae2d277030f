#include "sim/viability/viability_controller.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace viab::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Table 4's {lower, current, upper}, the current value FIRST: eq. (12)'s minimum keeps the
// first of equal candidates, and inside the kernel V is often flat along a command's
// direction, so a tie must keep what the aircraft has rather than jump to a bound (the paper:
// "in many cases the current state is preferred over large corrective actions"). The current
// value joins only inside the bounds, so the set stays inside Table 4's box.
std::vector<double> CurrentLowerUpper(double lower, double current, double upper) {
  std::vector<double> values;
  if (current > lower && current < upper) values.push_back(current);
  values.push_back(lower);
  values.push_back(upper);
  return values;
}

}  // namespace

std::array<double, 7> KernelCoordinates(const aircraft::ReducedState& x) {
  return {x.h,
          x.v_k,
          x.gamma_k / kDeg,
          x.chi_k / kDeg,
          x.alpha_k / kDeg,
          x.mu_k / kDeg,
          x.delta_t * 100.0};
}

absl::StatusOr<ViabilityController> ViabilityController::Create(
    const ViabilityControllerConfig& c, std::shared_ptr<KernelOracle> kernel) {
  if (kernel == nullptr) return absl::InvalidArgumentError("kernel: none given");
  if (!(c.period > 0) || !std::isfinite(c.period)) {
    return absl::InvalidArgumentError(absl::StrCat("period: must be > 0 s, got ", c.period));
  }
  if (!(c.tau > 0) || !std::isfinite(c.tau)) {
    return absl::InvalidArgumentError(absl::StrCat("tau: must be > 0 s, got ", c.tau));
  }
  const struct {
    const char* name;
    double lower, upper;
  } bounds[] = {{"alpha", c.alpha_lower, c.alpha_upper},
                {"mu", c.mu_lower, c.mu_upper},
                {"delta_t", c.delta_t_lower, c.delta_t_upper}};
  for (const auto& b : bounds) {
    if (!std::isfinite(b.lower) || !std::isfinite(b.upper) || !(b.lower < b.upper)) {
      return absl::InvalidArgumentError(absl::StrCat(b.name, "_lower/", b.name,
                                                     "_upper: need lower < upper, got ", b.lower,
                                                     " and ", b.upper));
    }
  }
  if (kernel->states().size() != 7) {
    return absl::InvalidArgumentError(
        absl::StrCat(kernel->Describe(),
                     ": the viability controller needs the 7-state reduced "
                     "aircraft kernel, this one has ",
                     kernel->states().size(), " states"));
  }
  return ViabilityController(c, std::move(kernel));
}

absl::StatusOr<ViabilityDecision> ViabilityController::Decide(
    const aircraft::ReducedState& estimate) {
  const std::array<double, 7> x = KernelCoordinates(estimate);
  const CandidateSet controls({
      CurrentLowerUpper(config_.alpha_lower, x[4], config_.alpha_upper),
      {0.0},  // beta_K,c = 0 throughout (section 6.2)
      CurrentLowerUpper(config_.mu_lower, x[5], config_.mu_upper),
      CurrentLowerUpper(config_.delta_t_lower, x[6], config_.delta_t_upper),
  });
  absl::StatusOr<FeedbackResult> r = kernel_->Feedback(x, config_.tau, controls, nullptr);
  if (!r.ok()) return r.status();
  ViabilityDecision d;
  d.alpha_k_c = r->u[0] * kDeg;
  d.beta_k_c = r->u[1] * kDeg;
  d.mu_k_c = r->u[2] * kDeg;
  d.delta_t_c = r->u[3] / 100.0;
  d.worst_wind_b = aircraft::Vec3(r->v[0], r->v[1], r->v[2]);
  d.value = r->value;
  d.minmax = r->minmax;
  return d;
}

}  // namespace viab::sim
