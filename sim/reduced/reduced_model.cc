#include "sim/reduced/reduced_model.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "sim/reduced/sub_games.h"

namespace viab {
namespace {

constexpr double kDeg = M_PI / 180.0;

}  // namespace

absl::StatusOr<std::unique_ptr<ReducedAircraft>> ReducedAircraft::Create(const Parameters& given) {
  absl::StatusOr<Parameters> p = MergeParameters(
      "reduced_aircraft", {{"gain_scale", 1.0}, {"k_alpha", 0.0}, {"k_mu", 0.0}}, given);
  if (!p.ok()) return p.status();
  for (const char* name : {"gain_scale", "k_alpha", "k_mu"}) {
    if (p->at(name) < 0) {
      return absl::InvalidArgumentError(absl::StrCat("parameters.", name, ": must be >= 0"));
    }
  }
  if (p->at("gain_scale") == 0) {
    return absl::InvalidArgumentError("parameters.gain_scale: must be > 0");
  }
  aircraft::Aircraft plane;
  ASSIGN_OR_RETURN(aircraft::GainSchedule schedule, aircraft::GainSchedule::Build(plane));
  return std::unique_ptr<ReducedAircraft>(new ReducedAircraft(std::move(schedule), *p));
}

ReducedAircraft::ReducedAircraft(aircraft::GainSchedule schedule, const Parameters& p)
    : schedule_(std::move(schedule)),
      gain_scale_(p.at("gain_scale")),
      k_alpha_(p.at("k_alpha")),
      k_mu_(p.at("k_mu")) {}

aircraft::ReferenceGains ReducedAircraft::Gains(double h, double v_k) const {
  aircraft::ReferenceGains g = schedule_.At(h, v_k);
  g.k_alpha = k_alpha_ > 0 ? k_alpha_ : gain_scale_ * g.k_alpha;
  g.k_mu = k_mu_ > 0 ? k_mu_ : gain_scale_ * g.k_mu;
  return g;
}

void ReducedAircraft::Evaluate(absl::Span<const double> x, absl::Span<const double> u,
                               absl::Span<const double> v, absl::Span<double> dx) const {
  EvaluateTable(x, u, v, dx);  // one pair: the same code, so the same bits
}

// The atmosphere and the gains depend on x alone, the forces (the costly part: rotations,
// air data, aerodynamic tables) on x and the wind; the commands enter only the lags and the
// engine.
void ReducedAircraft::EvaluateTable(absl::Span<const double> x, absl::Span<const double> controls,
                                    absl::Span<const double> disturbances,
                                    absl::Span<double> out) const {
  aircraft::ReducedState s;
  s.h = x[0];
  s.v_k = x[1];
  s.gamma_k = x[2] * kDeg;
  s.chi_k = x[3] * kDeg;
  s.alpha_k = x[4] * kDeg;
  s.beta_k = 0.0;
  s.mu_k = x[5] * kDeg;
  s.delta_t = x[6] / 100.0;
  const aircraft::Atmosphere atm = aircraft::Isa(s.h);  // once for the loads and the engine
  const aircraft::ReferenceGains gains = Gains(s.h, s.v_k);
  const size_t na = controls.size() / 4, nb = disturbances.size() / 3;
  for (size_t b = 0; b < nb; ++b) {
    const absl::Span<const double> v = disturbances.subspan(b * 3, 3);
    const aircraft::Vec3 wind(v[0], v[1], v[2]);
    const aircraft::ForcesK forces = aircraft::ForcesInK(aircraft_, atm, s, wind);
    const aircraft::PathRates path = aircraft::PathDynamics(aircraft_.mass.mass, s, forces.total);
    for (size_t a = 0; a < na; ++a) {
      const absl::Span<const double> u = controls.subspan(a * 4, 4);
      const aircraft::EngineRate engine = aircraft::EngineDynamics(
          aircraft_.engine, atm, s.delta_t, u[3] / 100.0, s.h, s.v_k, forces.air.airspeed);
      const absl::Span<double> dx = out.subspan((a * nb + b) * 7, 7);
      dx[0] = path.h_dot;
      dx[1] = path.v_k_dot;
      dx[2] = path.gamma_k_dot / kDeg;
      dx[3] = path.chi_k_dot / kDeg;
      dx[4] = gains.k_alpha * (u[0] - x[4]);  // eq. (32), in deg/s
      dx[5] = gains.k_mu * (u[2] - x[5]);
      dx[6] = 100.0 * engine.total();  // eq. (31), %/s
    }
  }
}

int ReducedAircraft::LinearLag(int state, absl::Span<const double> x, double* rate) const {
  if (state != 4 && state != 5) return -1;
  const aircraft::ReferenceGains gains = Gains(x[0], x[1]);
  *rate = state == 4 ? gains.k_alpha : gains.k_mu;
  return state == 4 ? 0 : 2;
}

Structure ReducedAircraft::structure() const {
  Structure s;
  s.control.assign(7, std::vector<bool>(4, false));
  s.disturbance.assign(7, std::vector<bool>(3, false));
  s.state.assign(7, true);
  s.state[3] = false;  // nothing depends on chi_K (gravity in K does not, eq. 30)
  for (int i : {1, 2, 3, 6}) s.disturbance[i] = {true, true, true};
  s.control[4][0] = true;  // alpha_K,c
  s.control[5][2] = true;  // mu_K,c
  s.control[6][3] = true;  // delta_T,c
  return s;
}

bool ReducedAircraft::RateDependsOnState(int i, int j) {
  // Rows: hdot, V_Kdot, gamma_Kdot, chi_Kdot, alpha_Kdot, mu_Kdot, delta_Tdot; columns the
  // states in order. The forces see h (atmosphere), V_K, gamma_K (gravity in K), alpha_K and
  // mu_K (the rotations, the wind in B) and delta_T (thrust); the lags see their own state
  // and the gain schedule's (h, V_K); the engine sees the airspeed (V_K, alpha_K, the wind).
  static constexpr bool kDepends[7][7] = {{false, true, true, false, false, false, false},
                                          {true, true, true, false, true, true, true},
                                          {true, true, true, false, true, true, true},
                                          {true, true, true, false, true, true, true},
                                          {true, true, false, false, true, false, false},
                                          {true, true, false, false, false, true, false},
                                          {true, true, false, false, true, false, true}};
  return i >= 0 && i < 7 && j >= 0 && j < 7 && kDepends[i][j];
}

absl::Status RegisterAircraftModels(ModelRegistry& registry) {
  RETURN_IF_ERROR(registry.Register(
      {"reduced_aircraft", "the paper's 7-state reduced transport aircraft (eqs. 14-32)",
       [](const Parameters& p) -> absl::StatusOr<std::unique_ptr<Dynamics>> {
         ASSIGN_OR_RETURN(std::unique_ptr<ReducedAircraft> m, ReducedAircraft::Create(p));
         return std::unique_ptr<Dynamics>(std::move(m));
       }}));
  return RegisterReducedSubGames(registry);
}

}  // namespace viab
