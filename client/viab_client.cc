#include "client/viab_client.h"

#include <chrono>
#include <cstdio>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "base/file.h"
#include "base/status_macros.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "viab/v1/kernel_service.grpc.pb.h"
#include "viab/v1/solve_service.grpc.pb.h"

namespace viab::client {

absl::Status FromGrpc(int code, const std::string& message) {
  if (code == 0) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(code), message);
}

namespace {

absl::Status FromGrpc(const grpc::Status& s) {
  return viab::client::FromGrpc(static_cast<int>(s.error_code()), s.error_message());
}

void FillQuery(const FeedbackQuery& q, v1::FeedbackQuery* out) {
  out->mutable_state()->mutable_x()->Add(q.x.begin(), q.x.end());
  out->set_tau(q.tau);
  for (const auto& c : q.controls) out->add_controls()->mutable_values()->Add(c.begin(), c.end());
  for (const auto& d : q.disturbances) {
    out->add_disturbances()->mutable_values()->Add(d.begin(), d.end());
  }
  if (q.policy) *out->mutable_policy() = *q.policy;
}

std::vector<FeedbackAnswer> ReadAnswers(const v1::FeedbackResponse& r) {
  std::vector<FeedbackAnswer> out(r.results_size());
  for (int i = 0; i < r.results_size(); ++i) {
    const v1::FeedbackResult& x = r.results(i);
    out[i].u.assign(x.u().begin(), x.u().end());
    out[i].v.assign(x.v().begin(), x.v().end());
    out[i].value = x.value();
    out[i].minmax = x.minmax();
    out[i].maxmin = x.maxmin();
    out[i].lookahead_max = x.lookahead_max();
    out[i].tied_controls = static_cast<int>(x.tied_controls());
    out[i].overriding = x.overriding();
  }
  return out;
}

class StreamImpl : public FeedbackStream {
 public:
  StreamImpl(
      std::unique_ptr<grpc::ClientContext> context,
      std::unique_ptr<grpc::ClientReaderWriter<v1::FeedbackRequest, v1::FeedbackResponse>> stream,
      std::string kernel)
      : context_(std::move(context)), stream_(std::move(stream)), kernel_(std::move(kernel)) {}
  ~StreamImpl() override {
    if (!closed_) {
      context_->TryCancel();
      (void)stream_->Finish();
    }
  }

  absl::StatusOr<std::vector<FeedbackAnswer>> Query(
      const std::vector<FeedbackQuery>& queries) override {
    if (closed_) return absl::FailedPreconditionError("feedback stream: closed");
    v1::FeedbackRequest request;
    request.set_kernel(kernel_);
    request.set_tag(++tag_);
    for (const FeedbackQuery& q : queries) FillQuery(q, request.add_queries());
    v1::FeedbackResponse response;
    if (!stream_->Write(request) || !stream_->Read(&response)) {
      // The server ended the stream: its status says why (e.g. INVALID_ARGUMENT).
      closed_ = true;
      absl::Status s = FromGrpc(stream_->Finish());
      return s.ok() ? absl::UnavailableError("feedback stream: ended by the server") : s;
    }
    if (response.tag() != tag_) {
      return absl::InternalError(
          absl::StrCat("feedback stream: answer for tag ", response.tag(), ", expected ", tag_));
    }
    // The server answered this request with an error; the stream stays open for the next.
    if (response.has_error()) {
      return viab::client::FromGrpc(response.error().code(), response.error().message());
    }
    return ReadAnswers(response);
  }

  absl::Status Close() override {
    if (closed_) return absl::OkStatus();
    closed_ = true;
    stream_->WritesDone();
    return FromGrpc(stream_->Finish());
  }

 private:
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientReaderWriter<v1::FeedbackRequest, v1::FeedbackResponse>> stream_;
  std::string kernel_;
  uint64_t tag_ = 0;
  bool closed_ = false;
};

class ClientImpl : public ViabClient {
 public:
  ClientImpl(ClientOptions options, std::shared_ptr<grpc::Channel> channel)
      : options_(std::move(options)),
        channel_(channel),
        kernels_(v1::KernelService::NewStub(channel)),
        solves_(v1::SolveService::NewStub(channel)),
        health_(grpc::health::v1::Health::NewStub(channel)) {}

  const ClientOptions& options() const override { return options_; }

  absl::StatusOr<std::string> Health(const std::string& service) override {
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    grpc::health::v1::HealthCheckResponse response;
    auto ctx = Context(true);
    grpc::Status s = health_->Check(ctx.get(), request, &response);
    if (!s.ok()) return FromGrpc(s);
    return grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status());
  }

