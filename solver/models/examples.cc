#include "solver/models/examples.h"

#include "base/status_macros.h"

namespace viab {

absl::Status RegisterDoubleIntegrator(ModelRegistry& registry);
absl::Status RegisterAir3d(ModelRegistry& registry);
absl::Status RegisterLinearChain(ModelRegistry& registry);
absl::Status RegisterLagIntegrator(ModelRegistry& registry);
absl::Status RegisterCoupledIntegrators(ModelRegistry& registry);

absl::Status RegisterExampleModels(ModelRegistry& registry) {
  RETURN_IF_ERROR(RegisterDoubleIntegrator(registry));
  RETURN_IF_ERROR(RegisterAir3d(registry));
  RETURN_IF_ERROR(RegisterLinearChain(registry));
  RETURN_IF_ERROR(RegisterLagIntegrator(registry));
  return RegisterCoupledIntegrators(registry);
}

}  // namespace viab
