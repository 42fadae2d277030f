// One iteration of the grid scheme (9): the interface that the reference and the fast
// implementation share, so that the driver, the tests and the benchmarks treat them alike.
#ifndef VIAB_SOLVER_SCHEME_H_
#define VIAB_SOLVER_SCHEME_H_

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "solver/problem.h"

namespace viab {

struct SweepStats {
  // max over nodes of |V_{l+1} - V_l| / delta (1/s): the change as a rate.
  double residual_rate = 0;
  int64_t kernel_nodes = 0;  // nodes with V <= 0 after the sweep
  int64_t sign_changes = 0;  // nodes that left the kernel in this sweep
  // Nodes whose value changed in this sweep, for schemes that reach their fixed point
  // exactly (OUTER, INNER: 0 is the fixed point); -1 where not counted (eq. 9).
  int64_t changed_nodes = -1;
};

class Scheme {
 public:
  virtual ~Scheme() = default;
  virtual SweepStats Sweep() = 0;
  // The current iterate in the grid's (spec) order.
  virtual std::vector<float> Values() const = 0;
  virtual double min_delta() const = 0;
  virtual double max_delta() const = 0;
  // Finite horizon: the number of sweeps that make up the horizon (else 0).
  virtual uint64_t horizon_steps() const = 0;
  virtual int threads() const = 0;
  // What the scheme chose (layout, tables, threads), for logs and the kernel file.
  virtual std::string Describe() const = 0;
  // Layer k along grid axis 0 (grid.stride(0) values, in grid order): what a distributed
  // driver sends to a neighbour and writes into a ghost layer (Problem::subdomain).
  // Cheap next to a sweep; never called in a single-process solve.
  virtual void ReadLayer(int k, float* out) const = 0;
  virtual void WriteLayer(int k, const float* in) = 0;
  // The iterate itself, in the scheme's internal order, for drivers that act on every node
  // alike (solver/acceleration.h); empty where the scheme does not expose it.
  virtual absl::Span<float> mutable_state() { return {}; }
  // Sweeps after which the sweep order repeats (Gauss-Seidel orders cycle).
  virtual uint64_t order_period() const { return 1; }
  // A bound no iterate and no fixed point exceeds: the largest of g and the ghost values
  // (each update is a convex combination of neighbours, ghosts and g).
  virtual double value_bound() const { return std::numeric_limits<double>::infinity(); }
  // What the fixed point is known to be and where the constants behind that claim came from
  // ("declared", "estimated"; empty for eq. 9).
  virtual Soundness soundness() const { return Soundness::kNone; }
  virtual std::string bounds_source() const { return ""; }
};

// initial: a previous iterate to continue from (a checkpoint), else V_0 = g.
absl::StatusOr<std::unique_ptr<Scheme>> MakeScheme(const Problem& problem,
                                                   const std::vector<float>* initial = nullptr);
absl::StatusOr<std::unique_ptr<Scheme>> MakeReferenceScheme(const Problem& problem,
                                                            const std::vector<float>* initial);
absl::StatusOr<std::unique_ptr<Scheme>> MakeFastScheme(const Problem& problem,
                                                       const std::vector<float>* initial);

// requested > 0: that many; else all cores, but fewer on grids too small to share out.
int ResolveThreads(int requested, int64_t nodes);

}  // namespace viab

#endif  // VIAB_SOLVER_SCHEME_H_
