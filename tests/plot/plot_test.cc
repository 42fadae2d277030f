#include "plot/plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "gtest/gtest.h"

namespace viab::plot {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Rgb {
  int r = 0, g = 0, b = 0;
};

// A PNG read back into memory, so that tests judge what a person would see.
struct Image {
  int width = 0, height = 0;
  std::vector<uint32_t> pixels;  // 0xRRGGBB

  Rgb At(int x, int y) const {
    const uint32_t p = pixels[static_cast<size_t>(y) * width + x];
    return {static_cast<int>(p >> 16 & 0xff), static_cast<int>(p >> 8 & 0xff),
            static_cast<int>(p & 0xff)};
  }
};

bool ReadPng(const std::string& path, Image* image) {
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
    cairo_surface_destroy(s);
    return false;
  }
  cairo_surface_flush(s);
  image->width = cairo_image_surface_get_width(s);
  image->height = cairo_image_surface_get_height(s);
  const int stride = cairo_image_surface_get_stride(s);
  const unsigned char* data = cairo_image_surface_get_data(s);
  image->pixels.resize(static_cast<size_t>(image->width) * image->height);
  for (int y = 0; y < image->height; ++y) {
    const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
    for (int x = 0; x < image->width; ++x) {
      image->pixels[static_cast<size_t>(y) * image->width + x] = row[x] & 0xffffff;
    }
  }
  cairo_surface_destroy(s);
  return true;
}

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "viab_plot_test_" + name + ".png";
}

bool IsBlackish(Rgb c) { return std::max({c.r, c.g, c.b}) < 60; }

// Viridis is saturated everywhere; text, frame, background and NaN cells are grey.
bool IsFieldColor(Rgb c) { return std::max({c.r, c.g, c.b}) - std::min({c.r, c.g, c.b}) > 40; }

size_t DistinctColors(const Image& image) {
  return std::set<uint32_t>(image.pixels.begin(), image.pixels.end()).size();
}

bool AnyInDisk(const Image& image, double cx, double cy, int radius, bool (*pred)(Rgb)) {
  for (int y = static_cast<int>(cy) - radius; y <= static_cast<int>(cy) + radius; ++y) {
    for (int x = static_cast<int>(cx) - radius; x <= static_cast<int>(cx) + radius; ++x) {
      if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
      if (pred(image.At(x, y))) return true;
    }
  }
  return false;
}

// The colour-mapped area, found from the picture itself rather than from the plotting
// code's layout: the widest band of columns that are mostly field-coloured (the colour bar
// is a narrower band), then the rows of that band that are.
struct PixelRect {
  int left = 0, top = 0, right = 0, bottom = 0;  // right and bottom exclusive
};

// Widest run of indices whose count exceeds `threshold`.
std::pair<int, int> WidestRun(const std::vector<int>& counts, double threshold) {
  std::pair<int, int> best{0, 0};
  int start = -1;
  for (int i = 0; i <= static_cast<int>(counts.size()); ++i) {
    const bool on = i < static_cast<int>(counts.size()) && counts[i] > threshold;
    if (on && start < 0) start = i;
    if (!on && start >= 0) {
      if (i - start > best.second - best.first) best = {start, i};
      start = -1;
    }
  }
  return best;
}

PixelRect FindFieldArea(const Image& image) {
  std::vector<int> columns(image.width, 0);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) columns[x] += IsFieldColor(image.At(x, y));
  }
  const int max_column = *std::max_element(columns.begin(), columns.end());
  const auto [left, right] = WidestRun(columns, 0.5 * max_column);
  std::vector<int> rows(image.height, 0);
  for (int y = 0; y < image.height; ++y) {
    for (int x = left; x < right; ++x) rows[y] += IsFieldColor(image.At(x, y));
  }
  const auto [top, bottom] = WidestRun(rows, 0.5 * (right - left));
  return {left, top, right, bottom};
}

std::vector<double> Linspace(double lo, double hi, int n) {
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = lo + (hi - lo) * i / (n - 1);
  return v;
}

// V = x^2 + y^2 - 0.5: negative inside the circle of radius sqrt(0.5), so the zero contour
// is that circle, well inside the domain.
Heatmap CircleField() {
  Heatmap h;
  h.x = Linspace(-1, 1, 41);
  h.y = Linspace(-1, 1, 31);
  for (double y : h.y) {
    for (double x : h.x) h.values.push_back(x * x + y * y - 0.5);
  }
  h.title = "V = x\u00b2 + y\u00b2 \u2212 0.5";
  h.x_label = "x [m]";
  h.y_label = "y [m/s]";
  return h;
}

