// Tail extrapolation on maps whose fixed points are known: a linear monotone iteration
// (the regime its bound is proved in), a map that stops short of where its tail points
// (the check must undo the jump), and the kernel gate.
#include "solver/acceleration.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "gtest/gtest.h"

namespace viab {
namespace {

const GlobalReduce kSame = [](double x) { return x; };

// A random walk on a ring of n nodes with an exit: V <- P V + b, P >= 0 with row sums
// below 1 near node 0 (the exit, value 1), so V* solves (I - P) V* = b and the iterates
// from 0 rise to it slowly (a few 1e4 steps: the exit is far from most nodes).
struct Walk {
  int n;
  std::vector<double> exact;
  explicit Walk(int nodes) : n(nodes) {
    exact.assign(n, 0.0);
    std::vector<double> v(n, 0.0);
    for (int it = 0; it < 400000; ++it) v = Step(v);
    exact = v;
  }
  // A slight drift away from the exit on both sides of the ring, mostly diffusion;
  // node 0 leaks 30 % to the exit each step.
  template <typename T>
  std::vector<T> Step(const std::vector<T>& v) const {
    std::vector<T> out(n);
    for (int i = 0; i < n; ++i) {
      const T l = v[(i + n - 1) % n], r = v[(i + 1) % n];
      const double right = i < n / 2 ? 0.22 : 0.18;
      const double left = 0.4 - right;
      const double leak = i == 0 ? 0.3 : 0.0;
      const double stay = 1.0 - right - left - leak;
      out[i] = static_cast<T>(stay * v[i] + right * r + left * l + leak * 1.0);
    }
    return out;
  }
  double Error(const std::vector<float>& v) const {
    double m = 0;
    for (int i = 0; i < n; ++i) m = std::max(m, std::abs(exact[i] - v[i]));
    return m;
  }
};

TEST(TailExtrapolationTest, JumpsStayBelowTheFixedPointOfALinearMap) {
  const Walk walk(40);
  TailExtrapolation extrapolation(/*order_period=*/1, /*threads=*/1);
  std::vector<float> v(walk.n, 0.0f), plain(walk.n, 0.0f);
  int accelerated_steps = -1, plain_steps = -1;
  for (int it = 1; it <= 200000 && (accelerated_steps < 0 || plain_steps < 0); ++it) {
    if (plain_steps < 0) {
      plain = walk.Step(plain);
      if (walk.Error(plain) < 1e-2) plain_steps = it;
    }
    if (accelerated_steps < 0) {
      v = walk.Step(v);
      const bool moved = extrapolation.AfterSweep(it, absl::MakeSpan(v), 0, 1e30, kSame, kSame);
      for (int i = 0; i < walk.n; ++i) {
        ASSERT_LE(v[i], walk.exact[i] + 1e-6) << "node " << i << " after step " << it;
      }
      if (!moved && !extrapolation.unverified() && walk.Error(v) < 1e-2) accelerated_steps = it;
    }
  }
  ASSERT_GT(plain_steps, 0) << "plain error " << walk.Error(plain) << ", accelerated "
                            << walk.Error(v);
  ASSERT_GT(accelerated_steps, 0);
  EXPECT_GT(extrapolation.stats().jumps, 0u);
  EXPECT_EQ(extrapolation.stats().undone, 0u);
  std::printf("accelerated %d steps, plain %d, %llu jumps\n", accelerated_steps, plain_steps,
              static_cast<unsigned long long>(extrapolation.stats().jumps));
  EXPECT_LT(accelerated_steps * 2, plain_steps)
      << "accelerated " << accelerated_steps << ", plain " << plain_steps;
}

// Each node rises towards w geometrically but stops at s < w: the tail points beyond the
// fixed point s. A jump there leaves nodes above s, where they stop rising; the check sees
// it and puts the exact pre-jump iterate back. Retries with half the fraction fail alike
// here, and after kMaxUndone undos extrapolation stays off.
TEST(TailExtrapolationTest, AJumpPastTheFixedPointIsUndone) {
  const int n = 64;
  const float w = 1.0f, s = 0.6f;
  auto step = [&](std::vector<float>& v) {
    for (float& x : v) {
      if (x < s) x = std::min(x + 0.02f * (w - x), s);
    }
  };
  TailExtrapolation extrapolation(/*order_period=*/1, /*threads=*/1);
  std::vector<float> v(n);
  for (int i = 0; i < n; ++i) v[i] = 0.01f * static_cast<float>(i % 7);
  std::vector<float> jumped_from;
  int it = 1;
  for (; it <= 5000 && extrapolation.stats().undone < TailExtrapolation::kMaxUndone; ++it) {
    step(v);
    const std::vector<float> swept = v;
    const bool was_verifying = extrapolation.unverified();
    const uint64_t undone_before = extrapolation.stats().undone;
    const bool moved = extrapolation.AfterSweep(it, absl::MakeSpan(v), 0, 1e30, kSame, kSame);
    if (moved && !was_verifying) jumped_from = swept;  // a jump
    if (extrapolation.stats().undone > undone_before) {
      ASSERT_TRUE(moved);
      EXPECT_EQ(v, jumped_from) << "the undo restores the exact pre-jump iterate";
    }
  }
  ASSERT_EQ(extrapolation.stats().undone, TailExtrapolation::kMaxUndone) << "no jump was undone";
  EXPECT_EQ(extrapolation.stats().jumps, 0u);
  // Off from now on: the map runs plainly to its fixed point.
  for (int k = 0; k < 4000; ++k, ++it) {
    step(v);
    EXPECT_FALSE(extrapolation.AfterSweep(it, absl::MakeSpan(v), 0, 1e30, kSame, kSame));
  }
  for (float x : v) EXPECT_NEAR(x, s, 1e-6);
}

TEST(TailExtrapolationTest, NoJumpWhileTheKernelChanges) {
  const Walk walk(40);
  TailExtrapolation extrapolation(/*order_period=*/1, /*threads=*/1);
  std::vector<float> v(walk.n, 0.0f);
  for (int it = 1; it <= 4000; ++it) {
    v = walk.Step(v);
    // A kernel count that changes every sweep, as while nodes still leave the kernel.
    EXPECT_FALSE(extrapolation.AfterSweep(it, absl::MakeSpan(v), it, 1e30, kSame, kSame));
  }
  EXPECT_EQ(extrapolation.stats().jumps, 0u);
}

}  // namespace
}  // namespace viab
