#include "solver/mpi/mpi_solve.h"

#include <mpi.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "absl/strings/str_cat.h"
#include "solver/acceleration.h"
#include "solver/scheme.h"
#include "solver/sets.h"

namespace viab::mpi {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// The model as the slab sees it: g is the whole grid's (a slab's own box has another
// centre and width), and the coordinate along axis 0 is snapped to the whole grid's node
// (lower + k h of the slab and of the whole grid differ in the last bits; g = 0 exactly on
// the box's faces, and a node's sign must not depend on where the cuts fall).
class SlabModel : public Dynamics {
 public:
  SlabModel(std::shared_ptr<const Dynamics> model, const Grid& whole, bool model_constraint)
      : model_(std::move(model)),
        g_(whole, model_constraint ? model_.get() : nullptr),
        lower_(whole.axis(0).lower),
        h_(whole.spacing(0)),
        n0_(whole.nodes(0)),
        periodic_(whole.axis(0).boundary == Boundary::kPeriodic) {}

  const std::vector<Variable>& states() const override { return model_->states(); }
  const std::vector<Variable>& controls() const override { return model_->controls(); }
  const std::vector<Variable>& disturbances() const override { return model_->disturbances(); }
  void Evaluate(absl::Span<const double> x, absl::Span<const double> u, absl::Span<const double> v,
                absl::Span<double> dx) const override {
    std::array<double, kMaxStates> snapped;
    model_->Evaluate(Snap(x, snapped), u, v, dx);
  }
  Structure structure() const override { return model_->structure(); }
  bool has_constraint() const override { return true; }
  double Constraint(absl::Span<const double> x) const override {
    std::array<double, kMaxStates> snapped;
    return g_(Snap(x, snapped));
  }

 private:
  absl::Span<const double> Snap(absl::Span<const double> x,
                                std::array<double, kMaxStates>& out) const {
    std::copy(x.begin(), x.end(), out.begin());
    const double k = std::round((x[0] - lower_) / h_);
    if (std::abs(x[0] - (lower_ + k * h_)) < 1e-6 * h_) {
      int64_t node = static_cast<int64_t>(k);
      if (periodic_) node = (node % n0_ + n0_) % n0_;  // a ghost beyond the ring's seam
      out[0] = lower_ + static_cast<double>(node) * h_;
    }
    return absl::MakeConstSpan(out.data(), x.size());
  }

  std::shared_ptr<const Dynamics> model_;
  ConstraintFunction g_;
  double lower_, h_;
  int64_t n0_;
  bool periodic_;
};

double AllreduceDouble(double local, MPI_Op op) {
  double global = local;
  MPI_Allreduce(&local, &global, 1, MPI_DOUBLE, op, MPI_COMM_WORLD);
  return global;
}

// A failure in one rank only: the others would block in the next collective.
[[noreturn]] void Abort(int rank, const absl::Status& status) {
  std::fprintf(stderr, "viab mpi: rank %d: %s\n", rank, std::string(status.message()).c_str());
  MPI_Abort(MPI_COMM_WORLD, 1);
  std::abort();
}

// This rank's part of the cut along axis 0.
struct Slab {
  int begin = 0, end = 0;     // owned layers [begin, end) of the whole grid
  int before = 0, after = 0;  // ghost layers held on either side
  int first = 0;              // whole-grid index of the local layer 0 (-1: wraps)
  int layers() const { return end - begin + before + after; }
};

Slab Cut(int n0, bool periodic, int rank, int size) {
  Slab s;
  s.begin = static_cast<int>(static_cast<int64_t>(rank) * n0 / size);
  s.end = static_cast<int>(static_cast<int64_t>(rank + 1) * n0 / size);
  s.before = (rank > 0 || periodic) ? 1 : 0;
  s.after = (rank < size - 1 || periodic) ? 1 : 0;
  s.first = s.begin - s.before;
  return s;
}

}  // namespace

bool LaunchedByMpi() {
  // OpenMPI's mpirun, PMIx (srun --mpi=pmix, OpenMPI 4/5), PMI-1/2 (MPICH hydra, srun).
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"}) {
    if (std::getenv(var) != nullptr) return true;
  }
  return false;
}

absl::StatusOr<std::unique_ptr<Session>> Session::Start(int* argc, char*** argv) {
  int provided = 0;
  if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
    return absl::UnavailableError("MPI_Init_thread failed");
  }
  std::unique_ptr<Session> s(new Session());
  MPI_Comm_rank(MPI_COMM_WORLD, &s->rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &s->size_);
  return s;
}

Session::~Session() { MPI_Finalize(); }

