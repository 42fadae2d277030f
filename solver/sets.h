// The sets of the game: finite candidate sets for P and Q (eqs. 5, 6) searched as the
// Cartesian product of per-component values, and the constraint function g of eq. (7).
#ifndef VIAB_SOLVER_SETS_H_
#define VIAB_SOLVER_SETS_H_

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "absl/types/span.h"
#include "solver/dynamics.h"
#include "solver/grid.h"

namespace viab {

// A candidate value that stands for "hold": the node's own value of the state the control
// holds (Dynamics::held_state), clamped into the component's range. It makes a candidate
// per node, which vertex candidates cannot express: the command under which the upwind
// term of eq. (10) has its kink at 0.
constexpr double kHold = std::numeric_limits<double>::quiet_NaN();
inline bool IsHold(double value) { return std::isnan(value); }

class CandidateSet {
 public:
  CandidateSet() = default;
  // values[j]: the candidate values of component j (each non-empty).
  explicit CandidateSet(std::vector<std::vector<double>> values);

  int components() const { return static_cast<int>(values_.size()); }
  const std::vector<double>& values(int j) const { return values_[j]; }
  const std::vector<std::vector<double>>& all_values() const { return values_; }
  // Number of combinations in the Cartesian product (1 for zero components).
  int64_t size() const { return size_; }
  // Writes combination `combo` (mixed radix, last component fastest) into out.
  void Combination(int64_t combo, absl::Span<double> out) const;
  // Combination `combo` over the listed components only (mixed radix in their order); the
  // other components take their first value.
  void SubCombination(int64_t combo, const std::vector<int>& components,
                      absl::Span<double> out) const;
  // The component's range, over its fixed values (a hold candidate lies inside it).
  double lower(int j) const;
  double upper(int j) const;
  bool has_hold() const;

 private:
  std::vector<std::vector<double>> values_;
  int64_t size_ = 1;
};

// Replaces every hold candidate in u by its value at state x (see kHold).
void ResolveHold(const Dynamics& model, const CandidateSet& controls, absl::Span<const double> x,
                 absl::Span<double> u);

// The model with its controls' hold candidates resolved at each evaluation, so that every
// scheme evaluates f as it would any other candidate.
class HoldingDynamics : public Dynamics {
 public:
  HoldingDynamics(std::shared_ptr<const Dynamics> model, CandidateSet controls)
      : model_(std::move(model)), controls_(std::move(controls)) {}
  const std::vector<Variable>& states() const override { return model_->states(); }
  const std::vector<Variable>& controls() const override { return model_->controls(); }
  const std::vector<Variable>& disturbances() const override { return model_->disturbances(); }
  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override;
  Structure structure() const override { return model_->structure(); }
  bool DeclaredBounds(const BoundsBox& box, DynamicsBounds* out) const override {
    return model_->DeclaredBounds(box, out);
  }
  bool affine_in_controls() const override { return model_->affine_in_controls(); }
  bool affine_in_disturbances() const override { return model_->affine_in_disturbances(); }
  int held_state(int control) const override { return model_->held_state(control); }
  int LinearLag(int state, absl::Span<const double> x, double* rate) const override {
    return model_->LinearLag(state, x, rate);
  }
  bool has_constraint() const override { return model_->has_constraint(); }
  double Constraint(absl::Span<const double> x) const override { return model_->Constraint(x); }
  bool has_energy() const override { return model_->has_energy(); }
  double Energy(absl::Span<const double> x) const override { return model_->Energy(x); }

 private:
  std::shared_ptr<const Dynamics> model_;
  CandidateSet controls_;
};

// Equally spaced values from lower to upper (count 1: their midpoint).
std::vector<double> Linspace(double lower, double upper, int count);

// g over the grid: the normalised box distance of eq. (7), or the model's own function.
class ConstraintFunction {
 public:
  // model == nullptr: the box distance over the grid's non-periodic axes.
  ConstraintFunction(const Grid& grid, const Dynamics* model);

  double operator()(absl::Span<const double> x) const;
  bool is_box() const { return model_ == nullptr; }

 private:
  std::vector<double> center_, inv_half_width_;
  std::vector<bool> constrained_;
  const Dynamics* model_;
};

}  // namespace viab

#endif  // VIAB_SOLVER_SETS_H_
