// Pictures a person would rather look at than numbers: value-function slices with the
// kernel's boundary, and time-series panels (trajectories, wind, value along a path).
// Drawn with cairo into PNG files; no dependency on the solver.
#ifndef VIAB_PLOT_PLOT_H_
#define VIAB_PLOT_PLOT_H_

#include <string>
#include <vector>

#include "absl/status/status.h"

namespace viab::plot {

struct Color {
  double r = 0, g = 0, b = 0;
};

// A scalar field on a rectilinear grid, drawn as a colour map with the zero level set
// (the kernel's boundary, V = 0) as a thick black contour, labelled axes with ticks, and a
// colour bar. values[iy * x.size() + ix]; x and y ascending.
struct Heatmap {
  std::vector<double> x, y, values;
  std::string title;
  std::string x_label, y_label;  // include the unit, e.g. "h [m]"
  std::string value_label = "V";
  bool zero_contour = true;
};

// A 2-D slice of a kernel as a heatmap, from plain values (the solver's Slice, the API's
// SliceResponse): axes labelled "name [unit]", and the fixed axes' values in the title, since a
// PNG alone does not say where the slice was cut.
struct SliceAxis {
  std::string name, unit;
  double value = 0;  // fixed axes only
};
Heatmap KernelSliceHeatmap(const std::string& what, std::vector<double> x, std::vector<double> y,
                           std::vector<double> values, const SliceAxis& x_axis,
                           const SliceAxis& y_axis, const std::vector<SliceAxis>& fixed);
// "h = 1e+04 m, V_K = 190 m/s": the fixed axes as the title writes them.
std::string FixedAxesText(const std::vector<SliceAxis>& fixed);

struct Series {
  std::vector<double> x, y;
  std::string label;  // shown in the legend when non-empty
  Color color;
  double line_width = 1.5;
  bool dashed = false;
};

// One panel of stacked line plots sharing nothing but the picture.
struct Panel {
  std::string title;
  std::string x_label, y_label;
  std::vector<Series> series;
  // Horizontal reference lines (e.g. V = 0, the box bounds), drawn thin and grey.
  std::vector<double> reference_lines;
};

absl::Status WriteHeatmapPng(const Heatmap& heatmap, const std::string& path, int width = 900,
                             int height = 700);

// Panels stacked vertically in one picture, each `panel_height` pixels high.
absl::Status WritePanelsPng(const std::vector<Panel>& panels, const std::string& path,
                            int width = 900, int panel_height = 300);

}  // namespace viab::plot

#endif  // VIAB_PLOT_PLOT_H_
