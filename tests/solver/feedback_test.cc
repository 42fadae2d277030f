// The feedback policies (solver/feedback.h) on the double integrator's kernel, against an
// independent account of each rule written from the header's description.
#include "solver/feedback.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "gtest/gtest.h"
#include "solver/solver.h"
#include "tests/solver/test_specs.h"

namespace viab {
namespace {

using testing::DoubleIntegratorJson;
using testing::MustBuild;

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Fixture {
  Problem problem;
  Kernel kernel;
};
const Fixture& DoubleIntegrator() {
  static const Fixture* f = [] {
    auto* out = new Fixture{MustBuild(DoubleIntegratorJson(61)), {}};
    absl::StatusOr<Kernel> k = Solve(out->problem);
    EXPECT_TRUE(k.ok()) << k.status();
    out->kernel = *std::move(k);
    return out;
  }();
  return *f;
}

// Worst V along, and V at the end of, `steps` Euler steps of tau with u and v held.
struct Rollout {
  double along = -kInf, end = 0;
};
Rollout RollOut(const Fixture& f, std::vector<double> x, double u, double v, double tau,
                int steps) {
  Rollout r;
  std::vector<double> dx(2);
  for (int k = 0; k < steps; ++k) {
    f.problem.model->Evaluate(x, std::vector<double>{u}, std::vector<double>{v},
                              absl::MakeSpan(dx));
    for (int i = 0; i < 2; ++i) x[i] += tau * dx[i];
    r.end = f.kernel.Value(x);
    r.along = std::max(r.along, r.end);
  }
  return r;
}

// The look-ahead rule written out exhaustively (no early stops), as the header describes it.
// `rank_vs` (default: vs) are the disturbances the look-ahead ranks under.
double ExhaustiveLookahead(const Fixture& f, const std::vector<double>& x, double tau,
                           const std::vector<double>& us, const std::vector<double>& vs,
                           const FeedbackPolicy& p, std::vector<double> rank_vs = {}) {
  if (rank_vs.empty()) rank_vs = vs;
  const int steps = static_cast<int>(std::lround(p.lookahead / tau));
  std::vector<double> minmax(us.size(), -kInf);
  for (size_t a = 0; a < us.size(); ++a) {
    for (double v : vs) minmax[a] = std::max(minmax[a], RollOut(f, x, us[a], v, tau, 1).along);
  }
  const double best = *std::min_element(minmax.begin(), minmax.end());
  std::vector<Rollout> worst(us.size());
  double best_along = kInf;
  for (size_t a = 0; a < us.size(); ++a) {
    if (minmax[a] > best + p.screen_tolerance) continue;
    worst[a].end = -kInf;
    for (double v : rank_vs) {
      const Rollout r = RollOut(f, x, us[a], v, tau, steps);
      worst[a].along = std::max(worst[a].along, r.along);
      worst[a].end = std::max(worst[a].end, r.end);
    }
    worst[a].end = std::max(worst[a].end, 0.0);  // beyond the kernel only
    best_along = std::min(best_along, worst[a].along);
  }
  double best_end = kInf;
  for (size_t a = 0; a < us.size(); ++a) {
    if (minmax[a] > best + p.screen_tolerance) continue;
    if (worst[a].along <= best_along + p.tie_tolerance) best_end = std::min(best_end, worst[a].end);
  }
  for (size_t a = 0; a < us.size(); ++a) {
    if (minmax[a] > best + p.screen_tolerance) continue;
    if (worst[a].along <= best_along + p.tie_tolerance &&
        worst[a].end <= best_end + p.tie_tolerance) {
      return us[a];
    }
  }
  return NAN;
}

FeedbackPolicy Lookahead(double seconds) {
  FeedbackPolicy p;
  p.rule = FeedbackRule::kLookahead;
  p.lookahead = seconds;
  p.screen_tolerance = 0.05;
  p.tie_tolerance = 0.003;
  return p;
}

// The tests' candidate sets: five controls over the double integrator's [-1, 1] against the
// given disturbance values.
struct Candidates {
  std::vector<double> us, vs;
  CandidateSet controls, disturbances;
};
Candidates FiveControlsAgainst(const std::vector<double>& vs) {
  const std::vector<double> us = {-1.0, -0.5, 0.0, 0.5, 1.0};
  return {us, vs, CandidateSet({us}), CandidateSet({vs})};
}

// Double-integrator states drawn uniformly from [-bound, bound]^2, reproducible by seed.
class RandomStates {
 public:
  RandomStates(unsigned seed, double bound) : rng_(seed), d_(-bound, bound) {}
  std::vector<double> Next() {
    const double x = d_(rng_);
    return {x, d_(rng_)};
  }
  double Scalar() { return d_(rng_); }

