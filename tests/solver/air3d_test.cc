// The air3D game (Mitchell, Bayen, Tomlin, IEEE TAC 50(7), 2005; the toolboxLS example
// air3D.m): two aircraft at 5 m/s with turn rates |a|, |b| <= 1 rad/s, capture radius 5 m,
// horizon T = 2.8 s, grid [-6, 20] x [-10, 10] x [0, 2 pi). V_T > 0 is the capture set: the
// states from which the pursuer can force the distance below 5 m within T.
//
// Ground truth that does not come from the grid (docs/validation.md, "air3D"):
// - playing the game, integrated by RK4 off the grid: from states the kernel calls
//   captured, the pursuer's feedback (13) captures every evader tried; from states it calls
//   safe, the evader's feedback (12) escapes every pursuer tried;
// - closed-form bounds on V_T (the evader flying straight; the pursuer holding its turn
//   rate against the box that holds every evader path);
// - the mirror symmetry (x, y, psi) -> (x, -y, -psi) of the game;
// and, about the numerics: the reference and fast implementations agreeing at the same
// horizon, the capture set converging under grid refinement, and the bang-bang candidate
// sets {-1, 1} giving the kernel of {-1, 0, 1}.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_format.h"
#include "gtest/gtest.h"
#include "solver/feedback.h"
#include "solver/kernel.h"
#include "solver/scheme.h"
#include "solver/solver.h"
#include "tests/solver/test_specs.h"

namespace viab {
namespace {

using testing::MustBuild;

constexpr double kPi = 3.14159265358979323846;
constexpr double kHorizon = 2.8;  // s (air3D.m: tMax)
constexpr double kRadius = 5.0;   // m (targetRadius)
constexpr double kSpeed = 5.0;    // m/s (velocityA = velocityB)
constexpr double kTurn = 1.0;     // rad/s (inputA = inputB)
constexpr double kXLo = -6, kXHi = 20, kYLo = -10, kYHi = 10;
constexpr double kInf = std::numeric_limits<double>::infinity();

// The toolbox's set-up on an nx x ny x npsi grid (psi nodes at k 2 pi / npsi). One thread
// unless asked: the iterates do not depend on it (Jacobi steps), the test's time does not
// suffer from a shared machine.
std::string Air3dJson(int nx, int ny, int npsi, const std::string& scheme = "FAST",
                      const std::string& candidates = "[-1, 1]", int threads = 1) {
  return absl::StrFormat(R"({
    "name": "air3d", "model": "air3d",
    "axes": [
      {"name": "x", "lower": %g, "upper": %g, "nodes": %d, "boundary": "EXTRAPOLATE"},
      {"name": "y", "lower": %g, "upper": %g, "nodes": %d, "boundary": "EXTRAPOLATE"},
      {"name": "psi", "lower": 0, "upper": %.17g, "nodes": %d, "boundary": "PERIODIC"}
    ],
    "controls": [{"name": "evader_turn_rate", "values": %s}],
    "disturbances": [{"name": "pursuer_turn_rate", "values": %s}],
    "constraint": "MODEL",
    "solver": {"scheme": "%s", "time_step": "GLOBAL_CFL", "horizon_s": %.17g, "threads": %d}
  })",
                         kXLo, kXHi, nx, kYLo, kYHi, ny, 2 * kPi, npsi, candidates, candidates,
                         scheme, kHorizon, threads);
}

// The toolbox's grid for Nx nodes along x: [Nx, ceil(Nx * 20 / 26), Nx - 1].
std::string ToolboxGridJson(int nx) { return Air3dJson(nx, (nx * 20 + 25) / 26, nx - 1); }

Kernel MustSolve(const Problem& p) {
  absl::StatusOr<Kernel> k = Solve(p);
  EXPECT_TRUE(k.ok()) << k.status();
  EXPECT_EQ(k->stats.stop_reason, StopReason::kHorizon);
  return *std::move(k);
}

using State = std::array<double, 3>;

double Value(const Kernel& k, const State& x) { return k.Value(x); }

// ---------------------------------------------------------------------------------------
// Playing the game.

// The iterates V_t of (9) at t = 0, every `every` sweeps and at the horizon: V_t > 0 is the
// set captured within t, the value a player consults with t seconds left.
struct Tube {
  std::vector<Kernel> kernels;  // kernels[i] at times[i]
  std::vector<double> times;

