#include "solver/feedback.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "solver/composite.h"
#include "solver/discriminating_scheme.h"
#include "solver/name_table.h"

namespace viab {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One decision's working set: the candidates as flat rows, the model and the kernel.
class Decision {
 public:
  Decision(const Kernel& kernel, const Dynamics& model, absl::Span<const double> x, double tau,
           const CandidateSet& controls, const CandidateSet& disturbances,
           const FeedbackPolicy& policy, const FeedbackStop& stop)
      : kernel_(kernel), model_(model), x_(x.begin(), x.end()), tau_(tau), stop_(stop) {
    // Flat rows (one allocation each): plain feedback is the service's hot path.
    nu_ = model.controls().size();
    nv_ = model.disturbances().size();
    num_controls_ = static_cast<size_t>(controls.size());
    controls_.resize(num_controls_ * nu_);
    for (size_t a = 0; a < num_controls_; ++a) {
      const absl::Span<double> u = absl::MakeSpan(controls_.data() + a * nu_, nu_);
      controls.Combination(static_cast<int64_t>(a), u);
      ResolveHold(model, controls, x, u);  // held at x
    }
    game_disturbances_ = disturbances.size();
    num_disturbances_ = static_cast<size_t>(disturbances.size());
    disturbances_.resize((num_disturbances_ + 1) * nv_);
    for (size_t b = 0; b < num_disturbances_; ++b) {
      disturbances.Combination(static_cast<int64_t>(b),
                               absl::MakeSpan(disturbances_.data() + b * nv_, nv_));
    }
    if (!policy.extra_disturbance.empty()) {
      std::copy(policy.extra_disturbance.begin(), policy.extra_disturbance.end(),
                disturbances_.begin() + num_disturbances_ * nv_);
      ++num_disturbances_;
    }
    steps_ = policy.rule == FeedbackRule::kPlain
                 ? 1
                 : std::max(1, static_cast<int>(std::lround(policy.lookahead / tau)));
    f_.resize(x_.size());
    y_.resize(x_.size());
  }

  size_t controls() const { return num_controls_; }
  // Whether the caller's stop hook fired: every result since is incomplete.
  bool stopped() const { return stopped_; }
  size_t disturbances() const { return num_disturbances_; }
  size_t game_disturbances() const { return static_cast<size_t>(game_disturbances_); }
  absl::Span<const double> control(size_t a) const {
    return absl::MakeConstSpan(controls_.data() + a * nu_, nu_);
  }
  absl::Span<const double> disturbance(size_t b) const {
    return absl::MakeConstSpan(disturbances_.data() + b * nv_, nv_);
  }

  // Eq. (12)'s points x + tau f(x, u_a, v_b), [(a * nw + b) * n + i], the model's whole table
  // in one call (Dynamics::EvaluateTable shares its work across the pairs). They are every
  // look-ahead's first step too.
  void Points() {
    const size_t n = x_.size(), cells = num_controls_ * num_disturbances_;
    first_.resize(cells * n);
    model_.EvaluateTable(x_, controls_,
                         absl::MakeConstSpan(disturbances_.data(), num_disturbances_ * nv_),
                         absl::MakeSpan(first_));
    for (size_t c = 0; c < cells; ++c) {
      double* y = first_.data() + c * n;
      for (size_t i = 0; i < n; ++i) y[i] = x_[i] + tau_ * y[i];
    }
  }
  absl::Span<const double> point(size_t a, size_t b) const {
    const size_t n = x_.size();
    return absl::MakeConstSpan(first_.data() + (a * num_disturbances_ + b) * n, n);
  }

  // Eq. (12)'s table V(x + tau f(x, u_a, v_b)), every entry (the look-ahead rules rank them
  // all). Needs Points().
  std::vector<double> Table() {
    const size_t nu = num_controls_, nw = num_disturbances_;
    std::vector<double> table(nu * nw);
    for (size_t a = 0; a < nu; ++a) {
      for (size_t b = 0; b < nw; ++b) {
        if (Tick()) return table;
        table[a * nw + b] = kernel_.Value(point(a, b));
      }
    }
    table_ = table;
    return table;
  }