 private:
  std::mt19937 rng_;
  std::uniform_real_distribution<double> d_;
};

// The branch and bound (most promising first, each look-ahead stopped once it cannot win) picks
// what the exhaustive rule picks, at 300 states on and off the kernel.
TEST(FeedbackPolicyTest, LookaheadEqualsTheExhaustiveRule) {
  const Fixture& f = DoubleIntegrator();
  const Candidates game = FiveControlsAgainst({-0.5, 0.0, 0.5});
  RandomStates states(3, 1.1);
  int differs_from_plain = 0;
  for (double seconds : {0.25, 0.5}) {
    const FeedbackPolicy p = Lookahead(seconds);
    for (int i = 0; i < 150; ++i) {
      const std::vector<double> x = states.Next();
      absl::StatusOr<FeedbackResult> r = ComputeFeedback(f.kernel, *f.problem.model, x, 0.05,
                                                         &game.controls, &game.disturbances, &p);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_EQ(r->u[0], ExhaustiveLookahead(f, x, 0.05, game.us, game.vs, p))
          << x[0] << " " << x[1];
      absl::StatusOr<FeedbackResult> plain =
          ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances);
      ASSERT_TRUE(plain.ok());
      differs_from_plain += plain->u[0] != r->u[0];
      EXPECT_GE(r->tied_controls, 1);
    }
  }
  // The rule is not the plain one in disguise.
  EXPECT_GT(differs_from_plain, 0);
}

// Plain eq. (12)/(13) and the certified rule read the table by branch and bound: the same
// command, disturbance, min-max, max-min and ties as the full table, at 400 states on and off
// the double integrator's kernel, with and without a screen tolerance and an extra
// disturbance (which joins the rows only).
TEST(FeedbackPolicyTest, BranchAndBoundIsTheFullTable) {
  const Fixture& f = DoubleIntegrator();
  const Candidates game = FiveControlsAgainst({-0.5, -0.2, 0.0, 0.3, 0.5});
  RandomStates states(5, 1.2);
  int cut_differs = 0;
  for (int variant = 0; variant < 4; ++variant) {
    FeedbackPolicy p;
    if (variant & 1) p.screen_tolerance = 0.01;
    if (variant & 2) p.extra_disturbance = {0.1};
    for (int i = 0; i < 100; ++i) {
      const std::vector<double> x = states.Next();
      absl::StatusOr<FeedbackResult> bound = ComputeFeedback(
          f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances, &p);
      absl::StatusOr<FeedbackResult> full =
          ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances,
                          &p, nullptr, FeedbackTable::kFullTable);
      ASSERT_TRUE(bound.ok() && full.ok()) << bound.status() << full.status();
      EXPECT_EQ(bound->u, full->u) << x[0] << " " << x[1];
      EXPECT_EQ(bound->v, full->v) << x[0] << " " << x[1];
      EXPECT_EQ(bound->minmax, full->minmax);
      EXPECT_EQ(bound->maxmin, full->maxmin);
      EXPECT_EQ(bound->tied_controls, full->tied_controls);
      cut_differs += full->u[0] != game.us[0] || full->v[0] != game.vs[0];
    }
  }
  // The first candidates do not win everywhere: the bound had something to cut.
  EXPECT_GT(cut_differs, 100);
}

