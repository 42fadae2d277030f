#include "solver/problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "absl/strings/str_cat.h"
#include "base/echo.h"
#include "base/status_macros.h"
#include "google/protobuf/util/json_util.h"
#include "solver/acceleration.h"
#include "solver/slice.h"
#include "solver/units.h"

namespace viab {
namespace {

using absl::InvalidArgumentError;
using absl::StrCat;

constexpr int64_t kMaxNodes = int64_t{1} << 36;
constexpr int64_t kMaxCandidates = 1 << 16;

// An enum field's number must be one the API defines: proto3 keeps unknown numbers, and a
// switch's default would silently replace them.
absl::Status CheckEnum(const std::string& field, int value, bool (*is_valid)(int)) {
  if (is_valid(value)) return absl::OkStatus();
  return InvalidArgumentError(StrCat(field, ": unknown value ", value));
}

absl::Status CheckFinite(const std::string& field, double v) {
  if (!std::isfinite(v)) return InvalidArgumentError(StrCat(field, ": must be finite, got ", v));
  return absl::OkStatus();
}

absl::StatusOr<std::vector<double>> BuildCandidates(const std::string& field,
                                                    const viab::v1::Candidates& c,
                                                    const Variable& var) {
  if (!c.name().empty() && c.name() != var.name) {
    return InvalidArgumentError(StrCat(field, ".name: '", base::Echo(c.name()),
                                       "' but the model's component is '", var.name, "'"));
  }
  absl::StatusOr<double> factor = UnitFactor(c.unit().empty() ? var.unit : c.unit(), var.unit);
  if (!factor.ok())
    return InvalidArgumentError(StrCat(field, ".unit: ", factor.status().message()));
  std::vector<double> values;
  if (c.values_size() > 0) {
    if (c.count() != 0 || c.lower() != 0 || c.upper() != 0) {
      return InvalidArgumentError(
          StrCat(field, ": give either values or lower/upper/count, not both"));
    }
    for (int k = 0; k < c.values_size(); ++k) {
      absl::Status s = CheckFinite(StrCat(field, ".values[", k, "]"), c.values(k));
      if (!s.ok()) return s;
      values.push_back(c.values(k) * *factor);
    }
  } else {
    if (c.count() == 0) {
      return InvalidArgumentError(
          StrCat(field, ": missing values, or lower/upper with count >= 1"));
    }
    for (auto [name, v] : {std::pair{"lower", c.lower()}, std::pair{"upper", c.upper()}}) {
      absl::Status s = CheckFinite(StrCat(field, ".", name), v);
      if (!s.ok()) return s;
    }
    if (c.lower() > c.upper()) {
      return InvalidArgumentError(
          StrCat(field, ": lower (", c.lower(), ") > upper (", c.upper(), ")"));
    }
    if (c.count() > kMaxCandidates) {
      return InvalidArgumentError(
          StrCat(field, ".count: ", c.count(), " is over ", kMaxCandidates));
    }
    values = Linspace(c.lower() * *factor, c.upper() * *factor, static_cast<int>(c.count()));
  }
  return values;
}

// model: the controls' owner (for `hold`); null for the disturbances, which take none.
absl::StatusOr<CandidateSet> BuildSet(
    const std::string& field, const google::protobuf::RepeatedPtrField<viab::v1::Candidates>& given,
    const std::vector<Variable>& vars, const Dynamics* model, const std::string& model_name) {
  if (given.size() != static_cast<int>(vars.size())) {
    return InvalidArgumentError(StrCat(field, ": the model has ", vars.size(),
                                       " components, the spec gives ", given.size()));
  }
  std::vector<std::vector<double>> values;
  int64_t product = 1;
  for (int j = 0; j < given.size(); ++j) {
    ASSIGN_OR_RETURN(std::vector<double> v,
                     BuildCandidates(StrCat(field, "[", j, "]"), given[j], vars[j]));
    if (given[j].hold()) {
      if (model == nullptr) {
        return InvalidArgumentError(
            StrCat(field, "[", j, "].hold: only controls hold a state (the wind holds none)"));
      }
      if (model->held_state(j) < 0) {
        return InvalidArgumentError(StrCat(field, "[", j, "].hold: model '", model_name,
                                           "' has no state that ", vars[j].name, " holds"));
      }
      v.push_back(kHold);
    }
    product *= static_cast<int64_t>(v.size());
    if (product > kMaxCandidates) {
      return InvalidArgumentError(
          StrCat(field, ": the Cartesian product has over ", kMaxCandidates, " combinations"));
    }
    values.push_back(std::move(v));
  }
  return CandidateSet(std::move(values));
}

// OUTER and INNER: one implementation, steady, with a box constraint (their soundness
// arguments bound g over a cell through the box's own geometry).
absl::Status CheckKernelAlgorithm(const viab::v1::SolverOptions& o, bool model_constraint) {
  const std::string name = o.algorithm() == viab::v1::OUTER ? "OUTER" : "INNER";
  if (o.horizon_s() > 0) {
    return InvalidArgumentError(StrCat("solver.horizon_s: the ", name,
                                       " algorithm computes a fixed point; it takes no horizon"));
  }
  if (o.acceleration() == viab::v1::TAIL_EXTRAPOLATION) {
    return InvalidArgumentError(
        StrCat("solver.acceleration: TAIL_EXTRAPOLATION is for eq. (9); the ", name,
               " algorithm reaches its fixed point exactly"));
  }
  if (o.scheme() == viab::v1::REFERENCE) {
    return InvalidArgumentError(StrCat("solver.scheme: REFERENCE is eq. (9) literally; the ", name,
                                       " algorithm has one implementation (leave scheme unset)"));
  }
  if (o.time_step() != viab::v1::TIME_STEP_UNSPECIFIED && o.time_step() != viab::v1::FIXED) {
    return InvalidArgumentError(
        StrCat("solver.time_step: the ", name,
               " algorithm takes its preset delta (leave time_step unset) or FIXED"));
  }
  if (model_constraint) {
    return InvalidArgumentError(StrCat("constraint: the ", name,
                                       " algorithm needs the BOX constraint (its soundness "
                                       "argument bounds g over a cell)"));
  }
  return absl::OkStatus();
}

}  // namespace

Boundary BoundaryFromProto(viab::v1::Boundary b) {
  switch (b) {
    case viab::v1::PERIODIC:
      return Boundary::kPeriodic;
    case viab::v1::EXTRAPOLATE:
      return Boundary::kExtrapolate;
    default:
      return Boundary::kNotViable;
  }
}

viab::v1::Boundary BoundaryToProto(Boundary b) {
  switch (b) {
    case Boundary::kPeriodic:
      return viab::v1::PERIODIC;
    case Boundary::kExtrapolate:
      return viab::v1::EXTRAPOLATE;
    case Boundary::kNotViable:
      break;
  }
  return viab::v1::NOT_VIABLE;
}

absl::StatusOr<viab::v1::ProblemSpec> ParseSpecJson(absl::string_view json) {
  viab::v1::ProblemSpec spec;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  auto status = google::protobuf::util::JsonStringToMessage(
      google::protobuf::StringPiece(json.data(), json.size()), &spec, options);
  if (!status.ok()) {
    return InvalidArgumentError(StrCat("spec JSON: ", std::string(status.message())));
  }
  return spec;
}

std::string SpecToJson(const viab::v1::ProblemSpec& spec) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(spec, &out, options);
  return out;
}