  absl::StatusOr<std::vector<v1::KernelSummary>> ListKernels() override {
    v1::ListKernelsResponse response;
    auto ctx = Context(true);
    grpc::Status s = kernels_->ListKernels(ctx.get(), {}, &response);
    if (!s.ok()) return FromGrpc(s);
    return std::vector<v1::KernelSummary>(response.kernels().begin(), response.kernels().end());
  }

  absl::StatusOr<v1::KernelInfo> GetKernel(const std::string& name) override {
    v1::GetKernelRequest request;
    request.set_name(name);
    v1::KernelInfo info;
    auto ctx = Context(true);
    grpc::Status s = kernels_->GetKernel(ctx.get(), request, &info);
    if (!s.ok()) return FromGrpc(s);
    return info;
  }

  absl::Status DeleteKernel(const std::string& name) override {
    v1::DeleteKernelRequest request;
    request.set_name(name);
    v1::DeleteKernelResponse response;
    auto ctx = Context(true);
    return FromGrpc(kernels_->DeleteKernel(ctx.get(), request, &response));
  }

  absl::StatusOr<std::vector<double>> Value(
      const std::string& kernel, const std::vector<std::vector<double>>& states) override {
    v1::ValueRequest request;
    request.set_kernel(kernel);
    for (const auto& x : states) request.add_states()->mutable_x()->Add(x.begin(), x.end());
    v1::ValueResponse response;
    auto ctx = Context(true);
    grpc::Status s = kernels_->Value(ctx.get(), request, &response);
    if (!s.ok()) return FromGrpc(s);
    return std::vector<double>(response.values().begin(), response.values().end());
  }

  absl::StatusOr<std::vector<FeedbackAnswer>> Feedback(
      const std::string& kernel, const std::vector<FeedbackQuery>& queries) override {
    v1::FeedbackRequest request;
    request.set_kernel(kernel);
    for (const FeedbackQuery& q : queries) FillQuery(q, request.add_queries());
    v1::FeedbackResponse response;
    auto ctx = Context(true);
    grpc::Status s = kernels_->Feedback(ctx.get(), request, &response);
    if (!s.ok()) return FromGrpc(s);
    return ReadAnswers(response);
  }

  absl::StatusOr<std::unique_ptr<FeedbackStream>> OpenFeedbackStream(
      const std::string& kernel) override {
    auto ctx = Context(false);
    auto stream = kernels_->FeedbackStream(ctx.get());
    if (!stream) return absl::UnavailableError("feedback stream: cannot open");
    return std::unique_ptr<FeedbackStream>(
        new StreamImpl(std::move(ctx), std::move(stream), kernel));
  }

  absl::StatusOr<v1::SliceResponse> GetSlice(const std::string& kernel, const std::string& x_axis,
                                             const std::string& y_axis,
                                             const std::map<std::string, double>& at) override {
    v1::GetSliceRequest request;
    request.set_kernel(kernel);
    request.set_x_axis(x_axis);
    request.set_y_axis(y_axis);
    for (const auto& [k, v] : at) (*request.mutable_at())[k] = v;
    v1::SliceResponse response;
    auto ctx = Context(true);
    grpc::Status s = kernels_->GetSlice(ctx.get(), request, &response);
    if (!s.ok()) return FromGrpc(s);
    return response;
  }

  absl::StatusOr<v1::RolloutResponse> Rollout(const v1::RolloutRequest& request) override {
    v1::RolloutResponse response;
    auto ctx = Context(true);
    grpc::Status s = kernels_->Rollout(ctx.get(), request, &response);
    if (!s.ok()) return FromGrpc(s);
    return response;
  }

  absl::StatusOr<uint64_t> Download(
      const std::string& kernel, const std::string& path,
      const std::function<void(uint64_t, uint64_t)>& on_chunk) override {
    v1::DownloadRequest request;
    request.set_kernel(kernel);
    auto ctx = Context(false);
    auto reader = kernels_->Download(ctx.get(), request);
    const std::string tmp = path + ".part";
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return absl::InvalidArgumentError(absl::StrCat(path, ": cannot write"));
    v1::DownloadChunk chunk;
    uint64_t received = 0, total = 0;
    bool bad_offset = false;
    while (reader->Read(&chunk)) {
      if (chunk.offset() != received) {
        bad_offset = true;
        ctx->TryCancel();
        break;
      }
      out.write(chunk.data().data(), static_cast<std::streamsize>(chunk.data().size()));
      received += chunk.data().size();
      total = chunk.total_bytes();
      if (on_chunk) on_chunk(received, total);
    }
    grpc::Status s = reader->Finish();
    out.close();
    if (bad_offset || !s.ok() || !out || received != total) {
      std::remove(tmp.c_str());
      if (bad_offset) return absl::DataLossError("download: chunks out of order");
      if (!s.ok()) return FromGrpc(s);
      if (!out) return absl::DataLossError(absl::StrCat(path, ": write failed"));
      return absl::DataLossError(absl::StrCat("download: got ", received, " of ", total, " bytes"));
    }
    // Only a whole, synced file takes the target's name (and the .part goes on failure).
    RETURN_IF_ERROR(base::CommitFileAtomically(tmp, path));
    return received;
  }

