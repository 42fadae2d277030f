// viabd end to end: a real server process on loopback, driven through viab_client.
//   ServerApi        solve through SubmitSolve/WatchJob, list/get/value/feedback against the
//                    kernel file read locally, every bad input with its code (and the server
//                    still answering), the bearer token, Download of a > 4 MB kernel.
//   ServerLifecycle  8 clients at 50 Hz feedback while a solve runs, deadlines, kill -9 in a
//                    solve and restart (store and jobs intact, the job resumed), SIGTERM drain.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "client/viab_client.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "solver/composite.h"
#include "solver/feedback.h"
#include "solver/kernel_io.h"
#include "solver/models/examples.h"
#include "solver/problem.h"
#include "solver/rollout.h"
#include "solver/solver.h"
#include "solver/verify.h"
#include "tests/server/server_process.h"
#include "tests/solver/test_specs.h"
#include "viab/v1/kernel_service.grpc.pb.h"
#include "viab/v1/solve_service.grpc.pb.h"

namespace viab {
namespace {

using client::ClientOptions;
using client::FeedbackQuery;
using client::ViabClient;
using testing::ServerProcess;

constexpr char kToken[] = "test-token";

v1::ProblemSpec DoubleIntegratorSpec() {
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(
      testing::ReadFile(std::string(VIAB_SOURCE_DIR) + "/examples/double_integrator.json"));
  EXPECT_TRUE(spec.ok()) << spec.status();
  return *spec;
}

// 1201 x 1201 nodes: a 5.8 MB value array, over gRPC's 4 MB default message limit.
v1::ProblemSpec BigSpec(uint64_t max_iterations) {
  v1::ProblemSpec spec = DoubleIntegratorSpec();
  for (v1::Axis& a : *spec.mutable_axes()) a.set_nodes(1201);
  spec.mutable_solver()->set_max_iterations(max_iterations);
  spec.mutable_solver()->set_tolerance(1e-12);
  return spec;
}

std::unique_ptr<ViabClient> Connect(const std::string& target, const std::string& token) {
  ClientOptions o;
  o.target = target;
  o.token = token;
  auto c = ViabClient::Connect(o);
  EXPECT_TRUE(c.ok()) << c.status();
  return *std::move(c);
}

absl::StatusOr<v1::Job> SolveAndWait(ViabClient& c, const v1::ProblemSpec& spec,
                                     const std::string& name, int* updates = nullptr) {
  absl::StatusOr<v1::Job> job = c.SubmitSolve(spec, name);
  if (!job.ok()) return job.status();
  return c.WatchJob(job->id(), [&](const v1::Job&) {
    if (updates) ++*updates;
  });
}

// Waits until pred(job) or the timeout; returns the last snapshot.
v1::Job WaitFor(ViabClient& c, const std::string& id,
                const std::function<bool(const v1::Job&)>& pred, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  v1::Job last;
  while (std::chrono::steady_clock::now() < end) {
    absl::StatusOr<v1::Job> j = c.GetJob(id);
    if (j.ok()) {
      last = *j;
      if (pred(last)) return last;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return last;
}

class ServerApi : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    store_ = new std::string(testing::TempDir("api"));
    server_ = new ServerProcess(*store_, {"--token", kToken, "--max-batch", "64", "--threads", "2",
                                          "--rescan-every", "0.2"});
    ASSERT_TRUE(server_->Start()) << server_->Log();
    client_ = Connect(server_->target(), kToken).release();
    int updates = 0;
    absl::StatusOr<v1::Job> job = SolveAndWait(*client_, DoubleIntegratorSpec(), "di", &updates);
    ASSERT_TRUE(job.ok()) << job.status();
    ASSERT_EQ(job->state(), v1::SUCCEEDED) << job->error();
    EXPECT_GE(updates, 2);  // at least the QUEUED/RUNNING snapshot and the final one
    absl::StatusOr<Kernel> k = ReadKernel(*store_ + "/di.h5");
    ASSERT_TRUE(k.ok()) << k.status();
    local_ = new Kernel(*std::move(k));
  }
  static void TearDownTestSuite() {
    delete client_;
    delete server_;
    delete local_;
    std::filesystem::remove_all(*store_);
    delete store_;
  }
  // Every bad call must leave the server answering.
  static void ExpectServing() {
    absl::StatusOr<std::vector<double>> v = client_->Value("di", {{0, 0}});
    ASSERT_TRUE(v.ok()) << v.status();
    EXPECT_EQ(client_->Health().value_or(""), "SERVING");
  }

  static std::string* store_;
  static ServerProcess* server_;
  static ViabClient* client_;
  static Kernel* local_;
};
std::string* ServerApi::store_;
ServerProcess* ServerApi::server_;
ViabClient* ServerApi::client_;
Kernel* ServerApi::local_;

TEST_F(ServerApi, ListsAndDescribesTheSolvedKernel) {
  auto list = client_->ListKernels();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].name(), "di");
  EXPECT_EQ((*list)[0].dims(), 2u);
  EXPECT_EQ((*list)[0].nodes(), 101u * 101u);
  auto info = client_->GetKernel("di");
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->model(), "double_integrator");
  ASSERT_EQ(info->axes_size(), 2);
  EXPECT_EQ(info->axes(0).name(), "x");
  EXPECT_EQ(info->axes(1).unit(), "m/s");
  EXPECT_EQ(info->stats().stop_reason(), "converged");
  EXPECT_TRUE(info->complete());
  EXPECT_NE(info->spec_json().find("double_integrator"), std::string::npos);
  ASSERT_EQ(info->controls_size(), 1);
  EXPECT_EQ(info->controls(0).values_size(), 2);
}

TEST_F(ServerApi, ValueAndFeedbackAgreeWithTheKernelFile) {
  auto model = viab::testing::ExampleModels().Create("double_integrator", local_->parameters);
  ASSERT_TRUE(model.ok());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-1.1, 1.1);
  std::vector<std::vector<double>> states;
  std::vector<FeedbackQuery> queries;
  for (int i = 0; i < 50; ++i) {
    states.push_back({d(rng), d(rng)});
    queries.push_back({states.back(), 0.05, {}, {}});
  }
  auto values = client_->Value("di", states);
  ASSERT_TRUE(values.ok()) << values.status();
  auto answers = client_->Feedback("di", queries);
  ASSERT_TRUE(answers.ok()) << answers.status();
  for (size_t i = 0; i < states.size(); ++i) {
    EXPECT_DOUBLE_EQ((*values)[i], local_->Value(states[i]));
    auto r = ComputeFeedback(*local_, **model, states[i], 0.05);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ((*answers)[i].u, r->u);
    EXPECT_EQ((*answers)[i].v, r->v);
    EXPECT_DOUBLE_EQ((*answers)[i].minmax, r->minmax);
    EXPECT_DOUBLE_EQ((*answers)[i].maxmin, r->maxmin);
  }
  // The caller's own candidate sets: only u = 0 leaves nothing to choose.
  auto own = client_->Feedback("di", {{{0.5, 0.2}, 0.05, {{0.0}}, {{-0.5, 0.0, 0.5}}}});
  ASSERT_TRUE(own.ok()) << own.status();
  EXPECT_EQ((*own)[0].u, std::vector<double>{0.0});
}

