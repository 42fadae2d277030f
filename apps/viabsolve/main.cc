// viabsolve: solve a problem spec into a kernel file, and look at kernel files.
//
//   viabsolve SPEC.json -o KERNEL.h5 [--resume [CHECKPOINT]] [--threads N] [--quiet]
//             [--checkpoint FILE] [--checkpoint-every S] [--progress-format bar|lines]
//   viabsolve info KERNEL.h5 [--json]
//   viabsolve slice KERNEL.h5 --x AXIS --y AXIS [--at AXIS=VALUE ...] -o SLICE.png
//   viabsolve value KERNEL.h5 --at AXIS=VALUE ...   (every axis)
//   viabsolve history KERNEL.h5 -o HISTORY.png   (residual and kernel per sweep)
//   viabsolve verify KERNEL.h5 [--samples N] [--horizon T] [--seed S] [--tau S] [--dry-run]
//   viabsolve models
//   mpirun -np N viabsolve SPEC.json -o KERNEL.h5   (built with MPI: solver/mpi)
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <optional>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"
#include "apps/viabsolve/progress_bar.h"
#include "base/axis_value.h"
#include "base/file.h"
#include "plot/plot.h"
#include "sim/reduced/reduced_model.h"
#include "solver/composite.h"
#include "solver/discriminating_scheme.h"
#include "solver/kernel_io.h"
#include "solver/models/examples.h"
#include "solver/slice.h"
#include "solver/solver.h"
#include "solver/verify.h"

#ifdef VIAB_HAVE_MPI
#include "solver/mpi/mpi_solve.h"
#endif

