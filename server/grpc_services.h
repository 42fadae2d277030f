// The gRPC transport of viabd's services: grpc::Service classes whose every method wraps its
// ServerContext into a `Call` and runs the one implementation in server/services.h (the HTTP
// API, server/http_api.h, runs the same).
#ifndef VIAB_SERVER_GRPC_SERVICES_H_
#define VIAB_SERVER_GRPC_SERVICES_H_

#include <optional>
#include <string>

#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "server/services.h"
#include "viab/v1/kernel_service.grpc.pb.h"
#include "viab/v1/solve_service.grpc.pb.h"

namespace viab::server {

// A gRPC call as the handlers see it.
class GrpcCall final : public Call {
 public:
  explicit GrpcCall(const grpc::ServerContext* context) : context_(context) {}
  std::string Peer() const override { return context_->peer(); }
  std::optional<std::string> Authorization() const override;
  bool IsCancelled() const override { return context_->IsCancelled(); }
  bool DeadlinePassed() const override {
    return context_->deadline() <= std::chrono::system_clock::now();
  }

 private:
  const grpc::ServerContext* const context_;
};

class GrpcKernelService final : public v1::KernelService::Service {
 public:
  explicit GrpcKernelService(KernelServiceImpl* impl) : impl_(impl) {}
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
  grpc::Status Rollout(grpc::ServerContext*, const v1::RolloutRequest*,
                       v1::RolloutResponse*) override;

 private:
  KernelServiceImpl* const impl_;
};

class GrpcSolveService final : public v1::SolveService::Service {
 public:
  explicit GrpcSolveService(SolveServiceImpl* impl) : impl_(impl) {}
  grpc::Status SubmitSolve(grpc::ServerContext*, const v1::SubmitSolveRequest*, v1::Job*) override;
  grpc::Status GetJob(grpc::ServerContext*, const v1::GetJobRequest*, v1::Job*) override;
  grpc::Status WatchJob(grpc::ServerContext*, const v1::GetJobRequest*,
                        grpc::ServerWriter<v1::Job>*) override;
  grpc::Status CancelJob(grpc::ServerContext*, const v1::CancelJobRequest*, v1::Job*) override;
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*,
                        v1::ListJobsResponse*) override;
  grpc::Status DeleteJob(grpc::ServerContext*, const v1::DeleteJobRequest*,
                         v1::DeleteJobResponse*) override;

 private:
  SolveServiceImpl* const impl_;
};

class GrpcHealthService final : public grpc::health::v1::Health::Service {
 public:
  explicit GrpcHealthService(HealthServiceImpl* impl) : impl_(impl) {}
  grpc::Status Check(grpc::ServerContext*, const grpc::health::v1::HealthCheckRequest*,
                     grpc::health::v1::HealthCheckResponse*) override;
  grpc::Status Watch(grpc::ServerContext*, const grpc::health::v1::HealthCheckRequest*,
                     grpc::ServerWriter<grpc::health::v1::HealthCheckResponse>*) override;

 private:
  HealthServiceImpl* const impl_;
};

}  // namespace viab::server

#endif  // VIAB_SERVER_GRPC_SERVICES_H_