uint64_t MinimumSolverMemory(const Problem& problem) {
  const uint64_t n = static_cast<uint64_t>(problem.grid.size());
  if (problem.settings.algorithm != AlgorithmKind::kUpwind) {
    // The iterate, its filtered copy, and one byte per tabulated column (estimated as 8 per
    // node: the aircraft's 45 columns over its 10 chi_K nodes are 4.5).
    // Node-local windows (INNER): a filtered copy per further window class that some node
    // reads (at least one, at most kLocalWindowClasses - 1; 8 counted here, about what the
    // 5-axis longitudinal game reads), each column's own window while the classes are
    // chosen, and a class byte per (row, control).
    return n * (problem.settings.local_bounds ? 16 + 4 * 8 + 12 : 16);
  }
  const bool reference = problem.settings.scheme == SchemeKind::kReference;
  // reference: two double arrays (Jacobi) + g; fast: one float array (+ g for MODEL, and a
  // second one for the finite horizon's Jacobi steps).
  uint64_t per_node = reference ? 24 : 4;
  if (!reference && problem.model_constraint) per_node += 4;
  if (!reference && problem.settings.horizon > 0) per_node += 4;
  if (!reference && problem.settings.tail_extrapolation) {
    per_node += TailExtrapolation::kBytesPerNode;
  }
  return n * per_node;
}