namespace viab {
namespace {

std::atomic<bool> g_stop{false};
// This process's place in an MPI job (rank 0 of 1 without one).
int g_rank = 0;
int g_ranks = 1;

void OnSignal(int) { g_stop.store(true); }

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "viabsolve: error: %s\n", std::string(status.message()).c_str());
  return status.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

// An --at item that is not AXIS=VALUE: base's message, which quotes the item, under the flag.
absl::Status AtError(const absl::Status& s) {
  return absl::InvalidArgumentError(absl::StrCat("--at ", s.message()));
}

std::string CheckpointPath(const std::string& out) { return out + ".checkpoint.h5"; }

// Verify's progress: on a terminal one line redrawn at each whole percent, otherwise (a log)
// one plain line per 10 %.
std::function<void(int64_t, int64_t)> VerifyProgress(std::FILE* out) {
  const bool tty = isatty(fileno(out));
  auto shown = std::make_shared<int64_t>(-1);
  return [out, shown, tty](int64_t done, int64_t total) {
    int64_t percent = 100 * done / total;
    if (!tty) percent -= percent % 10;
    if (percent <= *shown) return;  // the threads' reports may come out of order
    *shown = percent;
    std::fprintf(out, "%sviabsolve: verify: %lld of %lld flights (%lld%%)%s", tty ? "\r" : "",
                 static_cast<long long>(done), static_cast<long long>(total),
                 static_cast<long long>(percent), tty ? "" : "\n");
  };
}

// The closed-loop figures of `viabsolve verify`, when the file has them.
void PrintVerification(const Kernel& k, std::FILE* out) {
  const Verification& v = k.stats.verification;
  if (!v.present) return;
  const int64_t viable = v.cases.empty() ? 0 : v.cases[0].viable_starts;
  const int64_t nonviable = v.cases.empty() ? 0 : v.cases[0].nonviable_starts;
  std::fprintf(out,
               "verify     %lld viable + %lld non-viable starts (with replacement), %g s, "
               "tau %.4g s, RK4 <= %.4g s, seed %llu, %.1f s on %d threads\n",
               static_cast<long long>(viable), static_cast<long long>(nonviable), v.horizon, v.tau,
               v.max_step, static_cast<unsigned long long>(v.seed), v.wall_seconds, v.threads);
  std::fprintf(out, "  %-10s %-11s %8s %7s %8s %9s %11s %10s %18s\n", "policy", "wind", "viable",
               "leaks", "leak", "upper95", "first leak", "non-viable", "driven out");
  for (const VerifyCase& c : v.cases) {
    const double leak = c.viable_starts ? 100.0 * c.leaks / c.viable_starts : 0.0;
    const double out_frac = c.nonviable_starts ? 100.0 * c.driven_out / c.nonviable_starts : 0.0;
    std::fprintf(out, "  %-10s %-11s %8lld %7lld %7.2f%% %8.3f%% %11s %10lld %9lld (%5.1f%%)\n",
                 c.policy.c_str(), c.wind.c_str(), static_cast<long long>(c.viable_starts),
                 static_cast<long long>(c.leaks), leak, 100 * c.leak_upper95,
                 c.leaks ? absl::StrFormat("%.2f s", c.first_leak_s).c_str() : "-",
                 static_cast<long long>(c.nonviable_starts), static_cast<long long>(c.driven_out),
                 out_frac);
  }
  if (!v.note.empty()) std::fprintf(out, "  (%s)\n", v.note.c_str());
}

void PrintSummary(const Kernel& k, std::FILE* out) {
  const SolveStats& s = k.stats;
  std::fprintf(out, "kernel     %s (model %s)%s\n", k.name.empty() ? "-" : k.name.c_str(),
               k.model.c_str(), k.complete ? "" : "  [CHECKPOINT: incomplete]");
  std::fprintf(out, "grid       %lld nodes\n", static_cast<long long>(k.grid.size()));
  for (const GridAxis& a : k.grid.axes()) {
    std::fprintf(out, "  %-12s [%g, %g] %s, %d nodes, %s\n", a.name.c_str(), a.lower, a.upper,
                 a.unit.c_str(), a.nodes, BoundaryName(a.boundary));
  }
  for (auto [label, vars, set] :
       {std::tuple{"controls", &k.control_variables, &k.controls},
        std::tuple{"disturbances", &k.disturbance_variables, &k.disturbances}}) {
    std::fprintf(out, "%-10s %lld combinations\n", label, static_cast<long long>(set->size()));
    for (int j = 0; j < set->components(); ++j) {
      std::string vals;
      for (double v : set->values(j)) {
        vals += vals.empty() ? "" : ", ";
        vals += IsHold(v) ? "hold" : absl::StrFormat("%g", v);
      }
      std::fprintf(out, "  %-12s {%s} %s\n", (*vars)[j].name.c_str(), vals.c_str(),
                   (*vars)[j].unit.c_str());
    }
  }
  std::fprintf(out, "algorithm  %s, soundness %s%s%s\n", AlgorithmName(s.algorithm),
               SoundnessName(s.soundness), s.bounds.empty() ? "" : ", bounds ", s.bounds.c_str());
  if (!s.soundness_note.empty()) std::fprintf(out, "           (%s)\n", s.soundness_note.c_str());
  std::fprintf(out, "solver     %s, time step %s (delta %.3g .. %.3g s), %d threads\n",
               SchemeName(s.scheme), TimeStepName(s.time_step), s.delta_min, s.delta_max,
               s.threads);
  if (s.acceleration != AccelerationKind::kNone) {
    std::fprintf(out, "accelerate %s: %llu jumps kept, %llu undone\n",
                 AccelerationName(s.acceleration),
                 static_cast<unsigned long long>(s.extrapolation_jumps),
                 static_cast<unsigned long long>(s.extrapolation_undone));
  }
  if (s.stop_reason == StopReason::kFixedPoint) {
    std::fprintf(out,
                 "stopped    fixed point reached after %llu sweeps (the last changed no node)\n",
                 static_cast<unsigned long long>(s.iterations));
  } else if (s.horizon > 0) {
    std::fprintf(out, "stopped    %s after %llu steps of %.4g s = %g s\n",
                 StopReasonName(s.stop_reason), static_cast<unsigned long long>(s.iterations),
                 s.delta_min, s.horizon);
  } else {
    std::fprintf(out,
                 "stopped    %s after %llu iterations, residual %.3e per 0.01 s (tolerance %.1e)\n",
                 StopReasonName(s.stop_reason), static_cast<unsigned long long>(s.iterations),
                 s.residual, s.tolerance);
  }
  std::fprintf(out, "time       %.2f s wall (%.2f s setup)\n", s.wall_seconds, s.setup_seconds);
  std::fprintf(out, "kernel     %lld nodes with V <= 0 = %.3f%% of the %s\n",
               static_cast<long long>(s.kernel_nodes), 100 * s.kernel_fraction,
               k.composite != nullptr ? "product of the parts' grids" : "grid");
  float vmin = 0, vmax = 0;
  ValueRange(k, &vmin, &vmax);
  std::fprintf(out, "values     min %.4g, max %.4g\n", vmin, vmax);
  if (k.composite != nullptr) {
    std::fprintf(out, "parts      %zu, V the largest of their values\n", k.composite->parts.size());
    for (size_t i = 0; i < k.composite->parts.size(); ++i) {
      const Kernel& p = k.composite->parts[i].kernel;
      std::string axes;
      for (const GridAxis& a : p.grid.axes()) {
        absl::StrAppend(&axes, axes.empty() ? "" : " x ",
                        absl::StrFormat("%s [%g, %g] %d", a.name, a.lower, a.upper, a.nodes));
      }
      std::fprintf(out,
                   "  [%zu] %s: model %s on %s = %lld nodes; %s, soundness %s, %.3f%% viable\n", i,
                   p.name.empty() ? "-" : p.name.c_str(), p.model.c_str(), axes.c_str(),
                   static_cast<long long>(p.grid.size()), AlgorithmName(p.stats.algorithm),
                   SoundnessName(p.stats.soundness), 100 * p.stats.kernel_fraction);
      if (!p.stats.soundness_note.empty()) {
        std::fprintf(out, "       (%s)\n", p.stats.soundness_note.c_str());
      }
    }
    const std::vector<std::string> unowned = UnownedAxes(k.grid, k.composite->parts);
    if (!unowned.empty()) {
      std::fprintf(out, "  unowned axes: %s\n", absl::StrJoin(unowned, ", ").c_str());
    }
  }
  PrintVerification(k, out);
}

// A JSON string literal: names, units and notes come from users' specs, so quotes, backslashes
// and control characters are escaped (a kernel named 'a "b"' must still give valid JSON).
std::string JsonString(absl::string_view text) {
  std::string out = "\"";
  for (unsigned char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c < 0x20) {
      out += absl::StrFormat("\\u%04x", c);
    } else {
      out += static_cast<char>(c);
    }
  }
  return out + "\"";
}

