#include "solver/discriminating_scheme.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "base/status_macros.h"
#include "solver/cpu_dispatch.h"

namespace viab {
namespace {

// An index contribution that marks "beyond a NOT_VIABLE end": any sum of up to kMaxStates
// contributions holding one is negative, while real flat indices are not.
constexpr int64_t kGhost = -(int64_t{1} << 40);
// Tabulated displacements are int8 cells; the preset delta keeps them well inside.
constexpr int kMaxCells = 100;
constexpr double kMaxDisplacementCells = kMaxCells;
// Local windows: at most this many blocks of the grid get bounds of their own, each from
// this many samples (declared bounds need none).
constexpr int64_t kMaxLocalBlocks = 4096;
constexpr int kLocalBoundsSamples = 256;

// Between the fixed candidates (a hold candidate only adds one more inside the range).
double LargestGap(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), IsHold), values.end());
  std::sort(values.begin(), values.end());
  double gap = 0;
  for (size_t k = 1; k < values.size(); ++k) gap = std::max(gap, values[k] - values[k - 1]);
  return gap;
}

}  // namespace

double CommandTime(const KernelGeometry& geo, int axis, double delta) {
  const int lag = geo.lag_control.empty() ? -1 : geo.lag_control[axis];
  if (lag < 0) return delta;
  const double k = geo.bounds.bounds.control[axis][lag];
  return k > 0 ? -std::expm1(-k * delta) / k : delta;
}

namespace {

// INNER's margin for the winds between their candidates (f not affine in v), per axis: along
// each component the distance from f to its interpolation between neighbouring candidates,
// which lies in the candidates' hull; at most the slope times gap / 2 and, where the
// curvature is known, its bound times gap^2 / 8. Multilinear interpolation's error is at most
// the sum of the components' one-dimensional ones.
std::vector<double> WindGapMargin(const Problem& p, const DynamicsBounds& b) {
  const int n = p.grid.dims();
  std::vector<double> m(n, 0.0);
  if (p.model->affine_in_disturbances()) return m;
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < p.disturbances.components(); ++k) {
      const double gap = LargestGap(p.disturbances.values(k));
      double term = b.disturbance[i][k] * gap / 2;
      if (!b.disturbance_curvature.empty()) {
        term = std::min(term, b.disturbance_curvature[i][k] * gap * gap / 8);
      }
      m[i] += term;
    }
  }
  return m;
}

std::vector<double> Margins(const Problem& p, const KernelGeometry& geo, double delta, bool outer,
                            const std::vector<double>& v_margin) {
  const Grid& grid = p.grid;
  const DynamicsBounds& b = geo.bounds.bounds;
  const int n = grid.dims();
  std::vector<double> m(n);
  for (int i = 0; i < n; ++i) {
    // A lag's exact transition contracts its own offset within the cell (by exp(-K delta))
    // and follows its own motion: no L_ii terms. Its command moves it by (1 - exp(-K delta))
    // per unit instead of delta K.
    const int lag = geo.lag_control.empty() ? -1 : geo.lag_control[i];
    double lh = 0, lm = 0;
    for (int j = 0; j < n; ++j) {
      if (lag >= 0 && j == i) continue;
      lh += b.state[i][j] * grid.spacing(j) / 2;
      lm += b.state[i][j] * b.speed[j] / 2;
    }
    const double command = CommandTime(geo, i, delta);
    m[i] = (outer ? grid.spacing(i) : grid.spacing(i) / 2) + delta * lh + delta * delta * lm +
           (outer ? command * (geo.quantisation[i] + geo.interval[i]) : delta * v_margin[i]);
  }
  return m;
}

// The interval of an interval control (SolverSettings::interval_controls), else nothing.
bool IsInterval(const Problem& p, int j) {
  return p.settings.interval_controls && IntervalControls(*p.model)[j];
}

// OUTER with interval controls searches one candidate per interval, its midpoint: with the
// gap taken as the interval's width (Margins' q), the window around the midpoint's landing
// is the union of the windows around every point of the interval's landing segment, with no
// velocity beyond the interval's. Candidates would add +-gap/2 of it at the segment's ends.
CandidateSet SchemeControls(const Problem& p) {
  std::vector<std::vector<double>> values = p.controls.all_values();
  for (int j = 0; j < p.controls.components(); ++j) {
    if (IsInterval(p, j)) values[j] = {0.5 * (p.controls.lower(j) + p.controls.upper(j))};
  }
  return CandidateSet(std::move(values));
}

// Component indices of every combination of a candidate set (mixed radix, last fastest).
std::vector<std::vector<int>> ComponentIndices(const CandidateSet& set) {
  std::vector<std::vector<int>> out(set.size(), std::vector<int>(set.components()));
  for (int64_t c = 0; c < set.size(); ++c) {
    int64_t rest = c;
    for (int j = set.components() - 1; j >= 0; --j) {
      const int64_t m = static_cast<int64_t>(set.values(j).size());
      out[c][j] = static_cast<int>(rest % m);
      rest /= m;
    }
  }
  return out;
}

// One state component's tabulated displacements: which inputs it depends on and where its
// columns lie in a table row.
struct AxisTerm {
  std::vector<int> controls, disturbances;
  int64_t control_combos = 1, disturbance_combos = 1;
  int64_t first_column = 0;
};

// The term's own combination (mixed radix over its components, last fastest) of one full
// combination, given as component indices (ComponentIndices).
int64_t OwnCombination(const std::vector<int>& components, const CandidateSet& set,
                       const std::vector<int>& index) {
  int64_t c = 0;
  for (int j : components) c = c * static_cast<int64_t>(set.values(j).size()) + index[j];
  return c;
}

class DiscriminatingScheme : public Scheme {
 public:
  DiscriminatingScheme(const Problem& p, KernelGeometry geo, int threads)
      : p_(p),
        controls_(SchemeControls(p)),
        grid_(p.grid),
        geo_(std::move(geo)),
        outer_(p.settings.algorithm == AlgorithmKind::kOuter),
        local_(p.settings.local_bounds && !outer_),
        threads_(threads) {}

  absl::Status Init(const std::vector<float>* initial);
  SweepStats Sweep() override;
  std::vector<float> Values() const override { return v_; }
  double min_delta() const override { return geo_.delta; }
  double max_delta() const override { return geo_.delta; }
  uint64_t horizon_steps() const override { return 0; }
  int threads() const override { return threads_; }
  std::string Describe() const override;
  std::string LocalDescription() const;
  void ReadLayer(int k, float* out) const override {
    std::memcpy(out, v_.data() + k * grid_.stride(0), grid_.stride(0) * sizeof(float));
  }
  void WriteLayer(int k, const float* in) override {
    std::memcpy(v_.data() + k * grid_.stride(0), in, grid_.stride(0) * sizeof(float));
  }
  double value_bound() const override { return exit_; }
  Soundness soundness() const override { return soundness_; }
  std::string bounds_source() const override { return geo_.bounds.source; }

 private:
  void PlanColumns();
  // The (u, v) pairs that fill each full column once (every (u, v) pair fills one column
  // per axis), and where each axis' full columns lie.
  void PlanCover();
  int64_t FullColumn(int i, int64_t a, int64_t b) const;
  struct RowScratch {
    explicit RowScratch(const DiscriminatingScheme& s);
    std::vector<double> x, u, v, f, full;
  };
  // What the whole table says of the motion (INNER's windows and emptiness test).
  struct RowFigures {
    explicit RowFigures(int n);
    void Merge(const RowFigures& o);
    std::vector<double> spread;
    std::vector<int> up, down;
    std::vector<int> need;  // local windows: the largest column's own window per axis
    bool overflow = false;  // local windows: a box beyond the int8 tables' +-kMaxCells
    int reach0 = 0;
  };
  // The table's row of node index k (only the axes f depends on count), f evaluated with
  // `model` (p_.model's dynamics, hold candidates resolved); columns_ cells into out, and
  // with local windows each column's own window (nodes) into need.
  void TabulateRow(const Dynamics& model, const std::vector<int>& k, RowScratch& s, int8_t* out,
                   int8_t* need, RowFigures& figures) const;
  // Local windows: the block of node index k, and each block's one-step error per axis.
  int64_t BlockOf(const std::vector<int>& k) const;
  void ComputeBlockErrors();
  // Local windows: the classes (from the largest needs), then each (row, control)'s class
  // and the emptiness figures measured against the classes' windows.
  void ChooseClasses();
  void AssignClasses();
  // The smallest class whose windows hold a control's needs (need: one row's, per column).
  int ClassOf(const int8_t* need, int64_t a) const;
  // keep_table false: only the figures (the certified strategy's windows), no table.
  void Tabulate(bool keep_table = true);
  void ComputeWindows();
  void InitialValues();
  // The window filter along every axis: min (outer) or max (inner) over +-window_[a] nodes.
  void Filter();
  // Over [j - before, j + after] along axis a.
  void FilterAxis(float* w, int a, int before, int after);
  // Where a displacement of d cells from index k along axis i lands (a flat-index
  // contribution), or kGhost.
  int64_t Land(int i, int k, int d) const;