// Ranked under the disturbance met now (lookahead_extra_only): the exhaustive rule with the
// extra disturbance as the look-ahead's only one, while the screen still takes every candidate
// and the extra one, and eq. (13) still answers one of the game's own disturbances.
TEST(FeedbackPolicyTest, LookaheadUnderTheDisturbanceMetNow) {
  const Fixture& f = DoubleIntegrator();
  const Candidates game = FiveControlsAgainst({-0.5, 0.0, 0.5});
  RandomStates states(7, 1.1);
  int differs_from_every_wind = 0;
  for (double met : {-0.4, 0.2}) {
    FeedbackPolicy p = Lookahead(0.5);
    p.extra_disturbance = {met};
    FeedbackPolicy every = p;
    p.lookahead_extra_only = true;
    for (int i = 0; i < 150; ++i) {
      const std::vector<double> x = states.Next();
      absl::StatusOr<FeedbackResult> r = ComputeFeedback(f.kernel, *f.problem.model, x, 0.05,
                                                         &game.controls, &game.disturbances, &p);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_EQ(r->u[0], ExhaustiveLookahead(f, x, 0.05, game.us, {-0.5, 0.0, 0.5, met}, p, {met}))
          << x[0] << " " << x[1];
      EXPECT_TRUE(r->v[0] == -0.5 || r->v[0] == 0.0 || r->v[0] == 0.5) << r->v[0];
      absl::StatusOr<FeedbackResult> e = ComputeFeedback(
          f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances, &every);
      ASSERT_TRUE(e.ok());
      EXPECT_EQ(e->u[0], ExhaustiveLookahead(f, x, 0.05, game.us, {-0.5, 0.0, 0.5, met}, every));
      differs_from_every_wind += e->u[0] != r->u[0];
    }
  }
  EXPECT_GT(differs_from_every_wind, 0);
}

// The double integrator with an energy, y^2 / 2 (its kinetic energy), for the last tie-break.
class WithEnergy : public Dynamics {
 public:
  explicit WithEnergy(const Dynamics& model) : model_(model) {}
  const std::vector<Variable>& states() const override { return model_.states(); }
  const std::vector<Variable>& controls() const override { return model_.controls(); }
  const std::vector<Variable>& disturbances() const override { return model_.disturbances(); }
  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    model_.Evaluate(x, u, v, dx);
  }
  bool has_energy() const override { return true; }
  double Energy(absl::Span<const double> x) const override { return 0.5 * x[1] * x[1]; }

 private:
  const Dynamics& model_;
};

// With everything else tied, least_energy_change takes the command whose look-ahead changes the
// energy least under the disturbance met now (the mean over the game's when none is given);
// without it, or for a model without an energy, the first candidate.
TEST(FeedbackPolicyTest, LeastEnergyChangeDecidesWhatTheLookaheadLeavesTied) {
  const Fixture& f = DoubleIntegrator();
  const WithEnergy model(*f.problem.model);
  const Candidates game = FiveControlsAgainst({-0.5, 0.5});
  FeedbackPolicy p = Lookahead(0.5);
  p.screen_tolerance = p.tie_tolerance = 10;  // everything tied
  p.least_energy_change = true;
  // |y^2/2 at the end - y^2/2 now| after 10 Euler steps of 0.05 s under a held u + v.
  auto change = [&](const std::vector<double>& x, double u, double v) {
    std::vector<double> y = x, dx(2);
    for (int k = 0; k < 10; ++k) {
      model.Evaluate(y, std::vector<double>{u}, std::vector<double>{v}, absl::MakeSpan(dx));
      for (int i = 0; i < 2; ++i) y[i] += 0.05 * dx[i];
    }
    return 0.5 * y[1] * y[1];
  };
  RandomStates states(11, 0.8);
  int not_first = 0;
  for (int i = 0; i < 60; ++i) {
    const std::vector<double> x = states.Next();
    const double met = states.Scalar() * 0.5;
    for (bool with_estimate : {false, true}) {
      p.extra_disturbance = with_estimate ? std::vector<double>{met} : std::vector<double>{};
      double best = kInf, expected = NAN;
      for (double u : game.us) {
        const double e0 = 0.5 * x[1] * x[1];
        const double c = with_estimate
                             ? std::abs(change(x, u, met) - e0)
                             : std::abs(0.5 * (change(x, u, -0.5) + change(x, u, 0.5)) - e0);
        if (c < best) best = c, expected = u;
      }
      absl::StatusOr<FeedbackResult> r =
          ComputeFeedback(f.kernel, model, x, 0.05, &game.controls, &game.disturbances, &p);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_EQ(r->u[0], expected) << x[0] << " " << x[1] << " " << with_estimate;
      not_first += expected != game.us[0];
      FeedbackPolicy off = p;
      off.least_energy_change = false;
      r = ComputeFeedback(f.kernel, model, x, 0.05, &game.controls, &game.disturbances, &off);
      ASSERT_TRUE(r.ok());
      EXPECT_EQ(r->u[0], game.us[0]);
      r = ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances,
                          &p);
      ASSERT_TRUE(r.ok());
      EXPECT_EQ(r->u[0], game.us[0]);  // no energy: the first
    }
  }
  EXPECT_GT(not_first, 0);
}

