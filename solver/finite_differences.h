// The upwind pieces of eq. (11) shared by both schemes: what lies beyond an axis' end
// (the ghost node), and the one-sided term p^r f^+ + p^l f^-.
#ifndef VIAB_SOLVER_FINITE_DIFFERENCES_H_
#define VIAB_SOLVER_FINITE_DIFFERENCES_H_

#include <algorithm>
#include <vector>

#include "solver/grid.h"

namespace viab {

// The value held by the ghost node beyond a NOT_VIABLE end of an axis: g_max + 1, with
// g_max = max(0, max of g over the grid). With the normalised box distance that is "one
// box half-width outside": deep outside every G_lambda with lambda < 1.
//
// Why not g continued one cell outwards (h_i / r_i)? Each update is a convex combination
// of neighbour values, so V at a node is an expectation over a random walk that follows
// f; a node is in the grid kernel when the walk's chance of leaving, weighted by the
// ghost value, is outweighed by how negative V is inside. A ghost value that shrinks with
// h lets nodes that do leave count as viable: on the double integrator that over-estimates
// the kernel by ~3 % of the nodes at every resolution. With g_max + 1 no node outside the
// exact kernel was classified viable at 21..161 nodes per axis (an inner approximation,
// what a safety envelope should be) and the misclassified fraction falls with h
// (docs/solver.md). It is also the largest value the iteration can produce.
inline std::vector<double> ExitValues(const Grid& grid, double g_max) {
  return std::vector<double>(grid.dims(), std::max(0.0, g_max) + 1.0);
}

// p^r f^+ + p^l f^- (eq. 11): the rate times the one-sided slope on its upwind side. T is a
// scalar (the reference scheme: f and the slopes p = diff / h) or the fast scheme's lanes
// (f / h and the differences); the lane-wise select is the same expression.
template <typename T>
inline T UpwindTerm(T rate, T right, T left) {
  return rate * (rate > 0 ? right : left);
}

}  // namespace viab

#endif  // VIAB_SOLVER_FINITE_DIFFERENCES_H_
