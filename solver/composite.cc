#include "solver/composite.h"

#include <algorithm>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "solver/discriminating_scheme.h"
#include "solver/slice.h"

namespace viab {
namespace {

using absl::StrCat;

// The part owning whole-game axis w, or -1.
int Owner(const std::vector<KernelPart>& parts, int w) {
  for (size_t p = 0; p < parts.size(); ++p) {
    for (int a : parts[p].axes) {
      if (a == w) return static_cast<int>(p);
    }
  }
  return -1;
}

int Find(const std::vector<Variable>& vars, const std::string& name) {
  for (size_t i = 0; i < vars.size(); ++i) {
    if (vars[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

// [lo, hi] contains [a, b] up to rounding of the unit conversions.
bool Covers(double lo, double hi, double a, double b) {
  const double slack = 1e-9 * std::max({1.0, std::abs(a), std::abs(b)});
  return lo <= a + slack && hi >= b - slack;
}

std::string Range(double lo, double hi) { return StrCat("[", lo, ", ", hi, "]"); }

// Why the parts' coupling and inputs do not back the bracket `inner` (true) or outer; "" if
// they do. A coupling input is a part's control or disturbance named after a whole-game state.
std::string CouplingGap(const Kernel& whole, const std::vector<KernelPart>& parts, bool inner) {
  const Grid& g = whole.grid;
  if (inner) {
    std::vector<std::string> unowned = UnownedAxes(g, parts);
    if (!unowned.empty()) {
      return StrCat("no part keeps ", absl::StrJoin(unowned, ", "),
                    " in its box (an inner kernel needs every axis owned)");
    }
  }
  for (size_t p = 0; p < parts.size(); ++p) {
    const Kernel& k = parts[p].kernel;
    const std::string who = StrCat("parts[", p, "] (", k.model, ")");
    // The coupling inputs: the adversary's for inner, the pilot's for outer.
    const std::vector<Variable>& wrong = inner ? k.control_variables : k.disturbance_variables;
    for (const Variable& v : wrong) {
      if (AxisIndex(g, v.name) >= 0) {
        return StrCat(
            who, " takes the state ", v.name, " as a ",
            inner ? "control (cooperative coupling)" : "disturbance (adversarial coupling)",
            ": not ", inner ? "an inner" : "an outer", " bracket");
      }
    }
    const std::vector<Variable>& coupled = inner ? k.disturbance_variables : k.control_variables;
    const CandidateSet& set = inner ? k.disturbances : k.controls;
    for (size_t c = 0; c < coupled.size(); ++c) {
      const int w = AxisIndex(g, coupled[c].name);
      if (w < 0) continue;
      const int q = Owner(parts, w);
      if (q == static_cast<int>(p)) {
        return StrCat(who, " takes its own state ", coupled[c].name, " as a coupling input");
      }
      const GridAxis& box =
          q >= 0 ? parts[q].kernel.grid.axis(AxisIndex(parts[q].kernel.grid, coupled[c].name))
                 : g.axis(w);
      const double lo = set.lower(static_cast<int>(c)), hi = set.upper(static_cast<int>(c));
      if (!Covers(lo, hi, box.lower, box.upper)) {
        return StrCat(who, "'s coupling range for ", coupled[c].name, ", ", Range(lo, hi), " ",
                      coupled[c].unit, ", does not contain ",
                      q >= 0 ? StrCat("parts[", q, "]'s box ") : "the whole game's box ",
                      Range(box.lower, box.upper));
      }
    }
    // The game's own inputs: a part's adversary at least the whole's for inner, at most for
    // outer; a part's pilot at least the whole's for outer.
    for (auto [vars, set, mine, label] :
         {std::tuple{&whole.disturbance_variables, &whole.disturbances, true, "disturbance"},
          std::tuple{&whole.control_variables, &whole.controls, false, "control"}}) {
      if (inner && !mine) continue;
      const std::vector<Variable>& part_vars = mine ? k.disturbance_variables : k.control_variables;
      const CandidateSet& part_set = mine ? k.disturbances : k.controls;
      for (size_t j = 0; j < vars->size(); ++j) {
        const int c = Find(part_vars, (*vars)[j].name);
        if (c < 0) continue;
        const double lo = part_set.lower(c), hi = part_set.upper(c);
        const double wl = set->lower(static_cast<int>(j)), wh = set->upper(static_cast<int>(j));
        const bool ok = inner || !mine ? Covers(lo, hi, wl, wh) : Covers(wl, wh, lo, hi);
        if (!ok) {
          return StrCat(who, "'s ", label, " ", (*vars)[j].name, " ranges over ", Range(lo, hi),
                        ", the whole game's over ", Range(wl, wh), " (",
                        inner || !mine ? "it must cover it" : "it must lie inside it", ")");
        }
      }
    }
  }
  return "";
}

}  // namespace

double CompositeValue(const CompositeParts& composite, absl::Span<const double> x) {
  double v = -std::numeric_limits<double>::infinity();
  double y[kMaxStates];
  for (const KernelPart& part : composite.parts) {
    const size_t n = part.axes.size();
    for (size_t j = 0; j < n; ++j) y[j] = x[part.axes[j]];
    v = std::max(v, part.kernel.Value(absl::MakeConstSpan(y, n)));
  }
  return v;
}

absl::Status AttachPartModels(Kernel& kernel, const ModelRegistry& registry) {
  if (kernel.composite == nullptr) return absl::OkStatus();
  auto parts = std::make_shared<CompositeParts>(*kernel.composite);
  for (size_t i = 0; i < parts->parts.size(); ++i) {
    KernelPart& part = parts->parts[i];
    absl::StatusOr<std::unique_ptr<Dynamics>> model =
        registry.Create(part.kernel.model, part.kernel.parameters);
    if (!model.ok()) {
      return absl::Status(model.status().code(),
                          StrCat("parts[", i, "]: model: ", model.status().message()));
    }
    if ((*model)->states().size() != part.axes.size()) {
      return absl::DataLossError(StrCat("parts[", i, "]: model ", part.kernel.model, " has ",
                                        (*model)->states().size(), " states, the part ",
                                        part.axes.size(), " axes"));
    }
    part.model = std::shared_ptr<const Dynamics>(*std::move(model));
  }
  kernel.composite = std::move(parts);
  return absl::OkStatus();
}

absl::StatusOr<CompositeCertifiedChoice> CompositeCertified(const Kernel& kernel,
                                                            absl::Span<const double> x) {
  const auto refused = [](const std::string& why) {
    return absl::FailedPreconditionError(StrCat("policy.rule CERTIFIED: ", why));
  };
  if (kernel.composite == nullptr) return refused("not a composite kernel");
  if (kernel.stats.soundness != Soundness::kInner) {
    return refused(StrCat("the composite is not inner (", kernel.stats.soundness_note,
                          "): its parts' strategies certify nothing for the whole game"));
  }
  const std::vector<KernelPart>& parts = kernel.composite->parts;
  const double delta = parts[0].kernel.stats.delta_min;
  for (size_t i = 0; i < parts.size(); ++i) {
    const SolveStats& s = parts[i].kernel.stats;
    if (s.delta_min != delta || s.delta_max != delta) {
      return refused(StrCat("the parts' deltas differ (parts[0] ", delta, " s, parts[", i, "] ",
                            s.delta_min,
                            " s): one command held for one delta certifies only "
                            "parts solved with the same one (parts[i].solver.fixed_delta_s)"));
    }
  }
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].model == nullptr) return refused(StrCat("parts[", i, "]'s model is not loaded"));
  }
  const int nu = kernel.controls.components();
  CompositeCertifiedChoice out;
  out.u.assign(static_cast<size_t>(nu), 0.0);
  std::vector<bool> set(static_cast<size_t>(nu), false);
  out.reached = -std::numeric_limits<double>::infinity();
  double y[kMaxStates];
  for (size_t i = 0; i < parts.size(); ++i) {
    const KernelPart& part = parts[i];
    absl::StatusOr<std::shared_ptr<const CertifiedStrategy>> strategy =
        CertifiedStrategy::Of(part.kernel, *part.model);
    if (!strategy.ok()) {
      return absl::Status(strategy.status().code(),
                          StrCat("parts[", i, "]: ", strategy.status().message()));
    }
    for (size_t j = 0; j < part.axes.size(); ++j) y[j] = x[part.axes[j]];
    const CertifiedStrategy::Choice c =
        (*strategy)->At(*part.model, part.kernel.values, absl::MakeConstSpan(y, part.axes.size()));
    out.reached = std::max(out.reached, c.choice.reached);
    for (size_t j = 0; j < part.kernel.control_variables.size(); ++j) {
      const int w = Find(kernel.control_variables, part.kernel.control_variables[j].name);
      if (w < 0) {
        return refused(StrCat("parts[", i, "]'s control ", part.kernel.control_variables[j].name,
                              " is no control of the whole game"));
      }
      out.u[w] = c.u[j];
      set[w] = true;
    }
  }
  for (int w = 0; w < nu; ++w) {
    if (set[w]) continue;
    const std::vector<double>& only = kernel.controls.values(w);
    if (only.size() != 1 || IsHold(only[0])) {
      return refused(StrCat("the whole game's control ", kernel.control_variables[w].name,
                            " belongs to no part and has ", only.size(),
                            " candidates (give it one value)"));
    }
    out.u[w] = only[0];
  }
  return out;
}

void ValueRange(const Kernel& kernel, float* lo, float* hi) {
  *lo = 0;
  *hi = 0;
  if (kernel.composite != nullptr) {
    bool first = true;
    for (const KernelPart& part : kernel.composite->parts) {
      float a = 0, b = 0;
      ValueRange(part.kernel, &a, &b);
      *lo = first ? a : std::max(*lo, a);
      *hi = first ? b : std::max(*hi, b);
      first = false;
    }
    return;
  }
  if (kernel.values.empty()) return;
  auto [a, b] = std::minmax_element(kernel.values.begin(), kernel.values.end());
  *lo = *a;
  *hi = *b;
}

absl::StatusOr<std::vector<int>> PartAxes(const Grid& whole, const Grid& part) {
  std::vector<int> out;
  for (int j = 0; j < part.dims(); ++j) {
    const int w = AxisIndex(whole, part.axis(j).name);
    if (w < 0) {
      return absl::InvalidArgumentError(
          StrCat("part axis ", j, " '", part.axis(j).name, "' is not an axis of the whole game"));
    }
    out.push_back(w);
  }
  return out;
}

std::vector<std::string> UnownedAxes(const Grid& whole, const std::vector<KernelPart>& parts) {
  std::vector<std::string> out;
  for (int w = 0; w < whole.dims(); ++w) {
    if (Owner(parts, w) < 0) out.push_back(whole.axis(w).name);
  }
  return out;
}

CompositeLabel LabelComposite(const Kernel& whole, const std::vector<KernelPart>& parts) {
  CompositeLabel label;
  if (parts.empty()) {
    label.note = "a composite without parts";
    return label;
  }
  bool all_inner = true, all_outer = true;
  for (const KernelPart& p : parts) {
    all_inner = all_inner && p.kernel.stats.soundness == Soundness::kInner;
    all_outer = all_outer && p.kernel.stats.soundness == Soundness::kOuter;
  }
  if (!all_inner && !all_outer) {
    std::vector<std::string> each;
    for (size_t p = 0; p < parts.size(); ++p) {
      each.push_back(StrCat("parts[", p, "] ", SoundnessName(parts[p].kernel.stats.soundness)));
    }
    label.note =
        StrCat("the parts' classes differ or none carries a claim (", absl::StrJoin(each, ", "),
               "): the product is inner only if every part is, outer only if every part is");
    return label;
  }
  label.note = CouplingGap(whole, parts, all_inner);
  if (label.note.empty()) label.soundness = all_inner ? Soundness::kInner : Soundness::kOuter;
  return label;
}

absl::StatusOr<Kernel> MakeCompositeKernel(const Problem& problem, std::vector<Kernel> kernels) {
  if (kernels.empty() || kernels.size() > problem.parts.size()) {
    return absl::InternalError(
        StrCat("composite: ", kernels.size(), " kernels for ", problem.parts.size(), " parts"));
  }
  const size_t solved = kernels.size();
  Kernel k = KernelFromValues(problem, {}, SolveStats{}, solved == problem.parts.size());
  auto composite = std::make_shared<CompositeParts>();
  SolveStats& s = k.stats;
  s.kernel_fraction = 1;
  std::vector<std::string> about;
  for (size_t i = 0; i < kernels.size(); ++i) {
    absl::StatusOr<std::vector<int>> axes = PartAxes(problem.grid, kernels[i].grid);
    if (!axes.ok()) return absl::InternalError(StrCat("parts[", i, "]: ", axes.status().message()));
    const SolveStats& p = kernels[i].stats;
    k.complete = k.complete && kernels[i].complete;
    if (i == 0) {
      s.algorithm = p.algorithm;
      s.scheme = p.scheme;
      s.time_step = p.time_step;
      s.bounds = p.bounds;
      s.delta_min = p.delta_min;
      s.delta_max = p.delta_max;
    } else {
      if (p.algorithm != s.algorithm) s.algorithm = AlgorithmKind::kUpwind;
      if (p.bounds != s.bounds) s.bounds = "";
      s.delta_min = std::min(s.delta_min, p.delta_min);
      s.delta_max = std::max(s.delta_max, p.delta_max);
    }
    s.threads = std::max(s.threads, p.threads);
    s.iterations += p.iterations;
    s.setup_seconds += p.setup_seconds;
    s.wall_seconds += p.wall_seconds;
    s.residual = std::max(s.residual, p.residual);
    s.tolerance = std::max(s.tolerance, p.tolerance);
    s.kernel_fraction *= p.kernel_fraction;
    std::vector<std::string> names;
    for (const GridAxis& a : kernels[i].grid.axes()) names.push_back(a.name);
    about.push_back(StrCat("part ", i, " ", kernels[i].model, " (", absl::StrJoin(names, ", "),
                           "; ", AlgorithmName(p.algorithm), ", ", SoundnessName(p.soundness), ", ",
                           kernels[i].grid.size(), " nodes, ", 100 * p.kernel_fraction,
                           " % viable)"));
    // The part's model as solved: its certified strategy (Verify, CERTIFIED) needs it.
    composite->parts.push_back({std::move(kernels[i]), *std::move(axes), problem.parts[i].model});
  }
  // Each part stops for its own reason; the composite is as finished as its least one.
  s.stop_reason = StopReason::kFixedPoint;
  for (const KernelPart& part : composite->parts) {
    const StopReason r = part.kernel.stats.stop_reason;
    if (r != StopReason::kFixedPoint) s.stop_reason = r;
  }
  const std::vector<std::string> unowned = UnownedAxes(problem.grid, composite->parts);
  s.description =
      StrCat("composite of ", composite->parts.size(),
             " parts, V the largest of their values: ", absl::StrJoin(about, "; "),
             unowned.empty() ? "" : StrCat("; unowned axes: ", absl::StrJoin(unowned, ", ")));
  const CompositeLabel label = LabelComposite(k, composite->parts);
  s.soundness = label.soundness;
  s.soundness_note = label.note;
  if (!k.complete) {
    const size_t done = solved - (composite->parts.back().kernel.complete ? 0 : 1);
    s.soundness = Soundness::kNone;
    s.soundness_note = StrCat("a checkpoint: ", done, " of ", problem.parts.size(),
                              " parts solved (resume the solve)");
    s.stop_reason = StopReason::kCheckpoint;
  }
  // The viable nodes of the product of the parts' grids.
  double product = 1;
  for (const KernelPart& part : composite->parts) product *= part.kernel.stats.kernel_nodes;
  s.kernel_nodes = static_cast<int64_t>(std::min(product, 9e18));
  k.composite = std::move(composite);
  return k;
}

absl::StatusOr<std::optional<Kernel>> SolveComposite(const Problem& problem,
                                                     const SolveControl& control,
                                                     const Kernel* resume, bool root,
                                                     const SolvePartFn& solve_part) {
  const size_t count = problem.parts.size();
  const std::vector<KernelPart>* resumed = nullptr;
  if (resume != nullptr) {
    if (resume->composite == nullptr) {
      return absl::InvalidArgumentError(
          "resume: the checkpoint is a single game's, the spec a composite's (solve without "
          "resume)");
    }
    if (resume->model != problem.model_name || resume->composite->parts.size() > count) {
      return absl::InvalidArgumentError(
          StrCat("resume: the checkpoint is a composite of model '", resume->model, "' with ",
                 resume->composite->parts.size(), " parts, the spec of '", problem.model_name,
                 "' with ", count));
    }
    resumed = &resume->composite->parts;
  }
  std::vector<Kernel> kernels;  // the parts done (on the root)
  uint64_t sweeps_before = 0;   // their sweeps
  for (size_t i = 0; i < count; ++i) {
    const Problem& part = problem.parts[i];
    const std::string which = StrCat("parts[", i, "] (", part.model_name, "): ");
    const Kernel* from = nullptr;
    if (resumed != nullptr && i < resumed->size()) {
      from = &(*resumed)[i].kernel;
      if (absl::Status s = CheckResumable(part, *from); !s.ok()) {
        return absl::Status(s.code(), StrCat(which, s.message()));
      }
      if (from->complete) {  // solved before the interruption: kept as it is
        if (root) kernels.push_back(*from);
        sweeps_before += from->stats.iterations;
        continue;
      }
    }
    SolveControl each;
    each.stop = control.stop;
    const uint32_t index = static_cast<uint32_t>(i);
    if (control.on_progress) {
      each.on_progress = [&control, index, count, sweeps_before, &part](const Progress& p) {
        Progress tagged = p;
        tagged.part = index;
        tagged.parts = static_cast<uint32_t>(count);
        tagged.part_model = part.model_name;
        tagged.iteration += sweeps_before;
        control.on_progress(tagged);
      };
    }
    if (control.on_checkpoint) {
      each.checkpoint_seconds = control.checkpoint_seconds;
      each.on_checkpoint = [&control, &problem, &kernels](const Kernel& iterate) {
        std::vector<Kernel> partial = kernels;
        partial.push_back(iterate);
        absl::StatusOr<Kernel> made = MakeCompositeKernel(problem, std::move(partial));
        if (made.ok()) control.on_checkpoint(*made);
      };
    }
    absl::StatusOr<std::optional<Kernel>> k = solve_part(part, each, from);
    if (!k.ok()) return absl::Status(k.status().code(), StrCat(which, k.status().message()));
    const bool interrupted = k->has_value() && !(*k)->complete;
    if (root && k->has_value()) {
      sweeps_before += (*k)->stats.iterations;
      kernels.push_back(**std::move(k));
    }
    if (interrupted) break;  // the composite so far: a checkpoint
  }
  if (!root) return std::optional<Kernel>();
  absl::StatusOr<Kernel> made = MakeCompositeKernel(problem, std::move(kernels));
  if (!made.ok()) return made.status();
  return std::optional<Kernel>(*std::move(made));
}

}  // namespace viab