// The service decides with the same code as the solver: every rule (plain, look-ahead, the
// safety filter with its hysteresis passed back, an extra disturbance) answers what
// ComputeFeedback answers locally; a bad policy is refused, naming its field.
TEST_F(ServerApi, FeedbackPoliciesAgreeWithTheSolver) {
  auto model = viab::testing::ExampleModels().Create("double_integrator", local_->parameters);
  ASSERT_TRUE(model.ok());
  FeedbackPolicy lookahead;
  lookahead.rule = FeedbackRule::kLookahead;
  lookahead.lookahead = 0.5;
  lookahead.screen_tolerance = 0.05;
  lookahead.tie_tolerance = 0.003;
  FeedbackPolicy filter = lookahead;
  filter.rule = FeedbackRule::kSafetyFilter;
  filter.nominal = {1.0};
  FeedbackPolicy filter_overriding = filter;
  filter_overriding.overriding = true;
  FeedbackPolicy with_extra = lookahead;
  with_extra.extra_disturbance = {0.25};
  const std::vector<FeedbackPolicy> policies = {lookahead, filter, filter_overriding, with_extra};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  int overrides = 0, nominal_flown = 0;
  for (const FeedbackPolicy& policy : policies) {
    std::vector<std::vector<double>> states;
    std::vector<FeedbackQuery> queries;
    for (int i = 0; i < 30; ++i) {
      states.push_back({d(rng), d(rng)});
      FeedbackQuery q{states.back(), 0.05, {}, {}};
      q.policy = FeedbackPolicyToProto(policy);
      queries.push_back(q);
    }
    auto answers = client_->Feedback("di", queries);
    ASSERT_TRUE(answers.ok()) << answers.status();
    for (size_t i = 0; i < states.size(); ++i) {
      auto r = ComputeFeedback(*local_, **model, states[i], 0.05, nullptr, nullptr, &policy);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_EQ((*answers)[i].u, r->u) << FeedbackRuleName(policy.rule) << " " << i;
      EXPECT_EQ((*answers)[i].v, r->v);
      EXPECT_DOUBLE_EQ((*answers)[i].minmax, r->minmax);
      EXPECT_DOUBLE_EQ((*answers)[i].lookahead_max, r->lookahead_max);
      EXPECT_EQ((*answers)[i].tied_controls, r->tied_controls);
      EXPECT_EQ((*answers)[i].overriding, r->overriding);
      if (policy.rule == FeedbackRule::kSafetyFilter) {
        (r->overriding ? overrides : nominal_flown) += 1;
        if (!r->overriding) {
          EXPECT_EQ(r->u, policy.nominal);
        }
      }
    }
  }
  // The states exercise both sides of the filter.
  EXPECT_GT(overrides, 0);
  EXPECT_GT(nominal_flown, 0);

  struct Bad {
    v1::FeedbackPolicy policy;
    const char* field;
  };
  std::vector<Bad> bad(4);
  bad[0].policy.set_rule(v1::LOOKAHEAD);  // no look-ahead
  bad[0].field = "policy.lookahead";
  bad[1].policy.set_rule(v1::SAFETY_FILTER);
  bad[1].policy.set_lookahead_s(0.5);  // no nominal
  bad[1].field = "policy.nominal";
  bad[2].policy.set_rule(v1::LOOKAHEAD);
  bad[2].policy.set_lookahead_s(0.5);
  bad[2].policy.add_extra_disturbance(0.1);
  bad[2].policy.add_extra_disturbance(0.2);  // the model has one disturbance
  bad[2].field = "policy.extra_disturbance";
  bad[3].policy.set_rule(static_cast<v1::FeedbackRule>(42));
  bad[3].field = "policy.rule";
  for (const Bad& b : bad) {
    FeedbackQuery q{{0.1, 0.2}, 0.05, {}, {}};
    q.policy = b.policy;
    auto r = client_->Feedback("di", {q});
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << b.field;
    EXPECT_NE(r.status().message().find(b.field), std::string::npos) << r.status();
  }
  ExpectServing();
}

TEST_F(ServerApi, FeedbackStreamAnswersInOrder) {
  auto stream = client_->OpenFeedbackStream("di");
  ASSERT_TRUE(stream.ok()) << stream.status();
  for (int i = 0; i < 20; ++i) {
    const double x = -0.9 + 0.09 * i;
    auto r = (*stream)->Query({{{x, 0.0}, 0.05, {}, {}}});
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_DOUBLE_EQ((*r)[0].value, local_->Value(std::vector<double>{x, 0.0}));
  }
  EXPECT_TRUE((*stream)->Close().ok());
  // A bad message gets its own error through the client, and the stream goes on.
  auto bad = client_->OpenFeedbackStream("di");
  ASSERT_TRUE(bad.ok());
  auto r = (*bad)->Query({{{0.0}, 0.05, {}, {}}});
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  auto after = (*bad)->Query({{{0.5, 0.2}, 0.05, {}, {}}});
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_DOUBLE_EQ((*after)[0].value, local_->Value(std::vector<double>{0.5, 0.2}));
  EXPECT_TRUE((*bad)->Close().ok());
  ExpectServing();
}

