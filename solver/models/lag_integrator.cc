#include <algorithm>
#include <cmath>

#include "base/status_macros.h"
#include "solver/models/examples.h"

namespace viab {
namespace {

// x' = y + v, y' = k (u - y): the double integrator with its velocity a first-order lag of the
// command (Dynamics::LinearLag), the smallest game with a closed-form kernel on which the
// kernel algorithms' exact lags can be checked.
class LagIntegrator : public Dynamics {
 public:
  explicit LagIntegrator(double k) : k_(k) {}

  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return controls_; }
  const std::vector<Variable>& disturbances() const override { return disturbances_; }

  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    dx[0] = x[1] + v[0];
    dx[1] = k_ * (u[0] - x[1]);
  }

  // f is affine: exact bounds over any box.
  bool DeclaredBounds(const BoundsBox& box, DynamicsBounds* out) const override {
    auto largest = [](double lo, double hi) { return std::max(std::abs(lo), std::abs(hi)); };
    const double y = largest(box.x_lower[1], box.x_upper[1]);
    out->speed = {y + largest(box.v_lower[0], box.v_upper[0]),
                  k_ * std::max(box.u_upper[0] - box.x_lower[1], box.x_upper[1] - box.u_lower[0])};
    out->state = {{0, 1}, {0, k_}};
    out->control = {{0}, {k_}};
    out->disturbance = {{1}, {0}};
    return true;
  }
  bool affine_in_controls() const override { return true; }
  bool affine_in_disturbances() const override { return true; }
  int LinearLag(int state, absl::Span<const double> /*x*/, double* rate) const override {
    if (state != 1) return -1;
    *rate = k_;
    return 0;
  }

  Structure structure() const override {
    Structure s;
    s.control = {{false}, {true}};
    s.disturbance = {{true}, {false}};
    s.state = {false, true};
    return s;
  }

 private:
  double k_;
  std::vector<Variable> states_ = {{"x", "m"}, {"y", "m/s"}};
  std::vector<Variable> controls_ = {{"u", "m/s"}};
  std::vector<Variable> disturbances_ = {{"v", "m/s"}};
};

// How far x still moves towards +1 under the full brake u = -1 against v = +b: y falls as
// -1 + (y + 1) exp(-k t), and x stops where y + b = 0.
double Overshoot(double y, double b, double k) {
  if (y <= -b) return 0;
  return ((y + b) - (1 - b) * std::log((y + 1) / (1 - b))) / k;
}

}  // namespace

bool LagIntegratorViable(double x, double y, double b, double k) {
  if (std::abs(x) > 1 || std::abs(y) > 1) return false;
  return x + Overshoot(y, b, k) <= 1 && x - Overshoot(-y, b, k) >= -1;
}

absl::Status RegisterLagIntegrator(ModelRegistry& registry) {
  return registry.Register(
      {"lag_integrator", "x' = y + v, y' = k (u - y); kernel known in closed form",
       [](const Parameters& given) -> absl::StatusOr<std::unique_ptr<Dynamics>> {
         ASSIGN_OR_RETURN(Parameters p, MergeParameters("lag_integrator", {{"k", 2.0}}, given));
         if (!(p["k"] > 0) || !std::isfinite(p["k"])) {
           return absl::InvalidArgumentError("parameters.k: must be > 0 (the lag's rate, 1/s)");
         }
         return std::unique_ptr<Dynamics>(new LagIntegrator(p["k"]));
       }});
}

}  // namespace viab
