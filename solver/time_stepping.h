// The pseudo-time step delta of eq. (9). The update is a convex combination of
// neighbour values, hence monotone and stable, when delta * sum_i |f_i| / h_i <= 1 for
// every (u, v) at the node. The fixed point of (9) does not depend on delta, so each node
// may take its own largest stable step (LOCAL_CFL); a finite horizon needs one uniform
// step that divides the horizon.
#ifndef VIAB_SOLVER_TIME_STEPPING_H_
#define VIAB_SOLVER_TIME_STEPPING_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "solver/problem.h"

namespace viab {

// Largest step taken anywhere: bounds a node where f vanishes for every (u, v).
constexpr double kMaxStep = 1e3;

// LOCAL_CFL's step at a node: kLocalCflNumber / max_rate, where max_rate =
// max_{u,v} sum_i |f_i| / h_i at the node.
inline double LocalStableStep(double max_rate) {
  return max_rate * kMaxStep > kLocalCflNumber ? kLocalCflNumber / max_rate : kMaxStep;
}

struct UniformStep {
  double delta = 0;
  uint64_t steps = 0;  // finite horizon only: steps * delta == horizon
};

// The step for GLOBAL_CFL (kCflNumber of the bound) / FIXED / a finite horizon, given the
// smallest LocalStableStep over the grid; FIXED above the bound is refused, naming it.
absl::StatusOr<UniformStep> ChooseUniformStep(const SolverSettings& settings,
                                              double min_stable_step);

}  // namespace viab

#endif  // VIAB_SOLVER_TIME_STEPPING_H_
