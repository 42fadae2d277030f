#include "plot/plot.h"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "base/file.h"

namespace viab::plot {
namespace {

constexpr int kMinSize = 100;
constexpr int kMaxSize = 8000;
// Cairo refuses image surfaces larger than this in either direction.
constexpr int kMaxCairoSize = 32767;
constexpr double kPi = 3.14159265358979323846;
// Values beyond this are clamped before computing axis ranges so that spans and pixel
// positions stay finite.
constexpr double kHuge = 1e300;
const char kFontFamily[] = "DejaVu Sans";
// U+2212 MINUS SIGN: the hyphen that printf produces is too short to read as a minus.
const char kMinus[] = "\xe2\x88\x92";

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

// ---------------------------------------------------------------------------------------
// Colour map.

// matplotlib's viridis sampled at t = 0, 0.1, ..., 1. Perceptually uniform and readable
// by colour-blind people and in grey-scale print; piecewise-linear interpolation between
// eleven samples is visually indistinguishable from the 256-entry original.
constexpr Color kViridis[] = {
    {0.267004, 0.004874, 0.329415}, {0.282623, 0.140926, 0.457517}, {0.253935, 0.265254, 0.529983},
    {0.206756, 0.371758, 0.553117}, {0.163625, 0.471133, 0.558148}, {0.127568, 0.566949, 0.550556},
    {0.134692, 0.658636, 0.517649}, {0.266941, 0.748751, 0.440573}, {0.477504, 0.821444, 0.318195},
    {0.741388, 0.873449, 0.149561}, {0.993248, 0.906157, 0.143936},
};
// Undefined values must not be mistaken for any value, and viridis contains no grey.
constexpr Color kNanColor = {0.62, 0.62, 0.62};
constexpr Color kBlack = {0, 0, 0};
constexpr Color kReferenceColor = {0.55, 0.55, 0.55};

Color Colormap(double t) {
  constexpr int kSegments = static_cast<int>(std::size(kViridis)) - 1;
  t = std::clamp(t, 0.0, 1.0);
  const double s = t * kSegments;
  const int i = std::min(static_cast<int>(s), kSegments - 1);
  const double f = s - i;
  const Color& a = kViridis[i];
  const Color& b = kViridis[i + 1];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

uint32_t PackRgb24(const Color& c) {
  auto channel = [](double v) {
    return static_cast<uint32_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
  };
  return 0xff000000u | channel(c.r) << 16 | channel(c.g) << 8 | channel(c.b);
}

void SetColor(cairo_t* cr, const Color& c) {
  cairo_set_source_rgb(cr, std::clamp(c.r, 0.0, 1.0), std::clamp(c.g, 0.0, 1.0),
                       std::clamp(c.b, 0.0, 1.0));
}

// ---------------------------------------------------------------------------------------
// Ranges, ticks and their labels.

struct Range {
  double lo = 0, hi = 1;
};

// Grows `range` to include the finite entries of `v`; returns whether there were any.
bool ExtendByFinite(const std::vector<double>& v, Range* range, bool any) {
  for (double d : v) {
    if (!std::isfinite(d)) continue;
    d = std::clamp(d, -kHuge, kHuge);
    if (!any) {
      range->lo = range->hi = d;
      any = true;
    } else {
      range->lo = std::min(range->lo, d);
      range->hi = std::max(range->hi, d);
    }
  }
  return any;
}

// A range of (numerically) zero width has no scale, so it is opened up around its value;
// otherwise a constant field or series would divide by zero or get ticks that all print
// the same.
Range Widen(Range r) {
  const double magnitude = std::max(std::abs(r.lo), std::abs(r.hi));
  if (r.hi - r.lo > std::max(magnitude * 1e-12, 1e-250)) return r;
  const double mid = 0.5 * (r.lo + r.hi);
  const double half = std::abs(mid) > 1e-250 ? 0.1 * std::abs(mid) : 1.0;
  return {mid - half, mid + half};
}

Range AddMargin(Range r, double fraction) {
  const double m = (r.hi - r.lo) * fraction;
  return {r.lo - m, r.hi + m};
}

struct Ticks {
  std::vector<double> values;
  double step = 1;
};

// Tick values inside [r.lo, r.hi] whose step is 1, 2 or 5 times a power of ten, aiming
// for 5 to 8 ticks (fewer when the axis is too short to hold that many labels).
Ticks NiceTicks(Range r, int max_count) {
  max_count = std::clamp(max_count, 2, 8);
  const int min_count = std::min(5, max_count);
  const double span = r.hi - r.lo;
  const int e0 = static_cast<int>(std::floor(std::log10(span / 6)));
  auto count_for = [&](double step) {
    return std::floor(r.hi / step + 1e-9) - std::ceil(r.lo / step - 1e-9) + 1;
  };
  double best_step = std::pow(10.0, e0 + 2);
  double best_penalty = 1e300;
  // Largest steps first, so that among equally good candidates the least cluttered wins.
  for (int e = e0 + 2; e >= e0 - 2; --e) {
    for (double m : {5.0, 2.0, 1.0}) {
      const double step = m * std::pow(10.0, e);
      const double count = count_for(step);
      const double penalty = count < min_count   ? min_count - count
                             : count > max_count ? count - max_count
                                                 : 0.0;
      if (penalty < best_penalty) {
        best_penalty = penalty;
        best_step = step;
      }
    }
  }
  Ticks ticks;
  ticks.step = best_step;
  const double k0 = std::ceil(r.lo / best_step - 1e-9);
  const double k1 = std::floor(r.hi / best_step + 1e-9);
  // The bound only guards against pathological ranges; normal ones have at most ~20 ticks.
  for (double k = k0; k <= k1 && ticks.values.size() < 50; k += 1) {
    double v = k * best_step;
    if (std::abs(v) < best_step * 1e-9) v = 0;  // no "-0" or "1e-17" labels
    ticks.values.push_back(v);
  }
  return ticks;
}

std::string ReplaceHyphens(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '-') {
      out += kMinus;
    } else {
      out += c;
    }
  }
  return out;
}

// Enough digits to tell neighbouring ticks apart and no more; scientific notation for
// magnitudes where fixed notation would need many zeros.
std::string FormatTick(double v, const Ticks& ticks) {
  double magnitude = 0;
  for (double t : ticks.values) magnitude = std::max(magnitude, std::abs(t));
  const int step_exp = static_cast<int>(std::floor(std::log10(ticks.step) + 1e-9));
  char buf[64];
  if (magnitude >= 1e5 || magnitude < 1e-3) {
    if (v == 0) return "0";
    const int v_exp = static_cast<int>(std::floor(std::log10(std::abs(v)) + 1e-9));
    const int digits = std::clamp(v_exp - step_exp, 0, 15);
    std::snprintf(buf, sizeof(buf), "%.*e", digits, v);
    std::string s = buf;
    // "1.50e+06" -> "1.5e6": trailing zeros of the mantissa and the exponent's padding
    // only make labels wider.
    const size_t e = s.find('e');
    if (e == std::string::npos) return ReplaceHyphens(s);
    std::string mantissa = s.substr(0, e);
    if (mantissa.find('.') != std::string::npos) {
      while (!mantissa.empty() && mantissa.back() == '0') mantissa.pop_back();
      if (!mantissa.empty() && mantissa.back() == '.') mantissa.pop_back();
    }
    std::string exponent = s.substr(e + 1);
    const bool negative = !exponent.empty() && exponent[0] == '-';
    if (!exponent.empty() && (exponent[0] == '-' || exponent[0] == '+')) exponent.erase(0, 1);
    while (exponent.size() > 1 && exponent[0] == '0') exponent.erase(0, 1);
    return ReplaceHyphens(mantissa + "e" + (negative ? "-" : "") + exponent);
  }
  std::snprintf(buf, sizeof(buf), "%.*f", std::clamp(-step_exp, 0, 15), v);
  return ReplaceHyphens(buf);
}

// Maps data values on [lo, hi] linearly to pixel positions on [p0, p1] (p1 < p0 for a y
// axis, whose pixels grow downwards).
struct Scale {
  double lo = 0, hi = 1, p0 = 0, p1 = 1;
  double operator()(double v) const {
    // Cairo's fixed-point coordinates wrap around far outside the picture.
    return std::clamp(p0 + (v - lo) / (hi - lo) * (p1 - p0), -1e6, 1e6);
  }
  double Inverse(double p) const { return lo + (p - p0) / (p1 - p0) * (hi - lo); }
};

// ---------------------------------------------------------------------------------------
// Text. Everything is sized relative to one base font size so that pictures of any size
// keep their proportions.

struct Style {
  double font = 13;  // px
  double pad = 10;   // outer margin and gaps between blocks
  double gap = 4;    // between a tick label and its tick
  double tick = 5;   // tick length
};

Style MakeStyle(double font) {
  Style s;
  s.font = font;
  s.pad = std::round(0.8 * font);
  s.gap = std::round(0.35 * font);
  s.tick = std::round(0.4 * font);
  return s;
}

// Grows more slowly than the picture: small pictures need relatively larger text to stay
// readable, large ones should not be dominated by it.
double FontSize(int extent) { return std::clamp(7.0 + extent / 100.0, 8.0, 48.0); }

void SetFont(cairo_t* cr, double size, bool bold = false) {
  cairo_select_font_face(cr, kFontFamily, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
}

double TextWidth(cairo_t* cr, const std::string& s) {
  cairo_text_extents_t e;
  cairo_text_extents(cr, s.c_str(), &e);
  return e.x_advance;
}

// Height of a line in the current font; from the font rather than the glyphs so that
// labels along one axis line up whatever their characters.
double LineHeight(cairo_t* cr) {
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  return fe.ascent + fe.descent;
}

// Draws `s` anchored at (x, y): ax is the fraction of the text's width left of the anchor
// (0 left, 0.5 centre, 1 right), ay the fraction of its line height above it (0 top,
// 0.5 middle, 1 bottom). `angle` rotates the text about the anchor.
void DrawText(cairo_t* cr, const std::string& s, double x, double y, double ax, double ay,
              double angle = 0) {
  if (s.empty()) return;
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  const double w = TextWidth(cr, s);
  cairo_save(cr);
  cairo_translate(cr, x, y);
  cairo_rotate(cr, angle);
  cairo_move_to(cr, -ax * w, -ay * (fe.ascent + fe.descent) + fe.ascent);
  cairo_show_text(cr, s.c_str());
  cairo_restore(cr);
}

double MaxLabelWidth(cairo_t* cr, const Ticks& ticks) {
  double w = 0;
  for (double v : ticks.values) w = std::max(w, TextWidth(cr, FormatTick(v, ticks)));
  return w;
}

// ---------------------------------------------------------------------------------------
// Axes.

// The plot area in pixels; integral, so that 1-pixel lines on its border are crisp.
struct Frame {
  int left = 0, top = 0, right = 1, bottom = 1;
  int width() const { return right - left; }
  int height() const { return bottom - top; }
};

// Minimum plot-area extent; tiny pictures get cramped but valid drawings.
constexpr int kMinPlotExtent = 10;

// Height below the frame taken by x ticks, their labels and the x label.
double BottomBlock(cairo_t* cr, const Style& st, const std::string& x_label) {
  SetFont(cr, st.font);
  const double line = LineHeight(cr);
  return st.tick + st.gap + line + (x_label.empty() ? 0 : st.gap + line) + st.pad;
}

// Height above the frame taken by the title.
double TopBlock(cairo_t* cr, const Style& st, const std::string& title) {
  SetFont(cr, st.font);
  // Without a title the top tick label, centred on the frame's edge, still has to fit.
  if (title.empty()) return std::max(st.pad, 0.6 * LineHeight(cr) + 2);
  SetFont(cr, 1.25 * st.font, /*bold=*/true);
  return st.pad + LineHeight(cr) + st.pad * 0.6;
}

// Width left of the frame taken by y ticks, their labels and the (rotated) y label.
double LeftBlock(cairo_t* cr, const Style& st, const Ticks& y_ticks, const std::string& y_label) {
  SetFont(cr, st.font);
  const double line = LineHeight(cr);
  return st.pad + (y_label.empty() ? 0 : line + st.gap) + MaxLabelWidth(cr, y_ticks) + st.gap +
         st.tick;
}

int TickCapacity(double length_px, double min_spacing_px) {
  return static_cast<int>(length_px / std::max(min_spacing_px, 1.0)) + 1;
}

// Frame, ticks, tick labels, axis labels and title. `label_left` is where the y label's
// block starts, `center_x` where the title is centred.
void DrawAxes(cairo_t* cr, const Style& st, const Frame& f, const Scale& xs, const Scale& ys,
              const Ticks& x_ticks, const Ticks& y_ticks, const std::string& title,
              const std::string& x_label, const std::string& y_label, double label_left,
              double title_top, double center_x) {
  SetColor(cr, kBlack);
  cairo_set_line_width(cr, 1);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_SQUARE);
  cairo_rectangle(cr, f.left + 0.5, f.top + 0.5, f.width() - 1, f.height() - 1);
  cairo_stroke(cr);

  SetFont(cr, st.font);
  for (double v : x_ticks.values) {
    const double px = std::round(xs(v)) + 0.5;
    cairo_move_to(cr, px, f.bottom);
    cairo_line_to(cr, px, f.bottom + st.tick);
    cairo_stroke(cr);
    DrawText(cr, FormatTick(v, x_ticks), px, f.bottom + st.tick + st.gap, 0.5, 0);
  }
  for (double v : y_ticks.values) {
    const double py = std::round(ys(v)) + 0.5;
    cairo_move_to(cr, f.left, py);
    cairo_line_to(cr, f.left - st.tick, py);
    cairo_stroke(cr);
    DrawText(cr, FormatTick(v, y_ticks), f.left - st.tick - st.gap, py, 1, 0.5);
  }
  const double line = LineHeight(cr);
  DrawText(cr, x_label, 0.5 * (f.left + f.right), f.bottom + st.tick + st.gap + line + st.gap, 0.5,
           0);
  DrawText(cr, y_label, label_left, 0.5 * (f.top + f.bottom), 0.5, 0, -kPi / 2);

  // A long title (a slice names every fixed axis) shrinks to the canvas rather than being
  // cut at its edges, and shifts inwards when centring would push it over one.
  double size = 1.25 * st.font;
  SetFont(cr, size, /*bold=*/true);
  const double canvas = cairo_image_surface_get_width(cairo_get_target(cr));
  const double room = canvas - 2 * st.pad;
  double width = TextWidth(cr, title);
  if (width > room && width > 0) {
    size *= room / width;
    SetFont(cr, size, /*bold=*/true);
    width = TextWidth(cr, title);
  }
  const double center = std::clamp(center_x, st.pad + 0.5 * width,
                                   std::max(st.pad + 0.5 * width, canvas - st.pad - 0.5 * width));
  DrawText(cr, title, center, title_top, 0.5, 0);
}

// ---------------------------------------------------------------------------------------
// Validation and output.

absl::Status CheckSize(const char* what, const char* name, int value) {
  if (value < kMinSize || value > kMaxSize) {
    return absl::InvalidArgumentError(
        std::string(what) + ": " + name + " " + std::to_string(value) + " is outside [" +
        std::to_string(kMinSize) + ", " + std::to_string(kMaxSize) + "]");
  }
  return absl::OkStatus();
}

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

absl::Status CheckAxis(const char* name, const std::vector<double>& v) {
  if (v.size() < 2) {
    return absl::InvalidArgumentError(std::string("WriteHeatmapPng: ") + name +
                                      " needs at least 2 nodes, got " + std::to_string(v.size()));
  }
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      return absl::InvalidArgumentError(std::string("WriteHeatmapPng: ") + name + "[" +
                                        std::to_string(i) + "] is not finite");
    }
    if (i > 0 && !(v[i] > v[i - 1])) {
      return absl::InvalidArgumentError(
          std::string("WriteHeatmapPng: ") + name + " must be strictly ascending, but " + name +
          "[" + std::to_string(i) + "] = " + Number(v[i]) + " follows " + Number(v[i - 1]));
    }
  }
  return absl::OkStatus();
}

