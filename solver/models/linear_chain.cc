// A damped chain of n (2..8) states for benchmarks at any dimension:
//   x_i' = -c x_i + x_{i+1}            (i < n - 1)
//   x_{n-1}' = -c x_{n-1} + u_0 + v_0
// and x_0' gets u_1 + v_1, x_{n/2}' gets u_2 + v_2: three controls and three disturbances
// (27 x 8 vertex candidates, as the aircraft), the min-max splitting into three groups.
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "solver/models/examples.h"

namespace viab {
namespace {

class LinearChain : public Dynamics {
 public:
  LinearChain(int n, double damping) : n_(n), c_(damping) {
    for (int i = 0; i < n; ++i) states_.push_back({absl::StrCat("x", i), "1"});
  }
  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return controls_; }
  const std::vector<Variable>& disturbances() const override { return disturbances_; }

  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    for (int i = 0; i + 1 < n_; ++i) dx[i] = -c_ * x[i] + x[i + 1];
    dx[n_ - 1] = -c_ * x[n_ - 1] + u[0] + v[0];
    dx[0] += u[1] + v[1];
    dx[n_ / 2] += u[2] + v[2];
  }

  // Each f_i is affine: exact bounds over any box (the inputs' bounds add where they enter).
  bool DeclaredBounds(const BoundsBox& box, DynamicsBounds* out) const override {
    auto largest = [](double lo, double hi) { return std::max(std::abs(lo), std::abs(hi)); };
    out->speed.assign(n_, 0.0);
    out->state.assign(n_, std::vector<double>(n_, 0.0));
    out->control.assign(n_, std::vector<double>(3, 0.0));
    out->disturbance.assign(n_, std::vector<double>(3, 0.0));
    for (int i = 0; i < n_; ++i) {
      out->state[i][i] = c_;
      out->speed[i] = c_ * largest(box.x_lower[i], box.x_upper[i]);
      if (i + 1 < n_) {
        out->state[i][i + 1] = 1;
        out->speed[i] += largest(box.x_lower[i + 1], box.x_upper[i + 1]);
      }
    }
    for (auto [state, input] : {std::pair{n_ - 1, 0}, std::pair{0, 1}, std::pair{n_ / 2, 2}}) {
      out->control[state][input] = 1;
      out->disturbance[state][input] = 1;
      out->speed[state] += largest(box.u_lower[input], box.u_upper[input]) +
                           largest(box.v_lower[input], box.v_upper[input]);
    }
    return true;
  }
  bool affine_in_controls() const override { return true; }
  bool affine_in_disturbances() const override { return true; }

  Structure structure() const override {
    Structure s;
    s.control.assign(n_, {false, false, false});
    s.disturbance.assign(n_, {false, false, false});
    s.state.assign(n_, true);
    for (auto [state, input] : {std::pair{n_ - 1, 0}, std::pair{0, 1}, std::pair{n_ / 2, 2}}) {
      s.control[state][input] = true;
      s.disturbance[state][input] = true;
    }
    return s;
  }

 private:
  int n_;
  double c_;
  std::vector<Variable> states_;
  std::vector<Variable> controls_ = {{"u0", "1"}, {"u1", "1"}, {"u2", "1"}};
  std::vector<Variable> disturbances_ = {{"v0", "1"}, {"v1", "1"}, {"v2", "1"}};
};

}  // namespace

absl::Status RegisterLinearChain(ModelRegistry& registry) {
  return registry.Register(
      {"linear_chain", "damped n-state chain for benchmarks (parameter 'states')",
       [](const Parameters& given) -> absl::StatusOr<std::unique_ptr<Dynamics>> {
         absl::StatusOr<Parameters> p =
             MergeParameters("linear_chain", {{"states", 6.0}, {"damping", 0.5}}, given);
         if (!p.ok()) return p.status();
         const double n = p->at("states");
         if (n < 2 || n > kMaxStates || n != std::floor(n)) {
           return absl::InvalidArgumentError(
               absl::StrCat("parameters.states: must be an integer in [2, ", kMaxStates, "]"));
         }
         return std::unique_ptr<Dynamics>(new LinearChain(static_cast<int>(n), p->at("damping")));
       }});
}

}  // namespace viab
