#include "solver/verify.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <random>

#include "absl/strings/str_cat.h"
#include "solver/rollout.h"
#include "solver/scheme.h"

namespace viab {
namespace {

// P(X <= k) for X ~ Binomial(n, p), by its terms in logs.
double BinomialCdf(int64_t k, int64_t n, double p) {
  if (p <= 0) return 1;
  if (p >= 1) return k >= n ? 1 : 0;
  const double lp = std::log(p), lq = std::log1p(-p);
  double sum = 0;
  for (int64_t i = 0; i <= k; ++i) {
    const double lc = std::lgamma(n + 1.0) - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0);
    sum += std::exp(lc + i * lp + (n - i) * lq);
  }
  return std::min(1.0, sum);
}

// Starts drawn uniformly, with replacement, among the nodes of one class: sorted ranks
// mapped in one pass over the values (no list of the class' nodes).
std::vector<int64_t> DrawNodes(const Kernel& k, bool viable, int64_t count, std::mt19937_64& rng) {
  int64_t members = 0;
  for (float v : k.values) members += (v <= 0) == viable;
  std::vector<int64_t> out;
  if (members == 0 || count <= 0) return out;
  std::uniform_int_distribution<int64_t> pick(0, members - 1);
  std::vector<int64_t> ranks(count);
  for (int64_t& r : ranks) r = pick(rng);
  std::vector<int64_t> order(count);
  for (int64_t i = 0; i < count; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int64_t a, int64_t b) { return ranks[a] < ranks[b]; });
  out.assign(count, 0);
  int64_t rank = -1, next = 0;
  for (int64_t node = 0; node < k.grid.size() && next < count; ++node) {
    if ((k.values[node] <= 0) != viable) continue;
    ++rank;
    while (next < count && ranks[order[next]] == rank) out[order[next++]] = node;
  }
  return out;
}

}  // namespace

double ClopperPearsonUpper(int64_t k, int64_t n, double level) {
  if (n <= 0) return 1;
  if (k >= n) return 1;
  // The p at which P(X <= k) = 1 - level, by bisection (the CDF falls in p).
  double lo = static_cast<double>(k) / n, hi = 1;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (BinomialCdf(k, n, mid) > 1 - level ? lo : hi) = mid;
  }
  return hi;
}

std::optional<VerifyOptions> SpecVerifyOptions(const Problem& problem) {
  if (!problem.spec.has_verify()) return std::nullopt;
  const v1::VerifySpec& spec = problem.spec.verify();
  VerifyOptions o;
  o.samples = static_cast<int64_t>(spec.samples());
  if (spec.horizon_s() > 0) o.horizon = spec.horizon_s();
  if (spec.seed() != 0) o.seed = spec.seed();
  o.threads = problem.settings.threads;
  return o;
}