TEST(HeatmapTest, DrawsFieldAndZeroContourWhereTheyBelong) {
  const std::string path = TempPath("heatmap");
  const Heatmap h = CircleField();
  ASSERT_TRUE(WriteHeatmapPng(h, path, 900, 700).ok());

  Image image;
  ASSERT_TRUE(ReadPng(path, &image));
  EXPECT_EQ(image.width, 900);
  EXPECT_EQ(image.height, 700);
  EXPECT_GT(DistinctColors(image), 200u) << "picture looks blank";

  const PixelRect area = FindFieldArea(image);
  ASSERT_GT(area.right - area.left, image.width / 2);
  ASSERT_GT(area.bottom - area.top, image.height / 2);
  // Cells are centred on the nodes, so the coloured area reaches half a cell beyond them.
  const double hx = 0.5 * (h.x[1] - h.x[0]), hy = 0.5 * (h.y[1] - h.y[0]);
  const double x_lo = h.x.front() - hx, x_hi = h.x.back() + hx;
  const double y_lo = h.y.front() - hy, y_hi = h.y.back() + hy;
  auto px = [&](double x) {
    return area.left + (x - x_lo) / (x_hi - x_lo) * (area.right - area.left);
  };
  auto py = [&](double y) {
    return area.bottom - (y - y_lo) / (y_hi - y_lo) * (area.bottom - area.top);
  };

  const double r0 = std::sqrt(0.5);
  for (int k = 0; k < 12; ++k) {
    const double a = k * kPi / 6;
    const double c = std::cos(a), s = std::sin(a);
    EXPECT_TRUE(AnyInDisk(image, px(r0 * c), py(r0 * s), 2, IsBlackish))
        << "no contour at angle " << k * 30 << " deg";
    // Inside and outside the circle, away from the contour, the field shows.
    EXPECT_FALSE(AnyInDisk(image, px(0.5 * c), py(0.5 * s), 2, IsBlackish)) << k * 30;
    EXPECT_FALSE(AnyInDisk(image, px(0.9 * c), py(0.9 * s), 2, IsBlackish)) << k * 30;
  }

  // The centre holds the minimum (dark violet end of viridis), the corners the maximum
  // (yellow end): checks the colour map's orientation and that y grows upwards.
  EXPECT_FALSE(AnyInDisk(image, px(0), py(0), 3, IsBlackish));
  const Rgb centre = image.At(static_cast<int>(px(0)), static_cast<int>(py(0)));
  EXPECT_NEAR(centre.r, 68, 12);
  EXPECT_LT(centre.g, 30);
  EXPECT_NEAR(centre.b, 84, 12);
  for (double cx : {-0.98, 0.98}) {
    for (double cy : {-0.98, 0.98}) {
      EXPECT_FALSE(AnyInDisk(image, px(cx), py(cy), 3, IsBlackish));
      const Rgb corner = image.At(static_cast<int>(px(cx)), static_cast<int>(py(cy)));
      EXPECT_GT(corner.r, 180);
      EXPECT_GT(corner.g, 180);
      EXPECT_LT(corner.b, 120);
    }
  }
}

TEST(HeatmapTest, NoContourWithoutSignChange) {
  Heatmap h = CircleField();
  for (double& v : h.values) v += 1;  // positive everywhere
  const std::string path = TempPath("heatmap_positive");
  ASSERT_TRUE(WriteHeatmapPng(h, path, 600, 500).ok());
  Image image;
  ASSERT_TRUE(ReadPng(path, &image));
  const PixelRect area = FindFieldArea(image);
  // Stay off the frame and the axis ticks drawn along it.
  int black = 0;
  for (int y = area.top + 3; y < area.bottom - 3; ++y) {
    for (int x = area.left + 3; x < area.right - 3; ++x) black += IsBlackish(image.At(x, y));
  }
  EXPECT_EQ(black, 0);
}

