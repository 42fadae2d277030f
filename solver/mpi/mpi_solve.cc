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
#include "solver/composite.h"
#include "solver/discriminating_scheme.h"
#include "solver/scheme.h"
#include "solver/sets.h"

namespace viab::mpi {
namespace {

using Clock = std::chrono::steady_clock;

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
  bool DeclaredBounds(const BoundsBox& box, DynamicsBounds* out) const override {
    return model_->DeclaredBounds(box, out);
  }
  bool affine_in_controls() const override { return model_->affine_in_controls(); }
  bool affine_in_disturbances() const override { return model_->affine_in_disturbances(); }
  int held_state(int control) const override { return model_->held_state(control); }
  int LinearLag(int state, absl::Span<const double> x, double* rate) const override {
    std::array<double, kMaxStates> snapped;
    return model_->LinearLag(state, Snap(x, snapped), rate);
  }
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

// depth: ghost layers per cut (eq. 9's stencil reaches one node; OUTER and INNER reach
// their displacement plus their window, GhostLayers in solver/discriminating_scheme.h).
Slab Cut(int n0, bool periodic, int rank, int size, int depth) {
  Slab s;
  s.begin = static_cast<int>(static_cast<int64_t>(rank) * n0 / size);
  s.end = static_cast<int>(static_cast<int64_t>(rank + 1) * n0 / size);
  s.before = (rank > 0 || periodic) ? depth : 0;
  s.after = (rank < size - 1 || periodic) ? depth : 0;
  s.first = s.begin - s.before;
  return s;
}

// The solve loop's view of the ranks: MPI reductions, the exchange of the layers next to
// the cuts into the neighbours' ghosts, and the gather of the owned layers to rank 0.
class MpiCollective : public Collective {
 public:
  MpiCollective(int rank, int size, Slab slab, int n0, bool periodic, int64_t layer)
      : rank_(rank),
        size_(size),
        slab_(slab),
        n0_(n0),
        periodic_(periodic),
        layer_(layer),
        send_(layer),
        recv_(layer) {
    left_ = slab.begin > 0 ? rank - 1 : (periodic ? size - 1 : MPI_PROC_NULL);
    right_ = slab.end < n0 ? rank + 1 : (periodic ? 0 : MPI_PROC_NULL);
    MPI_Type_contiguous(static_cast<int>(layer), MPI_FLOAT, &layer_type_);
    MPI_Type_commit(&layer_type_);
  }
  ~MpiCollective() override { MPI_Type_free(&layer_type_); }

  bool root() const override { return rank_ == 0; }
  void Max(absl::Span<double> v) const override {
    MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_DOUBLE, MPI_MAX,
                  MPI_COMM_WORLD);
  }
  void Sum(absl::Span<int64_t> v) const override {
    MPI_Allreduce(MPI_IN_PLACE, v.data(), static_cast<int>(v.size()), MPI_INT64_T, MPI_SUM,
                  MPI_COMM_WORLD);
  }
  double Min(double x) const override { return AllreduceDouble(x, MPI_MIN); }

  // Ghost layer j (0 nearest the cut) of the right neighbour is this rank's owned layer j
  // from its right end, and likewise leftwards: one Sendrecv per layer and direction
  // (MPI_PROC_NULL at the ends of a non-periodic axis makes those a no-op).
  void Exchange(Scheme& scheme) const override {
    const int count = static_cast<int>(layer_);
    const int first_owned = slab_.before;
    const int last_owned = slab_.before + (slab_.end - slab_.begin) - 1;
    const int depth = std::max(slab_.before, slab_.after);
    for (int j = 0; j < depth; ++j) {
      scheme.ReadLayer(last_owned - j, send_.data());
      MPI_Sendrecv(send_.data(), count, MPI_FLOAT, right_, 1, recv_.data(), count, MPI_FLOAT, left_,
                   1, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (slab_.before > 0) scheme.WriteLayer(slab_.before - 1 - j, recv_.data());
      scheme.ReadLayer(first_owned + j, send_.data());
      MPI_Sendrecv(send_.data(), count, MPI_FLOAT, left_, 2, recv_.data(), count, MPI_FLOAT, right_,
                   2, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (slab_.after > 0) scheme.WriteLayer(slab_.layers() - slab_.after + j, recv_.data());
    }
  }

  // Rank 0 gathers the owned layers (one MPI type per layer, so counts stay small).
  std::vector<float> Gather(const Scheme& scheme) const override {
    const std::vector<float> local = scheme.Values();
    std::vector<int> counts(size_), displs(size_);
    for (int r = 0; r < size_; ++r) {
      const Slab s = Cut(n0_, periodic_, r, size_, 1);
      counts[r] = s.end - s.begin;
      displs[r] = s.begin;
    }
    std::vector<float> all(rank_ == 0 ? static_cast<size_t>(n0_) * layer_ : 0);
    MPI_Gatherv(local.data() + static_cast<size_t>(slab_.before) * layer_, slab_.end - slab_.begin,
                layer_type_, all.data(), counts.data(), displs.data(), layer_type_, 0,
                MPI_COMM_WORLD);
    return all;
  }

 private:
  int rank_, size_;
  Slab slab_;
  int n0_;
  bool periodic_;
  int64_t layer_;
  int left_ = MPI_PROC_NULL, right_ = MPI_PROC_NULL;
  MPI_Datatype layer_type_;
  mutable std::vector<float> send_, recv_;
};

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
  if (!problem.parts.empty()) {
    // Each part over every rank in turn. Rank 0's word on an interrupted part ends the
    // composite on every rank alike (a rank alone would wait for the next part forever).
    int rank = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &rank);
    return SolveComposite(problem, control, resume, rank == 0,
                          [](const Problem& part, const SolveControl& each,
                             const Kernel* from) -> absl::StatusOr<std::optional<Kernel>> {
                            absl::StatusOr<std::optional<Kernel>> k =
                                SolveDistributed(part, each, from);
                            if (!k.ok()) return k;
                            int interrupted = k->has_value() && !(*k)->complete ? 1 : 0;
                            MPI_Bcast(&interrupted, 1, MPI_INT, 0, MPI_COMM_WORLD);
                            if (interrupted && !k->has_value()) {
                              Kernel marker;  // this rank's sign to stop; rank 0 holds the iterate
                              marker.complete = false;
                              return std::optional<Kernel>(std::move(marker));
                            }
                            return k;
                          });
  }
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
  const int depth = GhostLayers(problem);
  // Ghost layers come from the next rank alone: every rank owns at least `depth` layers.
  if (static_cast<int64_t>(n0) / size < depth) {
    return absl::InvalidArgumentError(absl::StrCat(
        "mpi: axis 0 ('", cut_axis.name, "') has ", n0, " nodes; ", size, " ranks with ", depth,
        " ghost layers per cut need at least ", static_cast<int64_t>(depth) * size,
        " (fewer ranks, or more nodes on axis 0)"));
  }
  const Slab slab = Cut(n0, periodic, rank, size, depth);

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
  sub.subdomain.whole_grid = &whole;
  sub.subdomain.first_layer = slab.first;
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

  MpiCollective collective(rank, size, slab, n0, periodic, layer);
  absl::StatusOr<std::optional<Kernel>> k = RunSolveLoop(
      problem, **made, collective, control, resume, start,
      absl::StrCat("; MPI: ", size, " ranks, axis ", cut_axis.name, " cut into slabs of ~",
                   n0 / size, " layers, ", depth, " ghost layers per cut (rank 0's scheme shown)"));
  return k;
}

}  // namespace viab::mpi
