// A closed-loop flight of a kernel's own model: f integrated by RK4 from a start state for a
// horizon, under any FeedbackPolicy (ComputeFeedback), against a wind strategy. One
// implementation for every caller: `viabsolve verify`, the kernel service's Rollout call and
// the web console that draws it.
//
// Decisions come every `tau` seconds (the certified rule: every kernel delta, the hold INNER's
// proof assumes); the command is held between them. The wind:
//  - kAdversary: eq. (13)'s v at each decision (the policy's), held until the next;
//  - kHeldVertex: one combination of the kernel's disturbance candidates, held throughout;
//  - kRandomVertices: a candidate combination drawn uniformly, switching after holds drawn
//    from Exp(mean_hold) (a seeded generator: the same seed flies the same winds);
//  - kNone: the centre of each disturbance component's range (0 for a symmetric one).
// The flight stops when the state leaves the box through a NOT_VIABLE face (PERIODIC and
// EXTRAPOLATE axes have none), at the horizon, or at an error.
#ifndef VIAB_SOLVER_ROLLOUT_H_
#define VIAB_SOLVER_ROLLOUT_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "solver/dynamics.h"
#include "solver/feedback.h"
#include "solver/kernel.h"

namespace viab {

enum class WindKind { kAdversary, kHeldVertex, kRandomVertices, kNone };
absl::StatusOr<WindKind> ParseWindKind(absl::string_view text);  // adversary|vertex|random|none
std::string WindKindName(WindKind kind);

struct WindStrategy {
  WindKind kind = WindKind::kAdversary;
  int64_t vertex = 0;      // kHeldVertex: the combination's index (mixed radix, last fastest)
  double mean_hold = 1.0;  // kRandomVertices: s
  uint64_t seed = 1;       // kRandomVertices
};

struct RolloutOptions {
  double horizon = 10;     // s
  double tau = 0.2;        // s between decisions, and eqs. (12)/(13)'s step
  double max_step = 0.01;  // s: RK4 steps per decision interval are ceil(tau / max_step)
  FeedbackPolicy policy;   // its `overriding` is passed from one decision to the next
  WindStrategy wind;
  bool record = true;  // false: only the end and the exit (a verifier's many flights)
  // 0: none. Refused (RESOURCE_EXHAUSTED) before any work when the flight needs more RK4
  // steps, so that a caller can bound the work of one flight.
  int64_t max_steps = 0;
  // Polled at every decision; true ends the flight with CANCELLED.
  std::function<bool()> cancelled;
};

// One decision: the time, the state, V there, the command and the wind in force from then
// (a random wind may switch again before the next decision, at an RK4 step's start).
struct RolloutSample {
  double time = 0;  // s
  std::vector<double> state, command, wind;
  double value = 0;
};

struct RolloutExit {
  bool left = false;
  double time = 0;  // s, interpolated within the RK4 step that crossed
  int axis = -1;    // the grid axis whose face was crossed
  bool upper = false;
};

struct Rollout {
  double tau = 0;  // the decision interval flown (the kernel's delta for the certified rule)
  std::vector<RolloutSample> samples;  // one per decision when recording; always the last
  std::vector<double> final_state;     // at the horizon, or where the box was left
  double final_time = 0;
  double final_value = 0;
  RolloutExit exit;
  int64_t decisions = 0;
  int64_t steps = 0;  // RK4 steps
};

// The decision interval a policy flies: tau, or the kernel's delta for the certified rule.
double DecisionInterval(const Kernel& kernel, const FeedbackPolicy& policy, double tau);

// Flies `model` (the kernel's dynamics) from x0. Errors name the field at fault: a start of
// the wrong size or outside the box, a non-positive horizon, tau or max_step, a vertex out of
// range, a policy the model refuses.
absl::StatusOr<Rollout> Fly(const Kernel& kernel, const Dynamics& model,
                            absl::Span<const double> x0, const RolloutOptions& options);

// The face's name: "<axis> lower" / "<axis> upper".
std::string ExitFaceName(const Kernel& kernel, const RolloutExit& exit);

}  // namespace viab

#endif  // VIAB_SOLVER_ROLLOUT_H_
