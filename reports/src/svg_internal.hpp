#pragma once
/// @file svg_internal.hpp
/// The pieces the SVG plotting module's files share (internal to the reports module): number
/// output, the SVG writer, pixel geometry, axis ranges, series drawing and the legend, used by
/// render() (svg_render.cpp). The public interface is cmkf/reports/svg_plot.hpp.
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cmkf/constants.hpp"
#include "cmkf/reports/svg_plot.hpp"

namespace cmkf::reports::svg_detail {

// Relative width below which a range counts as a single value: the tick arithmetic needs
// lo / step to stay far below 2^53, and a plot of a relative variation of 1e-12 carries no
// information anyway.
inline constexpr double kRelativeWidthFloor = 1e-12;

// Tolerance, in steps (or in relative value for log ticks), for a tick that lands on a range end
// after rounding: such a tick is kept, and it maps less than 1e-9 axis lengths off the end.
inline constexpr double kTickTolerance = 1e-9;

// Average advance of a sans-serif glyph relative to the font size, used to estimate text
// widths for the layout (there is no font engine; 0.6 errs on the wide side for digits).
inline constexpr double kGlyphAdvance = 0.6;

// Coordinates are written with 0.01 px resolution: 1/72000 of a 720 px figure, far below what
// a screen or a 1200 dpi printer resolves, and it keeps the files small.
inline constexpr int kCoordDecimals = 2;
inline constexpr int kStyleDecimals = 3;

// ---- numbers and text (svg_writer.cpp) ----
// Throws cmkf::Error(what): a violated precondition of the plotting API (svg_plot.hpp).
[[noreturn]] void fail(const std::string& what);
double pow10_exact(int k);
double decimal_value(long long mantissa, int exponent);
int decimal_digits(long long v);
void put_num(std::string& out, double v, int decimals, std::size_t* nonfinite);
std::string num_str(double v, int decimals = kStyleDecimals);
std::string typographic_minus(std::string s);
std::string superscript(int k);
std::size_t codepoints(std::string_view s);
double text_width(std::string_view s, double font_size);
double ceil_half(double v);
std::string fmt_value(double v);

class SvgWriter {
 public:
  std::string out;
  std::size_t nonfinite = 0;

  SvgWriter& raw(std::string_view s) {
    out += s;
    return *this;
  }
  SvgWriter& append(const SvgWriter& other) {
    out += other.out;
    nonfinite += other.nonfinite;
    return *this;
  }
  SvgWriter& text(std::string_view s) {
    out += xml_escape(s);
    return *this;
  }
  SvgWriter& num(double v, int decimals = kCoordDecimals) {
    put_num(out, v, decimals, &nonfinite);
    return *this;
  }
  SvgWriter& pt(const PixelPoint& p) {
    num(p.x);
    out += ',';
    return num(p.y);
  }
  SvgWriter& attr(std::string_view name, double v, int decimals = kCoordDecimals) {
    out += ' ';
    out += name;
    out += "=\"";
    num(v, decimals);
    out += '"';
    return *this;
  }
  SvgWriter& attr(std::string_view name, std::string_view v) {
    out += ' ';
    out += name;
    out += "=\"";
    text(v);
    out += '"';
    return *this;
  }
  void points(const std::vector<PixelPoint>& pts) {
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (i > 0) out += ' ';
      pt(pts[i]);
    }
  }
};

std::string dash_array(Dash dash, double width);
void stroke_attrs(SvgWriter& w, Color color, double width, Dash dash);
void marker_path(SvgWriter& w, MarkerShape shape, const PixelPoint& c, double size);
void marker_style(SvgWriter& w, MarkerShape shape, Color color, bool filled, double width);

// ---- geometry (svg_geometry.cpp) ----
bool inside(const PixelPoint& p, const Rect& r);
std::optional<std::pair<double, double>> clip_segment(const PixelPoint& a, const PixelPoint& b,
                                                      const Rect& r);
PixelPoint along(const PixelPoint& a, const PixelPoint& b, double t);
std::vector<std::vector<PixelPoint>> clip_polyline(const std::vector<PixelPoint>& pts,
                                                   const Rect& r);
std::vector<PixelPoint> clip_polygon(std::vector<PixelPoint> poly, const Rect& r);

// ---- axis ranges (svg_axes.cpp) ----
bool usable(double v, Scale s);

struct Extent {
  double lo = kInf;
  double hi = -kInf;
  std::size_t n = 0;
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    ++n;
  }
};

struct Extents {
  Scale xs, ys;
  Extent x, y;
  void add_x(double v) {
    if (usable(v, xs)) x.add(v);
  }
  void add_y(double v) {
    if (usable(v, ys)) y.add(v);
  }
  void add_xy(double vx, double vy) {
    if (usable(vx, xs) && usable(vy, ys)) {
      x.add(vx);
      y.add(vy);
    }
  }
};

struct ResolvedAxis {
  Scale scale = Scale::kLinear;
  double lo = 0.0, hi = 1.0;
  std::vector<Tick> ticks;
};

void collect(const LineSeries& s, Extents& e);
void collect(const BandSeries& s, Extents& e);
void collect(const MarkerSeries& s, Extents& e);
void collect(const ErrorBarSeries& s, Extents& e);
void collect(const StemSeries& s, Extents& e);
void collect(const RefLine& s, Extents& e);
ResolvedAxis resolve_range(const Axis& axis, const Extent& e, const std::string& where,
                           std::string_view name, std::vector<std::string>& warnings);
std::vector<Tick> make_ticks(const ResolvedAxis& a, int max_ticks);
std::vector<Tick> choose_ticks(const ResolvedAxis& a, double len, double fs, bool horizontal);

// ---- series drawing (svg_series.cpp) ----
struct PanelContext {
  SvgWriter& w;
  const AxisMap& xm;
  const AxisMap& ym;
  Scale xs, ys;
  Rect area;
  const RenderOptions& opt;
  std::vector<std::string>& warnings;
  std::vector<PixelPoint>& occupancy;  // drawn points, for the automatic legend placement
};

void draw(const PanelContext& ctx, const LineSeries& s, Color color, const std::string& where);
void draw(const PanelContext& ctx, const BandSeries& s, Color color, const std::string& where);
void draw(const PanelContext& ctx, const MarkerSeries& s, Color color, const std::string& where);
void draw(const PanelContext& ctx, const ErrorBarSeries& s, Color color, const std::string& where);
void draw(const PanelContext& ctx, const StemSeries& s, Color color, const std::string& where);
void draw(const PanelContext& ctx, const RefLine& s, Color color, const std::string& where);

// ---- legend (svg_legend.cpp) ----
struct LegendEntry {
  const Series* series;
  Color color;
  std::string text;
};

const std::string& legend_text(const Series& s);
void draw_legend(SvgWriter& w, const std::vector<LegendEntry>& entries, LegendPosition pos,
                 const Rect& area, const std::vector<PixelPoint>& occupancy, double fs);

// ---- argument checks (svg_figure.cpp) ----
void check_same_size(std::string_view fn, std::string_view name, std::size_t n,
                     std::size_t expected);
void check_positive(std::string_view fn, std::string_view name, double v);
void check_non_negative(std::string_view fn, std::string_view name, double v);
std::vector<double> copy(std::span<const double> s);

}  // namespace cmkf::reports::svg_detail
