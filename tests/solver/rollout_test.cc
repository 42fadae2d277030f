// The one rollout (solver/rollout.h) and INNER's certified strategy (D6) on the double
// integrator, whose kernel is known in closed form.
#include "solver/rollout.h"

#include <atomic>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "gtest/gtest.h"
#include "solver/discriminating_scheme.h"
#include "solver/feedback.h"
#include "solver/kernel_io.h"
#include "solver/models/examples.h"
#include "solver/solver.h"
#include "solver/verify.h"
#include "test_specs.h"

namespace viab {
namespace {

using testing::DoubleIntegratorAlgorithmJson;
using testing::MustBuild;

struct Solved {
  Problem problem;
  Kernel kernel;
};

const Solved& Inner() {
  static const Solved* s = [] {
    auto* out = new Solved{MustBuild(DoubleIntegratorAlgorithmJson(101, "INNER")), {}};
    absl::StatusOr<Kernel> k = Solve(out->problem);
    EXPECT_TRUE(k.ok()) << k.status();
    out->kernel = *std::move(k);
    return out;
  }();
  return *s;
}

const Solved& Upwind() {
  static const Solved* s = [] {
    auto* out = new Solved{MustBuild(DoubleIntegratorAlgorithmJson(101, "UPWIND", 2)), {}};
    absl::StatusOr<Kernel> k = Solve(out->problem);
    EXPECT_TRUE(k.ok()) << k.status();
    out->kernel = *std::move(k);
    return out;
  }();
  return *s;
}

TEST(RolloutTest, Rk4IsExactOnTheDoubleIntegratorBetweenDecisions) {
  const Solved& s = Upwind();
  RolloutOptions o;
  o.horizon = 3;
  o.tau = 0.2;
  o.max_step = 0.05;
  o.wind = {WindKind::kHeldVertex, 1};  // v = +0.5 throughout
  absl::StatusOr<Rollout> r = Fly(s.kernel, *s.problem.model, {0.2, -0.1}, o);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->exit.left);
  ASSERT_EQ(r->samples.size(), 16u);  // 15 decisions and the end
  EXPECT_EQ(r->steps, 15 * 4);
  for (size_t k = 0; k + 1 < r->samples.size(); ++k) {
    const RolloutSample &a = r->samples[k], &b = r->samples[k + 1];
    ASSERT_EQ(a.wind.size(), 1u);
    EXPECT_EQ(a.wind[0], 0.5);
    const double acc = a.command[0] + a.wind[0], dt = b.time - a.time;
    EXPECT_NEAR(dt, 0.2, 1e-12);
    // RK4 integrates a constant acceleration exactly.
    EXPECT_NEAR(b.state[0], a.state[0] + a.state[1] * dt + acc * dt * dt / 2, 1e-12);
    EXPECT_NEAR(b.state[1], a.state[1] + acc * dt, 1e-12);
    EXPECT_NEAR(a.value, s.kernel.Value(a.state), 1e-12);
  }
  EXPECT_DOUBLE_EQ(r->final_time, 3.0);
  EXPECT_EQ(r->final_state, r->samples.back().state);
}

TEST(RolloutTest, LeavesThroughTheFaceTheAdversaryDrivesTo) {
  const Solved& s = Upwind();
  // Stopping distance 0.9 + 0.81 / (2 * 0.5) > 1: no control keeps it.
  RolloutOptions o;
  o.horizon = 5;
  o.tau = 0.1;
  absl::StatusOr<Rollout> r = Fly(s.kernel, *s.problem.model, {0.9, 0.9}, o);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->exit.left);
  EXPECT_EQ(r->exit.axis, 0);
  EXPECT_TRUE(r->exit.upper);
  EXPECT_EQ(ExitFaceName(s.kernel, r->exit), "x upper");
  // Braking at best at 1 - 0.5: x = 0.9 + 0.9 t - t^2 / 4 reaches 1 at t = 0.1175 s.
  EXPECT_GT(r->exit.time, 0.11);
  EXPECT_LT(r->exit.time, 0.2);
  EXPECT_DOUBLE_EQ(r->final_time, r->exit.time);
  EXPECT_NEAR(r->final_state[0], 1.0, 0.01 * 0.9 + 1e-3);
  EXPECT_GT(r->final_value, 0);
}

