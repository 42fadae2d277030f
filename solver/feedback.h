// The feedback of eqs. (12)/(13) at one state, and the rules that decide what the literal
// min-max leaves open. One implementation for every caller: the simulator's in-process
// kernel, the kernel service's Feedback call and the benches.
//
// Rules (FeedbackRule):
//  - kPlain: eq. (12) min_u max_v V(x + tau f(x, u, v)) and eq. (13) max_v min_u of the same
//    table, the first of equals winning both.
//  - kLookahead: eq. (12) with its ties decided by a look-ahead. A value built from the worst
//    normalised box distance is flat along every axis that does not bind, and one step of tau
//    cannot see the states a command moves only through others (the aircraft's h through
//    gamma_K), so the literal min-max is often attained many times or ranked by interpolation
//    noise. The candidates within screen_tolerance of eq. (12)'s min-max are ranked by the worst
//    V along their look-ahead: the command and each disturbance candidate held for `lookahead`
//    seconds, the model integrated in Euler steps of tau (its first step is eq. 12's own
//    point), V read at every step. Within tie_tolerance of the best of those, the lowest worst V
//    at the look-ahead's end beyond the kernel (outside the kernel V is worst at every
//    look-ahead's start, and only where a command leads tells them apart; V is clamped at 0
//    there: inside the kernel one end is as good as another, and ranking the ends by a
//    box-distance V would steer every axis towards the box's centre); then the command nearest
//    a given nominal (a mission autopilot's: what the kernel leaves open goes to the mission),
//    or the least energy change (least_energy_change below), or the first. Eq. (13) breaks its ties
//    adversarially: the tied disturbance that raises V most along the chosen command's
//    look-ahead, then at its end, then the first.
//  - kSafetyFilter: the least-restrictive filter around a nominal command (an autopilot's).
//    The nominal is used while the worst V along its own look-ahead stays below -filter_margin;
//    otherwise kLookahead's command overrides it until the nominal's look-ahead is back below
//    -filter_release. The hysteresis needs the previous decision's `overriding`, which the
//    caller passes back in (the service is stateless between calls).
//  - kCertified: INNER's certified strategy (issue 25, D6; CertifiedStrategy in
//    solver/discriminating_scheme.h): the node whose cell holds x and that node's u* of
//    INNER's operator, to be held for the kernel's delta (a rollout does; CertifiedDelta).
//    minmax is the largest V over the cells u* reaches (<= 0: certified); eq. (13) as kPlain.
//    INNER kernels only, with their own candidates; no other field applies.
//
// extra_disturbance (optional, e.g. a wind estimate) joins eq. (12)'s disturbance candidates,
// so the command also guards against the disturbance met now; eq. (13) keeps the kernel's own
// candidates (an estimate is no move of the game's opponent).
#ifndef VIAB_SOLVER_FEEDBACK_H_
#define VIAB_SOLVER_FEEDBACK_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "solver/dynamics.h"
#include "solver/kernel.h"
#include "solver/sets.h"
#include "viab/v1/problem.pb.h"

