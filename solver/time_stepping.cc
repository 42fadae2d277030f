#include "solver/time_stepping.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace viab {

absl::StatusOr<UniformStep> ChooseUniformStep(const SolverSettings& settings,
                                              double min_stable_step) {
  UniformStep step;
  // The CFL bound itself; FIXED may go up to it.
  const double bound = min_stable_step / kLocalCflNumber;
  if (settings.time_step == TimeStepKind::kFixed) {
    if (settings.fixed_delta > bound * (1 + 1e-12)) {
      return absl::InvalidArgumentError(
          absl::StrCat("solver.fixed_delta_s: ", settings.fixed_delta,
                       " s violates the CFL condition of this grid (largest stable step ", bound,
                       " s); use a smaller step or time_step GLOBAL_CFL"));
    }
    step.delta = settings.fixed_delta;
  } else {
    step.delta = kCflNumber * bound;
  }
  if (settings.horizon > 0) {
    step.steps = static_cast<uint64_t>(std::ceil(settings.horizon / step.delta - 1e-9));
    if (step.steps == 0) step.steps = 1;
    step.delta = settings.horizon / static_cast<double>(step.steps);
  }
  return step;
}

}  // namespace viab