  const Problem& p_;
  // What the sweep searches: the spec's candidates, an interval control as its midpoint.
  const CandidateSet controls_;
  const Grid& grid_;
  KernelGeometry geo_;
  const bool outer_;
  const bool local_;  // INNER with node-local windows (SolverSettings::local_bounds)
  const int threads_;
  Soundness soundness_ = Soundness::kNone;

  std::vector<int> window_;       // filter half-width per axis, nodes
  std::vector<int> reduced_;      // axes f depends on
  std::vector<int64_t> rstride_;  // their strides in the table's row index
  int64_t rows_ = 1;
  std::vector<AxisTerm> terms_;
  int64_t columns_ = 0;
  std::vector<int8_t> table_;  // rows_ x columns_
  // Per (u, v) pair (outer) or per u (inner): the column of each axis.
  std::vector<std::vector<int32_t>> pair_columns_;
  // The same split by what each axis varies with: one column each for the fixed axes, per u
  // (width_u_ each), per v (width_v_), per pair (width_uv_).
  std::vector<int32_t> fixed_columns_, u_columns_, v_columns_, uv_columns_;
  size_t width_u_ = 0, width_v_ = 0, width_uv_ = 0;
  int64_t pairs_u_ = 0, pairs_v_ = 0;
  std::vector<float> v_, w_;
  double exit_ = 1;
  // INNER: per axis, the largest half-width of the winds' displacements about their
  // rounded centre, cells.
  std::vector<double> spread_cells_;
  // INNER: per axis, the furthest any node's rounded centre moves up / down in one step, cells.
  std::vector<int> most_up_, most_down_;
  int most_reach0_ = 0;  // the largest displacement along axis 0, cells (rounded up)
  // INNER: why the kernel must be empty, found before any sweep (or empty).
  std::string empty_reason_;
  std::vector<std::pair<int64_t, int64_t>> cover_;
  std::vector<int64_t> full_first_, full_count_;
  int64_t full_columns_ = 0;
  std::vector<std::vector<int>> iu_, iv_;  // ComponentIndices of the candidate sets
  std::vector<double> scale_;              // delta / h_i
  std::vector<int> lag_axes_;              // axes that are a control's linear lag
  // Local windows. Blocks of the whole grid along the axes f depends on (1 along the others)
  // and their strides; per block and axis the one-step error e_i / h_i over the block's
  // reach, cells.
  std::vector<int> blocks_;
  std::vector<int64_t> block_stride_;
  std::vector<double> block_error_;
  std::vector<int8_t> need_;                    // rows_ x columns_ until classes are assigned
  std::vector<std::vector<int>> class_window_;  // per class, per axis, nodes (last: window_)
  std::vector<int> levels_, level_stride_;      // per axis: window levels, class stride
  std::vector<int> clear_up_, clear_down_;      // emptiness figures against the classes
  std::vector<const float*> class_values_;      // per class: the filtered V it reads
  std::vector<uint8_t> row_class_;              // rows_ x pairs_u_
  std::vector<std::vector<float>> class_w_;     // classes but the last: their filtered V
  std::vector<int64_t> class_pairs_;            // (row, control) pairs per class
  bool box_overflow_ = false;                   // some box beyond the tables (refused)

 public:
  // The certified strategy's side (CertifiedStrategy): the windows without the table, and
  // one node's choice.
  void InitWindowsOnly() {
    PlanColumns();
    if (local_) ComputeBlockErrors();
    Tabulate(/*keep_table=*/false);
    ComputeWindows();
  }
  const std::vector<int>& windows() const { return window_; }
  CertifiedChoice Certify(const Dynamics& model, absl::Span<const float> values,
                          const std::vector<int>& k) const;
};

void DiscriminatingScheme::PlanColumns() {
  const Structure s = p_.model->structure();
  const int n = grid_.dims();
  terms_.assign(n, {});
  columns_ = 0;
  for (int i = 0; i < n; ++i) {
    AxisTerm& t = terms_[i];
    for (int j = 0; j < controls_.components(); ++j) {
      if (s.control[i][j] && controls_.values(j).size() > 1) {
        t.controls.push_back(j);
        t.control_combos *= static_cast<int64_t>(controls_.values(j).size());
      }
    }
    for (int k = 0; k < p_.disturbances.components(); ++k) {
      if (s.disturbance[i][k] && p_.disturbances.values(k).size() > 1) {
        t.disturbances.push_back(k);
        t.disturbance_combos *= static_cast<int64_t>(p_.disturbances.values(k).size());
      }
    }
    t.first_column = columns_;
    columns_ += outer_ ? t.control_combos * t.disturbance_combos : t.control_combos;
  }
  const auto iu = ComponentIndices(controls_);
  const auto iv = ComponentIndices(p_.disturbances);
  pairs_u_ = controls_.size();
  pairs_v_ = outer_ ? p_.disturbances.size() : 1;
  pair_columns_.assign(pairs_u_ * pairs_v_, std::vector<int32_t>(n));
  for (int64_t a = 0; a < pairs_u_; ++a) {
    for (int64_t b = 0; b < pairs_v_; ++b) {
      for (int i = 0; i < n; ++i) {
        const AxisTerm& t = terms_[i];
        const int64_t cu = OwnCombination(t.controls, controls_, iu[a]);
        const int64_t cv = outer_ ? OwnCombination(t.disturbances, p_.disturbances, iv[b]) : 0;
        pair_columns_[a * pairs_v_ + b][i] =
            static_cast<int32_t>(t.first_column + (outer_ ? cu * t.disturbance_combos + cv : cu));
      }
    }
  }
  // Axes by what their columns vary with, so that a pair's landing index is a sum of a
  // per-u and a per-v part plus the few axes that depend on both (the aircraft's delta_T).
  auto varies_u = [&](int i) { return !terms_[i].controls.empty(); };
  auto varies_v = [&](int i) { return outer_ && !terms_[i].disturbances.empty(); };
  std::vector<int> au, av, auv;
  fixed_columns_.clear();
  for (int i = 0; i < n; ++i) {
    if (varies_u(i) && varies_v(i)) {
      auv.push_back(i);
    } else if (varies_u(i)) {
      au.push_back(i);
    } else if (varies_v(i)) {
      av.push_back(i);
    } else {
      fixed_columns_.push_back(static_cast<int32_t>(terms_[i].first_column));
    }
  }
  width_u_ = au.size();
  width_v_ = av.size();
  width_uv_ = auv.size();
  u_columns_.clear();
  v_columns_.clear();
  uv_columns_.clear();
  for (int64_t a = 0; a < pairs_u_; ++a) {
    for (int i : au) u_columns_.push_back(pair_columns_[a * pairs_v_][i]);
  }
  for (int64_t b = 0; b < pairs_v_; ++b) {
    for (int i : av) v_columns_.push_back(pair_columns_[b][i]);
  }
  for (int64_t p = 0; p < pairs_u_ * pairs_v_; ++p) {
    for (int i : auv) uv_columns_.push_back(pair_columns_[p][i]);
  }
  reduced_.clear();
  for (int j = 0; j < n; ++j) {
    if (s.state[j]) reduced_.push_back(j);
  }
  rstride_.assign(n, 0);
  rows_ = 1;
  for (int r = static_cast<int>(reduced_.size()) - 1; r >= 0; --r) {
    rstride_[reduced_[r]] = rows_;
    rows_ *= grid_.nodes(reduced_[r]);
  }
}