// kLookahead with a nominal: what the look-ahead leaves tied goes to the candidate nearest it
// (a mission autopilot's command), where without one the first candidate wins; what the
// look-ahead ranks apart, the nominal does not change.
TEST(FeedbackPolicyTest, LookaheadTiesGoToTheNearestNominal) {
  const Fixture& f = DoubleIntegrator();
  const Candidates game = FiveControlsAgainst({-0.5, 0.5});
  FeedbackPolicy p = Lookahead(0.5);
  p.screen_tolerance = p.tie_tolerance = 10;  // everything tied
  const std::vector<double> x = {0.1, -0.2};
  for (const auto& [nominal, expected] :
       {std::pair{0.4, 0.5}, {-0.9, -1.0}, {0.1, 0.0}, {3.0, 1.0}}) {
    p.nominal = {nominal};
    absl::StatusOr<FeedbackResult> r = ComputeFeedback(f.kernel, *f.problem.model, x, 0.05,
                                                       &game.controls, &game.disturbances, &p);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_EQ(r->u[0], expected) << nominal;
    EXPECT_FALSE(r->overriding);
  }
  p.nominal.clear();
  absl::StatusOr<FeedbackResult> first =
      ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances, &p);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(first->u[0], game.us[0]);
  // With the usual tolerances the nominal only chooses among what the look-ahead ranks equal:
  // never a command whose look-ahead is worse than the best by more than tie_tolerance.
  FeedbackPolicy usual = Lookahead(0.5);
  RandomStates states(5, 0.9);
  int moved = 0;
  for (int i = 0; i < 100; ++i) {
    const std::vector<double> s = states.Next();
    usual.nominal.clear();
    absl::StatusOr<FeedbackResult> ranked = ComputeFeedback(
        f.kernel, *f.problem.model, s, 0.05, &game.controls, &game.disturbances, &usual);
    ASSERT_TRUE(ranked.ok());
    for (double nominal : game.us) {
      usual.nominal = {nominal};
      absl::StatusOr<FeedbackResult> r = ComputeFeedback(
          f.kernel, *f.problem.model, s, 0.05, &game.controls, &game.disturbances, &usual);
      ASSERT_TRUE(r.ok()) << r.status();
      EXPECT_LE(r->lookahead_max, ranked->lookahead_max + usual.tie_tolerance) << nominal;
      moved += r->u != ranked->u;
    }
  }
  EXPECT_GT(moved, 0);  // and it does choose
}

// The filter flies the nominal while its look-ahead stays below -margin, hands back only below
// -release (the hysteresis the caller passes in), and when it overrides, chooses among equally
// ranked commands the one nearest the nominal.
TEST(FeedbackPolicyTest, SafetyFilterHysteresisAndLeastIntervention) {
  const Fixture& f = DoubleIntegrator();
  const CandidateSet controls({{-1.0, 0.0, 1.0}});
  const std::vector<double> x = {0.2, 0.1};
  FeedbackPolicy p = Lookahead(0.5);
  p.rule = FeedbackRule::kSafetyFilter;
  p.nominal = {0.3};
  double worst = -kInf;  // the nominal's own look-ahead
  for (double v : {-0.5, 0.5}) worst = std::max(worst, RollOut(f, x, 0.3, v, 0.05, 10).along);
  ASSERT_LT(worst, 0.0);
  p.filter_margin = -worst - 0.01;   // flies while not overriding
  p.filter_release = -worst + 0.01;  // but does not hand back while overriding
  absl::StatusOr<FeedbackResult> r =
      ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, &controls, nullptr, &p);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->overriding);
  EXPECT_EQ(r->u, p.nominal);
  EXPECT_NEAR(r->lookahead_max, worst, 1e-12);
  p.overriding = true;
  r = ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, &controls, nullptr, &p);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->overriding);
  EXPECT_NE(r->u, p.nominal);

  // Forced to override with every command tied: the nearest to the nominal.
  p.filter_margin = p.filter_release = 10;
  p.tie_tolerance = 10;
  p.screen_tolerance = 10;
  for (const auto& [nominal, expected] : {std::pair{0.3, 0.0}, {0.8, 1.0}, {-0.7, -1.0}}) {
    p.nominal = {nominal};
    r = ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, &controls, nullptr, &p);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->overriding);
    EXPECT_EQ(r->u[0], expected) << nominal;
  }
  // A nominal beyond the candidates' range is clamped into it (margin 0: it flies while its
  // look-ahead stays inside the kernel; a negative margin is refused, issue 26).
  p.filter_margin = p.filter_release = 0;
  p.overriding = false;
  p.nominal = {7.0};
  const std::vector<double> low = {-0.4, -0.3};  // where full thrust up stays inside
  r = ComputeFeedback(f.kernel, *f.problem.model, low, 0.05, &controls, nullptr, &p);
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->overriding) << r->lookahead_max;
  EXPECT_EQ(r->u[0], 1.0);
  p.filter_margin = -0.01;
  EXPECT_EQ(ComputeFeedback(f.kernel, *f.problem.model, low, 0.05, &controls, nullptr, &p)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
}