cairo_status_t AppendPng(void* png, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(png)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

absl::Status WritePng(cairo_t* cr, cairo_surface_t* surface, const std::string& path) {
  if (cairo_status_t s = cairo_status(cr); s != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError("drawing " + Quoted(path) + " failed: " + cairo_status_to_string(s));
  }
  cairo_surface_flush(surface);
  // Encoded in memory and written by base, so that a reader never sees half a picture.
  std::string png;
  if (cairo_status_t s = cairo_surface_write_to_png_stream(surface, AppendPng, &png);
      s != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError("cannot encode PNG " + Quoted(path) + ": " +
                               cairo_status_to_string(s));
  }
  if (absl::Status s = base::WriteFileAtomically(path, png); !s.ok()) {
    return absl::InternalError("cannot write PNG: " + std::string(s.message()));
  }
  return absl::OkStatus();
}

// A white RGB24 canvas; RGB24 because the pictures are opaque and the heat map writes
// its pixels directly.
absl::Status MakeCanvas(int width, int height, SurfacePtr* surface, ContextPtr* cr) {
  surface->reset(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height));
  if (cairo_status_t s = cairo_surface_status(surface->get()); s != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(std::string("cannot create a ") + std::to_string(width) + "x" +
                               std::to_string(height) + " image: " + cairo_status_to_string(s));
  }
  cr->reset(cairo_create(surface->get()));
  if (cairo_status_t s = cairo_status(cr->get()); s != CAIRO_STATUS_SUCCESS) {
    return absl::InternalError(std::string("cannot draw: ") + cairo_status_to_string(s));
  }
  cairo_set_source_rgb(cr->get(), 1, 1, 1);
  cairo_paint(cr->get());
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------------------
// Heat map pieces.

// Cell boundaries for nodes v: midpoints between neighbours, and half a spacing beyond
// the outer nodes, so that every cell is centred on its node even on non-uniform grids.
std::vector<double> CellBounds(const std::vector<double>& v) {
  const size_t n = v.size();
  std::vector<double> b(n + 1);
  b[0] = v[0] - 0.5 * (v[1] - v[0]);
  for (size_t i = 1; i < n; ++i) b[i] = 0.5 * (v[i - 1] + v[i]);
  b[n] = v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]);
  return b;
}