  // The iterate for `left` seconds to go (the first one at or beyond it).
  const Kernel& At(double left) const {
    for (size_t i = 0; i < times.size(); ++i) {
      if (times[i] >= left - 1e-9) return kernels[i];
    }
    return kernels.back();
  }
};

Tube SolveTube(const Problem& p, int every) {
  absl::StatusOr<std::unique_ptr<Scheme>> made = MakeScheme(p);
  EXPECT_TRUE(made.ok()) << made.status();
  Scheme& scheme = **made;
  const uint64_t steps = scheme.horizon_steps();
  EXPECT_GT(steps, 0u);
  auto snapshot = [&] {
    Kernel k;
    k.model = p.model_name;
    k.grid = p.grid;
    k.controls = p.controls;
    k.disturbances = p.disturbances;
    k.values = scheme.Values();
    return k;
  };
  Tube tube;
  tube.kernels.push_back(snapshot());
  tube.times.push_back(0);
  for (uint64_t s = 1; s <= steps; ++s) {
    scheme.Sweep();
    if (s % every == 0 || s == steps) {
      tube.kernels.push_back(snapshot());
      tube.times.push_back(p.settings.horizon * s / steps);
    }
  }
  return tube;
}

// A player's turn rate from the time played and the state.
using Strategy = std::function<double(double, const State&)>;

State Rate(const State& x, double a, double b) {
  return {-kSpeed + kSpeed * std::cos(x[2]) + a * x[1], kSpeed * std::sin(x[2]) - a * x[0], b - a};
}

struct Outcome {
  bool captured = false;
  double min_gap = 0;  // min over the game of distance - R
};

// Plays the game from x0 for T: both players choose every dt from the current state (sample
// and hold), the state follows by RK4 with four sub-steps, capture is checked at each.
Outcome Play(const State& x0, const Strategy& evader, const Strategy& pursuer) {
  constexpr double dt = 0.01;
  constexpr int sub = 4;
  constexpr double h = dt / sub;
  State x = x0;
  Outcome out;
  out.min_gap = std::hypot(x[0], x[1]) - kRadius;
  const int steps = static_cast<int>(std::lround(kHorizon / dt));
  for (int n = 0; n < steps && !out.captured; ++n) {
    const double a = std::clamp(evader(n * dt, x), -kTurn, kTurn);
    const double b = std::clamp(pursuer(n * dt, x), -kTurn, kTurn);
    for (int s = 0; s < sub; ++s) {
      const State k1 = Rate(x, a, b);
      State y;
      for (int i = 0; i < 3; ++i) y[i] = x[i] + 0.5 * h * k1[i];
      const State k2 = Rate(y, a, b);
      for (int i = 0; i < 3; ++i) y[i] = x[i] + 0.5 * h * k2[i];
      const State k3 = Rate(y, a, b);
      for (int i = 0; i < 3; ++i) y[i] = x[i] + h * k3[i];
      const State k4 = Rate(y, a, b);
      for (int i = 0; i < 3; ++i) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
      out.min_gap = std::min(out.min_gap, std::hypot(x[0], x[1]) - kRadius);
      if (out.min_gap <= 0) {
        out.captured = true;
        break;
      }
    }
  }
  return out;
}

// u* of (12) / v* of (13) from the iterate for the time left.
Strategy Feedback(const Tube& tube, const Dynamics& model, bool evader) {
  constexpr double tau = 0.05;  // s: about the time to cross a cell at 10 m/s
  return [&tube, &model, evader](double t, const State& x) {
    absl::StatusOr<FeedbackResult> r = ComputeFeedback(tube.At(kHorizon - t), model, x, tau);
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok()) return 0.0;
    return evader ? r->u[0] : r->v[0];
  };
}
Strategy Constant(double rate) {
  return [rate](double, const State&) { return rate; };
}
Strategy SwitchAt(double t_switch, double first) {
  return [=](double t, const State&) { return t < t_switch ? first : -first; };
}
// Bang-bang with switching times 0.2 .. 0.7 s apart, drawn once from the seed.
Strategy RandomBangBang(uint32_t seed) {
  std::mt19937 gen(seed);
  std::vector<double> switches;
  for (double t = 0; t < kHorizon;) {
    t += 0.2 + 0.5 * (gen() / 4294967296.0);
    switches.push_back(t);
  }
  const double first = (gen() & 1) ? kTurn : -kTurn;
  return [switches, first](double t, const State&) {
    const auto n = std::upper_bound(switches.begin(), switches.end(), t) - switches.begin();
    return n % 2 == 0 ? first : -first;
  };
}
// Pure pursuit: the pursuer turns towards the line of sight (-x, -y), its heading being
// (cos psi, sin psi) in the evader's frame.
Strategy PurePursuit() {
  return [](double, const State& x) {
    const double cross = x[0] * std::sin(x[2]) - x[1] * std::cos(x[2]);
    return cross > 0 ? kTurn : (cross < 0 ? -kTurn : 0.0);
  };
}
// The evader turning away from the pursuer's side.
Strategy TurnAway() {
  return [](double, const State& x) { return x[1] > 0 ? -kTurn : kTurn; };
}

