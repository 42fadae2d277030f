// The state grid: the box G0 of eq. (4) with equally spaced nodes per axis, stored
// row-major (the last axis varies fastest) as one flat index.
#ifndef VIAB_SOLVER_GRID_H_
#define VIAB_SOLVER_GRID_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace viab {

enum class Boundary { kNotViable, kPeriodic, kExtrapolate };

const char* BoundaryName(Boundary b);
// The name back (a kernel file's); an unknown name is INVALID_ARGUMENT naming it.
absl::StatusOr<Boundary> ParseBoundaryName(absl::string_view name);

struct GridAxis {
  std::string name;
  std::string unit;
  double lower = 0;
  double upper = 0;
  int nodes = 0;
  Boundary boundary = Boundary::kNotViable;
};

class Grid {
 public:
  Grid() = default;
  explicit Grid(std::vector<GridAxis> axes);

  int dims() const { return static_cast<int>(axes_.size()); }
  const GridAxis& axis(int i) const { return axes_[i]; }
  const std::vector<GridAxis>& axes() const { return axes_; }
  int64_t size() const { return size_; }
  int64_t stride(int i) const { return strides_[i]; }
  int nodes(int i) const { return axes_[i].nodes; }
  // Node spacing h_i. A periodic axis has `nodes` cells over [lower, upper).
  double spacing(int i) const { return spacing_[i]; }
  double coordinate(int i, int k) const { return axes_[i].lower + k * spacing_[i]; }

  void Unflatten(int64_t flat, absl::Span<int> index) const;
  int64_t Flatten(absl::Span<const int> index) const;
  void Coordinates(int64_t flat, absl::Span<double> x) const;

 private:
  std::vector<GridAxis> axes_;
  std::vector<int64_t> strides_;
  std::vector<double> spacing_;
  int64_t size_ = 0;
};

}  // namespace viab

#endif  // VIAB_SOLVER_GRID_H_
