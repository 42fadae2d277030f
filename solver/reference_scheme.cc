// The reference implementation: double precision, Jacobi iteration, eqs. (9)-(11) as
// written, the min over all of P and the max over all of Q at every node and every
// iteration, the model evaluated afresh each time. Slow on purpose; it is what the fast
// scheme is tested against.
#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "solver/discriminating_scheme.h"
#include "solver/finite_differences.h"
#include "solver/scheme.h"
#include "solver/time_stepping.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace viab {
namespace {

class ReferenceScheme : public Scheme {
 public:
  ReferenceScheme(const Problem& p, int threads) : p_(p), threads_(threads) {}

  absl::Status Init(const std::vector<float>* initial) {
    const Grid& grid = p_.grid;
    const int64_t size = grid.size();
    const int n = grid.dims();
    ConstraintFunction g_fn(grid, p_.model_constraint ? p_.model.get() : nullptr);
    g_.resize(size);
    delta_.resize(size);
    double g_max = -std::numeric_limits<double>::infinity();
#pragma omp parallel num_threads(threads_)
    {
      std::vector<double> x(n), u(p_.controls.components()), v(p_.disturbances.components()), f(n);
#pragma omp for reduction(max : g_max)
      for (int64_t k = 0; k < size; ++k) {
        grid.Coordinates(k, absl::MakeSpan(x));
        g_[k] = g_fn(x);
        g_max = std::max(g_max, g_[k]);
        double rate = 0;
        for (int64_t a = 0; a < p_.controls.size(); ++a) {
          p_.controls.Combination(a, absl::MakeSpan(u));
          for (int64_t b = 0; b < p_.disturbances.size(); ++b) {
            p_.disturbances.Combination(b, absl::MakeSpan(v));
            p_.model->Evaluate(x, u, v, absl::MakeSpan(f));
            double r = 0;
            for (int i = 0; i < n; ++i) r += std::abs(f[i]) / grid.spacing(i);
            rate = std::max(rate, r);
          }
        }
        delta_[k] = LocalStableStep(rate);
      }
    }
    g_max = p_.subdomain.Max(g_max);
    exit_ = ExitValues(grid, g_max);
    const double min_step = p_.subdomain.Min(*std::min_element(delta_.begin(), delta_.end()));
    // LOCAL_SOLVE: the reference stays eq. (9) literally, with LOCAL_CFL's steps (the same
    // fixed point), so that it can check the fast scheme's local solves.
    if (p_.settings.time_step != TimeStepKind::kLocalCfl &&
        p_.settings.time_step != TimeStepKind::kLocalSolve) {
      ASSIGN_OR_RETURN(const UniformStep step, ChooseUniformStep(p_.settings, min_step));
      std::fill(delta_.begin(), delta_.end(), step.delta);
      horizon_steps_ = step.steps;
    }
    if (initial != nullptr) {
      if (static_cast<int64_t>(initial->size()) != size) {
        return absl::InvalidArgumentError("resume: checkpoint has a different number of nodes");
      }
      v_.assign(initial->begin(), initial->end());
      for (int64_t k = 0; k < size; ++k) v_[k] = std::max(v_[k], g_[k]);
    } else {
      v_ = g_;
    }
    next_.resize(size);
    return absl::OkStatus();
  }

  SweepStats Sweep() override {
    const Grid& grid = p_.grid;
    const int n = grid.dims();
    const int64_t size = grid.size();
    double residual = 0;
    int64_t kernel = 0, left = 0;
    // Ghost layers (a distributed solve) are copied, not updated.
    const int64_t first = p_.subdomain.ghosts_before * grid.stride(0);
    const int64_t last = size - p_.subdomain.ghosts_after * grid.stride(0);
#pragma omp parallel num_threads(threads_)
    {
      std::vector<int> idx(n);
      std::vector<double> x(n), u(p_.controls.components()), v(p_.disturbances.components()), f(n),
          pr(n), pl(n);
#pragma omp for reduction(max : residual) reduction(+ : kernel, left)
      for (int64_t k = 0; k < size; ++k) {
        if (k < first || k >= last) {
          next_[k] = v_[k];
          continue;
        }
        grid.Unflatten(k, absl::MakeSpan(idx));
        grid.Coordinates(k, absl::MakeSpan(x));
        const double vk = v_[k];
        for (int i = 0; i < n; ++i) {
          pr[i] = (Neighbour(k, idx, i, +1) - vk) / grid.spacing(i);
          pl[i] = (vk - Neighbour(k, idx, i, -1)) / grid.spacing(i);
        }
        double best = std::numeric_limits<double>::infinity();
        for (int64_t a = 0; a < p_.controls.size(); ++a) {
          p_.controls.Combination(a, absl::MakeSpan(u));
          double worst = -std::numeric_limits<double>::infinity();
          for (int64_t b = 0; b < p_.disturbances.size(); ++b) {
            p_.disturbances.Combination(b, absl::MakeSpan(v));
            p_.model->Evaluate(x, u, v, absl::MakeSpan(f));
            double sum = 0;
            for (int i = 0; i < n; ++i) {
              sum += UpwindTerm(f[i], pr[i], pl[i]);
            }
            worst = std::max(worst, sum);
          }
          best = std::min(best, worst);
        }
        const double vn = std::max(vk + delta_[k] * best, g_[k]);
        next_[k] = vn;
        residual = std::max(residual, std::abs(vn - vk) / delta_[k]);
        kernel += vn <= 0;
        left += (vk <= 0 && vn > 0);
      }
    }
    v_.swap(next_);
    return SweepStats{residual, kernel, left};
  }

