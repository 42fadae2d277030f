// The viability controller of section 6.2: every delta_c it evaluates eq. (12) on the reduced
// state estimated from the simulator, over Table 4's per-query candidates {lower, current
// state, upper} with tau = 0.2 s and beta_K,c = 0, and hands the chosen alpha_K,c, mu_K,c and
// delta_T,c to the NDI loops. Eq. (13) at the same state gives the "optimal" (worst) wind.
//
// Why the current state is a candidate (paper, after Table 4): it lets the controller keep
// what it has instead of chattering between the bounds, and it is cheap (3 x 3 x 3 controls).
#ifndef VIAB_SIM_VIABILITY_VIABILITY_CONTROLLER_H_
#define VIAB_SIM_VIABILITY_VIABILITY_CONTROLLER_H_

#include <array>
#include <memory>

#include "absl/status/statusor.h"
#include "sim/aircraft/loads.h"
#include "sim/viability/kernel_oracle.h"

namespace viab::sim {

// Table 4 (deg, deg, %) and the timing of section 6.2.
struct ViabilityControllerConfig {
  double period = 0.02;  // delta_c, s
  double tau = 0.2;      // extrapolation step of eq. (12), s
  double alpha_lower = 0.0, alpha_upper = 6.0;
  double mu_lower = -7.5, mu_upper = 7.5;
  double delta_t_lower = 80.0, delta_t_upper = 100.0;
};

// The reduced model's 7 kernel coordinates (h m, V_K m/s, gamma_K, chi_K, alpha_K, mu_K deg,
// delta_T %) of a state in SI units and radians (beta_K is not a kernel state).
std::array<double, 7> KernelCoordinates(const aircraft::ReducedState& x);

struct ViabilityDecision {
  double alpha_k_c = 0, beta_k_c = 0, mu_k_c = 0;        // rad
  double delta_t_c = 0;                                  // fraction (1 = 100 %)
  aircraft::Vec3 worst_wind_b = aircraft::Vec3::Zero();  // eq. (13), m/s
  double value = 0;                                      // L^h[V] at the estimate
  double minmax = 0;                                     // the attained min-max of eq. (12)
};

class ViabilityController {
 public:
  static absl::StatusOr<ViabilityController> Create(const ViabilityControllerConfig& config,
                                                    std::shared_ptr<KernelOracle> kernel);
  // Eq. (12)/(13) at the estimated state.
  absl::StatusOr<ViabilityDecision> Decide(const aircraft::ReducedState& estimate);
  const ViabilityControllerConfig& config() const { return config_; }
  KernelOracle& kernel() { return *kernel_; }

 private:
  ViabilityController(const ViabilityControllerConfig& config, std::shared_ptr<KernelOracle> kernel)
      : config_(config), kernel_(std::move(kernel)) {}
  ViabilityControllerConfig config_;
  std::shared_ptr<KernelOracle> kernel_;
};

}  // namespace viab::sim

#endif  // VIAB_SIM_VIABILITY_VIABILITY_CONTROLLER_H_
