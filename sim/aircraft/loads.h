// Assembly of the forces and moments on the aircraft from atmosphere, aerodynamics and
// propulsion: the one place where the reduced model (a solver problem) and the 6-DOF
// simulator get their loads, so both see exactly the same physics.
//
// Reduced model (paper eqs. 17-30): ForcesInK gives (F_T)_K = R_KA (F_A)_A + R_KB (F_P)_B
// + R_KO m g for the state (h, V_K, gamma_K, chi_K, alpha_K, beta_K, mu_K, delta_T) and
// the wind (V_W)_B; PathDynamics turns it into hdot, V_Kdot, chi_Kdot, gamma_Kdot.
// 6-DOF: ComputeBodyLoads gives aerodynamic + thrust force and moment in B from the body
// velocity, rates, deflections and wind (gravity is added by the rigid-body equations).
//
// Quasi-steady use (the reduced model): pass omega_b = 0 and alpha_dot = 0, and the
// deflections the model assumes (the paper neglects surface effects on the forces: zero
// deflections; or the elevator that balances the pitching moment, ElevatorForPitchBalance).
// Everything is allocation-free and thread-safe.
#ifndef VIAB_SIM_AIRCRAFT_LOADS_H_
#define VIAB_SIM_AIRCRAFT_LOADS_H_

#include "sim/aircraft/aerodynamics.h"
#include "sim/aircraft/atmosphere.h"
#include "sim/aircraft/frames.h"
#include "sim/aircraft/mass_properties.h"
#include "sim/aircraft/propulsion.h"

namespace viab::aircraft {

// The complete configuration of the modelled aircraft.
struct Aircraft {
  MassProperties mass = Boeing747Cruise();
  Geometry geometry;
  EngineConfig engine;
  SurfaceLimits limits;
};

struct AeroLoads {
  Vec3 force_b;   // N
  Vec3 moment_b;  // N m, about the c.g.
  AirData air;    // V_A, alpha_A, beta_A
  double mach;
  double dynamic_pressure;  // Pa
  AeroCoefficients coefficients;
};

// Aerodynamic loads for airspeed (V_A)_B = (V_K)_B - (V_W)_B (eq. 25) and body rates.
AeroLoads ComputeAeroLoads(const Aircraft& aircraft, const Atmosphere& atm, const Vec3& v_a_b,
                           const Vec3& omega_b, double alpha_dot, const ControlSurfaces& surfaces);

struct BodyLoads {
  Vec3 force_b;   // aerodynamic + thrust, N (no gravity)
  Vec3 moment_b;  // aerodynamic + thrust, N m
  AeroLoads aero;
  double thrust;  // N, all engines
};

// Loads in B for kinematic velocity (V_K)_B and wind (V_W)_B, at altitude h with
// atmosphere atm (normally Isa(h); tests pass reference atmospheres).
BodyLoads ComputeBodyLoads(const Aircraft& aircraft, double h, const Atmosphere& atm,
                           const Vec3& v_k_b, const Vec3& wind_b, const Vec3& omega_b,
                           double alpha_dot, double delta_t, const ControlSurfaces& surfaces);

// The reduced model's state (eq. 14), SI units and radians; delta_t as a fraction.
struct ReducedState {
  double h = 0.0;
  double v_k = 0.0;
  double gamma_k = 0.0;
  double chi_k = 0.0;
  double alpha_k = 0.0;
  double beta_k = 0.0;
  double mu_k = 0.0;
  double delta_t = 0.0;
};

// The reduced state of a rigid body (what the 6-DOF plant is, and what the EKF estimates):
// the path angles of (V_K)_O and the kinematic angles of the body about them (eq. 14);
// r_ob = R_OB, h = -z_O. One definition, so plant, estimator and kernel queries agree.
ReducedState ReducedStateOf(double h, const Vec3& v_k_o, const Mat3& r_ob, double delta_t);

struct ForcesK {
  Vec3 aero;      // (F_A)_K
  Vec3 thrust;    // (F_P)_K
  Vec3 gravity;   // (F_G)_K
  Vec3 total;     // (F_T)_K, eq. (19)
  Vec3 moment_b;  // aerodynamic + thrust moment in B (not used by the reduced model)
  AirData air;
  double mach;
};

ForcesK ForcesInK(const Aircraft& aircraft, const Atmosphere& atm, const ReducedState& x,
                  const Vec3& wind_b, const Vec3& omega_b = Vec3::Zero(),
                  const ControlSurfaces& surfaces = {});
// Same with atm = Isa(x.h).
ForcesK ForcesInK(const Aircraft& aircraft, const ReducedState& x, const Vec3& wind_b,
                  const Vec3& omega_b = Vec3::Zero(), const ControlSurfaces& surfaces = {});

inline Vec3 TotalForceK(const Aircraft& aircraft, const ReducedState& x, const Vec3& wind_b,
                        const ControlSurfaces& surfaces = {}) {
  return ForcesInK(aircraft, x, wind_b, Vec3::Zero(), surfaces).total;
}

struct PathRates {
  double h_dot;
  double v_k_dot;
  double chi_k_dot;
  double gamma_k_dot;
};

// Eqs. (17)-(18): point-mass translation in K for a total force (F_T)_K.
PathRates PathDynamics(double mass, const ReducedState& x, const Vec3& force_k);

// The elevator that makes the pitching moment zero (thrust moment included) at the given
// state, wind and rates: the model is linear in eta, so this is exact. Not limited.
double ElevatorForPitchBalance(const Aircraft& aircraft, const Atmosphere& atm,
                               const ReducedState& x, const Vec3& wind_b,
                               const Vec3& omega_b = Vec3::Zero());

}  // namespace viab::aircraft

#endif  // VIAB_SIM_AIRCRAFT_LOADS_H_
