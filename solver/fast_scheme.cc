// The fast implementation of scheme (9)-(11), built for the paper's 9*10^7-node grid.
//
// - Storage: one contiguous float32 array in an internal axis order: the axes f depends
//   on first, the axes it does not (chi_K for the aircraft) next, and the longest axis f
//   depends on last, as the "line" the inner loops run along (padded to 16 lanes).
// - Tabulation: f does not change between sweeps, so f_i / h_i for every column of the
//   separation plan (separation.h) and the node's stable step are computed once per
//   "reduced line" (the axes f ignores dropped) into a table. Lines that differ only in
//   ignored axes are neighbours in memory and share one table row. When the table does not
//   fit the memory budget, the row is recomputed per reduced line instead (same code).
// - Min-max split along the model's structure; the inner loops run over the line's nodes
//   with no branches but selects, so they vectorise.
// - Gauss-Seidel: each line is updated in place, lines in alternating order; planes along
//   the slab axis are coloured even/odd so threads never touch a plane another thread may
//   read. A finite horizon (one uniform time) uses Jacobi steps into a second array.
// - Iterates never decrease (monotone scheme from V_0 = g), so max(V + delta H, g) is
//   V + delta max(H, 0): g is not needed after V_0, and the residual rate is max(H, 0).
// - LOCAL_SOLVE: instead of a step delta H, each node rises to a safe under-estimate of the
//   value that solves its own equation H = 0 given its neighbours (LocalSolveStep).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <utility>

#ifdef __AVX512F__
#include <immintrin.h>
#endif

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/status_macros.h"
#include "solver/acceleration.h"
#include "solver/aligned_buffer.h"
#include "solver/cpu_dispatch.h"
#include "solver/finite_differences.h"
#include "solver/scheme.h"
#include "solver/separation.h"
#include "solver/time_stepping.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace viab {
namespace {

constexpr int kLanes = 16;

// Sixteen lanes of a line. GCC/Clang vector extensions: one AVX-512 register here, two
// AVX2 or four SSE registers elsewhere; the min-max's accumulators stay in registers. Aligned
// to 64 bytes explicitly: a vector type's natural alignment follows the instruction set the
// translation unit is built for (16 bytes for the x86-64-v2 baseline), but the AVX-512 clone
// of ProcessLine accesses Scratch's Lanes members with 64-byte aligned moves.
using Lanes = float __attribute__((vector_size(kLanes * sizeof(float)), aligned(64)));
// Lane-wise comparisons of Lanes give Ints (-1 true, 0 false).
using Ints = int32_t __attribute__((vector_size(kLanes * sizeof(int32_t)), aligned(64)));

int ThreadId() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

class FastScheme : public Scheme {
 public:
  FastScheme(const Problem& p, int threads) : p_(p), threads_(threads) {}

  absl::Status Init(const std::vector<float>* initial);
  SweepStats Sweep() override;
  std::vector<float> Values() const override;
  double min_delta() const override { return min_delta_; }
  double max_delta() const override { return max_delta_; }
  uint64_t horizon_steps() const override { return horizon_steps_; }
  int threads() const override { return threads_; }
  std::string Describe() const override { return description_; }
  void ReadLayer(int k, float* out) const override {
    ForLayer(k, [&](int64_t node, int64_t i) { out[i] = v_[kLanes + node]; });
  }
  void WriteLayer(int k, const float* in) override {
    ForLayer(k, [&](int64_t node, int64_t i) { v_[kLanes + node] = in[i]; });
  }
  absl::Span<float> mutable_state() override {
    return absl::Span<float>(v_.data() + kLanes, static_cast<size_t>(lines_ * line_len_));
  }
  double value_bound() const override { return value_bound_; }
  uint64_t order_period() const override {
    return p_.settings.tail_extrapolation ? 2 : uint64_t{2} << std::max(n_ - 2, 0);
  }

 private:
  struct Scratch {
    AlignedBuffer diff_right, diff_left;  // per internal axis, kPad floats each
    AlignedBuffer h, sv;
    AlignedBuffer row;  // on-the-fly table row
    int64_t row_id = -1;
    std::vector<double> x, u, v, f;
    std::vector<int> index;
    AlignedBuffer out;
    // This sweep's statistics per lane, reduced once per sweep (not per line): the
    // horizontal reductions cost more than a line's update loop.
    AlignedBuffer piece_s, slope0;
    Lanes residual{};
    Ints kernel{}, left{};
  };

  void Layout();
  // Chooses the (u, v) points FillRow evaluates the model at (see EvaluationPoint).
  void PlanEvaluations();
  void FillRow(int64_t reduced_line, float* row, Scratch& s) const;
  const float* Row(int64_t reduced_line, Scratch& s) const;
  void LineCoordinates(int64_t line, std::vector<int>& idx) const;
  // idx: the line's index along each outer internal axis (kept by the caller, so the hot
  // path does no integer division). The sweep's hot loop: built for x86-64-v4 (AVX-512), v3
  // (AVX2) and the baseline in a portable build, one chosen at load time (cpu_dispatch.h); what it
  // calls per chunk is inlined into each clone.
  VIAB_CPU_CLONES void ProcessLine(int64_t line, const int* idx, const float* src, float* dst,
                                   Scratch& s) const;
  VIAB_ALWAYS_INLINE void Hamiltonian(const float* row, Scratch& s) const;
  // H on `Chunks` consecutive 16-lane chunks of a line from `chunk` on, in one pass over
  // program_: the program's bookkeeping is shared by the chunks, and their independent
  // accumulators keep the vector units busy.
  template <int Chunks, bool kPieces>
  VIAB_ALWAYS_INLINE void HamiltonianChunks(const float* row, int chunk, Scratch& s) const;
  // LOCAL_SOLVE: how far V may rise at the nodes of chunk c (lane offset), given H there
  // (h0 = max(H, 0)) and LOCAL_CFL's rise `cfl`. See "Local solves" below.
  VIAB_ALWAYS_INLINE Lanes LocalSolveStep(const float* row, int c, Lanes h0, Lanes cfl,
                                          Scratch& s) const;
  // Flattens plan_ into program_ (the order Hamiltonian evaluates terms in).
  void CompileProgram();
  int64_t SpecOffset(int64_t line) const;
  // Calls visit(internal node, index in the layer) for every node of layer k of grid axis 0.
  template <typename Visit>
  void ForLayer(int k, Visit visit) const;
  bool Frozen(const int* idx) const {
    return ghost_lines_ && (idx[cut_axis_] < first_updated_ || idx[cut_axis_] >= end_updated_);
  }

