#include "sim/estimation/ekf.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "sim/aircraft/frames.h"
#include "sim/aircraft/loads.h"

namespace viab::sim {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
constexpr int kP = EkfIndex::kPosition;
constexpr int kV = EkfIndex::kVelocity;
constexpr int kTh = EkfIndex::kAttitude;
constexpr int kBa = EkfIndex::kAccelBias;
constexpr int kBg = EkfIndex::kGyroBias;

using aircraft::Skew;

// Exp of a rotation vector as a unit quaternion; the series near zero avoids 0/0.
Eigen::Quaterniond QuatExp(const Vec3& theta) {
  const double angle = theta.norm();
  if (angle < 1e-8) {
    return Eigen::Quaterniond(1.0, 0.5 * theta.x(), 0.5 * theta.y(), 0.5 * theta.z()).normalized();
  }
  const double s = std::sin(0.5 * angle) / angle;
  return Eigen::Quaterniond(std::cos(0.5 * angle), s * theta.x(), s * theta.y(), s * theta.z());
}

absl::Status CheckPositive(const char* owner, const char* field, double value) {
  if (std::isfinite(value) && value > 0.0) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(owner, ".", field, " must be finite and > 0, got ", value));
}

absl::Status CheckNonNegative(const char* owner, const char* field, double value) {
  if (std::isfinite(value) && value >= 0.0) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(owner, ".", field, " must be finite and >= 0, got ", value));
}

absl::Status CheckFinite(const char* owner, const char* field, const Vec3& v) {
  if (v.allFinite()) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(owner, ".", field, " must be finite, got (", v.x(),
                                                 ", ", v.y(), ", ", v.z(), ")"));
}

void Symmetrise(EkfMatrix& p) { p = 0.5 * (p + p.transpose()).eval(); }

}  // namespace

EkfConfig EkfConfigForSensors(const SensorConfig& s) {
  EkfConfig c;
  c.gyro_noise = s.gyro_noise;
  c.accel_noise = s.accel_noise;
  c.gps_position_horizontal = s.gps_position_horizontal;
  c.gps_position_vertical = s.gps_position_vertical;
  c.gps_velocity_horizontal = s.gps_velocity_horizontal;
  c.gps_velocity_vertical = s.gps_velocity_vertical;
  c.baro_noise = s.baro_noise;
  return c;
}

Ekf::Ekf(const EkfConfig& config, const EkfInitialState& initial, const EkfMatrix& p0)
    : config_(config),
      time_(initial.time),
      p_o_(initial.position_o),
      v_o_(initial.velocity_o),
      q_ob_(initial.q_ob.normalized()),
      b_a_(initial.accel_bias),
      b_g_(initial.gyro_bias),
      p_(p0) {}

absl::StatusOr<Ekf> Ekf::Create(const EkfConfig& c, const EkfInitialState& x0,
                                const EkfInitialSigmas& s0) {
  constexpr char kC[] = "EkfConfig";
  const std::pair<const char*, double> positive[] = {
      {"gps_position_horizontal", c.gps_position_horizontal},
      {"gps_position_vertical", c.gps_position_vertical},
      {"gps_velocity_horizontal", c.gps_velocity_horizontal},
      {"gps_velocity_vertical", c.gps_velocity_vertical},
      {"baro_noise", c.baro_noise},
      {"gravity", c.gravity},
      {"max_step", c.max_step}};
  for (const auto& [field, value] : positive) {
    RETURN_IF_ERROR(CheckPositive(kC, field, value));
  }
  const std::pair<const char*, double> non_negative[] = {{"gyro_noise", c.gyro_noise},
                                                         {"accel_noise", c.accel_noise},
                                                         {"gyro_bias_walk", c.gyro_bias_walk},
                                                         {"accel_bias_walk", c.accel_bias_walk},
                                                         {"gps_gate", c.gps_gate},
                                                         {"baro_gate", c.baro_gate}};
  for (const auto& [field, value] : non_negative) {
    RETURN_IF_ERROR(CheckNonNegative(kC, field, value));
  }
  constexpr char kS[] = "EkfInitialSigmas";
  const std::pair<const char*, double> sigmas[] = {{"position_horizontal", s0.position_horizontal},
                                                   {"position_vertical", s0.position_vertical},
                                                   {"velocity", s0.velocity},
                                                   {"attitude", s0.attitude},
                                                   {"gyro_bias", s0.gyro_bias},
                                                   {"accel_bias", s0.accel_bias}};
  for (const auto& [field, value] : sigmas) {
    RETURN_IF_ERROR(CheckPositive(kS, field, value));
  }
  constexpr char kX[] = "EkfInitialState";
  if (!std::isfinite(x0.time)) {
    return absl::InvalidArgumentError(absl::StrCat(kX, ".time must be finite, got ", x0.time));
  }
  const std::pair<const char*, const Vec3*> vectors[] = {{"position_o", &x0.position_o},
                                                         {"velocity_o", &x0.velocity_o},
                                                         {"gyro_bias", &x0.gyro_bias},
                                                         {"accel_bias", &x0.accel_bias}};
  for (const auto& [field, value] : vectors) {
    RETURN_IF_ERROR(CheckFinite(kX, field, *value));
  }
  const double q_norm = x0.q_ob.norm();
  if (!std::isfinite(q_norm) || q_norm < 1e-9) {
    return absl::InvalidArgumentError(
        absl::StrCat(kX, ".q_ob must be a finite non-zero quaternion, norm ", q_norm));
  }

  EkfVector var;
  var << s0.position_horizontal, s0.position_horizontal, s0.position_vertical,
      Vec3::Constant(s0.velocity), Vec3::Constant(s0.attitude), Vec3::Constant(s0.accel_bias),
      Vec3::Constant(s0.gyro_bias);
  const EkfMatrix p0 = var.cwiseAbs2().asDiagonal();
  return Ekf(c, x0, p0);
}