void DiscriminatingScheme::PlanCover() {
  const int n = grid_.dims();
  const int64_t nu = controls_.size(), nv = p_.disturbances.size();
  // Every (u, v) pair fills one column per axis; evaluate only pairs that fill a column no
  // earlier pair did (16 evaluations per node for the aircraft's 45 full columns).
  full_first_.assign(n, 0);
  full_count_.assign(n, 0);
  full_columns_ = 0;
  for (int i = 0; i < n; ++i) {
    full_first_[i] = full_columns_;
    full_count_[i] = terms_[i].control_combos * terms_[i].disturbance_combos;
    full_columns_ += full_count_[i];
  }
  iu_ = ComponentIndices(controls_);
  iv_ = ComponentIndices(p_.disturbances);
  cover_.clear();
  std::vector<bool> filled(full_columns_, false);
  for (int64_t a = 0; a < nu; ++a) {
    for (int64_t b = 0; b < nv; ++b) {
      bool useful = false;
      for (int i = 0; i < n; ++i) useful = useful || !filled[FullColumn(i, a, b)];
      if (!useful) continue;
      for (int i = 0; i < n; ++i) filled[FullColumn(i, a, b)] = true;
      cover_.push_back({a, b});
    }
  }
  scale_.assign(n, 0.0);
  for (int i = 0; i < n; ++i) scale_[i] = geo_.delta / grid_.spacing(i);
  lag_axes_.clear();
  for (int i = 0; i < n; ++i) {
    if (geo_.lag_control[i] >= 0) lag_axes_.push_back(i);
  }
}

int64_t DiscriminatingScheme::FullColumn(int i, int64_t a, int64_t b) const {
  const AxisTerm& t = terms_[i];
  return full_first_[i] + OwnCombination(t.controls, controls_, iu_[a]) * t.disturbance_combos +
         OwnCombination(t.disturbances, p_.disturbances, iv_[b]);
}

DiscriminatingScheme::RowScratch::RowScratch(const DiscriminatingScheme& s)
    : x(s.grid_.dims()),
      u(s.p_.controls.components()),
      v(s.p_.disturbances.components()),
      f(s.grid_.dims()),
      full(s.full_columns_) {}

DiscriminatingScheme::RowFigures::RowFigures(int n)
    : spread(n, 0.0), up(n, -kMaxCells), down(n, -kMaxCells), need(n, 0) {}

void DiscriminatingScheme::RowFigures::Merge(const RowFigures& o) {
  for (size_t i = 0; i < spread.size(); ++i) {
    spread[i] = std::max(spread[i], o.spread[i]);
    up[i] = std::max(up[i], o.up[i]);
    down[i] = std::max(down[i], o.down[i]);
    need[i] = std::max(need[i], o.need[i]);
  }
  overflow = overflow || o.overflow;
  reach0 = std::max(reach0, o.reach0);
}

void DiscriminatingScheme::TabulateRow(const Dynamics& model, const std::vector<int>& k,
                                       RowScratch& s, int8_t* out, int8_t* need,
                                       RowFigures& figures) const {
  const int n = grid_.dims();
  for (int j = 0; j < n; ++j) s.x[j] = grid_.coordinate(j, k[j]);
  for (auto [a, b] : cover_) {
    controls_.Combination(a, absl::MakeSpan(s.u));
    p_.disturbances.Combination(b, absl::MakeSpan(s.v));
    model.Evaluate(s.x, s.u, s.v, absl::MakeSpan(s.f));
    for (int i = 0; i < n; ++i) s.full[FullColumn(i, a, b)] = s.f[i] * scale_[i];
    // Lags move by their exact transition (the margins count no Taylor term for them).
    for (int i : lag_axes_) {
      double rate = 0;
      const int j = model.LinearLag(i, s.x, &rate);
      double command = s.u[j];
      if (IsHold(command)) command = std::clamp(s.x[i], controls_.lower(j), controls_.upper(j));
      s.full[FullColumn(i, a, b)] =
          (command - s.x[i]) * -std::expm1(-rate * geo_.delta) / grid_.spacing(i);
    }
  }
  for (int64_t c = 0; c < full_count_[0]; ++c) {
    figures.reach0 =
        std::max(figures.reach0, static_cast<int>(std::ceil(std::abs(s.full[full_first_[0] + c]))));
  }
  auto cells = [](double d) {
    return static_cast<int8_t>(
        std::clamp<double>(std::nearbyint(d), -kMaxDisplacementCells, kMaxDisplacementCells));
  };
  const double* error = local_ ? &block_error_[BlockOf(k) * n] : nullptr;
  for (int i = 0; i < n; ++i) {
    const AxisTerm& t = terms_[i];
    if (outer_) {
      for (int64_t c = 0; c < full_count_[i]; ++c) {
        out[t.first_column + c] = cells(s.full[full_first_[i] + c]);
      }
      continue;
    }
    // INNER: per control combination, the centre of the displacements over the winds;
    // the spread goes into the filter window.
    for (int64_t cu = 0; cu < t.control_combos; ++cu) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (int64_t cv = 0; cv < t.disturbance_combos; ++cv) {
        const double d = s.full[full_first_[i] + cu * t.disturbance_combos + cv];
        lo = std::min(lo, d);
        hi = std::max(hi, d);
      }
      const int8_t centre = cells(0.5 * (lo + hi));
      out[t.first_column + cu] = centre;
      // The reached interval is [lo, hi] around the node; measured from the rounded
      // centre its half-width is at most max(hi - c, c - lo).
      const double spread = std::max(hi - centre, centre - lo);
      figures.spread[i] = std::max(figures.spread[i], spread);
      figures.up[i] = std::max(figures.up[i], static_cast<int>(centre));
      figures.down[i] = std::max(figures.down[i], -static_cast<int>(centre));
      if (error != nullptr) {
        // Local windows: the reached interval [lo - e, hi + e] (cells, from the node; e the
        // block's one-step error) is kept as it is, not rounded to a centre and made
        // symmetric: the first node whose (closed) cell it meets, and how many more it meets.
        // A node that moves inwards by more than its spread and the error's Lipschitz part
        // then stays clear of the cell behind it, however little it moves.
        const double first = std::ceil(lo - error[i] - 0.5 - 1e-9);
        const double last = std::floor(hi + error[i] + 0.5 + 1e-9);
        // A clamped first cell would drop cells from the box: such a step is refused (Init).
        if (first < -kMaxDisplacementCells || last - first > kMaxDisplacementCells) {
          figures.overflow = true;
        }
        const int8_t from = cells(first);
        const int length =
            static_cast<int>(std::clamp<double>(last - from, 0.0, kMaxDisplacementCells));
        out[t.first_column + cu] = from;
        figures.need[i] = std::max(figures.need[i], length);
        if (need != nullptr) need[t.first_column + cu] = static_cast<int8_t>(length);
      }
    }
  }
}

void DiscriminatingScheme::Tabulate(bool keep_table) {
  const int n = grid_.dims();
  PlanCover();
  table_.assign(keep_table ? rows_ * columns_ : 0, 0);
  need_.assign(keep_table && local_ ? rows_ * columns_ : 0, 0);
  RowFigures total(n);
#pragma omp parallel num_threads(threads_)
  {
    RowFigures local(n);
    RowScratch scratch(*this);
    std::vector<int> k(n, 0);
    std::vector<int8_t> scratch_row(keep_table ? 0 : columns_);
    int8_t* const need = need_.empty() ? nullptr : need_.data();
#pragma omp for schedule(dynamic, 64)
    for (int64_t row = 0; row < rows_; ++row) {
      int64_t rest = row;
      for (int r = static_cast<int>(reduced_.size()) - 1; r >= 0; --r) {
        const int j = reduced_[r];
        k[j] = static_cast<int>(rest % grid_.nodes(j));
        rest /= grid_.nodes(j);
      }
      TabulateRow(*p_.model, k, scratch, keep_table ? &table_[row * columns_] : scratch_row.data(),
                  need == nullptr ? nullptr : need + row * columns_, local);
    }
#pragma omp critical
    total.Merge(local);
  }
  spread_cells_ = total.spread;
  most_up_ = total.up;
  most_down_ = total.down;
  most_reach0_ = total.reach0;
  if (local_) {
    class_window_.assign(1, total.need);  // reduced across processes in ChooseClasses
    box_overflow_ = total.overflow;
  }
}