struct Players {
  // [0] is the kernel's feedback, the rest the opponents it is tried against.
  std::vector<Strategy> evaders, pursuers;
};

Players MakePlayers(const Tube& tube, const Dynamics& model) {
  Players pl;
  pl.evaders = {Feedback(tube, model, true),
                Constant(0),
                Constant(kTurn),
                Constant(-kTurn),
                SwitchAt(kHorizon / 2, kTurn),
                SwitchAt(kHorizon / 2, -kTurn),
                TurnAway(),
                RandomBangBang(1),
                RandomBangBang(2)};
  pl.pursuers = {Feedback(tube, model, false),
                 Constant(0),
                 Constant(kTurn),
                 Constant(-kTurn),
                 SwitchAt(kHorizon / 2, kTurn),
                 SwitchAt(kHorizon / 2, -kTurn),
                 PurePursuit(),
                 RandomBangBang(3),
                 RandomBangBang(4)};
  return pl;
}

struct PlayCheck {
  int states = 0;
  int failures = 0;  // states where some opponent beat the kernel's feedback
};

// States with lo < V_T < hi. claim_captured: the pursuer playing v* must capture every
// evader; else the evader playing u* must escape every pursuer.
PlayCheck CheckClaims(const std::vector<State>& xs, const Kernel& k, const Players& pl,
                      bool claim_captured, double lo, double hi) {
  PlayCheck c;
  for (const State& x : xs) {
    const double v = Value(k, x);
    if (!(v > lo && v < hi)) continue;
    ++c.states;
    bool held = true;
    if (claim_captured) {
      for (size_t i = 0; i < pl.evaders.size() && held; ++i) {
        held = Play(x, pl.evaders[i], pl.pursuers[0]).captured;
      }
    } else {
      for (size_t i = 0; i < pl.pursuers.size() && held; ++i) {
        held = !Play(x, pl.evaders[0], pl.pursuers[i]).captured;
      }
    }
    c.failures += !held;
  }
  return c;
}

// Pseudo-random states in the box (the engine's raw output, the same in every library).
std::vector<State> SampleStates(int count, uint32_t seed) {
  std::mt19937 gen(seed);
  auto unit = [&] { return gen() / 4294967296.0; };
  std::vector<State> out(count);
  for (State& x : out) {
    x[0] = kXLo + (kXHi - kXLo) * unit();
    x[1] = kYLo + (kYHi - kYLo) * unit();
    x[2] = 2 * kPi * unit();
  }
  return out;
}

TEST(Air3dTest, PlayingTheGameConfirmsCapturedAndSafeStates) {
  Problem p = MustBuild(ToolboxGridJson(51));
  const Tube tube = SolveTube(p, 5);
  const Kernel& k = tube.kernels.back();
  const Players pl = MakePlayers(tube, *p.model);
  const std::vector<State> xs = SampleStates(1500, 7);
  // One cell (h_x = 0.52 m) of V away from the boundary, on either side.
  const double margin = 0.5;
  const PlayCheck captured = CheckClaims(xs, k, pl, true, margin, kInf);
  const PlayCheck safe = CheckClaims(xs, k, pl, false, -kInf, -margin);
  // Negative controls: the same checks on the band just across the boundary, where the
  // claims are false, must fail.
  const PlayCheck wrong_captured = CheckClaims(xs, k, pl, true, -2 * margin, -margin);
  const PlayCheck wrong_safe = CheckClaims(xs, k, pl, false, margin, 2 * margin);
  std::printf(
      "air3d 51 x 40 x 50, %zu iterates: V > %.1f: %d states, %d not captured by v*; "
      "V < -%.1f: %d states, %d caught despite u*; controls: %d / %d and %d / %d fail\n",
      tube.kernels.size(), margin, captured.states, captured.failures, margin, safe.states,
      safe.failures, wrong_captured.failures, wrong_captured.states, wrong_safe.failures,
      wrong_safe.states);
  EXPECT_GE(captured.states, 250);
  EXPECT_GE(safe.states, 800);
  EXPECT_EQ(captured.failures, 0);
  EXPECT_EQ(safe.failures, 0);
  EXPECT_GE(wrong_captured.states, 50);
  EXPECT_GE(wrong_safe.states, 50);
  EXPECT_GE(wrong_captured.failures, 0.9 * wrong_captured.states);
  EXPECT_GE(wrong_safe.failures, 0.9 * wrong_safe.states);
}

