#include "sim/reduced/sub_games.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace viab {
namespace {

// The 7-state model's indices (reduced_model.h).
enum State { kH = 0, kVk, kGamma, kChi, kAlpha, kMu, kDeltaT, kFullStates };
enum Control { kAlphaC = 0, kBetaC, kMuC, kDeltaTC, kFullControls };
constexpr int kWind = 3;

bool Contains(const std::vector<int>& v, int x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

}  // namespace

const std::vector<SubGameLayout>& ReducedSubGameLayouts() {
  static const std::vector<SubGameLayout> layouts = {
      {"reduced_longitudinal",
       "the reduced aircraft's longitudinal game (h, V_K, gamma_K, alpha_K, delta_T), mu_K a "
       "coupling input",
       {kH, kVk, kGamma, kAlpha, kDeltaT},
       {kAlphaC, kDeltaTC},
       {kMu}},
      {"reduced_lateral",
       "the reduced aircraft's lateral game (chi_K, mu_K), the longitudinal states coupling inputs",
       {kChi, kMu},
       {kMuC},
       {kH, kVk, kGamma, kAlpha, kDeltaT}},
      {"reduced_fast",
       "the longitudinal game's fast part (h, gamma_K, alpha_K), V_K, mu_K, delta_T coupling "
       "inputs",
       {kH, kGamma, kAlpha},
       {kAlphaC},
       {kVk, kMu, kDeltaT}},
      {"reduced_energy",
       "the longitudinal game's energy part (V_K, delta_T), h, gamma_K, alpha_K, mu_K coupling "
       "inputs",
       {kVk, kDeltaT},
       {kDeltaTC},
       {kH, kGamma, kAlpha, kMu}},
  };
  return layouts;
}

absl::StatusOr<std::unique_ptr<ReducedSubGame>> ReducedSubGame::Create(const SubGameLayout& layout,
                                                                       const Parameters& given) {
  ASSIGN_OR_RETURN(
      Parameters p,
      MergeParameters(layout.name,
                      {{"cooperative", 0.0}, {"gain_scale", 1.0}, {"k_alpha", 0.0}, {"k_mu", 0.0}},
                      given));
  const double cooperative = p.at("cooperative");
  if (cooperative != 0.0 && cooperative != 1.0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "parameters.cooperative: 0 (adversarial coupling) or 1 (cooperative), got ", cooperative));
  }
  p.erase("cooperative");
  ASSIGN_OR_RETURN(std::unique_ptr<ReducedAircraft> full, ReducedAircraft::Create(p));
  // What the 7-state model's f depends on that the layout leaves out would be a silent
  // constant: refuse it.
  const Structure fs = full->structure();
  for (int j = 0; j < kFullStates; ++j) {
    if (Contains(layout.states, j) || Contains(layout.coupling, j)) continue;
    for (int i : layout.states) {
      if (ReducedAircraft::RateDependsOnState(i, j)) {
        return absl::InternalError(absl::StrCat(layout.name, ": ", full->states()[i].name,
                                                "'s rate depends on ", full->states()[j].name,
                                                ", neither owned nor coupled"));
      }
    }
  }
  for (int j = 0; j < kFullControls; ++j) {
    if (Contains(layout.controls, j)) continue;
    for (int i : layout.states) {
      if (fs.control[i][j]) {
        return absl::InternalError(absl::StrCat(layout.name, ": ", full->states()[i].name,
                                                "'s rate depends on ", full->controls()[j].name,
                                                ", which it does not own"));
      }
    }
  }
  return std::unique_ptr<ReducedSubGame>(
      new ReducedSubGame(layout, cooperative == 1.0, std::move(full)));
}

ReducedSubGame::ReducedSubGame(const SubGameLayout& layout, bool cooperative,
                               std::unique_ptr<ReducedAircraft> full)
    : layout_(layout), cooperative_(cooperative), full_(std::move(full)) {
  const int n = static_cast<int>(layout_.states.size());
  const int nc = static_cast<int>(layout_.controls.size());
  const int nk = static_cast<int>(layout_.coupling.size());
  for (int i : layout_.states) states_.push_back(full_->states()[i]);
  for (int j : layout_.controls) controls_.push_back(full_->controls()[j]);
  disturbances_ = full_->disturbances();
  std::vector<Variable>& coupled = cooperative_ ? controls_ : disturbances_;
  for (int j : layout_.coupling) coupled.push_back(full_->states()[j]);

  // The structure is the 7-state model's, restricted, with the coupling inputs' columns
  // from the per-rate state dependence.
  const Structure fs = full_->structure();
  structure_.control.assign(n, std::vector<bool>(controls_.size(), false));
  structure_.disturbance.assign(n, std::vector<bool>(disturbances_.size(), false));
  structure_.state.assign(n, false);
  for (int r = 0; r < n; ++r) {
    const int i = layout_.states[r];
    for (int c = 0; c < nc; ++c) structure_.control[r][c] = fs.control[i][layout_.controls[c]];
    for (int k = 0; k < kWind; ++k) structure_.disturbance[r][k] = fs.disturbance[i][k];
    for (int c = 0; c < nk; ++c) {
      const bool depends = ReducedAircraft::RateDependsOnState(i, layout_.coupling[c]);
      if (cooperative_) {
        structure_.control[r][nc + c] = depends;
      } else {
        structure_.disturbance[r][kWind + c] = depends;
      }
    }
    for (int s = 0; s < n; ++s) {
      if (ReducedAircraft::RateDependsOnState(i, layout_.states[s])) structure_.state[s] = true;
    }
  }
}

