// Kernel algorithms with a true fixed point on the grid (docs/solver.md, "Kernel algorithms"):
//
// OUTER, the discriminating-kernel algorithm in value form (Saint-Pierre, Appl. Math. Optim.
// 29, 1994; Cardaliaguet, Quincampoix & Saint-Pierre, Annals of the ISDG 4, 1999):
//   V_{n+1}(x) = max(g_out(x), max_v min_u min{V_n(y): y a node within rho of x + delta f}),
// g_out the least g over x's cell. The wind moves first (for every v some u), the order of
// the discriminating kernel, which contains the leadership kernel: an outer bound of both.
//
// INNER, its guaranteed counterpart (the style of symbolic-control tools such as SCOTS):
//   V_{n+1}(x) = max(g_in(x), min_u max{V_n(y): y's cell meets R(x, u)}),
// R(x, u) a box that holds every state reached at delta from x's cell with u held and any
// wind history, g_in the largest g over x +- the one-step error.
//
// Both iterate from V_0 = g_out (g_in) upwards and take values of a finite set (the nodes'
// g and the exit value), so they stop exactly: a sweep that changes no node is the fixed
// point. {V <= lambda} is then the discrete kernel of G_lambda (eq. 8), so eqs. (12)/(13),
// viabsim and the service take the values as they take eq. (9)'s.
#ifndef VIAB_SOLVER_DISCRIMINATING_SCHEME_H_
#define VIAB_SOLVER_DISCRIMINATING_SCHEME_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "solver/bounds.h"
#include "solver/kernel.h"
#include "solver/problem.h"
#include "solver/scheme.h"

namespace viab {

// The constants of one solve, in the model's units unless said otherwise.
struct KernelGeometry {
  double delta = 0;  // s
  ResolvedBounds bounds;
  // Per axis. quantisation: the distance (per second) from any velocity the control box
  // reaches to the nearest candidate's, sum_j |df_i/du_j| gap_j / 2 (outer).
  std::vector<double> quantisation;
  // Per axis (OUTER, SolverSettings::interval_controls): the half-width (per second) of the
  // velocities an interval control reaches about its midpoint, sum_j |df_i/du_j| (upper_j -
  // lower_j) / 2. In rho as delta interval_i: the window about the midpoint's landing is then
  // the landing segment dilated by the rest of rho, and no velocity beyond the interval's.
  std::vector<double> interval;
  // OUTER: rho_i = h_i + delta sum_j L_ij h_j / 2 + delta^2 sum_j L_ij M_j / 2
  //        + delta quantisation_i + delta interval_i (docs/solver.md derives it).
  // INNER: the one-step error e_i = h_i / 2 + delta sum_j L_ij h_j / 2
  //        + delta^2 sum_j L_ij M_j / 2 (+ delta sum_k min(|df_i/dv_k| gap_k / 2,
  //        |d2f_i/dv_k2| gap_k^2 / 8) when f is not affine in v).
  std::vector<double> margin;
  // Per axis: the control whose first-order lag the state is (Dynamics::LinearLag), or -1.
  // Such an axis moves by its exact transition, and its margin has no term of its own:
  //   rho_i = h_i + delta sum_{j != i} L_ij h_j / 2 + delta^2 sum_{j != i} L_ij M_j / 2
  //           + (1 - exp(-K delta)) (gap / 2 or the interval's half-width),
  // K = |df_i/du_j|'s bound (docs/solver.md, "Exact lags"); INNER's e_i likewise.
  std::vector<int> lag_control;
  // INNER: how far K is eroded. Between 0 and delta the state stays in the hull of its
  // start box (node +- margin) and the box it reaches (viable cells, themselves inside K);
  // K is a box, hence convex, so the margin itself suffices.
  std::vector<double> erosion;
};

// How long a command acts on an axis' margin terms in one step: delta, or for a lag (K its
// rate bound) (1 - exp(-K delta)) / K, so that K times it is the exact transition's gain.
double CommandTime(const KernelGeometry& geo, int axis, double delta);

// The geometry for delta, or for the preset delta (delta <= 0): the one that makes the
// largest per-axis margin per second, relative to that axis' speed bound, smallest.
KernelGeometry ComputeKernelGeometry(const Problem& problem, double delta = 0);

// Ghost layers a distributed solve needs per cut along axis 0: 1 for eq. (9)'s stencil;
// for OUTER and INNER the furthest a landing can lie (the speed bound's displacement) plus
// its window, and one more.
int GhostLayers(const Problem& problem);

// OUTER/INNER: the step's largest displacement fits the tables (a FIXED delta can break it;
// the error names solver.fixed_delta_s). A submit calls it so that such a spec is refused
// before it becomes a job; MakeDiscriminatingScheme checks the same. OK for UPWIND.
absl::Status CheckKernelStep(const Problem& problem);

absl::StatusOr<std::unique_ptr<Scheme>> MakeDiscriminatingScheme(const Problem& problem,
                                                                 const std::vector<float>* initial);

// One node's choice under INNER's operator: the control (index into the candidates) that
// minimises the largest V over the cells its reached box R(x, u) meets, and that largest V
// (infinity when every control's box leaves the grid through a NOT_VIABLE end).
struct CertifiedChoice {
  int64_t control = -1;
  double reached = 0;
};

// INNER's certified strategy (issue 25, D6): at a state x, the grid node whose cell holds x,
// and that node's u* of INNER's operator, held for the kernel's delta. It is the control
// INNER's proof uses: the same geometry (ComputeKernelGeometry at the kernel's delta), the
// same tabulated centre displacements (evaluated here for the one node, not stored) and the
// same windows. At INNER's fixed point V(node) >= the chosen control's reached V, so from a
// node with V <= 0 every cell u* reaches within delta is viable: flown from the node (any
// wind) for delta, the state stays in the kernel's cells and in the box.
class CertifiedStrategy {
 public:
  // The kernel's problem (INNER; its grid, candidates, model); delta: the kernel's.
  // Tabulates f once over the grid for the windows (INNER's spread of the winds), no table.
  static absl::StatusOr<std::shared_ptr<const CertifiedStrategy>> Make(const Problem& problem,
                                                                       double delta);
  // The strategy for a kernel's own grid, candidates and delta (FAILED_PRECONDITION unless
  // INNER), built on first use and kept in kernel.cache (the windows are per kernel).
  static absl::StatusOr<std::shared_ptr<const CertifiedStrategy>> Of(const Kernel& kernel,
                                                                     const Dynamics& model);
  ~CertifiedStrategy();

  struct Choice {
    std::vector<int> node;  // per axis: the node whose cell holds x (nearest, clamped)
    int64_t flat = 0;
    CertifiedChoice choice;
    std::vector<double> u;  // u*, hold candidates resolved at the node
  };
  // `model`: the kernel's dynamics (the same as Make's), `values`: the kernel's V.
  Choice At(const Dynamics& model, absl::Span<const float> values,
            absl::Span<const double> x) const;

  double delta() const;
  const std::vector<int>& windows() const;
  // Whether this strategy was built for `kernel`'s grid, candidates and delta.
  bool Fits(const Kernel& kernel) const;

 private:
  CertifiedStrategy();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace viab

#endif  // VIAB_SOLVER_DISCRIMINATING_SCHEME_H_