int64_t DiscriminatingScheme::BlockOf(const std::vector<int>& k) const {
  const Grid& whole = p_.subdomain.whole_grid != nullptr ? *p_.subdomain.whole_grid : grid_;
  int64_t b = 0;
  for (int i = 0; i < grid_.dims(); ++i) {
    if (blocks_[i] == 1) continue;
    const int m = whole.nodes(i);
    int ki = k[i];
    // A slab's layer is the whole grid's layer first_layer + k (solver/mpi): every process
    // gives a node the same block.
    if (i == 0 && p_.subdomain.whole_grid != nullptr) {
      ki = std::clamp(ki + p_.subdomain.first_layer, 0, m - 1);
    }
    b += static_cast<int64_t>(ki) * blocks_[i] / m * block_stride_[i];
  }
  return b;
}

void DiscriminatingScheme::ComputeBlockErrors() {
  const int n = grid_.dims();
  const Grid& whole = p_.subdomain.whole_grid != nullptr ? *p_.subdomain.whole_grid : grid_;
  const Structure st = p_.model->structure();
  // Blocks along the axes f depends on, but not a periodic one (its reach would wrap).
  std::vector<bool> cut(n, false);
  int cuts = 0;
  for (int i = 0; i < n; ++i) {
    cut[i] = st.state[i] && whole.axis(i).boundary != Boundary::kPeriodic && whole.nodes(i) > 1;
    cuts += cut[i];
  }
  const int per_axis =
      cuts == 0
          ? 1
          : std::max(1, static_cast<int>(std::floor(
                            std::pow(static_cast<double>(kMaxLocalBlocks), 1.0 / cuts) + 1e-9)));
  blocks_.assign(n, 1);
  block_stride_.assign(n, 0);
  int64_t count = 1;
  for (int i = n - 1; i >= 0; --i) {
    if (cut[i]) blocks_[i] = std::min(whole.nodes(i), per_axis);
    block_stride_[i] = count;
    count *= blocks_[i];
  }
  block_error_.assign(count * n, 0.0);
  const DynamicsBounds& global = geo_.bounds.bounds;
  const BoundsBox full = BoxOf(whole, p_.controls, p_.disturbances);
#pragma omp parallel for num_threads(threads_) schedule(dynamic, 1)
  for (int64_t b = 0; b < count; ++b) {
    // The block's reach: its nodes' cells grown by the furthest one step moves (the global
    // speed bound), inside the box as the global bounds are. From any point of such a cell
    // the state stays in it for the whole step, so the block's bounds hold along the way.
    BoundsBox box = full;
    int64_t rest = b;
    for (int i = n - 1; i >= 0; --i) {
      const int bi = static_cast<int>(rest % blocks_[i]);
      rest /= blocks_[i];
      if (blocks_[i] == 1) continue;
      const int m = whole.nodes(i);
      const int k0 = (bi * m + blocks_[i] - 1) / blocks_[i];
      const int k1 = ((bi + 1) * m + blocks_[i] - 1) / blocks_[i] - 1;
      const double reach = whole.spacing(i) / 2 + global.speed[i] * geo_.delta;
      box.x_lower[i] = std::max(full.x_lower[i], whole.coordinate(i, k0) - reach);
      box.x_upper[i] = std::min(full.x_upper[i], whole.coordinate(i, k1) + reach);
    }
    KernelGeometry geo = geo_;
    geo.bounds = ResolveBounds(*p_.model, box, kLocalBoundsSamples,
                               kBoundsSeed + 1 + static_cast<uint64_t>(b));
    const std::vector<double> v_margin = WindGapMargin(p_, geo.bounds.bounds);
    const std::vector<double> e = Margins(p_, geo, geo_.delta, /*outer=*/false, v_margin);
    // Both are bounds on the same quantity: the smaller holds.
    for (int i = 0; i < n; ++i) {
      block_error_[b * n + i] = std::min(e[i], geo_.margin[i]) / grid_.spacing(i);
    }
  }
}

void DiscriminatingScheme::ChooseClasses() {
  const int n = grid_.dims();
  std::vector<int> top = class_window_.empty() ? std::vector<int>(n, 0) : class_window_[0];
  for (int i = 0; i < n; ++i) top[i] = static_cast<int>(p_.subdomain.Max(top[i]));
  window_ = top;
  // Levels per axis, doubled where the widest window per level is, up to the class budget.
  // Only the largest windows (reduced across processes) decide them, so that every process
  // builds the same classes.
  levels_.assign(n, 1);
  int total = 1;
  while (2 * total <= kLocalWindowClasses) {
    // Doubling an axis' levels halves its mean excess length, about top / (2 levels), relative
    // to the box's extent top + 1 along it: short axes gain as much as long ones (a length of
    // 1 instead of 2 is what lets the highest node of a slow axis move down).
    int best = -1;
    double widest = 0;
    for (int i = 0; i < n; ++i) {
      const double gain = static_cast<double>(top[i]) / (4.0 * levels_[i] * (top[i] + 1));
      if (top[i] >= 2 * levels_[i] && gain > widest) {
        widest = gain;
        best = i;
      }
    }
    if (best < 0) break;
    levels_[best] *= 2;
    total *= 2;
  }
  level_stride_.assign(n, 0);
  int stride = 1;
  for (int i = n - 1; i >= 0; --i) {
    level_stride_[i] = stride;
    stride *= levels_[i];
  }
  class_window_.assign(total, std::vector<int>(n));
  for (int c = 0; c < total; ++c) {
    for (int i = 0; i < n; ++i) {
      const int l = c / level_stride_[i] % levels_[i];
      class_window_[c][i] = (top[i] * (l + 1) + levels_[i] - 1) / levels_[i];
    }
  }
}

int DiscriminatingScheme::ClassOf(const int8_t* need, int64_t a) const {
  int c = 0;
  for (int i = 0; i < grid_.dims(); ++i) {
    const int want = need[pair_columns_[a * pairs_v_][i]];
    int l = 0;
    while (l + 1 < levels_[i] && (window_[i] * (l + 1) + levels_[i] - 1) / levels_[i] < want) ++l;
    c += l * level_stride_[i];
  }
  return c;
}