TEST(HeatmapTest, DegenerateButValidInputsDraw) {
  Image image;
  {
    Heatmap h;  // smallest grid, non-uniform spacing
    h.x = {0, 3};
    h.y = {-1, 0.5};
    h.values = {-1, 1, 2, 0};
    ASSERT_TRUE(WriteHeatmapPng(h, TempPath("tiny_grid"), 100, 100).ok());
    ASSERT_TRUE(ReadPng(TempPath("tiny_grid"), &image));
    EXPECT_EQ(image.width, 100);
    EXPECT_EQ(image.height, 100);
  }
  {
    Heatmap h = CircleField();  // constant field: no range for the colour bar
    std::fill(h.values.begin(), h.values.end(), 2.0);
    EXPECT_TRUE(WriteHeatmapPng(h, TempPath("constant"), 400, 300).ok());
  }
  {
    Heatmap h = CircleField();  // NaN holes and infinities
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (size_t i = 0; i < h.values.size(); i += 7) h.values[i] = nan;
    h.values[3] = std::numeric_limits<double>::infinity();
    h.values[5] = -std::numeric_limits<double>::infinity();
    ASSERT_TRUE(WriteHeatmapPng(h, TempPath("holes"), 500, 400).ok());
    ASSERT_TRUE(ReadPng(TempPath("holes"), &image));
    EXPECT_GT(DistinctColors(image), 100u);
  }
  {
    Heatmap h = CircleField();  // nothing defined at all
    std::fill(h.values.begin(), h.values.end(), std::numeric_limits<double>::quiet_NaN());
    EXPECT_TRUE(WriteHeatmapPng(h, TempPath("all_nan"), 400, 300).ok());
  }
  {
    Heatmap h = CircleField();  // large offsets need scientific tick labels
    for (double& x : h.x) x = 1e7 + 1e3 * x;
    for (double& v : h.values) v *= 1e-6;
    EXPECT_TRUE(WriteHeatmapPng(h, TempPath("large_coordinates"), 900, 700).ok());
  }
}

TEST(HeatmapTest, RejectsBadInput) {
  const Heatmap good = CircleField();
  Heatmap h = good;
  h.values.pop_back();
  absl::Status s = WriteHeatmapPng(h, TempPath("bad"));
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("values"), std::string::npos) << s;

  h = good;
  std::swap(h.x[3], h.x[4]);
  EXPECT_EQ(WriteHeatmapPng(h, TempPath("bad")).code(), absl::StatusCode::kInvalidArgument);

  h = good;
  h.y[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(WriteHeatmapPng(h, TempPath("bad")).code(), absl::StatusCode::kInvalidArgument);

  EXPECT_EQ(WriteHeatmapPng(Heatmap{}, TempPath("bad")).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteHeatmapPng(good, TempPath("bad"), 99, 700).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteHeatmapPng(good, TempPath("bad"), 900, 8001).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteHeatmapPng(good, "").code(), absl::StatusCode::kInvalidArgument);

  const std::string bad_path = "/nonexistent-viab-dir/heatmap.png";
  s = WriteHeatmapPng(good, bad_path);
  EXPECT_EQ(s.code(), absl::StatusCode::kInternal);
  EXPECT_NE(s.message().find(bad_path), std::string::npos) << s;
}

std::vector<Panel> TwoPanels() {
  Panel top;
  top.title = "Trajectory";
  top.x_label = "t [s]";
  top.y_label = "h [m]";
  Series sine;
  sine.label = "sin(t)";
  sine.color = {0.9, 0.1, 0.1};
  sine.line_width = 2;
  for (double t = 0; t <= 10; t += 0.05) {
    sine.x.push_back(t);
    sine.y.push_back(std::sin(t));
  }
  top.series.push_back(sine);
  top.reference_lines = {0.0, 1.2};

  Panel bottom;
  bottom.title = "Value along the path";
  bottom.x_label = "t [s]";
  bottom.y_label = "V";
  Series cosine;
  cosine.label = "cos(t)";
  cosine.color = {0.1, 0.1, 0.9};
  cosine.line_width = 2;
  cosine.dashed = true;
  Series unlabelled;
  unlabelled.color = {0.1, 0.6, 0.1};
  for (double t = 0; t <= 10; t += 0.05) {
    cosine.x.push_back(t);
    cosine.y.push_back(std::cos(t));
    unlabelled.x.push_back(t);
    unlabelled.y.push_back(0.3 * t - 1);
  }
  bottom.series = {cosine, unlabelled};
  bottom.reference_lines = {0.0};
  return {top, bottom};
}