absl::Status Ekf::Predict(const ImuMeasurement& imu) {
  if (!std::isfinite(imu.time) || !imu.gyro.allFinite() || !imu.accel.allFinite()) {
    return absl::InvalidArgumentError(
        absl::StrCat("Ekf::Predict: non-finite IMU sample at t = ", imu.time));
  }
  const double dt = imu.time - time_;
  if (dt < 0.0 || dt > config_.max_step) {
    return absl::InvalidArgumentError(
        absl::StrCat("Ekf::Predict: imu.time ", imu.time,
                     " must lie in [filter time, filter time + max_step] = [", time_, ", ",
                     time_ + config_.max_step, "]"));
  }
  // The IMU's outputs are means over their interval (sensors.h): the increments over this step
  // are (w1, f1) dt. The previous increment gives the coning correction (the two-sample form,
  // exact for a rate that turns linearly), half the rotation over the step the velocity
  // increment's rotation compensation.
  const ImuMeasurement& prev = have_imu_ ? last_imu_ : imu;
  const Vec3 w0 = prev.gyro - b_g_;
  const Vec3 w1 = imu.gyro - b_g_;
  const Vec3 f1 = imu.accel - b_a_;
  const Vec3 g(0.0, 0.0, config_.gravity);

  const Vec3 theta = w1 * dt + (dt * dt / 12.0) * w0.cross(w1);
  const Mat3 r0 = q_ob_.toRotationMatrix();
  const Eigen::Quaterniond dq = QuatExp(theta);
  const Eigen::Quaterniond q1 = (q_ob_ * dq).normalized();
  const Vec3 dv_b = f1 * dt + 0.5 * theta.cross(f1 * dt);
  const Vec3 dv_o = r0 * dv_b + g * dt;
  p_o_ += v_o_ * dt + 0.5 * dt * dv_o;
  v_o_ += dv_o;
  q_ob_ = q1;

  // Error dynamics, linearised at the middle of the step.
  const Mat3 rm = r0 * QuatExp(0.5 * theta).toRotationMatrix();
  const Mat3 rf = rm * Skew(f1);
  EkfMatrix phi = EkfMatrix::Identity();
  phi.block<3, 3>(kP, kV).diagonal().setConstant(dt);
  phi.block<3, 3>(kP, kTh) = -0.5 * dt * dt * rf;
  phi.block<3, 3>(kP, kBa) = -0.5 * dt * dt * rm;
  phi.block<3, 3>(kV, kTh) = -dt * rf;
  phi.block<3, 3>(kV, kBa) = -dt * rm;
  phi.block<3, 3>(kTh, kTh) = dq.toRotationMatrix().transpose();
  phi.block<3, 3>(kTh, kBg).diagonal().setConstant(-dt);

  EkfMatrix tmp;
  tmp.noalias() = phi * p_;
  p_.noalias() = tmp * phi.transpose();
  const double qv = config_.accel_noise * config_.accel_noise * dt * dt;
  const double qt = config_.gyro_noise * config_.gyro_noise * dt * dt;
  const double qba = config_.accel_bias_walk * config_.accel_bias_walk * dt;
  const double qbg = config_.gyro_bias_walk * config_.gyro_bias_walk * dt;
  for (int i = 0; i < 3; ++i) {
    p_(kV + i, kV + i) += qv;
    p_(kTh + i, kTh + i) += qt;
    p_(kBa + i, kBa + i) += qba;
    p_(kBg + i, kBg + i) += qbg;
  }
  Symmetrise(p_);

  time_ = imu.time;
  last_imu_ = imu;
  have_imu_ = true;
  return absl::OkStatus();
}

