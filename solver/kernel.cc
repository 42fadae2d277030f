#include "solver/kernel.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "solver/composite.h"
#include "solver/cpu_dispatch.h"

namespace viab {

void WithholdUnfinishedClaim(SolveStats& stats) {
  if (stats.soundness == Soundness::kNone || stats.stop_reason == StopReason::kFixedPoint) return;
  stats.soundness_note =
      absl::StrCat("not a fixed point (stopped: ", StopReasonName(stats.stop_reason), " after ",
                   stats.iterations, " sweeps): a ", SoundnessName(stats.soundness),
                   " claim needs the exact fixed point; resume the solve to reach it");
  stats.soundness = Soundness::kNone;
}

// Dispatched (cpu_dispatch.h): the corner gather and the contraction are its vector loops, and
// every query of a flight's feedback runs through here.
VIAB_CPU_CLONES double Kernel::Value(absl::Span<const double> x) const {
  if (composite != nullptr) return CompositeValue(*composite, x);
  const int n = grid.dims();
  int64_t base = 0;
  double weight[kMaxStates];
  int64_t step[kMaxStates];
  double outside = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const GridAxis& a = grid.axis(i);
    const int nodes = a.nodes;
    double t = (x[i] - a.lower) / grid.spacing(i);
    int64_t k;
    if (a.boundary == Boundary::kPeriodic) {
      t = std::fmod(t, static_cast<double>(nodes));
      if (t < 0) t += nodes;
      k = std::min<int64_t>(static_cast<int64_t>(t), nodes - 1);
      weight[i] = t - k;
      step[i] = (k == nodes - 1 ? -(nodes - 1) : 1) * grid.stride(i);
    } else {
      if (t < 0 || t > nodes - 1) {
        if (a.boundary == Boundary::kNotViable) {
          const double half = 0.5 * (a.upper - a.lower);
          outside = std::max(outside, std::abs(x[i] - (a.lower + half)) / half - 1.0);
        }
        t = std::clamp(t, 0.0, static_cast<double>(nodes - 1));
      }
      k = std::min<int64_t>(static_cast<int64_t>(t), nodes - 2);
      weight[i] = t - k;
      step[i] = grid.stride(i);
    }
    base += k * grid.stride(i);
  }
  // Gather the 2^n corners, then contract one axis at a time (last axis first).
  double corner[1 << kMaxStates];
  int64_t offset[1 << kMaxStates];
  offset[0] = base;
  int count = 1;
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < count; ++c) offset[count + c] = offset[c] + step[i];
    count *= 2;
  }
  for (int c = 0; c < count; ++c) corner[c] = values[offset[c]];
  for (int i = n - 1; i >= 0; --i) {
    count /= 2;
    const double w = weight[i];
    for (int c = 0; c < count; ++c) corner[c] += w * (corner[count + c] - corner[c]);
  }
  return std::max(corner[0], outside);
}

}  // namespace viab
