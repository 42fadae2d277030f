// A synthetic flight for the sensor and estimator tests, with kinematics that are consistent to
// rounding: every quantity is a closed-form function of time except the position (Simpson's
// rule on the closed-form velocity, error ~1e-9 m) and the body rates (central difference of
// the closed-form attitude over 1e-4 s, error ~1e-12 rad/s). It is not aircraft dynamics; it is
// a trajectory whose IMU readings are exactly those of its motion.
//
// 186 m/s at 9980 m, course 30 deg: straight and level to 20 s, roll into a 25 deg bank
// coordinated level turn (20-30 s), hold, roll out (50-60 s), straight, then a 3 deg climb
// (pull-up 62-70 s, push-over 78-86 s) with alpha_K raised by 1 deg around the pull-up, straight
// to the end. Constant wind, so that the airspeed differs from the ground speed.
#ifndef VIAB_TESTS_SIM_SYNTHETIC_FLIGHT_H_
#define VIAB_TESTS_SIM_SYNTHETIC_FLIGHT_H_

#include <cmath>
#include <vector>

#include "sim/aircraft/atmosphere.h"
#include "sim/aircraft/eigen.h"
#include "sim/aircraft/frames.h"
#include "sim/aircraft/mass_properties.h"
#include "sim/sensors/truth_sample.h"

namespace viab::sim::testing {

struct FlightPoint {
  double chi, chi_dot, gamma, gamma_dot, alpha, beta, mu;
};

class SyntheticFlight {
 public:
  static constexpr double kSpeed = 186.0;      // V_K, m/s
  static constexpr double kAltitude = 9980.0;  // m
  static constexpr double kDeg = aircraft::kDegToRad;

  SyntheticFlight() : wind_o_(6.0, -4.0, 0.0) {}

  const Eigen::Vector3d& wind_o() const { return wind_o_; }

  // Path and kinematic angles at time t.
  FlightPoint At(double t) const {
    const double turn_rate = aircraft::kG0 * std::tan(25.0 * kDeg) / kSpeed;
    const double gamma_max = 3.0 * kDeg;
    FlightPoint f;
    f.chi = 30.0 * kDeg + turn_rate * (RampIntegral(t, 20, 10) - RampIntegral(t, 50, 10));
    f.chi_dot = turn_rate * (Ramp(t, 20, 10) - Ramp(t, 50, 10));
    f.gamma = gamma_max * (Ramp(t, 62, 8) - Ramp(t, 78, 8));
    f.gamma_dot = gamma_max * (RampRate(t, 62, 8) - RampRate(t, 78, 8));
    f.alpha = 2.36 * kDeg + 0.6 * kDeg * (Ramp(t, 20, 10) - Ramp(t, 50, 10)) +
              1.0 * kDeg * (Ramp(t, 60, 4) - Ramp(t, 72, 4));
    f.beta = 0.0;
    // Coordinated level turn: the lift's horizontal part turns the path (turn and climb do not
    // overlap).
    f.mu = std::atan(kSpeed * f.chi_dot / aircraft::kG0);
    return f;
  }

  Eigen::Matrix3d RotBO(double t) const {
    const FlightPoint f = At(t);
    return aircraft::RotBK(f.alpha, f.beta, f.mu) * aircraft::RotKO(f.chi, f.gamma);
  }

  Eigen::Vector3d VelocityO(double t) const {
    const FlightPoint f = At(t);
    return kSpeed * Eigen::Vector3d(std::cos(f.gamma) * std::cos(f.chi),
                                    std::cos(f.gamma) * std::sin(f.chi), -std::sin(f.gamma));
  }

  Eigen::Vector3d AccelerationO(double t) const {
    const FlightPoint f = At(t);
    const double cg = std::cos(f.gamma), sg = std::sin(f.gamma);
    const double cc = std::cos(f.chi), sc = std::sin(f.chi);
    return kSpeed * Eigen::Vector3d(-sg * f.gamma_dot * cc - cg * sc * f.chi_dot,
                                    -sg * f.gamma_dot * sc + cg * cc * f.chi_dot,
                                    -cg * f.gamma_dot);
  }

  TruthSample Sample(double t, const Eigen::Vector3d& position_o) const {
    TruthSample s;
    s.time = t;
    s.position_o = position_o;
    s.velocity_o = VelocityO(t);
    const Eigen::Matrix3d r_bo = RotBO(t);
    s.q_ob = Eigen::Quaterniond(Eigen::Matrix3d(r_bo.transpose())).normalized();
    constexpr double h = 1e-4;
    const Eigen::Quaterniond q_minus(Eigen::Matrix3d(RotBO(t - h).transpose()));
    const Eigen::Quaterniond q_plus(Eigen::Matrix3d(RotBO(t + h).transpose()));
    const Eigen::AngleAxisd turn(q_minus.conjugate() * q_plus);
    s.omega_b = turn.angle() / (2.0 * h) * turn.axis();
    const Eigen::Vector3d g(0.0, 0.0, aircraft::kG0);
    s.specific_force_b = r_bo * (AccelerationO(t) - g);
    s.airspeed_b = r_bo * (s.velocity_o - wind_o_);
    s.altitude = -position_o.z();
    return s;
  }

  // Samples at t = k dt, k = 0..steps.
  std::vector<TruthSample> Generate(double dt, int steps) const {
    std::vector<TruthSample> out;
    out.reserve(steps + 1);
    Eigen::Vector3d p(0.0, 0.0, -kAltitude);
    for (int k = 0; k <= steps; ++k) {
      const double t = k * dt;
      if (k > 0) {
        // Composite Simpson over [t - dt, t] with 4 panels.
        const double t0 = t - dt, h = dt / 4.0;
        Eigen::Vector3d sum = VelocityO(t0) + VelocityO(t);
        for (int i = 1; i < 4; ++i) sum += (i % 2 ? 4.0 : 2.0) * VelocityO(t0 + i * h);
        p += sum * h / 3.0;
      }
      out.push_back(Sample(t, p));
    }
    return out;
  }

 private:
  // 0 before t0, a half cosine up to 1 over [t0, t0 + T], 1 after; its rate and integral.
  static double Ramp(double t, double t0, double T) {
    if (t <= t0) return 0.0;
    if (t >= t0 + T) return 1.0;
    return 0.5 * (1.0 - std::cos(M_PI * (t - t0) / T));
  }
  static double RampRate(double t, double t0, double T) {
    if (t <= t0 || t >= t0 + T) return 0.0;
    return 0.5 * M_PI / T * std::sin(M_PI * (t - t0) / T);
  }
  static double RampIntegral(double t, double t0, double T) {
    if (t <= t0) return 0.0;
    if (t >= t0 + T) return t - t0 - 0.5 * T;
    return 0.5 * (t - t0) - T / (2.0 * M_PI) * std::sin(M_PI * (t - t0) / T);
  }

  Eigen::Vector3d wind_o_;
};

}  // namespace viab::sim::testing

#endif  // VIAB_TESTS_SIM_SYNTHETIC_FLIGHT_H_
