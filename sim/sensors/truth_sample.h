// The neutral truth interface between a plant (the 6-DOF simulator, a synthetic trajectory in a
// test, a replayed log) and the sensor models. Kept free of any plant type so that the sensors
// and the estimator build and test on their own; a plant fills one of these per step.
#ifndef VIAB_SIM_SENSORS_TRUTH_SAMPLE_H_
#define VIAB_SIM_SENSORS_TRUTH_SAMPLE_H_

#include "sim/aircraft/eigen.h"

namespace viab::sim {

// Frames as in sim/aircraft/frames.h: O = NED earth frame (flat, non-rotating), B = body.
struct TruthSample {
  double time = 0.0;                                     // s
  Eigen::Vector3d position_o = Eigen::Vector3d::Zero();  // centre of gravity in O (NED), m
  Eigen::Vector3d velocity_o = Eigen::Vector3d::Zero();  // kinematic velocity (V_K)_O, m/s
  // Attitude: q_ob.toRotationMatrix() = R_OB, i.e. (v)_O = R_OB (v)_B.
  Eigen::Quaterniond q_ob = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();  // body rates (p, q, r), rad/s
  // What an ideal accelerometer at the centre of gravity reads: the non-gravitational
  // acceleration in body axes, f_B = R_BO (a_O - g_O), m/s^2 (about (0, 0, -9.81) in level
  // unaccelerated flight).
  Eigen::Vector3d specific_force_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d airspeed_b = Eigen::Vector3d::Zero();  // (V_A)_B, m/s (wind included)
  double altitude = 0.0;                                 // h = -z_O, m
};

}  // namespace viab::sim

#endif  // VIAB_SIM_SENSORS_TRUTH_SAMPLE_H_
