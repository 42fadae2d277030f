// What a kernel is worth in closed loop (issue 25, section 3): starts sampled among the
// viable nodes and among the non-viable ones, each flown (solver/rollout.h) for a horizon
// under plain eq. (12) and, for an INNER kernel, under its certified strategy, against eq.
// (13)'s adversary, random vertex winds and each held vertex. The leak: viable starts that
// leave the box; the tightness: non-viable starts that the wind drives out.
#ifndef VIAB_SOLVER_VERIFY_H_
#define VIAB_SOLVER_VERIFY_H_

#include <cstdint>
#include <functional>
#include <optional>

#include "absl/status/statusor.h"
#include "solver/dynamics.h"
#include "solver/kernel.h"
#include "solver/problem.h"

namespace viab {

// Leaks kept per case in the file (all are counted).
constexpr int kMaxStoredLeaks = 100;

struct VerifyOptions {
  int64_t samples = 2000;  // per class
  double horizon = 100;    // s
  uint64_t seed = 1;
  double tau = 0;          // s; 0: the kernel's delta (OUTER/INNER), else 0.2 s (Table 4)
  double max_step = 0.02;  // s, RK4 (at most tau)
  int max_vertices = 8;    // held vertices flown; more candidates: a seeded sample of them
  double mean_hold = 1.0;  // s, the random winds' Exp holds
  int threads = 0;         // 0: all cores
  std::function<void(int64_t done, int64_t total)> progress;  // optional, from one thread
  // Optional, polled from every thread at each flight's decisions: true ends the run with
  // CANCELLED (a viabd job cancelled while it verifies).
  std::function<bool()> cancelled;
};

// The spec's `verify` section (ProblemSpec.verify) as options, flown with the solve's
// threads; nullopt when the spec has none. BuildProblem has checked its values.
std::optional<VerifyOptions> SpecVerifyOptions(const Problem& problem);

// The one-sided upper confidence bound (level 0.95: the rule of three at k = 0) of a binomial
// proportion with k events in n trials (Clopper-Pearson).
double ClopperPearsonUpper(int64_t k, int64_t n, double level = 0.95);

absl::StatusOr<Verification> VerifyKernel(const Kernel& kernel, const Dynamics& model,
                                          const VerifyOptions& options);

}  // namespace viab

#endif  // VIAB_SOLVER_VERIFY_H_