// Index of the cell containing `d`, clamped to the grid.
int CellIndex(const std::vector<double>& bounds, double d) {
  const auto it = std::upper_bound(bounds.begin(), bounds.end(), d);
  const int i = static_cast<int>(it - bounds.begin()) - 1;
  return std::clamp(i, 0, static_cast<int>(bounds.size()) - 2);
}

// Each pixel takes the colour of the cell under its centre. Writing pixels directly keeps
// the cost independent of the grid size and leaves no anti-aliasing seams between cells.
void FillCells(cairo_surface_t* surface, const Frame& f, const Scale& xs, const Scale& ys,
               const Heatmap& h, Range colour_range) {
  const std::vector<double> bx = CellBounds(h.x);
  const std::vector<double> by = CellBounds(h.y);
  std::vector<int> column_cell(f.width()), row_cell(f.height());
  for (int c = 0; c < f.width(); ++c) column_cell[c] = CellIndex(bx, xs.Inverse(f.left + c + 0.5));
  for (int r = 0; r < f.height(); ++r) row_cell[r] = CellIndex(by, ys.Inverse(f.top + r + 0.5));

  const double span = colour_range.hi - colour_range.lo;
  const uint32_t nan_pixel = PackRgb24(kNanColor);
  const size_t nx = h.x.size();

  cairo_surface_flush(surface);
  unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  const int surface_w = cairo_image_surface_get_width(surface);
  const int surface_h = cairo_image_surface_get_height(surface);
  if (data == nullptr) return;
  for (int r = 0; r < f.height(); ++r) {
    const int py = f.top + r;
    if (py < 0 || py >= surface_h) continue;
    auto* row = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(py) * stride);
    const size_t base = static_cast<size_t>(row_cell[r]) * nx;
    for (int c = 0; c < f.width(); ++c) {
      const int px = f.left + c;
      if (px < 0 || px >= surface_w) continue;
      const double v = h.values[base + column_cell[c]];
      row[px] = std::isnan(v) ? nan_pixel : PackRgb24(Colormap((v - colour_range.lo) / span));
    }
  }
  cairo_surface_mark_dirty(surface);
}

