#include "solver/bounds.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "absl/strings/str_cat.h"

namespace viab {
namespace {

DynamicsBounds Zero(int n, int np, int nq) {
  DynamicsBounds b;
  b.speed.assign(n, 0.0);
  b.state.assign(n, std::vector<double>(n, 0.0));
  b.control.assign(n, std::vector<double>(np, 0.0));
  b.disturbance.assign(n, std::vector<double>(nq, 0.0));
  b.disturbance_curvature.assign(n, std::vector<double>(nq, 0.0));
  return b;
}

// Central differences along each component z_j of one argument (`which`: 0 x, 1 u, 2 v),
// folded into `into[i][j]` as maxima: with `f` (f at the point) null, the largest |df_i / dz_j|
// (step 1e-4 of z_j's range); with it, the largest |d^2 f_i / dz_j^2| (step 1e-3: the second
// difference divides rounding by the step squared).
void FoldDifferences(const Dynamics& model, std::vector<double> x, std::vector<double> u,
                     std::vector<double> v, int which, const std::vector<double>& lo,
                     const std::vector<double>& hi, const std::vector<double>* f,
                     std::vector<std::vector<double>>& into) {
  const int n = static_cast<int>(x.size());
  std::vector<double> fp(n), fm(n);
  std::vector<double>& z = which == 0 ? x : which == 1 ? u : v;
  for (size_t j = 0; j < z.size(); ++j) {
    const double step = (f == nullptr ? 1e-4 : 1e-3) * (hi[j] - lo[j]);
    if (!(step > 0)) continue;
    const double z0 = z[j];
    z[j] = z0 + step;
    model.Evaluate(x, u, v, absl::MakeSpan(fp));
    z[j] = z0 - step;
    model.Evaluate(x, u, v, absl::MakeSpan(fm));
    z[j] = z0;
    for (int i = 0; i < n; ++i) {
      const double d = f == nullptr ? (fp[i] - fm[i]) / (2 * step)
                                    : (fp[i] - 2 * (*f)[i] + fm[i]) / (step * step);
      into[i][j] = std::max(into[i][j], std::abs(d));
    }
  }
}

}  // namespace

BoundsBox BoxOf(const Grid& grid, const CandidateSet& controls, const CandidateSet& disturbances) {
  BoundsBox box;
  for (const GridAxis& a : grid.axes()) {
    box.x_lower.push_back(a.lower);
    box.x_upper.push_back(a.upper);
  }
  for (int j = 0; j < controls.components(); ++j) {
    box.u_lower.push_back(controls.lower(j));
    box.u_upper.push_back(controls.upper(j));
  }
  for (int k = 0; k < disturbances.components(); ++k) {
    box.v_lower.push_back(disturbances.lower(k));
    box.v_upper.push_back(disturbances.upper(k));
  }
  return box;
}

DynamicsBounds SampleBounds(const Dynamics& model, const BoundsBox& box, int samples,
                            uint64_t seed) {
  const int n = static_cast<int>(box.x_lower.size());
  const int np = static_cast<int>(box.u_lower.size());
  const int nq = static_cast<int>(box.v_lower.size());
  DynamicsBounds b = Zero(n, np, nq);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  // Half of the samples put the inputs at vertices of their boxes, where f affine in them
  // takes its extremes. The states: a quarter at the box's corners and a quarter on its
  // faces, where |f| and its derivatives of the aircraft peak (high alpha, high V), the rest
  // inside.
  enum Where { kInside, kVertex, kFace };
  auto draw = [&](const std::vector<double>& lo, const std::vector<double>& hi, Where where) {
    std::vector<double> out(lo.size());
    const size_t face = lo.empty() ? 0 : static_cast<size_t>(unit(rng) * lo.size()) % lo.size();
    for (size_t i = 0; i < lo.size(); ++i) {
      const bool at_end = where == kVertex || (where == kFace && i == face);
      const double t = at_end ? (unit(rng) < 0.5 ? 0.0 : 1.0) : unit(rng);
      out[i] = lo[i] + t * (hi[i] - lo[i]);
    }
    return out;
  };
  std::vector<double> f(n);
  for (int s = 0; s < samples; ++s) {
    const Where inputs = s % 2 == 0 ? kVertex : kInside;
    const Where state = s % 4 == 1 ? kVertex : s % 4 == 3 ? kFace : kInside;
    const std::vector<double> x = draw(box.x_lower, box.x_upper, state);
    const std::vector<double> u = draw(box.u_lower, box.u_upper, inputs);
    const std::vector<double> v = draw(box.v_lower, box.v_upper, inputs);
    model.Evaluate(x, u, v, absl::MakeSpan(f));
    for (int i = 0; i < n; ++i) b.speed[i] = std::max(b.speed[i], std::abs(f[i]));
    FoldDifferences(model, x, u, v, 0, box.x_lower, box.x_upper, nullptr, b.state);
    FoldDifferences(model, x, u, v, 1, box.u_lower, box.u_upper, nullptr, b.control);
    FoldDifferences(model, x, u, v, 2, box.v_lower, box.v_upper, nullptr, b.disturbance);
    if (!model.affine_in_disturbances()) {
      FoldDifferences(model, x, u, v, 2, box.v_lower, box.v_upper, &f, b.disturbance_curvature);
    }
  }
  return b;
}

ResolvedBounds ResolveBounds(const Dynamics& model, const BoundsBox& box, int samples,
                             uint64_t seed) {
  ResolvedBounds r;
  if (model.DeclaredBounds(box, &r.bounds)) {
    r.source = "declared";
    return r;
  }
  r.bounds = SampleBounds(model, box, samples, seed);
  auto scale = [](std::vector<double>& row) {
    for (double& x : row) x *= kBoundsSafetyFactor;
  };
  scale(r.bounds.speed);
  for (auto* m : {&r.bounds.state, &r.bounds.control, &r.bounds.disturbance,
                  &r.bounds.disturbance_curvature}) {
    for (auto& row : *m) scale(row);
  }
  r.source = "estimated";
  return r;
}

absl::Status CheckDeclaredBounds(const Dynamics& model, const BoundsBox& box, int samples) {
  DynamicsBounds declared;
  if (!model.DeclaredBounds(box, &declared)) {
    return absl::FailedPreconditionError("bounds: the model declares none");
  }
  const DynamicsBounds seen = SampleBounds(model, box, samples);
  const auto& names = model.states();
  // Central differences of an affine f are exact up to rounding.
  auto above = [](double declared, double seen) { return declared >= seen * (1 - 1e-6) - 1e-9; };
  for (size_t i = 0; i < seen.speed.size(); ++i) {
    if (!above(declared.speed[i], seen.speed[i])) {
      return absl::InternalError(absl::StrCat("bounds: |f_", names[i].name, "| reaches ",
                                              seen.speed[i], ", declared ", declared.speed[i]));
    }
    struct M {
      const char* what;
      const std::vector<std::vector<double>>& d;
      const std::vector<std::vector<double>>& s;
    };
    for (const M& m :
         {M{"state", declared.state, seen.state}, M{"control", declared.control, seen.control},
          M{"disturbance", declared.disturbance, seen.disturbance}}) {
      for (size_t j = 0; j < m.s[i].size(); ++j) {
        if (!above(m.d[i][j], m.s[i][j])) {
          return absl::InternalError(absl::StrCat("bounds: d f_", names[i].name, " / d ", m.what,
                                                  " ", j, " reaches ", m.s[i][j], ", declared ",
                                                  m.d[i][j]));
        }
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace viab
