// The dynamics f(x, u, v) of eq. (1) as a small interface, and the registry through
// which models (examples here, the aircraft in sim/) make themselves known by name.
#ifndef VIAB_SOLVER_DYNAMICS_H_
#define VIAB_SOLVER_DYNAMICS_H_

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace viab {

constexpr int kMaxStates = 8;

struct Variable {
  std::string name;
  std::string unit;
};

// Which inputs each component of f depends on. The solver uses it to split the min-max
// into independent parts (eq. 3) and to tabulate f once on the axes it depends on. A
// model that declares nothing is treated as dense; a wrong declaration gives a wrong
// kernel, so models check theirs in tests (see CheckStructure).
struct Structure {
  // control[i][j]: f_i depends on u_j.  disturbance[i][k]: f_i depends on v_k.
  std::vector<std::vector<bool>> control;
  std::vector<std::vector<bool>> disturbance;
  // state[j]: some component of f depends on x_j (f of the paper's aircraft does not
  // depend on chi_K).
  std::vector<bool> state;

  static Structure Dense(int n, int np, int nq);
};

// A box of states and inputs (the grid box, the candidate sets' ranges) over which bounds
// on f are asked for.
struct BoundsBox {
  std::vector<double> x_lower, x_upper, u_lower, u_upper, v_lower, v_upper;
};

// What the soundness arguments of the outer and inner kernels need of f over a BoundsBox
// (docs/solver.md, "Kernel algorithms"): speed[i] >= sup |f_i|, state[i][j] >= sup
// |df_i/dx_j|, control[i][j] >= sup |df_i/du_j|, disturbance[i][k] >= sup |df_i/dv_k|.
struct DynamicsBounds {
  std::vector<double> speed;
  std::vector<std::vector<double>> state, control, disturbance;
  // Per state and disturbance component: the largest |d^2 f_i / dv_k^2|, or empty where not
  // known (declared bounds may leave it out). With it the gap between candidate winds costs
  // gap^2 / 8 times it instead of gap / 2 times the slope (INNER's wind margin).
  std::vector<std::vector<double>> disturbance_curvature;
};

class Dynamics {
 public:
  virtual ~Dynamics() = default;

  virtual const std::vector<Variable>& states() const = 0;
  virtual const std::vector<Variable>& controls() const = 0;
  virtual const std::vector<Variable>& disturbances() const = 0;

  // dx = f(x, u, v), in the units of states() per second. Must be thread-safe.
  virtual void Evaluate(absl::Span<const double> x, absl::Span<const double> u,
                        absl::Span<const double> v, absl::Span<double> dx) const = 0;

  // f(x, u_a, v_b) for every pair of the given rows (control_rows[a * nu + j],
  // disturbance_rows[b * nv + k]) into out[(a * nb + b) * n + i]: eq. (12)'s table, where a
  // feedback decision spends its model time. The default calls Evaluate pair by pair; a model whose
  // expensive part depends on x (or x and v) alone overrides it to compute that part once
  // per x (per v), and must give Evaluate's values bit for bit (CheckEvaluateTable).
  virtual void EvaluateTable(absl::Span<const double> x, absl::Span<const double> control_rows,
                             absl::Span<const double> disturbance_rows,
                             absl::Span<double> out) const;

  virtual Structure structure() const {
    return Structure::Dense(static_cast<int>(states().size()), static_cast<int>(controls().size()),
                            static_cast<int>(disturbances().size()));
  }

  // Bounds on f over the box that hold for certain (worked out by hand). Models without
  // them return false and the solver estimates them by sampling (solver/bounds.h).
  virtual bool DeclaredBounds(const BoundsBox& /*box*/, DynamicsBounds* /*out*/) const {
    return false;
  }
  // f is affine in u (resp. v) for fixed x and the other input. The outer kernel's claim
  // needs it in u (the controller's chattering then reaches no velocity the box of u
  // does not); in v it lets the inner kernel bound a wind history by the vertices alone.
  virtual bool affine_in_controls() const { return false; }
  virtual bool affine_in_disturbances() const { return false; }

  // The state that control j "holds": the command equal to that state's value zeroes the
  // state's own rate (the aircraft's alpha_K,c holds alpha_K, eq. 32). A spec's `hold`
  // candidate is that command at each node. -1: none.
  virtual int held_state(int /*control*/) const { return -1; }

  // A state that is a first-order lag of one control: f_state = K(x) (u_control - x_state)
  // exactly, with K(x) > 0 depending on neither x_state nor the inputs (the aircraft's
  // alpha_K and mu_K, eq. 32, K from the gain schedule). The kernel algorithms then move it
  // by its exact transition over delta, (u - x) (1 - exp(-K delta)), which has no Taylor
  // term of its own (docs/solver.md, "Exact lags"). Returns the control and sets *rate to
  // K(x); -1 (and *rate untouched) if the state is none.
  virtual int LinearLag(int /*state*/, absl::Span<const double> /*x*/, double* /*rate*/) const {
    return -1;
  }

  // The model's own constraint function g (g <= 0 is allowed), used with
  // Constraint MODEL. Models without one return false.
  virtual bool has_constraint() const { return false; }
  virtual double Constraint(absl::Span<const double> /*x*/) const { return 0.0; }

  // A slow store of the model that a short look-ahead barely sees change but that decides
  // where the state can go later (the aircraft's total energy height h + V_K^2 / (2 g), m:
  // thrust and drag change it over tens of seconds, the exchange of height for speed not at
  // all). The look-ahead feedback can break its last ties by the least change of it
  // (FeedbackPolicy::least_energy_change). Models without one return false.
  virtual bool has_energy() const { return false; }
  virtual double Energy(absl::Span<const double> /*x*/) const { return 0.0; }
};

using Parameters = std::map<std::string, double>;
using DynamicsFactory = std::function<absl::StatusOr<std::unique_ptr<Dynamics>>(const Parameters&)>;

struct ModelEntry {
  std::string name;
  std::string description;
  DynamicsFactory factory;
};

// The models a program knows by name. Each program builds its own in main()
// (RegisterExampleModels, RegisterAircraftModels, ...) and passes it, by const reference, to
// whatever creates models from names (BuildProblem, the kernel store, the kernel oracle): no
// process-wide instance, no static-init order, and a test's registry is its own.
class ModelRegistry {
 public:
  // ALREADY_EXISTS naming the model when the name is taken: two models under one name would
  // make a kernel file's model name ambiguous.
  absl::Status Register(ModelEntry entry);
  absl::StatusOr<std::unique_ptr<Dynamics>> Create(const std::string& name,
                                                   const Parameters& params) const;
  std::vector<std::string> Names() const;
  const ModelEntry* Find(const std::string& name) const;

 private:
  std::map<std::string, ModelEntry> entries_;
};

// Takes parameters with defaults; an unknown key in `given` is an error naming it.
absl::StatusOr<Parameters> MergeParameters(const std::string& model, const Parameters& defaults,
                                           const Parameters& given);

// Verifies a model's declared Structure numerically at `samples` random inputs inside the
// given state box and input ranges: each f_i must not change when an input it is declared
// independent of changes. Returns the first violation found.
absl::Status CheckStructure(const Dynamics& model, absl::Span<const double> x_lower,
                            absl::Span<const double> x_upper, absl::Span<const double> u_lower,
                            absl::Span<const double> u_upper, absl::Span<const double> v_lower,
                            absl::Span<const double> v_upper, int samples = 200);

// Verifies a model's EvaluateTable against Evaluate, bit for bit, at `samples` random states
// inside the box with `pairs` random rows of controls and disturbances each. Returns the first
// difference found.
absl::Status CheckEvaluateTable(const Dynamics& model, const BoundsBox& box, int samples = 50,
                                int pairs = 4);

// Verifies a model's declared lags (Dynamics::LinearLag) at `samples` random inputs inside
// the box: f_i = K(x) (u_j - x_i) to rounding, K > 0, and K unchanged when x_i, u or v
// change. Returns the first violation found (a wrong declaration would make the kernel
// algorithms' exact transition, and with it their claims, wrong).
absl::Status CheckLinearLags(const Dynamics& model, const BoundsBox& box, int samples = 200);

}  // namespace viab

#endif  // VIAB_SOLVER_DYNAMICS_H_
