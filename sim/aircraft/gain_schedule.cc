#include "sim/aircraft/gain_schedule.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "sim/aircraft/linear_model.h"
#include "sim/aircraft/trim.h"

namespace viab::aircraft {
namespace {

bool Increasing(const std::vector<double>& v) {
  if (v.size() < 2) return false;
  for (size_t i = 1; i < v.size(); ++i) {
    if (!(v[i] > v[i - 1])) return false;
  }
  return true;
}

// Index i and weight t with x between v[i] and v[i+1] (clamped at the ends).
void Locate(const std::vector<double>& v, double x, int* i, double* t) {
  const int n = static_cast<int>(v.size());
  if (x <= v[0]) {
    *i = 0;
    *t = 0.0;
    return;
  }
  if (x >= v[n - 1]) {
    *i = n - 2;
    *t = 1.0;
    return;
  }
  int k = static_cast<int>(std::upper_bound(v.begin(), v.end(), x) - v.begin()) - 1;
  k = std::clamp(k, 0, n - 2);
  *i = k;
  *t = (x - v[k]) / (v[k + 1] - v[k]);
}

absl::StatusOr<GainNode> DesignNode(const Aircraft& aircraft, const GainDesign& d, double h,
                                    double v_k) {
  const TrimPoint trim = TrimLongitudinal(aircraft, h, v_k, 0.0);
  if (!trim.status.ok()) {
    return absl::Status(trim.status.code(),
                        absl::StrCat("gain schedule node: ", trim.status.message()));
  }
  GainNode node;
  node.h = h;
  node.v_k = v_k;
  node.alpha = trim.alpha;
  node.elevator = trim.elevator;
  node.delta_t = trim.delta_t;
  node.mach = trim.mach;

  const Geometry& g = aircraft.geometry;
  const double qs = trim.dynamic_pressure * g.wing_area;
  const Mat3 scale = Vec3(qs * g.span, qs * g.chord, qs * g.span).asDiagonal();
  const Mat3 b = scale * MomentControlDerivatives(trim.alpha, trim.mach);  // eq. (48)
  const Mat3 accel = InertiaTensorB(aircraft.mass).ldlt().solve(b);        // J^-1 B
  const SurfaceLimits& lim = aircraft.limits;
  const Vec3 travel(lim.aileron_max,
                    std::min(lim.elevator_max - trim.elevator, trim.elevator - lim.elevator_min),
                    lim.rudder_max);
  // The attitude change each pair is designed for: p/mu and q/alpha the kernel's wind step,
  // r/beta the directional design wind (GainDesign).
  const Vec3 e(std::atan(d.design_wind / v_k), std::atan(d.design_wind / v_k),
               std::atan(d.directional_design_wind / v_k));
  const double cap = d.actuator_bandwidth / d.actuator_separation;
  double k[3];
  for (int i = 0; i < 3; ++i) {
    node.omega_dot_max(i) = std::abs(accel(i, i)) * travel(i) * d.authority_fraction;
    k[i] = std::min(std::sqrt(d.time_scale_separation * node.omega_dot_max(i) / e(i)), cap);
  }
  node.gains.k_p = k[0];
  node.gains.k_q = k[1];
  node.gains.k_r = k[2];
  node.gains.k_mu = k[0] / d.time_scale_separation;
  node.gains.k_alpha = k[1] / d.time_scale_separation;
  node.gains.k_beta = k[2] / d.time_scale_separation;

  // Bare-airframe modes, for the record.
  const absl::StatusOr<Modes> modes = IdentifyModes(LinearizeAircraft(
      aircraft, Isa(h), TrimmedState(trim, h, v_k), trim.delta_t, TrimmedSurfaces(trim)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  node.short_period_re = modes.ok() ? modes->short_period.real() : nan;
  node.short_period_im = modes.ok() ? modes->short_period.imag() : nan;
  node.roll_mode = modes.ok() ? modes->roll : nan;
  return node;
}

}  // namespace

absl::StatusOr<GainSchedule> GainSchedule::Build(const Aircraft& aircraft,
                                                 const GainDesign& design) {
  if (!Increasing(design.altitudes) || !Increasing(design.speeds)) {
    return absl::InvalidArgumentError(
        "gain schedule: altitudes and speeds need >= 2 strictly increasing values");
  }
  if (!(design.time_scale_separation > 0 && design.actuator_bandwidth > 0 &&
        design.actuator_separation > 0 && design.design_wind > 0 &&
        design.directional_design_wind > 0 && design.authority_fraction > 0)) {
    return absl::InvalidArgumentError("gain schedule: design parameters must be positive");
  }
  GainSchedule out;
  out.altitudes_ = design.altitudes;
  out.speeds_ = design.speeds;
  for (double h : design.altitudes) {
    for (double v : design.speeds) {
      ASSIGN_OR_RETURN(GainNode node, DesignNode(aircraft, design, h, v));
      out.nodes_.push_back(node);
    }
  }
  return out;
}

ReferenceGains GainSchedule::At(double h, double v_k) const {
  int i, j;
  double s, t;
  Locate(altitudes_, h, &i, &s);
  Locate(speeds_, v_k, &j, &t);
  const ReferenceGains& g00 = node(i, j).gains;
  const ReferenceGains& g01 = node(i, j + 1).gains;
  const ReferenceGains& g10 = node(i + 1, j).gains;
  const ReferenceGains& g11 = node(i + 1, j + 1).gains;
  auto mix = [s, t](double a00, double a01, double a10, double a11) {
    return (1 - s) * ((1 - t) * a00 + t * a01) + s * ((1 - t) * a10 + t * a11);
  };
  ReferenceGains g;
  g.k_alpha = mix(g00.k_alpha, g01.k_alpha, g10.k_alpha, g11.k_alpha);
  g.k_beta = mix(g00.k_beta, g01.k_beta, g10.k_beta, g11.k_beta);
  g.k_mu = mix(g00.k_mu, g01.k_mu, g10.k_mu, g11.k_mu);
  g.k_p = mix(g00.k_p, g01.k_p, g10.k_p, g11.k_p);
  g.k_q = mix(g00.k_q, g01.k_q, g10.k_q, g11.k_q);
  g.k_r = mix(g00.k_r, g01.k_r, g10.k_r, g11.k_r);
  return g;
}

std::string GainSchedule::ToCsv() const {
  std::string out =
      "h_m,v_k_mps,k_alpha,k_beta,k_mu,k_p,k_q,k_r,alpha_deg,elevator_deg,delta_t_pct,mach,"
      "pdot_max,qdot_max,rdot_max,short_period_re,short_period_im,roll_mode\n";
  for (const GainNode& n : nodes_) {
    absl::StrAppendFormat(&out,
                          "%.1f,%.2f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.4f,%.4f,%.3f,%.4f,%.5f,%.5f,"
                          "%.5f,%.5f,%.5f,%.5f\n",
                          n.h, n.v_k, n.gains.k_alpha, n.gains.k_beta, n.gains.k_mu, n.gains.k_p,
                          n.gains.k_q, n.gains.k_r, n.alpha * kRadToDeg, n.elevator * kRadToDeg,
                          100 * n.delta_t, n.mach, n.omega_dot_max(0), n.omega_dot_max(1),
                          n.omega_dot_max(2), n.short_period_re, n.short_period_im, n.roll_mode);
  }
  return out;
}

absl::Status GainSchedule::WriteCsv(const std::string& path) const {
  return base::WriteFileAtomically(path, ToCsv());
}

}  // namespace viab::aircraft
