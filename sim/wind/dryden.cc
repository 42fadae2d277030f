#include "sim/wind/dryden.h"

#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "base/status_macros.h"
#include "sim/aircraft/eigen.h"

namespace viab::sim {
namespace {

// A factor F with F F' = m for a symmetric positive semi-definite 2x2 m. Cholesky where m is
// numerically positive definite; for very small dt Q_d becomes nearly singular (its entries
// scale as dt, dt^2, dt^3), so fall back to the symmetric square root, which tolerates that.
Eigen::Matrix2d Factor(const Eigen::Matrix2d& m) {
  Eigen::LLT<Eigen::Matrix2d> llt(m);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(m);
  const Eigen::Vector2d root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * root.asDiagonal();
}

}  // namespace

absl::StatusOr<DrydenScaleLengths> DrydenScaleLengthsForAltitude(double altitude) {
  if (!std::isfinite(altitude)) {
    return absl::InvalidArgumentError("Dryden: altitude must be finite");
  }
  if (altitude < kDrydenMinAltitude) {
    return absl::UnimplementedError(
        "Dryden: altitude " + std::to_string(altitude) +
        " m is below 2000 ft (609.6 m); only the medium/high-altitude model is implemented");
  }
  return DrydenScaleLengths{kDrydenLengthU, kDrydenLengthVW, kDrydenLengthVW};
}

absl::StatusOr<DrydenTurbulence> DrydenTurbulence::Create(const DrydenConfig& config) {
  if (!std::isfinite(config.airspeed) || config.airspeed <= 0.0) {
    return absl::InvalidArgumentError("Dryden: airspeed must be finite and > 0, got " +
                                      std::to_string(config.airspeed));
  }
  if (!std::isfinite(config.dt) || config.dt <= 0.0) {
    return absl::InvalidArgumentError("Dryden: dt must be finite and > 0, got " +
                                      std::to_string(config.dt));
  }
  if (!std::isfinite(config.sigma) || config.sigma < 0.0) {
    return absl::InvalidArgumentError("Dryden: sigma must be finite and >= 0, got " +
                                      std::to_string(config.sigma));
  }
  ASSIGN_OR_RETURN(DrydenScaleLengths lengths, DrydenScaleLengthsForAltitude(config.altitude));

  DrydenTurbulence turbulence(config, lengths);
  const double a = std::exp(-config.airspeed * config.dt / lengths.l_u);
  turbulence.a_u_ = a;
  // 1 - a^2 via expm1 keeps the noise gain accurate when V dt / L_u is tiny.
  turbulence.b_u_ =
      config.sigma * std::sqrt(-std::expm1(-2.0 * config.airspeed * config.dt / lengths.l_u));

  ASSIGN_OR_RETURN(SecondOrderChannel v,
                   MakeSecondOrderChannel(config.sigma, lengths.l_v, config.airspeed, config.dt));
  ASSIGN_OR_RETURN(SecondOrderChannel w,
                   MakeSecondOrderChannel(config.sigma, lengths.l_w, config.airspeed, config.dt));
  turbulence.v_ = v;
  turbulence.w_ = w;

  // Start every channel in its stationary distribution so that the very first samples already
  // have standard deviation sigma (a zero start would need several L/V to settle).
  turbulence.u_ = config.sigma * turbulence.Gaussian();
  for (SecondOrderChannel* ch : {&turbulence.v_, &turbulence.w_}) {
    // Two statements, not constructor arguments: argument evaluation order is unspecified.
    const double n0 = turbulence.Gaussian();
    const double n1 = turbulence.Gaussian();
    ch->x = ch->chol_p * Eigen::Vector2d(n0, n1);
  }
  return turbulence;
}

DrydenTurbulence::DrydenTurbulence(const DrydenConfig& config, const DrydenScaleLengths& lengths)
    : config_(config), lengths_(lengths), rng_(config.seed) {}

absl::StatusOr<DrydenTurbulence::SecondOrderChannel> DrydenTurbulence::MakeSecondOrderChannel(
    double sigma, double length, double airspeed, double dt) {
  // Controllable canonical form of H(s) = sigma sqrt(T) (1 + sqrt(3) T s) / (1 + T s)^2 with
  // T = L/V: dividing by T^2 gives (k + k sqrt(3) T s) / (s^2 + 2 s / T + 1 / T^2) with
  // k = sigma sqrt(T) / T^2, so A = [0 1; -1/T^2 -2/T], B = [0; 1], C = k [1, sqrt(3) T].
  const double t = length / airspeed;
  Eigen::Matrix2d a;
  a << 0.0, 1.0, -1.0 / (t * t), -2.0 / t;
  const Eigen::Vector2d b(0.0, 1.0);
  const Eigen::Matrix2d qc = b * b.transpose();  // unit-intensity white noise
  const double k = sigma * std::sqrt(t) / (t * t);

  SecondOrderChannel ch;
  ch.c << k, k * std::sqrt(3.0) * t;

  // Van Loan (1978): with M = [-A Qc; 0 A'] dt and E = e^M, Phi = E22' and Q_d = Phi E12, the
  // exact covariance of the noise integrated over one step (so no 1/dt variance scaling and no
  // dt-dependent bias in the output variance).
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.topLeftCorner<2, 2>() = -a * dt;
  m.topRightCorner<2, 2>() = qc * dt;
  m.bottomRightCorner<2, 2>() = a.transpose() * dt;
  const Eigen::Matrix4d e = m.exp();
  ch.phi = e.bottomRightCorner<2, 2>().transpose();
  Eigen::Matrix2d qd = ch.phi * e.topRightCorner<2, 2>();
  qd = 0.5 * (qd + qd.transpose());  // remove round-off asymmetry before factoring
  ch.chol_q = Factor(qd);

  // Stationary covariance from the continuous Lyapunov equation A P + P A' + Qc = 0, solved
  // through its Kronecker form (I (x) A + A (x) I) vec(P) = -vec(Qc). It is the fixed point of
  // P = Phi P Phi' + Q_d as well, which is what makes the discrete output variance exact.
  const Eigen::Matrix2d id = Eigen::Matrix2d::Identity();
  Eigen::Matrix4d kron;
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      kron.block<2, 2>(2 * i, 2 * j) = id(i, j) * a + a(i, j) * id;
    }
  }
  const Eigen::Vector4d vec_p =
      kron.fullPivLu().solve(-Eigen::Map<const Eigen::Vector4d>(qc.data()));
  Eigen::Matrix2d p = Eigen::Map<const Eigen::Matrix2d>(vec_p.data());
  p = 0.5 * (p + p.transpose());
  ch.chol_p = Factor(p);

  // Self-check of the filter algebra: the stationary output variance must be sigma^2.
  const double variance = (ch.c * p * ch.c.transpose())(0, 0);
  if (std::abs(variance - sigma * sigma) > 1e-9 * (1.0 + sigma * sigma)) {
    return absl::InternalError("Dryden: stationary variance " + std::to_string(variance) +
                               " differs from sigma^2 = " + std::to_string(sigma * sigma));
  }
  ch.x.setZero();
  return ch;
}

Eigen::Vector3d DrydenTurbulence::Step() {
  const Eigen::Vector3d out(u_, (v_.c * v_.x)(0, 0), (w_.c * w_.x)(0, 0));
  // Fixed draw order (u, v, v, w, w) keeps the sequence a pure function of the seed.
  u_ = a_u_ * u_ + b_u_ * Gaussian();
  for (SecondOrderChannel* ch : {&v_, &w_}) {
    const double n0 = Gaussian();
    const double n1 = Gaussian();
    ch->x = ch->phi * ch->x + ch->chol_q * Eigen::Vector2d(n0, n1);
  }
  return out;
}

}  // namespace viab::sim
