#include "solver/rollout.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "solver/name_table.h"

namespace viab {
namespace {

constexpr NameTable<WindKind, 4> kWindKinds{{{WindKind::kAdversary, "adversary"},
                                             {WindKind::kHeldVertex, "vertex"},
                                             {WindKind::kRandomVertices, "random"},
                                             {WindKind::kNone, "none"}}};

// One RK4 step of dt with u and v held.
void Rk4(const Dynamics& model, std::vector<double>& x, absl::Span<const double> u,
         absl::Span<const double> v, double dt, std::vector<double> (&k)[4],
         std::vector<double>& y) {
  const size_t n = x.size();
  model.Evaluate(x, u, v, absl::MakeSpan(k[0]));
  for (size_t i = 0; i < n; ++i) y[i] = x[i] + 0.5 * dt * k[0][i];
  model.Evaluate(y, u, v, absl::MakeSpan(k[1]));
  for (size_t i = 0; i < n; ++i) y[i] = x[i] + 0.5 * dt * k[1][i];
  model.Evaluate(y, u, v, absl::MakeSpan(k[2]));
  for (size_t i = 0; i < n; ++i) y[i] = x[i] + dt * k[2][i];
  model.Evaluate(y, u, v, absl::MakeSpan(k[3]));
  for (size_t i = 0; i < n; ++i) {
    x[i] += dt / 6 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
  }
}

}  // namespace

absl::StatusOr<WindKind> ParseWindKind(absl::string_view text) {
  return kWindKinds.Parse(text, "wind");
}

std::string WindKindName(WindKind kind) { return kWindKinds.Name(kind); }

double DecisionInterval(const Kernel& kernel, const FeedbackPolicy& policy, double tau) {
  return policy.rule == FeedbackRule::kCertified ? kernel.stats.delta_min : tau;
}

std::string ExitFaceName(const Kernel& kernel, const RolloutExit& exit) {
  if (!exit.left || exit.axis < 0 || exit.axis >= kernel.grid.dims()) return "";
  return absl::StrCat(kernel.grid.axis(exit.axis).name, exit.upper ? " upper" : " lower");
}

absl::StatusOr<Rollout> Fly(const Kernel& kernel, const Dynamics& model,
                            absl::Span<const double> x0, const RolloutOptions& o) {
  const Grid& grid = kernel.grid;
  const int n = grid.dims();
  if (static_cast<int>(x0.size()) != n || static_cast<int>(model.states().size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("start: kernel has ", n, " states, got ", x0.size()));
  }
  for (int i = 0; i < n; ++i) {
    const GridAxis& a = grid.axis(i);
    if (!std::isfinite(x0[i])) {
      return absl::InvalidArgumentError(absl::StrCat("start[", i, "] (", a.name, "): not finite"));
    }
    if (a.boundary == Boundary::kNotViable && (x0[i] < a.lower || x0[i] > a.upper)) {
      return absl::InvalidArgumentError(absl::StrCat("start[", i, "] (", a.name, "): ", x0[i],
                                                     " is outside the box [", a.lower, ", ",
                                                     a.upper, "]"));
    }
  }
  if (!(o.horizon > 0) || !std::isfinite(o.horizon)) {
    return absl::InvalidArgumentError(absl::StrCat("horizon_s: must be > 0, got ", o.horizon));
  }
  if (!(o.max_step > 0) || !std::isfinite(o.max_step)) {
    return absl::InvalidArgumentError(absl::StrCat("max_step_s: must be > 0, got ", o.max_step));
  }
  const double tau = DecisionInterval(kernel, o.policy, o.tau);
  if (!(tau > 0) || !std::isfinite(tau)) {
    return absl::InvalidArgumentError(
        o.policy.rule == FeedbackRule::kCertified
            ? absl::StrCat("policy.rule certified: the kernel's delta is ", tau, " s")
            : absl::StrCat("tau_s: must be > 0, got ", tau));
  }
  RETURN_IF_ERROR(ValidateFeedbackPolicy(o.policy, model));
  const CandidateSet& Q = kernel.disturbances;
  const size_t nv = model.disturbances().size();
  if (Q.components() != static_cast<int>(nv)) {
    return absl::InvalidArgumentError(
        absl::StrCat("disturbances: model has ", nv, ", the kernel's candidates ", Q.components()));
  }
  if (o.wind.kind == WindKind::kHeldVertex && (o.wind.vertex < 0 || o.wind.vertex >= Q.size())) {
    return absl::InvalidArgumentError(
        absl::StrCat("wind.vertex: must be in [0, ", Q.size(), "), got ", o.wind.vertex));
  }
  if (o.wind.kind == WindKind::kRandomVertices &&
      (!(o.wind.mean_hold > 0) || !std::isfinite(o.wind.mean_hold))) {
    return absl::InvalidArgumentError(
        absl::StrCat("wind.mean_hold_s: must be > 0, got ", o.wind.mean_hold));
  }
  const int64_t decisions = static_cast<int64_t>(std::ceil(o.horizon / tau - 1e-9));
  const int substeps = static_cast<int>(std::max(1.0, std::ceil(tau / o.max_step - 1e-9)));
  if (o.max_steps > 0 && (static_cast<double>(decisions) * substeps > o.max_steps)) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "horizon_s / tau_s x substeps: the flight needs ",
        static_cast<double>(decisions) * substeps, " RK4 steps, at most ", o.max_steps));
  }

  Rollout r;
  r.tau = tau;
  std::vector<double> x(x0.begin(), x0.end()), prev(n), y(n), k[4];
  for (auto& ki : k) ki.resize(n);
  std::vector<double> wind(nv);
  std::mt19937_64 rng(o.wind.seed);
  std::exponential_distribution<double> hold(1.0 / std::max(o.wind.mean_hold, 1e-300));
  std::uniform_int_distribution<int64_t> pick(0, std::max<int64_t>(Q.size() - 1, 0));
  double next_switch = std::numeric_limits<double>::infinity();
  switch (o.wind.kind) {
    case WindKind::kHeldVertex:
      Q.Combination(o.wind.vertex, absl::MakeSpan(wind));
      break;
    case WindKind::kRandomVertices:
      Q.Combination(pick(rng), absl::MakeSpan(wind));
      next_switch = hold(rng);
      break;
    case WindKind::kNone:
      for (size_t j = 0; j < nv; ++j) wind[j] = 0.5 * (Q.lower(j) + Q.upper(j));
      break;
    case WindKind::kAdversary:
      break;  // each decision's eq. (13)
  }
  // Periodic axes back into their range (the record's; V wraps them anyway).
  auto wrap = [&] {
    for (int i = 0; i < n; ++i) {
      const GridAxis& a = grid.axis(i);
      if (a.boundary != Boundary::kPeriodic) continue;
      const double w = a.upper - a.lower;
      x[i] = a.lower + std::fmod(std::fmod(x[i] - a.lower, w) + w, w);
    }
  };
  FeedbackPolicy policy = o.policy;
  double t = 0;
  for (int64_t d = 0; d < decisions; ++d) {
    wrap();
    if (o.cancelled && o.cancelled()) {
      return absl::CancelledError(absl::StrCat("rollout cancelled at t = ", t, " s"));
    }
    ASSIGN_OR_RETURN(FeedbackResult fb,
                     ComputeFeedback(kernel, model, x, tau, nullptr, nullptr, &policy));
    policy.overriding = fb.overriding;
    if (o.wind.kind == WindKind::kAdversary) wind = fb.v;
    ++r.decisions;
    if (o.record) r.samples.push_back({t, x, fb.u, wind, fb.value});
    // The last interval ends at the horizon.
    const double span = std::min(tau, o.horizon - t);
    const double dt = span / substeps;
    for (int s = 0; s < substeps && !r.exit.left; ++s) {
      if (t >= next_switch) {
        Q.Combination(pick(rng), absl::MakeSpan(wind));
        next_switch += hold(rng);
      }
      prev = x;
      Rk4(model, x, fb.u, wind, dt, k, y);
      ++r.steps;
      // The first face crossed within the step (linear within it).
      double first = 2;
      for (int i = 0; i < n; ++i) {
        const GridAxis& a = grid.axis(i);
        if (!std::isfinite(x[i])) {
          return absl::InternalError(absl::StrCat(
              "rollout: ", a.name, " is not finite at t = ", t + dt, " s (the model diverged)"));
        }
        if (a.boundary != Boundary::kNotViable) continue;
        const bool up = x[i] > a.upper;
        if (!up && x[i] >= a.lower) continue;
        const double bound = up ? a.upper : a.lower;
        const double frac =
            x[i] != prev[i] ? std::clamp((bound - prev[i]) / (x[i] - prev[i]), 0.0, 1.0) : 1.0;
        if (frac < first) {
          first = frac;
          r.exit = {true, t + frac * dt, i, up};
        }
      }
      t = r.exit.left ? r.exit.time : t + dt;
    }
    if (r.exit.left) break;
  }
  wrap();
  r.final_state = x;
  r.final_time = r.exit.left ? r.exit.time : o.horizon;
  r.final_value = kernel.Value(x);
  if (o.record) {
    r.samples.push_back({r.final_time, x,
                         r.samples.empty() ? std::vector<double>() : r.samples.back().command, wind,
                         r.final_value});
  }
  return r;
}

}  // namespace viab