absl::StatusOr<Verification> VerifyKernel(const Kernel& kernel, const Dynamics& model,
                                          const VerifyOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  // Its starts are drawn among the grid's nodes by value: a composite has no such grid.
  if (kernel.composite != nullptr) {
    return absl::UnimplementedError(
        "verify: a composite kernel (parts) is not verified yet: verify each part's own "
        "kernel, or fly it with Rollout");
  }
  if (o.samples <= 0 || o.samples > 10'000'000) {
    return absl::InvalidArgumentError(
        absl::StrCat("samples: must be in [1, 10000000], got ", o.samples));
  }
  if (!(o.horizon > 0) || !std::isfinite(o.horizon)) {
    return absl::InvalidArgumentError(absl::StrCat("horizon: must be > 0 s, got ", o.horizon));
  }
  const bool own_delta =
      kernel.stats.algorithm != AlgorithmKind::kUpwind && kernel.stats.delta_max > 0;
  const double tau = o.tau > 0 ? o.tau : own_delta ? kernel.stats.delta_max : 0.2;
  Verification v;
  v.present = true;
  v.samples = o.samples;
  v.horizon = o.horizon;
  v.seed = o.seed;
  v.tau = tau;
  v.max_step = std::min(o.max_step, tau);
  v.threads = ResolveThreads(o.threads, int64_t{1} << 30);

  // The cases: policies x winds.
  std::vector<FeedbackPolicy> policies(1);
  if (kernel.stats.algorithm == AlgorithmKind::kInner) {
    policies.emplace_back();
    policies.back().rule = FeedbackRule::kCertified;
  }
  const CandidateSet& Q = kernel.disturbances;
  std::vector<int64_t> vertices(Q.size());
  for (int64_t b = 0; b < Q.size(); ++b) vertices[b] = b;
  std::mt19937_64 rng(o.seed);
  if (static_cast<int64_t>(vertices.size()) > o.max_vertices) {
    std::shuffle(vertices.begin(), vertices.end(), rng);
    vertices.resize(std::max(o.max_vertices, 0));
    std::sort(vertices.begin(), vertices.end());
    v.note = absl::StrCat("held vertices: ", vertices.size(), " of the ", Q.size(),
                          " disturbance candidate combinations, drawn with seed ", o.seed);
  } else {
    v.note = absl::StrCat("held vertices: all ", Q.size(), " disturbance candidate combinations");
  }
  std::vector<WindStrategy> winds = {{WindKind::kAdversary}, {WindKind::kRandomVertices}};
  for (int64_t b : vertices) winds.push_back({WindKind::kHeldVertex, b});
  struct Case {
    size_t policy, wind;
  };
  std::vector<Case> cases;
  for (size_t p = 0; p < policies.size(); ++p) {
    for (size_t w = 0; w < winds.size(); ++w) {
      cases.push_back({p, w});
      VerifyCase c;
      c.policy = FeedbackRuleName(policies[p].rule);
      c.wind = winds[w].kind == WindKind::kHeldVertex ? absl::StrCat("vertex ", winds[w].vertex)
                                                      : WindKindName(winds[w].kind);
      v.cases.push_back(c);
    }
  }

  const std::vector<int64_t> viable = DrawNodes(kernel, true, o.samples, rng);
  const std::vector<int64_t> nonviable = DrawNodes(kernel, false, o.samples, rng);
  std::vector<int64_t> starts = viable;
  starts.insert(starts.end(), nonviable.begin(), nonviable.end());
  const int64_t num_viable = static_cast<int64_t>(viable.size());
  const int64_t jobs = static_cast<int64_t>(starts.size() * cases.size());
  // One result per flight: exit time (< 0: stayed) and face.
  std::vector<double> exit_time(jobs, -1);
  std::vector<int> exit_axis(jobs, -1);
  std::vector<char> exit_upper(jobs, 0);
  std::atomic<int64_t> done{0}, decisions{0}, steps{0};
  std::atomic<bool> failed{false};
  absl::Status error;
  const int n = kernel.grid.dims();
#pragma omp parallel for schedule(dynamic, 1) num_threads(v.threads)
  for (int64_t job = 0; job < jobs; ++job) {
    if (failed.load()) continue;
    const int64_t s = job / static_cast<int64_t>(cases.size());
    const Case& c = cases[job % cases.size()];
    std::vector<double> x(n);
    kernel.grid.Coordinates(starts[s], absl::MakeSpan(x));
    RolloutOptions ro;
    ro.horizon = o.horizon;
    ro.tau = tau;
    ro.max_step = v.max_step;
    ro.policy = policies[c.policy];
    ro.wind = winds[c.wind];
    ro.wind.mean_hold = o.mean_hold;
    ro.wind.seed = o.seed * 1000003u + static_cast<uint64_t>(job);
    ro.record = false;
    ro.cancelled = o.cancelled;
    absl::StatusOr<Rollout> r = Fly(kernel, model, x, ro);
    if (!r.ok()) {
#pragma omp critical
      if (!failed.exchange(true)) error = r.status();
      continue;
    }
    decisions += r->decisions;
    steps += r->steps;
    if (r->exit.left) {
      exit_time[job] = r->exit.time;
      exit_axis[job] = r->exit.axis;
      exit_upper[job] = r->exit.upper;
    }
    const int64_t d = ++done;
    if (o.progress && (d % 64 == 0 || d == jobs)) {
#pragma omp critical
      o.progress(d, jobs);
    }
  }
  if (failed.load()) return error;
  v.flights = jobs;
  v.decisions = decisions.load();
  v.steps = steps.load();

  std::vector<double> x(n);
  for (int64_t job = 0; job < jobs; ++job) {
    const int64_t s = job / static_cast<int64_t>(cases.size());
    const int ci = static_cast<int>(job % cases.size());
    VerifyCase& c = v.cases[ci];
    const bool left = exit_time[job] >= 0;
    if (s < num_viable) {
      ++c.viable_starts;
      if (!left) continue;
      if (c.leaks == 0 || exit_time[job] < c.first_leak_s) c.first_leak_s = exit_time[job];
      if (c.leaks < kMaxStoredLeaks) {
        kernel.grid.Coordinates(starts[s], absl::MakeSpan(x));
        RolloutExit e{true, exit_time[job], exit_axis[job], exit_upper[job] != 0};
        v.leaks.push_back({ci, x, exit_time[job], ExitFaceName(kernel, e)});
      }
      ++c.leaks;
    } else {
      ++c.nonviable_starts;
      c.driven_out += left;
    }
  }
  for (VerifyCase& c : v.cases) c.leak_upper95 = ClopperPearsonUpper(c.leaks, c.viable_starts);
  if (viable.empty()) v.note += "; no viable node: no leak to measure";
  if (nonviable.empty()) v.note += "; no non-viable node: no tightness to measure";
  v.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return v;
}

}  // namespace viab