namespace {

// The grid of the spec's axes: names checked against the model's states, units converted to
// the model's, bounds and node counts checked.
absl::StatusOr<Grid> GridFromSpec(const viab::v1::ProblemSpec& spec, const Dynamics& m) {
  const auto& states = m.states();
  std::vector<GridAxis> axes;
  double nodes = 1;
  for (int i = 0; i < spec.axes_size(); ++i) {
    const viab::v1::Axis& a = spec.axes(i);
    const std::string field = StrCat("axes[", i, "]");
    RETURN_IF_ERROR(
        CheckEnum(StrCat(field, ".boundary"), a.boundary(), viab::v1::Boundary_IsValid));
    if (!a.name().empty() && a.name() != states[i].name) {
      return InvalidArgumentError(StrCat(field, ".name: '", base::Echo(a.name()), "' but state ", i,
                                         " of model '", spec.model(), "' is '", states[i].name,
                                         "'"));
    }
    absl::StatusOr<double> factor =
        UnitFactor(a.unit().empty() ? states[i].unit : a.unit(), states[i].unit);
    if (!factor.ok()) {
      return InvalidArgumentError(StrCat(field, ".unit: ", factor.status().message()));
    }
    for (auto [name, v] : {std::pair{"lower", a.lower()}, std::pair{"upper", a.upper()}}) {
      absl::Status s = CheckFinite(StrCat(field, ".", name), v);
      if (!s.ok()) return s;
    }
    if (!(a.lower() < a.upper())) {
      return InvalidArgumentError(
          StrCat(field, ": lower (", a.lower(), ") must be below upper (", a.upper(), ")"));
    }
    if (a.nodes() < 2) {
      return InvalidArgumentError(StrCat(field, ".nodes: must be >= 2, got ", a.nodes()));
    }
    GridAxis g;
    g.name = states[i].name;
    g.unit = states[i].unit;
    g.lower = a.lower() * *factor;
    g.upper = a.upper() * *factor;
    g.nodes = static_cast<int>(a.nodes());
    g.boundary = BoundaryFromProto(a.boundary());
    nodes *= a.nodes();
    if (nodes > static_cast<double>(kMaxNodes)) {
      return absl::ResourceExhaustedError(StrCat("axes: the grid has over ", kMaxNodes, " nodes"));
    }
    axes.push_back(g);
  }
  return Grid(std::move(axes));
}

}  // namespace

std::vector<bool> IntervalControls(const Dynamics& model) {
  const int np = static_cast<int>(model.controls().size());
  std::vector<bool> out(np, false);
  if (!model.affine_in_controls()) return out;
  const Structure s = model.structure();
  for (int j = 0; j < np; ++j) {
    int driven = 0;
    for (const auto& row : s.control) driven += row[j] ? 1 : 0;
    out[j] = driven == 1;
  }
  return out;
}