// The verification's figures (viabsolve verify, a spec's verify section), or "" if none.
std::string VerificationJson(const Verification& v) {
  if (!v.present) return "";
  std::string cases;
  for (const VerifyCase& c : v.cases) {
    absl::StrAppend(
        &cases, cases.empty() ? "" : ", ",
        absl::StrFormat("{\"policy\": %s, \"wind\": %s, \"viable_starts\": %d, \"leaks\": %d, "
                        "\"leak_upper95\": %.6g, \"nonviable_starts\": %d, \"driven_out\": %d, "
                        "\"first_leak_s\": %.6g}",
                        JsonString(c.policy), JsonString(c.wind), c.viable_starts, c.leaks,
                        c.leak_upper95, c.nonviable_starts, c.driven_out, c.first_leak_s));
  }
  return absl::StrFormat(
      ", \"verification\": {\"samples\": %d, \"horizon_s\": %.6g, \"seed\": %d, \"tau_s\": %.6g, "
      "\"note\": %s, \"cases\": [%s]}",
      v.samples, v.horizon, v.seed, v.tau, JsonString(v.note), cases);
}

std::string InfoJson(const Kernel& k) {
  const SolveStats& s = k.stats;
  std::string axes;
  for (const GridAxis& a : k.grid.axes()) {
    absl::StrAppend(&axes, axes.empty() ? "" : ", ",
                    absl::StrFormat("{\"name\": %s, \"unit\": %s, \"lower\": %.17g, "
                                    "\"upper\": %.17g, \"nodes\": %d, \"boundary\": \"%s\"}",
                                    JsonString(a.name), JsonString(a.unit), a.lower, a.upper,
                                    a.nodes, BoundaryName(a.boundary)));
  }
  std::string parts;
  if (k.composite != nullptr) {
    for (const KernelPart& part : k.composite->parts) {
      const Kernel& p = part.kernel;
      std::string names;
      for (const GridAxis& a : p.grid.axes()) {
        absl::StrAppend(&names, names.empty() ? "" : ", ", JsonString(a.name));
      }
      absl::StrAppend(
          &parts, parts.empty() ? "" : ", ",
          absl::StrFormat(
              "{\"name\": %s, \"model\": %s, \"axes\": [%s], \"nodes\": %d, "
              "\"algorithm\": \"%s\", \"soundness\": \"%s\", \"kernel_fraction\": %.6f}",
              JsonString(p.name), JsonString(p.model), names, p.grid.size(),
              AlgorithmName(p.stats.algorithm), SoundnessName(p.stats.soundness),
              p.stats.kernel_fraction));
    }
    parts = absl::StrCat(", \"parts\": [", parts, "]");
  }
  return absl::StrFormat(
      "{\"name\": %s, \"model\": %s, \"complete\": %s, \"nodes\": %d, \"axes\": [%s], "
      "\"algorithm\": \"%s\", \"soundness\": \"%s\", \"soundness_note\": %s, "
      "\"bounds\": \"%s\", \"scheme\": \"%s\", "
      "\"time_step\": \"%s\", \"delta_min_s\": %.6g, \"delta_max_s\": %.6g, "
      "\"iterations\": %d, \"stop_reason\": \"%s\", \"residual\": %.6g, \"tolerance\": %.6g, "
      "\"wall_seconds\": %.3f, \"kernel_nodes\": %d, \"kernel_fraction\": %.6f%s%s}",
      JsonString(k.name), JsonString(k.model), k.complete ? "true" : "false", k.grid.size(), axes,
      AlgorithmName(s.algorithm), SoundnessName(s.soundness), JsonString(s.soundness_note),
      s.bounds, SchemeName(s.scheme), TimeStepName(s.time_step), s.delta_min, s.delta_max,
      s.iterations, StopReasonName(s.stop_reason), s.residual, s.tolerance, s.wall_seconds,
      s.kernel_nodes, s.kernel_fraction, parts, VerificationJson(s.verification));
}

struct SolveFlags {
  std::string resume;
  bool resume_flag = false;
  int threads = 0;
  bool quiet = false;
  double checkpoint_every = 600;
  std::string checkpoint;  // empty: OUTPUT.checkpoint.h5
  bool progress_lines = false;
};

