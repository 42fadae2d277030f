// The gRPC services of viabd: viab.v1.KernelService, viab.v1.SolveService and the standard
// grpc.health.v1.Health. Synchronous handlers; every one works on an immutable kernel handle
// or a job snapshot, so none waits on a load or a solve.
#ifndef VIAB_SERVER_SERVICES_H_
#define VIAB_SERVER_SERVICES_H_

#include <atomic>
#include <string>

#include "absl/strings/string_view.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/kernel_store.h"
#include "server/solve_manager.h"
#include "viab/v1/kernel_service.grpc.pb.h"
#include "viab/v1/solve_service.grpc.pb.h"

namespace viab::server {

// absl and gRPC share the canonical status codes (same numbers).
grpc::Status ToGrpc(const absl::Status& status);

// Mutating calls need "authorization: Bearer TOKEN" when the server has a token.
class Authorizer {
 public:
  struct Result {
    grpc::Status status;  // OK or UNAUTHENTICATED
    // For the audit line: "not_required" (the server has no token), "missing", "invalid" or
    // "valid". Never the token itself.
    const char* token;
  };
  explicit Authorizer(std::string token) : token_(std::move(token)) {}
  Result Check(const grpc::ServerContext* context) const;

 private:
  const std::string token_;
};

// One `audit` line for a token-guarded call (SubmitSolve, CancelJob, DeleteKernel), whatever
// its outcome: who (the peer's address, whether a token came and was valid), what (the method,
// the kernel and / or job it named), when (the line's time) and the status it returned. Level
// info when it succeeded, warn otherwise.
void Audit(const grpc::ServerContext* context, absl::string_view method,
           const Authorizer::Result& auth, absl::string_view kernel, absl::string_view job,
           const grpc::Status& outcome);

class KernelServiceImpl final : public v1::KernelService::Service {
 public:
  KernelServiceImpl(KernelStore* store, const Authorizer* auth, int max_batch)
      : store_(store), auth_(auth), max_batch_(max_batch) {}

  grpc::Status ListKernels(grpc::ServerContext*, const v1::ListKernelsRequest*,
                           v1::ListKernelsResponse*) override;
  grpc::Status GetKernel(grpc::ServerContext*, const v1::GetKernelRequest*,
                         v1::KernelInfo*) override;
  grpc::Status DeleteKernel(grpc::ServerContext*, const v1::DeleteKernelRequest*,
                            v1::DeleteKernelResponse*) override;
  grpc::Status Value(grpc::ServerContext*, const v1::ValueRequest*, v1::ValueResponse*) override;
  grpc::Status Feedback(grpc::ServerContext*, const v1::FeedbackRequest*,
                        v1::FeedbackResponse*) override;
  grpc::Status FeedbackStream(
      grpc::ServerContext*,
      grpc::ServerReaderWriter<v1::FeedbackResponse, v1::FeedbackRequest>*) override;
  grpc::Status GetSlice(grpc::ServerContext*, const v1::GetSliceRequest*,
                        v1::SliceResponse*) override;
  grpc::Status Download(grpc::ServerContext*, const v1::DownloadRequest*,
                        grpc::ServerWriter<v1::DownloadChunk>*) override;

 private:
  absl::Status DoFeedback(grpc::ServerContext* context, const v1::FeedbackRequest& request,
                          v1::FeedbackResponse* response) const;

  KernelStore* const store_;
  const Authorizer* const auth_;
  const int max_batch_;
};

class SolveServiceImpl final : public v1::SolveService::Service {
 public:
  SolveServiceImpl(SolveManager* manager, const Authorizer* auth, const std::atomic<bool>* stopping)
      : manager_(manager), auth_(auth), stopping_(stopping) {}

  grpc::Status SubmitSolve(grpc::ServerContext*, const v1::SubmitSolveRequest*, v1::Job*) override;
  grpc::Status GetJob(grpc::ServerContext*, const v1::GetJobRequest*, v1::Job*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const v1::GetJobRequest*,
                        grpc::ServerWriter<v1::Job>*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const v1::CancelJobRequest*, v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*,
                        v1::ListJobsResponse*) override;

 private:
  SolveManager* const manager_;
  const Authorizer* const auth_;
  const std::atomic<bool>* const stopping_;
};

// SERVING for "" and the two viab services while the server runs, NOT_SERVING once it
// drains; SERVICE_UNKNOWN (Watch) / NOT_FOUND (Check) for other names.
class HealthServiceImpl final : public grpc::health::v1::Health::Service {
 public:
  explicit HealthServiceImpl(const std::atomic<bool>* stopping) : stopping_(stopping) {}
  grpc::Status Check(grpc::ServerContext*, const grpc::health::v1::HealthCheckRequest*,
                     grpc::health::v1::HealthCheckResponse*) override;
  grpc::Status Watch(grpc::ServerContext*, const grpc::health::v1::HealthCheckRequest*,
                     grpc::ServerWriter<grpc::health::v1::HealthCheckResponse>*) override;

 private:
  const std::atomic<bool>* const stopping_;
};

}  // namespace viab::server

#endif  // VIAB_SERVER_SERVICES_H_
