// A validated problem: the spec message turned into a model, a grid, candidate sets and
// solver settings, everything in the model's units. Every check happens here, before any
// work, and every error names the spec field at fault.
#ifndef VIAB_SOLVER_PROBLEM_H_
#define VIAB_SOLVER_PROBLEM_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "solver/dynamics.h"
#include "solver/grid.h"
#include "solver/kinds.h"
#include "solver/sets.h"
#include "viab/v1/problem.pb.h"

namespace viab {

// The pseudo-time over which the paper measures its tolerance (its delta, 0.01 s).
constexpr double kToleranceReferenceStep = 0.01;
// Fraction of the largest stable step that GLOBAL_CFL and finite horizons take.
constexpr double kCflNumber = 0.9;
// LOCAL_CFL's fraction: its delta does not change the fixed point, only how many sweeps
// reach it, so it goes as close to the bound (still a convex combination) as float
// rounding of delta allows. Measured on the paper's box at 12x12x6^5: 844 sweeps to
// converge against 956 at 0.9 (docs/performance.md).
constexpr double kLocalCflNumber = 0.999;

// solver.memory_budget_mib when the spec gives none, and the largest one a spec may give
// (2^40 MiB: bytes still fit 64 bits; a server caps it further, viabd --max-job-memory-mib).
constexpr uint64_t kDefaultMemoryBudgetMib = 4096;
constexpr uint64_t kMaxMemoryBudgetMib = uint64_t{1} << 40;
// The most bytes of the spec's free label (stored as an HDF5 attribute of the kernel file).
constexpr size_t kMaxSpecNameBytes = 1024;
// The largest rate max_{u,v} sum_i |f_i| / h_i (1/s) a problem may have: its inverse is the
// stable step, and the fast scheme tabulates f in float32.
constexpr double kMaxDynamicsRate = 1e30;

// INNER with local bounds: how many window classes (filtered copies of V) a sweep keeps.
constexpr int kLocalWindowClasses = 32;

struct SolverSettings {
  AlgorithmKind algorithm = AlgorithmKind::kUpwind;
  SchemeKind scheme = SchemeKind::kFast;
  TimeStepKind time_step = TimeStepKind::kLocalCfl;
  double fixed_delta = 0.0;
  double tolerance = 1e-6;  // per kToleranceReferenceStep of pseudo-time
  uint64_t max_iterations = 0;
  double max_wall_time = 0.0;
  double horizon = 0.0;
  uint64_t memory_budget_bytes = kDefaultMemoryBudgetMib << 20;
  int threads = 0;
  // Tail extrapolation (solver/acceleration.h) between the fast scheme's sweeps.
  bool tail_extrapolation = false;
  // OUTER: controls that drive one state affinely taken as intervals (IntervalControls).
  bool interval_controls = false;
  // INNER: windows and one-step errors per node and block (SolverOptions.local_bounds).
  bool local_bounds = false;

  // The tolerance as a rate |dV/dt|, the quantity actually compared.
  double tolerance_rate() const { return tolerance / kToleranceReferenceStep; }
};

// One process's part of a distributed solve (solver/mpi): the problem's grid is a slab
// of a larger grid along axis 0 (the slowest, so a slab is contiguous in grid order),
// with ghost layers that hold a neighbour's values. The solver knows nothing of how they
// travel; the driver that owns the processes fills them in between sweeps
// (Scheme::WriteLayer). The default is a whole problem in one process.
struct Subdomain {
  // Leading / trailing layers along axis 0 that are read but never updated, and left out
  // of the sweep's statistics.
  int ghosts_before = 0;
  int ghosts_after = 0;
  // Figures the schemes compute over their grid that must be the same in every process
  // (the largest g for the exit value, the smallest stable step for a uniform delta):
  // each process calls these in the same order during MakeScheme. Unset: local figures.
  std::function<double(double)> global_min;
  std::function<double(double)> global_max;
  // The grid the subdomain is cut from (its box is g's for OUTER and INNER), and the
  // whole-grid index of the subdomain's layer 0 along axis 0 (negative: wraps).
  const Grid* whole_grid = nullptr;
  int first_layer = 0;

  bool whole() const { return ghosts_before == 0 && ghosts_after == 0; }
  double Min(double local) const { return global_min ? global_min(local) : local; }
  double Max(double local) const { return global_max ? global_max(local) : local; }
};

// The control components a kernel algorithm may take as intervals: each drives exactly one
// state's rate (Structure), and f is affine in the controls. Generic: nothing here knows a model.
std::vector<bool> IntervalControls(const Dynamics& model);

struct Problem {
  std::string name;
  std::string model_name;
  Parameters parameters;
  std::shared_ptr<const Dynamics> model;
  Grid grid;  // in the model's units
  CandidateSet controls;
  CandidateSet disturbances;
  bool model_constraint = false;
  SolverSettings settings;
  viab::v1::ProblemSpec spec;  // as given, stored with the kernel
  Subdomain subdomain;
  // A composite (spec.parts, solver/composite.h): each part's own problem, solved in turn;
  // the fields above are then the whole game's, never solved themselves. Empty: one game.
  std::vector<Problem> parts;
};

// Parses JSON through Protobuf's JSON mapping; unknown fields are errors.
absl::StatusOr<viab::v1::ProblemSpec> ParseSpecJson(absl::string_view json);
std::string SpecToJson(const viab::v1::ProblemSpec& spec);

// The API's Boundary and the grid's (one place for the pair; UNSPECIFIED is NOT_VIABLE).
Boundary BoundaryFromProto(viab::v1::Boundary b);
viab::v1::Boundary BoundaryToProto(Boundary b);

// Every check happens here: fields, enum values (an unknown number is refused by name), units,
// sizes, the dynamics finite on the box (sampled at grid nodes: the box's corners, its centre
// and a fixed pseudo-random set, under every candidate pair), a FIXED step against the CFL
// condition at those nodes (the scheme's own check over every node follows when it is built),
// and the memory budget.
absl::StatusOr<Problem> BuildProblem(const viab::v1::ProblemSpec& spec,
                                     const ModelRegistry& registry);

// Bytes the chosen scheme needs at least (the value arrays); BuildProblem refuses a
// problem above the budget with RESOURCE_EXHAUSTED.
uint64_t MinimumSolverMemory(const Problem& problem);

}  // namespace viab

#endif  // VIAB_SOLVER_PROBLEM_H_