struct Point {
  double x, y;
};

// Where the segment between nodes (a, va) and (b, vb) crosses zero, by linear
// interpolation; only called when va and vb lie on different sides.
Point ZeroCrossing(Point a, double va, Point b, double vb) {
  const double t = va / (va - vb);
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
}

// Marching squares on the node grid: the zero level set as segments in data coordinates.
// "Inside" is V < 0; saddle cells are resolved by the mean of their corners so that the
// contour does not depend on the orientation of the grid.
std::vector<std::pair<Point, Point>> ZeroContour(const Heatmap& h) {
  std::vector<std::pair<Point, Point>> segments;
  const size_t nx = h.x.size(), ny = h.y.size();
  for (size_t j = 0; j + 1 < ny; ++j) {
    for (size_t i = 0; i + 1 < nx; ++i) {
      // Corners counter-clockwise from the lower left: a, b, c, d.
      const Point p[4] = {
          {h.x[i], h.y[j]}, {h.x[i + 1], h.y[j]}, {h.x[i + 1], h.y[j + 1]}, {h.x[i], h.y[j + 1]}};
      const double v[4] = {h.values[j * nx + i], h.values[j * nx + i + 1],
                           h.values[(j + 1) * nx + i + 1], h.values[(j + 1) * nx + i]};
      if (!(std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]) &&
            std::isfinite(v[3]))) {
        continue;  // no sensible interpolation into undefined or infinite corners
      }
      const bool in[4] = {v[0] < 0, v[1] < 0, v[2] < 0, v[3] < 0};
      const int inside = in[0] + in[1] + in[2] + in[3];
      if (inside == 0 || inside == 4) continue;
      // Edge k runs from corner k to corner k + 1.
      auto crossing = [&](int k) {
        const int l = (k + 1) % 4;
        return ZeroCrossing(p[k], v[k], p[l], v[l]);
      };
      const bool saddle = in[0] == in[2] && in[1] == in[3];
      if (!saddle) {
        Point ends[2];
        int n = 0;
        for (int k = 0; k < 4 && n < 2; ++k) {
          if (in[k] != in[(k + 1) % 4]) ends[n++] = crossing(k);
        }
        segments.push_back({ends[0], ends[1]});
        continue;
      }
      // Cut off the two corners that disagree with the cell centre; corner k lies between
      // edges k - 1 and k.
      const bool centre_in = 0.25 * (v[0] + v[1] + v[2] + v[3]) < 0;
      for (int k = 0; k < 4; ++k) {
        if (in[k] != centre_in) segments.push_back({crossing((k + 3) % 4), crossing(k)});
      }
    }
  }
  return segments;
}