  // Eq. (12)'s command (the first control whose max over the disturbances is within
  // `tolerance` of the least) and eq. (13)'s disturbance (the first of the game's whose min
  // over the controls is greatest), interpolating only the entries that can still decide
  // them (branch and bound; needs Points()). Row 0, then column 0, then the rest row by row;
  // an entry is skipped once its row's running max exceeds the least complete row max plus
  // `tolerance` (the row cannot be chosen: its max only grows, the least only falls) and its
  // column's running min is below the greatest complete column min (likewise). A row or
  // column that is never cut is complete, and a cut one was worse than the final choice, so
  // the command, the disturbance and both values are the full table's (FeedbackTest.
  // BranchAndBoundIsTheFullTable). `rows` false: eq. (13) alone (the command is decided
  // elsewhere).
  struct Choice {
    size_t control = 0, wind = 0;
    double minmax = kInf, maxmin = -kInf;
    int tied = 0;
  };
  Choice BranchAndBound(bool rows, double tolerance) {
    const size_t na = num_controls_, nw = num_disturbances_, game = game_disturbances();
    row_max_.assign(na, -kInf);
    col_min_.assign(game, kInf);
    row_cut_.assign(na, rows ? 0 : 1);
    col_cut_.assign(game, 0);
    double best = kInf, best_col = -kInf;
    auto visit = [&](size_t a, size_t b) {
      if (row_cut_[a] && (b >= game || col_cut_[b])) return;
      if (Tick()) return;
      const double value = kernel_.Value(point(a, b));
      row_max_[a] = std::max(row_max_[a], value);
      if (row_max_[a] > best + tolerance) row_cut_[a] = 1;
      if (b < game) {
        col_min_[b] = std::min(col_min_[b], value);
        if (col_min_[b] < best_col) col_cut_[b] = 1;
      }
    };
    for (size_t b = 0; b < nw; ++b) visit(0, b);
    if (!row_cut_[0]) best = row_max_[0];
    for (size_t a = 1; a < na; ++a) visit(a, 0);
    if (game > 0) best_col = col_min_[0];  // column 0 is complete (it cannot be cut yet)
    for (size_t a = 1; a < na; ++a) {
      for (size_t b = 1; b < nw; ++b) visit(a, b);
      if (!row_cut_[a]) best = std::min(best, row_max_[a]);
    }
    Choice c;
    if (rows) {
      c.control = na;
      for (size_t a = 0; a < na; ++a) {
        if (row_cut_[a] || row_max_[a] > best + tolerance) continue;
        if (c.control == na) c.control = a;
        ++c.tied;
      }
      c.minmax = row_max_[c.control];
    }
    c.wind = game;
    for (size_t b = 0; b < game; ++b) {
      if (!col_cut_[b]) c.maxmin = std::max(c.maxmin, col_min_[b]);
    }
    for (size_t b = 0; b < game && c.wind == game; ++b) {
      if (!col_cut_[b] && col_min_[b] == c.maxmin) c.wind = b;
    }
    return c;
  }

