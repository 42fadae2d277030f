#include "solver/solver.h"

#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "solver/acceleration.h"
#include "solver/composite.h"
#include "solver/scheme.h"

namespace viab {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point since) {
  return std::chrono::duration<double>(Clock::now() - since).count();
}

// Sweeps still needed to reach the tolerance, from the residual's decay over the last
// sweeps (log-linear), or -1 while it is not decaying.
double RemainingSweeps(const std::vector<double>& history, double tolerance) {
  const size_t n = history.size();
  if (n < 8) return -1;
  const size_t window = std::min<size_t>(n / 2, 200);
  const double now = history[n - 1], then = history[n - 1 - window];
  if (!(now > 0) || !(then > now)) return -1;
  const double per_sweep = std::log(now / then) / static_cast<double>(window);
  const double remaining = std::log(tolerance / now) / per_sweep;
  return remaining > 0 ? remaining : 0;
}

}  // namespace

Kernel KernelFromValues(const Problem& p, std::vector<float> values, SolveStats stats,
                        bool complete) {
  Kernel k;
  k.name = p.name;
  k.model = p.model_name;
  k.parameters = p.parameters;
  k.control_variables = p.model->controls();
  k.disturbance_variables = p.model->disturbances();
  k.controls = p.controls;
  k.disturbances = p.disturbances;
  k.spec_json = SpecToJson(p.spec);
  k.grid = p.grid;
  k.values = std::move(values);
  k.complete = complete;
  k.stats = std::move(stats);
  return k;
}

absl::Status CheckResumable(const Problem& problem, const Kernel& checkpoint) {
  if (checkpoint.model != problem.model_name) {
    return absl::InvalidArgumentError(absl::StrCat("resume: checkpoint is for model '",
                                                   checkpoint.model, "', the spec for '",
                                                   problem.model_name, "'"));
  }
  if (checkpoint.parameters != problem.parameters) {
    return absl::InvalidArgumentError("resume: checkpoint has other model parameters");
  }
  const Grid& a = checkpoint.grid;
  const Grid& b = problem.grid;
  bool same = a.dims() == b.dims();
  for (int i = 0; same && i < a.dims(); ++i) {
    same = a.nodes(i) == b.nodes(i) && a.axis(i).lower == b.axis(i).lower &&
           a.axis(i).upper == b.axis(i).upper && a.axis(i).boundary == b.axis(i).boundary;
  }
  if (!same) return absl::InvalidArgumentError("resume: checkpoint has another grid");
  if (checkpoint.controls.all_values() != problem.controls.all_values() ||
      checkpoint.disturbances.all_values() != problem.disturbances.all_values()) {
    return absl::InvalidArgumentError("resume: checkpoint has other candidate sets");
  }
  // OUTER's iterates rise towards its least fixed point, and only a start below it stops
  // there: a start from another algorithm's values (eq. 9's, INNER's) or another delta's
  // stops at a post-fixed point above it, a smaller set than the outer bound. So a resume
  // must continue the same iteration: same algorithm here, same delta and bounds once the
  // scheme is built (CheckResumableScheme).
  const AlgorithmKind asked = problem.settings.algorithm;
  if (checkpoint.stats.algorithm != asked) {
    return absl::InvalidArgumentError(absl::StrCat(
        "resume: checkpoint was solved with algorithm ", AlgorithmName(checkpoint.stats.algorithm),
        ", the spec asks for ", AlgorithmName(asked),
        " (a kernel algorithm continues only its own iteration; solve without resume)"));
  }
  // Interval controls change OUTER's iteration (older files have no such option: false).
  absl::StatusOr<viab::v1::ProblemSpec> was = ParseSpecJson(checkpoint.spec_json);
  const bool was_interval = was.ok() && was->solver().interval_controls();
  if (asked == AlgorithmKind::kOuter && was_interval != problem.settings.interval_controls) {
    return absl::InvalidArgumentError(absl::StrCat(
        "resume: checkpoint was solved with solver.interval_controls ", was_interval,
        ", the spec asks for ", problem.settings.interval_controls, " (solve without resume)"));
  }
  // Node-local windows change INNER's operator (older files have no such option: false).
  const bool was_local = was.ok() && was->solver().local_bounds();
  if (asked == AlgorithmKind::kInner && was_local != problem.settings.local_bounds) {
    return absl::InvalidArgumentError(absl::StrCat(
        "resume: checkpoint was solved with solver.local_bounds ", was_local,
        ", the spec asks for ", problem.settings.local_bounds, " (solve without resume)"));
  }
  return absl::OkStatus();
}

absl::Status CheckResumableScheme(const Scheme& scheme, const Kernel& checkpoint) {
  const SolveStats& was = checkpoint.stats;
  if (was.algorithm == AlgorithmKind::kUpwind) return absl::OkStatus();
  if (was.delta_min != scheme.min_delta() || was.delta_max != scheme.max_delta()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "resume: checkpoint was solved with delta ", was.delta_min, " s, this solve's is ",
        scheme.min_delta(), " s (solver.time_step / fixed_delta_s differ; solve without resume)"));
  }
  if (was.bounds != scheme.bounds_source()) {
    return absl::InvalidArgumentError(absl::StrCat("resume: checkpoint's bounds were ", was.bounds,
                                                   ", this solve's are ", scheme.bounds_source()));
  }
  return absl::OkStatus();
}