void DrawColorBar(cairo_t* cr, const Style& st, double left, double width, const Frame& f,
                  const Scale& vs, const Ticks& ticks, const std::string& value_label,
                  bool mark_zero, double zero_width) {
  const int x0 = static_cast<int>(std::round(left));
  const int x1 = static_cast<int>(std::round(left + width));
  // One strip per pixel row, coloured like the cells so that the bar matches them exactly.
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  for (int py = f.top; py < f.bottom; ++py) {
    SetColor(cr, Colormap((vs.Inverse(py + 0.5) - vs.lo) / (vs.hi - vs.lo)));
    cairo_rectangle(cr, x0, py, x1 - x0, 1);
    cairo_fill(cr);
  }
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);

  SetColor(cr, kBlack);
  if (mark_zero && vs.lo < 0 && vs.hi > 0) {
    // Ties the contour's meaning to the scale.
    cairo_set_line_width(cr, zero_width);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    cairo_move_to(cr, x0, vs(0));
    cairo_line_to(cr, x1, vs(0));
    cairo_stroke(cr);
  }
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, x0 + 0.5, f.top + 0.5, x1 - x0 - 1, f.height() - 1);
  cairo_stroke(cr);

  SetFont(cr, st.font);
  double label_w = 0;
  for (double v : ticks.values) {
    const double py = std::round(vs(v)) + 0.5;
    cairo_move_to(cr, x1, py);
    cairo_line_to(cr, x1 + st.tick, py);
    cairo_stroke(cr);
    const std::string s = FormatTick(v, ticks);
    DrawText(cr, s, x1 + st.tick + st.gap, py, 0, 0.5);
    label_w = std::max(label_w, TextWidth(cr, s));
  }
  // Rotated like the y label, reading upwards.
  DrawText(cr, value_label, x1 + st.tick + st.gap + label_w + st.gap, 0.5 * (f.top + f.bottom), 0.5,
           0, -kPi / 2);
}

// ---------------------------------------------------------------------------------------
// Line-plot pieces.

void SetDash(cairo_t* cr, const Series& s, double line_width) {
  if (!s.dashed) {
    cairo_set_dash(cr, nullptr, 0, 0);
    return;
  }
  // Dashes scale with the line so that thick dashed lines still read as dashed.
  const double unit = std::max(1.0, line_width);
  const double dashes[] = {5 * unit, 3.5 * unit};
  cairo_set_dash(cr, dashes, 2, 0);
}