  // The look-ahead of command u under every disturbance: the worst V along each, and V at
  // each one's end.
  struct Ahead {
    std::vector<double> along, end;
    std::vector<double> end_energy;  // the model's energy at each one's end (if it has one)
    double worst_along() const { return *std::max_element(along.begin(), along.end()); }
    // Beyond the kernel only (V clamped at 0): every end inside it is as good as another.
    double worst_end() const { return std::max(0.0, *std::max_element(end.begin(), end.end())); }
  };
  // Stops early, returning nothing, once some value along it exceeds `bound`: the worst-along
  // value then exceeds it too, which is all a caller with that bound needs to know.
  // `order` (optional) lists the disturbances in the order to roll them out: the likely worst, so
  // that a bounded look-ahead stops sooner.
  // `candidate` (optional) is u's index among the controls: its first steps are the table's.
  std::optional<Ahead> LookAhead(absl::Span<const double> u, double bound = kInf,
                                 const std::vector<size_t>* order = nullptr,
                                 std::optional<size_t> candidate = std::nullopt,
                                 bool extra_only = false) {
    Ahead r;
    const size_t nw = num_disturbances_;
    r.along.assign(nw, -kInf);  // -inf: not rolled out (extra_only)
    r.end.assign(nw, -kInf);
    if (model_.has_energy()) r.end_energy.assign(nw, 0.0);
    for (size_t i = 0; i < nw; ++i) {
      const size_t b = order ? (*order)[i] : i;
      if (extra_only && b < static_cast<size_t>(game_disturbances_)) continue;
      double value = 0;
      int k = 0;
      if (candidate) {
        const auto point = first_.begin() + (*candidate * nw + b) * x_.size();
        std::copy(point, point + x_.size(), y_.begin());
        value = table_[*candidate * nw + b];
        if (value > bound) return std::nullopt;
        r.along[b] = value;
        k = 1;
      } else {
        y_ = x_;
      }
      for (; k < steps_; ++k) {
        if (Tick()) return std::nullopt;
        model_.Evaluate(y_, u, disturbance(b), absl::MakeSpan(f_));
        for (size_t i = 0; i < y_.size(); ++i) y_[i] += tau_ * f_[i];
        value = kernel_.Value(y_);
        if (value > bound) return std::nullopt;
        r.along[b] = std::max(r.along[b], value);
      }
      r.end[b] = value;
      if (!r.end_energy.empty()) r.end_energy[b] = model_.Energy(y_);
    }
    return r;
  }

  // The model's energy change along look-ahead `ahead` under the disturbance met now: the
  // extra one if given, else the mean over the game's candidates.
  double EnergyChange(const Ahead& ahead) const {
    const double start = model_.Energy(x_);
    if (num_disturbances_ > static_cast<size_t>(game_disturbances_)) {
      return ahead.end_energy[num_disturbances_ - 1] - start;
    }
    double sum = 0;
    for (size_t b = 0; b < num_disturbances_; ++b) sum += ahead.end_energy[b];
    return sum / static_cast<double>(num_disturbances_) - start;
  }

 private:
  // One model evaluation more; polls the stop hook every kStopPollEvery of them.
  bool Tick() {
    static constexpr int kStopPollEvery = 256;
    if (stopped_) return true;
    if (stop_ && ++ticks_ % kStopPollEvery == 0 && stop_()) stopped_ = true;
    return stopped_;
  }

  const Kernel& kernel_;
  const Dynamics& model_;
  std::vector<double> x_;
  double tau_;
  const FeedbackStop& stop_;
  int64_t ticks_ = 0;
  bool stopped_ = false;
  size_t nu_ = 0, nv_ = 0, num_controls_ = 0, num_disturbances_ = 0;
  std::vector<double> controls_, disturbances_;  // [a * nu_ + j], [b * nv_ + k]
  int64_t game_disturbances_ = 0;
  int steps_ = 1;
  std::vector<double> f_, y_;
  std::vector<double> first_;  // the table's points, [(a * nw + b) * n + i]
  std::vector<double> table_;
  std::vector<double> row_max_, col_min_;  // BranchAndBound's running bounds
  std::vector<char> row_cut_, col_cut_;
};

// Clamps each component of the nominal command into the candidates' range.
std::vector<double> ClampedNominal(const FeedbackPolicy& policy, const CandidateSet& controls) {
  std::vector<double> u = policy.nominal;
  for (int j = 0; j < controls.components(); ++j) {
    u[j] = std::clamp(u[j], controls.lower(j), controls.upper(j));
  }
  return u;
}

}  // namespace

