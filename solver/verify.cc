#include "solver/verify.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <random>

#include "absl/strings/str_cat.h"
#include "solver/composite.h"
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

// The starts of one class as states: a single game's nodes (DrawNodes); a composite's, nodes of
// the product of its parts' grids (V the largest part value), uniform as well: a viable one is
// a viable node of every part drawn independently, a non-viable one a uniform product node that
// some part calls non-viable (rejection). Axes no part owns take a uniform node of the whole grid.
std::vector<std::vector<double>> DrawStarts(const Kernel& k, bool viable, int64_t count,
                                            std::mt19937_64& rng) {
  const int n = k.grid.dims();
  std::vector<std::vector<double>> out;
  if (k.composite == nullptr) {
    for (int64_t node : DrawNodes(k, viable, count, rng)) {
      out.emplace_back(n);
      k.grid.Coordinates(node, absl::MakeSpan(out.back()));
    }
    return out;
  }
  const std::vector<KernelPart>& parts = k.composite->parts;
  std::vector<bool> owned(static_cast<size_t>(n), false);
  for (const KernelPart& p : parts) {
    for (int a : p.axes) owned[a] = true;
  }
  auto unowned = [&](std::vector<double>& x) {
    for (int a = 0; a < n; ++a) {
      if (owned[a]) continue;
      const int node = std::uniform_int_distribution<int>(0, k.grid.nodes(a) - 1)(rng);
      x[a] = k.grid.coordinate(a, node);
    }
  };
  auto place = [&](const KernelPart& p, int64_t node, std::vector<double>& x) {
    std::vector<double> y(p.axes.size());
    p.kernel.grid.Coordinates(node, absl::MakeSpan(y));
    for (size_t j = 0; j < p.axes.size(); ++j) x[p.axes[j]] = y[j];
  };
  if (viable) {
    std::vector<std::vector<int64_t>> nodes;
    for (const KernelPart& p : parts) {
      nodes.push_back(DrawNodes(p.kernel, true, count, rng));
      if (nodes.back().empty()) return out;  // an empty part: an empty product
    }
    for (int64_t i = 0; i < count; ++i) {
      std::vector<double> x(n, 0.0);
      for (size_t p = 0; p < parts.size(); ++p) place(parts[p], nodes[p][i], x);
      unowned(x);
      out.push_back(std::move(x));
    }
    return out;
  }
  // Non-viable: a product node is non-viable with probability 1 - prod(fractions); none when
  // every part is viable everywhere.
  double all_viable = 1;
  for (const KernelPart& p : parts) all_viable *= p.kernel.stats.kernel_fraction;
  if (all_viable >= 1) return out;
  for (int64_t tries = 0; static_cast<int64_t>(out.size()) < count && tries < count * 10000;
       ++tries) {
    std::vector<double> x(n, 0.0);
    bool some_out = false;
    for (const KernelPart& p : parts) {
      const int64_t node = std::uniform_int_distribution<int64_t>(0, p.kernel.grid.size() - 1)(rng);
      some_out = some_out || p.kernel.values[node] > 0;
      place(p, node, x);
    }
    if (!some_out) continue;
    unowned(x);
    out.push_back(std::move(x));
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
  bool certified = kernel.stats.algorithm == AlgorithmKind::kInner;
  std::string no_certified;
  if (certified && kernel.composite != nullptr) {
    // Each part's certified command, where the composite has one (inner, one delta).
    std::vector<double> centre(static_cast<size_t>(kernel.grid.dims()));
    for (int i = 0; i < kernel.grid.dims(); ++i) {
      centre[i] = 0.5 * (kernel.grid.axis(i).lower + kernel.grid.axis(i).upper);
    }
    absl::Status s = CompositeCertified(kernel, centre).status();
    certified = s.ok();
    if (!s.ok()) no_certified = absl::StrCat("; no certified case: ", s.message());
  }
  if (certified) {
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
  v.note += no_certified;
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

  const std::vector<std::vector<double>> viable = DrawStarts(kernel, true, o.samples, rng);
  const std::vector<std::vector<double>> nonviable = DrawStarts(kernel, false, o.samples, rng);
  std::vector<std::vector<double>> starts = viable;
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
#pragma omp parallel for schedule(dynamic, 1) num_threads(v.threads)
  for (int64_t job = 0; job < jobs; ++job) {
    if (failed.load()) continue;
    const int64_t s = job / static_cast<int64_t>(cases.size());
    const Case& c = cases[job % cases.size()];
    const std::vector<double>& x = starts[s];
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
        RolloutExit e{true, exit_time[job], exit_axis[job], exit_upper[job] != 0};
        v.leaks.push_back({ci, starts[s], exit_time[job], ExitFaceName(kernel, e)});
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
