// The paper's reduced model (section 4, eqs. 14-32) as a solver problem: 7 states
// [h, V_K, gamma_K, chi_K, alpha_K,RM, mu_K,RM, delta_T] (beta_K,RM = 0 removed), controls
// (15) [alpha_K,c, beta_K,c, mu_K,c, delta_T,c] and the body-frame wind (16). Its forces
// come from the aircraft library (sim/aircraft/loads.h) exactly as the 6-DOF simulator's.
//
// Units are the paper's tables': m, m/s, deg, %. The model declares its structure: f does
// not depend on chi_K; hdot on no input; V_K, gamma_K, chi_K on the wind; alpha and mu on
// their commands; delta_T on its command plus the wind (eq. 31, additively).
#ifndef VIAB_SIM_REDUCED_REDUCED_MODEL_H_
#define VIAB_SIM_REDUCED_REDUCED_MODEL_H_

#include <memory>

#include "absl/status/statusor.h"
#include "sim/aircraft/gain_schedule.h"
#include "sim/aircraft/loads.h"
#include "solver/dynamics.h"

namespace viab {

class ReducedAircraft : public Dynamics {
 public:
  // Parameters: "gain_scale" multiplies the scheduled attitude gains K_alpha and K_mu
  // (default 1); "k_alpha", "k_mu" > 0 replace them by constants (1/s).
  static absl::StatusOr<std::unique_ptr<ReducedAircraft>> Create(const Parameters& params);

  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return controls_; }
  const std::vector<Variable>& disturbances() const override { return disturbances_; }
  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override;
  // The forces once per wind, the atmosphere and the gains once per state.
  void EvaluateTable(absl::Span<const double> x, absl::Span<const double> controls,
                     absl::Span<const double> disturbances, absl::Span<double> out) const override;
  Structure structure() const override;
  // Whether rate i depends on state j at all (Structure says so only per state, for all the
  // rates together): what a sub-game (sub_games.h) needs to know which coupling inputs each
  // of its rates sees. ReducedModelTest checks it numerically.
  static bool RateDependsOnState(int i, int j);
  // The commands enter eq. (32) and the engine lag linearly (inside the engine's command
  // range); the wind enters the aerodynamics nonlinearly, so bounds are estimated.
  bool affine_in_controls() const override { return true; }
  // alpha_K,c holds alpha_K, mu_K,c mu_K, delta_T,c delta_T (beta_K,c: beta_K is no state).
  int held_state(int control) const override {
    static constexpr int kHeld[] = {4, -1, 5, 6};
    return control >= 0 && control < 4 ? kHeld[control] : -1;
  }

  // alpha_K and mu_K are eq. (32)'s lags of alpha_K,c and mu_K,c, their K from the gain
  // schedule at (h, V_K); delta_T is not (the engine's rate sees the airspeed and the wind).
  int LinearLag(int state, absl::Span<const double> x, double* rate) const override;

  // Total energy height h + V_K^2 / (2 g0), m: kinetic, so that trading height for speed
  // leaves it alone and only thrust, drag and the wind change it.
  bool has_energy() const override { return true; }
  double Energy(absl::Span<const double> x) const override {
    return x[0] + x[1] * x[1] / (2.0 * aircraft::kG0);
  }

  const aircraft::Aircraft& aircraft() const { return aircraft_; }
  // The attitude gains used at (h, V_K).
  aircraft::ReferenceGains Gains(double h, double v_k) const;

 private:
  ReducedAircraft(aircraft::GainSchedule schedule, const Parameters& p);

  aircraft::Aircraft aircraft_;
  aircraft::GainSchedule schedule_;
  double gain_scale_, k_alpha_, k_mu_;
  std::vector<Variable> states_ = {{"h", "m"},       {"V_K", "m/s"},     {"gamma_K", "deg"},
                                   {"chi_K", "deg"}, {"alpha_K", "deg"}, {"mu_K", "deg"},
                                   {"delta_T", "%"}};
  std::vector<Variable> controls_ = {
      {"alpha_K_c", "deg"}, {"beta_K_c", "deg"}, {"mu_K_c", "deg"}, {"delta_T_c", "%"}};
  std::vector<Variable> disturbances_ = {{"u_W", "m/s"}, {"v_W", "m/s"}, {"w_W", "m/s"}};
};

// Registers "reduced_aircraft" and its sub-games (sim/reduced/sub_games.h: reduced_longitudinal,
// reduced_lateral, reduced_fast, reduced_energy); ALREADY_EXISTS if a name is taken.
absl::Status RegisterAircraftModels(ModelRegistry& registry);

}  // namespace viab

#endif  // VIAB_SIM_REDUCED_REDUCED_MODEL_H_