double SeriesLineWidth(const Series& s) {
  return std::isfinite(s.line_width) && s.line_width > 0 ? std::min(s.line_width, 50.0) : 1.5;
}

// Polylines through the finite points; a non-finite point breaks the line, so that gaps
// in the data show as gaps. Isolated points become dots, or they would be invisible.
void DrawSeries(cairo_t* cr, const Series& s, const Scale& xs, const Scale& ys) {
  const double lw = SeriesLineWidth(s);
  SetColor(cr, s.color);
  cairo_set_line_width(cr, lw);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
  SetDash(cr, s, lw);
  std::vector<Point> dots;
  const size_t n = s.x.size();
  size_t i = 0;
  while (i < n) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < n && std::isfinite(s.x[j]) && std::isfinite(s.y[j])) ++j;
    if (j - i == 1) {
      dots.push_back({xs(s.x[i]), ys(s.y[i])});
    } else {
      cairo_move_to(cr, xs(s.x[i]), ys(s.y[i]));
      for (size_t k = i + 1; k < j; ++k) cairo_line_to(cr, xs(s.x[k]), ys(s.y[k]));
    }
    i = j;
  }
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
  for (const Point& p : dots) {
    cairo_new_sub_path(cr);
    cairo_arc(cr, p.x, p.y, std::max(1.5, lw), 0, 2 * kPi);
  }
  cairo_fill(cr);
}

void DrawLegend(cairo_t* cr, const Style& st, const Frame& f, const std::vector<Series>& series) {
  std::vector<const Series*> entries;
  for (const Series& s : series) {
    if (!s.label.empty()) entries.push_back(&s);
  }
  if (entries.empty()) return;
  SetFont(cr, 0.9 * st.font);
  const double line = LineHeight(cr);
  double text_w = 0;
  for (const Series* s : entries) text_w = std::max(text_w, TextWidth(cr, s->label));
  const double inner = 0.5 * st.pad;
  const double sample = 2.2 * st.font;  // length of the line sample
  const double box_w = inner + sample + st.gap * 1.5 + text_w + inner;
  const double box_h = 2 * inner + entries.size() * line;
  const double box_right = f.right - 0.6 * st.pad;
  const double box_left = box_right - box_w;
  const double box_top = f.top + 0.6 * st.pad;

  cairo_rectangle(cr, std::round(box_left) + 0.5, std::round(box_top) + 0.5, std::round(box_w),
                  std::round(box_h));
  // Slightly translucent so that data under the legend is not hidden completely.
  cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
  cairo_fill_preserve(cr);
  cairo_set_source_rgb(cr, 0.7, 0.7, 0.7);
  cairo_set_line_width(cr, 1);
  cairo_stroke(cr);

  for (size_t k = 0; k < entries.size(); ++k) {
    const Series& s = *entries[k];
    const double mid = box_top + inner + (k + 0.5) * line;
    // Thick lines are capped so that the sample stays within its row.
    const double lw = std::min(SeriesLineWidth(s), 0.5 * line);
    SetColor(cr, s.color);
    cairo_set_line_width(cr, lw);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    SetDash(cr, s, lw);
    cairo_move_to(cr, box_left + inner, mid);
    cairo_line_to(cr, box_left + inner + sample, mid);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    SetColor(cr, kBlack);
    DrawText(cr, s.label, box_left + inner + sample + st.gap * 1.5, mid, 0, 0.5);
  }
}

absl::Status CheckPanels(const std::vector<Panel>& panels) {
  if (panels.empty()) return absl::InvalidArgumentError("WritePanelsPng: no panels");
  for (size_t p = 0; p < panels.size(); ++p) {
    const std::string where =
        "WritePanelsPng: panel " + std::to_string(p) + " (" + Quoted(panels[p].title) + ")";
    if (panels[p].series.empty()) return absl::InvalidArgumentError(where + " has no series");
    for (size_t k = 0; k < panels[p].series.size(); ++k) {
      const Series& s = panels[p].series[k];
      const std::string which =
          where + " series " + std::to_string(k) + " (" + Quoted(s.label) + ")";
      if (s.x.size() != s.y.size()) {
        return absl::InvalidArgumentError(which + ": x has " + std::to_string(s.x.size()) +
                                          " points but y has " + std::to_string(s.y.size()));
      }
      if (s.x.empty()) return absl::InvalidArgumentError(which + " is empty");
    }
  }
  return absl::OkStatus();
}

}  // namespace

Heatmap KernelSliceHeatmap(const std::string& what, std::vector<double> x, std::vector<double> y,
                           std::vector<double> values, const SliceAxis& x_axis,
                           const SliceAxis& y_axis, const std::vector<SliceAxis>& fixed) {
  Heatmap map;
  map.x = std::move(x);
  map.y = std::move(y);
  map.values = std::move(values);
  map.x_label = x_axis.name + " [" + x_axis.unit + "]";
  map.y_label = y_axis.name + " [" + y_axis.unit + "]";
  const std::string where = FixedAxesText(fixed);
  map.title = what + ": V (kernel: V <= 0)" + (where.empty() ? "" : " at " + where);
  return map;
}