namespace {
constexpr NameTable<FeedbackRule, 4> kFeedbackRules{{{FeedbackRule::kPlain, "plain"},
                                                     {FeedbackRule::kLookahead, "lookahead"},
                                                     {FeedbackRule::kSafetyFilter, "safety-filter"},
                                                     {FeedbackRule::kCertified, "certified"}}};
}  // namespace

absl::StatusOr<FeedbackRule> ParseFeedbackRule(absl::string_view text) {
  return kFeedbackRules.Parse(text, "feedback rule");
}

std::string FeedbackRuleName(FeedbackRule rule) { return kFeedbackRules.Name(rule); }

absl::StatusOr<FeedbackPolicy> FeedbackPolicyFromProto(const v1::FeedbackPolicy& in) {
  FeedbackPolicy out;
  switch (in.rule()) {
    case v1::FEEDBACK_RULE_UNSPECIFIED:
    case v1::PLAIN:
      out.rule = FeedbackRule::kPlain;
      break;
    case v1::LOOKAHEAD:
      out.rule = FeedbackRule::kLookahead;
      break;
    case v1::SAFETY_FILTER:
      out.rule = FeedbackRule::kSafetyFilter;
      break;
    case v1::CERTIFIED:
      out.rule = FeedbackRule::kCertified;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("policy.rule: unknown value ", static_cast<int>(in.rule())));
  }
  out.lookahead = in.lookahead_s();
  out.screen_tolerance = in.screen_tolerance();
  out.tie_tolerance = in.tie_tolerance();
  out.nominal.assign(in.nominal().begin(), in.nominal().end());
  if (in.has_filter_margin()) out.filter_margin = in.filter_margin();
  if (in.has_filter_release()) out.filter_release = in.filter_release();
  out.overriding = in.overriding();
  out.extra_disturbance.assign(in.extra_disturbance().begin(), in.extra_disturbance().end());
  out.least_energy_change = in.least_energy_change();
  out.lookahead_extra_only = in.lookahead_extra_only();
  return out;
}

v1::FeedbackPolicy FeedbackPolicyToProto(const FeedbackPolicy& in) {
  v1::FeedbackPolicy out;
  switch (in.rule) {
    case FeedbackRule::kPlain:
      out.set_rule(v1::PLAIN);
      break;
    case FeedbackRule::kLookahead:
      out.set_rule(v1::LOOKAHEAD);
      break;
    case FeedbackRule::kSafetyFilter:
      out.set_rule(v1::SAFETY_FILTER);
      break;
    case FeedbackRule::kCertified:
      out.set_rule(v1::CERTIFIED);
      break;
  }
  out.set_lookahead_s(in.lookahead);
  out.set_screen_tolerance(in.screen_tolerance);
  out.set_tie_tolerance(in.tie_tolerance);
  out.mutable_nominal()->Add(in.nominal.begin(), in.nominal.end());
  out.set_filter_margin(in.filter_margin);
  out.set_filter_release(in.filter_release);
  out.set_overriding(in.overriding);
  out.mutable_extra_disturbance()->Add(in.extra_disturbance.begin(), in.extra_disturbance.end());
  out.set_least_energy_change(in.least_energy_change);
  out.set_lookahead_extra_only(in.lookahead_extra_only);
  return out;
}