int RunSolve(const std::string& spec_path, const std::string& out, const SolveFlags& flags,
             const ModelRegistry& models) {
  const int threads = flags.threads;
  const bool quiet = flags.quiet;
  const std::string cp = flags.checkpoint.empty() ? CheckpointPath(out) : flags.checkpoint;
  absl::StatusOr<std::string> json = base::ReadFile(spec_path);
  if (!json.ok()) return Fail(json.status());
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(*json);
  if (!spec.ok())
    return Fail(absl::InvalidArgumentError(absl::StrCat(spec_path, ": ", spec.status().message())));
  if (threads > 0) spec->mutable_solver()->set_threads(threads);
  absl::StatusOr<Problem> problem = BuildProblem(*spec, models);
  if (!problem.ok()) {
    return Fail(absl::Status(problem.status().code(),
                             absl::StrCat(spec_path, ": ", problem.status().message())));
  }
  const std::filesystem::path out_path(out);
  if (out_path.has_parent_path() && !std::filesystem::is_directory(out_path.parent_path())) {
    return Fail(absl::InvalidArgumentError(absl::StrCat(
        "-o ", out, ": directory ", out_path.parent_path().string(), " does not exist")));
  }
  std::optional<Kernel> checkpoint;
  if (flags.resume_flag) {
    const std::string from = flags.resume.empty() ? cp : flags.resume;
    absl::StatusOr<Kernel> k = ReadKernel(from);
    if (!k.ok()) return Fail(k.status());
    checkpoint = *std::move(k);
    std::fprintf(stderr, "viabsolve: resuming from %s at iteration %llu\n", from.c_str(),
                 static_cast<unsigned long long>(checkpoint->stats.iterations));
  }

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  // mpirun answers SIGTERM by killing every rank a second later (odls_base_sigkill_timeout),
  // too soon to write a large checkpoint, but forwards SIGUSR1 to every rank untouched: so
  // SIGUSR1 stops a distributed solve with its checkpoint (viabd's mpirun launcher uses it).
  std::signal(SIGUSR1, OnSignal);
  // In an MPI job only rank 0 reports and writes files.
  const bool root = g_rank == 0;
  const bool lines_out = flags.progress_lines && root && !quiet;
  ProgressBar bar(stderr, quiet || !root || flags.progress_lines);
  ProgressLines lines(stdout, problem->grid.size());
  SolveControl control;
  control.stop = &g_stop;
  control.on_progress = [&](const Progress& p) {
    if (lines_out) {
      lines.Update(p);
    } else {
      bar.Update(p);
    }
  };
  control.checkpoint_seconds = flags.checkpoint_every;
  control.on_checkpoint = [&](const Kernel& k) {
    absl::Status s = WriteKernel(k, cp);
    if (!s.ok()) {
      std::fprintf(stderr, "\nviabsolve: warning: checkpoint: %s\n",
                   std::string(s.message()).c_str());
    } else if (lines_out) {
      lines.Checkpoint(k.stats.iterations, cp);
    }
  };
  if (!quiet && root) {
    std::fprintf(stderr, "viabsolve: %s: %lld nodes, %lld x %lld (u, v) candidates%s\n",
                 spec_path.c_str(), static_cast<long long>(problem->grid.size()),
                 static_cast<long long>(problem->controls.size()),
                 static_cast<long long>(problem->disturbances.size()),
                 g_ranks > 1 ? absl::StrCat(", ", g_ranks, " MPI ranks").c_str() : "");
  }
  absl::StatusOr<Kernel> kernel = absl::UnknownError("no solve");
#ifdef VIAB_HAVE_MPI
  if (g_ranks > 1) {
    absl::StatusOr<std::optional<Kernel>> distributed =
        mpi::SolveDistributed(*problem, control, checkpoint ? &*checkpoint : nullptr);
    bar.Finish();
    if (!distributed.ok()) return root ? Fail(distributed.status()) : 1;
    if (!distributed->has_value()) return 0;  // not rank 0: rank 0 writes the kernel
    kernel = std::move(**distributed);
  } else  // NOLINT(readability/braces): the single-process solve below
#endif
  {
    kernel = Solve(*problem, control, checkpoint ? &*checkpoint : nullptr);
    bar.Finish();
  }
  if (!kernel.ok()) return Fail(kernel.status());
  if (!quiet) std::fprintf(stderr, "viabsolve: %s\n", kernel->stats.description.c_str());
  if (!kernel->complete) {
    absl::Status s = WriteKernel(*kernel, cp);
    if (!s.ok()) return Fail(s);
    if (lines_out) lines.Checkpoint(kernel->stats.iterations, cp);
    std::fprintf(stderr,
                 "viabsolve: interrupted at iteration %llu; checkpoint written to %s\n"
                 "viabsolve: continue with: viabsolve %s -o %s --resume%s%s\n",
                 static_cast<unsigned long long>(kernel->stats.iterations), cp.c_str(),
                 spec_path.c_str(), out.c_str(), flags.checkpoint.empty() ? "" : " ",
                 flags.checkpoint.c_str());
    return 130;
  }
  // The spec's verify section: the finished kernel flown before it is written, so that the
  // file carries its figures. A failed or interrupted check still writes the kernel.
  absl::Status verified = absl::OkStatus();
  if (std::optional<VerifyOptions> vo = SpecVerifyOptions(*problem)) {
    if (!quiet) vo->progress = VerifyProgress(stderr);
    vo->cancelled = [] { return g_stop.load(); };
    absl::StatusOr<Verification> v = VerifyKernel(*kernel, *problem->model, *vo);
    if (!quiet && isatty(fileno(stderr))) std::fprintf(stderr, "\n");
    if (v.ok()) {
      kernel->stats.verification = *std::move(v);
    } else {
      verified = v.status();
    }
  }
  absl::Status s = WriteKernel(*kernel, out);
  if (!s.ok()) return Fail(s);
  std::error_code ec;
  std::filesystem::remove(cp, ec);
  PrintSummary(*kernel, stdout);
  std::printf("written    %s\n", out.c_str());
  if (!verified.ok()) {
    std::fprintf(stderr,
                 "viabsolve: the spec's verify section did not complete (%s); the kernel is "
                 "written without it: viabsolve verify %s\n",
                 std::string(verified.message()).c_str(), out.c_str());
    return absl::IsCancelled(verified) ? 130 : 1;
  }
  return 0;
}