std::string FixedAxesText(const std::vector<SliceAxis>& fixed) {
  std::string where;
  for (const SliceAxis& a : fixed) {
    char value[32];
    std::snprintf(value, sizeof(value), "%.4g", a.value);
    where += (where.empty() ? "" : ", ") + a.name + " = " + value + " " + a.unit;
  }
  return where;
}

absl::Status WriteHeatmapPng(const Heatmap& heatmap, const std::string& path, int width,
                             int height) {
  const Heatmap& h = heatmap;
  if (absl::Status s = CheckSize("WriteHeatmapPng", "width", width); !s.ok()) return s;
  if (absl::Status s = CheckSize("WriteHeatmapPng", "height", height); !s.ok()) return s;
  if (path.empty()) return absl::InvalidArgumentError("WriteHeatmapPng: empty path");
  if (absl::Status s = CheckAxis("x", h.x); !s.ok()) return s;
  if (absl::Status s = CheckAxis("y", h.y); !s.ok()) return s;
  if (h.values.size() != h.x.size() * h.y.size()) {
    return absl::InvalidArgumentError(
        "WriteHeatmapPng: values has " + std::to_string(h.values.size()) +
        " entries but x.size() * y.size() = " + std::to_string(h.x.size()) + " * " +
        std::to_string(h.y.size()) + " = " + std::to_string(h.x.size() * h.y.size()));
  }
  const std::vector<double> bx = CellBounds(h.x);
  const std::vector<double> by = CellBounds(h.y);
  const Range x_range{bx.front(), bx.back()};
  const Range y_range{by.front(), by.back()};
  if (!std::isfinite(x_range.hi - x_range.lo) || !std::isfinite(y_range.hi - y_range.lo)) {
    return absl::InvalidArgumentError("WriteHeatmapPng: coordinates too large to plot");
  }

  Range value_range;
  const bool any_finite = ExtendByFinite(h.values, &value_range, false);
  bool has_negative = false, has_nonnegative = false;
  for (double v : h.values) {
    if (!std::isfinite(v)) continue;
    (v < 0 ? has_negative : has_nonnegative) = true;
  }
  // All-undefined fields still get a (meaningless but harmless) scale on the colour bar.
  value_range = any_finite ? Widen(value_range) : Range{0, 1};

  SurfacePtr surface;
  ContextPtr context;
  if (absl::Status s = MakeCanvas(width, height, &surface, &context); !s.ok()) return s;
  cairo_t* cr = context.get();

  const Style st = MakeStyle(FontSize(std::min(width, height)));
  SetFont(cr, st.font);
  const double line = LineHeight(cr);

  Frame f;
  const double title_top = st.pad;
  f.top = static_cast<int>(std::round(TopBlock(cr, st, h.title)));
  f.bottom = static_cast<int>(std::round(height - BottomBlock(cr, st, h.x_label)));
  f.bottom = std::max(f.bottom, f.top + kMinPlotExtent);

  const Ticks y_ticks = NiceTicks(y_range, TickCapacity(f.height(), 2.5 * st.font));
  const Ticks v_ticks = NiceTicks(value_range, TickCapacity(f.height(), 2.5 * st.font));
  f.left = static_cast<int>(std::round(LeftBlock(cr, st, y_ticks, h.y_label)));
  SetFont(cr, st.font);
  const double bar_gap = 1.6 * st.font;
  const double bar_w = 1.4 * st.font;
  const double right_block = bar_gap + bar_w + st.tick + st.gap + MaxLabelWidth(cr, v_ticks) +
                             (h.value_label.empty() ? 0 : st.gap + line) + st.pad;
  f.right = static_cast<int>(std::round(width - right_block));
  f.right = std::max(f.right, f.left + kMinPlotExtent);

  // Longest plausible x tick label, so that neighbouring labels do not collide.
  const double x_spacing = 1.6 * MaxLabelWidth(cr, NiceTicks(x_range, 8)) + st.font;
  const Ticks x_ticks = NiceTicks(x_range, TickCapacity(f.width(), x_spacing));

  const Scale xs{x_range.lo, x_range.hi, static_cast<double>(f.left), static_cast<double>(f.right)};
  const Scale ys{y_range.lo, y_range.hi, static_cast<double>(f.bottom), static_cast<double>(f.top)};
  const Scale vs{value_range.lo, value_range.hi, static_cast<double>(f.bottom),
                 static_cast<double>(f.top)};

  FillCells(surface.get(), f, xs, ys, h, value_range);

  const bool draw_contour = h.zero_contour && has_negative && has_nonnegative;
  const double contour_width = std::clamp(std::min(width, height) / 230.0, 2.0, 12.0);
  if (draw_contour) {
    cairo_save(cr);
    cairo_rectangle(cr, f.left, f.top, f.width(), f.height());
    cairo_clip(cr);
    for (const auto& [a, b] : ZeroContour(h)) {
      cairo_move_to(cr, xs(a.x), ys(a.y));
      cairo_line_to(cr, xs(b.x), ys(b.y));
    }
    // One stroke for all segments: caps and joins of neighbouring segments merge instead
    // of darkening where they overlap.
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_width(cr, contour_width);
    SetColor(cr, kBlack);
    cairo_stroke(cr);
    cairo_restore(cr);
  }

  DrawAxes(cr, st, f, xs, ys, x_ticks, y_ticks, h.title, h.x_label, h.y_label, st.pad, title_top,
           0.5 * (f.left + f.right));
  DrawColorBar(cr, st, f.right + bar_gap, bar_w, f, vs, v_ticks, h.value_label, draw_contour,
               contour_width);
  return WritePng(cr, surface.get(), path);
}