// An extra disturbance joins eq. (12)'s candidates only: the attained min-max can only rise,
// and eq. (13)'s answer stays one of the game's own disturbances.
TEST(FeedbackPolicyTest, ExtraDisturbanceJoinsEquationTwelveOnly) {
  const Fixture& f = DoubleIntegrator();
  RandomStates states(5, 1.0);
  FeedbackPolicy with;
  with.extra_disturbance = {2.0};  // four times the game's bound
  for (int i = 0; i < 50; ++i) {
    const std::vector<double> x = states.Next();
    absl::StatusOr<FeedbackResult> a = ComputeFeedback(f.kernel, *f.problem.model, x, 0.05);
    absl::StatusOr<FeedbackResult> b =
        ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, nullptr, nullptr, &with);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_GE(b->minmax, a->minmax - 1e-12);
    EXPECT_EQ(std::abs(b->v[0]), 0.5);
    EXPECT_EQ(b->maxmin, a->maxmin);
  }
}

TEST(FeedbackPolicyTest, BadPoliciesAreRefusedByName) {
  const Fixture& f = DoubleIntegrator();
  const std::vector<double> x = {0.0, 0.0};
  struct Case {
    FeedbackPolicy policy;
    const char* field;
  };
  std::vector<Case> cases;
  cases.push_back({Lookahead(0.0), "policy.lookahead"});
  cases.push_back({Lookahead(NAN), "policy.lookahead"});
  FeedbackPolicy screen = Lookahead(0.5);
  screen.screen_tolerance = -1;
  cases.push_back({screen, "policy.screen_tolerance"});
  FeedbackPolicy tie = Lookahead(0.5);
  tie.tie_tolerance = INFINITY;
  cases.push_back({tie, "policy.tie_tolerance"});
  FeedbackPolicy filter = Lookahead(0.5);
  filter.rule = FeedbackRule::kSafetyFilter;
  cases.push_back({filter, "policy.nominal"});  // none given
  filter.nominal = {NAN};
  cases.push_back({filter, "policy.nominal[0]"});
  filter.nominal = {0.0};
  filter.filter_margin = 0.5;
  filter.filter_release = 0.1;
  cases.push_back({filter, "policy.filter_margin/filter_release"});
  FeedbackPolicy plain;
  plain.nominal = {0.0};
  cases.push_back({plain, "policy.nominal"});  // only the look-ahead rules take one
  FeedbackPolicy two_tie_breaks = Lookahead(0.5);
  two_tie_breaks.nominal = {0.0};
  two_tie_breaks.least_energy_change = true;
  cases.push_back({two_tie_breaks, "policy.least_energy_change"});
  FeedbackPolicy lookahead_nominal = Lookahead(0.5);
  lookahead_nominal.nominal = {0.0, 1.0};
  cases.push_back({lookahead_nominal, "policy.nominal"});  // one value per control
  FeedbackPolicy extra;
  extra.extra_disturbance = {0.1, 0.2};
  cases.push_back({extra, "policy.extra_disturbance"});
  for (const Case& c : cases) {
    absl::StatusOr<FeedbackResult> r =
        ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, nullptr, nullptr, &c.policy);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << c.field;
    EXPECT_NE(r.status().message().find(c.field), std::string::npos) << r.status();
  }
}

