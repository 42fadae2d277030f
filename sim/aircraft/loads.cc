#include "sim/aircraft/loads.h"

#include <cmath>

namespace viab::aircraft {

AeroLoads ComputeAeroLoads(const Aircraft& aircraft, const Atmosphere& atm, const Vec3& v_a_b,
                           const Vec3& omega_b, double alpha_dot, const ControlSurfaces& surfaces) {
  const Geometry& g = aircraft.geometry;
  AeroLoads out;
  out.air = AirDataFromBody(v_a_b);
  out.mach = MachNumber(out.air.airspeed, atm);
  out.dynamic_pressure = DynamicPressure(out.air.airspeed, atm);

  AeroInput in;
  in.alpha = out.air.alpha;
  in.beta = out.air.beta;
  in.mach = out.mach;
  in.airspeed = out.air.airspeed;
  in.omega_b = omega_b;
  in.alpha_dot = alpha_dot;
  in.surfaces = surfaces;
  out.coefficients = AeroCoefficientsAt(in, g);
  const AeroCoefficients& c = out.coefficients;

  const double qs = out.dynamic_pressure * g.wing_area;
  const Vec3 force_a(-c.drag * qs, c.side * qs, -c.lift * qs);
  out.force_b = RotBAFromAirspeed(v_a_b) * force_a;
  out.moment_b = Vec3(c.roll * qs * g.span, c.pitch * qs * g.chord, c.yaw * qs * g.span);
  return out;
}

BodyLoads ComputeBodyLoads(const Aircraft& aircraft, double h, const Atmosphere& atm,
                           const Vec3& v_k_b, const Vec3& wind_b, const Vec3& omega_b,
                           double alpha_dot, double delta_t, const ControlSurfaces& surfaces) {
  BodyLoads out;
  out.aero = ComputeAeroLoads(aircraft, atm, v_k_b - wind_b, omega_b, alpha_dot, surfaces);
  const double v_k = v_k_b.norm();
  out.thrust = delta_t * aircraft.engine.reference_fraction * MaxThrust(MachNumber(v_k, atm), h);
  out.force_b = out.aero.force_b + ThrustForceB(aircraft.engine, out.thrust);
  out.moment_b = out.aero.moment_b + ThrustMomentB(aircraft.engine, out.thrust);
  return out;
}

ForcesK ForcesInK(const Aircraft& aircraft, const Atmosphere& atm, const ReducedState& x,
                  const Vec3& wind_b, const Vec3& omega_b, const ControlSurfaces& surfaces) {
  const Mat3 r_bk = RotBK(x.alpha_k, x.beta_k, x.mu_k);
  const Vec3 v_k_b = r_bk * Vec3(x.v_k, 0.0, 0.0);
  const BodyLoads loads =
      ComputeBodyLoads(aircraft, x.h, atm, v_k_b, wind_b, omega_b, 0.0, x.delta_t, surfaces);
  ForcesK out;
  const Mat3 r_kb = r_bk.transpose();
  out.aero = r_kb * loads.aero.force_b;
  out.thrust = r_kb * ThrustForceB(aircraft.engine, loads.thrust);
  out.gravity = RotKO(x.chi_k, x.gamma_k) * Vec3(0.0, 0.0, aircraft.mass.mass * kG0);
  out.total = out.aero + out.thrust + out.gravity;
  out.moment_b = loads.moment_b;
  out.air = loads.aero.air;
  out.mach = loads.aero.mach;
  return out;
}

ForcesK ForcesInK(const Aircraft& aircraft, const ReducedState& x, const Vec3& wind_b,
                  const Vec3& omega_b, const ControlSurfaces& surfaces) {
  return ForcesInK(aircraft, Isa(x.h), x, wind_b, omega_b, surfaces);
}

PathRates PathDynamics(double mass, const ReducedState& x, const Vec3& f) {
  PathRates r;
  r.h_dot = std::sin(x.gamma_k) * x.v_k;
  r.v_k_dot = f.x() / mass;
  r.chi_k_dot = f.y() / (mass * x.v_k * std::cos(x.gamma_k));
  r.gamma_k_dot = -f.z() / (mass * x.v_k);
  return r;
}

double ElevatorForPitchBalance(const Aircraft& aircraft, const Atmosphere& atm,
                               const ReducedState& x, const Vec3& wind_b, const Vec3& omega_b) {
  ControlSurfaces zero;
  const ForcesK f = ForcesInK(aircraft, atm, x, wind_b, omega_b, zero);
  const double qsc =
      DynamicPressure(f.air.airspeed, atm) * aircraft.geometry.wing_area * aircraft.geometry.chord;
  const double cm_eta = MomentControlDerivatives(f.air.alpha, f.mach)(1, 1);
  return -f.moment_b.y() / (qsc * cm_eta);
}

ReducedState ReducedStateOf(double h, const Vec3& v_k_o, const Mat3& r_ob, double delta_t) {
  const PathAngles path = PathFromVelocityO(v_k_o);
  // R_BK = R_BO R_OK = R_OB' R_KO'.
  const KinematicAngles k =
      KinematicAnglesFromRotation(r_ob.transpose() * RotKO(path.chi_k, path.gamma_k).transpose());
  ReducedState x;
  x.h = h;
  x.v_k = path.speed;
  x.gamma_k = path.gamma_k;
  x.chi_k = path.chi_k;
  x.alpha_k = k.alpha_k;
  x.beta_k = k.beta_k;
  x.mu_k = k.mu_k;
  x.delta_t = delta_t;
  return x;
}

}  // namespace viab::aircraft
