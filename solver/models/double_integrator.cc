#include <algorithm>
#include <cmath>

#include "base/status_macros.h"
#include "solver/models/examples.h"

namespace viab {
namespace {

class DoubleIntegrator : public Dynamics {
 public:
  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return controls_; }
  const std::vector<Variable>& disturbances() const override { return disturbances_; }

  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    dx[0] = x[1];
    dx[1] = u[0] + v[0];
  }

  // f = (y, u + v): exact bounds over any box.
  bool DeclaredBounds(const BoundsBox& box, DynamicsBounds* out) const override {
    auto largest = [](double lo, double hi) { return std::max(std::abs(lo), std::abs(hi)); };
    out->speed = {
        largest(box.x_lower[1], box.x_upper[1]),
        largest(box.u_lower[0], box.u_upper[0]) + largest(box.v_lower[0], box.v_upper[0])};
    out->state = {{0, 1}, {0, 0}};
    out->control = {{0}, {1}};
    out->disturbance = {{0}, {1}};
    return true;
  }
  bool affine_in_controls() const override { return true; }
  bool affine_in_disturbances() const override { return true; }

  Structure structure() const override {
    Structure s;
    s.control = {{false}, {true}};
    s.disturbance = {{false}, {true}};
    s.state = {true, true};
    return s;
  }

 private:
  std::vector<Variable> states_ = {{"x", "m"}, {"y", "m/s"}};
  std::vector<Variable> controls_ = {{"u", "m/s^2"}};
  std::vector<Variable> disturbances_ = {{"v", "m/s^2"}};
};

}  // namespace

bool DoubleIntegratorViable(double x, double y, double a_minus_b) {
  if (std::abs(x) > 1 || std::abs(y) > 1) return false;
  const double stop = x + y * std::abs(y) / (2 * a_minus_b);
  return stop <= 1 && stop >= -1;
}

absl::Status RegisterDoubleIntegrator(ModelRegistry& registry) {
  return registry.Register(
      {"double_integrator", "x' = y, y' = u + v; kernel known in closed form",
       [](const Parameters& given) -> absl::StatusOr<std::unique_ptr<Dynamics>> {
         ASSIGN_OR_RETURN(Parameters p, MergeParameters("double_integrator", {}, given));
         return std::unique_ptr<Dynamics>(new DoubleIntegrator());
       }});
}

}  // namespace viab