TEST(FeedbackPolicyTest, ProtoRoundTripAndRuleNames) {
  FeedbackPolicy p = Lookahead(1.5);
  p.rule = FeedbackRule::kSafetyFilter;
  p.nominal = {0.25};
  p.filter_margin = 0.01;
  p.filter_release = 0.02;
  p.overriding = true;
  p.extra_disturbance = {0.1};
  p.least_energy_change = true;
  p.lookahead_extra_only = true;
  absl::StatusOr<FeedbackPolicy> back = FeedbackPolicyFromProto(FeedbackPolicyToProto(p));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->rule, p.rule);
  EXPECT_EQ(back->lookahead, p.lookahead);
  EXPECT_EQ(back->screen_tolerance, p.screen_tolerance);
  EXPECT_EQ(back->tie_tolerance, p.tie_tolerance);
  EXPECT_EQ(back->nominal, p.nominal);
  EXPECT_EQ(back->filter_margin, p.filter_margin);
  EXPECT_EQ(back->filter_release, p.filter_release);
  EXPECT_EQ(back->overriding, p.overriding);
  EXPECT_EQ(back->extra_disturbance, p.extra_disturbance);
  EXPECT_EQ(back->least_energy_change, p.least_energy_change);
  EXPECT_EQ(back->lookahead_extra_only, p.lookahead_extra_only);
  // Unset levels take the defaults; an unknown rule is refused.
  v1::FeedbackPolicy empty;
  absl::StatusOr<FeedbackPolicy> d = FeedbackPolicyFromProto(empty);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->rule, FeedbackRule::kPlain);
  EXPECT_EQ(d->filter_margin, FeedbackPolicy().filter_margin);
  empty.set_rule(static_cast<v1::FeedbackRule>(9));
  EXPECT_FALSE(FeedbackPolicyFromProto(empty).ok());
  for (FeedbackRule rule :
       {FeedbackRule::kPlain, FeedbackRule::kLookahead, FeedbackRule::kSafetyFilter}) {
    absl::StatusOr<FeedbackRule> parsed = ParseFeedbackRule(FeedbackRuleName(rule));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, rule);
  }
  EXPECT_FALSE(ParseFeedbackRule("greedy").ok());
}

}  // namespace
}  // namespace viab

namespace viab {
namespace {

// Issue 26, defect 1: the stop hook ends a decision midway (CANCELLED), the limits refuse a
// look-ahead over kMaxLookaheadSteps before any work, and a hook that never fires changes
// nothing.
TEST(FeedbackPolicyTest, TheStopHookEndsADecisionAndTheStepsAreBounded) {
  const Fixture& f = DoubleIntegrator();
  const Candidates game = FiveControlsAgainst({-0.5, 0.0, 0.5});
  const std::vector<double> x = {0.2, -0.1};
  const FeedbackPolicy p = Lookahead(400.0);  // 8000 steps of 0.05 s: within the limit
  int polls = 0;
  const FeedbackStop after_three = [&polls] { return ++polls > 3; };
  absl::StatusOr<FeedbackResult> stopped = ComputeFeedback(
      f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances, &p, after_three);
  EXPECT_EQ(stopped.status().code(), absl::StatusCode::kCancelled) << stopped.status();
  EXPECT_EQ(polls, 4);  // it stopped at the first poll that said so
  const FeedbackStop never = [] { return false; };
  absl::StatusOr<FeedbackResult> with = ComputeFeedback(
      f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances, &p, never);
  absl::StatusOr<FeedbackResult> without =
      ComputeFeedback(f.kernel, *f.problem.model, x, 0.05, &game.controls, &game.disturbances, &p);
  ASSERT_TRUE(with.ok() && without.ok()) << with.status() << without.status();
  EXPECT_EQ(with->u, without->u);
  EXPECT_EQ(with->lookahead_max, without->lookahead_max);
  const FeedbackPolicy too_long = Lookahead(1e6);
  absl::StatusOr<FeedbackResult> refused = ComputeFeedback(
      f.kernel, *f.problem.model, x, 0.001, &game.controls, &game.disturbances, &too_long);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string message(refused.status().message());
  EXPECT_NE(message.find("policy.lookahead_s"), std::string::npos) << message;
  EXPECT_NE(message.find("10000 steps"), std::string::npos) << message;
}

}  // namespace
}  // namespace viab
