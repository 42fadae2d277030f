// Sub-games of the reduced aircraft (issue 25, route A; shared/reference/kernel-routes.md): a
// subset of its states and commands, the other states it needs as bounded coupling inputs,
// and the whole wind. Each sub-game evaluates ReducedAircraft::Evaluate itself (the 7-state
// model's one set of equations) and keeps its own components, so the physics exists once.
//
// How the coupling enters is the "cooperative" parameter:
//  - 0 (adversarial, the default): the coupling states are extra disturbance components after
//    the wind. INNER of such a game holds against every coupling history inside its range, so
//    the product of the sub-games' INNER kernels is an inner kernel of the 7-state game when
//    each range contains the other sub-game's whole box (each INNER keeps its state in its box).
//  - 1 (cooperative): they are extra control components after the game's own commands, a
//    pilot free to pick them: OUTER of such a game contains the projection of the 7-state
//    kernel. f is not affine in them (cos and sin mu_K, the lift), so the solver's OUTER claim
//    (it needs f affine in u) is not made: the file says soundness "none".
#ifndef VIAB_SIM_REDUCED_SUB_GAMES_H_
#define VIAB_SIM_REDUCED_SUB_GAMES_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "sim/reduced/reduced_model.h"
#include "solver/dynamics.h"

namespace viab {

// Which of the 7-state model's states and commands a sub-game owns and which states it
// takes as coupling inputs (indices into ReducedAircraft's states() and controls()). The
// states neither owned nor coupled must be ones no rate depends on (chi_K); the commands not
// owned must drive no owned rate. Both are checked when the game is made.
struct SubGameLayout {
  std::string name;
  std::string description;
  std::vector<int> states;
  std::vector<int> controls;
  std::vector<int> coupling;
};

// The layouts registered (RegisterAircraftModels):
//  reduced_longitudinal (h, V_K, gamma_K, alpha_K, delta_T | alpha_K,c, delta_T,c | mu_K),
//  reduced_lateral      (chi_K, mu_K | mu_K,c | h, V_K, gamma_K, alpha_K, delta_T),
//  reduced_fast         (h, gamma_K, alpha_K | alpha_K,c | V_K, mu_K, delta_T),
//  reduced_energy       (V_K, delta_T | delta_T,c | h, gamma_K, alpha_K, mu_K).
const std::vector<SubGameLayout>& ReducedSubGameLayouts();

class ReducedSubGame : public Dynamics {
 public:
  // Parameters: "cooperative" (0 or 1, above) and the reduced model's own (gain_scale,
  // k_alpha, k_mu).
  static absl::StatusOr<std::unique_ptr<ReducedSubGame>> Create(const SubGameLayout& layout,
                                                                const Parameters& params);

  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return controls_; }
  const std::vector<Variable>& disturbances() const override { return disturbances_; }
  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override;
  // Adversarial: the 7-state model's table per disturbance row (the coupling fixes its point),
  // so its forces once per row, not per pair; cooperative: pair by pair.
  void EvaluateTable(absl::Span<const double> x, absl::Span<const double> control_rows,
                     absl::Span<const double> disturbance_rows,
                     absl::Span<double> out) const override;
  Structure structure() const override { return structure_; }
  // The commands enter affinely (as in the 7-state model); a cooperative coupling does not.
  bool affine_in_controls() const override { return !cooperative_; }
  int held_state(int control) const override;
  // The 7-state model's lags, where the sub-game owns the lag, its command and every state
  // its rate K depends on (h, V_K): with K a coupling input the transition is no longer
  // exact in the sub-game's own terms.
  int LinearLag(int state, absl::Span<const double> x, double* rate) const override;

  bool cooperative() const { return cooperative_; }
  const SubGameLayout& layout() const { return layout_; }
  const ReducedAircraft& full() const { return *full_; }

 private:
  ReducedSubGame(const SubGameLayout& layout, bool cooperative,
                 std::unique_ptr<ReducedAircraft> full);

  SubGameLayout layout_;
  bool cooperative_;
  std::unique_ptr<ReducedAircraft> full_;
  std::vector<Variable> states_, controls_, disturbances_;
  Structure structure_;
};

// Registers the four layouts above (ALREADY_EXISTS if a name is taken).
absl::Status RegisterReducedSubGames(ModelRegistry& registry);

}  // namespace viab

#endif  // VIAB_SIM_REDUCED_SUB_GAMES_H_