Progress SweepProgress(const SolverSettings& set, const SolveStats& stats, uint64_t horizon_steps,
                       double setup_seconds, double sweep_seconds, uint64_t sweeps_done) {
  Progress pr;
  pr.iteration = stats.iterations;
  pr.max_iterations = horizon_steps > 0 ? horizon_steps : set.max_iterations;
  pr.residual = stats.residual;
  pr.tolerance = set.tolerance;
  pr.finite_horizon = horizon_steps > 0;
  pr.horizon = set.horizon;
  if (horizon_steps > 0) pr.time = set.horizon * stats.iterations / horizon_steps;
  pr.kernel_fraction = stats.kernel_fraction;
  pr.elapsed_seconds = setup_seconds + sweep_seconds;
  pr.sweeps_per_second = sweep_seconds > 0 ? sweeps_done / sweep_seconds : 0;
  if (horizon_steps > 0) {
    pr.fraction_done = static_cast<double>(stats.iterations) / horizon_steps;
    if (pr.sweeps_per_second > 0) {
      pr.eta_seconds = (horizon_steps - stats.iterations) / pr.sweeps_per_second;
    }
  } else {
    const double remaining = RemainingSweeps(stats.residual_history, set.tolerance);
    if (remaining >= 0 && pr.sweeps_per_second > 0) {
      pr.eta_seconds = remaining / pr.sweeps_per_second;
      pr.fraction_done = static_cast<double>(stats.iterations) / (stats.iterations + remaining);
    }
  }
  return pr;
}

std::vector<float> Collective::Gather(const Scheme& scheme) const { return scheme.Values(); }