  std::vector<float> Values() const override { return std::vector<float>(v_.begin(), v_.end()); }
  void ReadLayer(int k, float* out) const override {
    const int64_t n = p_.grid.stride(0), off = k * n;
    for (int64_t i = 0; i < n; ++i) out[i] = static_cast<float>(v_[off + i]);
  }
  void WriteLayer(int k, const float* in) override {
    const int64_t n = p_.grid.stride(0), off = k * n;
    for (int64_t i = 0; i < n; ++i) v_[off + i] = in[i];
  }
  double min_delta() const override { return *std::min_element(delta_.begin(), delta_.end()); }
  double max_delta() const override { return *std::max_element(delta_.begin(), delta_.end()); }
  uint64_t horizon_steps() const override { return horizon_steps_; }
  int threads() const override { return threads_; }
  std::string Describe() const override {
    return absl::StrCat("reference scheme: double, Jacobi, ", p_.controls.size(), " x ",
                        p_.disturbances.size(), " (u, v) per node, ", threads_, " threads",
                        p_.settings.time_step == TimeStepKind::kLocalSolve
                            ? "; LOCAL_SOLVE runs as LOCAL_CFL here (eq. 9 literally)"
                            : "");
  }

 private:
  // The value at the neighbour of node k one step along axis i, or the ghost beyond it.
  double Neighbour(int64_t k, const std::vector<int>& idx, int i, int dir) const {
    const Grid& grid = p_.grid;
    const int m = idx[i] + dir;
    if (m >= 0 && m < grid.nodes(i)) return v_[k + dir * grid.stride(i)];
    switch (grid.axis(i).boundary) {
      case Boundary::kPeriodic:
        return v_[k + (m < 0 ? (grid.nodes(i) - 1) : -(grid.nodes(i) - 1)) * grid.stride(i)];
      case Boundary::kExtrapolate:
        return v_[k];
      case Boundary::kNotViable:
        break;
    }
    return exit_[i];
  }

  const Problem& p_;
  int threads_;
  std::vector<double> v_, next_, g_, delta_, exit_;
  uint64_t horizon_steps_ = 0;
};

}  // namespace

int ResolveThreads(int requested, int64_t nodes) {
#ifdef _OPENMP
  if (requested > 0) return requested;
  // Below this a sweep takes microseconds: waking a team costs more than it brings, and on a
  // machine shared with other work spinning threads slow it down many times.
  constexpr int64_t kNodesPerExtraThread = 32768;
  const int64_t useful = 1 + nodes / kNodesPerExtraThread;
  return static_cast<int>(std::min<int64_t>(omp_get_max_threads(), useful));
#else
  (void)requested;
  (void)nodes;
  return 1;
#endif
}

absl::StatusOr<std::unique_ptr<Scheme>> MakeReferenceScheme(const Problem& problem,
                                                            const std::vector<float>* initial) {
  auto scheme = std::make_unique<ReferenceScheme>(
      problem, ResolveThreads(problem.settings.threads, problem.grid.size()));
  absl::Status s = scheme->Init(initial);
  if (!s.ok()) return s;
  return std::unique_ptr<Scheme>(std::move(scheme));
}

absl::StatusOr<std::unique_ptr<Scheme>> MakeScheme(const Problem& problem,
                                                   const std::vector<float>* initial) {
  if (problem.settings.algorithm != AlgorithmKind::kUpwind) {
    return MakeDiscriminatingScheme(problem, initial);
  }
  if (problem.settings.scheme == SchemeKind::kReference) {
    return MakeReferenceScheme(problem, initial);
  }
  return MakeFastScheme(problem, initial);
}

}  // namespace viab
