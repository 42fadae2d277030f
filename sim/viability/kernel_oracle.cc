#include "sim/viability/kernel_oracle.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "solver/composite.h"
#include "solver/kernel_io.h"

namespace viab::sim {

absl::StatusOr<std::vector<double>> KernelOracle::Values(
    const std::vector<std::vector<double>>& states) {
  std::vector<double> out;
  out.reserve(states.size());
  for (const std::vector<double>& x : states) {
    ASSIGN_OR_RETURN(double v, Value(x));
    out.push_back(v);
  }
  return out;
}

absl::StatusOr<std::unique_ptr<LocalKernelOracle>> LocalKernelOracle::Open(
    const std::string& path, const ModelRegistry& registry) {
  ASSIGN_OR_RETURN(Kernel kernel, ReadKernel(path));
  absl::StatusOr<std::unique_ptr<LocalKernelOracle>> oracle =
      FromKernel(std::move(kernel), registry);
  if (oracle.ok()) (*oracle)->describe_ = absl::StrCat("file ", path);
  return oracle;
}

absl::StatusOr<std::unique_ptr<LocalKernelOracle>> LocalKernelOracle::FromKernel(
    Kernel kernel, const ModelRegistry& registry) {
  ASSIGN_OR_RETURN(std::unique_ptr<Dynamics> model,
                   registry.Create(kernel.model, kernel.parameters));
  if (static_cast<int>(model->states().size()) != kernel.grid.dims()) {
    return absl::InvalidArgumentError(absl::StrCat("kernel '", kernel.name, "': model ",
                                                   kernel.model, " has ", model->states().size(),
                                                   " states, the grid ", kernel.grid.dims()));
  }
  RETURN_IF_ERROR(AttachPartModels(kernel, registry));  // a composite's CERTIFIED needs them
  std::string describe = absl::StrCat("kernel '", kernel.name, "'");
  return std::unique_ptr<LocalKernelOracle>(
      new LocalKernelOracle(std::move(kernel), std::move(model), std::move(describe)));
}

absl::StatusOr<double> LocalKernelOracle::Value(absl::Span<const double> x) {
  if (static_cast<int>(x.size()) != kernel_.grid.dims()) {
    return absl::InvalidArgumentError(
        absl::StrCat("state has ", x.size(), " entries, the kernel ", kernel_.grid.dims()));
  }
  for (size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i])) {
      return absl::InvalidArgumentError(absl::StrCat("state[", i, "] is not finite"));
    }
  }
  return kernel_.Value(x);
}

absl::StatusOr<FeedbackResult> LocalKernelOracle::Feedback(absl::Span<const double> x, double tau,
                                                           const CandidateSet& controls,
                                                           const CandidateSet* disturbances,
                                                           const FeedbackPolicy* policy) {
  return ComputeFeedback(kernel_, *model_, x, tau, &controls, disturbances, policy);
}

}  // namespace viab::sim
