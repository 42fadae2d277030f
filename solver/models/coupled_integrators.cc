// Two double integrators, the first pushed by the second's position: a game that splits into
// sub-games (solver/composite.h), for the composite kernel's tests and docs.
//   coupled_integrators    x1' = y1, y1' = u1 + v1 + c x2, x2' = y2, y2' = u2 + v2
//   coupled_integrators_1  (x1, y1 | u1 | v1, x2): x2 the coupling input, a disturbance
//   coupled_integrators_2  (x2, y2 | u2 | v2): the second integrator alone
// Each part evaluates the whole game's f, so the equations exist once.
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "solver/models/examples.h"

namespace viab {
namespace {

enum class Layout { kWhole, kFirst, kSecond };

class CoupledIntegrators : public Dynamics {
 public:
  CoupledIntegrators(Layout layout, double c) : layout_(layout), c_(c) {
    const Variable x1{"x1", "m"}, y1{"y1", "m/s"}, x2{"x2", "m"}, y2{"y2", "m/s"};
    const Variable u1{"u1", "m/s^2"}, u2{"u2", "m/s^2"}, v1{"v1", "m/s^2"}, v2{"v2", "m/s^2"};
    switch (layout) {
      case Layout::kWhole:
        states_ = {x1, y1, x2, y2};
        controls_ = {u1, u2};
        disturbances_ = {v1, v2};
        break;
      case Layout::kFirst:
        states_ = {x1, y1};
        controls_ = {u1};
        disturbances_ = {v1, x2};
        break;
      case Layout::kSecond:
        states_ = {x2, y2};
        controls_ = {u2};
        disturbances_ = {v2};
    }
  }
  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return controls_; }
  const std::vector<Variable>& disturbances() const override { return disturbances_; }

  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    // The whole game's inputs (x1, y1, x2, y2 | u1, u2 | v1, v2) from the layout's.
    double xs[4] = {0, 0, 0, 0}, us[2] = {0, 0}, vs[2] = {0, 0};
    switch (layout_) {
      case Layout::kWhole:
        std::copy(x.begin(), x.end(), xs);
        std::copy(u.begin(), u.end(), us);
        std::copy(v.begin(), v.end(), vs);
        break;
      case Layout::kFirst:
        xs[0] = x[0], xs[1] = x[1], us[0] = u[0], vs[0] = v[0], xs[2] = v[1];
        break;
      case Layout::kSecond:
        xs[2] = x[0], xs[3] = x[1], us[1] = u[0], vs[1] = v[0];
    }
    const double f[4] = {xs[1], us[0] + vs[0] + c_ * xs[2], xs[3], us[1] + vs[1]};
    const int first = layout_ == Layout::kSecond ? 2 : 0;
    for (size_t i = 0; i < dx.size(); ++i) dx[i] = f[first + i];
  }

  // f is affine in everything: exact bounds over any box (each input's bound where it enters).
  bool DeclaredBounds(const BoundsBox& box, DynamicsBounds* out) const override {
    auto largest = [](double lo, double hi) { return std::max(std::abs(lo), std::abs(hi)); };
    const size_t n = states_.size();
    out->speed.assign(n, 0.0);
    out->state.assign(n, std::vector<double>(n, 0.0));
    out->control.assign(n, std::vector<double>(controls_.size(), 0.0));
    out->disturbance.assign(n, std::vector<double>(disturbances_.size(), 0.0));
    for (size_t p = 0; p < n; p += 2) {  // each (x, y) pair: x' = y, y' = u + v (+ c x2)
      out->state[p][p + 1] = 1;
      out->speed[p] = largest(box.x_lower[p + 1], box.x_upper[p + 1]);
      const size_t j = p / 2;
      out->control[p + 1][j] = 1;
      out->disturbance[p + 1][j] = 1;
      out->speed[p + 1] =
          largest(box.u_lower[j], box.u_upper[j]) + largest(box.v_lower[j], box.v_upper[j]);
    }
    if (layout_ == Layout::kWhole) {
      out->state[1][2] = std::abs(c_);
      out->speed[1] += std::abs(c_) * largest(box.x_lower[2], box.x_upper[2]);
    } else if (layout_ == Layout::kFirst) {
      out->disturbance[1][1] = std::abs(c_);
      out->speed[1] += std::abs(c_) * largest(box.v_lower[1], box.v_upper[1]);
    }
    return true;
  }
  bool affine_in_controls() const override { return true; }
  bool affine_in_disturbances() const override { return true; }

  Structure structure() const override {
    const size_t n = states_.size();
    Structure s;
    s.control.assign(n, std::vector<bool>(controls_.size(), false));
    s.disturbance.assign(n, std::vector<bool>(disturbances_.size(), false));
    s.state.assign(n, true);
    for (size_t p = 0; p < n; p += 2) {
      s.control[p + 1][p / 2] = true;
      s.disturbance[p + 1][p / 2] = true;
    }
    if (layout_ == Layout::kFirst) s.disturbance[1][1] = c_ != 0;
    return s;
  }

 private:
  Layout layout_;
  double c_;
  std::vector<Variable> states_, controls_, disturbances_;
};

}  // namespace

absl::Status RegisterCoupledIntegrators(ModelRegistry& registry) {
  struct Entry {
    const char* name;
    const char* description;
    Layout layout;
  };
  for (const Entry& e :
       {Entry{"coupled_integrators",
              "x1' = y1, y1' = u1 + v1 + c x2, x2' = y2, y2' = u2 + v2 (splits into "
              "coupled_integrators_1 and _2)",
              Layout::kWhole},
        Entry{"coupled_integrators_1",
              "coupled_integrators' first part (x1, y1), x2 a coupling disturbance",
              Layout::kFirst},
        Entry{"coupled_integrators_2", "coupled_integrators' second part (x2, y2)",
              Layout::kSecond}}) {
    const std::string name = e.name;
    const Layout layout = e.layout;
    RETURN_IF_ERROR(registry.Register(
        {name, e.description,
         [name, layout](const Parameters& given) -> absl::StatusOr<std::unique_ptr<Dynamics>> {
           ASSIGN_OR_RETURN(Parameters p, MergeParameters(name, {{"c", 0.25}}, given));
           if (!std::isfinite(p.at("c"))) {
             return absl::InvalidArgumentError("parameters.c: must be finite");
           }
           return std::unique_ptr<Dynamics>(new CoupledIntegrators(layout, p.at("c")));
         }}));
  }
  return absl::OkStatus();
}

}  // namespace viab
