// A computed kernel: the value function V^h on its grid (eq. 8: V <= 0 is the viability
// kernel), what produced it, and the value anywhere by multilinear interpolation (L^h of
// eq. 12); the feedback of eqs. (12)/(13) is solver/feedback.h. A Kernel is immutable once
// built, so any number of threads may query it.
#ifndef VIAB_SOLVER_KERNEL_H_
#define VIAB_SOLVER_KERNEL_H_

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "solver/dynamics.h"
#include "solver/grid.h"
#include "solver/kinds.h"
#include "solver/sets.h"

namespace viab {

// What `viabsolve verify` measured in closed loop (solver/verify.h), kept in the file's /stats.
struct VerifyCase {
  std::string policy;  // "plain" (eq. 12) | "certified" (INNER's strategy)
  std::string wind;    // "adversary" | "random" | "vertex <k>" (a held candidate combination)
  int64_t viable_starts = 0;
  int64_t leaks = 0;        // viable starts that left the box within the horizon
  double leak_upper95 = 0;  // one-sided 95 % Clopper-Pearson upper bound of leaks / starts
  int64_t nonviable_starts = 0;
  int64_t driven_out = 0;   // non-viable starts that left the box (tightness: the adversary's)
  double first_leak_s = 0;  // the earliest leak's time (0: none)
};
struct VerifyLeak {
  int32_t verify_case = 0;  // index into cases
  std::vector<double> start;
  double time = 0;   // s
  std::string face;  // "<axis> lower|upper"
};
struct Verification {
  bool present = false;
  int64_t samples = 0;  // starts per class (viable, non-viable), drawn with replacement
  double horizon = 0;   // s
  uint64_t seed = 0;
  double tau = 0;       // s, plain eq. (12)'s decision interval
  double max_step = 0;  // s, RK4
  double wall_seconds = 0;
  int threads = 0;
  std::string note;  // how the vertices were chosen, what was left out
  std::vector<VerifyCase> cases;
  std::vector<VerifyLeak> leaks;  // at most kMaxStoredLeaks per case
  // The work (printed, not stored): flights, decisions (feedback evaluations) and RK4 steps.
  int64_t flights = 0, decisions = 0, steps = 0;
};

struct SolveStats {
  AlgorithmKind algorithm = AlgorithmKind::kUpwind;
  Soundness soundness = Soundness::kNone;
  // Why the algorithm's claim was withheld (e.g. stopped before its fixed point); "" if not.
  std::string soundness_note;
  std::string bounds;  // the soundness constants: "declared" | "estimated" | ""
  SchemeKind scheme = SchemeKind::kFast;
  TimeStepKind time_step = TimeStepKind::kLocalCfl;
  std::string description;  // the scheme's own account of its layout
  AccelerationKind acceleration = AccelerationKind::kNone;
  uint64_t extrapolation_jumps = 0;   // kept
  uint64_t extrapolation_undone = 0;  // failed their check, put back
  int threads = 0;
  uint64_t iterations = 0;
  double setup_seconds = 0;
  double wall_seconds = 0;              // setup + sweeps
  double delta_min = 0, delta_max = 0;  // s
  double horizon = 0;                   // s, 0 for convergence mode
  double tolerance = 0;                 // per 0.01 s, as in the spec
  double residual = 0;                  // last sweep, same measure as tolerance
  int64_t kernel_nodes = 0;
  double kernel_fraction = 0;
  StopReason stop_reason = StopReason::kNone;
  std::vector<double> residual_history;  // per sweep, per 0.01 s
  std::vector<int64_t> kernel_history;   // nodes with V <= 0 after each sweep
  Verification verification;             // absent until verified
};

class CertifiedStrategy;  // solver/discriminating_scheme.h
struct CompositeParts;    // solver/composite.h

// What queries derive from a kernel's grid, candidates, model and delta on first use and
// keep: INNER's certified strategy (its windows need one pass of f over the grid). Copies
// of a Kernel share it; a user checks that it fits (CertifiedStrategy::Fits).
struct KernelCache {
  std::mutex mu;
  std::shared_ptr<const CertifiedStrategy> certified;  // guarded by mu
};

// Only OUTER's and INNER's exact fixed points carry their claims (docs/solver.md, "Kernel
// algorithms"): INNER's earlier iterates lie below its fixed point (their sets are larger),
// and a stopped solve's claim would be on faith. Any other stop sets soundness "none" and
// says why in soundness_note. Applied where kernels are made and where they are read.
void WithholdUnfinishedClaim(SolveStats& stats);

struct Kernel {
  std::string name;
  std::string model;
  Parameters parameters;
  std::vector<Variable> control_variables, disturbance_variables;
  CandidateSet controls, disturbances;  // the spec's candidate sets
  std::string spec_json;
  Grid grid;
  std::vector<float> values;  // grid order
  bool complete = false;      // false: a checkpoint
  SolveStats stats;
  std::shared_ptr<KernelCache> cache = std::make_shared<KernelCache>();
  // A composite (a game solved as sub-games, solver/composite.h): the parts' kernels; then
  // `values` is empty, `grid` is the whole game's box (its nodes lay out slices only) and
  // the model and candidates are the whole game's. Null for a single game.
  std::shared_ptr<const CompositeParts> composite;

  // L^h[V](x): multilinear interpolation; beyond a NOT_VIABLE end the value is at least
  // the box distance (positive), beyond an EXTRAPOLATE end it is continued constantly,
  // a PERIODIC axis wraps. x has grid.dims() entries in the model's units. A composite:
  // the largest of its parts' values (CompositeValue).
  double Value(absl::Span<const double> x) const;
};

}  // namespace viab

#endif  // VIAB_SOLVER_KERNEL_H_
