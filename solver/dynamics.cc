#include "solver/dynamics.h"

#include <cmath>
#include <random>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/echo.h"

namespace viab {

Structure Structure::Dense(int n, int np, int nq) {
  Structure s;
  s.control.assign(n, std::vector<bool>(np, true));
  s.disturbance.assign(n, std::vector<bool>(nq, true));
  s.state.assign(n, true);
  return s;
}

absl::Status ModelRegistry::Register(ModelEntry entry) {
  if (entry.name.empty()) return absl::InvalidArgumentError("model: a name is required");
  if (entries_.count(entry.name) != 0) {
    return absl::AlreadyExistsError(
        absl::StrCat("model '", entry.name, "': already registered (two models, one name)"));
  }
  std::string name = entry.name;
  entries_.emplace(std::move(name), std::move(entry));
  return absl::OkStatus();
}

const ModelEntry* ModelRegistry::Find(const std::string& name) const {
  auto it = entries_.find(name);
  return it == entries_.end() ? nullptr : &it->second;
}

absl::StatusOr<std::unique_ptr<Dynamics>> ModelRegistry::Create(const std::string& name,
                                                                const Parameters& params) const {
  const ModelEntry* entry = Find(name);
  if (entry == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("model: unknown model '", base::Echo(name),
                     "'; registered: ", absl::StrJoin(Names(), ", ")));
  }
  return entry->factory(params);
}

std::vector<std::string> ModelRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& [name, entry] : entries_) names.push_back(name);
  return names;
}

absl::StatusOr<Parameters> MergeParameters(const std::string& model, const Parameters& defaults,
                                           const Parameters& given) {
  Parameters merged = defaults;
  for (const auto& [key, value] : given) {
    if (defaults.count(key) == 0) {
      std::vector<std::string> known;
      for (const auto& [k, v] : defaults) known.push_back(k);
      return absl::InvalidArgumentError(
          absl::StrCat("parameters: model '", model, "' has no parameter '", base::Echo(key),
                       "' (known: ", absl::StrJoin(known, ", "), ")"));
    }
    if (!std::isfinite(value)) {
      return absl::InvalidArgumentError(
          absl::StrCat("parameters.", key, ": must be finite, got ", value));
    }
    merged[key] = value;
  }
  return merged;
}

absl::Status CheckStructure(const Dynamics& model, absl::Span<const double> x_lower,
                            absl::Span<const double> x_upper, absl::Span<const double> u_lower,
                            absl::Span<const double> u_upper, absl::Span<const double> v_lower,
                            absl::Span<const double> v_upper, int samples) {
  const int n = static_cast<int>(model.states().size());
  const int np = static_cast<int>(model.controls().size());
  const int nq = static_cast<int>(model.disturbances().size());
  const Structure s = model.structure();
  std::mt19937_64 rng(12345);
  auto draw = [&rng](absl::Span<const double> lo, absl::Span<const double> hi,
                     std::vector<double>& out) {
    out.resize(lo.size());
    for (size_t i = 0; i < lo.size(); ++i) {
      out[i] = std::uniform_real_distribution<double>(lo[i], hi[i])(rng);
    }
  };
  std::vector<double> x, u, v, x2, u2, v2, f(n), f2(n);
  auto differs = [&](int i) {
    const double scale = 1.0 + std::abs(f[i]);
    return std::abs(f[i] - f2[i]) > 1e-9 * scale;
  };
  for (int k = 0; k < samples; ++k) {
    draw(x_lower, x_upper, x);
    draw(u_lower, u_upper, u);
    draw(v_lower, v_upper, v);
    model.Evaluate(x, u, v, absl::MakeSpan(f));
    for (int j = 0; j < np; ++j) {
      u2 = u;
      u2[j] = std::uniform_real_distribution<double>(u_lower[j], u_upper[j])(rng);
      model.Evaluate(x, u2, v, absl::MakeSpan(f2));
      for (int i = 0; i < n; ++i) {
        if (!s.control[i][j] && differs(i)) {
          return absl::InternalError(absl::StrCat("structure: f_", i, " (", model.states()[i].name,
                                                  ") depends on control ", model.controls()[j].name,
                                                  " but is declared independent of it"));
        }
      }
    }
    for (int j = 0; j < nq; ++j) {
      v2 = v;
      v2[j] = std::uniform_real_distribution<double>(v_lower[j], v_upper[j])(rng);
      model.Evaluate(x, u, v2, absl::MakeSpan(f2));
      for (int i = 0; i < n; ++i) {
        if (!s.disturbance[i][j] && differs(i)) {
          return absl::InternalError(absl::StrCat(
              "structure: f_", i, " (", model.states()[i].name, ") depends on disturbance ",
              model.disturbances()[j].name, " but is declared independent of it"));
        }
      }
    }
    for (int j = 0; j < n; ++j) {
      if (s.state[j]) continue;
      x2 = x;
      x2[j] = std::uniform_real_distribution<double>(x_lower[j], x_upper[j])(rng);
      model.Evaluate(x2, u, v, absl::MakeSpan(f2));
      for (int i = 0; i < n; ++i) {
        if (differs(i)) {
          return absl::InternalError(absl::StrCat("structure: f_", i, " (", model.states()[i].name,
                                                  ") depends on state ", model.states()[j].name,
                                                  " but f is declared independent of it"));
        }
      }
    }
  }
  return absl::OkStatus();
}

