// The defects of issue 26, section 0, as a hostile client meets them: a real viabd on loopback,
// raw gRPC stubs (the calls a grpcurl user can make), each case with the answer it must get.
//   Hostile.*        one server (token, --max-batch 64, --metrics-listen, --max-job-memory-mib
//                    1024) with the double integrator solved as "di".
//   HostileStart.*   servers started on purpose-made stores (an empty jobs.db, metrics beyond
//                    loopback).
#include <sys/types.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "solver/problem.h"
#include "tests/server/server_process.h"
#include "viab/v1/kernel_service.grpc.pb.h"
#include "viab/v1/solve_service.grpc.pb.h"

namespace viab {
namespace {

namespace fs = std::filesystem;
using testing::ServerProcess;

constexpr char kToken[] = "hostile-token";

v1::ProblemSpec DoubleIntegrator() {
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(
      testing::ReadFile(std::string(VIAB_SOURCE_DIR) + "/examples/double_integrator.json"));
  EXPECT_TRUE(spec.ok()) << spec.status();
  return *spec;
}

// The process's CPU time so far (user + system), from /proc/PID/stat.
double CpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Fields after the command's closing parenthesis: state is field 3, utime 14, stime 15.
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

std::string Command(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  pclose(p);
  return out;
}

class Hostile : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    store_ = new std::string(testing::TempDir("hostile"));
    server_ = new ServerProcess(
        *store_, {"--token", kToken, "--max-batch", "64", "--threads", "2", "--metrics-listen",
                  "127.0.0.1:0", "--max-job-memory-mib", "1024", "--log-format", "json"});
    ASSERT_TRUE(server_->Start()) << server_->Log();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    args.SetMaxSendMessageSize(64 << 20);
    channel_ = new std::shared_ptr<grpc::Channel>(
        grpc::CreateCustomChannel(server_->target(), grpc::InsecureChannelCredentials(), args));
    kernels_ = v1::KernelService::NewStub(*channel_).release();
    solves_ = v1::SolveService::NewStub(*channel_).release();
    absl::StatusOr<v1::Job> job = SolveAndWait(DoubleIntegrator(), "di");
    ASSERT_TRUE(job.ok()) << job.status();
    ASSERT_EQ(job->state(), v1::SUCCEEDED) << job->error();
  }
  static void TearDownTestSuite() {
    delete kernels_;
    delete solves_;
    delete channel_;
    delete server_;
    fs::remove_all(*store_);
    delete store_;
  }