absl::StatusOr<std::optional<Kernel>> RunSolveLoop(const Problem& problem, Scheme& scheme,
                                                   const Collective& collective,
                                                   const SolveControl& control,
                                                   const Kernel* resume, Clock::time_point start,
                                                   const std::string& about) {
  const SolverSettings& set = problem.settings;
  const bool root = collective.root();
  SolveStats stats;
  if (resume != nullptr) stats = resume->stats;
  if (resume != nullptr) RETURN_IF_ERROR(CheckResumableScheme(scheme, *resume));
  stats.algorithm = set.algorithm;
  stats.soundness = scheme.soundness();
  stats.soundness_note.clear();
  stats.bounds = scheme.bounds_source();
  stats.scheme = set.scheme;
  stats.time_step = set.algorithm == AlgorithmKind::kUpwind ? set.time_step
                    : set.time_step == TimeStepKind::kFixed ? TimeStepKind::kFixed
                                                            : TimeStepKind::kPreset;
  stats.description = scheme.Describe() + about;
  stats.threads = scheme.threads();
  stats.delta_min = scheme.min_delta();
  stats.delta_max = scheme.max_delta();
  stats.horizon = set.horizon;
  stats.tolerance = set.tolerance;
  double setup = Seconds(start);
  collective.Max(absl::MakeSpan(&setup, 1));
  const double previous_wall = stats.wall_seconds;
  stats.setup_seconds = setup;
  // A resumed iterate may differ across a cut from the ghosts' own V_0: start consistent.
  if (resume != nullptr) collective.Exchange(scheme);

  const double total = static_cast<double>(problem.grid.size());
  const uint64_t horizon_steps = scheme.horizon_steps();
  const uint64_t first_iteration = stats.iterations;
  const Clock::time_point sweeps_start = Clock::now();
  Clock::time_point last_checkpoint = Clock::now();
  // Every process sees the same global figures, so every process jumps (or undoes) alike,
  // on its ghost layers too: they stay equal to the neighbours' owned layers.
  const bool accelerate =
      set.tail_extrapolation && horizon_steps == 0 && !scheme.mutable_state().empty();
  TailExtrapolation extrapolation(scheme.order_period(), scheme.threads());
  const GlobalReduce global_min = [&collective](double x) { return collective.Min(x); };
  const GlobalReduce global_max = [&collective](double x) {
    collective.Max(absl::MakeSpan(&x, 1));
    return x;
  };
  const uint64_t jumps_before = stats.extrapolation_jumps;
  const uint64_t undone_before = stats.extrapolation_undone;
  if (accelerate) stats.acceleration = AccelerationKind::kTailExtrapolation;
  while (true) {
    if (horizon_steps > 0 && stats.iterations >= horizon_steps) {
      stats.stop_reason = StopReason::kHorizon;
      break;
    }
    const SweepStats sweep = scheme.Sweep();
    collective.Exchange(scheme);
    const double elapsed = Seconds(sweeps_start);
    // One reduction per kind per sweep. The root's clock decides the time-based stops and
    // checkpoints, so that every process takes the same branch.
    double flags[4] = {
        sweep.residual_rate, control.stop != nullptr && control.stop->load() ? 1.0 : 0.0,
        root && set.max_wall_time > 0 && setup + elapsed >= set.max_wall_time ? 1.0 : 0.0,
        root && control.on_checkpoint && control.checkpoint_seconds > 0 &&
                Seconds(last_checkpoint) >= control.checkpoint_seconds
            ? 1.0
            : 0.0};
    collective.Max(absl::MakeSpan(flags));
    // changed_nodes is counted by every process or by none (the same scheme everywhere).
    const bool exact = sweep.changed_nodes >= 0;
    int64_t counts[3] = {sweep.kernel_nodes, sweep.sign_changes, exact ? sweep.changed_nodes : 0};
    collective.Sum(absl::MakeSpan(counts));
    const double residual_rate = flags[0];
    ++stats.iterations;
    stats.residual = residual_rate * kToleranceReferenceStep;
    stats.kernel_nodes = counts[0];
    stats.kernel_fraction = counts[0] / total;
    stats.residual_history.push_back(stats.residual);
    stats.kernel_history.push_back(counts[0]);
    // A jump (or its undo) replaces the iterate the residual was measured on, and a jump
    // still being checked is no result: neither may stop the solve as converged.
    const bool moved = accelerate && extrapolation.AfterSweep(
                                         stats.iterations - first_iteration, scheme.mutable_state(),
                                         counts[0], scheme.value_bound(), global_min, global_max);
    const bool settled = !moved && !extrapolation.unverified();
    stats.extrapolation_jumps = jumps_before + extrapolation.stats().jumps;
    stats.extrapolation_undone = undone_before + extrapolation.stats().undone;

    const uint64_t done = stats.iterations - first_iteration;
    if (root && control.on_progress) {
      control.on_progress(SweepProgress(set, stats, horizon_steps, setup, elapsed, done));
    }
    if (exact) {
      // A scheme that reaches its fixed point exactly stops there and nowhere else.
      if (counts[2] == 0) {
        stats.stop_reason = StopReason::kFixedPoint;
        break;
      }
    } else if (horizon_steps == 0 && settled && residual_rate <= set.tolerance_rate()) {
      stats.stop_reason = StopReason::kConverged;
      break;
    }
    if (set.max_iterations > 0 && stats.iterations >= set.max_iterations) {
      stats.stop_reason = StopReason::kMaxIterations;
      break;
    }
    if (flags[2] > 0) {
      stats.stop_reason = StopReason::kMaxWallTime;
      break;
    }
    if (flags[1] > 0) {
      stats.stop_reason = StopReason::kInterrupted;
      break;
    }
    if (flags[3] > 0 && settled) {
      std::vector<float> all = collective.Gather(scheme);
      if (root) {
        SolveStats partial = stats;
        partial.wall_seconds = previous_wall + Seconds(start);
        partial.stop_reason = StopReason::kCheckpoint;
        WithholdUnfinishedClaim(partial);
        control.on_checkpoint(KernelFromValues(problem, std::move(all), partial, false));
      }
      last_checkpoint = Clock::now();
    }
  }
  if (accelerate) extrapolation.UndoUnverified(scheme.mutable_state());
  std::vector<float> all = collective.Gather(scheme);
  if (!root) return std::optional<Kernel>();
  stats.wall_seconds = previous_wall + Seconds(start);
  WithholdUnfinishedClaim(stats);
  const bool complete = stats.stop_reason != StopReason::kInterrupted;
  return std::optional<Kernel>(
      KernelFromValues(problem, std::move(all), std::move(stats), complete));
}

absl::StatusOr<Kernel> Solve(const Problem& problem, const SolveControl& control,
                             const Kernel* resume) {
  if (!problem.parts.empty()) {
    absl::StatusOr<std::optional<Kernel>> k =
        SolveComposite(problem, control, resume, true,
                       [](const Problem& part, const SolveControl& each,
                          const Kernel* from) -> absl::StatusOr<std::optional<Kernel>> {
                         absl::StatusOr<Kernel> k = Solve(part, each, from);
                         if (!k.ok()) return k.status();
                         return std::optional<Kernel>(*std::move(k));
                       });
    if (!k.ok()) return k.status();
    return **std::move(k);
  }
  const Clock::time_point start = Clock::now();
  if (resume != nullptr) {
    absl::Status s = CheckResumable(problem, *resume);
    if (!s.ok()) return s;
  }
  absl::StatusOr<std::unique_ptr<Scheme>> made =
      MakeScheme(problem, resume ? &resume->values : nullptr);
  if (!made.ok()) return made.status();
  absl::StatusOr<std::optional<Kernel>> k =
      RunSolveLoop(problem, **made, Collective(), control, resume, start);
  if (!k.ok()) return k.status();
  return **std::move(k);
}

}  // namespace viab
