// Example games shipped with the solver, for validation and benchmarks:
//   double_integrator  x' = y, y' = u + v (closed-form kernel, docs/validation.md)
//   air3d              the pursuit-evasion game of Mitchell, Bayen & Tomlin (2005)
//   linear_chain       an n-state (2..8) damped chain for benchmarks
//   lag_integrator     x' = y + v, y' = k (u - y) (closed-form kernel; y is a declared lag)
//   coupled_integrators two double integrators, the first pushed by c x2, and its two parts
//                      coupled_integrators_1 and _2 (a composite's tests, solver/composite.h)
#ifndef VIAB_SOLVER_MODELS_EXAMPLES_H_
#define VIAB_SOLVER_MODELS_EXAMPLES_H_

#include "solver/dynamics.h"

namespace viab {

// Registers the models above; the first Register error (a name already taken) is returned.
absl::Status RegisterExampleModels(ModelRegistry& registry);

// The double integrator's kernel in closed form: with braking authority a - b > 0 the
// state can stop before either wall iff x + y|y| / (2 (a - b)) stays in [-1, 1] (box
// |x| <= 1, |y| <= 1).
bool DoubleIntegratorViable(double x, double y, double a_minus_b);

// The lag integrator's kernel in closed form (|u| <= 1, |v| <= b < 1, box |x| <= 1, |y| <= 1):
// the full brake against the worst wind stops x before either wall.
bool LagIntegratorViable(double x, double y, double b, double k);

}  // namespace viab

#endif  // VIAB_SOLVER_MODELS_EXAMPLES_H_
