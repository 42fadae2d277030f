// Where a simulator gets its kernel answers from. The viability controller asks only two
// questions of a kernel, the value L^h[V](x) and the feedback of eqs. (12)/(13), so the
// in-process kernel (an HDF5 file loaded here) and the kernel service (gRPC, viabd) are two
// implementations of this one small interface and the rest of the simulator is the same code.
#ifndef VIAB_SIM_VIABILITY_KERNEL_ORACLE_H_
#define VIAB_SIM_VIABILITY_KERNEL_ORACLE_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "solver/dynamics.h"
#include "solver/feedback.h"
#include "solver/kernel.h"
#include "solver/sets.h"

namespace viab::sim {

class KernelOracle {
 public:
  virtual ~KernelOracle() = default;
  // Number of kernel states and their names/units (the model's).
  virtual const std::vector<Variable>& states() const = 0;
  // The kernel's state box (grid bounds), per state, in the model's units.
  virtual const std::vector<double>& lower() const = 0;
  virtual const std::vector<double>& upper() const = 0;
  virtual absl::StatusOr<double> Value(absl::Span<const double> x) = 0;
  // Values at many states at once (one round trip for the kernel service); each state has
  // states().size() entries. The default asks Value for each.
  virtual absl::StatusOr<std::vector<double>> Values(
      const std::vector<std::vector<double>>& states);
  // Eqs. (12)/(13) at x over the given candidate sets (the disturbance set: the kernel's
  // own when null), decided by the policy (plain when null; solver/feedback.h): the oracle
  // knows the kernel's model, so a look-ahead is one call, in process or on the service.
  virtual absl::StatusOr<FeedbackResult> Feedback(absl::Span<const double> x, double tau,
                                                  const CandidateSet& controls,
                                                  const CandidateSet* disturbances,
                                                  const FeedbackPolicy* policy) = 0;
  // A human-readable account of where the kernel lives (file path or server address).
  virtual std::string Describe() const = 0;
};

// A kernel file loaded into this process; the model is rebuilt from the registry with the
// kernel's own parameters, so the feedback uses exactly the dynamics the kernel was solved for.
class LocalKernelOracle : public KernelOracle {
 public:
  static absl::StatusOr<std::unique_ptr<LocalKernelOracle>> Open(const std::string& path,
                                                                 const ModelRegistry& registry);
  static absl::StatusOr<std::unique_ptr<LocalKernelOracle>> FromKernel(
      Kernel kernel, const ModelRegistry& registry);

  const std::vector<Variable>& states() const override { return model_->states(); }
  const std::vector<double>& lower() const override { return lower_; }
  const std::vector<double>& upper() const override { return upper_; }
  absl::StatusOr<double> Value(absl::Span<const double> x) override;
  absl::StatusOr<FeedbackResult> Feedback(absl::Span<const double> x, double tau,
                                          const CandidateSet& controls,
                                          const CandidateSet* disturbances,
                                          const FeedbackPolicy* policy) override;
  std::string Describe() const override { return describe_; }
  const Kernel& kernel() const { return kernel_; }

 private:
  LocalKernelOracle(Kernel kernel, std::unique_ptr<Dynamics> model, std::string describe)
      : kernel_(std::move(kernel)), model_(std::move(model)), describe_(std::move(describe)) {
    for (int i = 0; i < kernel_.grid.dims(); ++i) {
      lower_.push_back(kernel_.grid.axis(i).lower);
      upper_.push_back(kernel_.grid.axis(i).upper);
    }
  }
  Kernel kernel_;
  std::unique_ptr<Dynamics> model_;
  std::string describe_;
  std::vector<double> lower_, upper_;
};

}  // namespace viab::sim

#endif  // VIAB_SIM_VIABILITY_KERNEL_ORACLE_H_
