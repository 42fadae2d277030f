// Reference-model gains of the attitude loop, K_alpha, K_beta, K_mu (eq. 32/34), and of the
// rotation loop, K_p, K_q, K_r (eq. 42), scheduled over a trim grid in (h, V_K) with
// multilinear interpolation (paper section 4), derived from the aircraft at each trim point.
//
// Derivation (details and numbers in docs/aircraft-model.md). At each node (h, V_K), level
// trim; the control effectiveness J^-1 B (eq. 48, from MomentControlDerivatives) times the
// deflection available from trim (aileron and rudder full travel, elevator the smaller of
// the two travels left from the trim elevator) gives the largest angular acceleration
// omegadot_max of each axis. In the cascade, an attitude error e commands a rate
// K_att e = K_rate e / n (n = 10, the paper's time-scale separation), which the rotation
// reference model turns into an angular acceleration K_rate^2 e / n. Requiring this to be
// within omegadot_max for the attitude change that the design wind step (3 m/s, the
// paper's disturbance bound) causes, e = atan(3 / V_K), gives
//     K_rate = min( sqrt(n omegadot_max / e),  omega_act / n_act ),   K_att = K_rate / n,
// the second bound keeping the rotation loop a factor n_act = 3 below the actuators
// (omega_act = 40 rad/s). Pairing: p <-> mu (aileron), q <-> alpha (elevator),
// r <-> beta (rudder). The gains grow with dynamic pressure and speed.
//
// Note (numerics.md): whether the viability kernel is non-empty depends strongly on these
// gains (a prototype emptied at K_alpha = K_mu = 1 1/s and held at 5 1/s). The physically
// derived values are near 1 1/s for alpha and 0.5 1/s for mu (the 747's aileron roll
// power is small); the design parameters are exposed so the solver step can study this.
#ifndef VIAB_SIM_AIRCRAFT_GAIN_SCHEDULE_H_
#define VIAB_SIM_AIRCRAFT_GAIN_SCHEDULE_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "sim/aircraft/loads.h"

namespace viab::aircraft {

struct GainDesign {
  std::vector<double> altitudes = {9000, 9500, 10000, 10500, 11000};  // m, increasing
  std::vector<double> speeds = {160, 180, 200, 220, 240};             // m/s, increasing
  double time_scale_separation = 10.0;  // rotation / attitude loop (paper section 4)
  double actuator_bandwidth = 40.0;     // rad/s (second-order actuators, 40-80 rad/s)
  double actuator_separation = 3.0;     // actuator / rotation loop
  double design_wind = 3.0;             // m/s, the paper's disturbance bound (Table 3)
  // m/s, the wind step the directional pair (rudder: r, beta) is designed for: the largest
  // gust flown (the paper's Dryden 12 m/s), not the kernel's box. beta is no kernel state (the
  // reduced model holds beta_K = 0 and uses K_alpha and K_mu only), so this loop may be
  // designed for the air the aircraft meets. Designed for 3 m/s steps it chases 12 m/s
  // turbulence with the rudder on its stops, and the rudder's roll (Cl_zeta, the dihedral
  // effect's sign in gusts) takes the aileron's authority (docs/section6.md: the safety
  // filter kept 3 of 10 such flights inside, 9 of 10 with this).
  double directional_design_wind = 12.0;
  double authority_fraction = 1.0;  // share of the available travel the design may use
};

struct ReferenceGains {
  double k_alpha, k_beta, k_mu;  // 1/s, attitude loop
  double k_p, k_q, k_r;          // 1/s, rotation loop
};

// What was computed at one grid node (also written to the CSV).
struct GainNode {
  double h, v_k;
  ReferenceGains gains;
  double alpha, elevator, delta_t, mach;               // trim
  Vec3 omega_dot_max;                                  // rad/s^2, p q r
  double short_period_re, short_period_im, roll_mode;  // bare-airframe modes (NaN if n/a)
};

class GainSchedule {
 public:
  // Trims every node; fails (naming the node) if a node has no trim within limits.
  static absl::StatusOr<GainSchedule> Build(const Aircraft& aircraft,
                                            const GainDesign& design = {});

  // Bilinear interpolation in (h, V_K), held constant outside the grid. Thread-safe,
  // allocation-free.
  ReferenceGains At(double h, double v_k) const;

  const std::vector<double>& altitudes() const { return altitudes_; }
  const std::vector<double>& speeds() const { return speeds_; }
  const GainNode& node(int i_h, int i_v) const {
    return nodes_[static_cast<size_t>(i_h) * speeds_.size() + static_cast<size_t>(i_v)];
  }

  // One line per node; angles in deg, thrust in %, gains in 1/s.
  std::string ToCsv() const;
  absl::Status WriteCsv(const std::string& path) const;

 private:
  std::vector<double> altitudes_, speeds_;
  std::vector<GainNode> nodes_;  // altitude-major
};

}  // namespace viab::aircraft

#endif  // VIAB_SIM_AIRCRAFT_GAIN_SCHEDULE_H_
