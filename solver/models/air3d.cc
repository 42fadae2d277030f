// The air3D game (Mitchell, Bayen, Tomlin, IEEE TAC 50(7), 2005; toolboxLS example
// "air3D"): two aircraft at equal speed in the evader's relative frame,
//   x'   = -v_e + v_p cos(psi) + a y
//   y'   =        v_p sin(psi) - a x
//   psi' = b - a
// with the evader's turn rate a (player 1, |a| <= 1) and the pursuer's b (player 2). The
// constraint is to stay outside the capture disk: g = R - sqrt(x^2 + y^2) <= 0.
#include <cmath>

#include "solver/models/examples.h"

namespace viab {
namespace {

class Air3d : public Dynamics {
 public:
  explicit Air3d(const Parameters& p)
      : ve_(p.at("evader_speed")), vp_(p.at("pursuer_speed")), radius_(p.at("capture_radius")) {}

  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<Variable>& controls() const override { return controls_; }
  const std::vector<Variable>& disturbances() const override { return disturbances_; }

  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    dx[0] = -ve_ + vp_ * std::cos(x[2]) + u[0] * x[1];
    dx[1] = vp_ * std::sin(x[2]) - u[0] * x[0];
    dx[2] = v[0] - u[0];
  }

  Structure structure() const override {
    Structure s;
    s.control = {{true}, {true}, {true}};
    s.disturbance = {{false}, {false}, {true}};
    s.state = {true, true, true};
    return s;
  }

  bool has_constraint() const override { return true; }
  double Constraint(absl::Span<const double> x) const override {
    return radius_ - std::hypot(x[0], x[1]);
  }

 private:
  double ve_, vp_, radius_;
  std::vector<Variable> states_ = {{"x", "m"}, {"y", "m"}, {"psi", "rad"}};
  std::vector<Variable> controls_ = {{"evader_turn_rate", "rad/s"}};
  std::vector<Variable> disturbances_ = {{"pursuer_turn_rate", "rad/s"}};
};

}  // namespace

absl::Status RegisterAir3d(ModelRegistry& registry) {
  return registry.Register(
      {"air3d", "pursuit-evasion of two aircraft (Mitchell et al. 2005)",
       [](const Parameters& given) -> absl::StatusOr<std::unique_ptr<Dynamics>> {
         absl::StatusOr<Parameters> p = MergeParameters(
             "air3d", {{"evader_speed", 5.0}, {"pursuer_speed", 5.0}, {"capture_radius", 5.0}},
             given);
         if (!p.ok()) return p.status();
         if (p->at("capture_radius") <= 0) {
           return absl::InvalidArgumentError("parameters.capture_radius: must be > 0");
         }
         return std::unique_ptr<Dynamics>(new Air3d(*p));
       }});
}

}  // namespace viab
