#include "solver/grid.h"

#include "solver/name_table.h"

namespace viab {

namespace {
constexpr NameTable<Boundary, 3> kBoundaries{{{Boundary::kNotViable, "not_viable"},
                                              {Boundary::kPeriodic, "periodic"},
                                              {Boundary::kExtrapolate, "extrapolate"}}};
}  // namespace

const char* BoundaryName(Boundary b) { return kBoundaries.Name(b); }

absl::StatusOr<Boundary> ParseBoundaryName(absl::string_view name) {
  return kBoundaries.Parse(name, "boundary");
}

Grid::Grid(std::vector<GridAxis> axes) : axes_(std::move(axes)) {
  const int n = dims();
  strides_.assign(n, 1);
  spacing_.assign(n, 0.0);
  size_ = 1;
  for (int i = n - 1; i >= 0; --i) {
    strides_[i] = size_;
    size_ *= axes_[i].nodes;
  }
  for (int i = 0; i < n; ++i) {
    const GridAxis& a = axes_[i];
    const int cells = a.boundary == Boundary::kPeriodic ? a.nodes : a.nodes - 1;
    spacing_[i] = (a.upper - a.lower) / cells;
  }
}

void Grid::Unflatten(int64_t flat, absl::Span<int> index) const {
  for (int i = 0; i < dims(); ++i) {
    index[i] = static_cast<int>(flat / strides_[i]);
    flat -= index[i] * strides_[i];
  }
}

int64_t Grid::Flatten(absl::Span<const int> index) const {
  int64_t flat = 0;
  for (int i = 0; i < dims(); ++i) flat += index[i] * strides_[i];
  return flat;
}

void Grid::Coordinates(int64_t flat, absl::Span<double> x) const {
  for (int i = 0; i < dims(); ++i) {
    const int64_t k = flat / strides_[i];
    flat -= k * strides_[i];
    x[i] = coordinate(i, static_cast<int>(k));
  }
}

}  // namespace viab