void DiscriminatingScheme::AssignClasses() {
  const int n = grid_.dims();
  row_class_.assign(rows_ * pairs_u_, 0);
  class_pairs_.assign(class_window_.size(), 0);
  clear_up_.assign(n, -kMaxCells - 1);
  clear_down_.assign(n, -kMaxCells - 1);
#pragma omp parallel num_threads(threads_)
  {
    std::vector<int64_t> pairs(class_window_.size(), 0);
    std::vector<int> up(n, -kMaxCells - 1), down(n, -kMaxCells - 1);
#pragma omp for schedule(static)
    for (int64_t row = 0; row < rows_; ++row) {
      const int8_t* need = &need_[row * columns_];
      const int8_t* centre = &table_[row * columns_];
      for (int64_t a = 0; a < pairs_u_; ++a) {
        const int c = ClassOf(need, a);
        row_class_[row * pairs_u_ + a] = static_cast<uint8_t>(c);
        ++pairs[c];
        for (int i = 0; i < n; ++i) {
          // The box runs from node k + d over the class's length: the lowest node of a
          // viable set needs d >= 0, the highest d + length <= 0.
          const int d = centre[pair_columns_[a][i]];
          up[i] = std::max(up[i], d);
          down[i] = std::max(down[i], -d - class_window_[c][i]);
        }
      }
    }
#pragma omp critical
    {
      for (size_t c = 0; c < pairs.size(); ++c) class_pairs_[c] += pairs[c];
      for (int i = 0; i < n; ++i) {
        clear_up_[i] = std::max(clear_up_[i], up[i]);
        clear_down_[i] = std::max(clear_down_[i], down[i]);
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    clear_up_[i] = static_cast<int>(p_.subdomain.Max(clear_up_[i]));
    clear_down_[i] = static_cast<int>(p_.subdomain.Max(clear_down_[i]));
  }
  need_.clear();
  need_.shrink_to_fit();
  // Filtered copies only for the classes some (node, control) reads (the last, the largest
  // windows, is w_ itself).
  class_w_.assign(class_window_.size() - 1, {});
  for (size_t c = 0; c + 1 < class_window_.size(); ++c) {
    if (class_pairs_[c] > 0 && class_window_[c] != window_) class_w_[c].assign(grid_.size(), 0.0f);
  }
}

int64_t DiscriminatingScheme::Land(int i, int k, int d) const {
  const int nodes = grid_.nodes(i);
  int t = k + d;
  if (t < 0 || t >= nodes) {
    switch (grid_.axis(i).boundary) {
      case Boundary::kPeriodic:
        t = ((t % nodes) + nodes) % nodes;
        break;
      case Boundary::kExtrapolate:
        t = std::clamp(t, 0, nodes - 1);
        break;
      case Boundary::kNotViable:
        // OUTER: nodes within the window of the landing point may still lie inside, and the
        // window at the end node covers them all (a larger set: still outer). INNER: the
        // window holds nodes beyond the end.
        if (!outer_ || t < -window_[i] || t > nodes - 1 + window_[i]) return kGhost;
        t = std::clamp(t, 0, nodes - 1);
        break;
    }
  }
  return static_cast<int64_t>(t) * grid_.stride(i);
}

void DiscriminatingScheme::InitialValues() {
  const int n = grid_.dims();
  // g is the whole grid's box distance; a slab of it (solver/mpi) takes axis 0's coordinate
  // from the whole grid's node, so that no node's value depends on where the cuts fall.
  const Grid& box = p_.subdomain.whole_grid != nullptr ? *p_.subdomain.whole_grid : grid_;
  std::vector<double> centre(n), inv_half(n);
  for (int i = 0; i < n; ++i) {
    centre[i] = 0.5 * (box.axis(i).lower + box.axis(i).upper);
    inv_half[i] = 2.0 / (box.axis(i).upper - box.axis(i).lower);
  }
  const int whole_n0 = box.nodes(0);
  v_.assign(grid_.size(), 0.0f);
  double g_max = -std::numeric_limits<double>::infinity();
#pragma omp parallel num_threads(threads_) reduction(max : g_max)
  {
    std::vector<double> x(n);
#pragma omp for schedule(static)
    for (int64_t node = 0; node < grid_.size(); ++node) {
      grid_.Coordinates(node, absl::MakeSpan(x));
      if (p_.subdomain.whole_grid != nullptr) {
        const int k0 = static_cast<int>(node / grid_.stride(0)) + p_.subdomain.first_layer;
        x[0] = box.coordinate(0, ((k0 % whole_n0) + whole_n0) % whole_n0);
      }
      double g = -std::numeric_limits<double>::infinity();
      for (int i = 0; i < n; ++i) {
        // The whole grid's rule: a slab of a ring is cut NOT_VIABLE, but g ignores the angle.
        if (box.axis(i).boundary == Boundary::kPeriodic) continue;
        const double d = std::abs(x[i] - centre[i]);
        // OUTER: the least g over the node's cell; INNER: the largest g over what the state
        // can reach from the cell within delta.
        const double reach = outer_ ? std::max(0.0, d - grid_.spacing(i) / 2) : d + geo_.erosion[i];
        g = std::max(g, reach * inv_half[i]);
      }
      g = std::isinf(g) ? -1.0 : g - 1.0;
      v_[node] = static_cast<float>(g);
      g_max = std::max(g_max, g);
    }
  }
  exit_ = std::max(0.0, p_.subdomain.Max(g_max)) + 1.0;
}

void DiscriminatingScheme::ComputeWindows() {
  const int n = grid_.dims();
  window_.assign(n, 0);
  // A slab tabulates its own rows: the windows and the emptiness certificate take the whole
  // grid's figures, so that every process sweeps alike and certifies the same (solver/mpi).
  for (int i = 0; i < n; ++i) {
    spread_cells_[i] = p_.subdomain.Max(spread_cells_[i]);
    most_up_[i] = static_cast<int>(p_.subdomain.Max(most_up_[i]));
    most_down_[i] = static_cast<int>(p_.subdomain.Max(most_down_[i]));
  }
  for (int i = 0; i < n; ++i) {
    window_[i] = outer_
                     ? static_cast<int>(std::floor(geo_.margin[i] / grid_.spacing(i) + 0.5 + 1e-9))
                     : static_cast<int>(std::floor(spread_cells_[i] +
                                                   geo_.margin[i] / grid_.spacing(i) + 0.5 + 1e-9));
  }
  // Local windows: each column's own, at most the global one (its spread and error are at
  // most the global ones), in classes up to the largest.
  if (local_) ChooseClasses();
}

absl::Status DiscriminatingScheme::Init(const std::vector<float>* initial) {
  const int n = grid_.dims();
  PlanColumns();
  if (local_) ComputeBlockErrors();
  Tabulate();
  ComputeWindows();
  if (local_) AssignClasses();
  if (local_ && p_.subdomain.Max(box_overflow_ ? 1.0 : 0.0) > 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "solver.fixed_delta_s: a reached box with its one-step error spans more than ", kMaxCells,
        " cells a step along some axis (solver.local_bounds); take a smaller delta"));
  }
  if (!p_.subdomain.whole()) {
    // A landing and its window must stay inside the ghost layers (GhostLayers): otherwise a
    // slab's result would differ from one process'.
    const int reach = std::max(most_reach0_, 0) + window_[0] + (local_ ? 1 : 0);
    const int ghosts = std::max(p_.subdomain.ghosts_before, p_.subdomain.ghosts_after);
    if (reach >= ghosts) {
      return absl::InternalError(absl::StrCat("mpi: OUTER/INNER reach ", reach, " layers along ",
                                              grid_.axis(0).name, ", beyond the ", ghosts,
                                              " ghost layers (a speed bound too low?)"));
    }
  }
  // An empty INNER kernel, certified: a finite viable set has a lowest node along each
  // NOT_VIABLE axis, whose reached box (centre +- window) must stay at or above it, so some
  // node must be able to move up by its whole window in one step (and down, for the highest).
  const Grid& whole = p_.subdomain.whole_grid != nullptr ? *p_.subdomain.whole_grid : grid_;
  for (int i = 0; !outer_ && !local_ && i < n && empty_reason_.empty(); ++i) {
    if (whole.axis(i).boundary != Boundary::kNotViable) continue;
    const bool up = most_up_[i] < window_[i];
    if (up || most_down_[i] < window_[i]) {
      empty_reason_ =
          absl::StrCat("empty: along ", grid_.axis(i).name, " no node moves ", up ? "up" : "down",
                       " by its window (", window_[i], " nodes) in one step (at most ",
                       up ? most_up_[i] : most_down_[i], "); refine that axis or change delta");
    }
  }
  // With local windows the same, node by node: the lowest node's own reached box.
  for (int i = 0; local_ && i < n && empty_reason_.empty(); ++i) {
    if (whole.axis(i).boundary != Boundary::kNotViable) continue;
    const bool up = clear_up_[i] < 0;
    if (up || clear_down_[i] < 0) {
      empty_reason_ = absl::StrCat(
          "empty: along ", grid_.axis(i).name, " no node moves ", up ? "up" : "down",
          " by its own window in one step (short by at least ",
          -(up ? clear_up_[i] : clear_down_[i]), " nodes); refine that axis or change delta");
    }
  }
  // The soundness claims' assumptions (docs/solver.md): OUTER needs f affine in u (the
  // quantisation term covers the control box's velocities only then).
  soundness_ = outer_ ? (p_.model->affine_in_controls() ? Soundness::kOuter : Soundness::kNone)
                      : Soundness::kInner;
  InitialValues();
  if (initial != nullptr) {
    if (initial->size() != v_.size()) {
      return absl::InvalidArgumentError("resume: checkpoint has another number of nodes");
    }
    for (size_t k = 0; k < v_.size(); ++k) v_[k] = std::max(v_[k], (*initial)[k]);
  }
  w_.assign(v_.size(), 0.0f);
  return absl::OkStatus();
}