// ---------------------------------------------------------------------------------------
// Closed-form bounds.

// Upper bound, the evader flying straight: in the evader's initial frame the pursuer is
// within v t of its start (x, y) and the evader at (v t, 0), so their distance is at least
// |(x - v t, y)| - v t, which does not increase with t, whatever the pursuer does:
//   V_T(x, y, psi) <= R + v T - |(x - v T, y)|  for every psi.
double UpperBound(const State& x) {
  return kRadius + kSpeed * kHorizon - std::hypot(x[0] - kSpeed * kHorizon, x[1]);
}

// Lower bound, the pursuer holding a turn rate b in {-1, 0, 1}: for t <= pi / w every evader
// path has x_E(t) in [r sin(w t), v t] and |y_E(t)| <= r (1 - cos(w t)) up to a quarter
// turn, r + v (t - pi / (2 w)) beyond it (r = v / w = 5 m), so the pursuer's distance to the
// evader is at most its distance to the farthest corner of that box:
//   V_T >= max over b and t in [0, T] of R - max_corner |P_b(t) - corner(t)|.
double LowerBound(const State& x) {
  constexpr int kSteps = 280;  // any set of times gives a valid bound
  const double r = kSpeed / kTurn;
  double best = -kInf;
  for (double b : {-kTurn, 0.0, kTurn}) {
    for (int n = 0; n <= kSteps; ++n) {
      const double t = kHorizon * n / kSteps;
      double px = x[0] + kSpeed * t * std::cos(x[2]), py = x[1] + kSpeed * t * std::sin(x[2]);
      if (b != 0) {
        const double rb = kSpeed / b;  // signed turn radius
        px = x[0] + rb * (std::sin(x[2] + b * t) - std::sin(x[2]));
        py = x[1] - rb * (std::cos(x[2] + b * t) - std::cos(x[2]));
      }
      const double wt = kTurn * t;
      const double y_max =
          wt <= kPi / 2 ? r * (1 - std::cos(wt)) : r + kSpeed * (t - kPi / (2 * kTurn));
      double far = 0;
      for (double cx : {r * std::sin(wt), kSpeed * t}) {
        for (double cy : {-y_max, y_max}) far = std::max(far, std::hypot(px - cx, py - cy));
      }
      best = std::max(best, kRadius - far);
    }
  }
  return best;
}

