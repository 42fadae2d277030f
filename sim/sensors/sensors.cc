#include "sim/sensors/sensors.h"

#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "sim/aircraft/frames.h"

namespace viab::sim {
namespace {

absl::Status CheckSigma(const char* field, double value) {
  if (std::isfinite(value) && value >= 0.0) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("SensorConfig.", field, " must be finite and >= 0, got ", value));
}

absl::Status CheckRate(const char* field, double value) {
  if (std::isfinite(value) && value > 0.0) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("SensorConfig.", field, " must be finite and > 0 (Hz), got ", value));
}

// Slack on a sample instant, as a fraction of the period: truth times built as k * dt land a
// rounding error either side of k / rate, and must not slip a whole simulation step.
constexpr double kInstantSlack = 1e-6;

}  // namespace

bool SensorSuite::Schedule::Due(double time) {
  const double slack = kInstantSlack * period;
  if (time + slack < static_cast<double>(next) * period) return false;
  // Skip instants missed by a coarse caller instead of emitting a burst of stale samples.
  next = static_cast<std::int64_t>(std::floor((time + slack) / period)) + 1;
  return true;
}

SensorSuite::SensorSuite(const SensorConfig& config) : config_(config), rng_(config.seed) {
  imu_.period = 1.0 / config.imu_rate;
  air_data_.period = 1.0 / config.air_data_rate;
  baro_.period = 1.0 / config.baro_rate;
  gps_.period = 1.0 / config.gps_rate;
}

Eigen::Vector3d SensorSuite::Gaussian3(double sx, double sy, double sz) {
  // Three statements: the order of the draws must not depend on argument evaluation order.
  const double x = Gaussian();
  const double y = Gaussian();
  const double z = Gaussian();
  return Eigen::Vector3d(sx * x, sy * y, sz * z);
}

absl::StatusOr<SensorSuite> SensorSuite::Create(const SensorConfig& c) {
  const std::pair<const char*, double> sigmas[] = {
      {"gyro_noise", c.gyro_noise},
      {"gyro_bias", c.gyro_bias},
      {"accel_noise", c.accel_noise},
      {"accel_bias", c.accel_bias},
      {"alpha_noise", c.alpha_noise},
      {"beta_noise", c.beta_noise},
      {"airspeed_noise", c.airspeed_noise},
      {"baro_noise", c.baro_noise},
      {"gps_position_horizontal", c.gps_position_horizontal},
      {"gps_position_vertical", c.gps_position_vertical},
      {"gps_velocity_horizontal", c.gps_velocity_horizontal},
      {"gps_velocity_vertical", c.gps_velocity_vertical},
  };
  for (const auto& [field, value] : sigmas) {
    RETURN_IF_ERROR(CheckSigma(field, value));
  }
  const std::pair<const char*, double> rates[] = {{"imu_rate", c.imu_rate},
                                                  {"air_data_rate", c.air_data_rate},
                                                  {"baro_rate", c.baro_rate},
                                                  {"gps_rate", c.gps_rate}};
  for (const auto& [field, value] : rates) {
    RETURN_IF_ERROR(CheckRate(field, value));
  }
  SensorSuite suite(c);
  suite.gyro_bias_ = suite.Gaussian3(c.gyro_bias, c.gyro_bias, c.gyro_bias);
  suite.accel_bias_ = suite.Gaussian3(c.accel_bias, c.accel_bias, c.accel_bias);
  return suite;
}

const SensorOutput& SensorSuite::Sample(const TruthSample& truth) {
  SensorOutput& out = output_;
  const SensorConfig& c = config_;
  const double t = truth.time;

  if (have_truth_) {
    const double step = t - last_truth_time_;
    delta_theta_ += (0.5 * step) * (last_omega_ + truth.omega_b);
    delta_v_ += (0.5 * step) * (last_force_ + truth.specific_force_b);
  }
  last_truth_time_ = t;
  last_omega_ = truth.omega_b;
  last_force_ = truth.specific_force_b;
  out.imu_new = imu_.Due(t);
  if (out.imu_new) {
    const double interval = have_truth_ ? t - last_imu_time_ : 0.0;
    Eigen::Vector3d omega = truth.omega_b, force = truth.specific_force_b;
    if (interval > 0.0) {
      omega = delta_theta_ / interval;
      force = delta_v_ / interval;
    }
    out.imu.time = t;
    out.imu.interval = interval;
    out.imu.gyro = omega + gyro_bias_ + Gaussian3(c.gyro_noise, c.gyro_noise, c.gyro_noise);
    out.imu.accel = force + accel_bias_ + Gaussian3(c.accel_noise, c.accel_noise, c.accel_noise);
    delta_theta_.setZero();
    delta_v_.setZero();
    last_imu_time_ = t;
  }
  have_truth_ = true;

  out.air_data_new = air_data_.Due(t);
  if (out.air_data_new) {
    const aircraft::AirData air = aircraft::AirDataFromBody(truth.airspeed_b);
    out.air_data.time = t;
    out.air_data.alpha = air.alpha + c.alpha_noise * Gaussian();
    out.air_data.beta = air.beta + c.beta_noise * Gaussian();
    out.air_data.airspeed = air.airspeed + c.airspeed_noise * Gaussian();
  }

  out.baro_new = baro_.Due(t);
  if (out.baro_new) {
    out.baro.time = t;
    out.baro.altitude = truth.altitude + c.baro_noise * Gaussian();
  }

  out.gps_new = gps_.Due(t);
  if (out.gps_new) {
    out.gps.time = t;
    out.gps.position_o =
        truth.position_o +
        Gaussian3(c.gps_position_horizontal, c.gps_position_horizontal, c.gps_position_vertical);
    out.gps.velocity_o =
        truth.velocity_o +
        Gaussian3(c.gps_velocity_horizontal, c.gps_velocity_horizontal, c.gps_velocity_vertical);
  }
  return out;
}

}  // namespace viab::sim
