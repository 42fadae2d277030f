// The paper's NDI controller (section 5, eqs. 33-50): two cascaded loops, each with a
// modified first-order reference model (RM), pseudo-control hedging (PCH, Johnson & Calise
// 2003) and a PI error controller, and a moment inversion with control allocation.
//
// Middle (attitude) loop on x = (alpha_K, beta_K, mu_K):
//   nu_RM = K_att (x_c - x_RM)                                   (34)  K_att = K_alpha, K_beta,
//   K_mu nu_m  = nu_RM + K^P_e (x_RM - x) + K^I_e int (x_RM - x) dt   (37), (38) x_RM' = nu_RM -
//   nu_h                                         (35) nu_h  = nu_m - (alpha_K', beta_K',
//   mu_K')_expected           (36)
// Inner (rotation) loop on omega = (p, q, r)_B:
//   omega_c = R_BK [(omega^OK)_K + (omega_c^KB)_K(nu_m)]          (39)-(41)
//   nu_RM,pqr = K_rate (omega_c - omega_RM)                      (42)  K_rate = K_p, K_q, K_r
//   nu_i  = nu_RM,pqr + K^P_w (omega_RM - omega) + K^I_w int(...) (45), (46)
//   omega_RM' = nu_RM,pqr - nu_h,pqr                             (43), (44)
//   M_des = omega x J omega + J nu_i                             (49)
//   B du  = M_des - M~(x, x_r)                                   (48), (50)
//   u_r   = x_r + du  (surface commands, clipped to the travel)
// All gains are scheduled over (h, V_K) with the GainSchedule of the reduced model (so the
// middle-loop RM is exactly the reduced model's eq. 32 when the hedge and the errors are zero).
//
// Expected reactions (the hedge). The controller carries a model of the three actuators (the
// plant's: second order, rate and position limits). Inner loop: the expected angular
// acceleration is what the model moments give with the expected surface positions over the
// coming period (mean of the actuator model's position at its start and end) instead of the
// commanded ones; the model is linear in the deflections, so nu_h,pqr = J^-1 B (u_r - u_hat),
// u_r unclipped. This hedges the actuator lag, the rate limit and the stops alike. Middle
// loop: the inner loop is the middle loop's "actuator", and the inner RM state is what it is
// expected to deliver; the expected (alpha_K', beta_K', mu_K') are eq. (41) inverted for
// (omega^KB)_K = R_KB omega_RM - (omega^OK)_K. With the hedge on, the RMs therefore move only
// as fast as the aircraft can follow and the PI integrators see no saturation-induced error.
//
// Error-controller gains (derived, not tuned; documented in docs/simulator.md). Each PI gives
// the error dynamics e'' + K^P e' + K^I e = 0 for a perfect inversion; we place a double pole
// at lambda (critically damped): K^P = 2 lambda, K^I = lambda^2. The proportional gain is the
// loop gain of the feedback path, so it is kept to a third of the bandwidth of whatever it
// drives: the middle loop drives the inner loop (bandwidth K_rate of the paired axis: alpha-q,
// beta-r, mu-p), lambda_att = K_rate / 6 (= 1.7 K_att with the schedule's factor 10); the inner
// loop drives the actuators, lambda_rate = min(K_rate, omega_act / 6) (6.7 1/s at 40 rad/s).
//
// Rate: 100 Hz by default. The fastest loop the controller closes is the inner error loop
// (K^P <= 13 1/s) in front of 40 rad/s actuators; at 100 Hz the zero-order hold costs T/2 = 5 ms
// (4 deg of phase at 13 1/s), the explicitly integrated RMs have K T <= 0.13, and 100 Hz is the
// rate of a typical transport flight-control computer. The controller step is independent of the
// plant step (1e-4 s in the paper), which only needs to divide it.
#ifndef VIAB_SIM_CONTROL_NDI_H_
#define VIAB_SIM_CONTROL_NDI_H_

#include "absl/status/statusor.h"
#include "sim/actuators/actuator.h"
#include "sim/aircraft/eigen.h"
#include "sim/aircraft/gain_schedule.h"
#include "sim/aircraft/loads.h"