int RunInfo(const std::string& path, bool json) {
  absl::StatusOr<Kernel> k = ReadKernel(path);
  if (!k.ok()) return Fail(k.status());
  if (json) {
    std::printf("%s\n", InfoJson(*k).c_str());
  } else {
    PrintSummary(*k, stdout);
  }
  return 0;
}

struct VerifyFlags {
  int64_t samples = 2000;
  double horizon = 100;
  uint64_t seed = 1;
  double tau = 0;
  double max_step = 0.02;
  int max_vertices = 8;
  int threads = 0;
  bool dry_run = false;
  bool quiet = false;
};

// Flies the kernel's own model from sampled starts (solver/verify.h) and writes the figures
// into the file's /stats/verification, the whole file rewritten atomically.
int RunVerify(const std::string& path, const VerifyFlags& flags, const ModelRegistry& models) {
  absl::StatusOr<Kernel> k = ReadKernel(path);
  if (!k.ok()) return Fail(k.status());
  if (!k->complete) {
    return Fail(absl::FailedPreconditionError(
        absl::StrCat(path, ": a checkpoint, not a finished kernel: nothing to verify")));
  }
  absl::StatusOr<std::unique_ptr<Dynamics>> model = models.Create(k->model, k->parameters);
  if (!model.ok()) return Fail(model.status());
  // A composite's certified case needs its parts' models.
  if (absl::Status s = AttachPartModels(*k, models); !s.ok()) return Fail(s);
  VerifyOptions o;
  o.samples = flags.samples;
  o.horizon = flags.horizon;
  o.seed = flags.seed;
  o.tau = flags.tau;
  o.max_step = flags.max_step;
  o.max_vertices = flags.max_vertices;
  o.threads = flags.threads;
  if (!flags.quiet) o.progress = VerifyProgress(stderr);
  absl::StatusOr<Verification> v = VerifyKernel(*k, **model, o);
  if (!flags.quiet && isatty(fileno(stderr))) std::fprintf(stderr, "\n");
  if (!v.ok()) return Fail(v.status());
  k->stats.verification = *std::move(v);
  Kernel shown;
  shown.stats.verification = k->stats.verification;
  PrintVerification(shown, stdout);
  const Verification& r = k->stats.verification;
  if (r.decisions > 0) {
    std::printf("  work: %lld flights, %lld decisions, %lld RK4 steps; %.1f us per decision\n",
                static_cast<long long>(r.flights), static_cast<long long>(r.decisions),
                static_cast<long long>(r.steps), 1e6 * r.wall_seconds * r.threads / r.decisions);
  }
  int printed = 0;
  for (const VerifyLeak& l : r.leaks) {
    if (printed++ == 20) {
      std::printf("  ... %zu leaks stored in the file, the first 20 shown\n", r.leaks.size());
      break;
    }
    std::string start;
    for (double x : l.start)
      absl::StrAppend(&start, start.empty() ? "" : ", ", absl::StrFormat("%.4g", x));
    std::printf("  leak: %s / %s from (%s) through %s at %.2f s\n",
                r.cases[l.verify_case].policy.c_str(), r.cases[l.verify_case].wind.c_str(),
                start.c_str(), l.face.c_str(), l.time);
  }
  if (flags.dry_run) return 0;
  absl::Status s = WriteKernel(*k, path);
  if (!s.ok()) return Fail(s);
  std::printf("written    %s (/stats/verification)\n", path.c_str());
  return 0;
}

int RunSlice(const std::string& path, const std::string& x_axis, const std::string& y_axis,
             const std::vector<std::string>& at, const std::string& out) {
  absl::StatusOr<Kernel> k = ReadKernel(path);
  if (!k.ok()) return Fail(k.status());
  absl::StatusOr<std::map<std::string, double>> fixed = base::ParseAxisValues(at);
  if (!fixed.ok()) return Fail(AtError(fixed.status()));
  absl::StatusOr<Slice> slice = ExtractSlice(*k, x_axis, y_axis, *fixed);
  if (!slice.ok()) return Fail(slice.status());
  const GridAxis& ax = k->grid.axis(slice->x_axis);
  const GridAxis& ay = k->grid.axis(slice->y_axis);
  std::vector<plot::SliceAxis> others;
  for (int i = 0; i < k->grid.dims(); ++i) {
    if (i == slice->x_axis || i == slice->y_axis) continue;
    others.push_back({k->grid.axis(i).name, k->grid.axis(i).unit, slice->fixed[i]});
  }
  const std::string where = plot::FixedAxesText(others);
  const plot::Heatmap map = plot::KernelSliceHeatmap(
      k->model, slice->x, slice->y, slice->values, {ax.name, ax.unit}, {ay.name, ay.unit}, others);
  absl::Status s = plot::WriteHeatmapPng(map, out);
  if (!s.ok()) return Fail(s);
  std::printf("written %s (%zu x %zu nodes%s%s)\n", out.c_str(), map.x.size(), map.y.size(),
              where.empty() ? "" : "; ", where.c_str());
  return 0;
}