absl::StatusOr<std::optional<Kernel>> SolveDistributed(const Problem& problem,
                                                       const SolveControl& control,
                                                       const Kernel* resume) {
  const Clock::time_point start = Clock::now();
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const Grid& whole = problem.grid;
  const GridAxis& cut_axis = whole.axis(0);
  const int n0 = cut_axis.nodes;
  if (n0 < size) {
    return absl::InvalidArgumentError(absl::StrCat("mpi: axis 0 ('", cut_axis.name, "') has ", n0,
                                                   " nodes, fewer than the ", size,
                                                   " ranks: at most one rank per layer"));
  }
  const int64_t layer = whole.stride(0);  // nodes per layer along axis 0
  if (layer > INT_MAX) {
    return absl::InvalidArgumentError(
        absl::StrCat("mpi: ", layer, " nodes per layer of axis 0 exceed one MPI message"));
  }
  if (resume != nullptr) {
    absl::Status s = CheckResumable(problem, *resume);
    if (!s.ok()) return s;
  }
  const bool periodic = cut_axis.boundary == Boundary::kPeriodic;
  const Slab slab = Cut(n0, periodic, rank, size);

  // The slab as a problem of its own: axis 0 shortened (a slab of a ring is not a ring;
  // its ghosts are never updated, so its own boundary rule is never used), g and the
  // figures that must agree across ranks taken from the whole grid.
  Problem sub = problem;
  std::vector<GridAxis> axes = whole.axes();
  GridAxis& a0 = axes[0];
  const double h0 = whole.spacing(0);
  a0.nodes = slab.layers();
  a0.lower = cut_axis.lower + slab.first * h0;
  a0.upper = a0.lower + (a0.nodes - 1) * h0;
  if (periodic) a0.boundary = Boundary::kNotViable;
  sub.grid = Grid(axes);
  sub.model = std::make_shared<SlabModel>(problem.model, whole, problem.model_constraint);
  sub.model_constraint = true;
  sub.subdomain.ghosts_before = slab.before;
  sub.subdomain.ghosts_after = slab.after;
  sub.subdomain.global_min = [](double x) { return AllreduceDouble(x, MPI_MIN); };
  sub.subdomain.global_max = [](double x) { return AllreduceDouble(x, MPI_MAX); };

  std::vector<float> initial;
  if (resume != nullptr) {
    initial.resize(static_cast<size_t>(slab.layers()) * layer);
    for (int k = 0; k < slab.layers(); ++k) {
      const int g = ((slab.first + k) % n0 + n0) % n0;
      std::copy_n(resume->values.begin() + g * layer, layer, initial.begin() + k * layer);
    }
  }
  absl::StatusOr<std::unique_ptr<Scheme>> made =
      MakeScheme(sub, resume != nullptr ? &initial : nullptr);
  if (!made.ok()) Abort(rank, made.status());
  Scheme& scheme = **made;

  const SolverSettings& set = problem.settings;
  SolveStats stats;
  if (resume != nullptr) stats = resume->stats;
  stats.scheme = SchemeName(set.scheme);
  stats.time_step = TimeStepName(set.time_step);
  stats.description =
      absl::StrCat(scheme.Describe(), "; MPI: ", size, " ranks, axis ", cut_axis.name,
                   " cut into slabs of ~", n0 / size, " layers (rank 0's scheme shown)");
  stats.threads = scheme.threads();
  stats.delta_min = scheme.min_delta();
  stats.delta_max = scheme.max_delta();
  stats.horizon = set.horizon;
  stats.tolerance = set.tolerance;
  const double setup = AllreduceDouble(Seconds(start), MPI_MAX);
  const double previous_wall = stats.wall_seconds;
  stats.setup_seconds = setup;

  const int left = slab.begin > 0 ? rank - 1 : (periodic ? size - 1 : MPI_PROC_NULL);
  const int right = slab.end < n0 ? rank + 1 : (periodic ? 0 : MPI_PROC_NULL);
  const int first_owned = slab.before, last_owned = slab.before + (slab.end - slab.begin) - 1;
  std::vector<float> send(layer), recv(layer);
  const int count = static_cast<int>(layer);
  // The layers next to the cuts go to the neighbours' ghosts: one Sendrecv per direction
  // (MPI_PROC_NULL at the ends of a non-periodic axis makes those a no-op).
  auto exchange = [&]() {
    scheme.ReadLayer(last_owned, send.data());
    MPI_Sendrecv(send.data(), count, MPI_FLOAT, right, 1, recv.data(), count, MPI_FLOAT, left, 1,
                 MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (slab.before > 0) scheme.WriteLayer(0, recv.data());
    scheme.ReadLayer(first_owned, send.data());
    MPI_Sendrecv(send.data(), count, MPI_FLOAT, left, 2, recv.data(), count, MPI_FLOAT, right, 2,
                 MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (slab.after > 0) scheme.WriteLayer(slab.layers() - 1, recv.data());
  };
  // A resumed iterate may differ across a cut from the ghosts' own V_0: start consistent.
  if (resume != nullptr) exchange();

  // Rank 0 gathers the owned layers (one MPI type per layer, so counts stay small).
  MPI_Datatype layer_type;
  MPI_Type_contiguous(count, MPI_FLOAT, &layer_type);
  MPI_Type_commit(&layer_type);
  auto gather = [&]() {
    const std::vector<float> local = scheme.Values();
    std::vector<int> counts(size), displs(size);
    for (int r = 0; r < size; ++r) {
      const Slab s = Cut(n0, periodic, r, size);
      counts[r] = s.end - s.begin;
      displs[r] = s.begin;
    }
    std::vector<float> all(rank == 0 ? static_cast<size_t>(whole.size()) : 0);
    MPI_Gatherv(local.data() + static_cast<size_t>(slab.before) * layer, slab.end - slab.begin,
                layer_type, all.data(), counts.data(), displs.data(), layer_type, 0,
                MPI_COMM_WORLD);
    return all;
  };

  const double total = static_cast<double>(whole.size());
  const uint64_t horizon_steps = scheme.horizon_steps();
  const uint64_t first_iteration = stats.iterations;
  const Clock::time_point sweeps_start = Clock::now();
  Clock::time_point last_checkpoint = Clock::now();
  // Every rank sees the same global figures, so every rank jumps (or undoes) alike, on its
  // ghost layers too: they stay equal to the neighbours' owned layers without an exchange.
  const bool accelerate =
      set.tail_extrapolation && horizon_steps == 0 && !scheme.mutable_state().empty();
  TailExtrapolation extrapolation(scheme.order_period(), scheme.threads());
  const GlobalReduce global_min = [](double x) { return AllreduceDouble(x, MPI_MIN); };
  const GlobalReduce global_max = [](double x) { return AllreduceDouble(x, MPI_MAX); };
  const uint64_t jumps_before = stats.extrapolation_jumps;
  const uint64_t undone_before = stats.extrapolation_undone;
  if (accelerate) stats.acceleration = "tail_extrapolation";
  while (true) {
    if (horizon_steps > 0 && stats.iterations >= horizon_steps) {
      stats.stop_reason = "horizon";
      break;
    }
    const SweepStats sweep = scheme.Sweep();
    exchange();
    const double elapsed = Seconds(sweeps_start);
    // One reduction per kind per sweep. Rank 0's clock decides the time-based stops and
    // checkpoints, so that every rank takes the same branch.
    double flags[4] = {
        sweep.residual_rate, control.stop != nullptr && control.stop->load() ? 1.0 : 0.0,
        rank == 0 && set.max_wall_time > 0 && setup + elapsed >= set.max_wall_time ? 1.0 : 0.0,
        rank == 0 && control.on_checkpoint && control.checkpoint_seconds > 0 &&
                Seconds(last_checkpoint) >= control.checkpoint_seconds
            ? 1.0
            : 0.0};
    MPI_Allreduce(MPI_IN_PLACE, flags, 4, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
    int64_t counts[2] = {sweep.kernel_nodes, sweep.sign_changes};
    MPI_Allreduce(MPI_IN_PLACE, counts, 2, MPI_INT64_T, MPI_SUM, MPI_COMM_WORLD);
    const double residual_rate = flags[0];
    ++stats.iterations;
    stats.residual = residual_rate * kToleranceReferenceStep;
    stats.kernel_nodes = counts[0];
    stats.kernel_fraction = counts[0] / total;
    stats.residual_history.push_back(stats.residual);
    stats.kernel_history.push_back(counts[0]);
    // As in Solve: no convergence on an iterate a jump replaced or has not been checked.
    const bool moved = accelerate && extrapolation.AfterSweep(
                                         stats.iterations - first_iteration, scheme.mutable_state(),
                                         counts[0], scheme.value_bound(), global_min, global_max);
    const bool settled = !moved && !extrapolation.unverified();
    stats.extrapolation_jumps = jumps_before + extrapolation.stats().jumps;
    stats.extrapolation_undone = undone_before + extrapolation.stats().undone;

    const uint64_t done = stats.iterations - first_iteration;
    if (rank == 0 && control.on_progress) {
      control.on_progress(SweepProgress(set, stats, horizon_steps, setup, elapsed, done));
    }
    if (horizon_steps == 0 && settled && residual_rate <= set.tolerance_rate()) {
      stats.stop_reason = "converged";
      break;
    }
    if (set.max_iterations > 0 && stats.iterations >= set.max_iterations) {
      stats.stop_reason = "max_iterations";
      break;
    }
    if (flags[2] > 0) {
      stats.stop_reason = "max_wall_time";
      break;
    }
    if (flags[1] > 0) {
      stats.stop_reason = "interrupted";
      break;
    }
    if (flags[3] > 0 && settled) {
      std::vector<float> all = gather();
      if (rank == 0) {
        SolveStats partial = stats;
        partial.wall_seconds = previous_wall + Seconds(start);
        partial.stop_reason = "checkpoint";
        control.on_checkpoint(KernelFromValues(problem, std::move(all), partial, false));
      }
      last_checkpoint = Clock::now();
    }
  }
  if (accelerate) extrapolation.UndoUnverified(scheme.mutable_state());
  std::vector<float> all = gather();
  MPI_Type_free(&layer_type);
  if (rank != 0) return std::optional<Kernel>();
  stats.wall_seconds = previous_wall + Seconds(start);
  const bool complete = stats.stop_reason != "interrupted";
  return std::optional<Kernel>(
      KernelFromValues(problem, std::move(all), std::move(stats), complete));
}

}  // namespace viab::mpi
