// A composite kernel: a game solved as sub-games (parts; issue 25, route A). Each part is a
// kernel of its own on some of the whole game's axes (by name); the whole game's value is
// the largest of the parts' values at the state's components on their axes, so the
// composite's viable set is the product of the parts' (times the unowned axes' ranges).
// The composite Kernel keeps the whole game's model, parameters, candidates and a grid of
// its box (Feedback, slices), and holds its parts here (Kernel::composite).
#ifndef VIAB_SOLVER_COMPOSITE_H_
#define VIAB_SOLVER_COMPOSITE_H_

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "solver/kernel.h"
#include "solver/problem.h"
#include "solver/solver.h"

namespace viab {

struct KernelPart {
  Kernel kernel;          // the part's own kernel: its model, grid, values and stats
  std::vector<int> axes;  // axes[j]: the whole game's axis of the part's axis j
  // The part's dynamics, for its certified strategy (null until AttachPartModels).
  std::shared_ptr<const Dynamics> model;
};

struct CompositeParts {
  std::vector<KernelPart> parts;
};

// max over the parts of part.kernel.Value(x on the part's axes); x has the whole grid's dims.
double CompositeValue(const CompositeParts& composite, absl::Span<const double> x);

// The whole-grid axis of each of the part grid's axes, matched by name; an error names the
// part's axis that the whole game lacks.
absl::StatusOr<std::vector<int>> PartAxes(const Grid& whole, const Grid& part);

// Creates each part's model from the registry (what a composite's CERTIFIED feedback needs); a
// loader that has a registry calls it once, before the kernel is shared. No-op for one game.
absl::Status AttachPartModels(Kernel& kernel, const ModelRegistry& registry);

// INNER's certified strategy of an inner composite (its label "inner"): each part's certified
// control at x's components on its axes (CertifiedStrategy, solver/discriminating_scheme.h),
// put together by control name into the whole game's command; a whole-game control no part
// owns takes its one candidate. `reached`: the largest V over the cells the parts' commands
// reach (<= 0: certified). Every part must have the same delta (each choice is held for it),
// and its model attached; otherwise FAILED_PRECONDITION saying which.
struct CompositeCertifiedChoice {
  std::vector<double> u;
  double reached = 0;
};
absl::StatusOr<CompositeCertifiedChoice> CompositeCertified(const Kernel& kernel,
                                                            absl::Span<const double> x);

// The smallest and largest value over the kernel's nodes; a composite's over the product of
// its parts' grids (the largest of the parts' minima, the largest maximum). 0, 0 if none.
void ValueRange(const Kernel& kernel, float* lo, float* hi);

// The whole game's axes no part owns (their names), in the whole game's order.
std::vector<std::string> UnownedAxes(const Grid& whole, const std::vector<KernelPart>& parts);

// The composite's soundness and why (docs/solver.md, "Composite kernels"):
//  - inner: every part is inner, every whole-game axis is owned, each part's coupling inputs
//    (disturbances named after a whole-game state) range over at least the box of the part
//    owning that state, no part takes a whole-game state as a control, and each part's
//    disturbances named as the whole game's cover the whole game's ranges;
//  - outer: every part is outer, each coupling input is a control ranging over at least the
//    owning part's box (the whole box where no part owns it), no part takes one as a
//    disturbance, and each part's same-named controls cover the whole game's ranges and its
//    same-named disturbances lie inside them;
//  - otherwise none, with the first reason that failed.
struct CompositeLabel {
  Soundness soundness = Soundness::kNone;
  std::string note;  // "" for inner and outer
};
CompositeLabel LabelComposite(const Kernel& whole, const std::vector<KernelPart>& parts);

// The composite kernel of `problem` (a composite: problem.parts) from its parts' kernels, in
// order: the whole game's model, candidates and grid, the parts, the label above, the
// description (parts, unowned axes) and the summed work; viable share: the product of the
// parts' (each part's box taken as the whole's on its axes). Fewer kernels than parts, or an
// incomplete last one, make a checkpoint (complete false, soundness none): what a resume
// continues from.
absl::StatusOr<Kernel> MakeCompositeKernel(const Problem& problem, std::vector<Kernel> parts);

// Solves each part of a composite in turn with `solve_part` (Solve, or the MPI driver: it
// returns the kernel on the root, std::nullopt elsewhere, and a kernel with complete false
// wherever the part was interrupted), its progress tagged with the part (Progress::part;
// iteration counts the sweeps of all parts so far) and its checkpoints made composites of the
// parts done and the current iterate. `resume`: such a checkpoint (every process reads it):
// its finished parts are kept, its unfinished one continues, each checked as a part's resume
// (CheckResumable). Returns the composite on the root (incomplete if interrupted).
using SolvePartFn = std::function<absl::StatusOr<std::optional<Kernel>>(
    const Problem& part, const SolveControl&, const Kernel* resume)>;
absl::StatusOr<std::optional<Kernel>> SolveComposite(const Problem& problem,
                                                     const SolveControl& control,
                                                     const Kernel* resume, bool root,
                                                     const SolvePartFn& solve_part);

}  // namespace viab

#endif  // VIAB_SOLVER_COMPOSITE_H_