// How the solve went, sweep by sweep: whether the residual still falls geometrically and
// whether the kernel has settled (the first-order scheme leaks: docs/solver.md, "When to
// stop") are read off this picture rather than off the last numbers.
// One kernel's residual and kernel-size panels (`label` names a composite's part).
std::vector<plot::Panel> HistoryPanels(const Kernel& k, const std::string& label) {
  const std::vector<double>& residual = k.stats.residual_history;
  const std::vector<int64_t>& kernel = k.stats.kernel_history;
  plot::Panel r{
      "residual: max |V_l+1 - V_l| per 0.01 s of pseudo-time", "sweep", "log10 residual", {}, {}};
  if (k.stats.tolerance > 0) r.reference_lines.push_back(std::log10(k.stats.tolerance));
  plot::Series rs;
  rs.color = {0.1, 0.3, 0.8};
  for (size_t i = 0; i < residual.size(); ++i) {
    if (residual[i] <= 0) continue;  // a sweep that changed nothing (log undefined)
    rs.x.push_back(static_cast<double>(i + 1));
    rs.y.push_back(std::log10(residual[i]));
  }
  r.series.push_back(rs);
  plot::Panel kp{"kernel: nodes with V <= 0", "sweep", "% of the grid", {}, {0}};
  plot::Series ks;
  ks.color = {0.8, 0.2, 0.1};
  const double nodes = static_cast<double>(k.grid.size());
  for (size_t i = 0; i < kernel.size(); ++i) {
    ks.x.push_back(static_cast<double>(i + 1));
    ks.y.push_back(100.0 * static_cast<double>(kernel[i]) / nodes);
  }
  kp.series.push_back(ks);
  r.title =
      absl::StrCat(label, k.model, ", ", k.grid.size(), " nodes: ", r.title, " (grey: tolerance)");
  return {r, kp};
}

int RunHistory(const std::string& path, const std::string& out) {
  absl::StatusOr<Kernel> k = ReadKernel(path);
  if (!k.ok()) return Fail(k.status());
  // A composite's sweeps are its parts': two panels per part.
  std::vector<std::pair<const Kernel*, std::string>> games = {{&*k, ""}};
  if (k->composite != nullptr) {
    games.clear();
    for (size_t i = 0; i < k->composite->parts.size(); ++i) {
      games.push_back({&k->composite->parts[i].kernel, absl::StrCat("part ", i, ": ")});
    }
  }
  std::vector<plot::Panel> panels;
  size_t sweeps = 0;
  for (const auto& [game, label] : games) {
    if (game->stats.residual_history.empty()) {
      return Fail(absl::FailedPreconditionError(
          absl::StrCat(path, ": ", label, "no sweep history (a kernel written before any sweep)")));
    }
    sweeps += game->stats.residual_history.size();
    for (plot::Panel& p : HistoryPanels(*game, label)) panels.push_back(std::move(p));
  }
  absl::Status s = plot::WritePanelsPng(panels, out);
  if (!s.ok()) return Fail(s);
  std::printf("written %s (%zu sweeps, stopped: %s)\n", out.c_str(), sweeps,
              StopReasonName(k->stats.stop_reason));
  return 0;
}

// V at one state; every axis must be given, so a typo cannot silently pick a default.
int RunValue(const std::string& path, const std::vector<std::string>& at) {
  absl::StatusOr<Kernel> k = ReadKernel(path);
  if (!k.ok()) return Fail(k.status());
  std::vector<double> x(k->grid.dims(), std::nan(""));
  for (const std::string& item : at) {
    absl::StatusOr<std::pair<std::string, double>> kv = base::ParseAxisValue(item);
    if (!kv.ok()) return Fail(AtError(kv.status()));
    int axis = -1;
    for (int i = 0; i < k->grid.dims(); ++i) {
      if (k->grid.axis(i).name == kv->first) axis = i;
    }
    if (axis < 0) {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat("--at '", item, "': the kernel has no axis '", kv->first, "'")));
    }
    if (!std::isnan(x[axis])) {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat("--at '", item, "': axis '", kv->first, "' given twice")));
    }
    x[axis] = kv->second;
  }
  for (int i = 0; i < k->grid.dims(); ++i) {
    if (std::isnan(x[i])) {
      return Fail(absl::InvalidArgumentError(absl::StrCat(
          "--at: axis '", k->grid.axis(i).name, "' [", k->grid.axis(i).unit, "] not given")));
    }
  }
  const double v = k->Value(x);
  std::printf("V = %.6g (%s the kernel)\n", v, v <= 0 ? "inside" : "outside");
  return 0;
}

// The constants behind an OUTER or INNER solve of a spec, before any work: the model's bounds
// (declared or estimated), delta, the margins and the windows in cells, so that a user can
// see which axis makes a kernel loose or empty and pick a grid or a delta.
void PrintGeometry(const Problem& problem);

