#include "solver/acceleration.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace viab {
namespace {

// A float's spacing near x, and the smallest rise a check can tell from rounding.
inline float Ulp(float x) { return std::max(std::fabs(x), 1e-3f) * 1.2e-7f; }
constexpr float kUlpsResolved = 16;
// A ratio of rises is only as good as their rounding: each sweep's increment to V is
// rounded to V's spacing, so a window's rise is known to a few ulps. Rises of fewer ulps
// than this are left out of rho (with 16 they were: rho fell to ratios like 11/17).
constexpr float kRatioUlps = 256;

// Jumps shorter than this (in windows of rise) are not worth a check window.
constexpr double kMinFactor = 0.25;
// rho close to 1 would ask for an unbounded jump; beyond this the bound is not trusted.
constexpr double kMaxFactor = 1000;

}  // namespace

TailExtrapolation::TailExtrapolation(uint64_t order_period, int threads)
    : window_(std::max<uint64_t>(order_period, 1) *
              ((kWindowSweeps + std::max<uint64_t>(order_period, 1) - 1) /
               std::max<uint64_t>(order_period, 1))),
      threads_(std::max(threads, 1)) {}

float TailExtrapolation::RiseFloor() const {
  return static_cast<float>(std::max(rise_max_ * 1e-3, 1e-6));
}

bool TailExtrapolation::AfterSweep(uint64_t sweep, absl::Span<float> v, int64_t kernel_nodes,
                                   double value_bound, const GlobalReduce& global_min,
                                   const GlobalReduce& global_max) {
  if (!enabled_) return false;
  kernel_changed_ = kernel_changed_ || (last_kernel_ >= 0 && kernel_nodes != last_kernel_);
  last_kernel_ = kernel_nodes;
  if (sweep == 0 || sweep % window_ != 0) return false;
  const int64_t n = static_cast<int64_t>(v.size());
  if (start_.empty()) {
    start_.assign(v.begin(), v.end());
    rise_.assign(v.size(), 0.0f);
    windows_ = 0;
    kernel_changed_ = kernel_changed_before_ = false;
    return false;
  }
  ++windows_;
  const float floor = RiseFloor();

  if (verifying_) {
    // The jump's check: every node that rose before it rises on, as the linear regime says.
    const float expect = static_cast<float>(kCheckSlack * jump_rho_ * (1.0 - jump_theta_));
    int64_t stopped = 0;
#pragma omp parallel for num_threads(threads_) reduction(+ : stopped)
    for (int64_t i = 0; i < n; ++i) {
      const float need = expect * rise_[i];
      if (rise_[i] > floor && need >= kUlpsResolved * Ulp(v[i])) {
        stopped += (v[i] - start_[i]) < need;
      }
    }
    verifying_ = false;
    if (global_max(static_cast<double>(stopped)) > 0) {
      // Back to the exact pre-jump iterate; its window's rise (rise_) is still the last
      // one measured, so the next ratio needs one window.
      std::memcpy(v.data(), before_jump_.data(), sizeof(float) * n);
      ++stats_.undone;
      theta_ *= 0.5;
      if (stats_.undone >= kMaxUndone) {
        enabled_ = false;
        start_ = {};
        rise_ = {};
        before_jump_ = {};
        return true;
      }
      start_.assign(v.begin(), v.end());
      windows_ = 1;
      kernel_changed_ = false;
      return true;
    }
    ++stats_.jumps;
    stats_.rise_windows += jump_rho_ * jump_theta_ / (1.0 - jump_rho_);
    windows_ = 1;  // the check window's rise is the next ratio's denominator
  }

  double rho = 2.0;
  if (windows_ >= 2) {
#pragma omp parallel for num_threads(threads_) reduction(min : rho)
    for (int64_t i = 0; i < n; ++i) {
      if (rise_[i] > floor && rise_[i] >= kRatioUlps * Ulp(v[i])) {
        rho = std::min(rho, static_cast<double>((v[i] - start_[i]) / rise_[i]));
      }
    }
    rho = global_min(rho);
  }
  double factor = rho > 0 && rho < 1 ? theta_ * rho / (1.0 - rho) : 0.0;
  const bool jump = windows_ >= 2 && !kernel_changed_ && !kernel_changed_before_ &&
                    factor >= kMinFactor && factor <= kMaxFactor;
  if (!jump) factor = 0;
  if (jump) {
    before_jump_.resize(v.size());
    std::memcpy(before_jump_.data(), v.data(), sizeof(float) * n);
  }
  const float f = static_cast<float>(factor);
  // The bound catches what the linear argument misses: on the paper's grid, where V* = 1
  // everywhere, jumps without it left 0.8 % of the nodes up to 3.3e-5 above 1, nodes
  // whose rises were too small for the check to see them stop.
  const float bound = static_cast<float>(std::min(value_bound, 3.0e38));
  double rise_max = 0;
#pragma omp parallel for num_threads(threads_) reduction(max : rise_max)
  for (int64_t i = 0; i < n; ++i) {
    const float d = v[i] - start_[i];
    v[i] = std::min(v[i] + f * d, std::max(bound, v[i]));
    start_[i] = v[i];
    rise_[i] = d;
    rise_max = std::max(rise_max, static_cast<double>(d));
  }
  rise_max_ = global_max(rise_max);
  kernel_changed_before_ = kernel_changed_;
  kernel_changed_ = false;
  if (jump) {
    verifying_ = true;
    jump_rho_ = rho;
    jump_theta_ = theta_;
    windows_ = 0;
  }
  return jump;
}

bool TailExtrapolation::UndoUnverified(absl::Span<float> v) {
  if (!verifying_) return false;
  std::memcpy(v.data(), before_jump_.data(), sizeof(float) * v.size());
  verifying_ = false;
  start_.assign(v.begin(), v.end());
  windows_ = 0;
  return true;
}

}  // namespace viab