TEST(RolloutTest, RandomVerticesAreSeededAndSwitch) {
  const Solved& s = Upwind();
  RolloutOptions o;
  o.horizon = 20;
  o.tau = 0.2;
  o.wind = {WindKind::kRandomVertices, 0, 1.0, 7};
  auto fly = [&](uint64_t seed) {
    RolloutOptions p = o;
    p.wind.seed = seed;
    absl::StatusOr<Rollout> r = Fly(s.kernel, *s.problem.model, {0.0, 0.0}, p);
    EXPECT_TRUE(r.ok()) << r.status();
    return *r;
  };
  const Rollout a = fly(7), b = fly(7), c = fly(8);
  EXPECT_EQ(a.final_state, b.final_state);
  EXPECT_NE(a.final_state, c.final_state);
  int switches = 0, up = 0;
  for (size_t k = 1; k < a.samples.size(); ++k) {
    switches += a.samples[k].wind != a.samples[k - 1].wind;
    up += a.samples[k].wind[0] > 0;
  }
  // 20 s of Exp(1 s) holds: about 10 switches seen by the decisions (half draw the same).
  EXPECT_GT(switches, 2);
  EXPECT_GT(up, 10);
  EXPECT_LT(up, 90);
}

TEST(RolloutTest, NoWindIsTheCentreOfTheRange) {
  const Solved& s = Upwind();
  RolloutOptions o;
  o.horizon = 1;
  o.wind.kind = WindKind::kNone;
  absl::StatusOr<Rollout> r = Fly(s.kernel, *s.problem.model, {0.0, 0.0}, o);
  ASSERT_TRUE(r.ok()) << r.status();
  for (const RolloutSample& x : r->samples) EXPECT_EQ(x.wind, std::vector<double>{0.0});
}

TEST(RolloutTest, BadInputNamesItsField) {
  const Solved& s = Upwind();
  const Dynamics& m = *s.problem.model;
  RolloutOptions o;
  auto error = [&](const RolloutOptions& p, std::vector<double> x) {
    absl::StatusOr<Rollout> r = Fly(s.kernel, m, x, p);
    EXPECT_FALSE(r.ok());
    return std::string(r.status().message());
  };
  EXPECT_NE(error(o, {0.0}).find("start"), std::string::npos);
  EXPECT_NE(error(o, {1.5, 0.0}).find("outside the box"), std::string::npos);
  EXPECT_NE(error(o, {NAN, 0.0}).find("start[0]"), std::string::npos);
  RolloutOptions p = o;
  p.horizon = -1;
  EXPECT_NE(error(p, {0, 0}).find("horizon_s"), std::string::npos);
  p = o;
  p.tau = 0;
  EXPECT_NE(error(p, {0, 0}).find("tau_s"), std::string::npos);
  p = o;
  p.wind = {WindKind::kHeldVertex, 2};
  EXPECT_NE(error(p, {0, 0}).find("wind.vertex"), std::string::npos);
  p = o;
  p.horizon = 1000;
  p.max_steps = 10000;
  absl::StatusOr<Rollout> big = Fly(s.kernel, m, {0, 0}, p);
  EXPECT_EQ(big.status().code(), absl::StatusCode::kResourceExhausted);
  p = o;
  p.cancelled = [] { return true; };
  EXPECT_EQ(Fly(s.kernel, m, {0, 0}, p).status().code(), absl::StatusCode::kCancelled);
  EXPECT_TRUE(ParseWindKind("random").ok());
  EXPECT_FALSE(ParseWindKind("gusty").ok());
}