absl::Status ValidateFeedbackPolicy(const FeedbackPolicy& p, const Dynamics& model) {
  auto finite_nonnegative = [](double x) { return std::isfinite(x) && x >= 0; };
  if (p.rule == FeedbackRule::kCertified) {
    // INNER's strategy has no parameter: a field set for it is a caller's mistake.
    const char* set = p.lookahead != 0               ? "lookahead_s"
                      : p.screen_tolerance != 0      ? "screen_tolerance"
                      : p.tie_tolerance != 0         ? "tie_tolerance"
                      : !p.nominal.empty()           ? "nominal"
                      : !p.extra_disturbance.empty() ? "extra_disturbance"
                      : p.least_energy_change        ? "least_energy_change"
                      : p.lookahead_extra_only       ? "lookahead_extra_only"
                      : p.overriding                 ? "overriding"
                                                     : nullptr;
    if (set != nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("policy.", set, ": rule certified takes no other field"));
    }
    return absl::OkStatus();
  }
  if (p.rule != FeedbackRule::kPlain && !(finite_nonnegative(p.lookahead) && p.lookahead > 0)) {
    return absl::InvalidArgumentError(absl::StrCat("policy.lookahead_s: must be > 0 s for rule ",
                                                   FeedbackRuleName(p.rule), ", got ",
                                                   p.lookahead));
  }
  if (!finite_nonnegative(p.lookahead)) {
    return absl::InvalidArgumentError(
        absl::StrCat("policy.lookahead_s: must be finite and >= 0 s, got ", p.lookahead));
  }
  if (!finite_nonnegative(p.screen_tolerance)) {
    return absl::InvalidArgumentError(
        absl::StrCat("policy.screen_tolerance: must be finite and >= 0, got ", p.screen_tolerance));
  }
  if (!finite_nonnegative(p.tie_tolerance)) {
    return absl::InvalidArgumentError(
        absl::StrCat("policy.tie_tolerance: must be finite and >= 0, got ", p.tie_tolerance));
  }
  const bool takes_nominal = p.rule == FeedbackRule::kSafetyFilter ||
                             (p.rule == FeedbackRule::kLookahead && !p.nominal.empty());
  if (takes_nominal) {
    if (p.nominal.size() != model.controls().size()) {
      return absl::InvalidArgumentError(absl::StrCat("policy.nominal: the model has ",
                                                     model.controls().size(), " controls, got ",
                                                     p.nominal.size(), " values"));
    }
    for (size_t j = 0; j < p.nominal.size(); ++j) {
      if (!std::isfinite(p.nominal[j])) {
        return absl::InvalidArgumentError(absl::StrCat("policy.nominal[", j, "]: must be finite"));
      }
    }
  }
  if (p.rule == FeedbackRule::kLookahead && !p.nominal.empty() && p.least_energy_change) {
    return absl::InvalidArgumentError(
        "policy.nominal and policy.least_energy_change: two tie-breaks for the same ties, choose "
        "one");
  }
  if (p.rule == FeedbackRule::kSafetyFilter) {
    // A negative margin would let the nominal fly with its look-ahead outside the kernel.
    if (!finite_nonnegative(p.filter_margin)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "policy.filter_margin: must be finite and >= 0 (V units), got ", p.filter_margin));
    }
    if (!finite_nonnegative(p.filter_release)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "policy.filter_release: must be finite and >= 0 (V units), got ", p.filter_release));
    }
    if (!(p.filter_release >= p.filter_margin)) {
      return absl::InvalidArgumentError(
          absl::StrCat("policy.filter_margin/filter_release: need finite margin <= release, got ",
                       p.filter_margin, " and ", p.filter_release));
    }
  } else if (p.rule == FeedbackRule::kPlain && !p.nominal.empty()) {
    return absl::InvalidArgumentError(
        "policy.nominal: only the lookahead and safety-filter rules take one (rule plain)");
  }
  if (!p.extra_disturbance.empty()) {
    if (p.extra_disturbance.size() != model.disturbances().size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("policy.extra_disturbance: the model has ", model.disturbances().size(),
                       " disturbances, got ", p.extra_disturbance.size(), " values"));
    }
    for (size_t j = 0; j < p.extra_disturbance.size(); ++j) {
      if (!std::isfinite(p.extra_disturbance[j])) {
        return absl::InvalidArgumentError(
            absl::StrCat("policy.extra_disturbance[", j, "]: must be finite"));
      }
    }
  }
  return absl::OkStatus();
}

