// The services of viabd: viab.v1.KernelService, viab.v1.SolveService and the standard
// grpc.health.v1.Health. Synchronous handlers; every one works on an immutable kernel handle
// or a job snapshot, so none waits on a load or a solve.
//
// One implementation, two transports: the handlers take a `Call` (who asks, with which
// token, whether they still wait) instead of a grpc::ServerContext, so that the gRPC services
// (server/grpc_services.h) and the HTTP/JSON API (server/http_api.h) run the same code, with the
// same checks and the same messages.
#ifndef VIAB_SERVER_SERVICES_H_
#define VIAB_SERVER_SERVICES_H_

#include <atomic>
#include <functional>
#include <optional>
#include <string>

#include "absl/strings/string_view.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/support/status.h"
#include "server/kernel_store.h"
#include "server/solve_manager.h"
#include "viab/v1/kernel_service.grpc.pb.h"
#include "viab/v1/solve_service.grpc.pb.h"

namespace viab::server {

// absl and gRPC share the canonical status codes (same numbers).
grpc::Status ToGrpc(const absl::Status& status);

// What a handler needs of the call that carries it, whichever transport carries it.
class Call {
 public:
  virtual ~Call() = default;
  // The client's address, for the audit line ("ipv4:127.0.0.1:5000").
  virtual std::string Peer() const = 0;
  // The "authorization" metadata (gRPC) or header (HTTP); nullopt when the call has none.
  virtual std::optional<std::string> Authorization() const = 0;
  // The client went away, or the call's deadline passed.
  virtual bool IsCancelled() const = 0;
  virtual bool DeadlinePassed() const = 0;
};

// A server-streaming method's sink: false when the client has gone (stop writing).
template <typename T>
using Writer = std::function<bool(const T&)>;

// Mutating calls need "authorization: Bearer TOKEN" when the server has a token (the scheme's
// name in any case, RFC 7235).
class Authorizer {
 public:
  struct Result {
    grpc::Status status;  // OK or UNAUTHENTICATED
    // For the audit line: "not_required" (the server has no token), "missing", "invalid" or
    // "valid". Never the token itself.
    const char* token;
  };
  explicit Authorizer(std::string token) : token_(std::move(token)) {}
  Result Check(const Call& call) const;

 private:
  const std::string token_;
};

// One `audit` line for a token-guarded call (SubmitSolve, CancelJob, DeleteKernel), whatever
// its outcome: who (the peer's address, whether a token came and was valid), what (the method,
// the kernel and / or job it named), when (the line's time) and the status it returned. Level
// info when it succeeded, warn otherwise.
void Audit(const Call& call, absl::string_view method, const Authorizer::Result& auth,
           absl::string_view kernel, absl::string_view job, const grpc::Status& outcome);

// viab.v1.KernelService's methods.
class KernelServiceImpl {
 public:
  KernelServiceImpl(KernelStore* store, const Authorizer* auth, int max_batch)
      : store_(store), auth_(auth), max_batch_(max_batch) {}

  grpc::Status ListKernels(const Call&, const v1::ListKernelsRequest*, v1::ListKernelsResponse*);
  grpc::Status GetKernel(const Call&, const v1::GetKernelRequest*, v1::KernelInfo*);
  grpc::Status DeleteKernel(const Call&, const v1::DeleteKernelRequest*, v1::DeleteKernelResponse*);
  grpc::Status Value(const Call&, const v1::ValueRequest*, v1::ValueResponse*);
  grpc::Status Feedback(const Call&, const v1::FeedbackRequest*, v1::FeedbackResponse*);
  // `read` fills the next request, false at the stream's end.
  grpc::Status FeedbackStream(const Call&, const std::function<bool(v1::FeedbackRequest*)>& read,
                              const Writer<v1::FeedbackResponse>& write);
  grpc::Status GetSlice(const Call&, const v1::GetSliceRequest*, v1::SliceResponse*);
  grpc::Status Download(const Call&, const v1::DownloadRequest*,
                        const Writer<v1::DownloadChunk>& write);
  // Flies the kernel's model (solver/rollout.h); the limits are RolloutRequest's.
  grpc::Status Rollout(const Call&, const v1::RolloutRequest*, v1::RolloutResponse*);

 private:
  absl::Status DoFeedback(const Call& call, const v1::FeedbackRequest& request,
                          v1::FeedbackResponse* response) const;

  KernelStore* const store_;
  const Authorizer* const auth_;
  const int max_batch_;
};

// viab.v1.SolveService's methods.
class SolveServiceImpl {
 public:
  SolveServiceImpl(SolveManager* manager, const Authorizer* auth, const std::atomic<bool>* stopping)
      : manager_(manager), auth_(auth), stopping_(stopping) {}

  grpc::Status SubmitSolve(const Call&, const v1::SubmitSolveRequest*, v1::Job*);
  grpc::Status GetJob(const Call&, const v1::GetJobRequest*, v1::Job*);
  grpc::Status WatchJob(const Call&, const v1::GetJobRequest*, const Writer<v1::Job>& write);
  grpc::Status CancelJob(const Call&, const v1::CancelJobRequest*, v1::Job*);
  grpc::Status ListJobs(const Call&, const v1::ListJobsRequest*, v1::ListJobsResponse*);
  grpc::Status DeleteJob(const Call&, const v1::DeleteJobRequest*, v1::DeleteJobResponse*);

 private:
  SolveManager* const manager_;
  const Authorizer* const auth_;
  const std::atomic<bool>* const stopping_;
};

// SERVING for "" and the two viab services while the server runs, NOT_SERVING once it
// drains; SERVICE_UNKNOWN (Watch) / NOT_FOUND (Check) for other names.
class HealthServiceImpl {
 public:
  explicit HealthServiceImpl(const std::atomic<bool>* stopping) : stopping_(stopping) {}
  grpc::Status Check(const Call&, const grpc::health::v1::HealthCheckRequest*,
                     grpc::health::v1::HealthCheckResponse*);
  grpc::Status Watch(const Call&, const grpc::health::v1::HealthCheckRequest*,
                     const Writer<grpc::health::v1::HealthCheckResponse>& write);

 private:
  const std::atomic<bool>* const stopping_;
};

}  // namespace viab::server

#endif  // VIAB_SERVER_SERVICES_H_
