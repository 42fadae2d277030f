#include "apps/viabsim/remote_kernel_oracle.h"

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace viab::sim {

absl::StatusOr<std::unique_ptr<RemoteKernelOracle>> RemoteKernelOracle::Connect(
    const client::ClientOptions& options, const std::string& kernel_name) {
  std::unique_ptr<RemoteKernelOracle> o(new RemoteKernelOracle);
  ASSIGN_OR_RETURN(std::unique_ptr<client::ViabClient> c, client::ViabClient::Connect(options));
  o->client_ = std::move(c);
  ASSIGN_OR_RETURN(v1::KernelInfo info, o->client_->GetKernel(kernel_name));
  for (const v1::AxisInfo& a : info.axes()) {
    o->states_.push_back({a.name(), a.unit()});
    o->lower_.push_back(a.lower());
    o->upper_.push_back(a.upper());
  }
  ASSIGN_OR_RETURN(std::unique_ptr<client::FeedbackStream> s,
                   o->client_->OpenFeedbackStream(kernel_name));
  o->stream_ = std::move(s);
  o->name_ = kernel_name;
  o->describe_ = absl::StrCat("kernel '", kernel_name, "' on viabd at ", options.target);
  return o;
}

absl::StatusOr<std::vector<double>> RemoteKernelOracle::Values(
    const std::vector<std::vector<double>>& states) {
  absl::StatusOr<std::vector<double>> v = client_->Value(name_, states);
  if (!v.ok()) return v.status();
  if (v->size() != states.size()) return absl::InternalError("Value: answer count differs");
  return v;
}

absl::StatusOr<double> RemoteKernelOracle::Value(absl::Span<const double> x) {
  absl::StatusOr<std::vector<double>> v =
      client_->Value(name_, {std::vector<double>(x.begin(), x.end())});
  if (!v.ok()) return v.status();
  if (v->size() != 1) return absl::InternalError("Value: expected one answer");
  return (*v)[0];
}

absl::StatusOr<FeedbackResult> RemoteKernelOracle::Feedback(absl::Span<const double> x, double tau,
                                                            const CandidateSet& controls,
                                                            const CandidateSet* disturbances,
                                                            const FeedbackPolicy* policy) {
  client::FeedbackQuery q;
  q.x.assign(x.begin(), x.end());
  q.tau = tau;
  q.controls = controls.all_values();
  if (disturbances != nullptr) q.disturbances = disturbances->all_values();
  if (policy != nullptr) q.policy = FeedbackPolicyToProto(*policy);
  ASSIGN_OR_RETURN(std::vector<client::FeedbackAnswer> a, stream_->Query({q}));
  if (a.size() != 1) return absl::InternalError("Feedback: expected one answer");
  FeedbackResult r;
  r.u = a[0].u;
  r.v = a[0].v;
  r.value = a[0].value;
  r.minmax = a[0].minmax;
  r.maxmin = a[0].maxmin;
  r.lookahead_max = a[0].lookahead_max;
  r.tied_controls = a[0].tied_controls;
  r.overriding = a[0].overriding;
  return r;
}

}  // namespace viab::sim