int RunGeometry(const std::string& spec_path, const ModelRegistry& models) {
  absl::StatusOr<std::string> json = base::ReadFile(spec_path);
  if (!json.ok()) return Fail(json.status());
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(*json);
  if (!spec.ok()) {
    return Fail(absl::InvalidArgumentError(absl::StrCat(spec_path, ": ", spec.status().message())));
  }
  absl::StatusOr<Problem> problem = BuildProblem(*spec, models);
  if (!problem.ok()) {
    return Fail(absl::Status(problem.status().code(),
                             absl::StrCat(spec_path, ": ", problem.status().message())));
  }
  // A composite: each part's geometry in turn.
  std::vector<std::pair<const Problem*, std::string>> games = {{&*problem, ""}};
  if (!problem->parts.empty()) {
    games.clear();
    for (size_t i = 0; i < problem->parts.size(); ++i) {
      games.push_back({&problem->parts[i], absl::StrCat("parts[", i, "].")});
    }
  }
  for (size_t i = 0; i < games.size(); ++i) {
    if (games[i].first->settings.algorithm == AlgorithmKind::kUpwind) {
      return Fail(absl::InvalidArgumentError(absl::StrCat(
          spec_path, ": ", games[i].second, "solver.algorithm: geometry is for OUTER and INNER")));
    }
  }
  for (size_t i = 0; i < games.size(); ++i) {
    if (games.size() > 1) {
      std::printf("%spart %zu: %s\n", i ? "\n" : "", i, games[i].first->model_name.c_str());
    }
    PrintGeometry(*games[i].first);
  }
  return 0;
}

// The constants of one OUTER or INNER problem (RunGeometry).
void PrintGeometry(const Problem& problem) {
  const double fixed =
      problem.settings.time_step == TimeStepKind::kFixed ? problem.settings.fixed_delta : 0.0;
  const KernelGeometry g = ComputeKernelGeometry(problem, fixed);
  const bool outer = problem.settings.algorithm == AlgorithmKind::kOuter;
  const Grid& grid = problem.grid;
  std::printf("%s kernel, bounds %s, delta %.4g s%s\n", outer ? "outer" : "inner",
              g.bounds.source.c_str(), g.delta, fixed > 0 ? " (fixed)" : " (preset)");
  std::printf("%-10s %10s %10s %12s %12s %10s %10s %8s\n", "axis", "h", "M", "sum L h/2",
              "sum L M/2", outer ? "rho/h" : "e/h", "excess/h", "motion");
  for (int i = 0; i < grid.dims(); ++i) {
    double lh = 0, lm = 0;
    for (int j = 0; j < grid.dims(); ++j) {
      if (j == i && g.lag_control[i] >= 0) continue;  // an exact lag has no term of its own
      lh += g.bounds.bounds.state[i][j] * grid.spacing(j) / 2;
      lm += g.bounds.bounds.state[i][j] * g.bounds.bounds.speed[j] / 2;
    }
    // An interval control's own half-width is no excess: the window about its midpoint's
    // landing is the landing segment (solver.interval_controls).
    const double interval = outer ? g.interval[i] * CommandTime(g, i, g.delta) : 0.0;
    std::printf("%-10s %10.4g %10.4g %12.4g %12.4g %10.3f %10.3f %8.3f%s\n",
                grid.axis(i).name.c_str(), grid.spacing(i), g.bounds.bounds.speed[i], lh, lm,
                g.margin[i] / grid.spacing(i), (g.margin[i] - interval) / grid.spacing(i),
                g.bounds.bounds.speed[i] * g.delta / grid.spacing(i),
                g.lag_control[i] >= 0 ? "  exact lag" : "");
  }
  std::printf(
      "(units: the axis' per second; margin, excess (the margin less an interval control's "
      "own half-width) and motion = M delta / h in cells; a node whose motion is under its "
      "window on every axis cannot leave an outer kernel)\n");
}

