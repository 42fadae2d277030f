#include "sim/actuators/actuator.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "sim/aircraft/eigen.h"

namespace viab::sim {
namespace {

ActuatorConfig SurfaceConfig(double min_deg, double max_deg, double dt) {
  ActuatorConfig config;
  config.min_position = min_deg * kRadPerDeg;
  config.max_position = max_deg * kRadPerDeg;
  config.dt = dt;
  return config;
}

absl::Status Positive(const char* name, double value) {
  if (std::isfinite(value) && value > 0.0) return absl::OkStatus();
  return absl::InvalidArgumentError(std::string("Actuator: ") + name +
                                    " must be finite and > 0, got " + std::to_string(value));
}

}  // namespace

ActuatorConfig ElevatorActuatorConfig(double dt) { return SurfaceConfig(-20.0, 10.0, dt); }
ActuatorConfig AileronActuatorConfig(double dt) { return SurfaceConfig(-20.0, 20.0, dt); }
ActuatorConfig RudderActuatorConfig(double dt) { return SurfaceConfig(-20.0, 20.0, dt); }

absl::StatusOr<Actuator> Actuator::Create(const ActuatorConfig& config) {
  for (absl::Status s : {Positive("omega", config.omega), Positive("zeta", config.zeta),
                         Positive("dt", config.dt), Positive("rate_limit", config.rate_limit)}) {
    if (!s.ok()) return s;
  }
  if (!std::isfinite(config.min_position) || !std::isfinite(config.max_position) ||
      config.min_position >= config.max_position) {
    return absl::InvalidArgumentError("Actuator: need finite min_position < max_position, got " +
                                      std::to_string(config.min_position) + ", " +
                                      std::to_string(config.max_position));
  }
  if (!std::isfinite(config.initial_position) || config.initial_position < config.min_position ||
      config.initial_position > config.max_position) {
    return absl::InvalidArgumentError("Actuator: initial_position " +
                                      std::to_string(config.initial_position) +
                                      " is outside the position limits");
  }

  Actuator actuator(config);
  // Zero-order-hold discretisation via one exponential of the augmented matrix
  // [A B; 0 0] dt = [Phi Gamma; 0 1]: exact for every zeta (under-, critically, over-damped)
  // without case distinctions.
  const double w = config.omega;
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  m(0, 1) = 1.0;
  m(1, 0) = -w * w;
  m(1, 1) = -2.0 * config.zeta * w;
  m(1, 2) = w * w;
  const Eigen::Matrix3d e = (m * config.dt).exp();
  actuator.phi_ = e.topLeftCorner<2, 2>();
  actuator.gamma_ = e.topRightCorner<2, 1>();
  actuator.Reset(config.initial_position);
  return actuator;
}

void Actuator::Reset(double position) {
  position_ = std::clamp(position, config_.min_position, config_.max_position);
  rate_ = 0.0;
}

double Actuator::Step(double command) {
  const Eigen::Vector2d next = phi_ * Eigen::Vector2d(position_, rate_) + gamma_ * command;
  const double max_step = config_.rate_limit * config_.dt;
  double rate = std::clamp(next(1), -config_.rate_limit, config_.rate_limit);
  double position = position_ + std::clamp(next(0) - position_, -max_step, max_step);
  if (position >= config_.max_position) {
    position = config_.max_position;
    rate = std::min(rate, 0.0);  // the stop absorbs motion outwards, not motion back in
  } else if (position <= config_.min_position) {
    position = config_.min_position;
    rate = std::max(rate, 0.0);
  }
  position_ = position;
  rate_ = rate;
  return position_;
}

}  // namespace viab::sim