  static std::unique_ptr<grpc::ClientContext> Context(double seconds = 30,
                                                      const std::string& auth = "") {
    auto ctx = std::make_unique<grpc::ClientContext>();
    ctx->set_deadline(std::chrono::system_clock::now() +
                      std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
    ctx->AddMetadata("authorization", auth.empty() ? std::string("Bearer ") + kToken : auth);
    return ctx;
  }

  static grpc::Status Submit(const v1::ProblemSpec& spec, const std::string& name, v1::Job* job) {
    v1::SubmitSolveRequest request;
    *request.mutable_spec() = spec;
    request.set_name(name);
    return solves_->SubmitSolve(Context().get(), request, job);
  }

  static absl::StatusOr<v1::Job> SolveAndWait(const v1::ProblemSpec& spec, const std::string& name,
                                              double seconds = 60) {
    v1::Job job;
    grpc::Status s = Submit(spec, name, &job);
    if (!s.ok()) return absl::InternalError(s.error_message());
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      v1::GetJobRequest request;
      request.set_id(job.id());
      v1::Job now;
      if (solves_->GetJob(Context().get(), request, &now).ok() &&
          (now.state() == v1::SUCCEEDED || now.state() == v1::FAILED ||
           now.state() == v1::CANCELLED)) {
        return now;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return absl::DeadlineExceededError("job " + job.id() + " did not end");
  }

  static grpc::Status Feedback(const v1::FeedbackRequest& request, double seconds = 30) {
    v1::FeedbackResponse response;
    return kernels_->Feedback(Context(seconds).get(), request, &response);
  }

  static v1::FeedbackRequest OneQuery(const v1::FeedbackPolicy& policy, double tau = 0.05) {
    v1::FeedbackRequest request;
    request.set_kernel("di");
    v1::FeedbackQuery* q = request.add_queries();
    q->mutable_state()->add_x(0.1);
    q->mutable_state()->add_x(0.2);
    q->set_tau(tau);
    *q->mutable_policy() = policy;
    return request;
  }

  // Every refused call must leave the server answering.
  static void ExpectServing() {
    v1::ValueRequest request;
    request.set_kernel("di");
    request.add_states()->add_x(0);
    request.mutable_states(0)->add_x(0);
    v1::ValueResponse response;
    grpc::Status s = kernels_->Value(Context(5).get(), request, &response);
    EXPECT_TRUE(s.ok()) << s.error_message();
  }

  static std::string MetricsText() {
    // The port from the "listening" line (json log).
    const std::string log = server_->Log();
    const size_t at = log.find("\"metrics_port\":");
    if (at == std::string::npos) return "";
    const int port = std::stoi(log.substr(at + 15));
    return Command(absl::StrCat("curl -s http://127.0.0.1:", port, "/metrics"));
  }

  static std::string* store_;
  static ServerProcess* server_;
  static std::shared_ptr<grpc::Channel>* channel_;
  static v1::KernelService::Stub* kernels_;
  static v1::SolveService::Stub* solves_;
};
std::string* Hostile::store_;
ServerProcess* Hostile::server_;
std::shared_ptr<grpc::Channel>* Hostile::channel_;
v1::KernelService::Stub* Hostile::kernels_;
v1::SolveService::Stub* Hostile::solves_;

#define EXPECT_REFUSED(status, code, text)                                             \
  do {                                                                                 \
    const grpc::Status s_ = (status);                                                  \
    EXPECT_EQ(s_.error_code(), code) << s_.error_message();                            \
    EXPECT_NE(s_.error_message().find(text), std::string::npos) << s_.error_message(); \
  } while (0)

// Defect 1: a look-ahead of 1e6 s in steps of 1 ms (1e9 steps) is refused before any work,
// naming lookahead_s (before: the call ran past its 3 s deadline and the server burned a core
// for ~37 s more).
TEST_F(Hostile, AnUnboundedLookaheadIsRefusedNamingLookaheadS) {
  v1::FeedbackPolicy policy;
  policy.set_rule(v1::LOOKAHEAD);
  policy.set_lookahead_s(1e6);
  EXPECT_REFUSED(Feedback(OneQuery(policy, 0.001), 3), grpc::StatusCode::INVALID_ARGUMENT,
                 "queries[0].policy.lookahead_s: ");
  ExpectServing();
}

// Defect 1: a call within the limits but long (64 queries of 2048 x 4096 candidate pairs,
// ~2^29 model evaluations) whose deadline passes stops working: DEADLINE_EXCEEDED, and the
// server's CPU time then stays flat (before: cancellation was looked at every 64 queries, so
// the whole batch ran on after the client had gone).
TEST_F(Hostile, AnAbandonedFeedbackCallStopsWorking) {
  v1::FeedbackRequest request;
  request.set_kernel("di");
  for (int i = 0; i < 64; ++i) {
    v1::FeedbackQuery* q = request.add_queries();
    q->mutable_state()->add_x(0.1);
    q->mutable_state()->add_x(0.2);
    q->set_tau(0.05);
    v1::CandidateValues* u = q->add_controls();
    for (int k = 0; k < 2048; ++k) u->add_values(-1 + 2.0 * k / 2047);
    v1::CandidateValues* v = q->add_disturbances();
    for (int k = 0; k < 4096; ++k) v->add_values(-0.5 + 1.0 * k / 4095);
  }
  const grpc::Status s = Feedback(request, 0.5);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << s.error_message();
  // The server notices within a query's slice of work; then it idles.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double before = CpuSeconds(server_->pid());
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const double used = CpuSeconds(server_->pid()) - before;
  std::printf("viabd CPU in the second after the deadline: %.2f s\n", used);
  EXPECT_LT(used, 0.3) << "viabd used " << used << " s of CPU in the second after the deadline";
  ExpectServing();
}

// Defect 1 (the per-query bound): a plain query whose table alone is over 2^24 evaluations.
TEST_F(Hostile, AFeedbackQueryOverTheWorkLimitIsRefused) {
  v1::FeedbackRequest request = OneQuery(v1::FeedbackPolicy());
  v1::FeedbackQuery* q = request.mutable_queries(0);
  q->clear_policy();
  v1::CandidateValues* u = q->add_controls();
  for (int k = 0; k < 8192; ++k) u->add_values(-1 + 2.0 * k / 8191);
  v1::CandidateValues* v = q->add_disturbances();
  for (int k = 0; k < 4096; ++k) v->add_values(0);
  EXPECT_REFUSED(Feedback(request), grpc::StatusCode::INVALID_ARGUMENT,
                 "queries[0].controls: 8192 controls x 4096 disturbances");
}

// Defect 2: air3d with evader_speed 1e308 (finite, absurd) is refused at submit (before: it
// SUCCEEDED with value_max Infinity, and Value answered NaN).
TEST_F(Hostile, DynamicsThatAreNotFiniteOnTheBoxAreRefusedAtSubmit) {
  absl::StatusOr<v1::ProblemSpec> spec =
      ParseSpecJson(testing::ReadFile(std::string(VIAB_SOURCE_DIR) + "/examples/air3d.json"));
  ASSERT_TRUE(spec.ok()) << spec.status();
  (*spec->mutable_parameters())["evader_speed"] = 1e308;
  v1::Job job;
  EXPECT_REFUSED(Submit(*spec, "air3d-absurd", &job), grpc::StatusCode::INVALID_ARGUMENT,
                 "spec: parameters: model 'air3d'");
  ExpectServing();
}

// Defect 3: a spec of 5,000 explicit control values (about 100 KB of JSON, over an HDF5
// attribute's 64 KiB) is solved and stored, and GetKernel gives it back whole (before: the solve
// ran, then failed with "HDF5 write failed (disk full or not writable?)").
TEST_F(Hostile, ALongSpecIsStoredWhole) {
  v1::ProblemSpec spec = DoubleIntegrator();
  for (v1::Axis& a : *spec.mutable_axes()) a.set_nodes(21);
  v1::Candidates* u = spec.mutable_controls(0);
  u->clear_lower();
  u->clear_upper();
  u->clear_count();
  for (int k = 0; k < 5000; ++k) u->add_values(-1 + 2.0 * k / 4999);
  spec.mutable_solver()->set_max_iterations(3);
  const std::string json = SpecToJson(spec);
  ASSERT_GT(json.size(), 65536u);
  absl::StatusOr<v1::Job> job = SolveAndWait(spec, "long-spec");
  ASSERT_TRUE(job.ok()) << job.status();
  ASSERT_EQ(job->state(), v1::SUCCEEDED) << job->error();
  v1::GetKernelRequest request;
  request.set_name("long-spec");
  v1::KernelInfo info;
  ASSERT_TRUE(kernels_->GetKernel(Context().get(), request, &info).ok());
  absl::StatusOr<v1::ProblemSpec> back = ParseSpecJson(info.spec_json());
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->controls(0).values_size(), 5000);
}

// Defect 4: names and specs are bounded at submit, the limit named (before: two 32 MiB names
// broke ListJobs for every client, for good).
TEST_F(Hostile, OversizedNamesAndSpecsAreRefusedAtSubmit) {
  v1::Job job;
  v1::ProblemSpec long_label = DoubleIntegrator();
  long_label.set_name(std::string(70000, 'n'));
  EXPECT_REFUSED(Submit(long_label, "x", &job), grpc::StatusCode::INVALID_ARGUMENT,
                 "name: 70000 bytes, over the limit of 1024");
  v1::ProblemSpec huge = DoubleIntegrator();
  for (int k = 0; k < 20000; ++k) huge.mutable_controls(0)->add_values(0.5 + k * 1e-6);
  huge.mutable_controls(0)->clear_count();
  huge.mutable_controls(0)->clear_lower();
  huge.mutable_controls(0)->clear_upper();
  EXPECT_REFUSED(Submit(huge, "y", &job), grpc::StatusCode::INVALID_ARGUMENT,
                 "over the limit of 262144");
  EXPECT_REFUSED(Submit(DoubleIntegrator(), std::string(300, 'k'), &job),
                 grpc::StatusCode::INVALID_ARGUMENT, "name: longer than 128");
  ExpectServing();
}

// Defect 4: ListJobs pages (page_size, next_page_token, a server-side maximum), and DeleteJob
// removes a finished job (token needed; refused while the job is queued or running).
TEST_F(Hostile, ListJobsPagesAndDeleteJobRemovesAFinishedJob) {
  // Three quick jobs more, so that there are pages to turn.
  v1::ProblemSpec small = DoubleIntegrator();
  for (v1::Axis& a : *small.mutable_axes()) a.set_nodes(11);
  for (int i = 0; i < 3; ++i) {
    absl::StatusOr<v1::Job> j = SolveAndWait(small, absl::StrCat("page-", i));
    ASSERT_TRUE(j.ok()) << j.status();
  }
  std::vector<std::string> ids;
  v1::ListJobsRequest request;
  request.set_page_size(2);
  for (int pages = 0;; ++pages) {
    ASSERT_LT(pages, 100);
    v1::ListJobsResponse page;
    ASSERT_TRUE(solves_->ListJobs(Context().get(), request, &page).ok());
    EXPECT_LE(page.jobs_size(), 2);
    for (const v1::Job& j : page.jobs()) ids.push_back(j.id());
    if (page.next_page_token().empty()) break;
    request.set_page_token(page.next_page_token());
  }
  ASSERT_GE(ids.size(), 4u);
  for (size_t i = 1; i < ids.size(); ++i) EXPECT_LT(std::stoll(ids[i - 1]), std::stoll(ids[i]));
  v1::ListJobsRequest too_big;
  too_big.set_page_size(5000);
  v1::ListJobsResponse ignored;
  EXPECT_REFUSED(solves_->ListJobs(Context().get(), too_big, &ignored),
                 grpc::StatusCode::INVALID_ARGUMENT, "page_size: at most 1000");

  v1::DeleteJobRequest del;
  del.set_id(ids.back());
  v1::DeleteJobResponse deleted;
  EXPECT_REFUSED(solves_->DeleteJob(Context(5, "Bearer wrong").get(), del, &deleted),
                 grpc::StatusCode::UNAUTHENTICATED, "token");
  ASSERT_TRUE(solves_->DeleteJob(Context().get(), del, &deleted).ok());
  v1::GetJobRequest get;
  get.set_id(ids.back());
  v1::Job gone;
  EXPECT_EQ(solves_->GetJob(Context().get(), get, &gone).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(solves_->DeleteJob(Context().get(), del, &deleted).error_code(),
            grpc::StatusCode::NOT_FOUND);
  // Its kernel stays.
  v1::GetKernelRequest kernel;
  kernel.set_name("page-2");
  v1::KernelInfo info;
  EXPECT_TRUE(kernels_->GetKernel(Context().get(), kernel, &info).ok());

  // A running job is not deleted.
  v1::ProblemSpec slow = DoubleIntegrator();
  for (v1::Axis& a : *slow.mutable_axes()) a.set_nodes(801);
  slow.mutable_solver()->set_tolerance(1e-12);
  slow.mutable_solver()->set_max_iterations(1000000);
  v1::Job running;
  ASSERT_TRUE(Submit(slow, "slow", &running).ok());
  del.set_id(running.id());
  EXPECT_REFUSED(solves_->DeleteJob(Context().get(), del, &deleted),
                 grpc::StatusCode::FAILED_PRECONDITION, "cancel it first");
  v1::CancelJobRequest cancel;
  cancel.set_id(running.id());
  v1::Job cancelled;
  EXPECT_TRUE(solves_->CancelJob(Context().get(), cancel, &cancelled).ok());
}

// Defect 5: unknown enum numbers are refused by name (before: silently replaced by defaults).
TEST_F(Hostile, UnknownEnumNumbersInASpecAreRefused) {
  struct Case {
    std::function<void(v1::ProblemSpec&)> set;
    const char* field;
  };
  const std::vector<Case> cases = {
      {[](v1::ProblemSpec& s) { s.mutable_solver()->set_scheme(static_cast<v1::Scheme>(99)); },
       "solver.scheme: unknown value 99"},
      {[](v1::ProblemSpec& s) { s.mutable_solver()->set_time_step(static_cast<v1::TimeStep>(99)); },
       "solver.time_step: unknown value 99"},
      {[](v1::ProblemSpec& s) {
         s.mutable_solver()->set_algorithm(static_cast<v1::Algorithm>(99));
       },
       "solver.algorithm: unknown value 99"},
      {[](v1::ProblemSpec& s) {
         s.mutable_solver()->set_acceleration(static_cast<v1::Acceleration>(99));
       },
       "solver.acceleration: unknown value 99"},
      {[](v1::ProblemSpec& s) { s.mutable_axes(1)->set_boundary(static_cast<v1::Boundary>(99)); },
       "axes[1].boundary: unknown value 99"},
      {[](v1::ProblemSpec& s) { s.set_constraint(static_cast<v1::Constraint>(42)); },
       "constraint: unknown value 42"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.field);
    v1::ProblemSpec spec = DoubleIntegrator();
    c.set(spec);
    v1::Job job;
    EXPECT_REFUSED(Submit(spec, "enum", &job), grpc::StatusCode::INVALID_ARGUMENT, c.field);
  }
  ExpectServing();
}

// Defect 6: a fixed step of 10 s breaks the CFL condition; refused at submit (before: accepted,
// then a FAILED job).
TEST_F(Hostile, ACflViolatingFixedStepIsRefusedAtSubmit) {
  v1::ProblemSpec spec = DoubleIntegrator();
  spec.mutable_solver()->set_time_step(v1::FIXED);
  spec.mutable_solver()->set_fixed_delta_s(10);
  v1::Job job;
  EXPECT_REFUSED(Submit(spec, "cfl", &job), grpc::StatusCode::INVALID_ARGUMENT,
                 "solver.fixed_delta_s: 10 s violates the CFL condition");
  // OUTER and INNER have no CFL condition but tables of at most 100 cells a step: a step
  // beyond them is refused at submit too, not left to fail as a job.
  for (v1::Algorithm algorithm : {v1::OUTER, v1::INNER}) {
    spec.mutable_solver()->set_algorithm(algorithm);
    spec.mutable_solver()->set_fixed_delta_s(1000);
    EXPECT_REFUSED(Submit(spec, "step", &job), grpc::StatusCode::INVALID_ARGUMENT,
                   "solver.fixed_delta_s: 1000 s moves axis");
  }
}

// Defect 7 and the prefix style: negative filter levels and a negative look-ahead are refused,
// each naming its proto field under the query (before: accepted, and the filter let the nominal
// fly with its look-ahead outside the kernel).
TEST_F(Hostile, NegativePolicyLevelsAreRefusedNamingTheField) {
  v1::FeedbackPolicy filter;
  filter.set_rule(v1::SAFETY_FILTER);
  filter.set_lookahead_s(0.5);
  filter.add_nominal(0);
  v1::FeedbackPolicy margin = filter;
  margin.set_filter_margin(-1);
  margin.set_filter_release(0.04);
  EXPECT_REFUSED(Feedback(OneQuery(margin)), grpc::StatusCode::INVALID_ARGUMENT,
                 "queries[0].policy.filter_margin: must be finite and >= 0");
  v1::FeedbackPolicy release = filter;
  release.set_filter_margin(-2);
  release.set_filter_release(-1);
  EXPECT_REFUSED(Feedback(OneQuery(release)), grpc::StatusCode::INVALID_ARGUMENT,
                 "queries[0].policy.filter_margin");
  v1::FeedbackPolicy plain;
  plain.set_rule(v1::PLAIN);
  plain.set_lookahead_s(-3);
  EXPECT_REFUSED(Feedback(OneQuery(plain)), grpc::StatusCode::INVALID_ARGUMENT,
                 "queries[0].policy.lookahead_s: must be finite and >= 0");
  v1::FeedbackPolicy lookahead;
  lookahead.set_rule(v1::LOOKAHEAD);
  EXPECT_REFUSED(Feedback(OneQuery(lookahead)), grpc::StatusCode::INVALID_ARGUMENT,
                 "queries[0].policy.lookahead_s: must be > 0");
  // The filter with sound levels still answers.
  EXPECT_TRUE(Feedback(OneQuery(filter)).ok());
}

// Defect 8: an answer over the 64 MiB message limit reaches the client as RESOURCE_EXHAUSTED,
// and the metrics count it so (before: OK). A 3001 x 3001 slice is 72 MB of values.
TEST_F(Hostile, AnAnswerThatCannotBeSentIsNotCountedAsOk) {
  v1::ProblemSpec spec = DoubleIntegrator();
  for (v1::Axis& a : *spec.mutable_axes()) a.set_nodes(3001);
  spec.mutable_solver()->set_max_iterations(1);
  absl::StatusOr<v1::Job> job = SolveAndWait(spec, "big", 120);
  ASSERT_TRUE(job.ok()) << job.status();
  ASSERT_EQ(job->state(), v1::SUCCEEDED) << job->error();
  v1::GetSliceRequest request;
  request.set_kernel("big");
  request.set_x_axis("x");
  request.set_y_axis("y");
  v1::SliceResponse slice;
  const grpc::Status s = kernels_->GetSlice(Context(60).get(), request, &slice);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
  const std::string metrics = MetricsText();
  ASSERT_NE(metrics.find("viabd_grpc_requests_total"), std::string::npos) << metrics;
  EXPECT_EQ(metrics.find("code=\"OK\",method=\"GetSlice\""), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("code=\"RESOURCE_EXHAUSTED\",method=\"GetSlice\""), std::string::npos)
      << metrics;
  v1::DeleteKernelRequest del;
  del.set_name("big");
  v1::DeleteKernelResponse deleted;
  EXPECT_TRUE(kernels_->DeleteKernel(Context().get(), del, &deleted).ok());
}

// Defect 9: a 1 MiB kernel name comes back cut short inside NOT_FOUND (before: the client saw
// "metadata size exceeds limit" instead).
TEST_F(Hostile, ErrorMessagesEchoInputCutShort) {
  v1::ValueRequest request;
  request.set_kernel(std::string(1 << 20, 'k'));
  request.add_states()->add_x(0);
  v1::ValueResponse response;
  const grpc::Status s = kernels_->Value(Context().get(), request, &response);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND) << s.error_message().substr(0, 200);
  EXPECT_LT(s.error_message().size(), 200u);
  EXPECT_NE(s.error_message().find("(1048576 bytes)"), std::string::npos) << s.error_message();
  v1::GetJobRequest job;
  job.set_id(std::string(1 << 20, '9'));
  v1::Job j;
  const grpc::Status g = solves_->GetJob(Context().get(), job, &j);
  EXPECT_EQ(g.error_code(), grpc::StatusCode::NOT_FOUND) << g.error_message().substr(0, 200);
  EXPECT_LT(g.error_message().size(), 200u);
  ExpectServing();
}

// Defect 10: memory_budget_mib 2^44 does not wrap to 0 and no client raises its budget past the
// server's cap (--max-job-memory-mib 1024 here).
TEST_F(Hostile, MemoryBudgetsAreCappedByTheServer) {
  v1::Job job;
  v1::ProblemSpec wraps = DoubleIntegrator();
  wraps.mutable_solver()->set_memory_budget_mib(uint64_t{1} << 44);
  EXPECT_REFUSED(Submit(wraps, "wraps", &job), grpc::StatusCode::RESOURCE_EXHAUSTED,
                 "solver.memory_budget_mib: 17592186044416 MiB is over this server's limit of "
                 "1024 MiB per job (viabd --max-job-memory-mib)");
  v1::ProblemSpec over = DoubleIntegrator();
  over.mutable_solver()->set_memory_budget_mib(2048);
  EXPECT_REFUSED(Submit(over, "over", &job), grpc::StatusCode::RESOURCE_EXHAUSTED,
                 "--max-job-memory-mib");
  // Unset, the budget is the cap (1024 MiB, below the solver's 4096): a grid of 2^28 nodes
  // needs more.
  v1::ProblemSpec big = DoubleIntegrator();
  for (v1::Axis& a : *big.mutable_axes()) a.set_nodes(16384);
  EXPECT_REFUSED(Submit(big, "big-grid", &job), grpc::StatusCode::RESOURCE_EXHAUSTED,
                 "over the memory budget of 1024 MiB");
  ExpectServing();
}

// The bearer scheme is case-insensitive (RFC 7235): "bearer TOKEN" is the token (before:
// UNAUTHENTICATED).
TEST_F(Hostile, TheBearerSchemeIsCaseInsensitive) {
  for (const char* scheme : {"bearer ", "BEARER ", "Bearer "}) {
    SCOPED_TRACE(scheme);
    v1::CancelJobRequest request;
    request.set_id("424242");
    v1::Job job;
    EXPECT_EQ(solves_->CancelJob(Context(5, std::string(scheme) + kToken).get(), request, &job)
                  .error_code(),
              grpc::StatusCode::NOT_FOUND);
  }
  v1::CancelJobRequest request;
  request.set_id("424242");
  v1::Job job;
  EXPECT_EQ(solves_->CancelJob(Context(5, "Basic xyz").get(), request, &job).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
}

// Defect 11 and --metrics-listen: a zero-byte jobs.db is said loudly, and metrics served beyond
// loopback are warned about (before: both started silently).
TEST(HostileStart, AnEmptyJobDatabaseAndMetricsBeyondLoopbackAreLogged) {
  const std::string store = testing::TempDir("hostile-start");
  fs::create_directories(store + "/.jobs");
  { std::ofstream(store + "/.jobs/jobs.db", std::ios::binary); }
  ASSERT_EQ(fs::file_size(store + "/.jobs/jobs.db"), 0u);
  ServerProcess server(store, {"--metrics-listen", "0.0.0.0:0"});
  ASSERT_TRUE(server.Start()) << server.Log();
  const std::string log = server.Log();
  EXPECT_NE(log.find("job_database_empty"), std::string::npos) << log;
  EXPECT_NE(log.find("empty file (0 bytes)"), std::string::npos) << log;
  EXPECT_NE(log.find("metrics_beyond_loopback"), std::string::npos) << log;
  server.Kill(SIGTERM);
  // A database that holds a table is not reported on the next start.
  ServerProcess again(store, {});
  ASSERT_TRUE(again.Start()) << again.Log();
  const std::string log2 = again.Log().substr(log.size());
  EXPECT_EQ(log2.find("job_database_empty"), std::string::npos) << log2;
  again.Kill(SIGTERM);
  fs::remove_all(store);
}

}  // namespace
}  // namespace viab
