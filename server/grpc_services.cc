#include "server/grpc_services.h"

namespace viab::server {

std::optional<std::string> GrpcCall::Authorization() const {
  const auto& md = context_->client_metadata();
  auto it = md.find("authorization");
  if (it == md.end()) return std::nullopt;
  return std::string(it->second.data(), it->second.size());
}

namespace {
// A server stream's writer as a Writer.
template <typename T, typename W>
Writer<T> WriteTo(W* writer) {
  return [writer](const T& message) { return writer->Write(message); };
}
}  // namespace

// KernelService.

grpc::Status GrpcKernelService::ListKernels(grpc::ServerContext* c,
                                            const v1::ListKernelsRequest* request,
                                            v1::ListKernelsResponse* response) {
  return impl_->ListKernels(GrpcCall(c), request, response);
}
grpc::Status GrpcKernelService::GetKernel(grpc::ServerContext* c,
                                          const v1::GetKernelRequest* request,
                                          v1::KernelInfo* response) {
  return impl_->GetKernel(GrpcCall(c), request, response);
}
grpc::Status GrpcKernelService::DeleteKernel(grpc::ServerContext* c,
                                             const v1::DeleteKernelRequest* request,
                                             v1::DeleteKernelResponse* response) {
  return impl_->DeleteKernel(GrpcCall(c), request, response);
}
grpc::Status GrpcKernelService::Value(grpc::ServerContext* c, const v1::ValueRequest* request,
                                      v1::ValueResponse* response) {
  return impl_->Value(GrpcCall(c), request, response);
}
grpc::Status GrpcKernelService::Feedback(grpc::ServerContext* c, const v1::FeedbackRequest* request,
                                         v1::FeedbackResponse* response) {
  return impl_->Feedback(GrpcCall(c), request, response);
}
grpc::Status GrpcKernelService::FeedbackStream(
    grpc::ServerContext* c,
    grpc::ServerReaderWriter<v1::FeedbackResponse, v1::FeedbackRequest>* stream) {
  return impl_->FeedbackStream(
      GrpcCall(c), [stream](v1::FeedbackRequest* r) { return stream->Read(r); },
      WriteTo<v1::FeedbackResponse>(stream));
}
grpc::Status GrpcKernelService::GetSlice(grpc::ServerContext* c, const v1::GetSliceRequest* request,
                                         v1::SliceResponse* response) {
  return impl_->GetSlice(GrpcCall(c), request, response);
}
grpc::Status GrpcKernelService::Rollout(grpc::ServerContext* c, const v1::RolloutRequest* request,
                                        v1::RolloutResponse* response) {
  return impl_->Rollout(GrpcCall(c), request, response);
}
grpc::Status GrpcKernelService::Download(grpc::ServerContext* c, const v1::DownloadRequest* request,
                                         grpc::ServerWriter<v1::DownloadChunk>* writer) {
  return impl_->Download(GrpcCall(c), request, WriteTo<v1::DownloadChunk>(writer));
}

// SolveService.

grpc::Status GrpcSolveService::SubmitSolve(grpc::ServerContext* c,
                                           const v1::SubmitSolveRequest* request, v1::Job* job) {
  return impl_->SubmitSolve(GrpcCall(c), request, job);
}
grpc::Status GrpcSolveService::GetJob(grpc::ServerContext* c, const v1::GetJobRequest* request,
                                      v1::Job* job) {
  return impl_->GetJob(GrpcCall(c), request, job);
}
grpc::Status GrpcSolveService::WatchJob(grpc::ServerContext* c, const v1::GetJobRequest* request,
                                        grpc::ServerWriter<v1::Job>* writer) {
  return impl_->WatchJob(GrpcCall(c), request, WriteTo<v1::Job>(writer));
}
grpc::Status GrpcSolveService::CancelJob(grpc::ServerContext* c,
                                         const v1::CancelJobRequest* request, v1::Job* job) {
  return impl_->CancelJob(GrpcCall(c), request, job);
}
grpc::Status GrpcSolveService::ListJobs(grpc::ServerContext* c, const v1::ListJobsRequest* request,
                                        v1::ListJobsResponse* response) {
  return impl_->ListJobs(GrpcCall(c), request, response);
}
grpc::Status GrpcSolveService::DeleteJob(grpc::ServerContext* c,
                                         const v1::DeleteJobRequest* request,
                                         v1::DeleteJobResponse* response) {
  return impl_->DeleteJob(GrpcCall(c), request, response);
}

// Health.

grpc::Status GrpcHealthService::Check(grpc::ServerContext* c,
                                      const grpc::health::v1::HealthCheckRequest* request,
                                      grpc::health::v1::HealthCheckResponse* response) {
  return impl_->Check(GrpcCall(c), request, response);
}
grpc::Status GrpcHealthService::Watch(
    grpc::ServerContext* c, const grpc::health::v1::HealthCheckRequest* request,
    grpc::ServerWriter<grpc::health::v1::HealthCheckResponse>* writer) {
  return impl_->Watch(GrpcCall(c), request, WriteTo<grpc::health::v1::HealthCheckResponse>(writer));
}

}  // namespace viab::server
