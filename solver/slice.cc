#include "solver/slice.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/echo.h"

namespace viab {

int AxisIndex(const Grid& grid, const std::string& name) {
  for (int i = 0; i < grid.dims(); ++i) {
    if (grid.axis(i).name == name) return i;
  }
  return -1;
}

absl::StatusOr<Slice> ExtractSlice(const Kernel& kernel, const std::string& x_axis,
                                   const std::string& y_axis,
                                   const std::map<std::string, double>& fixed) {
  const Grid& grid = kernel.grid;
  std::vector<std::string> names;
  for (const GridAxis& a : grid.axes()) names.push_back(a.name);
  Slice s;
  s.x_axis = AxisIndex(grid, x_axis);
  s.y_axis = AxisIndex(grid, y_axis);
  for (auto [label, idx, name] :
       {std::tuple{"x axis", s.x_axis, x_axis}, std::tuple{"y axis", s.y_axis, y_axis}}) {
    if (idx < 0) {
      return absl::InvalidArgumentError(absl::StrCat(label, ": no axis '", base::Echo(name),
                                                     "' (axes: ", absl::StrJoin(names, ", "), ")"));
    }
  }
  if (s.x_axis == s.y_axis) return absl::InvalidArgumentError("x and y axis must differ");
  s.fixed.resize(grid.dims());
  for (int i = 0; i < grid.dims(); ++i) s.fixed[i] = grid.coordinate(i, (grid.nodes(i) - 1) / 2);
  for (const auto& [name, value] : fixed) {
    const int i = AxisIndex(grid, name);
    if (i < 0) {
      return absl::InvalidArgumentError(absl::StrCat("at: no axis '", base::Echo(name),
                                                     "' (axes: ", absl::StrJoin(names, ", "), ")"));
    }
    if (i == s.x_axis || i == s.y_axis) {
      return absl::InvalidArgumentError(
          absl::StrCat("at: '", name, "' is a free axis of the slice"));
    }
    const GridAxis& a = grid.axis(i);
    if (!std::isfinite(value) || value < a.lower || value > a.upper) {
      return absl::InvalidArgumentError(absl::StrCat("at: ", name, " = ", value, " is outside [",
                                                     a.lower, ", ", a.upper, "] ", a.unit));
    }
    s.fixed[i] = value;
  }
  for (int k = 0; k < grid.nodes(s.x_axis); ++k) s.x.push_back(grid.coordinate(s.x_axis, k));
  for (int k = 0; k < grid.nodes(s.y_axis); ++k) s.y.push_back(grid.coordinate(s.y_axis, k));
  std::vector<double> state = s.fixed;
  for (double yv : s.y) {
    for (double xv : s.x) {
      state[s.x_axis] = xv;
      state[s.y_axis] = yv;
      s.values.push_back(kernel.Value(state));
    }
  }
  return s;
}

}  // namespace viab
