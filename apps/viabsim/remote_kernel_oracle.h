// The kernel service as a KernelOracle: viabsim's gRPC path. Feedback goes over one
// FeedbackStream per flight (a simulator's 50 Hz loop: no connection or call set-up per query),
// values over the unary Value call. Everything else in the simulator is the same code as
// with a kernel file.
#ifndef VIAB_APPS_VIABSIM_REMOTE_KERNEL_ORACLE_H_
#define VIAB_APPS_VIABSIM_REMOTE_KERNEL_ORACLE_H_

#include <memory>
#include <string>
#include <vector>

#include "client/viab_client.h"
#include "sim/viability/kernel_oracle.h"

namespace viab::sim {

class RemoteKernelOracle : public KernelOracle {
 public:
  // Connects, reads the kernel's metadata (GetKernel) and opens the feedback stream.
  static absl::StatusOr<std::unique_ptr<RemoteKernelOracle>> Connect(
      const client::ClientOptions& options, const std::string& kernel_name);

  const std::vector<Variable>& states() const override { return states_; }
  const std::vector<double>& lower() const override { return lower_; }
  const std::vector<double>& upper() const override { return upper_; }
  absl::StatusOr<double> Value(absl::Span<const double> x) override;
  absl::StatusOr<std::vector<double>> Values(
      const std::vector<std::vector<double>>& states) override;
  // One FeedbackStream message per decision: the service runs the policy's look-ahead
  // with the kernel's own model.
  absl::StatusOr<FeedbackResult> Feedback(absl::Span<const double> x, double tau,
                                          const CandidateSet& controls,
                                          const CandidateSet* disturbances,
                                          const FeedbackPolicy* policy) override;
  std::string Describe() const override { return describe_; }

 private:
  RemoteKernelOracle() = default;
  std::unique_ptr<client::ViabClient> client_;
  std::unique_ptr<client::FeedbackStream> stream_;
  std::string name_, describe_;
  std::vector<Variable> states_;
  std::vector<double> lower_, upper_;
};

}  // namespace viab::sim

#endif  // VIAB_APPS_VIABSIM_REMOTE_KERNEL_ORACLE_H_