namespace {

// The solver's settings from the spec's options (every field checked, the field named).
absl::StatusOr<SolverSettings> SettingsFromSpec(const viab::v1::SolverOptions& o,
                                                bool model_constraint) {
  SolverSettings s;
  RETURN_IF_ERROR(CheckEnum("solver.algorithm", o.algorithm(), viab::v1::Algorithm_IsValid));
  RETURN_IF_ERROR(CheckEnum("solver.scheme", o.scheme(), viab::v1::Scheme_IsValid));
  RETURN_IF_ERROR(CheckEnum("solver.time_step", o.time_step(), viab::v1::TimeStep_IsValid));
  RETURN_IF_ERROR(
      CheckEnum("solver.acceleration", o.acceleration(), viab::v1::Acceleration_IsValid));
  switch (o.algorithm()) {
    case viab::v1::OUTER:
      s.algorithm = AlgorithmKind::kOuter;
      break;
    case viab::v1::INNER:
      s.algorithm = AlgorithmKind::kInner;
      break;
    default:
      s.algorithm = AlgorithmKind::kUpwind;
  }
  if (s.algorithm != AlgorithmKind::kUpwind) {
    absl::Status st = CheckKernelAlgorithm(o, model_constraint);
    if (!st.ok()) return st;
  }
  if (o.interval_controls() && s.algorithm == AlgorithmKind::kUpwind) {
    return absl::InvalidArgumentError(
        "solver.interval_controls: only the OUTER algorithm takes controls as intervals (eq. 9 "
        "searches its candidates)");
  }
  s.interval_controls = o.interval_controls() && s.algorithm == AlgorithmKind::kOuter;
  if (o.local_bounds() && s.algorithm != AlgorithmKind::kInner) {
    return absl::InvalidArgumentError(
        "solver.local_bounds: only the INNER algorithm takes node-local windows (set "
        "solver.algorithm INNER)");
  }
  s.local_bounds = o.local_bounds();
  s.scheme = o.scheme() == viab::v1::REFERENCE ? SchemeKind::kReference : SchemeKind::kFast;
  switch (o.time_step()) {
    case viab::v1::GLOBAL_CFL:
      s.time_step = TimeStepKind::kGlobalCfl;
      break;
    case viab::v1::FIXED:
      s.time_step = TimeStepKind::kFixed;
      break;
    case viab::v1::LOCAL_SOLVE:
      s.time_step = TimeStepKind::kLocalSolve;
      break;
    default:
      // Unspecified: LOCAL_CFL (a finite horizon switches to GLOBAL_CFL below). LOCAL_SOLVE
      // converged in fewer sweeps on the small grids but not on the paper's (performance.md).
      s.time_step = TimeStepKind::kLocalCfl;
  }
  for (auto [name, v] : {std::pair{"solver.fixed_delta_s", o.fixed_delta_s()},
                         std::pair{"solver.tolerance", o.tolerance()},
                         std::pair{"solver.max_wall_time_s", o.max_wall_time_s()},
                         std::pair{"solver.horizon_s", o.horizon_s()}}) {
    absl::Status st = CheckFinite(name, v);
    if (!st.ok()) return st;
    if (v < 0) return InvalidArgumentError(StrCat(name, ": must be >= 0, got ", v));
  }
  if (s.time_step == TimeStepKind::kFixed) {
    if (o.fixed_delta_s() <= 0) {
      return InvalidArgumentError("solver.fixed_delta_s: must be > 0 with time_step FIXED");
    }
    s.fixed_delta = o.fixed_delta_s();
  } else if (o.fixed_delta_s() != 0) {
    return InvalidArgumentError("solver.fixed_delta_s: only with time_step FIXED");
  }
  if (o.tolerance() > 0) s.tolerance = o.tolerance();
  s.max_iterations = o.max_iterations();
  s.max_wall_time = o.max_wall_time_s();
  s.horizon = o.horizon_s();
  if (s.horizon > 0 && o.time_step() == viab::v1::LOCAL_SOLVE) {
    return InvalidArgumentError(
        "solver.time_step: LOCAL_SOLVE cannot be used with horizon_s (it has no time step; a "
        "finite horizon needs one uniform delta: use GLOBAL_CFL or FIXED)");
  }
  if (s.horizon > 0 && o.time_step() == viab::v1::LOCAL_CFL) {
    return InvalidArgumentError(
        "solver.time_step: LOCAL_CFL cannot be used with horizon_s (a finite horizon needs "
        "one uniform delta: use GLOBAL_CFL or FIXED)");
  }
  if (s.horizon > 0 && s.time_step == TimeStepKind::kLocalCfl) {
    s.time_step = TimeStepKind::kGlobalCfl;
  }
  if (o.acceleration() == viab::v1::TAIL_EXTRAPOLATION && s.horizon > 0) {
    return InvalidArgumentError(
        "solver.acceleration: TAIL_EXTRAPOLATION cannot be used with horizon_s (a finite "
        "horizon's iterates are the game's values at each time, not a tail to skip)");
  }
  // Unspecified: on wherever it applies (the reference scheme stays eq. (9) literally).
  s.tail_extrapolation = o.acceleration() != viab::v1::NO_ACCELERATION && s.horizon == 0 &&
                         s.scheme == SchemeKind::kFast && s.algorithm == AlgorithmKind::kUpwind;
  if (o.memory_budget_mib() > kMaxMemoryBudgetMib) {
    return InvalidArgumentError(StrCat("solver.memory_budget_mib: at most ", kMaxMemoryBudgetMib,
                                       " MiB, got ", o.memory_budget_mib()));
  }
  if (o.memory_budget_mib() > 0) s.memory_budget_bytes = o.memory_budget_mib() << 20;
  if (o.threads() > 1024) return InvalidArgumentError("solver.threads: at most 1024");
  s.threads = static_cast<int>(o.threads());

  return s;
}

// The state x as "name=value, ..." for an error message.
std::string StateText(const Grid& grid, absl::Span<const double> x) {
  std::string out;
  for (int i = 0; i < grid.dims(); ++i) {
    absl::StrAppend(&out, i ? ", " : "", grid.axis(i).name, "=", x[i]);
  }
  return out;
}

// The dynamics at sampled nodes of the grid (its box's corners, its centre and a fixed
// pseudo-random set) under every candidate pair, or a stride through the pairs where there are
// more than the evaluations allow: f must be finite there, its rate max sum_i |f_i| / h_i below
// kMaxDynamicsRate, and a FIXED step of eq. (9) within the CFL bound 1 / rate. The nodes are a
// sample: what passes here may still be refused by the scheme's check over every node, but
// what is refused here would be refused there too (after the tabulation), or would give a
// kernel of non-finite values.
absl::Status CheckDynamicsOnTheBox(const Problem& p) {
  constexpr int64_t kMaxEvaluations = int64_t{1} << 18;
  constexpr int kRandomNodes = 64;
  const Grid& grid = p.grid;
  const int n = grid.dims();
  std::vector<int64_t> nodes;
  std::vector<int> index(static_cast<size_t>(n));
  for (int64_t c = 0; c < (int64_t{1} << n); ++c) {
    for (int i = 0; i < n; ++i) index[i] = (c >> i) & 1 ? grid.nodes(i) - 1 : 0;
    nodes.push_back(grid.Flatten(index));
  }
  for (int i = 0; i < n; ++i) index[i] = grid.nodes(i) / 2;
  nodes.push_back(grid.Flatten(index));
  std::mt19937_64 rng(20261222);  // fixed: the same spec is always judged alike
  std::uniform_int_distribution<int64_t> any(0, grid.size() - 1);
  for (int k = 0; k < kRandomNodes; ++k) nodes.push_back(any(rng));

  const int64_t pairs = p.controls.size() * p.disturbances.size();
  const int64_t per_node =
      std::max<int64_t>(1, kMaxEvaluations / static_cast<int64_t>(nodes.size()));
  const int64_t stride = std::max<int64_t>(1, pairs / per_node);
  const bool upwind_fixed = p.settings.algorithm == AlgorithmKind::kUpwind &&
                            p.settings.time_step == TimeStepKind::kFixed;
  std::vector<double> x(static_cast<size_t>(n)), f(static_cast<size_t>(n));
  std::vector<double> u(static_cast<size_t>(p.controls.components()));
  std::vector<double> v(static_cast<size_t>(p.disturbances.components()));
  for (int64_t node : nodes) {
    grid.Coordinates(node, absl::MakeSpan(x));
    double rate = 0;
    for (int64_t k = 0; k < pairs; k += stride) {
      p.controls.Combination(k / p.disturbances.size(), absl::MakeSpan(u));
      p.disturbances.Combination(k % p.disturbances.size(), absl::MakeSpan(v));
      p.model->Evaluate(x, u, v, absl::MakeSpan(f));
      double r = 0;
      for (int i = 0; i < n; ++i) {
        if (!std::isfinite(f[i])) {
          return InvalidArgumentError(StrCat(
              "parameters: model '", p.model_name, "' is not finite on the box: the rate of ",
              grid.axis(i).name, " is ", f[i], " at ", StateText(grid, x),
              " (check the model's parameters and the axes' bounds)"));
        }
        r += std::abs(f[i]) / grid.spacing(i);
      }
      rate = std::max(rate, r);
    }
    if (!(rate <= kMaxDynamicsRate)) {
      return InvalidArgumentError(
          StrCat("parameters: model '", p.model_name, "' moves the state by ", rate,
                 " grid cells per second at ", StateText(grid, x), ", over the limit of ",
                 kMaxDynamicsRate, " (check the model's parameters)"));
    }
    if (upwind_fixed && rate > 0 && p.settings.fixed_delta * rate > 1 + 1e-12) {
      return InvalidArgumentError(StrCat(
          "solver.fixed_delta_s: ", p.settings.fixed_delta,
          " s violates the CFL condition of this grid (largest stable step at most ", 1 / rate,
          " s, at ", StateText(grid, x), "); use a smaller step or time_step GLOBAL_CFL"));
    }
  }
  return absl::OkStatus();
}

// A composite's parts (docs/solver.md, "Composite kernels"): each a problem of its own whose
// axes are whole-game axes by name, with the same unit and boundary, inside the whole box,
// each owned by at most one part. The whole game's solver passes threads and
// memory_budget_mib down and takes nothing else.
absl::Status BuildParts(const viab::v1::ProblemSpec& spec, const ModelRegistry& registry,
                        Problem& whole) {
  viab::v1::SolverOptions rest = spec.solver();
  rest.clear_threads();
  rest.clear_memory_budget_mib();
  if (rest.ByteSizeLong() != 0) {
    return InvalidArgumentError(
        "solver: a composite's whole game takes only threads and memory_budget_mib (each part "
        "says how it is solved in parts[i].solver)");
  }
  // The parts' product lives in the whole box; a model constraint of the whole game would cut
  // it further, unseen by any part.
  if (whole.model_constraint) {
    return InvalidArgumentError(
        "constraint: a composite's whole game is constrained to its box (BOX); a part may take "
        "its own model's constraint (parts[i].constraint)");
  }
  const Grid& grid = whole.grid;
  std::vector<int> owner(static_cast<size_t>(grid.dims()), -1);
  for (int i = 0; i < spec.parts_size(); ++i) {
    const std::string field = StrCat("parts[", i, "]");
    viab::v1::ProblemSpec part_spec = spec.parts(i);
    if (part_spec.parts_size() > 0) {
      return InvalidArgumentError(StrCat(field, ".parts: a part has no parts of its own"));
    }
    if (part_spec.has_verify()) {
      return InvalidArgumentError(StrCat(
          field, ".verify: a part is not verified inside a composite (solve its spec alone)"));
    }
    viab::v1::SolverOptions* o = part_spec.mutable_solver();
    if (o->threads() == 0) o->set_threads(spec.solver().threads());
    if (o->memory_budget_mib() == 0) o->set_memory_budget_mib(spec.solver().memory_budget_mib());
    absl::StatusOr<Problem> part = BuildProblem(part_spec, registry);
    if (!part.ok()) {
      return absl::Status(part.status().code(), StrCat(field, ".", part.status().message()));
    }
    for (int j = 0; j < part->grid.dims(); ++j) {
      const GridAxis& a = part->grid.axis(j);
      const std::string af = StrCat(field, ".axes[", j, "]");
      const int w = AxisIndex(grid, a.name);
      if (w < 0) {
        std::string names;
        for (const GridAxis& b : grid.axes())
          absl::StrAppend(&names, names.empty() ? "" : ", ", b.name);
        return InvalidArgumentError(StrCat(af, ".name: '", a.name,
                                           "' is not an axis of the whole game (model '",
                                           whole.model_name, "': ", names, ")"));
      }
      const GridAxis& b = grid.axis(w);
      if (a.unit != b.unit) {
        return InvalidArgumentError(StrCat(af, ".unit: model '", part->model_name, "' measures ",
                                           a.name, " in '", a.unit,
                                           "', the whole game's model in '", b.unit, "'"));
      }
      if (a.boundary != b.boundary) {
        return InvalidArgumentError(StrCat(af, ".boundary: ", BoundaryName(a.boundary),
                                           ", the whole game's axis is ",
                                           BoundaryName(b.boundary)));
      }
      const double slack = 1e-9 * (b.upper - b.lower);
      if (a.lower < b.lower - slack || a.upper > b.upper + slack ||
          (a.boundary == Boundary::kPeriodic && (a.lower != b.lower || a.upper != b.upper))) {
        return InvalidArgumentError(
            StrCat(af, ": [", a.lower, ", ", a.upper, "] ", a.unit,
                   " is not inside the whole game's box [", b.lower, ", ", b.upper, "] on ", a.name,
                   a.boundary == Boundary::kPeriodic ? " (a periodic axis: the same box)" : ""));
      }
      if (owner[w] >= 0) {
        return InvalidArgumentError(StrCat(af, ".name: ", a.name, " is owned by parts[", owner[w],
                                           "] already (each axis by one part at most)"));
      }
      owner[w] = i;
    }
    whole.parts.push_back(*std::move(part));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Problem> BuildProblem(const viab::v1::ProblemSpec& spec,
                                     const ModelRegistry& registry) {
  Problem p;
  if (spec.name().size() > kMaxSpecNameBytes) {
    return InvalidArgumentError(
        StrCat("name: ", spec.name().size(), " bytes, over the limit of ", kMaxSpecNameBytes));
  }
  if (spec.has_verify()) {
    const viab::v1::VerifySpec& v = spec.verify();
    if (v.samples() < 1 || v.samples() > 10'000'000) {
      return InvalidArgumentError(
          StrCat("verify.samples: must be in [1, 10000000] starts per class, got ", v.samples()));
    }
    if (!std::isfinite(v.horizon_s()) || v.horizon_s() < 0) {
      return InvalidArgumentError(
          StrCat("verify.horizon_s: must be finite and >= 0 s (0: 100 s), got ", v.horizon_s()));
    }
  }
  p.spec = spec;
  p.name = spec.name();
  if (spec.model().empty()) return InvalidArgumentError("model: missing (the model's name)");
  p.model_name = spec.model();
  for (const auto& [k, v] : spec.parameters()) p.parameters[k] = v;
  ASSIGN_OR_RETURN(std::unique_ptr<Dynamics> model, registry.Create(spec.model(), p.parameters));
  p.model = std::shared_ptr<const Dynamics>(std::move(model));
  const Dynamics& m = *p.model;

  const auto& states = m.states();
  if (spec.axes_size() != static_cast<int>(states.size())) {
    return InvalidArgumentError(StrCat("axes: model '", spec.model(), "' has ", states.size(),
                                       " states, the spec gives ", spec.axes_size(), " axes"));
  }
  if (states.size() > kMaxStates) {
    return InvalidArgumentError(StrCat("axes: at most ", kMaxStates, " states are supported"));
  }
  ASSIGN_OR_RETURN(p.grid, GridFromSpec(spec, m));

  ASSIGN_OR_RETURN(CandidateSet controls,
                   BuildSet("controls", spec.controls(), m.controls(), &m, spec.model()));
  p.controls = std::move(controls);
  ASSIGN_OR_RETURN(CandidateSet disturbances, BuildSet("disturbances", spec.disturbances(),
                                                       m.disturbances(), nullptr, spec.model()));
  p.disturbances = std::move(disturbances);

  // Hold candidates resolve inside the model, so that every scheme evaluates them alike.
  if (p.controls.has_hold()) p.model = std::make_shared<HoldingDynamics>(p.model, p.controls);

  RETURN_IF_ERROR(CheckEnum("constraint", spec.constraint(), viab::v1::Constraint_IsValid));
  p.model_constraint = spec.constraint() == viab::v1::MODEL;
  if (p.model_constraint && !m.has_constraint()) {
    return InvalidArgumentError(
        StrCat("constraint: model '", spec.model(), "' has no constraint function of its own"));
  }

  ASSIGN_OR_RETURN(SolverSettings settings, SettingsFromSpec(spec.solver(), p.model_constraint));
  p.settings = std::move(settings);
  const SolverSettings& s = p.settings;
  if (spec.parts_size() > 0) {
    RETURN_IF_ERROR(CheckDynamicsOnTheBox(p));
    RETURN_IF_ERROR(BuildParts(spec, registry, p));
    return p;
  }

  const uint64_t need = MinimumSolverMemory(p);
  if (need > s.memory_budget_bytes) {
    return absl::ResourceExhaustedError(
        StrCat("axes: the grid of ", p.grid.size(), " nodes needs ", need >> 20, " MiB with the ",
               SchemeName(s.scheme), " scheme, over the memory budget of ",
               s.memory_budget_bytes >> 20, " MiB (solver.memory_budget_mib)"));
  }
  RETURN_IF_ERROR(CheckDynamicsOnTheBox(p));
  return p;
}

}  // namespace viab