template <int M>
absl::StatusOr<EkfUpdateResult> Ekf::Update(const Eigen::Matrix<double, M, 1>& nu,
                                            const Eigen::Matrix<double, M, kEkfStates>& h,
                                            const Eigen::Matrix<double, M, M>& r, double gate) {
  const Eigen::Matrix<double, kEkfStates, M> pht = p_ * h.transpose();
  const Eigen::Matrix<double, M, M> s = h * pht + r;
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(s);
  if (llt.info() != Eigen::Success) {
    return absl::InternalError("Ekf: innovation covariance is not positive definite");
  }
  EkfUpdateResult result;
  result.dimension = M;
  const Eigen::Matrix<double, M, 1> white = llt.matrixL().solve(nu);
  result.whitened.template head<M>() = white;
  result.nis = white.squaredNorm();
  if (gate > 0.0 && result.nis > gate) {
    result.accepted = false;
    return result;
  }
  const Eigen::Matrix<double, kEkfStates, M> k = llt.solve(pht.transpose()).transpose();
  // Joseph form: stays symmetric positive definite whatever the rounding.
  EkfMatrix ikh = EkfMatrix::Identity();
  ikh.noalias() -= k * h;
  EkfMatrix tmp;
  tmp.noalias() = ikh * p_;
  p_.noalias() = tmp * ikh.transpose();
  p_.noalias() += k * r * k.transpose();
  Inject(k * nu);
  return result;
}

void Ekf::Inject(const EkfVector& dx) {
  p_o_ += dx.segment<3>(kP);
  v_o_ += dx.segment<3>(kV);
  const Vec3 dtheta = dx.segment<3>(kTh);
  q_ob_ = (q_ob_ * QuatExp(dtheta)).normalized();
  b_a_ += dx.segment<3>(kBa);
  b_g_ += dx.segment<3>(kBg);
  // Reset: the error is now measured from the corrected attitude, which turns the attitude
  // block by G = I - [dtheta / 2]x (Sola 2017, eq. 287).
  EkfMatrix g = EkfMatrix::Identity();
  g.block<3, 3>(kTh, kTh) -= Skew(0.5 * dtheta);
  EkfMatrix tmp;
  tmp.noalias() = g * p_;
  p_.noalias() = tmp * g.transpose();
  Symmetrise(p_);
}

absl::StatusOr<EkfUpdateResult> Ekf::UpdateGps(const GpsMeasurement& gps) {
  if (!gps.position_o.allFinite() || !gps.velocity_o.allFinite()) {
    return absl::InvalidArgumentError(
        absl::StrCat("Ekf::UpdateGps: non-finite GPS measurement at t = ", gps.time));
  }
  Eigen::Matrix<double, 6, 1> nu;
  nu << gps.position_o - p_o_, gps.velocity_o - v_o_;
  Eigen::Matrix<double, 6, kEkfStates> h = Eigen::Matrix<double, 6, kEkfStates>::Zero();
  h.block<3, 3>(0, kP).setIdentity();
  h.block<3, 3>(3, kV).setIdentity();
  const EkfConfig& c = config_;
  Eigen::Matrix<double, 6, 1> sigma;
  sigma << c.gps_position_horizontal, c.gps_position_horizontal, c.gps_position_vertical,
      c.gps_velocity_horizontal, c.gps_velocity_horizontal, c.gps_velocity_vertical;
  const Eigen::Matrix<double, 6, 6> r = sigma.cwiseAbs2().asDiagonal();
  return Update<6>(nu, h, r, c.gps_gate);
}

absl::StatusOr<EkfUpdateResult> Ekf::UpdateBaro(const BaroMeasurement& baro) {
  if (!std::isfinite(baro.altitude)) {
    return absl::InvalidArgumentError(
        absl::StrCat("Ekf::UpdateBaro: non-finite altitude at t = ", baro.time));
  }
  Eigen::Matrix<double, 1, 1> nu;
  nu(0) = baro.altitude - (-p_o_.z());
  Eigen::Matrix<double, 1, kEkfStates> h = Eigen::Matrix<double, 1, kEkfStates>::Zero();
  h(0, kP + 2) = -1.0;
  Eigen::Matrix<double, 1, 1> r;
  r(0, 0) = config_.baro_noise * config_.baro_noise;
  return Update<1>(nu, h, r, config_.baro_gate);
}

NavigationEstimate Ekf::Estimate() const {
  NavigationEstimate e;
  e.time = time_;
  e.position_o = p_o_;
  e.velocity_o = v_o_;
  e.q_ob = q_ob_;
  e.gyro_bias = b_g_;
  e.accel_bias = b_a_;
  e.omega_b = have_imu_ ? Vec3(last_imu_.gyro - b_g_) : Vec3::Zero();
  e.altitude = -p_o_.z();
  const aircraft::ReducedState x =
      aircraft::ReducedStateOf(e.altitude, v_o_, q_ob_.toRotationMatrix(), 0.0);
  e.ground_speed = x.v_k;
  e.gamma_k = x.gamma_k;
  e.chi_k = x.chi_k;
  e.alpha_k = x.alpha_k;
  e.beta_k = x.beta_k;
  e.mu_k = x.mu_k;
  e.covariance = p_;
  return e;
}

EkfVector Ekf::ErrorTo(const Vec3& position_o, const Vec3& velocity_o,
                       const Eigen::Quaterniond& q_ob, const Vec3& accel_bias,
                       const Vec3& gyro_bias) const {
  EkfVector dx;
  const Eigen::AngleAxisd rot(q_ob_.conjugate() * q_ob.normalized());
  dx << position_o - p_o_, velocity_o - v_o_, rot.angle() * rot.axis(), accel_bias - b_a_,
      gyro_bias - b_g_;
  return dx;
}

}  // namespace viab::sim