TEST(Air3dTest, ValueLiesBetweenClosedFormBounds) {
  Kernel k = MustSolve(MustBuild(ToolboxGridJson(51)));
  // Within 2 m of the x/y ends the extrapolated boundary (air3D.m's too) lets V exceed the
  // upper bound (by up to 1.1 m at the corners): the box is a window, not the game.
  const double inner = 2.0;
  double above = -kInf, below = -kInf;
  int64_t escape_nodes = 0, escape_captured = 0, capture_nodes = 0, capture_safe = 0;
  double capture_safe_worst = 0;  // largest L at a node called safe
  std::vector<double> c(3);
  for (int64_t n = 0; n < k.grid.size(); ++n) {
    k.grid.Coordinates(n, absl::MakeSpan(c));
    const State x = {c[0], c[1], c[2]};
    const double v = k.values[n];
    const double u = UpperBound(x);
    const double edge = std::min({x[0] - kXLo, kXHi - x[0], x[1] - kYLo, kYHi - x[1]});
    if (edge >= inner) above = std::max(above, v - u);
    if (u < 0) {
      ++escape_nodes;
      escape_captured += v > 0;
    }
    if (n % 5 == 0) {
      const double l = LowerBound(x);
      below = std::max(below, l - v);
      if (l > 0) {
        ++capture_nodes;
        if (v <= 0) {
          ++capture_safe;
          capture_safe_worst = std::max(capture_safe_worst, l);
        }
      }
    }
  }
  std::printf(
      "air3d 51 x 40 x 50: max(V - U) %.4f (>= %.0f m inside), max(L - V) %.4f; U < 0 at %lld "
      "nodes, %lld called captured; L > 0 at %lld nodes, %lld called safe (L <= %.3f there)\n",
      above, inner, below, static_cast<long long>(escape_nodes),
      static_cast<long long>(escape_captured), static_cast<long long>(capture_nodes),
      static_cast<long long>(capture_safe), capture_safe_worst);
  EXPECT_LE(above, 0.01);
  // Attained: behind the evader, inside the disk, V = g = U.
  EXPECT_GE(above, -0.05);
  // First-order smearing of the max in V: 0.87, 0.55, 0.33 m at Nx = 26, 51, 101.
  EXPECT_LE(below, 0.7);
  EXPECT_GT(escape_nodes, 5000);
  EXPECT_EQ(escape_captured, 0);
  EXPECT_GT(capture_nodes, 2000);
  // The kernel's boundary is smeared by about a cell, to either side: nodes that the lower
  // bound proves captured may be called safe, but only within one cell (h_x = 0.52 m) of
  // V = 0; the band shrinks with h (largest such L: 1.05, 0.38, 0.28, 0.18 m at h_x = 1.3,
  // 0.65, 0.33, 0.16 m).
  EXPECT_LE(capture_safe, capture_nodes / 100);
  EXPECT_LE(capture_safe_worst, 0.52);
}

// ---------------------------------------------------------------------------------------
// Symmetry and the two implementations.

// Largest |V(x, y, psi) - V(x, -y, -psi)| over the nodes: the game is symmetric under the
// mirror (a, b) -> (-a, -b), and so are the grid and the candidate sets.
double MirrorAsymmetry(const Kernel& k) {
  const int nx = k.grid.nodes(0), ny = k.grid.nodes(1), np = k.grid.nodes(2);
  double asym = 0;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      for (int l = 0; l < np; ++l) {
        const double a = k.values[k.grid.Flatten(std::vector<int>{i, j, l})];
        const double b = k.values[k.grid.Flatten(std::vector<int>{i, ny - 1 - j, (np - l) % np})];
        asym = std::max(asym, std::abs(a - b));
      }
    }
  }
  return asym;
}

TEST(Air3dTest, ReferenceAndFastAgreeAndKeepTheMirrorSymmetry) {
  // An odd number of psi nodes (the fast scheme's periodic slab axis takes three colours), the
  // fast scheme on all cores.
  Kernel ref = MustSolve(MustBuild(Air3dJson(31, 24, 29, "REFERENCE", "[-1, 1]", 1)));
  Kernel fast = MustSolve(MustBuild(Air3dJson(31, 24, 29, "FAST", "[-1, 1]", 0)));
  EXPECT_EQ(ref.stats.iterations, fast.stats.iterations);
  ASSERT_EQ(ref.values.size(), fast.values.size());
  double max_diff = 0;
  int64_t sign = 0;
  for (size_t n = 0; n < ref.values.size(); ++n) {
    max_diff = std::max(max_diff, std::abs(double(ref.values[n]) - fast.values[n]));
    sign += (ref.values[n] > 0) != (fast.values[n] > 0);
  }
  Kernel toolbox = MustSolve(MustBuild(ToolboxGridJson(51)));
  const double asym_ref = MirrorAsymmetry(ref), asym_fast = MirrorAsymmetry(fast),
               asym_toolbox = MirrorAsymmetry(toolbox);
  std::printf(
      "air3d 31 x 24 x 29, %llu steps: reference vs fast max |dV| %.3g, %lld sign changes; "
      "mirror asymmetry %.3g (reference), %.3g (fast), %.3g (fast, 51 x 40 x 50)\n",
      static_cast<unsigned long long>(ref.stats.iterations), max_diff, static_cast<long long>(sign),
      asym_ref, asym_fast, asym_toolbox);
  EXPECT_LT(max_diff, 1e-4);
  EXPECT_EQ(sign, 0);
  EXPECT_LT(asym_ref, 1e-5);
  EXPECT_LT(asym_fast, 1e-5);
  EXPECT_LT(asym_toolbox, 1e-5);
}