TEST(PanelsTest, StacksPanelsWithTheirSeries) {
  const std::string path = TempPath("panels");
  ASSERT_TRUE(WritePanelsPng(TwoPanels(), path, 900, 300).ok());
  Image image;
  ASSERT_TRUE(ReadPng(path, &image));
  EXPECT_EQ(image.width, 900);
  EXPECT_EQ(image.height, 600);
  EXPECT_GT(DistinctColors(image), 50u) << "picture looks blank";

  auto red = [](Rgb c) { return c.r > 200 && c.g < 60 && c.b < 60; };
  auto blue = [](Rgb c) { return c.b > 200 && c.r < 60 && c.g < 60; };
  // The reference lines are drawn on whole pixels, in exactly this grey.
  auto reference = [](Rgb c) { return c.r == 140 && c.g == 140 && c.b == 140; };
  int red_top = 0, red_bottom = 0, blue_top = 0, blue_bottom = 0, grey_top = 0, grey_bottom = 0;
  for (int y = 0; y < image.height; ++y) {
    const bool in_top = y < 300;
    for (int x = 0; x < image.width; ++x) {
      const Rgb c = image.At(x, y);
      (in_top ? red_top : red_bottom) += red(c);
      (in_top ? blue_top : blue_bottom) += blue(c);
      (in_top ? grey_top : grey_bottom) += reference(c);
    }
  }
  EXPECT_GT(red_top, 500);
  EXPECT_EQ(red_bottom, 0);
  EXPECT_GT(blue_bottom, 300);
  EXPECT_EQ(blue_top, 0);
  // Two reference lines across most of the top plot, one across the bottom one.
  EXPECT_GT(grey_top, 2 * 600);
  EXPECT_GT(grey_bottom, 600);
}

TEST(PanelsTest, DegenerateButValidInputsDraw) {
  Panel p;
  Series constant;
  constant.x = {0, 1, 2};
  constant.y = {5, 5, 5};
  Series holes;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  holes.x = {0, 1, nan, 3, 4, nan, 6};
  holes.y = {1, 2, 3, nan, 4, 5, 6};
  holes.line_width = -1;  // falls back to a sensible width
  Series single;
  single.x = {3};
  single.y = {2};
  single.label = "single point";
  p.series = {constant, holes, single};
  EXPECT_TRUE(WritePanelsPng({p}, TempPath("panels_degenerate"), 100, 100).ok());

  Panel all_nan;
  Series s;
  s.x = {nan, nan};
  s.y = {nan, nan};
  all_nan.series = {s};
  EXPECT_TRUE(WritePanelsPng({all_nan}, TempPath("panels_all_nan")).ok());
}

TEST(PanelsTest, RejectsBadInput) {
  EXPECT_EQ(WritePanelsPng({}, TempPath("bad")).code(), absl::StatusCode::kInvalidArgument);

  std::vector<Panel> panels = TwoPanels();
  panels[1].series[0].y.pop_back();
  const absl::Status s = WritePanelsPng(panels, TempPath("bad"));
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("panel 1"), std::string::npos) << s;

  panels = TwoPanels();
  panels[0].series.clear();
  EXPECT_EQ(WritePanelsPng(panels, TempPath("bad")).code(), absl::StatusCode::kInvalidArgument);

  panels = TwoPanels();
  panels[0].series[0].x.clear();
  panels[0].series[0].y.clear();
  EXPECT_EQ(WritePanelsPng(panels, TempPath("bad")).code(), absl::StatusCode::kInvalidArgument);

  EXPECT_EQ(WritePanelsPng(TwoPanels(), TempPath("bad"), 8001).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WritePanelsPng(TwoPanels(), TempPath("bad"), 900, 50).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(
      WritePanelsPng(std::vector<Panel>(200, TwoPanels()[0]), TempPath("bad"), 900, 300).code(),
      absl::StatusCode::kInvalidArgument);

  const std::string bad_path = "/nonexistent-viab-dir/panels.png";
  const absl::Status w = WritePanelsPng(TwoPanels(), bad_path);
  EXPECT_EQ(w.code(), absl::StatusCode::kInternal);
  EXPECT_NE(w.message().find(bad_path), std::string::npos) << w;
}

}  // namespace
}  // namespace viab::plot

namespace viab::plot {
namespace {

// One slice-to-heatmap for viabsolve and viabctl: labels with units, the fixed axes in the
// title.
TEST(KernelSliceHeatmapTest, LabelsAndTitleSayWhereTheSliceWasCut) {
  const Heatmap map =
      KernelSliceHeatmap("demo", {0, 1}, {0, 1}, {-1, 0, 0, 1}, {"h", "m"}, {"V_K", "m/s"},
                         {{"gamma_K", "deg", 0.5}, {"delta_T", "%", 90}});
  EXPECT_EQ(map.x_label, "h [m]");
  EXPECT_EQ(map.y_label, "V_K [m/s]");
  EXPECT_EQ(map.title, "demo: V (kernel: V <= 0) at gamma_K = 0.5 deg, delta_T = 90 %");
  EXPECT_EQ(map.values.size(), 4u);
  EXPECT_EQ(
      KernelSliceHeatmap("di", {0, 1}, {0, 1}, {0, 0, 0, 0}, {"x", "m"}, {"y", "m/s"}, {}).title,
      "di: V (kernel: V <= 0)");
  EXPECT_EQ(FixedAxesText({}), "");
}

}  // namespace
}  // namespace viab::plot