// The window filter on one block of an axis: `width` (<= block) neighbouring columns of
// `nodes` nodes, `stride` apart from `base` on, each replaced by the min (take_min) or max over
// +-r nodes along the axis; `line` is scratch for nodes x block floats. Its loops over the
// columns are the filter's vector loops: dispatched (cpu_dispatch.h; min and max are exact, so
// every clone gives the same floats).
VIAB_CPU_CLONES void FilterBlock(float* base, int64_t stride, int64_t width, int64_t block,
                                 int nodes, int before, int after, Boundary boundary, bool take_min,
                                 float exit, float* line) {
  for (int m = 0; m < nodes; ++m) {
    std::memcpy(&line[static_cast<size_t>(m) * block], base + m * stride, width * sizeof(float));
  }
  for (int m = 0; m < nodes; ++m) {
    float* dst = base + m * stride;
    for (int64_t c = 0; c < width; ++c) dst[c] = line[static_cast<size_t>(m) * block + c];
    for (int d = -before; d <= after; ++d) {
      if (d == 0) continue;
      int t = m + d;
      if (t < 0 || t >= nodes) {
        if (boundary == Boundary::kPeriodic) {
          t = ((t % nodes) + nodes) % nodes;
        } else if (boundary == Boundary::kExtrapolate || take_min) {
          // Beyond an EXTRAPOLATE end V continues as at the end (in the window already);
          // beyond a NOT_VIABLE end it is the exit value, which lowers no minimum.
          continue;
        } else {
          for (int64_t c = 0; c < width; ++c) dst[c] = exit;
          continue;
        }
      }
      const float* src = &line[static_cast<size_t>(t) * block];
      if (take_min) {
        for (int64_t c = 0; c < width; ++c) dst[c] = std::min(dst[c], src[c]);
      } else {
        for (int64_t c = 0; c < width; ++c) dst[c] = std::max(dst[c], src[c]);
      }
    }
  }
}

void DiscriminatingScheme::FilterAxis(float* w, int a, int before, int after) {
  const int nodes = grid_.nodes(a);
  if (before == 0 && after == 0) return;
  const int64_t stride = grid_.stride(a);
  const int64_t outer_count = grid_.size() / (stride * nodes);
  const int64_t block = std::min<int64_t>(stride, 64);
  const int64_t blocks_per_outer = (stride + block - 1) / block;
  const Boundary boundary = grid_.axis(a).boundary;
  const float exit = static_cast<float>(exit_);
  const bool take_min = outer_;
#pragma omp parallel num_threads(threads_)
  {
    std::vector<float> line(static_cast<size_t>(nodes) * block);
#pragma omp for schedule(static)
    for (int64_t job = 0; job < outer_count * blocks_per_outer; ++job) {
      const int64_t o = job / blocks_per_outer;
      const int64_t i0 = (job % blocks_per_outer) * block;
      FilterBlock(w + o * stride * nodes + i0, stride, std::min(block, stride - i0), block, nodes,
                  before, after, boundary, take_min, exit, line.data());
    }
  }
}

void DiscriminatingScheme::Filter() {
  std::memcpy(w_.data(), v_.data(), v_.size() * sizeof(float));
  // Local windows are one-sided boxes [j, j + length] (TabulateRow), the global ones
  // centred.
  for (int a = 0; a < grid_.dims(); ++a) {
    FilterAxis(w_.data(), a, local_ ? 0 : window_[a], window_[a]);
  }
  if (!local_) return;
  // The last class is the largest windows, w_ itself.
  class_values_.assign(class_window_.size(), w_.data());
  for (size_t c = 0; c < class_w_.size(); ++c) {
    if (class_w_[c].empty()) continue;
    std::memcpy(class_w_[c].data(), v_.data(), v_.size() * sizeof(float));
    for (int a = 0; a < grid_.dims(); ++a) {
      FilterAxis(class_w_[c].data(), a, 0, class_window_[c][a]);
    }
    class_values_[c] = class_w_[c].data();
  }
}

SweepStats DiscriminatingScheme::Sweep() {
  Filter();
  const int n = grid_.dims();
  const int last = n - 1;
  const int line = grid_.nodes(last);
  const int64_t lines = grid_.size() / line;
  const float exit = static_cast<float>(exit_);
  int64_t changed = 0, kernel = 0;
  double max_rise = 0;
  const int ghosts_before = p_.subdomain.ghosts_before, ghosts_after = p_.subdomain.ghosts_after;
  const int nodes0 = grid_.nodes(0);
#pragma omp parallel num_threads(threads_) reduction(+ : changed, kernel) reduction(max : max_rise)
  {
    std::vector<int> k(n, 0);
    std::vector<int64_t> landing(columns_);
    std::vector<int64_t> per_u(pairs_u_), per_v(pairs_v_);
#pragma omp for schedule(dynamic, 16)
    for (int64_t l = 0; l < lines; ++l) {
      int64_t rest = l;
      for (int j = last - 1; j >= 0; --j) {
        k[j] = static_cast<int>(rest % grid_.nodes(j));
        rest /= grid_.nodes(j);
      }
      // Ghost layers of a slab hold a neighbour's values: read, never updated or counted.
      if (last > 0 && (k[0] < ghosts_before || k[0] >= nodes0 - ghosts_after)) continue;
      int64_t row0 = 0;
      for (int j = 0; j < last; ++j) row0 += rstride_[j] * k[j];
      for (int m = 0; m < line; ++m) {
        const int64_t node = l * line + m;
        float& vx = v_[node];
        if (vx >= exit) continue;  // nothing lies above the exit value
        k[last] = m;
        const int64_t row = row0 + rstride_[last] * m;
        const int8_t* d = &table_[row * columns_];
        for (int i = 0; i < n; ++i) {
          const AxisTerm& t = terms_[i];
          const int64_t count = outer_ ? t.control_combos * t.disturbance_combos : t.control_combos;
          for (int64_t c = 0; c < count; ++c) {
            landing[t.first_column + c] = Land(i, k[i], d[t.first_column + c]);
          }
        }
        int64_t fixed = 0;
        for (int32_t c : fixed_columns_) fixed += landing[c];
        for (int64_t a = 0; a < pairs_u_; ++a) {
          int64_t at = fixed;
          for (size_t q = 0; q < width_u_; ++q) at += landing[u_columns_[a * width_u_ + q]];
          per_u[a] = at;
        }
        float best;
        if (outer_) {
          for (int64_t b = 0; b < pairs_v_; ++b) {
            int64_t at = 0;
            for (size_t q = 0; q < width_v_; ++q) at += landing[v_columns_[b * width_v_ + q]];
            per_v[b] = at;
          }
          // max(V, max over v of min over u). A wind whose min over u falls to the best so
          // far cannot raise it: its remaining controls are skipped (the value is exact).
          best = vx;
          for (int64_t b = 0; b < pairs_v_ && best < exit; ++b) {
            float low = exit;
            for (int64_t a = 0; a < pairs_u_; ++a) {
              int64_t at = per_u[a] + per_v[b];
              const int32_t* both = &uv_columns_[(a * pairs_v_ + b) * width_uv_];
              for (size_t q = 0; q < width_uv_; ++q) at += landing[both[q]];
              if (at >= 0) low = std::min(low, w_[at]);
              if (low <= best) break;
            }
            best = std::max(best, low);
          }
        } else {
          // max(V, min over u): a control that keeps V where it is ends the search.
          best = exit;
          const uint8_t* cls = local_ ? &row_class_[row * pairs_u_] : nullptr;
          for (int64_t a = 0; a < pairs_u_; ++a) {
            if (per_u[a] < 0) continue;
            const float* w = cls == nullptr ? w_.data() : class_values_[cls[a]];
            best = std::min(best, w[per_u[a]]);
            if (best <= vx) break;
          }
        }
        if (best > vx) {
          max_rise = std::max(max_rise, static_cast<double>(best - vx));
          vx = best;
          ++changed;
        }
        if (vx <= 0) ++kernel;
      }
    }
  }
  SweepStats s;
  s.residual_rate = max_rise / geo_.delta;
  s.kernel_nodes = kernel;
  s.changed_nodes = changed;
  return s;
}