absl::Status WritePanelsPng(const std::vector<Panel>& panels, const std::string& path, int width,
                            int panel_height) {
  if (absl::Status s = CheckSize("WritePanelsPng", "width", width); !s.ok()) return s;
  if (absl::Status s = CheckSize("WritePanelsPng", "panel_height", panel_height); !s.ok()) {
    return s;
  }
  if (path.empty()) return absl::InvalidArgumentError("WritePanelsPng: empty path");
  if (absl::Status s = CheckPanels(panels); !s.ok()) return s;
  if (panels.size() > static_cast<size_t>(kMaxCairoSize / panel_height)) {
    return absl::InvalidArgumentError("WritePanelsPng: " + std::to_string(panels.size()) +
                                      " panels of " + std::to_string(panel_height) +
                                      " pixels exceed the largest possible picture height, " +
                                      std::to_string(kMaxCairoSize));
  }
  const int height = static_cast<int>(panels.size()) * panel_height;

  SurfacePtr surface;
  ContextPtr context;
  if (absl::Status s = MakeCanvas(width, height, &surface, &context); !s.ok()) return s;
  cairo_t* cr = context.get();

  const Style st = MakeStyle(FontSize(std::min(width, static_cast<int>(2.2 * panel_height))));

  // First pass: ranges, vertical layout and y ticks of every panel, because the plot areas
  // share one left edge so that stacked time axes line up.
  struct PanelLayout {
    Frame frame;
    Range x, y;
    Ticks y_ticks;
  };
  std::vector<PanelLayout> layouts(panels.size());
  double left = 0;
  for (size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    PanelLayout& l = layouts[p];
    bool any_x = false, any_y = false;
    for (const Series& s : panel.series) {
      // Only points that are drawn count: a point with one finite coordinate is not.
      std::vector<double> xs, ys;
      for (size_t i = 0; i < s.x.size(); ++i) {
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i])) {
          xs.push_back(s.x[i]);
          ys.push_back(s.y[i]);
        }
      }
      any_x = ExtendByFinite(xs, &l.x, any_x);
      any_y = ExtendByFinite(ys, &l.y, any_y);
    }
    any_y = ExtendByFinite(panel.reference_lines, &l.y, any_y);
    l.x = any_x ? AddMargin(Widen(l.x), 0.02) : Range{0, 1};
    l.y = any_y ? AddMargin(Widen(l.y), 0.06) : Range{0, 1};

    const int y0 = static_cast<int>(p) * panel_height;
    l.frame.top = y0 + static_cast<int>(std::round(TopBlock(cr, st, panel.title)));
    l.frame.bottom =
        y0 + panel_height - static_cast<int>(std::round(BottomBlock(cr, st, panel.x_label)));
    l.frame.bottom = std::max(l.frame.bottom, l.frame.top + kMinPlotExtent);
    l.y_ticks = NiceTicks(l.y, TickCapacity(l.frame.height(), 2.2 * st.font));
    left = std::max(left, LeftBlock(cr, st, l.y_ticks, panel.y_label));
  }

  for (size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    PanelLayout& l = layouts[p];
    Frame& f = l.frame;
    f.left = static_cast<int>(std::round(left));
    f.right =
        std::max(static_cast<int>(std::round(width - 2.5 * st.font)), f.left + kMinPlotExtent);
    SetFont(cr, st.font);
    const double x_spacing = 1.6 * MaxLabelWidth(cr, NiceTicks(l.x, 8)) + st.font;
    const Ticks x_ticks = NiceTicks(l.x, TickCapacity(f.width(), x_spacing));
    const Scale xs{l.x.lo, l.x.hi, static_cast<double>(f.left), static_cast<double>(f.right)};
    const Scale ys{l.y.lo, l.y.hi, static_cast<double>(f.bottom), static_cast<double>(f.top)};

    cairo_save(cr);
    cairo_rectangle(cr, f.left, f.top, f.width(), f.height());
    cairo_clip(cr);
    SetColor(cr, kReferenceColor);
    cairo_set_line_width(cr, 1);
    for (double v : panel.reference_lines) {
      if (!std::isfinite(v)) continue;
      const double py = std::round(ys(v)) + 0.5;
      cairo_move_to(cr, f.left, py);
      cairo_line_to(cr, f.right, py);
    }
    cairo_stroke(cr);
    for (const Series& s : panel.series) DrawSeries(cr, s, xs, ys);
    cairo_restore(cr);

    DrawAxes(cr, st, f, xs, ys, x_ticks, l.y_ticks, panel.title, panel.x_label, panel.y_label,
             st.pad, static_cast<double>(p) * panel_height + st.pad, 0.5 * (f.left + f.right));
    DrawLegend(cr, st, f, panel.series);
  }
  return WritePng(cr, surface.get(), path);
}

}  // namespace viab::plot
