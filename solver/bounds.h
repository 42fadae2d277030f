// Bounds on the dynamics over the state box and the input ranges, for the soundness
// arguments of the outer and inner kernels: the model's declared ones, or estimates from
// sampling with a safety factor (labelled as such in the kernel file).
#ifndef VIAB_SOLVER_BOUNDS_H_
#define VIAB_SOLVER_BOUNDS_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "solver/dynamics.h"
#include "solver/grid.h"
#include "solver/sets.h"

namespace viab {

// Estimates multiply the largest sampled values by this (random samples under-estimate a
// supremum; the factor covers the gap seen on the example models, bounds_test.cc).
constexpr double kBoundsSafetyFactor = 1.25;

// The grid box and the ranges [lower, upper] of the candidate sets.
BoundsBox BoxOf(const Grid& grid, const CandidateSet& controls, const CandidateSet& disturbances);

// The seed of the estimates ResolveBounds makes (fixed: a solve is reproducible).
constexpr uint64_t kBoundsSeed = 20261217;

// The largest |f_i| and |df_i/d.| seen at `samples` random points of the box (half of the
// inputs at vertices of their boxes; a quarter of the states at the box's corners, a quarter
// on its faces), by central differences; no safety factor. A check of an estimate draws with
// another seed, or it only sees the estimate's own points again.
DynamicsBounds SampleBounds(const Dynamics& model, const BoundsBox& box, int samples = 2000,
                            uint64_t seed = kBoundsSeed);

struct ResolvedBounds {
  DynamicsBounds bounds;
  std::string source;  // "declared" | "estimated"
};

// The model's declared bounds, else SampleBounds (samples, seed) times kBoundsSafetyFactor.
ResolvedBounds ResolveBounds(const Dynamics& model, const BoundsBox& box, int samples = 2000,
                             uint64_t seed = kBoundsSeed);

// Checks a model's declared bounds against sampling: every declared entry must be at least
// the sampled one (a model's test calls this).
absl::Status CheckDeclaredBounds(const Dynamics& model, const BoundsBox& box, int samples = 2000);

}  // namespace viab

#endif  // VIAB_SOLVER_BOUNDS_H_