CertifiedChoice DiscriminatingScheme::Certify(const Dynamics& model, absl::Span<const float> values,
                                              const std::vector<int>& k) const {
  const int n = grid_.dims();
  RowScratch scratch(*this);
  RowFigures figures(n);
  std::vector<int8_t> row(columns_), need(local_ ? columns_ : 0);
  TabulateRow(model, k, scratch, row.data(), local_ ? need.data() : nullptr, figures);
  CertifiedChoice best;
  best.reached = std::numeric_limits<double>::infinity();
  std::vector<int> lo(n), hi(n), t(n);
  for (int64_t a = 0; a < pairs_u_; ++a) {
    // Sweep's landing of u's rounded centre displacement, axis by axis (Land), then the
    // window filter's box around it: the largest V over the cells R(x, u) meets. Beyond a
    // NOT_VIABLE end the filter gives the exit value (the control is not certified); beyond
    // an EXTRAPOLATE end V continues as at the end (inside the box already); PERIODIC wraps.
    bool outside = false;
    const std::vector<int>& window = local_ ? class_window_[ClassOf(need.data(), a)] : window_;
    for (int i = 0; i < n && !outside; ++i) {
      const int64_t at = Land(i, k[i], row[pair_columns_[a * pairs_v_][i]]);
      if (at < 0) {
        outside = true;
        break;
      }
      const int c = static_cast<int>(at / grid_.stride(i));
      lo[i] = local_ ? c : c - window[i];
      hi[i] = c + window[i];
      if (grid_.axis(i).boundary == Boundary::kExtrapolate) {
        lo[i] = std::max(lo[i], 0);
        hi[i] = std::min(hi[i], grid_.nodes(i) - 1);
      } else if (grid_.axis(i).boundary == Boundary::kNotViable &&
                 (lo[i] < 0 || hi[i] > grid_.nodes(i) - 1)) {
        outside = true;
      }
    }
    if (outside) continue;
    // The box's largest value, stopped once it cannot beat the best control so far.
    double reached = -std::numeric_limits<double>::infinity();
    t = lo;
    while (true) {
      int64_t flat = 0;
      for (int i = 0; i < n; ++i) {
        const int m = grid_.nodes(i);
        flat += static_cast<int64_t>(((t[i] % m) + m) % m) * grid_.stride(i);
      }
      reached = std::max(reached, static_cast<double>(values[flat]));
      if (reached >= best.reached) break;
      int i = n - 1;
      while (i >= 0 && ++t[i] > hi[i]) {
        t[i] = lo[i];
        --i;
      }
      if (i < 0) break;
    }
    if (reached < best.reached) {
      best.reached = reached;
      best.control = a;
    }
  }
  return best;
}

std::string DiscriminatingScheme::LocalDescription() const {
  if (!local_) return "";
  int64_t blocks = 1;
  for (int b : blocks_) blocks *= b;
  std::vector<std::string> classes;
  const int64_t all = std::max<int64_t>(1, rows_ * pairs_u_);
  for (size_t c = 0; c < class_window_.size(); ++c) {
    classes.push_back(absl::StrFormat(
        "[%s] %.1f%%", absl::StrJoin(class_window_[c], ", "),
        c < class_pairs_.size() ? 100.0 * static_cast<double>(class_pairs_[c]) / all : 0.0));
  }
  return absl::StrCat(
      ", node-local windows over ", blocks, " blocks (",
      geo_.bounds.source == "declared" ? "declared" : "estimated",
      " bounds each), one-sided boxes, lengths per class and share of (node, control) pairs: ",
      absl::StrJoin(classes, ", "));
}

std::string DiscriminatingScheme::Describe() const {
  auto fmt = [](const std::vector<double>& v) {
    return absl::StrJoin(v, ", ", [](std::string* out, double x) {
      absl::StrAppend(out, absl::StrFormat("%.4g", x));
    });
  };
  std::vector<double> margin_cells;
  for (int i = 0; i < grid_.dims(); ++i) margin_cells.push_back(geo_.margin[i] / grid_.spacing(i));
  std::vector<std::string> intervals;
  for (int j = 0; j < p_.controls.components(); ++j) {
    if (IsInterval(p_, j)) intervals.push_back(p_.model->controls()[j].name);
  }
  return absl::StrCat(
      outer_ ? "outer discriminating kernel" : "inner guaranteed kernel", ": delta ",
      absl::StrFormat("%.4g", geo_.delta), " s, ", intervals.empty() ? "" : "interval controls [",
      absl::StrJoin(intervals, ", "), intervals.empty() ? "" : "], ",
      outer_ ? "dilation" : "one-step error", " [", fmt(margin_cells), "] cells, windows [",
      absl::StrJoin(window_, ", "), "] nodes, bounds ", geo_.bounds.source, ", ", columns_,
      " columns x ", rows_, " rows, ", pairs_u_ * pairs_v_, outer_ ? " (u, v) pairs" : " controls",
      ", ", threads_, " threads", LocalDescription(), empty_reason_.empty() ? "" : "; ",
      empty_reason_);
}

}  // namespace

KernelGeometry ComputeKernelGeometry(const Problem& p, double delta) {
  const Grid& grid = p.grid;
  const int n = grid.dims();
  const bool outer = p.settings.algorithm == AlgorithmKind::kOuter;
  KernelGeometry geo;
  // A slab of a distributed solve takes the whole grid's box: every rank the same constants.
  geo.bounds = ResolveBounds(
      *p.model, BoxOf(p.subdomain.whole_grid != nullptr ? *p.subdomain.whole_grid : grid,
                      p.controls, p.disturbances));
  const DynamicsBounds& b = geo.bounds.bounds;
  geo.lag_control.assign(n, -1);
  {
    std::vector<double> centre(n);
    for (int i = 0; i < n; ++i) centre[i] = 0.5 * (grid.axis(i).lower + grid.axis(i).upper);
    for (int i = 0; i < n; ++i) {
      double rate = 0;
      geo.lag_control[i] = p.model->LinearLag(i, centre, &rate);
    }
  }
  geo.quantisation.assign(n, 0.0);
  geo.interval.assign(n, 0.0);
  const std::vector<double> v_margin = WindGapMargin(p, b);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < p.controls.components(); ++j) {
      if (IsInterval(p, j)) {
        geo.interval[i] += b.control[i][j] * (p.controls.upper(j) - p.controls.lower(j)) / 2;
      } else {
        geo.quantisation[i] += b.control[i][j] * LargestGap(p.controls.values(j)) / 2;
      }
    }
  }
  double fastest = std::numeric_limits<double>::infinity();  // min_i h_i / M_i
  for (int i = 0; i < n; ++i) {
    if (b.speed[i] > 0) fastest = std::min(fastest, grid.spacing(i) / b.speed[i]);
  }
  if (std::isinf(fastest)) fastest = 1.0;
  const double cap = kMaxDisplacementCells * 0.9 * fastest;
  if (delta <= 0) {
    // Preset: the delta whose largest margin per second, relative to the axis' speed, is
    // smallest (a coarse log search; the optimum is flat). An interval's own half-width is
    // no excess (its window is the landing segment itself), so it does not count.
    double best = std::numeric_limits<double>::infinity();
    for (int s = 0; s <= 320; ++s) {
      const double d = std::min(cap, fastest * std::pow(10.0, -2.0 + s * 0.0125));
      const std::vector<double> m = Margins(p, geo, d, outer, v_margin);
      double worst = 0;
      for (int i = 0; i < n; ++i) {
        if (b.speed[i] > 0) {
          worst =
              std::max(worst, (m[i] - CommandTime(geo, i, d) * geo.interval[i]) / (d * b.speed[i]));
        }
      }
      if (worst < best) {
        best = worst;
        delta = d;
      }
    }
  }
  geo.delta = delta;
  geo.margin = Margins(p, geo, delta, outer, v_margin);
  // INNER: between 0 and delta the state stays in the hull of its start box (node +- e)
  // and the box it reaches (viable cells, inside K); K is a box, so the hull is inside K
  // when the start box is: the erosion is e itself, not e + M delta.
  geo.erosion = geo.margin;
  return geo;
}

struct CertifiedStrategy::Impl {
  Problem problem;  // the kernel's, its model dropped once the windows are known
  std::unique_ptr<DiscriminatingScheme> scheme;
  double delta = 0;
};

CertifiedStrategy::CertifiedStrategy() = default;
CertifiedStrategy::~CertifiedStrategy() = default;

