#include "sim/control/ndi.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "base/status_macros.h"
#include "sim/aircraft/aerodynamics.h"
#include "sim/aircraft/atmosphere.h"
#include "sim/aircraft/frames.h"
#include "sim/aircraft/propulsion.h"

namespace viab::sim {
namespace {

using aircraft::kG0;

Vec3 ToVec(const aircraft::ControlSurfaces& s) { return Vec3(s.aileron, s.elevator, s.rudder); }

aircraft::ControlSurfaces ToSurfaces(const Vec3& v) {
  aircraft::ControlSurfaces s;
  s.aileron = v.x();
  s.elevator = v.y();
  s.rudder = v.z();
  return s;
}

// Eq. (41) inverted: (alpha_K', beta_K', mu_K') from (omega^KB)_K at (beta_K, mu_K).
Vec3 AttitudeRatesFromOmegaKB(const Vec3& w, double beta, double mu) {
  const double cm = std::cos(mu), sm = std::sin(mu);
  const double alpha_dot = (w.y() * cm + w.z() * sm) / std::cos(beta);
  const double beta_dot = w.y() * sm - w.z() * cm;
  const double mu_dot = w.x() - alpha_dot * std::sin(beta);
  return Vec3(alpha_dot, beta_dot, mu_dot);
}

// Eq. (41): (omega^KB)_K from (alpha_K', beta_K', mu_K').
Vec3 OmegaKBFromAttitudeRates(const Vec3& rates, double beta, double mu) {
  const double a = rates.x(), b = rates.y(), m = rates.z();
  const double cb = std::cos(beta), sb = std::sin(beta);
  const double cm = std::cos(mu), sm = std::sin(mu);
  return Vec3(m + a * sb, a * cb * cm + b * sm, a * cb * sm - b * cm);
}

absl::StatusOr<Actuator> ModelActuator(double min, double max, const NdiOptions& o, double dt) {
  ActuatorConfig c;
  c.min_position = min;
  c.max_position = max;
  c.omega = o.actuator_omega;
  c.zeta = o.actuator_zeta;
  c.rate_limit = o.actuator_rate_limit;
  c.dt = dt;
  return Actuator::Create(c);
}

}  // namespace

NdiController::NdiController(const aircraft::Aircraft& aircraft, aircraft::GainSchedule schedule,
                             const NdiOptions& options, Actuator aileron, Actuator elevator,
                             Actuator rudder)
    : aircraft_(aircraft),
      schedule_(std::move(schedule)),
      options_(options),
      period_(1.0 / options.rate_hz),
      inertia_b_(aircraft::InertiaTensorB(aircraft.mass)),
      inertia_inv_b_(inertia_b_.inverse()),
      aileron_(std::move(aileron)),
      elevator_(std::move(elevator)),
      rudder_(std::move(rudder)) {}

absl::StatusOr<NdiController> NdiController::Create(const aircraft::Aircraft& aircraft,
                                                    aircraft::GainSchedule schedule,
                                                    const NdiOptions& options) {
  if (!(options.rate_hz > 0.0) || !std::isfinite(options.rate_hz)) {
    return absl::InvalidArgumentError("NdiController: rate_hz must be finite and > 0, got " +
                                      std::to_string(options.rate_hz));
  }
  if (!(options.attitude_pole_divisor > 0.0) || !(options.rate_pole_divisor > 0.0)) {
    return absl::InvalidArgumentError("NdiController: pole divisors must be > 0");
  }
  const double dt = 1.0 / options.rate_hz;
  const aircraft::SurfaceLimits& l = aircraft.limits;
  ASSIGN_OR_RETURN(Actuator aileron, ModelActuator(-l.aileron_max, l.aileron_max, options, dt));
  ASSIGN_OR_RETURN(Actuator elevator, ModelActuator(l.elevator_min, l.elevator_max, options, dt));
  ASSIGN_OR_RETURN(Actuator rudder, ModelActuator(-l.rudder_max, l.rudder_max, options, dt));
  return NdiController(aircraft, std::move(schedule), options, std::move(aileron),
                       std::move(elevator), std::move(rudder));
}

absl::StatusOr<NdiController> NdiController::Create(const aircraft::Aircraft& aircraft,
                                                    const NdiOptions& options) {
  ASSIGN_OR_RETURN(aircraft::GainSchedule schedule, aircraft::GainSchedule::Build(aircraft));
  return Create(aircraft, std::move(schedule), options);
}

aircraft::ControlSurfaces NdiController::estimated_surfaces() const {
  aircraft::ControlSurfaces s;
  s.aileron = aileron_.position();
  s.elevator = elevator_.position();
  s.rudder = rudder_.position();
  return s;
}

void NdiController::Reset(const NdiMeasurement& m, const aircraft::ControlSurfaces& surfaces) {
  attitude_rm_ = Vec3(m.x.alpha_k, m.x.beta_k, m.x.mu_k);
  attitude_integral_.setZero();
  rate_rm_ = m.omega_b;
  rate_integral_.setZero();
  aileron_.Reset(surfaces.aileron);
  elevator_.Reset(surfaces.elevator);
  rudder_.Reset(surfaces.rudder);
  signals_ = NdiSignals{};
  signals_.attitude_rm = attitude_rm_;
  signals_.rate_rm = rate_rm_;
  signals_.expected_surfaces = ToVec(surfaces);
}

NdiOutput NdiController::Update(const NdiMeasurement& m, const NdiCommand& command,
                                const aircraft::ControlSurfaces& surfaces) {
  const double t = period_;
  const aircraft::ReducedState& x = m.x;
  const aircraft::ReferenceGains g = schedule_.At(x.h, x.v_k);
  const Vec3 k_att(g.k_alpha, g.k_beta, g.k_mu);
  const Vec3 k_rate(g.k_p, g.k_q, g.k_r);
  // Error-controller double poles (file comment); attitude pairs alpha-q, beta-r, mu-p.
  const Vec3 lambda_att = Vec3(g.k_q, g.k_r, g.k_p) / options_.attitude_pole_divisor;
  const Vec3 lambda_rate =
      k_rate.cwiseMin(Vec3::Constant(options_.actuator_omega / options_.rate_pole_divisor));

  // Kinematics at the measured state.
  const Mat3 r_bk = aircraft::RotBK(x.alpha_k, x.beta_k, x.mu_k);
  const Mat3 r_kb = r_bk.transpose();
  // (V_K')_K = R_KB f_B + R_KO g_O = (V', V chi' cos gamma, -V gamma').
  const Vec3 accel_k =
      r_kb * m.specific_force_b + aircraft::RotKO(x.chi_k, x.gamma_k) * Vec3(0.0, 0.0, kG0);
  const double gamma_dot = -accel_k.z() / x.v_k;
  const double chi_dot = accel_k.y() / (x.v_k * std::cos(x.gamma_k));
  const double sg = std::sin(x.gamma_k), cg = std::cos(x.gamma_k);
  const Vec3 omega_ok_k(-chi_dot * sg, gamma_dot, chi_dot * cg);  // (40)

  // Middle loop, (34), (37), (38).
  const Vec3 attitude(x.alpha_k, x.beta_k, x.mu_k);
  const Vec3 attitude_c(command.alpha_k, command.beta_k, command.mu_k);
  const Vec3 nu_rm_att = k_att.cwiseProduct(attitude_c - attitude_rm_);
  const Vec3 e_att = attitude_rm_ - attitude;
  attitude_integral_ += t * e_att;
  const Vec3 nu_m = nu_rm_att + (2.0 * lambda_att).cwiseProduct(e_att) +
                    lambda_att.cwiseAbs2().cwiseProduct(attitude_integral_);

  // Rate command, (39)-(41).
  const Vec3 omega_kb_c = OmegaKBFromAttitudeRates(nu_m, x.beta_k, x.mu_k);
  const Vec3 rate_c = r_bk * (omega_ok_k + omega_kb_c);

  // Inner loop, (42), (45), (46).
  const Vec3 nu_rm_rate = k_rate.cwiseProduct(rate_c - rate_rm_);
  const Vec3 e_rate = rate_rm_ - m.omega_b;
  rate_integral_ += t * e_rate;
  const Vec3 nu_i = nu_rm_rate + (2.0 * lambda_rate).cwiseProduct(e_rate) +
                    lambda_rate.cwiseAbs2().cwiseProduct(rate_integral_);

  // Moment inversion and allocation, (48)-(50).
  const Vec3& w = m.omega_b;
  const Vec3 moment_des = w.cross(inertia_b_ * w) + inertia_b_ * nu_i;
  const aircraft::Atmosphere atm = aircraft::Isa(x.h);
  const aircraft::AeroLoads aero =
      aircraft::ComputeAeroLoads(aircraft_, atm, m.airspeed_b, w, m.alpha_dot, surfaces);
  const double thrust = aircraft::Thrust(aircraft_.engine, x.delta_t, x.h, x.v_k);
  const Vec3 moment_model = aero.moment_b + aircraft::ThrustMomentB(aircraft_.engine, thrust);
  const aircraft::Geometry& geo = aircraft_.geometry;
  const double qs = aero.dynamic_pressure * geo.wing_area;
  const Mat3 b = Vec3(qs * geo.span, qs * geo.chord, qs * geo.span).asDiagonal() *
                 aircraft::MomentControlDerivatives(aero.air.alpha, aero.mach);
  const Vec3 increment = b.inverse() * (moment_des - moment_model);
  const Vec3 u_r = ToVec(surfaces) + increment;
  const aircraft::SurfaceLimits& l = aircraft_.limits;
  const Vec3 u_cmd(std::clamp(u_r.x(), -l.aileron_max, l.aileron_max),
                   std::clamp(u_r.y(), l.elevator_min, l.elevator_max),
                   std::clamp(u_r.z(), -l.rudder_max, l.rudder_max));

  // Expected surfaces over the coming period from the actuator model, and the hedges (44), (36).
  const Vec3 start = ToVec(estimated_surfaces());
  aileron_.Step(u_cmd.x());
  elevator_.Step(u_cmd.y());
  rudder_.Step(u_cmd.z());
  const Vec3 expected = 0.5 * (start + ToVec(estimated_surfaces()));
  Vec3 hedge_rate = Vec3::Zero();
  if (options_.hedging) hedge_rate = inertia_inv_b_ * (b * (u_r - expected));
  rate_rm_ += t * (nu_rm_rate - hedge_rate);  // (43)

  Vec3 hedge_att = Vec3::Zero();
  if (options_.hedging) {
    const Vec3 expected_rates =
        AttitudeRatesFromOmegaKB(r_kb * rate_rm_ - omega_ok_k, x.beta_k, x.mu_k);
    hedge_att = nu_m - expected_rates;
  }
  attitude_rm_ += t * (nu_rm_att - hedge_att);  // (35)

  signals_.gains = g;
  signals_.attitude_rm = attitude_rm_;
  signals_.attitude_integral = attitude_integral_;
  signals_.nu_rm_attitude = nu_rm_att;
  signals_.nu_m = nu_m;
  signals_.hedge_attitude = hedge_att;
  signals_.rate_command = rate_c;
  signals_.rate_rm = rate_rm_;
  signals_.rate_integral = rate_integral_;
  signals_.nu_i = nu_i;
  signals_.hedge_rate = hedge_rate;
  signals_.increment = increment;
  signals_.expected_surfaces = expected;

  NdiOutput out;
  out.surfaces = ToSurfaces(u_cmd);
  out.delta_t = command.delta_t;
  return out;
}

}  // namespace viab::sim
