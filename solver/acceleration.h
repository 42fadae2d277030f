// Tail extrapolation: jumps along the monotone iterates' geometric tail, each one checked
// and undone if the check fails.
//
// Near convergence the iterates of (9) rise by a nearly fixed factor per cycle of sweep
// orders (the first-order scheme's slowest "leak" mode), so the last decades of the
// residual cost most of a solve: 5,300 of the paper grid's 6,295 sweeps (performance.md).
//
// Why a jump stays below the fixed point V*: let D_j be the rise over window j (whole
// sweep-order cycles, so every window applies the same map). Where that map is linear and
// monotone, V -> P V + b with P >= 0 (the controls frozen and V above g, as in the tail),
// D_{j+1} = P D_j, and D_{j+1} >= rho D_j at every node gives D_{j+1+k} >= rho^k D_{j+1}
// for all k >= 0 by induction (P preserves order). Summing the rises still to come,
// V* - V >= rho / (1 - rho) D_{j+1}. The jump V += theta rho / (1 - rho) D_{j+1} with
// theta < 1 therefore stays below V*, and the scheme, monotone, goes on rising to the
// same fixed point from there.
//
// The real map is piecewise linear (min-max, max with g), so each jump is checked over the
// next window: in the linear regime every node that rose keeps rising by at least
// rho (1 - theta) times its previous rise. A node that stopped (it was pushed past its own
// fixed point, where the scheme, which only rises, would leave it) fails the check: the
// iterate is put back to the exact pre-jump one, and later jumps take half the fraction
// (none after three undos). No jump is taken while the kernel's node count still changes.
#ifndef VIAB_SOLVER_ACCELERATION_H_
#define VIAB_SOLVER_ACCELERATION_H_

#include <cstdint>
#include <functional>
#include <vector>

#include "absl/types/span.h"

namespace viab {

// Reduces a figure over every process of a distributed solve (the identity in one).
using GlobalReduce = std::function<double(double)>;

struct ExtrapolationStats {
  uint64_t jumps = 0;       // taken and kept
  uint64_t undone = 0;      // taken, failed the check, put back
  double rise_windows = 0;  // sum of the kept jumps' factors (windows of rise skipped)
};

class TailExtrapolation {
 public:
  // The fraction of the bound a jump takes.
  static constexpr double kTheta = 0.9;
  // A check passes at a node that rose by at least this fraction of the linear regime's
  // minimum rho (1 - theta) D. Not more: on 20x20x8^5 nodes that kept rising steadily rose
  // by 47 % of that minimum after a jump (the map is only nearly linear); a node pushed
  // past its own fixed point stops.
  static constexpr double kCheckSlack = 0.1;
  // After an undo the next jumps take half the fraction; after this many, none.
  static constexpr uint64_t kMaxUndone = 3;

  // Sweeps per window, at least: a jump needs two windows (one to check the last jump, one
  // for the next ratio), and short windows jump often, but each window end costs passes
  // over three arrays. 4 to 16 gave the same sweep counts on 16x16x7^5 (performance.md).
  static constexpr uint64_t kWindowSweeps = 8;

  // Windows are the smallest multiple of the scheme's order period of at least
  // kWindowSweeps sweeps, so that each applies the same map.
  TailExtrapolation(uint64_t order_period, int threads);
  uint64_t window() const { return window_; }

  // After sweep `sweep` (counted from the scheme's creation, so that the windows line up
  // with its order cycle) and, in a distributed solve, after the ghost exchange. `state`
  // is the scheme's iterate; kernel_nodes the sweep's (global) kernel count. Returns true
  // when it changed the iterate (a jump or an undo).
  // value_bound: Scheme::value_bound(), which no jump passes (V* does not).
  bool AfterSweep(uint64_t sweep, absl::Span<float> state, int64_t kernel_nodes, double value_bound,
                  const GlobalReduce& global_min, const GlobalReduce& global_max);

  // A jump taken and not yet checked: the iterate is not known to be below V*, so it is
  // neither a result nor a checkpoint.
  bool unverified() const { return verifying_; }
  // Puts back the pre-jump iterate of an unchecked jump (for a solve that stops during the
  // check window). Returns true when it did.
  bool UndoUnverified(absl::Span<float> state);

  const ExtrapolationStats& stats() const { return stats_; }
  // Extra memory per node while enabled: the window's start, its rise, the pre-jump copy.
  static constexpr int kBytesPerNode = 12;

 private:
  // The floor below which a node's rise is rounding, not signal.
  float RiseFloor() const;

  uint64_t window_;
  int threads_;
  bool enabled_ = true;
  bool verifying_ = false;  // the window after a jump
  double theta_ = kTheta;
  double jump_rho_ = 0, jump_theta_ = 0;
  std::vector<float> start_, rise_, before_jump_;
  double rise_max_ = 0;
  int windows_ = 0;  // windows measured since the last jump (or the start)
  int64_t last_kernel_ = -1;
  bool kernel_changed_ = false, kernel_changed_before_ = false;
  ExtrapolationStats stats_;
};

}  // namespace viab

#endif  // VIAB_SOLVER_ACCELERATION_H_
