// The solve loop: iterate (9) with the chosen scheme until the change per 0.01 s of
// pseudo-time is below the tolerance (or a limit, the horizon, or an interrupt), report
// progress, hand out checkpoints, and return the kernel.
#ifndef VIAB_SOLVER_SOLVER_H_
#define VIAB_SOLVER_SOLVER_H_

#include <atomic>
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "solver/kernel.h"
#include "solver/problem.h"
#include "solver/scheme.h"

namespace viab {

struct Progress {
  uint64_t iteration = 0;
  uint64_t max_iterations = 0;  // the horizon's steps in finite-horizon mode, else the limit
  bool finite_horizon = false;  // the residual and tolerance then mean nothing
  double time = 0;              // finite horizon: pseudo-time reached, s
  double horizon = 0;           // s
  double residual = 0;          // per 0.01 s, as the tolerance
  double tolerance = 0;
  double kernel_fraction = 0;
  double elapsed_seconds = 0;
  double sweeps_per_second = 0;
  double eta_seconds = -1;    // -1: not known yet
  double fraction_done = -1;  // 0..1 where known
  // A composite (solver/composite.h): the part being solved of `parts`, and its model; the
  // figures above are that part's. parts 0: a single game.
  uint32_t part = 0;
  uint32_t parts = 0;
  std::string part_model;
};

struct SolveControl {
  // Called after every sweep (the caller throttles its output).
  std::function<void(const Progress&)> on_progress;
  // Polled after every sweep: a set flag stops the solve with stop_reason "interrupted".
  const std::atomic<bool>* stop = nullptr;
  // Called every checkpoint_seconds with the current iterate (complete == false).
  std::function<void(const Kernel&)> on_checkpoint;
  double checkpoint_seconds = 0;
};

// The progress report after a sweep (shared by the single-process and the MPI loop): rate,
// ETA (from the horizon, or from the residual history's decay towards the tolerance).
Progress SweepProgress(const SolverSettings& set, const SolveStats& stats, uint64_t horizon_steps,
                       double setup_seconds, double sweep_seconds, uint64_t sweeps_done);

// resume: a checkpoint of the same problem to continue from. A composite problem
// (problem.parts) solves its parts in turn (SolveComposite) and takes no resume.
absl::StatusOr<Kernel> Solve(const Problem& problem, const SolveControl& control = {},
                             const Kernel* resume = nullptr);

// What the solve loop needs of the processes a solve runs over. The defaults are one
// process; solver/mpi implements it over MPI (reductions, the ghost-layer exchange, the
// gather to rank 0), so that one loop holds the stop rules, acceleration, checkpoints and
// progress for both.
class Collective {
 public:
  virtual ~Collective() = default;
  // The process that reports progress, writes checkpoints and gets the kernel.
  virtual bool root() const { return true; }
  // In place: every process gets the largest / the sum over all processes.
  virtual void Max(absl::Span<double> /*values*/) const {}
  virtual void Sum(absl::Span<int64_t> /*values*/) const {}
  virtual double Min(double x) const { return x; }
  // After every sweep, and once before the first from a resumed iterate: what the
  // neighbours' ghost layers need.
  virtual void Exchange(Scheme& /*scheme*/) const {}
  // The whole grid's values on the root (anything elsewhere).
  virtual std::vector<float> Gather(const Scheme& scheme) const;
};

// The solve loop over `scheme` (built for this process's part of `problem`, continuing from
// `resume`'s values if given): sweeps until a stop rule holds, reports progress and hands
// out checkpoints on the root. Returns the kernel on the root, std::nullopt elsewhere.
// `start` is when the solve began (its setup counts); `about` is appended to the
// scheme's description.
absl::StatusOr<std::optional<Kernel>> RunSolveLoop(const Problem& problem, Scheme& scheme,
                                                   const Collective& collective,
                                                   const SolveControl& control,
                                                   const Kernel* resume,
                                                   std::chrono::steady_clock::time_point start,
                                                   const std::string& about = "");

// The kernel of a problem from its values (grid order) and the solve's account; for
// drivers other than Solve (solver/mpi) that assemble the values themselves.
Kernel KernelFromValues(const Problem& problem, std::vector<float> values, SolveStats stats,
                        bool complete);

// Checks that a checkpoint belongs to this problem and iteration (same model, grid,
// candidates and algorithm); the error names what differs.
absl::Status CheckResumable(const Problem& problem, const Kernel& checkpoint);
// The same for what only the built scheme knows: OUTER's and INNER's delta and bounds.
absl::Status CheckResumableScheme(const Scheme& scheme, const Kernel& checkpoint);

}  // namespace viab

#endif  // VIAB_SOLVER_SOLVER_H_