namespace viab {

enum class FeedbackRule { kPlain, kLookahead, kSafetyFilter, kCertified };
absl::StatusOr<FeedbackRule> ParseFeedbackRule(
    absl::string_view text);  // plain|lookahead|safety-filter|certified
std::string FeedbackRuleName(FeedbackRule rule);

struct FeedbackPolicy {
  FeedbackRule rule = FeedbackRule::kPlain;
  double lookahead = 0;         // s; > 0 for kLookahead and kSafetyFilter
  double screen_tolerance = 0;  // V units: eq. (12)'s candidates this close to its min-max
  double tie_tolerance = 0;     // V units: look-ahead values this close count as equal
  // kSafetyFilter: the nominal command (one value per control, model units; clamped into the
  // candidates' range), the override and hand-back levels, and the previous decision's state.
  // kLookahead (optional): what the look-ahead leaves tied goes to the candidate nearest the
  // nominal (the sum of the components' distances over their ranges); not with
  // least_energy_change.
  std::vector<double> nominal;
  double filter_margin = 0.02;
  double filter_release = 0.04;
  bool overriding = false;
  std::vector<double> extra_disturbance;  // empty: none
  // kLookahead: what is still tied after the look-ahead goes to the command that changes the
  // model's energy (Dynamics::Energy) least by the look-ahead's end, under the disturbance
  // met now (extra_disturbance; without one, the mean over the game's candidates). A
  // box-distance V is flat along every axis that does not bind, and thrust moves the energy
  // too slowly for a short look-ahead's V to see: left to the candidates' order, the energy
  // wanders until some bound is too near to undo it. Ignored for models without an energy.
  bool least_energy_change = false;
  // kLookahead and the filter's override: the look-ahead that ranks the screened commands runs
  // under extra_disturbance alone (the wind met now) instead of under every candidate. Held
  // for the whole look-ahead, each of the game's disturbances makes the ranking an open-loop
  // min-max over seconds: a command is judged against the updraft and the downdraft at once,
  // as if it could not react to either, and the ranking prefers a command that fits neither
  // (with a held updraft the aircraft then climbs out). The game's worst case still screens
  // (eq. 12's own one-step min-max) and decides eq. (13). Without an extra disturbance: every
  // candidate.
  bool lookahead_extra_only = false;
};

// The work one decision may take, whoever asks (a network client must not be able to keep a
// core busy): a look-ahead takes at most kMaxLookaheadSteps Euler steps (lookahead_s / tau),
// and a decision at most kMaxFeedbackEvaluations model evaluations (candidate pairs times
// look-ahead steps; FeedbackWork). Above either, ComputeFeedback refuses the query
// (INVALID_ARGUMENT naming lookahead_s or the candidates) before any work.
constexpr int64_t kMaxLookaheadSteps = 10000;
constexpr int64_t kMaxFeedbackEvaluations = int64_t{1} << 24;

// Checks the policy against a model's control and disturbance counts; the error names the
// API's field at fault (policy.lookahead_s, ...).
absl::Status ValidateFeedbackPolicy(const FeedbackPolicy& policy, const Dynamics& model);

// The API's FeedbackPolicy (viab.v1) and back; unset filter levels take the defaults above.
// Values are checked by ValidateFeedbackPolicy, where the model is known.
absl::StatusOr<FeedbackPolicy> FeedbackPolicyFromProto(const v1::FeedbackPolicy& policy);
v1::FeedbackPolicy FeedbackPolicyToProto(const FeedbackPolicy& policy);

struct FeedbackResult {
  std::vector<double> u, v;  // the chosen command (eq. 12), the worst disturbance (eq. 13)
  double value = 0;          // L^h[V](x)
  double minmax = 0;         // max_v L^h[V](x + tau f(x, u, v)) at the chosen u (eq. 12's
                             // min-max for kPlain; the nominal's look-ahead worst if it flies)
  double maxmin = 0;         // max_v min_u of the same table, attained by v
  double lookahead_max = 0;  // worst V along the chosen command's look-ahead (0: none; with
                             // lookahead_extra_only, the one under the extra disturbance)
  int tied_controls = 0;     // candidates within screen_tolerance of eq. (12)'s min-max
  bool overriding = false;   // kSafetyFilter: the kernel's command is in force
};

// The model evaluations a decision over these candidate sets takes at most: the table
// (controls x disturbances, the extra one included) times the look-ahead's steps
// (lookahead / tau, 1 for kPlain). Saturates instead of overflowing.
int64_t FeedbackWork(const CandidateSet& controls, const CandidateSet& disturbances,
                     const FeedbackPolicy& policy, double tau);

// Polled during a decision (every few hundred model evaluations); true stops it with
// CANCELLED. The kernel service passes its call's cancellation and deadline; the solver knows
// nothing of where the answer goes.
using FeedbackStop = std::function<bool()>;

// How eq. (12)'s table is read for kPlain and kCertified, which need its min-max and max-min
// alone. kBranchAndBound interpolates only the entries that can still decide them (on the
// demo kernel about a third; FeedbackTest.BranchAndBoundIsTheFullTable shows the result
// identical); kFullTable interpolates every entry, as the look-ahead rules always do: the
// reference that the test and bench/verify_bench compare against.
enum class FeedbackTable { kBranchAndBound, kFullTable };

// Eqs. (12)/(13) at x with extrapolation step tau over the given candidate sets (the kernel's
// own when null), decided by the policy (kPlain when null).
absl::StatusOr<FeedbackResult> ComputeFeedback(
    const Kernel& kernel, const Dynamics& model, absl::Span<const double> x, double tau,
    const CandidateSet* controls = nullptr, const CandidateSet* disturbances = nullptr,
    const FeedbackPolicy* policy = nullptr, const FeedbackStop& stop = nullptr,
    FeedbackTable evaluation = FeedbackTable::kBranchAndBound);

}  // namespace viab

#endif  // VIAB_SOLVER_FEEDBACK_H_