// ---------------------------------------------------------------------------------------
// Grid refinement and the candidate sets.

// The capture set's volume (m^2 rad) from Kernel::Value on one fixed lattice of cell
// centres, the same for every grid.
double CaptureVolume(const Kernel& k) {
  constexpr int nx = 104, ny = 80, npsi = 52;
  int64_t inside = 0;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      for (int l = 0; l < npsi; ++l) {
        const State x = {kXLo + (kXHi - kXLo) * (i + 0.5) / nx,
                         kYLo + (kYHi - kYLo) * (j + 0.5) / ny, 2 * kPi * (l + 0.5) / npsi};
        inside += Value(k, x) > 0;
      }
    }
  }
  return (kXHi - kXLo) * (kYHi - kYLo) * 2 * kPi * static_cast<double>(inside) /
         (static_cast<double>(nx) * ny * npsi);
}

// The head-on reach: the largest x on y = 0, psi = pi with V > 0 (1 cm steps).
double HeadOnTip(const Kernel& k) {
  double tip = 0;
  for (int i = 0; i <= 2000; ++i) {
    if (Value(k, {0.01 * i, 0.0, kPi}) > 0) tip = 0.01 * i;
  }
  return tip;
}

TEST(Air3dTest, CaptureSetConvergesUnderRefinement) {
  std::vector<double> volume, tip;
  // h halves each time (1.3, 0.65, 0.325 m along x; y = 0 is a node for the head-on tip).
  for (const auto& g : {std::array<int, 3>{21, 17, 20}, {41, 33, 40}, {81, 65, 80}}) {
    Kernel k = MustSolve(MustBuild(Air3dJson(g[0], g[1], g[2])));
    volume.push_back(CaptureVolume(k));
    tip.push_back(HeadOnTip(k));
    std::printf(
        "air3d %d x %d x %d: capture volume %.1f m^2 rad, head-on tip x = %.2f m, "
        "%llu steps, %.2f s\n",
        k.grid.nodes(0), k.grid.nodes(1), k.grid.nodes(2), volume.back(), tip.back(),
        static_cast<unsigned long long>(k.stats.iterations), k.stats.wall_seconds);
  }
  // Numerical diffusion shrinks the capture set; refining grows it, by less each time
  // (measured: 818.9, 863.2, 876.9 m^2 rad; tip 15.43, 16.95, 17.47 m).
  for (size_t i = 1; i < volume.size(); ++i) {
    EXPECT_GT(volume[i], volume[i - 1]);
    EXPECT_GE(tip[i], tip[i - 1]);
  }
  EXPECT_LT(volume[2] - volume[1], 0.5 * (volume[1] - volume[0]));
  EXPECT_LT(tip[2] - tip[1], 0.5 * (tip[1] - tip[0]));
  // Where they go: the 161 x 129 x 160 run gives 880.8 m^2 rad and 17.65 m
  // (docs/validation.md).
  EXPECT_NEAR(volume[2], 880.8, 0.01 * 880.8);
  EXPECT_NEAR(tip[2], 17.65, 0.3);
}

TEST(Air3dTest, BangBangCandidatesGiveTheKernelOfTheInterval) {
  // The Hamiltonian is affine in each turn rate, so the extreme rates are optimal: adding
  // a = 0 and b = 0 changes the iteration only through the upwind switch.
  Kernel two = MustSolve(MustBuild(Air3dJson(41, 32, 40, "FAST", "[-1, 1]")));
  Kernel three = MustSolve(MustBuild(Air3dJson(41, 32, 40, "FAST", "[-1, 0, 1]")));
  int64_t sign = 0;
  for (size_t n = 0; n < two.values.size(); ++n)
    sign += (two.values[n] > 0) != (three.values[n] > 0);
  const double v2 = CaptureVolume(two), v3 = CaptureVolume(three);
  std::printf(
      "air3d 41 x 32 x 40: {-1, 1} vs {-1, 0, 1}: %lld of %zu nodes change sign, "
      "volume %.1f vs %.1f\n",
      static_cast<long long>(sign), two.values.size(), v2, v3);
  EXPECT_LE(sign, static_cast<int64_t>(two.values.size() / 1000));
  EXPECT_NEAR(v2, v3, 0.005 * v2);
}

}  // namespace
}  // namespace viab