int RunModels(const ModelRegistry& models) {
  for (const std::string& name : models.Names()) {
    const ModelEntry* e = models.Find(name);
    std::printf("%-20s %s\n", name.c_str(), e->description.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace viab

int main(int argc, char** argv) {
  viab::ModelRegistry registry;
  for (const absl::Status& s :
       {viab::RegisterExampleModels(registry), viab::RegisterAircraftModels(registry)}) {
    if (!s.ok()) return viab::Fail(s);
  }
  CLI::App app{"viabsolve: viability kernels of differential games on a grid"};
  app.require_subcommand(0, 1);
  std::string spec, out;
  viab::SolveFlags flags;
  std::string progress_format = "bar";
  app.add_option("spec", spec, "problem spec (JSON)");
  app.add_option("-o,--output", out, "kernel file to write (HDF5)");
  CLI::Option* resume_opt =
      app.add_option("--resume", flags.resume,
                     "continue from a checkpoint (default: the --checkpoint file)")
          ->expected(0, 1);
  app.add_option("--threads", flags.threads, "threads (default: all cores)")
      ->check(CLI::Range(0, 1024));
  app.add_flag("-q,--quiet", flags.quiet, "no progress output");
  app.add_option("--checkpoint-every", flags.checkpoint_every,
                 "seconds between checkpoints (0: only on SIGINT/SIGTERM/SIGUSR1)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--checkpoint", flags.checkpoint,
                 "checkpoint file (default OUTPUT.checkpoint.h5)");
  app.add_option("--progress-format", progress_format,
                 "bar: a bar on a terminal, plain lines otherwise (stderr); lines: one "
                 "'progress key=value ...' line per report and a 'checkpoint' line per "
                 "checkpoint, on stdout, for programs")
      ->check(CLI::IsMember({"bar", "lines"}))
      ->capture_default_str();

  CLI::App* info = app.add_subcommand("info", "print a kernel file's summary");
  std::string info_path;
  bool info_json = false;
  info->add_option("kernel", info_path, "kernel file")->required();
  info->add_flag("--json", info_json, "machine-readable output");

  CLI::App* slice = app.add_subcommand("slice", "draw a 2-D slice of the value function as PNG");
  std::string slice_path, x_axis, y_axis, slice_out;
  std::vector<std::string> at;
  slice->add_option("kernel", slice_path, "kernel file")->required();
  slice->add_option("--x", x_axis, "axis along x")->required();
  slice->add_option("--y", y_axis, "axis along y")->required();
  slice->add_option("--at", at, "AXIS=VALUE for a fixed axis (default: its middle node)");
  slice->add_option("-o,--output", slice_out, "PNG file")->required();

  CLI::App* value = app.add_subcommand("value", "the value function at one state");
  std::string value_path;
  std::vector<std::string> value_at;
  value->add_option("kernel", value_path, "kernel file")->required();
  value->add_option("--at", value_at, "AXIS=VALUE, one per axis, in the axis' unit")->required();

  CLI::App* history = app.add_subcommand(
      "history", "draw a kernel file's residual and kernel size per sweep (PNG)");
  std::string history_path, history_out;
  history->add_option("kernel", history_path, "kernel file")->required();
  history->add_option("-o,--output", history_out, "PNG file")->required();

  CLI::App* models = app.add_subcommand("models", "list the registered models");

  CLI::App* geometry = app.add_subcommand(
      "geometry", "an OUTER or INNER spec's bounds, delta, margins and windows, before solving");
  std::string geometry_spec;
  geometry->add_option("spec", geometry_spec, "problem spec (JSON)")->required();

  CLI::App* verify = app.add_subcommand(
      "verify",
      "fly the kernel's model from sampled viable and non-viable starts under eq. (12) (and "
      "INNER's certified strategy) against the adversary, random and held vertex winds; write "
      "leak and tightness into the file's /stats");
  std::string verify_path;
  viab::VerifyFlags verify_flags;
  verify->add_option("kernel", verify_path, "kernel file (rewritten atomically)")->required();
  verify->add_option("--samples", verify_flags.samples, "starts per class (viable, non-viable)")
      ->check(CLI::Range(int64_t{1}, int64_t{10000000}))
      ->capture_default_str();
  verify->add_option("--horizon", verify_flags.horizon, "seconds flown")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  verify->add_option("--seed", verify_flags.seed, "seed of the starts and the random winds")
      ->capture_default_str();
  verify
      ->add_option("--tau", verify_flags.tau,
                   "eq. (12)'s decision interval, s (default: the kernel's delta for OUTER and "
                   "INNER, 0.2 s for UPWIND)")
      ->check(CLI::NonNegativeNumber);
  verify->add_option("--max-step", verify_flags.max_step, "RK4 step at most, s")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  verify
      ->add_option("--max-vertices", verify_flags.max_vertices,
                   "held vertices flown; more disturbance candidates: a seeded sample")
      ->check(CLI::Range(0, 4096))
      ->capture_default_str();
  verify->add_option("--threads", verify_flags.threads, "threads (default: all cores)")
      ->check(CLI::Range(0, 1024));
  verify->add_flag("--dry-run", verify_flags.dry_run, "print, do not write the file");
  verify->add_flag("-q,--quiet", verify_flags.quiet, "no progress bar");

  CLI11_PARSE(app, argc, argv);
#ifdef VIAB_HAVE_MPI
  // Under mpirun/srun a solve runs distributed; MPI is initialised only then.
  std::unique_ptr<viab::mpi::Session> mpi_session;
  if (!spec.empty() && viab::mpi::LaunchedByMpi()) {
    absl::StatusOr<std::unique_ptr<viab::mpi::Session>> started =
        viab::mpi::Session::Start(&argc, &argv);
    if (!started.ok()) return viab::Fail(started.status());
    mpi_session = *std::move(started);
    viab::g_rank = mpi_session->rank();
    viab::g_ranks = mpi_session->size();
  }
#endif
  if (info->parsed()) return viab::RunInfo(info_path, info_json);
  if (slice->parsed()) return viab::RunSlice(slice_path, x_axis, y_axis, at, slice_out);
  if (value->parsed()) return viab::RunValue(value_path, value_at);
  if (models->parsed()) return viab::RunModels(registry);
  if (geometry->parsed()) return viab::RunGeometry(geometry_spec, registry);
  if (history->parsed()) return viab::RunHistory(history_path, history_out);
  if (verify->parsed()) return viab::RunVerify(verify_path, verify_flags, registry);
  if (spec.empty() || out.empty()) {
    std::fprintf(stderr, "viabsolve: error: give SPEC.json and -o KERNEL.h5 (see --help)\n");
    return 2;
  }
  flags.resume_flag = resume_opt->count() > 0;
  flags.progress_lines = progress_format == "lines";
  return viab::RunSolve(spec, out, flags, registry);
}