// On the wire: one bad message in a stream is answered with an error that carries its tag
// (and names the field), the stream stays open, and later good messages are answered.
TEST_F(ServerApi, FeedbackStreamAnswersABadMessageAndGoesOn) {
  auto channel = grpc::CreateChannel(server_->target(), grpc::InsecureChannelCredentials());
  auto stub = v1::KernelService::NewStub(channel);
  grpc::ClientContext ctx;
  auto stream = stub->FeedbackStream(&ctx);
  auto request = [](const std::string& kernel, std::vector<double> x, double tau, uint64_t tag) {
    v1::FeedbackRequest r;
    r.set_kernel(kernel);
    r.set_tag(tag);
    v1::FeedbackQuery* q = r.add_queries();
    for (double xi : x) q->mutable_state()->add_x(xi);
    q->set_tau(tau);
    return r;
  };
  const std::vector<v1::FeedbackRequest> sent = {
      request("di", {0.5, 0.2}, 0.05, 11), request("di", {0.5}, 0.05, 12),
      request("di", {0.5, 0.2}, -1, 13), request("nope", {0.5, 0.2}, 0.05, 14),
      request("di", {0.1, 0.1}, 0.05, 15)};
  std::vector<v1::FeedbackResponse> got;
  for (const v1::FeedbackRequest& r : sent) {
    ASSERT_TRUE(stream->Write(r));
    v1::FeedbackResponse response;
    ASSERT_TRUE(stream->Read(&response))
        << "the stream ended after tag " << r.tag() << ": " << stream->Finish().error_message();
    got.push_back(response);
  }
  stream->WritesDone();
  const grpc::Status end = stream->Finish();
  EXPECT_TRUE(end.ok()) << end.error_code() << " " << end.error_message();
  ASSERT_EQ(got.size(), sent.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].tag(), sent[i].tag()) << i;
  for (size_t i : {0u, 4u}) {
    EXPECT_FALSE(got[i].has_error()) << got[i].error().message();
    ASSERT_EQ(got[i].results_size(), 1);
    EXPECT_DOUBLE_EQ(got[i].results(0).value(),
                     local_->Value(std::vector<double>(sent[i].queries(0).state().x().begin(),
                                                       sent[i].queries(0).state().x().end())));
  }
  struct Bad {
    size_t index;
    grpc::StatusCode code;
    const char* field;
  };
  for (const Bad& b : {Bad{1, grpc::StatusCode::INVALID_ARGUMENT, "queries[0].state.x"},
                       Bad{2, grpc::StatusCode::INVALID_ARGUMENT, "queries[0].tau"},
                       Bad{3, grpc::StatusCode::NOT_FOUND, "nope"}}) {
    const v1::FeedbackResponse& r = got[b.index];
    ASSERT_TRUE(r.has_error()) << b.field;
    EXPECT_EQ(r.error().code(), static_cast<int>(b.code)) << r.error().message();
    EXPECT_NE(r.error().message().find(b.field), std::string::npos) << r.error().message();
    // The message says which message of the stream it answers.
    EXPECT_NE(r.error().message().find("tag " + std::to_string(r.tag())), std::string::npos)
        << r.error().message();
    EXPECT_EQ(r.results_size(), 0);
  }
  ExpectServing();
}