void ReducedSubGame::Evaluate(absl::Span<const double> x, absl::Span<const double> u,
                              absl::Span<const double> v, absl::Span<double> dx) const {
  // The 7-state inputs: owned states and commands from x and u, the coupling from v
  // (adversarial) or from u after the commands (cooperative); what no owned rate depends on
  // (chi_K, the commands of other games) stays 0.
  double xf[kFullStates] = {0}, uf[kFullControls] = {0}, df[kFullStates];
  const size_t nc = layout_.controls.size();
  for (size_t r = 0; r < layout_.states.size(); ++r) xf[layout_.states[r]] = x[r];
  for (size_t c = 0; c < nc; ++c) uf[layout_.controls[c]] = u[c];
  for (size_t c = 0; c < layout_.coupling.size(); ++c) {
    xf[layout_.coupling[c]] = cooperative_ ? u[nc + c] : v[kWind + c];
  }
  full_->Evaluate(absl::MakeConstSpan(xf), absl::MakeConstSpan(uf), v.subspan(0, kWind),
                  absl::MakeSpan(df));
  for (size_t r = 0; r < layout_.states.size(); ++r) dx[r] = df[layout_.states[r]];
}

void ReducedSubGame::EvaluateTable(absl::Span<const double> x,
                                   absl::Span<const double> control_rows,
                                   absl::Span<const double> disturbance_rows,
                                   absl::Span<double> out) const {
  // Cooperative: the coupling comes with u, so each pair has a 7-state point of its own.
  if (cooperative_) {
    Dynamics::EvaluateTable(x, control_rows, disturbance_rows, out);
    return;
  }
  // Adversarial: one 7-state point per disturbance row (its coupling), and the 7-state
  // model's table over every command there (its forces once per row).
  const size_t n = layout_.states.size(), nu = controls_.size(), nv = disturbances_.size();
  const size_t na = control_rows.size() / nu, nb = disturbance_rows.size() / nv;
  std::vector<double> uf(na * kFullControls, 0.0), df(na * kFullStates);
  for (size_t a = 0; a < na; ++a) {
    for (size_t c = 0; c < nu; ++c) {
      uf[a * kFullControls + layout_.controls[c]] = control_rows[a * nu + c];
    }
  }
  double xf[kFullStates] = {0};
  for (size_t r = 0; r < n; ++r) xf[layout_.states[r]] = x[r];
  for (size_t b = 0; b < nb; ++b) {
    const absl::Span<const double> v = disturbance_rows.subspan(b * nv, nv);
    for (size_t c = 0; c < layout_.coupling.size(); ++c) xf[layout_.coupling[c]] = v[kWind + c];
    full_->EvaluateTable(absl::MakeConstSpan(xf), uf, v.subspan(0, kWind), absl::MakeSpan(df));
    for (size_t a = 0; a < na; ++a) {
      for (size_t r = 0; r < n; ++r)
        out[(a * nb + b) * n + r] = df[a * kFullStates + layout_.states[r]];
    }
  }
}

int ReducedSubGame::held_state(int control) const {
  if (control < 0 || control >= static_cast<int>(layout_.controls.size())) return -1;
  const int held = full_->held_state(layout_.controls[control]);
  for (size_t r = 0; r < layout_.states.size(); ++r) {
    if (layout_.states[r] == held) return static_cast<int>(r);
  }
  return -1;
}

int ReducedSubGame::LinearLag(int state, absl::Span<const double> x, double* rate) const {
  if (state < 0 || state >= static_cast<int>(layout_.states.size())) return -1;
  double xf[kFullStates] = {0};
  bool owns_schedule[2] = {false, false};  // h, V_K
  for (size_t r = 0; r < layout_.states.size(); ++r) {
    xf[layout_.states[r]] = x[r];
    if (layout_.states[r] < 2) owns_schedule[layout_.states[r]] = true;
  }
  if (!owns_schedule[0] || !owns_schedule[1]) return -1;
  double k = 0;
  const int control = full_->LinearLag(layout_.states[state], absl::MakeConstSpan(xf), &k);
  if (control < 0) return -1;
  for (size_t c = 0; c < layout_.controls.size(); ++c) {
    if (layout_.controls[c] == control) {
      *rate = k;
      return static_cast<int>(c);
    }
  }
  return -1;
}

absl::Status RegisterReducedSubGames(ModelRegistry& registry) {
  for (const SubGameLayout& layout : ReducedSubGameLayouts()) {
    RETURN_IF_ERROR(registry.Register(
        {layout.name, layout.description,
         [layout](const Parameters& p) -> absl::StatusOr<std::unique_ptr<Dynamics>> {
           ASSIGN_OR_RETURN(std::unique_ptr<ReducedSubGame> m, ReducedSubGame::Create(layout, p));
           return std::unique_ptr<Dynamics>(std::move(m));
         }}));
  }
  return absl::OkStatus();
}

}  // namespace viab