  absl::StatusOr<v1::Job> SubmitSolve(const v1::ProblemSpec& spec,
                                      const std::string& name) override {
    v1::SubmitSolveRequest request;
    *request.mutable_spec() = spec;
    request.set_name(name);
    v1::Job job;
    auto ctx = Context(true);
    grpc::Status s = solves_->SubmitSolve(ctx.get(), request, &job);
    if (!s.ok()) return FromGrpc(s);
    return job;
  }

  absl::StatusOr<v1::Job> GetJob(const std::string& id) override {
    v1::GetJobRequest request;
    request.set_id(id);
    v1::Job job;
    auto ctx = Context(true);
    grpc::Status s = solves_->GetJob(ctx.get(), request, &job);
    if (!s.ok()) return FromGrpc(s);
    return job;
  }

  absl::StatusOr<std::vector<v1::Job>> ListJobs() override {
    std::vector<v1::Job> jobs;
    v1::ListJobsRequest request;
    do {
      v1::ListJobsResponse response;
      auto ctx = Context(true);
      grpc::Status s = solves_->ListJobs(ctx.get(), request, &response);
      if (!s.ok()) return FromGrpc(s);
      jobs.insert(jobs.end(), response.jobs().begin(), response.jobs().end());
      request.set_page_token(response.next_page_token());
    } while (!request.page_token().empty());
    return jobs;
  }

  absl::Status DeleteJob(const std::string& id) override {
    v1::DeleteJobRequest request;
    request.set_id(id);
    v1::DeleteJobResponse response;
    auto ctx = Context(true);
    grpc::Status s = solves_->DeleteJob(ctx.get(), request, &response);
    if (!s.ok()) return FromGrpc(s);
    return absl::OkStatus();
  }

  absl::StatusOr<v1::Job> CancelJob(const std::string& id) override {
    v1::CancelJobRequest request;
    request.set_id(id);
    v1::Job job;
    auto ctx = Context(true);
    grpc::Status s = solves_->CancelJob(ctx.get(), request, &job);
    if (!s.ok()) return FromGrpc(s);
    return job;
  }

  absl::StatusOr<v1::Job> WatchJob(const std::string& id,
                                   const std::function<void(const v1::Job&)>& on_update) override {
    v1::GetJobRequest request;
    request.set_id(id);
    auto ctx = Context(false);
    auto reader = solves_->WatchJob(ctx.get(), request);
    v1::Job job, last;
    bool any = false;
    while (reader->Read(&job)) {
      if (on_update) on_update(job);
      last = job;
      any = true;
    }
    grpc::Status s = reader->Finish();
    if (!s.ok()) return FromGrpc(s);
    if (!any) return absl::UnavailableError("watch: the server sent nothing");
    return last;
  }

 private:
  std::unique_ptr<grpc::ClientContext> Context(bool with_deadline) const {
    auto ctx = std::make_unique<grpc::ClientContext>();
    if (with_deadline && options_.timeout_seconds > 0) {
      ctx->set_deadline(
          std::chrono::system_clock::now() +
          std::chrono::microseconds(static_cast<int64_t>(options_.timeout_seconds * 1e6)));
    }
    if (!options_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + options_.token);
    return ctx;
  }

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::KernelService::Stub> kernels_;
  std::unique_ptr<v1::SolveService::Stub> solves_;
  std::unique_ptr<grpc::health::v1::Health::Stub> health_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<ViabClient>> ViabClient::Connect(const ClientOptions& options) {
  if (options.target.empty()) return absl::InvalidArgumentError("--server: required");
  std::shared_ptr<grpc::ChannelCredentials> creds;
  if (options.tls) {
    grpc::SslCredentialsOptions ssl;
    if (!options.tls_ca_file.empty()) {
      absl::StatusOr<std::string> pem = base::ReadFile(options.tls_ca_file);
      if (!pem.ok()) return absl::InvalidArgumentError(pem.status().message());
      ssl.pem_root_certs = *std::move(pem);
    }
    creds = grpc::SslCredentials(ssl);
  } else {
    creds = grpc::InsecureChannelCredentials();
  }
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  auto channel = grpc::CreateCustomChannel(options.target, creds, args);
  return std::unique_ptr<ViabClient>(new ClientImpl(options, std::move(channel)));
}

}  // namespace viab::client