// D6: from every viable node of INNER's kernel, u* held for delta under any wind lands in a
// viable cell: checked by integrating the model, not by the strategy's own arithmetic, from the
// node and from the corners of its cell.
TEST(CertifiedStrategyTest, EveryReachedCellIsViable) {
  const Solved& s = Inner();
  const Kernel& k = s.kernel;
  ASSERT_EQ(k.stats.soundness, Soundness::kInner);
  ASSERT_GT(k.stats.kernel_nodes, 100);
  absl::StatusOr<std::shared_ptr<const CertifiedStrategy>> strategy =
      CertifiedStrategy::Of(k, *s.problem.model);
  ASSERT_TRUE(strategy.ok()) << strategy.status();
  const double delta = (*strategy)->delta();
  EXPECT_EQ(delta, k.stats.delta_min);
  // The second query comes from the kernel's cache.
  EXPECT_EQ(CertifiedStrategy::Of(k, *s.problem.model)->get(), strategy->get());
  std::vector<double> x(2), y(2), f(2);
  int64_t checked = 0;
  for (int64_t node = 0; node < k.grid.size(); ++node) {
    if (k.values[node] > 0) continue;
    k.grid.Coordinates(node, absl::MakeSpan(x));
    const CertifiedStrategy::Choice c = (*strategy)->At(*s.problem.model, k.values, x);
    ASSERT_EQ(c.flat, node);
    EXPECT_LE(c.choice.reached, k.values[node]) << "node " << node;
    for (double dx : {-0.5, 0.0, 0.5}) {
      for (double dy : {-0.5, 0.0, 0.5}) {
        for (double v : {-0.5, 0.5, 0.0}) {
          // The state after delta from a point of the node's cell (exact: constant u + v).
          const double x0 = x[0] + dx * k.grid.spacing(0), y0 = x[1] + dy * k.grid.spacing(1);
          const double acc = c.u[0] + v;
          y[0] = x0 + y0 * delta + acc * delta * delta / 2;
          y[1] = y0 + acc * delta;
          ASSERT_LE(std::abs(y[0]), 1.0);
          ASSERT_LE(std::abs(y[1]), 1.0);
          int idx[2];
          for (int i = 0; i < 2; ++i) {
            idx[i] = static_cast<int>(std::lround((y[i] + 1) / k.grid.spacing(i)));
          }
          EXPECT_LE(k.values[k.grid.Flatten(idx)], 0.0f)
              << "node " << node << " lands at (" << y[0] << ", " << y[1] << ")";
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(CertifiedStrategyTest, ServedAsAFeedbackRuleAndFlownWithoutALeak) {
  const Solved& s = Inner();
  FeedbackPolicy p;
  p.rule = FeedbackRule::kCertified;
  absl::StatusOr<FeedbackPolicy> back = FeedbackPolicyFromProto(FeedbackPolicyToProto(p));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->rule, FeedbackRule::kCertified);
  EXPECT_EQ(FeedbackRuleName(p.rule), "certified");
  FeedbackPolicy bad = p;
  bad.lookahead = 1;
  absl::Status v = ValidateFeedbackPolicy(bad, *s.problem.model);
  EXPECT_NE(v.message().find("policy.lookahead_s"), std::string::npos) << v;
  // Not on a kernel that is not INNER's.
  const Solved& up = Upwind();
  absl::StatusOr<FeedbackResult> refused =
      ComputeFeedback(up.kernel, *up.problem.model, {0.0, 0.0}, 0.1, nullptr, nullptr, &p);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  // From viable nodes, against the adversary and random winds, 10 s: none leaves.
  RolloutOptions o;
  o.horizon = 10;
  o.policy = p;
  o.record = false;
  std::vector<double> x(2);
  int flown = 0;
  for (int64_t node = 0; node < s.kernel.grid.size(); node += 37) {
    if (s.kernel.values[node] > 0) continue;
    s.kernel.grid.Coordinates(node, absl::MakeSpan(x));
    for (WindKind w : {WindKind::kAdversary, WindKind::kRandomVertices}) {
      o.wind = {w, 0, 1.0, static_cast<uint64_t>(node)};
      absl::StatusOr<Rollout> r = Fly(s.kernel, *s.problem.model, x, o);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_EQ(r->tau, s.kernel.stats.delta_min);
      EXPECT_FALSE(r->exit.left) << "node " << node << " left at " << r->exit.time;
      int idx[2];
      for (int i = 0; i < 2; ++i) {
        idx[i] = static_cast<int>(std::lround((r->final_state[i] + 1) / s.kernel.grid.spacing(i)));
      }
      EXPECT_LE(s.kernel.values[s.kernel.grid.Flatten(idx)], 0.0f) << "node " << node;
      ++flown;
    }
  }
  EXPECT_GT(flown, 50);
}

TEST(VerifyTest, ClopperPearsonUpperBound) {
  // k = 0: 1 - 0.05^(1/n) (the rule of three, 3/n, for large n).
  EXPECT_NEAR(ClopperPearsonUpper(0, 2000), 1 - std::pow(0.05, 1.0 / 2000), 1e-9);
  EXPECT_NEAR(ClopperPearsonUpper(0, 10), 0.25887, 1e-5);
  // k = 1, n = 10: the p with (1-p)^10 + 10 p (1-p)^9 = 0.05.
  const double p = ClopperPearsonUpper(1, 10);
  EXPECT_NEAR(std::pow(1 - p, 10) + 10 * p * std::pow(1 - p, 9), 0.05, 1e-9);
  EXPECT_EQ(ClopperPearsonUpper(10, 10), 1.0);
}

// The instrument on INNER's kernel: no leak under the certified strategy, the figures stored in
// and read back from the file.
TEST(VerifyTest, InnerKernelCertifiedStrategyDoesNotLeakAndTheFileKeepsTheFigures) {
  const Solved& s = Inner();
  VerifyOptions o;
  o.samples = 60;
  o.horizon = 10;
  o.seed = 3;
  absl::StatusOr<Verification> v = VerifyKernel(s.kernel, *s.problem.model, o);
  ASSERT_TRUE(v.ok()) << v.status();
  EXPECT_EQ(v->tau, s.kernel.stats.delta_max);
  ASSERT_EQ(v->cases.size(), 8u);  // {plain, certified} x {adversary, random, vertex 0, 1}
  int64_t certified = 0, driven = 0;
  for (const VerifyCase& c : v->cases) {
    EXPECT_EQ(c.viable_starts, 60);
    EXPECT_EQ(c.nonviable_starts, 60);
    if (c.policy == "certified") {
      EXPECT_EQ(c.leaks, 0) << c.wind;
      EXPECT_NEAR(c.leak_upper95, ClopperPearsonUpper(0, 60), 1e-12);
      ++certified;
    }
    if (c.policy == "plain" && c.wind == "adversary") driven = c.driven_out;
  }
  EXPECT_EQ(certified, 4);
  // The exact kernel holds 83 % of the box, INNER's 39 %: part of the complement is viable.
  EXPECT_GT(driven, 5);
  EXPECT_LT(driven, 60);

  Kernel k = s.kernel;
  k.stats.verification = *v;
  k.stats.verification.leaks.push_back({1, {0.5, -0.25}, 3.5, "x upper"});
  const std::string path = ::testing::TempDir() + "/verified.h5";
  ASSERT_TRUE(WriteKernel(k, path).ok());
  absl::StatusOr<Kernel> back = ReadKernel(path);
  ASSERT_TRUE(back.ok()) << back.status();
  const Verification& r = back->stats.verification;
  ASSERT_TRUE(r.present);
  EXPECT_EQ(r.samples, 60);
  EXPECT_EQ(r.seed, 3u);
  EXPECT_EQ(r.note, v->note);
  ASSERT_EQ(r.cases.size(), v->cases.size());
  for (size_t i = 0; i < r.cases.size(); ++i) {
    EXPECT_EQ(r.cases[i].policy, v->cases[i].policy);
    EXPECT_EQ(r.cases[i].wind, v->cases[i].wind);
    EXPECT_EQ(r.cases[i].leaks, v->cases[i].leaks);
    EXPECT_EQ(r.cases[i].driven_out, v->cases[i].driven_out);
    EXPECT_EQ(r.cases[i].leak_upper95, v->cases[i].leak_upper95);
  }
  ASSERT_EQ(r.leaks.size(), 1u);
  EXPECT_EQ(r.leaks[0].face, "x upper");
  EXPECT_EQ(r.leaks[0].start, (std::vector<double>{0.5, -0.25}));
  EXPECT_EQ(r.leaks[0].verify_case, 1);
  // A kernel never verified reads back without figures.
  ASSERT_TRUE(WriteKernel(s.kernel, path).ok());
  EXPECT_FALSE(ReadKernel(path)->stats.verification.present);
}

// A cancel (a viabd job cancelled while it verifies) ends the run with CANCELLED, from any
// thread, within a few decisions; the spec's verify section maps onto the options.
TEST(VerifyTest, ACancelEndsTheRunAndTheSpecSectionMapsOntoTheOptions) {
  const Solved& s = Inner();
  VerifyOptions o;
  o.samples = 200;
  o.horizon = 100;
  std::atomic<int> polls{0};
  o.cancelled = [&polls] { return ++polls > 50; };
  absl::StatusOr<Verification> v = VerifyKernel(s.kernel, *s.problem.model, o);
  EXPECT_EQ(v.status().code(), absl::StatusCode::kCancelled) << v.status();
  EXPECT_LT(polls.load(), 2000);  // not every flight flown to its end

  Problem p = s.problem;
  EXPECT_FALSE(SpecVerifyOptions(p).has_value());
  p.spec.mutable_verify()->set_samples(7);
  p.settings.threads = 1;
  std::optional<VerifyOptions> given = SpecVerifyOptions(p);
  ASSERT_TRUE(given.has_value());
  EXPECT_EQ(given->samples, 7);
  EXPECT_EQ(given->horizon, 100);  // 0: the default
  EXPECT_EQ(given->seed, 1u);
  EXPECT_EQ(given->threads, 1);
  p.spec.mutable_verify()->set_horizon_s(5);
  p.spec.mutable_verify()->set_seed(9);
  EXPECT_EQ(SpecVerifyOptions(p)->horizon, 5);
  EXPECT_EQ(SpecVerifyOptions(p)->seed, 9u);
}

}  // namespace
}  // namespace viab