  const Problem& p_;
  int threads_;
  int n_ = 0;
  std::vector<int> perm_;                // internal axis a is grid axis perm_[a]
  std::vector<int> inv_perm_;            // grid axis i is internal axis inv_perm_[i]
  std::vector<int> nodes_;               // per internal axis
  std::vector<int64_t> line_stride_;     // per outer internal axis, in lines
  std::vector<int64_t> reduced_stride_;  // per tabulated outer axis, in reduced lines
  int line_len_ = 0, pad_ = 0;
  int64_t lines_ = 0, reduced_lines_ = 0, lines_per_row_ = 1;
  int tabulated_outer_ = 0;  // internal axes [0, tabulated_outer_) index the table rows
  SeparationPlan plan_;
  // One model evaluation per point fills every column whose term's (U_i, W_i) combination
  // the point's candidate indices select. A column needs one point that agrees with it on
  // U_i and W_i only, so points are packed greedily: the aircraft's 45 columns need 16
  // evaluations per node instead of 29 (one per distinct term signature and combination).
  struct EvaluationPoint {
    std::vector<double> u, v;
    std::vector<std::pair<int, int64_t>> writes;  // (state component, column)
  };
  std::vector<EvaluationPoint> points_;
  // The min-max as a flat program: every term evaluation of a node, in evaluation order,
  // as the offsets of its f / h column in a table row and of its axis's differences in the
  // scratch arrays. Walking it costs two integer loads per term; walking the plan's nested
  // vectors cost more scalar work than the vector arithmetic it drove.
  struct TermRef {
    int32_t column;  // (1 + column) * line_len_
    int32_t diff;    // axis * pad_
  };
  struct GroupProgram {
    int32_t control_combos, disturbance_combos, v_terms, uv_terms, u_terms;
  };
  std::vector<TermRef> program_;
  std::vector<GroupProgram> group_program_;
  int pieces_ = 0;
  int64_t slope_column_ = 0;
  bool local_solve_ = false;
  // A table row: the stable step, then each column of f_i / h_i, line_len_ floats each (no
  // padding: the vector loads run into the next column, harmlessly, see ProcessLine).
  int64_t row_floats_ = 0;
  bool tabulated_ = false;
  bool uniform_delta_ = false;
  float uniform_delta_value_ = 0;
  std::vector<float> inv_h_;        // per internal axis
  std::vector<int> term_axis_;      // per term (state component): its internal axis
  std::vector<Boundary> boundary_;  // per internal axis
  // 1 for the lanes a line updates, 0 past its end (and on ghost nodes when the line runs
  // along a subdomain's axis 0): masks the statistics and the update.
  AlignedBuffer update_mask_;
  // Subdomain: grid axis 0 is internal axis cut_axis_; only its nodes [first_updated_,
  // end_updated_) are updated. ghost_lines_: whole lines are ghosts (cut_axis_ is outer).
  int cut_axis_ = 0, first_updated_ = 0, end_updated_ = 0;
  bool ghost_lines_ = false;
  std::vector<float> exit_;  // per internal axis
  AlignedBuffer v_, next_, table_;
  std::vector<std::vector<int64_t>> phases_;  // slab indices per colour
  int slab_axis_ = -1;
  int64_t lines_per_slab_ = 1;
  mutable std::vector<Scratch> scratch_;
  double min_delta_ = 0, max_delta_ = 0;
  double value_bound_ = 0;
  uint64_t horizon_steps_ = 0;
  // Sweep orders: the outer axes inside a slab each run forwards or backwards, a pattern
  // of bits per sweep (SweepPattern). Gauss-Seidel carries information along the sweep
  // direction within one sweep, and the dynamics carry it along every axis both ways, so
  // the orders cycle through every pattern (each followed by its mirror image). Under tail
  // extrapolation only all-forward and all-backward alternate: its windows must each apply
  // the same map, and windows of a whole 2^(n-1)-sweep cycle jump too seldom (the shorter
  // order costs 2 % more plain sweeps, the jumps save half of them; performance.md).
  uint64_t sweeps_done_ = 0;
  uint64_t SweepPattern(uint64_t sweep) const {
    const int axes = std::max(n_ - 2, 0);
    const uint64_t all = axes >= 63 ? ~uint64_t{0} : (uint64_t{1} << axes) - 1;
    const uint64_t g = p_.settings.tail_extrapolation ? 0 : (sweep / 2) & all;
    return sweep % 2 == 0 ? g : ~g & all;
  }
  std::string description_;
};

void FastScheme::Layout() {
  const Grid& grid = p_.grid;
  n_ = grid.dims();
  const Structure structure = p_.model->structure();
  // The line: the longest axis f depends on (the longest axis if f depends on none).
  int line = -1;
  for (int i = 0; i < n_; ++i) {
    if (structure.state[i] && (line < 0 || grid.nodes(i) >= grid.nodes(line))) line = i;
  }
  if (line < 0) {
    line = 0;
    for (int i = 1; i < n_; ++i) {
      if (grid.nodes(i) >= grid.nodes(line)) line = i;
    }
  }
  std::vector<int> dep, indep;
  for (int i = 0; i < n_; ++i) {
    if (i == line) continue;
    (structure.state[i] ? dep : indep).push_back(i);
  }
  // The largest tabulated axis outermost: it is the slab axis the threads share.
  std::stable_sort(dep.begin(), dep.end(),
                   [&](int a, int b) { return grid.nodes(a) > grid.nodes(b); });
  perm_ = dep;
  perm_.insert(perm_.end(), indep.begin(), indep.end());
  perm_.push_back(line);
  tabulated_outer_ = static_cast<int>(dep.size());
  inv_perm_.assign(n_, 0);
  nodes_.assign(n_, 0);
  inv_h_.assign(n_, 0);
  for (int a = 0; a < n_; ++a) {
    inv_perm_[perm_[a]] = a;
    nodes_[a] = grid.nodes(perm_[a]);
    inv_h_[a] = static_cast<float>(1.0 / grid.spacing(perm_[a]));
  }
  line_len_ = nodes_[n_ - 1];
  pad_ = (line_len_ + kLanes - 1) / kLanes * kLanes;
  cut_axis_ = inv_perm_[0];
  first_updated_ = p_.subdomain.ghosts_before;
  end_updated_ = nodes_[cut_axis_] - p_.subdomain.ghosts_after;
  ghost_lines_ = !p_.subdomain.whole() && cut_axis_ < n_ - 1;
  const bool ghost_lanes = !p_.subdomain.whole() && cut_axis_ == n_ - 1;
  update_mask_.Resize(pad_);
  for (int j = 0; j < pad_; ++j) {
    const bool on = j < line_len_ && (!ghost_lanes || (j >= first_updated_ && j < end_updated_));
    update_mask_[j] = on ? 1.0f : 0.0f;
  }
  boundary_.clear();
  for (int a = 0; a < n_; ++a) boundary_.push_back(grid.axis(perm_[a]).boundary);
  line_stride_.assign(n_, 1);
  lines_ = 1;
  for (int a = n_ - 2; a >= 0; --a) {
    line_stride_[a] = lines_;
    lines_ *= nodes_[a];
  }
  lines_per_row_ = 1;
  for (int a = tabulated_outer_; a < n_ - 1; ++a) lines_per_row_ *= nodes_[a];
  reduced_lines_ = lines_ / lines_per_row_;
  reduced_stride_.assign(tabulated_outer_, 1);
  for (int a = tabulated_outer_ - 2; a >= 0; --a) {
    reduced_stride_[a] = reduced_stride_[a + 1] * nodes_[a + 1];
  }
}

void FastScheme::LineCoordinates(int64_t line, std::vector<int>& idx) const {
  for (int a = 0; a < n_ - 1; ++a) idx[a] = static_cast<int>((line / line_stride_[a]) % nodes_[a]);
  idx[n_ - 1] = 0;
}

int64_t FastScheme::SpecOffset(int64_t line) const {
  int64_t off = 0;
  for (int a = 0; a < n_ - 1; ++a) {
    off += ((line / line_stride_[a]) % nodes_[a]) * p_.grid.stride(perm_[a]);
  }
  return off;
}

void FastScheme::PlanEvaluations() {
  // Candidate indices per component of a combination over `components` (the mixed radix
  // of CandidateSet::SubCombination, last component fastest).
  auto decode = [](const CandidateSet& set, const std::vector<int>& components, int64_t combo,
                   std::vector<int>& index) {
    for (int k = static_cast<int>(components.size()) - 1; k >= 0; --k) {
      const int64_t m = static_cast<int64_t>(set.values(components[k]).size());
      index[components[k]] = static_cast<int>(combo % m);
      combo /= m;
    }
  };
  auto encode = [](const CandidateSet& set, const std::vector<int>& components,
                   const std::vector<int>& index) {
    int64_t combo = 0;
    for (int c : components) {
      combo = combo * static_cast<int64_t>(set.values(c).size()) + index[c];
    }
    return combo;
  };
  // Distinct signatures, the largest first (they constrain a point the most).
  std::vector<int> sigs;
  for (size_t t = 0; t < plan_.terms.size(); ++t) {
    bool seen = false;
    for (int e : sigs) {
      seen |= plan_.terms[e].controls == plan_.terms[t].controls &&
              plan_.terms[e].disturbances == plan_.terms[t].disturbances;
    }
    if (!seen) sigs.push_back(static_cast<int>(t));
  }
  std::stable_sort(sigs.begin(), sigs.end(), [&](int a, int b) {
    return plan_.terms[a].columns() > plan_.terms[b].columns();
  });
  std::vector<std::vector<bool>> covered;
  int64_t left = 0;
  for (int t : sigs) {
    covered.emplace_back(plan_.terms[t].columns(), false);
    left += plan_.terms[t].columns();
  }
  const int nu = p_.controls.components(), nv = p_.disturbances.components();
  std::vector<int> ui(nu), vi(nv), cu(nu), cv(nv);
  points_.clear();
  while (left > 0) {
    std::vector<int> fixed_u(nu, -1), fixed_v(nv, -1);
    for (size_t k = 0; k < sigs.size(); ++k) {
      const TermLayout& term = plan_.terms[sigs[k]];
      for (int64_t col = 0; col < term.columns(); ++col) {
        if (covered[k][col]) continue;
        decode(p_.controls, term.controls, col / term.disturbance_combos, cu);
        decode(p_.disturbances, term.disturbances, col % term.disturbance_combos, cv);
        bool fits = true;
        for (int c : term.controls) fits &= fixed_u[c] < 0 || fixed_u[c] == cu[c];
        for (int c : term.disturbances) fits &= fixed_v[c] < 0 || fixed_v[c] == cv[c];
        if (!fits) continue;
        for (int c : term.controls) fixed_u[c] = cu[c];
        for (int c : term.disturbances) fixed_v[c] = cv[c];
        break;
      }
    }
    EvaluationPoint point;
    point.u.resize(nu);
    point.v.resize(nv);
    for (int j = 0; j < nu; ++j) {
      ui[j] = std::max(fixed_u[j], 0);
      point.u[j] = p_.controls.values(j)[ui[j]];
    }
    for (int j = 0; j < nv; ++j) {
      vi[j] = std::max(fixed_v[j], 0);
      point.v[j] = p_.disturbances.values(j)[vi[j]];
    }
    for (size_t k = 0; k < sigs.size(); ++k) {
      const TermLayout& term = plan_.terms[sigs[k]];
      const int64_t col = encode(p_.controls, term.controls, ui) * term.disturbance_combos +
                          encode(p_.disturbances, term.disturbances, vi);
      if (covered[k][col]) continue;
      covered[k][col] = true;
      --left;
      for (const TermLayout& other : plan_.terms) {
        if (other.controls == term.controls && other.disturbances == term.disturbances) {
          point.writes.emplace_back(other.state, 1 + other.first_column + col);
        }
      }
    }
    points_.push_back(std::move(point));
  }
}

void FastScheme::FillRow(int64_t reduced_line, float* row, Scratch& s) const {
  const Grid& grid = p_.grid;
  // Any line of this reduced line will do: the ignored axes do not change f.
  const int64_t line = reduced_line * lines_per_row_;
  std::vector<int> idx(n_);
  LineCoordinates(line, idx);
  for (int a = 0; a < n_ - 1; ++a) s.x[perm_[a]] = grid.coordinate(perm_[a], idx[a]);
  const int line_axis = perm_[n_ - 1];
  for (int j = 0; j < line_len_; ++j) {
    s.x[line_axis] = grid.coordinate(line_axis, j);
    for (const EvaluationPoint& point : points_) {
      p_.model->Evaluate(s.x, point.u, point.v, absl::MakeSpan(s.f));
      for (const auto& [state, col] : point.writes) {
        row[col * line_len_ + j] = static_cast<float>(s.f[state] / grid.spacing(state));
      }
    }
    // The node's stable step: max over (u, v) of sum_i |f_i| / h_i, group by group.
    double rate = 0;
    int piece = 0;
    for (const Group& g : plan_.groups) {
      double group_max = 0;
      for (int64_t a = 0; a < g.control_combos; ++a, ++piece) {
        double piece_max = 0;
        for (int64_t b = 0; b < g.disturbance_combos; ++b) {
          double sum = 0;
          for (const auto* list : {&g.v_terms, &g.u_terms, &g.uv_terms}) {
            for (const GroupTerm& gt : *list) {
              const int64_t col = 1 + gt.control_column[a] + gt.disturbance_column[b];
              sum += std::abs(row[col * line_len_ + j]);
            }
          }
          piece_max = std::max(piece_max, sum);
        }
        if (local_solve_)
          row[(slope_column_ + piece) * line_len_ + j] = static_cast<float>(piece_max);
        group_max = std::max(group_max, piece_max);
      }
      rate += group_max;
    }
    row[j] = uniform_delta_ ? uniform_delta_value_ : static_cast<float>(LocalStableStep(rate));
  }
}

const float* FastScheme::Row(int64_t reduced_line, Scratch& s) const {
  if (tabulated_) return table_.data() + reduced_line * row_floats_;
  if (s.row_id != reduced_line) {
    FillRow(reduced_line, s.row.data(), s);
    s.row_id = reduced_line;
  }
  return s.row.data();
}

absl::Status FastScheme::Init(const std::vector<float>* initial) {
  Layout();
  const Grid& grid = p_.grid;
  plan_ = PlanSeparation(p_.model->structure(), p_.controls, p_.disturbances);
  PlanEvaluations();
  term_axis_.clear();
  for (const TermLayout& t : plan_.terms) term_axis_.push_back(inv_perm_[t.state]);
  CompileProgram();
  pieces_ = 0;
  for (const Group& g : plan_.groups) pieces_ += static_cast<int>(g.control_combos);
  local_solve_ = p_.settings.time_step == TimeStepKind::kLocalSolve;
  slope_column_ = 1 + plan_.columns;
  row_floats_ = (1 + plan_.columns + (local_solve_ ? pieces_ : 0)) * line_len_;
  // V (twice for the horizon's Jacobi steps), and the solve loop's tail extrapolation.
  const uint64_t value_bytes =
      static_cast<uint64_t>(lines_) * line_len_ *
      (4 * (p_.settings.horizon > 0 ? 2 : 1) +
       (p_.settings.tail_extrapolation ? TailExtrapolation::kBytesPerNode : 0));
  const uint64_t table_bytes = static_cast<uint64_t>(reduced_lines_) * row_floats_ * 4;
  tabulated_ = value_bytes + table_bytes <= p_.settings.memory_budget_bytes;

  scratch_.resize(threads_);
  for (Scratch& s : scratch_) {
    s.diff_right.Resize(static_cast<size_t>(n_) * pad_);
    s.diff_left.Resize(static_cast<size_t>(n_) * pad_);
    s.h.Resize(pad_);
    int64_t max_nv = 1;
    for (const Group& g : plan_.groups) max_nv = std::max(max_nv, g.disturbance_combos);
    s.sv.Resize(static_cast<size_t>(max_nv) * 2 * kLanes);  // HamiltonianChunks<2>
    s.piece_s.Resize(static_cast<size_t>(pieces_) * pad_ + kLanes);
    s.slope0.Resize(pad_);
    if (!tabulated_) s.row.Resize(row_floats_ + kLanes);
    s.x.assign(n_, 0);
    s.u.assign(p_.controls.components(), 0);
    s.v.assign(p_.disturbances.components(), 0);
    s.f.assign(n_, 0);
    s.index.assign(n_, 0);
    s.out.Resize(pad_);
  }

  // Pass 1: the stable steps (and, when it fits, the table).
  if (tabulated_) table_.Resize(static_cast<size_t>(reduced_lines_) * row_floats_ + kLanes);
  double min_step = std::numeric_limits<double>::infinity(), max_step = 0;
#pragma omp parallel num_threads(threads_) reduction(min : min_step) reduction(max : max_step)
  {
    Scratch& s = scratch_[ThreadId()];
#pragma omp for schedule(dynamic, 16)
    for (int64_t r = 0; r < reduced_lines_; ++r) {
      float* row = tabulated_ ? table_.data() + r * row_floats_ : s.row.data();
      FillRow(r, row, s);
      for (int j = 0; j < line_len_; ++j) {
        min_step = std::min(min_step, static_cast<double>(row[j]));
        max_step = std::max(max_step, static_cast<double>(row[j]));
      }
    }
  }
  // A distributed solve: the same steps (and below the same exit value) in every process.
  min_step = p_.subdomain.Min(min_step);
  max_step = p_.subdomain.Max(max_step);
  min_delta_ = min_step;
  max_delta_ = max_step;
  if (p_.settings.time_step != TimeStepKind::kLocalCfl && !local_solve_) {
    ASSIGN_OR_RETURN(UniformStep step, ChooseUniformStep(p_.settings, min_step));
    uniform_delta_ = true;
    uniform_delta_value_ = static_cast<float>(step.delta);
    horizon_steps_ = step.steps;
    min_delta_ = max_delta_ = step.delta;
    if (tabulated_) {
      for (int64_t r = 0; r < reduced_lines_; ++r) {
        std::fill_n(table_.data() + r * row_floats_, line_len_, uniform_delta_value_);
      }
    }
  }
  for (Scratch& s : scratch_) s.row_id = -1;

  // V_0 = g (or the checkpoint), in the internal order.
  const size_t total = static_cast<size_t>(lines_) * line_len_;
  // kLanes floats of slack at both ends: the line loops load whole vectors.
  v_.Resize(total + 2 * kLanes);
  if (p_.settings.horizon > 0) next_.Resize(total + 2 * kLanes);
  if (initial != nullptr && initial->size() != total) {
    return absl::InvalidArgumentError("resume: checkpoint has a different number of nodes");
  }
  ConstraintFunction g_fn(grid, p_.model_constraint ? p_.model.get() : nullptr);
  const int64_t line_spec_stride = grid.stride(perm_[n_ - 1]);
  double g_max = -std::numeric_limits<double>::infinity();
#pragma omp parallel num_threads(threads_) reduction(max : g_max)
  {
    std::vector<double> x(n_);
#pragma omp for schedule(static)
    for (int64_t line = 0; line < lines_; ++line) {
      const int64_t off = SpecOffset(line);
      for (int j = 0; j < line_len_; ++j) {
        grid.Coordinates(off + j * line_spec_stride, absl::MakeSpan(x));
        const double g = g_fn(x);
        g_max = std::max(g_max, g);
        float v = static_cast<float>(g);
        if (initial != nullptr) v = std::max(v, (*initial)[off + j * line_spec_stride]);
        v_[kLanes + line * line_len_ + j] = v;
      }
    }
  }
  g_max = p_.subdomain.Max(g_max);
  const std::vector<double> exit = ExitValues(grid, g_max);
  exit_.assign(n_, 0);
  for (int a = 0; a < n_; ++a) exit_[a] = static_cast<float>(exit[perm_[a]]);
  value_bound_ = g_max;
  for (double e : exit) value_bound_ = std::max(value_bound_, e);

  // Colour the planes along the slab axis so that concurrent planes never neighbour.
  phases_.clear();
  if (n_ >= 2) {
    slab_axis_ = 0;
    const int ns = nodes_[0];
    lines_per_slab_ = lines_ / ns;
    const bool odd_ring = grid.axis(perm_[0]).boundary == Boundary::kPeriodic && ns % 2 == 1;
    phases_.assign(odd_ring ? 3 : 2, {});
    for (int k = 0; k < ns; ++k) {
      const int colour = (odd_ring && k == ns - 1) ? 2 : k % 2;
      phases_[colour].push_back(k);
    }
  } else {
    slab_axis_ = -1;
    lines_per_slab_ = lines_;
    phases_.assign(1, {0});
  }

  std::vector<std::string> order;
  for (int a = 0; a < n_; ++a) order.push_back(grid.axis(perm_[a]).name);
  description_ = absl::StrCat(
      "fast scheme: float32 (vector code ", DispatchedIsa(), "), ",
      p_.settings.horizon > 0 ? "Jacobi" : "Gauss-Seidel", ", ", threads_, " threads; layout ",
      absl::StrJoin(order, " > "), " (line ", line_len_, " padded to ", pad_, "); f tabulated on ",
      reduced_lines_, " reduced lines x ", plan_.columns, " columns = ", (table_bytes >> 20),
      " MiB", tabulated_ ? "" : " (over budget: recomputed per line)", "; min-max split into ",
      plan_.groups.size(), " groups, ", plan_.split_term_evaluations,
      " term evaluations per node instead of ", plan_.dense_term_evaluations, "; tabulated with ",
      points_.size(), " model evaluations per node");
  return absl::OkStatus();
}

VIAB_ALWAYS_INLINE Lanes Load(const float* p) {
  Lanes v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
VIAB_ALWAYS_INLINE Lanes Splat(float x) { return Lanes{} + x; }
VIAB_ALWAYS_INLINE Lanes Min(Lanes a, Lanes b) { return a < b ? a : b; }
VIAB_ALWAYS_INLINE Lanes Max(Lanes a, Lanes b) { return a > b ? a : b; }
// Lane flags (-1 true, 0 false) as Ints come from a select of Lanes, AllBits() or 0, seen as
// integers (Bits), never from a comparison that yields Ints directly: GCC lowers the latter
// for the translation unit's baseline before it clones ProcessLine, so every clone did it lane
// by lane (48 scalar compares per chunk); a select stays one vector operation in each clone.
VIAB_ALWAYS_INLINE Lanes AllBits() {
  Lanes v;
  std::memset(&v, 0xff, sizeof(v));
  return v;
}
VIAB_ALWAYS_INLINE Ints Bits(Lanes x) {
  Ints i;
  std::memcpy(&i, &x, sizeof(i));
  return i;
}

void FastScheme::CompileProgram() {
  program_.clear();
  group_program_.clear();
  auto ref = [&](const GroupTerm& t, int64_t column) {
    program_.push_back({static_cast<int32_t>((1 + column) * line_len_),
                        static_cast<int32_t>(term_axis_[t.term] * pad_)});
  };
  for (const Group& g : plan_.groups) {
    group_program_.push_back(
        {static_cast<int32_t>(g.control_combos), static_cast<int32_t>(g.disturbance_combos),
         static_cast<int32_t>(g.v_terms.size()), static_cast<int32_t>(g.uv_terms.size()),
         static_cast<int32_t>(g.u_terms.size())});
    for (int64_t b = 0; b < g.disturbance_combos; ++b) {
      for (const GroupTerm& t : g.v_terms) ref(t, t.control_column[0] + t.disturbance_column[b]);
    }
    for (int64_t a = 0; a < g.control_combos; ++a) {
      if (!g.uv_terms.empty()) {
        for (int64_t b = 0; b < g.disturbance_combos; ++b) {
          for (const GroupTerm& t : g.uv_terms) {
            ref(t, t.control_column[a] + t.disturbance_column[b]);
          }
        }
      }
      for (const GroupTerm& t : g.u_terms) ref(t, t.control_column[a]);
    }
  }
}

template <int Chunks, bool kPieces>
void FastScheme::HamiltonianChunks(const float* row, int chunk, Scratch& s) const {
  const float* dr = s.diff_right.data() + chunk;
  const float* dl = s.diff_left.data() + chunk;
  row += chunk;
  Lanes* sv = reinterpret_cast<Lanes*>(s.sv.data());
  const TermRef* t = program_.data();
  int piece = 0;  // kPieces: the next piece
  Lanes* pieces = reinterpret_cast<Lanes*>(s.piece_s.data()) + chunk / kLanes * pieces_;
  const float* slopes = row + slope_column_ * line_len_;
  // acc[c] += the term *t on chunk c; the same additions in the same order as one chunk at
  // a time, so the result does not depend on how the line is split.
  auto add_term = [&](Lanes* acc) {
    for (int c = 0; c < Chunks; ++c) {
      const int o = c * kLanes;
      // Eq. (11)'s term for a column of f / h and the line's differences.
      acc[c] +=
          UpwindTerm(Load(row + t->column + o), Load(dr + t->diff + o), Load(dl + t->diff + o));
    }
    ++t;
  };
  Lanes h[Chunks], slope0[Chunks];
  for (int c = 0; c < Chunks; ++c) h[c] = slope0[c] = Splat(0.0f);
  for (const GroupProgram& g : group_program_) {
    // S_v[b]: the terms that do not depend on the controls, once per disturbance.
    for (int b = 0; b < g.disturbance_combos; ++b) {
      Lanes acc[Chunks];
      for (int c = 0; c < Chunks; ++c) acc[c] = Splat(0.0f);
      for (int k = 0; k < g.v_terms; ++k) add_term(acc);
      for (int c = 0; c < Chunks; ++c) sv[b * Chunks + c] = acc[c];
    }
    Lanes worst_without_u[Chunks];
    for (int c = 0; c < Chunks; ++c) {
      worst_without_u[c] = Splat(-std::numeric_limits<float>::infinity());
    }
    if (g.uv_terms == 0) {
      for (int b = 0; b < g.disturbance_combos; ++b) {
        for (int c = 0; c < Chunks; ++c) {
          worst_without_u[c] = Max(worst_without_u[c], sv[b * Chunks + c]);
        }
      }
    }
    Lanes best[Chunks], slope[Chunks];
    for (int c = 0; c < Chunks; ++c) slope[c] = Splat(0.0f);
    for (int c = 0; c < Chunks; ++c) best[c] = Splat(std::numeric_limits<float>::infinity());
    for (int a = 0; a < g.control_combos; ++a) {
      Lanes worst[Chunks];
      for (int c = 0; c < Chunks; ++c) worst[c] = worst_without_u[c];
      if (g.uv_terms != 0) {
        for (int b = 0; b < g.disturbance_combos; ++b) {
          Lanes acc[Chunks];
          for (int c = 0; c < Chunks; ++c) acc[c] = sv[b * Chunks + c];
          for (int k = 0; k < g.uv_terms; ++k) add_term(acc);
          for (int c = 0; c < Chunks; ++c) worst[c] = Max(worst[c], acc[c]);
        }
      }
      for (int k = 0; k < g.u_terms; ++k) add_term(worst);
      if constexpr (kPieces) {
        const float* b = slopes + piece * line_len_;
        for (int c = 0; c < Chunks; ++c) {
          pieces[c * pieces_ + piece] = worst[c];
          slope[c] = worst[c] < best[c] ? Load(b + c * kLanes) : slope[c];
        }
        ++piece;
      }
      for (int c = 0; c < Chunks; ++c) best[c] = Min(best[c], worst[c]);
    }
    if constexpr (kPieces) {
      for (int c = 0; c < Chunks; ++c) slope0[c] += slope[c];
    }
    for (int c = 0; c < Chunks; ++c) h[c] += best[c];
  }
  for (int c = 0; c < Chunks; ++c) {
    std::memcpy(s.h.data() + chunk + c * kLanes, &h[c], sizeof(Lanes));
    if constexpr (kPieces) {
      std::memcpy(s.slope0.data() + chunk + c * kLanes, &slope0[c], sizeof(Lanes));
    }
  }
}

void FastScheme::Hamiltonian(const float* row, Scratch& s) const {
  int chunk = 0;
  if (local_solve_) {
    for (; chunk + 2 * kLanes <= pad_; chunk += 2 * kLanes)
      HamiltonianChunks<2, true>(row, chunk, s);
    if (chunk < pad_) HamiltonianChunks<1, true>(row, chunk, s);
    return;
  }
  for (; chunk + 2 * kLanes <= pad_; chunk += 2 * kLanes)
    HamiltonianChunks<2, false>(row, chunk, s);
  if (chunk < pad_) HamiltonianChunks<1, false>(row, chunk, s);
}

// Local solves (LOCAL_SOLVE). As a function of the node's own value V + s (neighbours
// fixed), each term is affine with slope -|f_i| / h_i, so H(s) = sum_g min_u max_v of affine
// functions, decreasing. LOCAL_CFL rises by delta H(0) with delta = 1 / max over (u, v) of
// the slope's size: safe for any active (u, v), and short of the root wherever the active
// pieces are flatter, so the iterate walks "lazily". The root s* of H itself keeps every
// property the convergence proof needs: it is monotone in the neighbours (H grows with
// them), V + s* <= the fixed point whenever the neighbours are, and the fixed points are
// those of eq. (9) (V = max(V + s*, g) iff H(V) <= 0, = 0 where V > g). Any s in
// [delta H(0), s*] keeps them too. The scheme takes such an s cheaply:
// - each group's pieces S_gu = max_v (its sum at s = 0) with slope bounded by
//   B_gu = max_v sum |f_i| / h_i (tabulated), so L(s) = sum_g min_u (S_gu - s B_gu) <= H(s)
//   and the root of L is <= s*; L is concave (a sum of minima of lines);
// - Newton's step from 0 on L (with the slopes of the pieces lowest at 0) lands on L's root
//   or beyond it (concave); L(x) >= 0 means it is not beyond; otherwise the chord from
//   (0, H(0)) to (x, L(x)) lies below L on [0, x] and crosses zero before L's root;
// - never less than LOCAL_CFL's rise.
// Measured: 831 -> 559 sweeps to converge on the paper's box at 12x12x6^5, the same kernel.

// 1 / x, from below by at most ~1e-4 relative (a safe under-estimate of a root's distance
// needs no exact division, and AVX-512's 14-bit reciprocal costs a fraction of one). The
// reciprocal only where the whole build targets AVX-512 (VIAB_NATIVE on such a machine): the
// clones of a portable build share one source, so all of them divide.
VIAB_ALWAYS_INLINE Lanes ShortReciprocal(Lanes x) {
#ifdef __AVX512F__
  static_assert(sizeof(Lanes) == sizeof(__m512));
  __m512 r;
  std::memcpy(&r, &x, sizeof(r));
  r = _mm512_maskz_rcp14_ps(0xFFFF, r);
  Lanes out;
  std::memcpy(&out, &r, sizeof(out));
  return out * (1.0f - 2e-4f);
#else
  return (1.0f - 2e-4f) / x;
#endif
}

// Piece p of the chunk at lane offset c, as HamiltonianChunks<.., true> stored it.
VIAB_ALWAYS_INLINE Lanes PieceAt(const AlignedBuffer& pieces, int count, int c, int p) {
  return reinterpret_cast<const Lanes*>(pieces.data())[c / kLanes * count + p];
}

Lanes FastScheme::LocalSolveStep(const float* row, int c, Lanes h0, Lanes cfl, Scratch& s) const {
  // Newton's step from 0 (the slope of the pieces that are lowest at 0), a little short:
  // any x works below, and a short one lands where L(x) >= 0 when the step is exact.
  const Lanes slope0 = Max(Load(s.slope0.data() + c), Splat(std::numeric_limits<float>::min()));
  const Lanes x = h0 * ShortReciprocal(slope0);
  Lanes lx = Splat(0.0f);
  int piece = 0;
  for (const GroupProgram& g : group_program_) {
    Lanes best = Splat(std::numeric_limits<float>::infinity());
    for (int a = 0; a < g.control_combos; ++a, ++piece) {
      const Lanes b = Load(row + (slope_column_ + piece) * line_len_ + c);
      best = Min(best, PieceAt(s.piece_s, pieces_, c, piece) - x * b);
    }
    lx += best;
  }
  // L is concave and decreasing: L(x) >= 0 puts x at or before the root; else the chord
  // from (0, h0) to (x, L(x)), below L on [0, x], crosses zero before the root.
  Lanes r = lx >= 0.0f ? x : x * h0 * ShortReciprocal(h0 - lx);
  r = Max(r, cfl);
  return h0 > 0.0f ? r : Splat(0.0f);
}

void FastScheme::ProcessLine(int64_t line, const int* idx, const float* src, float* dst,
                             Scratch& s) const {
  const int len = line_len_, pad = pad_;
  const float* vc = src + line * len;
  float* dr_base = s.diff_right.data();
  float* dl_base = s.diff_left.data();
  // Whole vectors are loaded: lanes past the line's end see the next line's values and the
  // next table column. Every operation is lane-wise, so those lanes only compute finite
  // garbage of their own, which is masked out of the statistics and never stored.
  // Outer axes: the neighbouring lines, or the ghost beyond the end.
  for (int a = 0; a < n_ - 1; ++a) {
    const int k = idx[a];
    const Boundary boundary = boundary_[a];
    auto neighbour = [&](int dir) -> const float* {
      const int m = k + dir;
      if (m >= 0 && m < nodes_[a]) return src + (line + dir * line_stride_[a]) * len;
      if (boundary == Boundary::kPeriodic) {
        return src + (line - dir * (nodes_[a] - 1) * line_stride_[a]) * len;
      }
      if (boundary == Boundary::kExtrapolate) return vc;
      return nullptr;
    };
    const float* right = neighbour(+1);
    const float* left = neighbour(-1);
    const Lanes ghost = Splat(exit_[a]);
    for (int c = 0; c < pad; c += kLanes) {
      const Lanes v = Load(vc + c);
      const Lanes r = right ? Load(right + c) - v : ghost - v;
      const Lanes l = left ? v - Load(left + c) : v - ghost;
      std::memcpy(dr_base + a * pad + c, &r, sizeof(r));
      std::memcpy(dl_base + a * pad + c, &l, sizeof(l));
    }
  }
  {
    const int a = n_ - 1;
    float* dr = dr_base + a * pad;
    float* dl = dl_base + a * pad;
    for (int c = 0; c < pad; c += kLanes) {
      const Lanes v = Load(vc + c);
      const Lanes r = Load(vc + c + 1) - v;
      const Lanes l = v - Load(vc + c - 1);
      std::memcpy(dr + c, &r, sizeof(r));
      std::memcpy(dl + c, &l, sizeof(l));
    }
    switch (boundary_[a]) {
      case Boundary::kPeriodic:
        dr[len - 1] = vc[0] - vc[len - 1];
        dl[0] = vc[0] - vc[len - 1];
        break;
      case Boundary::kExtrapolate:
        dr[len - 1] = 0.0f;
        dl[0] = 0.0f;
        break;
      case Boundary::kNotViable:
        dr[len - 1] = exit_[a] - vc[len - 1];
        dl[0] = vc[0] - exit_[a];
        break;
    }
  }
  int64_t reduced = 0;
  for (int a = 0; a < tabulated_outer_; ++a) reduced += idx[a] * reduced_stride_[a];
  const float* row = Row(reduced, s);
  Hamiltonian(row, s);
  // V += delta max(H, 0), in a buffer first: only the line's own lanes are stored.
  float* out = s.out.data();
  const Lanes yes = AllBits(), no = Splat(0.0f);
  for (int c = 0; c < pad; c += kLanes) {
    const Lanes in_line = Load(update_mask_.data() + c);
    const Ints mask = Bits(in_line > 0.0f ? yes : no);
    const Lanes rise = Max(Load(s.h.data() + c), Splat(0.0f)) * in_line;
    const Lanes old = Load(vc + c);
    Lanes step = Load(row + c) * rise;
    if (local_solve_) step = LocalSolveStep(row, c, rise, step, s);
    const Lanes v = old + step;
    std::memcpy(out + c, &v, sizeof(v));
    s.residual = Max(s.residual, rise);
    const Ints inside = Bits(v <= 0.0f ? yes : no) & mask;
    s.kernel -= inside;  // inside is -1 where true
    s.left -= Bits(old <= 0.0f ? yes : no) & ~inside & mask;
  }
  std::memcpy(dst + line * len, out, sizeof(float) * len);
}

SweepStats FastScheme::Sweep() {
  const bool jacobi = p_.settings.horizon > 0;
  const float* src = v_.data() + kLanes;
  float* dst = (jacobi ? next_.data() : v_.data()) + kLanes;
  // This sweep's direction along each outer axis inside a slab (see order_ below).
  std::vector<int> dir(n_, 1);
  const uint64_t pattern = SweepPattern(sweeps_done_);
  for (int a = 1; a < n_ - 1; ++a) dir[a] = (pattern >> (a - 1)) & 1 ? -1 : 1;
  const bool forward = dir[n_ > 2 ? 1 : 0] > 0;
  int64_t first_in_slab = 0;
  for (int a = 1; a < n_ - 1; ++a) {
    if (dir[a] < 0) first_in_slab += (nodes_[a] - 1) * line_stride_[a];
  }
  SweepStats total;
#pragma omp parallel num_threads(threads_)
  {
    Scratch& s = scratch_[ThreadId()];
    s.residual = Splat(0.0f);
    s.kernel = Ints{};
    s.left = Ints{};
    for (const std::vector<int64_t>& phase : phases_) {
      const int64_t count = static_cast<int64_t>(phase.size());
#pragma omp for schedule(dynamic, 1)
      for (int64_t q = 0; q < count; ++q) {
        const int64_t slab = phase[forward ? q : count - 1 - q];
        int64_t line = slab * lines_per_slab_ + first_in_slab;
        int* idx = s.index.data();
        for (int a = 0; a < n_ - 1; ++a) {
          idx[a] = static_cast<int>((line / line_stride_[a]) % nodes_[a]);
        }
        for (int64_t l = 0; l < lines_per_slab_; ++l) {
          if (!Frozen(idx)) {
            ProcessLine(line, idx, src, dst, s);
          } else if (jacobi) {
            std::memcpy(dst + line * line_len_, src + line * line_len_, sizeof(float) * line_len_);
          }
          // Step the odometer over the outer axes, each in its direction (the slab axis
          // never carries).
          for (int a = n_ - 2; a > 0; --a) {
            idx[a] += dir[a];
            line += dir[a] * line_stride_[a];
            if (idx[a] >= 0 && idx[a] < nodes_[a]) break;
            idx[a] -= dir[a] * nodes_[a];
            line -= dir[a] * nodes_[a] * line_stride_[a];
          }
        }
      }
    }
    SweepStats mine;
    for (int j = 0; j < kLanes; ++j) {
      mine.residual_rate = std::max(mine.residual_rate, static_cast<double>(s.residual[j]));
      mine.kernel_nodes += s.kernel[j];
      mine.sign_changes += s.left[j];
    }
#pragma omp critical
    {
      total.residual_rate = std::max(total.residual_rate, mine.residual_rate);
      total.kernel_nodes += mine.kernel_nodes;
      total.sign_changes += mine.sign_changes;
    }
  }
  if (jacobi) v_.swap(next_);
  ++sweeps_done_;
  return total;
}

template <typename Visit>
void FastScheme::ForLayer(int k, Visit visit) const {
  const int64_t base = k * p_.grid.stride(0);
  const int64_t spec_stride = p_.grid.stride(perm_[n_ - 1]);
  if (cut_axis_ == n_ - 1) {
    // Axis 0 is the line: node k of every line.
    for (int64_t line = 0; line < lines_; ++line) visit(line * line_len_ + k, SpecOffset(line));
    return;
  }
  const int64_t inner = line_stride_[cut_axis_];
  const int64_t block = inner * nodes_[cut_axis_];
  for (int64_t o = 0; o < lines_ / block; ++o) {
    for (int64_t i = 0; i < inner; ++i) {
      const int64_t line = o * block + k * inner + i;
      const int64_t off = SpecOffset(line) - base;
      for (int j = 0; j < line_len_; ++j) {
        visit(line * line_len_ + j, off + j * spec_stride);
      }
    }
  }
}

std::vector<float> FastScheme::Values() const {
  std::vector<float> out(p_.grid.size());
  const int64_t line_spec_stride = p_.grid.stride(perm_[n_ - 1]);
#pragma omp parallel for num_threads(threads_) schedule(static)
  for (int64_t line = 0; line < lines_; ++line) {
    const int64_t off = SpecOffset(line);
    for (int j = 0; j < line_len_; ++j)
      out[off + j * line_spec_stride] = v_[kLanes + line * line_len_ + j];
  }
  return out;
}

}  // namespace

absl::StatusOr<std::unique_ptr<Scheme>> MakeFastScheme(const Problem& problem,
                                                       const std::vector<float>* initial) {
  try {
    auto scheme = std::make_unique<FastScheme>(
        problem, ResolveThreads(problem.settings.threads, problem.grid.size()));
    absl::Status s = scheme->Init(initial);
    if (!s.ok()) return s;
    return std::unique_ptr<Scheme>(std::move(scheme));
  } catch (const std::bad_alloc&) {
    return absl::ResourceExhaustedError("fast scheme: out of memory while allocating the grid");
  }
}

}  // namespace viab