void Dynamics::EvaluateTable(absl::Span<const double> x, absl::Span<const double> control_rows,
                             absl::Span<const double> disturbance_rows,
                             absl::Span<double> out) const {
  const size_t n = states().size(), nu = controls().size(), nv = disturbances().size();
  const size_t na = nu > 0 ? control_rows.size() / nu : 1;
  const size_t nb = nv > 0 ? disturbance_rows.size() / nv : 1;
  for (size_t a = 0; a < na; ++a) {
    for (size_t b = 0; b < nb; ++b) {
      Evaluate(x, control_rows.subspan(a * nu, nu), disturbance_rows.subspan(b * nv, nv),
               out.subspan((a * nb + b) * n, n));
    }
  }
}

absl::Status CheckEvaluateTable(const Dynamics& model, const BoundsBox& box, int samples,
                                int pairs) {
  const size_t n = model.states().size(), nu = model.controls().size(),
               nv = model.disturbances().size();
  std::mt19937_64 rng(777);
  auto draw = [&rng](const std::vector<double>& lo, const std::vector<double>& hi, int rows) {
    std::vector<double> out;
    for (int r = 0; r < rows; ++r) {
      for (size_t i = 0; i < lo.size(); ++i) {
        out.push_back(std::uniform_real_distribution<double>(lo[i], hi[i])(rng));
      }
    }
    return out;
  };
  std::vector<double> table(pairs * pairs * n), f(n);
  for (int k = 0; k < samples; ++k) {
    const std::vector<double> x = draw(box.x_lower, box.x_upper, 1);
    const std::vector<double> u = draw(box.u_lower, box.u_upper, pairs);
    const std::vector<double> v = draw(box.v_lower, box.v_upper, pairs);
    model.EvaluateTable(x, u, v, absl::MakeSpan(table));
    for (int a = 0; a < pairs; ++a) {
      for (int b = 0; b < pairs; ++b) {
        model.Evaluate(x, absl::MakeConstSpan(u).subspan(a * nu, nu),
                       absl::MakeConstSpan(v).subspan(b * nv, nv), absl::MakeSpan(f));
        for (size_t i = 0; i < n; ++i) {
          const double t = table[(a * pairs + b) * n + i];
          if (!(t == f[i]) && !(std::isnan(t) && std::isnan(f[i]))) {
            return absl::InternalError(
                absl::StrCat("EvaluateTable: f_", i, " (", model.states()[i].name, ") of pair (", a,
                             ", ", b, ") at sample ", k, " is ", t, ", Evaluate gives ", f[i]));
          }
        }
      }
    }
  }
  return absl::OkStatus();
}

absl::Status CheckLinearLags(const Dynamics& model, const BoundsBox& box, int samples) {
  const int n = static_cast<int>(model.states().size());
  std::mt19937_64 rng(4242);
  auto draw = [&rng](const std::vector<double>& lo, const std::vector<double>& hi) {
    std::vector<double> out(lo.size());
    for (size_t i = 0; i < lo.size(); ++i) {
      out[i] = std::uniform_real_distribution<double>(lo[i], hi[i])(rng);
    }
    return out;
  };
  std::vector<double> f(n);
  for (int k = 0; k < samples; ++k) {
    std::vector<double> x = draw(box.x_lower, box.x_upper);
    const std::vector<double> u = draw(box.u_lower, box.u_upper);
    const std::vector<double> v = draw(box.v_lower, box.v_upper);
    model.Evaluate(x, u, v, absl::MakeSpan(f));
    for (int i = 0; i < n; ++i) {
      double rate = 0;
      const int j = model.LinearLag(i, x, &rate);
      if (j < 0) continue;
      const std::string name = model.states()[i].name;
      if (!(rate > 0)) {
        return absl::InternalError(absl::StrCat("lag ", name, ": rate ", rate, " is not positive"));
      }
      const double want = rate * (u[j] - x[i]);
      if (std::abs(f[i] - want) > 1e-9 * (1.0 + std::abs(want))) {
        return absl::InternalError(
            absl::StrCat("lag ", name, ": f = ", f[i], ", K (u - x) = ", want, " at sample ", k));
      }
      std::vector<double> moved = x;
      moved[i] = std::uniform_real_distribution<double>(box.x_lower[i], box.x_upper[i])(rng);
      double again = 0;
      model.LinearLag(i, moved, &again);
      if (std::abs(again - rate) > 1e-12 * rate) {
        return absl::InternalError(absl::StrCat("lag ", name, ": its rate depends on ", name));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace viab