TEST_F(ServerApi, BadInputsGetTheirCodeAndTheServerStillServes) {
  const double nan = std::nan(""), inf = INFINITY;
  struct Case {
    const char* what;
    std::function<absl::Status()> call;
    absl::StatusCode code;
    const char* field;
  };
  std::vector<std::vector<double>> too_many(65, std::vector<double>{0, 0});
  v1::ProblemSpec no_axes = DoubleIntegratorSpec();
  no_axes.clear_axes();
  v1::ProblemSpec bad_model = DoubleIntegratorSpec();
  bad_model.set_model("no_such_model");
  v1::ProblemSpec huge = DoubleIntegratorSpec();
  for (v1::Axis& a : *huge.mutable_axes()) a.set_nodes(20000);
  huge.mutable_solver()->set_memory_budget_mib(16);
  v1::ProblemSpec bad_nodes = DoubleIntegratorSpec();
  bad_nodes.mutable_axes(0)->set_nodes(1);
  const std::vector<Case> cases = {
      {"state dimension", [&] { return client_->Value("di", {{0.0}}).status(); },
       absl::StatusCode::kInvalidArgument, "states[0].x"},
      {"NaN",
       [&] {
         return client_->Value("di", {{0, 0}, {0, nan}}).status();
       },
       absl::StatusCode::kInvalidArgument, "states[1].x[1]"},
      {"Inf",
       [&] {
         return client_->Value("di", {{inf, 0}}).status();
       },
       absl::StatusCode::kInvalidArgument, "states[0].x[0]"},
      {"batch over the limit", [&] { return client_->Value("di", too_many).status(); },
       absl::StatusCode::kInvalidArgument, "states: batch of 65"},
      {"empty batch", [&] { return client_->Value("di", {}).status(); },
       absl::StatusCode::kInvalidArgument, "states"},
      {"unknown kernel",
       [&] {
         return client_->Value("nope", {{0, 0}}).status();
       },
       absl::StatusCode::kNotFound, "nope"},
      {"unknown kernel (info)", [&] { return client_->GetKernel("nope").status(); },
       absl::StatusCode::kNotFound, "nope"},
      {"feedback dimension",
       [&] {
         return client_->Feedback("di", {{{0, 0, 0}, 0.1, {}, {}}}).status();
       },
       absl::StatusCode::kInvalidArgument, "queries[0].state.x"},
      {"feedback NaN",
       [&] {
         return client_->Feedback("di", {{{nan, 0}, 0.1, {}, {}}}).status();
       },
       absl::StatusCode::kInvalidArgument, "queries[0].state.x[0]"},
      {"feedback tau",
       [&] {
         return client_->Feedback("di", {{{0, 0}, -1, {}, {}}}).status();
       },
       absl::StatusCode::kInvalidArgument, "queries[0].tau"},
      {"feedback candidates",
       [&] {
         return client_->Feedback("di", {{{0, 0}, 0.1, {{1}, {2}}, {}}}).status();
       },
       absl::StatusCode::kInvalidArgument, "queries[0].controls"},
      {"feedback empty candidates",
       [&] {
         return client_->Feedback("di", {{{0, 0}, 0.1, {{}}, {}}}).status();
       },
       absl::StatusCode::kInvalidArgument, "queries[0].controls[0].values"},
      {"feedback batch",
       [&] {
         return client_->Feedback("di", std::vector<FeedbackQuery>(65, {{0, 0}, 0.1, {}, {}}))
             .status();
       },
       absl::StatusCode::kInvalidArgument, "queries: batch of 65"},
      {"feedback unknown kernel",
       [&] {
         return client_->Feedback("x", {{{0, 0}, 0.1, {}, {}}}).status();
       },
       absl::StatusCode::kNotFound, "'x'"},
      {"spec without axes", [&] { return client_->SubmitSolve(no_axes, "a").status(); },
       absl::StatusCode::kInvalidArgument, "axes"},
      {"spec with unknown model", [&] { return client_->SubmitSolve(bad_model, "b").status(); },
       absl::StatusCode::kInvalidArgument, "model"},
      {"spec with one node", [&] { return client_->SubmitSolve(bad_nodes, "c").status(); },
       absl::StatusCode::kInvalidArgument, "axes[0].nodes"},
      {"spec over the memory budget", [&] { return client_->SubmitSolve(huge, "d").status(); },
       absl::StatusCode::kResourceExhausted, "memory_budget_mib"},
      {"bad kernel name",
       [&] { return client_->SubmitSolve(DoubleIntegratorSpec(), "../x").status(); },
       absl::StatusCode::kInvalidArgument, "name"},
      {"slice axis", [&] { return client_->GetSlice("di", "x", "zz", {}).status(); },
       absl::StatusCode::kInvalidArgument, "zz"},
      {"unknown job", [&] { return client_->GetJob("999").status(); }, absl::StatusCode::kNotFound,
       "999"},
      {"download unknown", [&] { return client_->Download("nope", *store_ + "/../x.h5").status(); },
       absl::StatusCode::kNotFound, "nope"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    absl::Status s = c.call();
    EXPECT_EQ(s.code(), c.code) << s;
    EXPECT_NE(s.message().find(c.field), std::string::npos) << s;
    ExpectServing();
  }
  // None of the refused specs became a job.
  auto jobs = client_->ListJobs();
  ASSERT_TRUE(jobs.ok());
  for (const v1::Job& j : *jobs) EXPECT_NE(j.state(), v1::FAILED) << j.error();
}

// The store is a source: a kernel file copied in is served without a restart, one removed is
// dropped, and a corrupt one is skipped while the others keep serving.
TEST_F(ServerApi, PicksUpFilesAddedToAndRemovedFromTheStore) {
  auto wait_for = [](const std::function<bool()>& pred) {
    for (int i = 0; i < 100 && !pred(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return pred();
  };
  std::filesystem::copy_file(*store_ + "/di.h5", *store_ + "/copy.h5");
  { std::ofstream(*store_ + "/junk.h5") << "not a kernel"; }
  ASSERT_TRUE(wait_for([] { return client_->GetKernel("copy").ok(); })) << server_->Log();
  auto v = client_->Value("copy", {{0, 0}});
  ASSERT_TRUE(v.ok()) << v.status();
  EXPECT_DOUBLE_EQ((*v)[0], local_->Value(std::vector<double>{0, 0}));
  EXPECT_EQ(client_->GetKernel("junk").status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(server_->Log().find("skipping " + *store_ + "/junk.h5"), std::string::npos);
  std::filesystem::remove(*store_ + "/copy.h5");
  std::filesystem::remove(*store_ + "/junk.h5");
  EXPECT_TRUE(wait_for(
      [] { return client_->GetKernel("copy").status().code() == absl::StatusCode::kNotFound; }));
  ExpectServing();
}

// Rollout flies the solver's own function (solver/rollout.h): the same samples as a local
// flight, self-describing, bounded, and every bad input refused by name.
TEST_F(ServerApi, RolloutFliesTheSolversFlightAndRefusesUnboundedWork) {
  auto model = viab::testing::ExampleModels().Create("double_integrator", local_->parameters);
  ASSERT_TRUE(model.ok());
  v1::RolloutRequest request;
  request.set_kernel("di");
  request.mutable_start()->add_x(0.2);
  request.mutable_start()->add_x(-0.1);
  request.set_horizon_s(3);
  request.set_tau_s(0.2);
  request.set_max_step_s(0.05);
  request.set_wind(v1::WIND_RANDOM_VERTICES);
  request.set_seed(11);
  absl::StatusOr<v1::RolloutResponse> r = client_->Rollout(request);
  ASSERT_TRUE(r.ok()) << r.status();
  RolloutOptions o;
  o.horizon = 3;
  o.tau = 0.2;
  o.max_step = 0.05;
  o.wind = {WindKind::kRandomVertices, 0, 1.0, 11};
  absl::StatusOr<Rollout> local = Fly(*local_, **model, {0.2, -0.1}, o);
  ASSERT_TRUE(local.ok()) << local.status();
  ASSERT_EQ(r->samples_size(), static_cast<int>(local->samples.size()));
  for (int i = 0; i < r->samples_size(); ++i) {
    const v1::RolloutSample& a = r->samples(i);
    const RolloutSample& b = local->samples[i];
    EXPECT_EQ(a.time_s(), b.time);
    EXPECT_EQ(std::vector<double>(a.state().begin(), a.state().end()), b.state);
    EXPECT_EQ(std::vector<double>(a.command().begin(), a.command().end()), b.command);
    EXPECT_EQ(std::vector<double>(a.wind().begin(), a.wind().end()), b.wind);
    EXPECT_EQ(a.value(), b.value);
  }
  ASSERT_EQ(r->axes_size(), 2);
  EXPECT_EQ(r->axes(1).name(), "y");
  EXPECT_EQ(r->axes(1).unit(), "m/s");
  EXPECT_EQ(r->axes(0).upper(), 1.0);
  ASSERT_EQ(r->controls_size(), 1);
  EXPECT_EQ(r->controls(0).name(), "u");
  ASSERT_EQ(r->disturbances_size(), 1);
  EXPECT_EQ(r->tau_s(), 0.2);
  EXPECT_EQ(r->decisions(), 15u);
  EXPECT_EQ(r->rk4_steps(), 60u);
  EXPECT_FALSE(r->left_box());

  // The adversary drives (0.9, 0.9) out through x's upper face.
  v1::RolloutRequest out = request;
  out.mutable_start()->set_x(0, 0.9);
  out.mutable_start()->set_x(1, 0.9);
  out.set_wind(v1::WIND_ADVERSARY);
  r = client_->Rollout(out);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_TRUE(r->left_box());
  EXPECT_EQ(r->exit_axis(), "x");
  EXPECT_EQ(r->exit_side(), "upper");
  EXPECT_GT(r->exit_time_s(), 0.1);
  EXPECT_LT(r->exit_time_s(), 0.2);
  EXPECT_EQ(r->samples(r->samples_size() - 1).time_s(), r->exit_time_s());

  struct Bad {
    std::function<void(v1::RolloutRequest&)> edit;
    absl::StatusCode code;
    std::string field;
  };
  const std::vector<Bad> bad = {
      {[](v1::RolloutRequest& q) { q.set_kernel("nope"); }, absl::StatusCode::kNotFound, "nope"},
      {[](v1::RolloutRequest& q) { q.mutable_start()->add_x(0); },
       absl::StatusCode::kInvalidArgument, "start"},
      {[](v1::RolloutRequest& q) { q.mutable_start()->set_x(0, 2); },
       absl::StatusCode::kInvalidArgument, "outside the box"},
      {[](v1::RolloutRequest& q) { q.set_horizon_s(1e6); }, absl::StatusCode::kInvalidArgument,
       "horizon_s"},
      {[](v1::RolloutRequest& q) { q.set_horizon_s(-1); }, absl::StatusCode::kInvalidArgument,
       "horizon_s"},
      {[](v1::RolloutRequest& q) { q.set_tau_s(0); }, absl::StatusCode::kInvalidArgument, "tau_s"},
      {[](v1::RolloutRequest& q) {
         q.set_horizon_s(3600);
         q.set_tau_s(1e-3);
       },
       absl::StatusCode::kInvalidArgument, "decisions"},
      {[](v1::RolloutRequest& q) {
         q.set_horizon_s(3600);
         q.set_max_step_s(1e-4);
       },
       absl::StatusCode::kResourceExhausted, "RK4 steps"},
      {[](v1::RolloutRequest& q) { q.set_max_step_s(-1); }, absl::StatusCode::kInvalidArgument,
       "max_step_s"},
      {[](v1::RolloutRequest& q) { q.set_wind(static_cast<v1::WindStrategy>(99)); },
       absl::StatusCode::kInvalidArgument, "wind"},
      {[](v1::RolloutRequest& q) {
         q.set_wind(v1::WIND_HELD_VERTEX);
         q.set_vertex(2);
       },
       absl::StatusCode::kInvalidArgument, "vertex"},
      {[](v1::RolloutRequest& q) { q.mutable_policy()->set_rule(v1::CERTIFIED); },
       absl::StatusCode::kFailedPrecondition, "INNER"},
      {[](v1::RolloutRequest& q) { q.mutable_policy()->set_rule(v1::LOOKAHEAD); },
       absl::StatusCode::kInvalidArgument, "policy"},
  };
  for (const Bad& b : bad) {
    v1::RolloutRequest q = request;
    b.edit(q);
    absl::StatusOr<v1::RolloutResponse> e = client_->Rollout(q);
    ASSERT_FALSE(e.ok()) << b.field;
    EXPECT_EQ(e.status().code(), b.code) << e.status();
    EXPECT_NE(e.status().message().find(b.field), std::string::npos) << e.status();
  }
  ExpectServing();
}

// INNER's certified strategy is served like every rule: Feedback answers the local strategy's
// u*, and Rollout holds it for the kernel's delta without leaving the box.
TEST_F(ServerApi, ServesInnersCertifiedStrategy) {
  Problem p = testing::MustBuild(R"({
    "name": "double integrator, inner",
    "model": "double_integrator",
    "axes": [{"name": "x", "unit": "m", "lower": -1, "upper": 1, "nodes": 101},
             {"name": "y", "unit": "m/s", "lower": -1, "upper": 1, "nodes": 101}],
    "controls": [{"name": "u", "lower": -1, "upper": 1, "count": 21}],
    "disturbances": [{"name": "v", "lower": -0.5, "upper": 0.5, "count": 2}],
    "solver": {"algorithm": "INNER"}})");
  absl::StatusOr<Kernel> inner = Solve(p);
  ASSERT_TRUE(inner.ok()) << inner.status();
  ASSERT_TRUE(WriteKernel(*inner, *store_ + "/inner.h5").ok());
  for (int i = 0; i < 100 && !client_->GetKernel("inner").ok(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  v1::FeedbackPolicy certified;
  certified.set_rule(v1::CERTIFIED);
  FeedbackPolicy local_policy;
  local_policy.rule = FeedbackRule::kCertified;
  int inside = 0;
  for (const std::vector<double>& x : std::vector<std::vector<double>>{
           {0.0, 0.0}, {0.3, -0.2}, {-0.5, 0.4}, {0.6, 0.1}, {-0.2, -0.3}}) {
    if (inner->Value(x) > 0) continue;
    ++inside;
    absl::StatusOr<std::vector<client::FeedbackAnswer>> a =
        client_->Feedback("inner", {{x, 0.05, {}, {}, certified}});
    ASSERT_TRUE(a.ok()) << a.status();
    absl::StatusOr<FeedbackResult> r =
        ComputeFeedback(*inner, *p.model, x, 0.05, nullptr, nullptr, &local_policy);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ((*a)[0].u, r->u);
    EXPECT_EQ((*a)[0].minmax, r->minmax);
    EXPECT_LE((*a)[0].minmax, 0);  // every cell u* reaches is viable
    v1::RolloutRequest q;
    q.set_kernel("inner");
    q.mutable_start()->mutable_x()->Add(x.begin(), x.end());
    q.set_horizon_s(5);
    *q.mutable_policy() = certified;
    q.set_wind(v1::WIND_RANDOM_VERTICES);
    absl::StatusOr<v1::RolloutResponse> f = client_->Rollout(q);
    ASSERT_TRUE(f.ok()) << f.status();
    EXPECT_EQ(f->tau_s(), inner->stats.delta_min);
    EXPECT_FALSE(f->left_box());
  }
  EXPECT_GE(inside, 3);
  std::filesystem::remove(*store_ + "/inner.h5");
}

// A composite spec solved by the server (its parts in turn), then served: GetKernel lists the
// parts, Value, Feedback and GetSlice answer what the solver answers on the file, CERTIFIED is
// refused, Download gives the file.
TEST_F(ServerApi, SolvesAndServesACompositeKernel) {
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(testing::ReadFile(
      std::string(VIAB_SOURCE_DIR) + "/examples/coupled_integrators_composite.json"));
  ASSERT_TRUE(spec.ok()) << spec.status();
  absl::StatusOr<v1::Job> job = SolveAndWait(*client_, *spec, "composite");
  ASSERT_TRUE(job.ok()) << job.status();
  ASSERT_EQ(job->state(), v1::SUCCEEDED) << job->error();
  absl::StatusOr<Kernel> local = ReadKernel(*store_ + "/composite.h5");
  ASSERT_TRUE(local.ok()) << local.status();
  ASSERT_NE(local->composite, nullptr);
  absl::StatusOr<v1::KernelInfo> info = client_->GetKernel("composite");
  ASSERT_TRUE(info.ok()) << info.status();
  ASSERT_EQ(info->parts_size(), 2);
  EXPECT_EQ(info->parts(0).model(), "coupled_integrators_1");
  EXPECT_EQ(info->parts(1).axes(0).name(), "x2");
  EXPECT_EQ(info->parts(1).nodes(), 81u * 81u);
  EXPECT_EQ(info->parts(1).stats().soundness(), "inner");
  EXPECT_EQ(info->stats().soundness(), "inner");
  EXPECT_DOUBLE_EQ(info->parts(0).stats().kernel_fraction(),
                   local->composite->parts[0].kernel.stats.kernel_fraction);
  EXPECT_EQ(info->axes_size(), 4);

  auto model = viab::testing::ExampleModels().Create(local->model, local->parameters);
  ASSERT_TRUE(model.ok());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> d(-1.1, 1.1);
  std::vector<std::vector<double>> states;
  std::vector<FeedbackQuery> queries;
  for (int i = 0; i < 40; ++i) {
    states.push_back({d(rng) * 0.6, d(rng) * 0.6, d(rng), d(rng)});
    queries.push_back({states.back(), 0.05, {}, {}});
  }
  auto values = client_->Value("composite", states);
  ASSERT_TRUE(values.ok()) << values.status();
  auto answers = client_->Feedback("composite", queries);
  ASSERT_TRUE(answers.ok()) << answers.status();
  int inside = 0;
  for (size_t i = 0; i < states.size(); ++i) {
    EXPECT_DOUBLE_EQ((*values)[i], local->Value(states[i]));
    inside += (*values)[i] <= 0;
    auto r = ComputeFeedback(*local, **model, states[i], 0.05);
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_EQ((*answers)[i].u.size(), 2u);  // the whole game's u1, u2
    EXPECT_EQ((*answers)[i].u, r->u);
    EXPECT_EQ((*answers)[i].v, r->v);
    EXPECT_DOUBLE_EQ((*answers)[i].minmax, r->minmax);
  }
  EXPECT_GT(inside, 0);
  v1::FeedbackPolicy certified;
  certified.set_rule(v1::CERTIFIED);
  auto refused = client_->Feedback("composite", {{states[0], 0.05, {}, {}, certified}});
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition) << refused.status();
  absl::StatusOr<v1::SliceResponse> slice = client_->GetSlice("composite", "x1", "x2", {});
  ASSERT_TRUE(slice.ok()) << slice.status();
  ASSERT_EQ(slice->x_size(), 21);
  for (int iy = 0; iy < slice->y_size(); iy += 5) {
    for (int ix = 0; ix < slice->x_size(); ix += 5) {
      std::vector<double> x(slice->fixed().begin(), slice->fixed().end());
      x[0] = slice->x(ix);
      x[2] = slice->y(iy);
      EXPECT_DOUBLE_EQ(slice->values(iy * slice->x_size() + ix), local->Value(x));
    }
  }
  // With the parts on one delta, the store attaches the parts' models and serves CERTIFIED:
  // each part's own certified command, as the solver gives it.
  for (v1::ProblemSpec& part : *spec->mutable_parts()) {
    part.mutable_solver()->set_time_step(v1::FIXED);
    part.mutable_solver()->set_fixed_delta_s(0.12);
  }
  absl::StatusOr<Kernel> fixed = Solve(testing::MustBuild(SpecToJson(*spec)));
  ASSERT_TRUE(fixed.ok()) << fixed.status();
  ASSERT_TRUE(WriteKernel(*fixed, *store_ + "/ccert.h5").ok());
  ASSERT_TRUE(AttachPartModels(*fixed, viab::testing::ExampleModels()).ok());
  for (int i = 0; i < 100 && !client_->GetKernel("ccert").ok(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  FeedbackPolicy local_certified;
  local_certified.rule = FeedbackRule::kCertified;
  const std::vector<double> origin = {0, 0, 0, 0};
  auto served = client_->Feedback("ccert", {{origin, 0.05, {}, {}, certified}});
  ASSERT_TRUE(served.ok()) << served.status();
  auto mine = ComputeFeedback(*fixed, **model, origin, 0.05, nullptr, nullptr, &local_certified);
  ASSERT_TRUE(mine.ok()) << mine.status();
  EXPECT_EQ((*served)[0].u, mine->u);
  EXPECT_LE((*served)[0].minmax, 0);
  std::filesystem::remove(*store_ + "/ccert.h5");
  // A flight under the whole game's model: V along it is the composite's.
  v1::RolloutRequest q;
  q.set_kernel("composite");
  const std::vector<double> start = {0.0, 0.0, 0.0, 0.0};
  q.mutable_start()->mutable_x()->Add(start.begin(), start.end());
  q.set_horizon_s(2);
  q.set_tau_s(0.1);
  absl::StatusOr<v1::RolloutResponse> f = client_->Rollout(q);
  ASSERT_TRUE(f.ok()) << f.status();
  ASSERT_GT(f->samples_size(), 10);
  for (const auto& sample : f->samples()) {
    ASSERT_EQ(sample.state_size(), 4);
    ASSERT_EQ(sample.command_size(), 2);
    std::vector<double> x(sample.state().begin(), sample.state().end());
    EXPECT_DOUBLE_EQ(sample.value(), local->Value(x));
  }
  std::filesystem::remove(*store_ + "/composite.h5");
}

// A verified kernel file carries its figures to GetKernel.
TEST_F(ServerApi, GetKernelShowsTheVerificationFigures) {
  Kernel k = *local_;
  k.stats.verification.present = true;
  k.stats.verification.samples = 7;
  k.stats.verification.horizon = 12;
  k.stats.verification.note = "held vertices: all 2";
  VerifyCase c;
  c.policy = "plain";
  c.wind = "adversary";
  c.viable_starts = 7;
  c.leaks = 1;
  c.leak_upper95 = 0.5;
  c.nonviable_starts = 7;
  c.driven_out = 6;
  k.stats.verification.cases = {c};
  ASSERT_TRUE(WriteKernel(k, *store_ + "/verified.h5").ok());
  absl::StatusOr<v1::KernelInfo> info;
  for (int i = 0; i < 100; ++i) {
    info = client_->GetKernel("verified");
    if (info.ok()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(info.ok()) << info.status();
  ASSERT_TRUE(info->has_verification());
  EXPECT_EQ(info->verification().samples(), 7u);
  EXPECT_EQ(info->verification().horizon_s(), 12.0);
  EXPECT_EQ(info->verification().note(), "held vertices: all 2");
  ASSERT_EQ(info->verification().cases_size(), 1);
  EXPECT_EQ(info->verification().cases(0).wind(), "adversary");
  EXPECT_EQ(info->verification().cases(0).leaks(), 1u);
  EXPECT_EQ(info->verification().cases(0).tightness_driven_out(), 6u);
  EXPECT_FALSE(client_->GetKernel("di")->has_verification());
  std::filesystem::remove(*store_ + "/verified.h5");
}

// A spec's verify section: the solve job flies the finished kernel and the published file
// carries the figures, the same as `viabsolve verify` computes from that file.
TEST_F(ServerApi, ASolveWithAVerifySectionPublishesItsFigures) {
  v1::ProblemSpec spec = DoubleIntegratorSpec();
  for (v1::Axis& a : *spec.mutable_axes()) a.set_nodes(41);
  spec.mutable_solver()->set_tolerance(1e-4);
  spec.mutable_verify()->set_samples(30);
  spec.mutable_verify()->set_horizon_s(5);
  spec.mutable_verify()->set_seed(2);
  absl::StatusOr<v1::Job> job = SolveAndWait(*client_, spec, "di_verified");
  ASSERT_TRUE(job.ok()) << job.status();
  ASSERT_EQ(job->state(), v1::SUCCEEDED) << job->error();
  absl::StatusOr<v1::KernelInfo> info = client_->GetKernel("di_verified");
  ASSERT_TRUE(info.ok()) << info.status();
  ASSERT_TRUE(info->has_verification());
  const v1::Verification& v = info->verification();
  EXPECT_EQ(v.samples(), 30u);
  EXPECT_EQ(v.horizon_s(), 5.0);
  EXPECT_EQ(v.seed(), 2u);
  ASSERT_EQ(v.cases_size(), 4);  // adversary, random, the 2 held vertices

  absl::StatusOr<Kernel> k = ReadKernel(*store_ + "/di_verified.h5");
  ASSERT_TRUE(k.ok()) << k.status();
  ASSERT_TRUE(k->stats.verification.present);
  VerifyOptions o;
  o.samples = 30;
  o.horizon = 5;
  o.seed = 2;
  o.threads = 1;
  const Problem p = testing::MustBuild(SpecToJson(spec));
  absl::StatusOr<Verification> local = VerifyKernel(*k, *p.model, o);
  ASSERT_TRUE(local.ok()) << local.status();
  ASSERT_EQ(local->cases.size(), 4u);
  int64_t driven_out = 0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(v.cases(i).wind(), local->cases[i].wind);
    EXPECT_EQ(v.cases(i).viable_starts(), static_cast<uint64_t>(local->cases[i].viable_starts));
    EXPECT_EQ(v.cases(i).leaks(), static_cast<uint64_t>(local->cases[i].leaks));
    EXPECT_EQ(v.cases(i).tightness_driven_out(), static_cast<uint64_t>(local->cases[i].driven_out));
    driven_out += local->cases[i].driven_out;
  }
  EXPECT_GT(driven_out, 0);  // the figures say something
  std::filesystem::remove(*store_ + "/di_verified.h5");
}

TEST_F(ServerApi, MutatingCallsNeedTheToken) {
  for (const std::string token : {"", "wrong"}) {
    SCOPED_TRACE(token);
    auto anon = Connect(server_->target(), token);
    EXPECT_EQ(anon->SubmitSolve(DoubleIntegratorSpec(), "x").status().code(),
              absl::StatusCode::kUnauthenticated);
    EXPECT_EQ(anon->CancelJob("1").status().code(), absl::StatusCode::kUnauthenticated);
    EXPECT_EQ(anon->DeleteKernel("di").code(), absl::StatusCode::kUnauthenticated);
    // Queries need none.
    EXPECT_TRUE(anon->Value("di", {{0, 0}}).ok());
    EXPECT_TRUE(anon->ListJobs().ok());
  }
  EXPECT_TRUE(client_->GetKernel("di").ok());  // not deleted
}

TEST_F(ServerApi, DownloadReassemblesABigKernelAndDeleteRemovesIt) {
  absl::StatusOr<v1::Job> job = SolveAndWait(*client_, BigSpec(20), "big");
  ASSERT_TRUE(job.ok()) << job.status();
  ASSERT_EQ(job->state(), v1::SUCCEEDED) << job->error();
  const std::string stored = *store_ + "/big.h5";
  ASSERT_GT(std::filesystem::file_size(stored), uint64_t{4} << 20);
  const std::string out = *store_ + ".download.h5";
  int chunks = 0;
  auto bytes = client_->Download("big", out, [&](uint64_t, uint64_t) { ++chunks; });
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  EXPECT_EQ(*bytes, std::filesystem::file_size(stored));
  EXPECT_GE(chunks, 5);  // 1 MiB chunks
  EXPECT_TRUE(testing::ReadFile(out) == testing::ReadFile(stored)) << "files differ";
  std::filesystem::remove(out);

  ASSERT_TRUE(client_->DeleteKernel("big").ok());
  EXPECT_FALSE(std::filesystem::exists(stored));
  EXPECT_EQ(client_->GetKernel("big").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->DeleteKernel("big").code(), absl::StatusCode::kNotFound);
}

// The lifecycle: one server, restarted on the same store.
TEST(ServerLifecycle, LoadWhileSolvingKillNineRestartAndDrain) {
  const std::string store = testing::TempDir("life");
  const std::vector<std::string> args = {"--token", kToken, "--threads", "1", "--checkpoint-every",
                                         "1"};
  auto server = std::make_unique<ServerProcess>(store, args);
  ASSERT_TRUE(server->Start()) << server->Log();
  auto c = Connect(server->target(), kToken);
  auto di = SolveAndWait(*c, DoubleIntegratorSpec(), "di");
  ASSERT_TRUE(di.ok() && di->state() == v1::SUCCEEDED) << di.status();

  // A solve that runs until cancelled (tolerance 1e-12 on 1.4 M nodes).
  auto long_job = c->SubmitSolve(BigSpec(0), "long");
  ASSERT_TRUE(long_job.ok()) << long_job.status();
  const std::string id = long_job->id();
  WaitFor(
      *c, id, [](const v1::Job& j) { return j.state() == v1::RUNNING; }, 10);

  // 8 clients at 50 Hz for 5 s while it runs.
  {
    std::atomic<int> errors{0};
    std::vector<std::vector<double>> latencies(8);
    std::vector<std::thread> threads;
    for (int t = 0; t < 8; ++t) {
      threads.emplace_back([&, t] {
        auto mine = Connect(server->target(), "");
        std::mt19937 rng(t);
        std::uniform_real_distribution<double> d(-1, 1);
        auto next = std::chrono::steady_clock::now();
        for (int i = 0; i < 250; ++i) {
          next += std::chrono::milliseconds(20);
          const auto t0 = std::chrono::steady_clock::now();
          auto r = mine->Feedback("di", {{{d(rng), d(rng)}, 0.05, {}, {}}});
          latencies[t].push_back(
              std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                  .count());
          if (!r.ok()) ++errors;
          std::this_thread::sleep_until(next);
        }
      });
    }
    for (std::thread& th : threads) th.join();
    std::vector<double> all;
    for (auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
    std::sort(all.begin(), all.end());
    std::printf(
        "load: %zu feedback calls from 8 clients at 50 Hz during a solve: p50 %.0f us, "
        "p99 %.0f us, max %.0f us, %d errors\n",
        all.size(), all[all.size() / 2], all[all.size() * 99 / 100], all.back(), errors.load());
    EXPECT_EQ(errors.load(), 0);
    EXPECT_EQ(all.size(), 2000u);
  }

  // Deadlines: a watch of a running job with a 300 ms deadline ends with DEADLINE_EXCEEDED.
  {
    auto channel = grpc::CreateChannel(server->target(), grpc::InsecureChannelCredentials());
    auto stub = v1::SolveService::NewStub(channel);
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(300));
    v1::GetJobRequest req;
    req.set_id(id);
    auto reader = stub->WatchJob(&ctx, req);
    v1::Job j;
    while (reader->Read(&j)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
    // The deadline ended the watch, not the job: it is still running.
    absl::StatusOr<v1::Job> after = c->GetJob(id);
    ASSERT_TRUE(after.ok()) << after.status();
    EXPECT_EQ(after->state(), v1::RUNNING);
  }

  // kill -9 once a checkpoint exists.
  const std::string checkpoint = store + "/.jobs/" + id + ".checkpoint.h5";
  for (int i = 0; i < 200 && !std::filesystem::exists(checkpoint); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(std::filesystem::exists(checkpoint)) << server->Log();
  const uint64_t before = c->GetJob(id)->progress().iteration();
  EXPECT_EQ(server->Kill(SIGKILL), -SIGKILL);

  // A corrupt file in the store is logged and skipped; the other kernels are served.
  { std::ofstream(store + "/corrupt.h5") << "not a kernel"; }
  ASSERT_TRUE(server->Start()) << server->Log();
  c = Connect(server->target(), kToken);
  EXPECT_NE(server->Log().find("skipping " + store + "/corrupt.h5"), std::string::npos)
      << server->Log();
  auto list = c->ListKernels();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->size(), 1u);  // di; "long" never finished
  EXPECT_TRUE(c->Value("di", {{0, 0}}).ok());
  auto jobs = c->ListJobs();
  ASSERT_TRUE(jobs.ok());
  ASSERT_EQ(jobs->size(), 2u);
  v1::Job resumed = WaitFor(
      *c, id,
      [](const v1::Job& j) { return j.state() == v1::RUNNING && j.progress().iteration() > 0; },
      20);
  EXPECT_EQ(resumed.state(), v1::RUNNING) << resumed.error();
  EXPECT_EQ(resumed.restarts(), 1u);
  // The worker logs the resume once it has read and checked the checkpoint.
  for (int i = 0; i < 200 && server->Log().find("job " + id + " resumes from") == std::string::npos;
       ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_NE(server->Log().find("job " + id + " resumes from"), std::string::npos) << server->Log();
  EXPECT_GT(resumed.progress().iteration(), 0u);
  (void)before;

  // SIGTERM drains: exit 0, the running job checkpointed and back to QUEUED for the next start.
  EXPECT_EQ(server->Kill(SIGTERM), 0) << server->Log();
  EXPECT_NE(server->Log().find("checkpointed at iteration"), std::string::npos) << server->Log();
  ASSERT_TRUE(server->Start()) << server->Log();
  c = Connect(server->target(), kToken);
  v1::Job again = WaitFor(
      *c, id, [](const v1::Job& j) { return j.state() == v1::RUNNING; }, 20);
  EXPECT_EQ(again.state(), v1::RUNNING);
  EXPECT_EQ(again.restarts(), 1u);  // a clean stop is no crash

  auto cancelled = c->CancelJob(id);
  ASSERT_TRUE(cancelled.ok()) << cancelled.status();
  v1::Job end = WaitFor(
      *c, id,
      [](const v1::Job& j) {
        return j.state() == v1::SUCCEEDED || j.state() == v1::FAILED || j.state() == v1::CANCELLED;
      },
      20);
  EXPECT_EQ(end.state(), v1::CANCELLED);
  EXPECT_FALSE(std::filesystem::exists(checkpoint));
  EXPECT_EQ(c->CancelJob(id).status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(server->Kill(SIGTERM), 0);
  std::filesystem::remove_all(store);
}

// A composite job stopped by SIGTERM in its second part: viabd checkpoints the parts done and the
// iterate, and after the restart the job resumes there and finishes with the kernel a solve
// without interruption gives, value for value.
TEST(ServerLifecycle, ACompositeJobResumesInItsSecondPart) {
  const std::string store = testing::TempDir("composite_life");
  auto server = std::make_unique<ServerProcess>(
      store, std::vector<std::string>{"--token", kToken, "--threads", "1"});
  ASSERT_TRUE(server->Start()) << server->Log();
  auto c = Connect(server->target(), kToken);
  absl::StatusOr<v1::ProblemSpec> spec = ParseSpecJson(testing::ReadFile(
      std::string(VIAB_SOURCE_DIR) + "/examples/coupled_integrators_composite.json"));
  ASSERT_TRUE(spec.ok()) << spec.status();
  for (v1::ProblemSpec& part : *spec->mutable_parts()) {  // eq. (9), long enough to stop in
    v1::SolverOptions* o = part.mutable_solver();
    o->set_algorithm(v1::UPWIND);
    o->set_max_iterations(2500);
    o->set_tolerance(1e-12);
    o->set_acceleration(v1::NO_ACCELERATION);
    for (v1::Axis& a : *part.mutable_axes()) a.set_nodes(141);
  }
  auto job = c->SubmitSolve(*spec, "cjob");
  ASSERT_TRUE(job.ok()) << job.status();
  const std::string id = job->id();
  v1::Job second = WaitFor(
      *c, id,
      [](const v1::Job& j) {
        return j.progress().part() == 1 || (j.state() != v1::RUNNING && j.state() != v1::QUEUED);
      },
      60);
  ASSERT_EQ(second.state(), v1::RUNNING) << second.error();
  ASSERT_EQ(second.progress().parts(), 2u);
  EXPECT_EQ(second.progress().part_model(), "coupled_integrators_2");
  EXPECT_EQ(server->Kill(SIGTERM), 0) << server->Log();
  EXPECT_NE(server->Log().find("checkpointed at iteration"), std::string::npos) << server->Log();
  absl::StatusOr<Kernel> cp = ReadKernel(store + "/.jobs/" + id + ".checkpoint.h5");
  ASSERT_TRUE(cp.ok()) << cp.status();
  ASSERT_NE(cp->composite, nullptr);
  ASSERT_EQ(cp->composite->parts.size(), 2u);
  EXPECT_TRUE(cp->composite->parts[0].kernel.complete);
  EXPECT_FALSE(cp->composite->parts[1].kernel.complete);

  ASSERT_TRUE(server->Start()) << server->Log();
  c = Connect(server->target(), kToken);
  v1::Job end = WaitFor(
      *c, id,
      [](const v1::Job& j) { return j.state() == v1::SUCCEEDED || j.state() == v1::FAILED; }, 60);
  ASSERT_EQ(end.state(), v1::SUCCEEDED) << end.error() << server->Log();
  EXPECT_NE(server->Log().find("job " + id + " resumes from"), std::string::npos) << server->Log();
  absl::StatusOr<Kernel> served = ReadKernel(store + "/cjob.h5");
  ASSERT_TRUE(served.ok()) << served.status();
  spec->mutable_solver()->set_threads(1);
  Problem p = testing::MustBuild(SpecToJson(*spec));
  absl::StatusOr<Kernel> local = Solve(p);
  ASSERT_TRUE(local.ok()) << local.status();
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(served->composite->parts[i].kernel.values, local->composite->parts[i].kernel.values)
        << "part " << i;
    EXPECT_EQ(served->composite->parts[i].kernel.stats.iterations, 2500u);
  }
  EXPECT_EQ(server->Kill(SIGTERM), 0);
  std::filesystem::remove_all(store);
}

// TLS with a self-signed certificate for 127.0.0.1: a client that trusts it gets answers,
// a plaintext client gets none.
TEST(ServerTls, ServesOverTlsWithTheConfiguredCertificate) {
  if (std::system("command -v openssl >/dev/null") != 0) GTEST_SKIP() << "openssl not installed";
  const std::string store = testing::TempDir("tls");
  const std::string cert = store + ".crt", key = store + ".key";
  const std::string cmd =
      "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost "
      "-addext subjectAltName=IP:127.0.0.1 -keyout " +
      key + " -out " + cert + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  ServerProcess server(store, {"--tls-cert", cert, "--tls-key", key});
  ASSERT_TRUE(server.Start()) << server.Log();
  ClientOptions o;
  o.target = server.target();
  o.tls = true;
  o.tls_ca_file = cert;
  o.timeout_seconds = 5;
  auto tls = ViabClient::Connect(o);
  ASSERT_TRUE(tls.ok());
  auto health = (*tls)->Health();
  EXPECT_TRUE(health.ok()) << health.status();
  EXPECT_EQ(health.value_or(""), "SERVING");
  o.tls = false;
  o.timeout_seconds = 2;
  auto plain = ViabClient::Connect(o);
  EXPECT_FALSE((*plain)->Health().ok());
  EXPECT_EQ(server.Kill(SIGTERM), 0);
  std::filesystem::remove_all(store);
  std::filesystem::remove(cert);
  std::filesystem::remove(key);
}

}  // namespace
}  // namespace viab