int64_t FeedbackWork(const CandidateSet& controls, const CandidateSet& disturbances,
                     const FeedbackPolicy& policy, double tau) {
  const double steps =
      policy.rule == FeedbackRule::kPlain ? 1.0 : std::max(1.0, std::round(policy.lookahead / tau));
  const double work =
      static_cast<double>(controls.size()) *
      static_cast<double>(disturbances.size() + (policy.extra_disturbance.empty() ? 0 : 1)) * steps;
  constexpr double kSaturate = 9e18;
  return work >= kSaturate || !std::isfinite(work) ? static_cast<int64_t>(kSaturate)
                                                   : static_cast<int64_t>(work);
}

absl::StatusOr<FeedbackResult> ComputeFeedback(const Kernel& kernel, const Dynamics& model,
                                               absl::Span<const double> x, double tau,
                                               const CandidateSet* controls,
                                               const CandidateSet* disturbances,
                                               const FeedbackPolicy* policy,
                                               const FeedbackStop& stop, FeedbackTable evaluation) {
  static const FeedbackPolicy kPlainPolicy;
  const FeedbackPolicy& p = policy ? *policy : kPlainPolicy;
  const CandidateSet& P = controls ? *controls : kernel.controls;
  const CandidateSet& Q = disturbances ? *disturbances : kernel.disturbances;
  const int n = kernel.grid.dims();
  if (static_cast<int>(x.size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("state: kernel has ", n, " states, got ", x.size()));
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(x[i])) {
      return absl::InvalidArgumentError(absl::StrCat("state[", i, "]: must be finite"));
    }
  }
  if (!(tau > 0) || !std::isfinite(tau)) {
    return absl::InvalidArgumentError(absl::StrCat("tau: must be > 0, got ", tau));
  }
  if (P.components() != static_cast<int>(model.controls().size()) ||
      Q.components() != static_cast<int>(model.disturbances().size())) {
    return absl::InvalidArgumentError(
        absl::StrCat("candidates: model has ", model.controls().size(), " controls and ",
                     model.disturbances().size(), " disturbances, got ", P.components(), " and ",
                     Q.components()));
  }
  RETURN_IF_ERROR(ValidateFeedbackPolicy(p, model));
  if (p.rule != FeedbackRule::kPlain && p.lookahead / tau > kMaxLookaheadSteps) {
    return absl::InvalidArgumentError(absl::StrCat(
        "policy.lookahead_s: ", p.lookahead, " s in steps of tau ", tau, " s is over ",
        kMaxLookaheadSteps, " steps (lookahead_s / tau at most ", kMaxLookaheadSteps, ")"));
  }
  if (const int64_t work = FeedbackWork(P, Q, p, tau); work > kMaxFeedbackEvaluations) {
    return absl::InvalidArgumentError(absl::StrCat(
        p.rule == FeedbackRule::kPlain ? "controls: " : "policy.lookahead_s: ", P.size(),
        " controls x ", Q.size(), " disturbances",
        p.rule == FeedbackRule::kPlain ? "" : " x the look-ahead's steps", " need ", work,
        " model evaluations, over the limit of ", kMaxFeedbackEvaluations));
  }

  if (p.rule == FeedbackRule::kCertified && controls != nullptr && controls != &kernel.controls) {
    return absl::InvalidArgumentError(
        "controls: rule certified uses the kernel's own candidates (leave controls empty)");
  }

  Decision d(kernel, model, x, tau, P, Q, p, stop);
  const auto stopped = [] { return absl::CancelledError("feedback: stopped by the caller"); };
  const size_t nu = d.controls(), nw = d.disturbances(), game = d.game_disturbances();
  d.Points();
  // Plain and certified need the table's min-max and max-min alone: branch and bound. The
  // look-ahead rules rank every candidate: the whole table.
  const bool bound = evaluation == FeedbackTable::kBranchAndBound &&
                     (p.rule == FeedbackRule::kPlain || p.rule == FeedbackRule::kCertified);
  Decision::Choice choice;
  std::vector<double> table;
  if (bound) {
    choice = d.BranchAndBound(p.rule == FeedbackRule::kPlain, p.screen_tolerance);
  } else {
    table = d.Table();
  }
  if (d.stopped()) return stopped();
  auto at = [&](size_t a, size_t b) { return table[a * nw + b]; };

  FeedbackResult r;
  r.value = kernel.Value(x);
  std::vector<double> chosen;
  std::optional<Decision::Ahead> chosen_ahead;  // for eq. (13)'s ties

  if (p.rule == FeedbackRule::kCertified && kernel.composite != nullptr) {
    ASSIGN_OR_RETURN(CompositeCertifiedChoice c, CompositeCertified(kernel, x));  // each part's
    chosen = std::move(c.u);
    r.minmax = c.reached;
    r.tied_controls = 1;
  } else if (p.rule == FeedbackRule::kCertified) {
    ASSIGN_OR_RETURN(std::shared_ptr<const CertifiedStrategy> certified,
                     CertifiedStrategy::Of(kernel, model));
    CertifiedStrategy::Choice c = certified->At(model, kernel.values, x);
    chosen = std::move(c.u);
    r.minmax = c.choice.reached;
    r.tied_controls = 1;
  }
  // The safety filter flies the nominal while its look-ahead keeps clear of the edge.
  if (p.rule == FeedbackRule::kSafetyFilter) {
    const std::vector<double> nominal = ClampedNominal(p, P);
    const double limit = p.overriding ? -p.filter_release : -p.filter_margin;
    std::optional<Decision::Ahead> ahead = d.LookAhead(nominal, limit);
    r.overriding = !ahead.has_value();
    if (!r.overriding) {
      chosen = nominal;
      r.minmax = ahead->worst_along();
      r.lookahead_max = r.minmax;
      chosen_ahead = std::move(ahead);
    }
    if (d.stopped()) return stopped();
  }
  if (chosen.empty() && bound) {
    chosen.assign(d.control(choice.control).begin(), d.control(choice.control).end());
    r.minmax = choice.minmax;
    r.tied_controls = choice.tied;
  }
  if (chosen.empty()) {
    std::vector<double> minmax(nu);
    for (size_t a = 0; a < nu; ++a) {
      double m = -kInf;
      for (size_t b = 0; b < nw; ++b) m = std::max(m, at(a, b));
      minmax[a] = m;
    }
    const double best = *std::min_element(minmax.begin(), minmax.end());
    size_t pick = nu;  // the first of the screened candidates
    for (size_t a = 0; a < nu; ++a) {
      if (minmax[a] > best + p.screen_tolerance) continue;
      if (pick == nu) pick = a;
      ++r.tied_controls;
    }
    if (p.rule != FeedbackRule::kPlain) {
      // The screened candidates' look-aheads, the most promising at tau first, each stopped
      // once it exceeds the best complete one so far by more than tie_tolerance: it could not
      // be chosen (branch and bound; the choice is the same as with every look-ahead complete).
      std::vector<size_t> order;
      for (size_t a = 0; a < nu; ++a) {
        if (minmax[a] <= best + p.screen_tolerance) order.push_back(a);
      }
      std::stable_sort(order.begin(), order.end(),
                       [&](size_t i, size_t j) { return minmax[i] < minmax[j]; });
      const bool extra_only = p.lookahead_extra_only && nw > game;
      std::vector<std::optional<Decision::Ahead>> aheads(nu);
      double best_along = kInf;
      std::vector<size_t> winds(nw);
      for (size_t a : order) {
        // This command's worst disturbances at tau first.
        for (size_t b = 0; b < nw; ++b) winds[b] = b;
        std::stable_sort(winds.begin(), winds.end(),
                         [&](size_t i, size_t j) { return at(a, i) > at(a, j); });
        aheads[a] = d.LookAhead(d.control(a), best_along + p.tie_tolerance, &winds, a, extra_only);
        if (aheads[a]) best_along = std::min(best_along, aheads[a]->worst_along());
      }
      if (d.stopped()) return stopped();
      // Within tie_tolerance of the best along: within tie_tolerance of the lowest end, the
      // nearest to the nominal (the safety filter's least intervention; kLookahead's ties given
      // to a mission's command: V, the worst normalised distance, says nothing of the axes that
      // do not bind), else the least energy change, else the first in the given order.
      auto along_tied = [&](size_t a) {
        return aheads[a] && aheads[a]->worst_along() <= best_along + p.tie_tolerance;
      };
      double best_end = kInf;
      for (size_t a = 0; a < nu; ++a) {
        if (along_tied(a)) best_end = std::min(best_end, aheads[a]->worst_end());
      }
      const std::vector<double> nominal =
          p.nominal.empty() ? std::vector<double>() : ClampedNominal(p, P);
      auto distance = [&](size_t a) {
        double sum = 0;
        for (size_t j = 0; j < nominal.size(); ++j) {
          const double range = P.upper(static_cast<int>(j)) - P.lower(static_cast<int>(j));
          if (range > 0) sum += std::abs(d.control(a)[j] - nominal[j]) / range;
        }
        return sum;
      };
      const bool by_energy = p.least_energy_change && model.has_energy() &&
                             p.rule == FeedbackRule::kLookahead && nominal.empty();
      auto end_tied = [&](size_t a) {
        return along_tied(a) && aheads[a]->worst_end() <= best_end + p.tie_tolerance;
      };
      auto energy_change = [&](size_t a) { return std::abs(d.EnergyChange(*aheads[a])); };
      double least_change = kInf;
      if (by_energy) {
        for (size_t a = 0; a < nu; ++a) {
          if (end_tied(a)) least_change = std::min(least_change, energy_change(a));
        }
      }
      size_t top = nu;
      for (size_t a = 0; a < nu; ++a) {
        if (!end_tied(a)) continue;
        if (by_energy) {
          if (energy_change(a) == least_change) {  // the first of the least
            top = a;
            break;
          }
        } else if (top == nu || distance(a) < distance(top)) {
          top = a;
        }
      }
      pick = top;
      r.lookahead_max = aheads[top]->worst_along();
      // Eq. (13)'s ties need the chosen command's look-ahead under every disturbance.
      chosen_ahead = extra_only ? d.LookAhead(d.control(top)) : aheads[top];
      if (d.stopped()) return stopped();
    }
    chosen.assign(d.control(pick).begin(), d.control(pick).end());
    r.minmax = minmax[pick];
  }

  if (bound) {  // eq. (13) came with the bound
    r.maxmin = choice.maxmin;
    r.u = chosen;
    r.v.assign(d.disturbance(choice.wind).begin(), d.disturbance(choice.wind).end());
    return r;
  }
  // Eq. (13) over the game's own disturbances: max over v of min over u.
  std::vector<double> maxmin(game);
  for (size_t b = 0; b < game; ++b) {
    double m = kInf;
    for (size_t a = 0; a < nu; ++a) m = std::min(m, at(a, b));
    maxmin[b] = m;
  }
  r.maxmin = *std::max_element(maxmin.begin(), maxmin.end());
  // Plain: the first of the maxima. Otherwise the tied disturbance that raises V most along
  // the chosen command's look-ahead, then at its end, then the first.
  const double tol = p.rule == FeedbackRule::kPlain ? 0.0 : p.tie_tolerance;
  double top_along = -kInf;
  for (size_t b = 0; b < game; ++b) {
    if (maxmin[b] < r.maxmin - tol) continue;
    top_along = std::max(top_along, chosen_ahead ? chosen_ahead->along[b] : maxmin[b]);
  }
  size_t wind = game;
  for (size_t b = 0; b < game; ++b) {
    if (maxmin[b] < r.maxmin - tol) continue;
    if (chosen_ahead && chosen_ahead->along[b] < top_along - tol) continue;
    if (wind == game || (chosen_ahead && chosen_ahead->end[b] > chosen_ahead->end[wind] + tol)) {
      wind = b;
    }
  }
  r.u = chosen;
  r.v.assign(d.disturbance(wind).begin(), d.disturbance(wind).end());
  return r;
}

}  // namespace viab