namespace viab::sim {

using aircraft::Mat3;
using aircraft::Vec3;

// What the controller measures (or an estimator supplies). Angles in rad, SI units.
struct NdiMeasurement {
  aircraft::ReducedState x;     // h, V_K, gamma_K, chi_K, alpha_K, beta_K, mu_K, delta_T (eq. 14)
  Vec3 omega_b = Vec3::Zero();  // (p, q, r), rad/s
  Vec3 airspeed_b = Vec3::Zero();        // (V_A)_B, m/s: the moment model's aerodynamic state
  Vec3 specific_force_b = Vec3::Zero();  // (F_A + F_P)_B / m, m/s^2: gives gamma_K', chi_K' (40)
  double alpha_dot = 0.0;                // alpha_A', rad/s, for the model's alpha_dot terms
};

// The reduced model's controls (eq. 15).
struct NdiCommand {
  double alpha_k = 0.0;  // rad
  double beta_k = 0.0;   // rad
  double mu_k = 0.0;     // rad
  double delta_t = 0.0;  // fraction, passed through to the engine
};

struct NdiOptions {
  double rate_hz = 100.0;  // see the file comment
  bool hedging = true;
  // The controller's actuator model (same defaults as the plant's, PlantOptions).
  double actuator_omega = 40.0;  // rad/s
  double actuator_zeta = 0.7;
  double actuator_rate_limit = 40.0 * kRadPerDeg;  // rad/s
  // Error-controller pole placement (file comment): lambda_att = K_rate / attitude_pole_divisor,
  // lambda_rate = min(K_rate, actuator_omega / rate_pole_divisor).
  double attitude_pole_divisor = 6.0;
  double rate_pole_divisor = 6.0;
};

struct NdiOutput {
  aircraft::ControlSurfaces surfaces;  // u_r: xi_c, eta_c, zeta_c, rad
  double delta_t = 0.0;                // delta_T_c
};

// Every internal signal of the last Update (tests, plots).
struct NdiSignals {
  aircraft::ReferenceGains gains{};
  Vec3 attitude_rm = Vec3::Zero();        // (alpha, beta, mu)_K,RM (hat)
  Vec3 attitude_integral = Vec3::Zero();  // int (x_RM - x) dt, rad s
  Vec3 nu_rm_attitude = Vec3::Zero();     // (34)
  Vec3 nu_m = Vec3::Zero();               // (37)
  Vec3 hedge_attitude = Vec3::Zero();     // (36)
  Vec3 rate_command = Vec3::Zero();       // (39), rad/s
  Vec3 rate_rm = Vec3::Zero();            // (p, q, r)_RM (hat)
  Vec3 rate_integral = Vec3::Zero();      // int (omega_RM - omega) dt, rad
  Vec3 nu_i = Vec3::Zero();               // (45)
  Vec3 hedge_rate = Vec3::Zero();         // (44)
  Vec3 increment = Vec3::Zero();          // du_r (47), rad
  Vec3 expected_surfaces = Vec3::Zero();  // actuator model, mean over the period
};

class NdiController {
 public:
  static absl::StatusOr<NdiController> Create(const aircraft::Aircraft& aircraft,
                                              aircraft::GainSchedule schedule,
                                              const NdiOptions& options = {});
  // Builds the default GainSchedule of `aircraft` (25 trims, a few ms).
  static absl::StatusOr<NdiController> Create(const aircraft::Aircraft& aircraft,
                                              const NdiOptions& options = {});

  // Starts from a measured state at rest: RMs at the measured attitude and rates, integrators
  // zero, the actuator model at rest at `surfaces`.
  void Reset(const NdiMeasurement& m, const aircraft::ControlSurfaces& surfaces);

  // One controller period: returns the surface and thrust commands to hold for period().
  // `surfaces` are the current surface positions x_r (measured, or the controller's estimate
  // from estimated_surfaces()).
  NdiOutput Update(const NdiMeasurement& m, const NdiCommand& command,
                   const aircraft::ControlSurfaces& surfaces);
  NdiOutput Update(const NdiMeasurement& m, const NdiCommand& command) {
    return Update(m, command, estimated_surfaces());
  }

  double period() const { return period_; }
  const NdiOptions& options() const { return options_; }
  const NdiSignals& signals() const { return signals_; }
  aircraft::ControlSurfaces estimated_surfaces() const;
  const aircraft::GainSchedule& schedule() const { return schedule_; }

 private:
  NdiController(const aircraft::Aircraft& aircraft, aircraft::GainSchedule schedule,
                const NdiOptions& options, Actuator aileron, Actuator elevator, Actuator rudder);

  aircraft::Aircraft aircraft_;
  aircraft::GainSchedule schedule_;
  NdiOptions options_;
  double period_;
  Mat3 inertia_b_, inertia_inv_b_;
  Actuator aileron_, elevator_, rudder_;  // the actuator model of the hedge

  Vec3 attitude_rm_ = Vec3::Zero();
  Vec3 attitude_integral_ = Vec3::Zero();
  Vec3 rate_rm_ = Vec3::Zero();
  Vec3 rate_integral_ = Vec3::Zero();
  NdiSignals signals_;
};

}  // namespace viab::sim

#endif  // VIAB_SIM_CONTROL_NDI_H_