absl::StatusOr<std::shared_ptr<const CertifiedStrategy>> CertifiedStrategy::Make(
    const Problem& problem, double delta) {
  if (problem.settings.algorithm != AlgorithmKind::kInner) {
    return absl::FailedPreconditionError(
        "certified strategy: only an INNER kernel carries one (algorithm is not inner)");
  }
  if (!(delta > 0) || !std::isfinite(delta)) {
    return absl::InvalidArgumentError(
        absl::StrCat("certified strategy: delta must be > 0 s, got ", delta));
  }
  std::shared_ptr<CertifiedStrategy> s(new CertifiedStrategy());
  s->impl_ = std::make_unique<Impl>();
  Impl& m = *s->impl_;
  m.problem = problem;
  m.problem.subdomain = Subdomain();
  m.delta = delta;
  KernelGeometry geo = ComputeKernelGeometry(m.problem, delta);
  m.scheme = std::make_unique<DiscriminatingScheme>(
      m.problem, std::move(geo), ResolveThreads(problem.settings.threads, problem.grid.size()));
  m.scheme->InitWindowsOnly();
  // Queries evaluate the caller's model (At): no pointer to it outlives this call.
  m.problem.model.reset();
  return std::shared_ptr<const CertifiedStrategy>(std::move(s));
}

namespace {
bool SameValues(const std::vector<std::vector<double>>& a,
                const std::vector<std::vector<double>>& b) {
  if (a.size() != b.size()) return false;
  for (size_t j = 0; j < a.size(); ++j) {
    if (a[j].size() != b[j].size()) return false;
    for (size_t k = 0; k < a[j].size(); ++k) {
      if (!(a[j][k] == b[j][k] || (IsHold(a[j][k]) && IsHold(b[j][k])))) return false;
    }
  }
  return true;
}
}  // namespace

bool CertifiedStrategy::Fits(const Kernel& kernel) const {
  const Grid& g = impl_->problem.grid;
  if (g.dims() != kernel.grid.dims() || impl_->delta != kernel.stats.delta_min) return false;
  for (int i = 0; i < g.dims(); ++i) {
    const GridAxis &a = g.axis(i), &b = kernel.grid.axis(i);
    if (a.lower != b.lower || a.upper != b.upper || a.nodes != b.nodes ||
        a.boundary != b.boundary) {
      return false;
    }
  }
  return SameValues(impl_->problem.controls.all_values(), kernel.controls.all_values()) &&
         SameValues(impl_->problem.disturbances.all_values(), kernel.disturbances.all_values());
}

absl::StatusOr<std::shared_ptr<const CertifiedStrategy>> CertifiedStrategy::Of(
    const Kernel& kernel, const Dynamics& model) {
  if (kernel.stats.algorithm != AlgorithmKind::kInner) {
    return absl::FailedPreconditionError(
        absl::StrCat("policy.rule CERTIFIED: kernel '", kernel.name.substr(0, 200), "' is ",
                     AlgorithmName(kernel.stats.algorithm),
                     "; only an INNER kernel carries a certified strategy"));
  }
  std::lock_guard<std::mutex> lock(kernel.cache->mu);
  if (kernel.cache->certified != nullptr && kernel.cache->certified->Fits(kernel)) {
    return kernel.cache->certified;
  }
  Problem p;
  p.name = kernel.name;
  p.model_name = kernel.model;
  p.parameters = kernel.parameters;
  // Not owned: Make drops it before returning.
  std::shared_ptr<const Dynamics> borrowed(std::shared_ptr<const Dynamics>(), &model);
  p.model = kernel.controls.has_hold()
                ? std::make_shared<HoldingDynamics>(borrowed, kernel.controls)
                : borrowed;
  p.grid = kernel.grid;
  p.controls = kernel.controls;
  p.disturbances = kernel.disturbances;
  p.settings.algorithm = AlgorithmKind::kInner;
  // The windows the kernel was solved with (older files have no such option: global).
  absl::StatusOr<viab::v1::ProblemSpec> spec = ParseSpecJson(kernel.spec_json);
  p.settings.local_bounds = spec.ok() && spec->solver().local_bounds();
  p.settings.time_step = TimeStepKind::kFixed;
  p.settings.fixed_delta = kernel.stats.delta_min;
  ASSIGN_OR_RETURN(std::shared_ptr<const CertifiedStrategy> s, Make(p, kernel.stats.delta_min));
  kernel.cache->certified = s;
  return s;
}

CertifiedStrategy::Choice CertifiedStrategy::At(const Dynamics& model,
                                                absl::Span<const float> values,
                                                absl::Span<const double> x) const {
  const Grid& g = impl_->problem.grid;
  const CandidateSet& controls = impl_->problem.controls;
  const int n = g.dims();
  Choice c;
  c.node.resize(n);
  std::vector<double> at(n);
  for (int i = 0; i < n; ++i) {
    const int m = g.nodes(i);
    int64_t k = std::llround((x[i] - g.axis(i).lower) / g.spacing(i));
    if (g.axis(i).boundary == Boundary::kPeriodic) {
      k = ((k % m) + m) % m;
    } else {
      k = std::clamp<int64_t>(k, 0, m - 1);  // beyond the box: the nearest boundary node
    }
    c.node[i] = static_cast<int>(k);
    c.flat += k * g.stride(i);
    at[i] = g.coordinate(i, c.node[i]);
  }
  std::shared_ptr<const Dynamics> borrowed(std::shared_ptr<const Dynamics>(), &model);
  if (controls.has_hold()) {
    const HoldingDynamics holding(borrowed, controls);
    c.choice = impl_->scheme->Certify(holding, values, c.node);
  } else {
    c.choice = impl_->scheme->Certify(model, values, c.node);
  }
  if (c.choice.control < 0) c.choice.control = 0;  // every control leaves: none is certified
  c.u.resize(controls.components());
  controls.Combination(c.choice.control, absl::MakeSpan(c.u));
  ResolveHold(model, controls, at, absl::MakeSpan(c.u));
  return c;
}

double CertifiedStrategy::delta() const { return impl_->delta; }
const std::vector<int>& CertifiedStrategy::windows() const { return impl_->scheme->windows(); }

int GhostLayers(const Problem& problem) {
  if (problem.settings.algorithm == AlgorithmKind::kUpwind) return 1;
  const double fixed =
      problem.settings.time_step == TimeStepKind::kFixed ? problem.settings.fixed_delta : 0.0;
  const KernelGeometry g = ComputeKernelGeometry(problem, fixed);
  const double h0 = problem.grid.spacing(0);
  const double motion = g.bounds.bounds.speed[0] * g.delta / h0;
  // OUTER's window is floor(rho / h + 1/2); INNER's adds the winds' spread, at most the motion.
  const double window = std::floor(g.margin[0] / h0 + 0.5 + 1e-9) +
                        (problem.settings.algorithm == AlgorithmKind::kInner ? motion : 0.0);
  return static_cast<int>(std::ceil(motion) + std::ceil(window)) + 1;
}

namespace {

absl::Status CheckStep(const Problem& problem, const KernelGeometry& geo) {
  for (int i = 0; i < problem.grid.dims(); ++i) {
    if (geo.bounds.bounds.speed[i] * geo.delta / problem.grid.spacing(i) > kMaxDisplacementCells) {
      return absl::InvalidArgumentError(absl::StrCat(
          "solver.fixed_delta_s: ", geo.delta, " s moves axis ", problem.grid.axis(i).name,
          " by up to ", geo.bounds.bounds.speed[i] * geo.delta / problem.grid.spacing(i),
          " cells a step; at most ", kMaxDisplacementCells, " are tabulated"));
    }
  }
  return absl::OkStatus();
}

KernelGeometry ProblemGeometry(const Problem& problem) {
  const double fixed =
      problem.settings.time_step == TimeStepKind::kFixed ? problem.settings.fixed_delta : 0.0;
  return ComputeKernelGeometry(problem, fixed);
}

}  // namespace

absl::Status CheckKernelStep(const Problem& problem) {
  if (problem.settings.algorithm == AlgorithmKind::kUpwind) return absl::OkStatus();
  return CheckStep(problem, ProblemGeometry(problem));
}

absl::StatusOr<std::unique_ptr<Scheme>> MakeDiscriminatingScheme(
    const Problem& problem, const std::vector<float>* initial) {
  KernelGeometry geo = ProblemGeometry(problem);
  RETURN_IF_ERROR(CheckStep(problem, geo));
  auto scheme = std::make_unique<DiscriminatingScheme>(
      problem, std::move(geo), ResolveThreads(problem.settings.threads, problem.grid.size()));
  absl::Status s = scheme->Init(initial);
  if (!s.ok()) return s;
  return std::unique_ptr<Scheme>(std::move(scheme));
}

}  // namespace viab
