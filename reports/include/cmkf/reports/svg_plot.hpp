#pragma once
/// @file svg_plot.hpp
/// Deterministic, self-contained SVG figures for the auditor reports.
///
/// The output of render() is one `<svg>` element that embeds in HTML as is (inline figure) and,
/// written to a file, is a standalone SVG for the Markdown report. It contains no scripts, no
/// style sheets, no external references (the only URL-like text is the mandatory SVG namespace
/// and internal `url(#id)` clip-path references built from the caller's figure id) and no
/// timestamps, so the same Figure gives the same bytes on any machine: every number is written
/// with fmt (fixed precision or shortest round-trip, never the locale), and coordinates are
/// rounded to 0.01 px, far coarser than any last-bit difference between libm log10/pow
/// implementations.
///
/// Data problems (NaN/Inf, non-positive values on a log axis, points outside manual limits,
/// unusable manual limits, empty panels) never throw: they are skipped and reported in
/// RenderResult::warnings. Programming errors (mismatched series lengths, invalid ids or
/// styles) throw cmkf::Error with the offending value.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace cmkf::reports {

// ---------------------------------------------------------------------------------------------
// Styles
// ---------------------------------------------------------------------------------------------

/// Axis scale.
enum class Scale { kLinear, kLog10 };

/// The Okabe-Ito colour-blind-safe palette (Okabe & Ito 2008, "Color Universal Design").
/// The enumerators are listed in the automatic cycle order, the most distinct colours first;
/// yellow is last because it is faint on white paper. For greyscale print, also vary the dash.
enum class Color : std::uint8_t {
  kBlue,           ///< #0072B2
  kVermillion,     ///< #D55E00
  kBluishGreen,    ///< #009E73
  kReddishPurple,  ///< #CC79A7
  kOrange,         ///< #E69F00
  kSkyBlue,        ///< #56B4E9
  kBlack,          ///< #000000
  kYellow,         ///< #F0E442
};

/// Number of colours in the palette (the automatic cycle wraps after this many).
inline constexpr std::size_t kPaletteSize = 8;

/// "#RRGGBB" of a palette colour.
std::string_view color_hex(Color color);

/// The colour given to the `index`-th automatically coloured series of a panel (wraps around).
Color palette_color(std::size_t index);

/// Stroke dash pattern; the dash lengths scale with the stroke width.
enum class Dash { kSolid, kDashed, kDotted, kDashDot };

/// Marker symbol.
enum class MarkerShape { kCircle, kSquare, kTriangle, kDiamond, kCross };

/// Legend placement inside the plot area. kAuto picks, among the four corners, the one that
/// covers the fewest drawn points (ties in the order top-right, top-left, bottom-right,
/// bottom-left).
enum class LegendPosition { kAuto, kTopRight, kTopLeft, kBottomRight, kBottomLeft, kNone };

/// One axis of a panel.
struct Axis {
  std::string label{};           ///< text including units, e.g. "time [s]"
  Scale scale = Scale::kLinear;  ///< linear or log10
  std::optional<double> min{};   ///< manual lower limit (data units); automatic when empty
  std::optional<double> max{};   ///< manual upper limit (data units); automatic when empty
  /// Fraction of the data range (of the log10 range on a log axis) added on each automatic side,
  /// so that extreme points are not drawn on the frame. Must be in [0, 1].
  double padding = 0.04;
};

/// Polyline series.
struct LineOptions {
  std::string legend{};          ///< legend entry; none when empty
  std::optional<Color> color{};  ///< automatic (next in the panel's cycle) when empty
  Dash dash = Dash::kSolid;
  double width = 1.5;  ///< stroke width [px]
};

/// Shaded region between a lower and an upper curve (e.g. +-3 sigma, a chi-square region, a
/// confidence funnel).
struct BandOptions {
  std::string legend{};
  /// When empty, the colour of the next automatically coloured series (a band does not advance
  /// the cycle, so "band, then its line" match without naming a colour).
  std::optional<Color> color{};
  double opacity = 0.2;  ///< fill opacity in [0, 1]
  bool outline = false;  ///< also stroke the two bounding curves
  double outline_width = 0.8;
};

/// Scatter markers.
struct MarkerOptions {
  std::string legend{};
  std::optional<Color> color{};
  MarkerShape shape = MarkerShape::kCircle;
  double size = 5.0;   ///< marker diameter [px]
  bool filled = true;  ///< filled symbol, or outline only
  double width = 1.0;  ///< outline stroke width [px] (outline and cross markers)
};

/// Vertical intervals at points (e.g. Clopper-Pearson intervals) with a marker at the estimate.
struct ErrorBarOptions {
  std::string legend{};
  std::optional<Color> color{};
  MarkerShape shape = MarkerShape::kCircle;
  double marker_size = 5.0;  ///< 0 draws no marker
  double cap_width = 6.0;    ///< total width of the end caps [px]; 0 draws no caps
  double width = 1.2;        ///< stroke width of bar and caps [px]
};

/// Stems from a baseline to each value, with a marker on top (e.g. autocorrelation by lag).
struct StemOptions {
  std::string legend{};
  std::optional<Color> color{};
  /// Value the stems start from. On a log axis a non-positive baseline means "from the bottom
  /// of the axis".
  double baseline = 0.0;
  MarkerShape shape = MarkerShape::kCircle;
  double marker_size = 4.0;  ///< 0 draws no marker
  double width = 1.2;
};

/// Horizontal or vertical reference line across the whole plot area (e.g. a chi-square bound or
/// the true value).
struct RefLineOptions {
  std::string legend{};          ///< legend entry; none when empty
  std::string label{};           ///< short text drawn next to the line; none when empty
  std::optional<Color> color{};  ///< black when empty (reference lines do not take cycle colours)
  Dash dash = Dash::kDashed;
  double width = 1.2;
  bool include_in_range = true;  ///< let the line's value widen the automatic axis range
};

// ---------------------------------------------------------------------------------------------
// Series (stored copies of the caller's data)
// ---------------------------------------------------------------------------------------------

struct LineSeries {
  std::vector<double> x{}, y{};
  LineOptions options{};
};
struct BandSeries {
  std::vector<double> x{}, lower{}, upper{};
  BandOptions options{};
};
struct MarkerSeries {
  std::vector<double> x{}, y{};
  MarkerOptions options{};
};
struct ErrorBarSeries {
  std::vector<double> x{}, y{}, lower{}, upper{};  ///< lower/upper are absolute interval ends
  ErrorBarOptions options{};
};
struct StemSeries {
  std::vector<double> x{}, y{};
  StemOptions options{};
};
struct RefLine {
  bool horizontal = true;  ///< y = value when true, x = value otherwise
  double value = 0.0;
  RefLineOptions options{};
};
using Series =
    std::variant<LineSeries, BandSeries, MarkerSeries, ErrorBarSeries, StemSeries, RefLine>;

// ---------------------------------------------------------------------------------------------
// Figure model
// ---------------------------------------------------------------------------------------------

/// One panel: two axes, a title and series drawn in the order they were added (later on top).
/// The add_* functions copy the data and throw cmkf::Error when the lengths differ
/// or a style value is out of range; the values themselves are checked only at render time.
class Plot {
 public:
  Plot& set_title(std::string title);
  Plot& set_x_axis(Axis axis);
  Plot& set_y_axis(Axis axis);
  Plot& set_legend(LegendPosition position);

  Plot& add_line(std::span<const double> x, std::span<const double> y, LineOptions options = {});
  Plot& add_band(std::span<const double> x, std::span<const double> lower,
                 std::span<const double> upper, BandOptions options = {});
  Plot& add_markers(std::span<const double> x, std::span<const double> y,
                    MarkerOptions options = {});
  Plot& add_errorbars(std::span<const double> x, std::span<const double> y,
                      std::span<const double> lower, std::span<const double> upper,
                      ErrorBarOptions options = {});
  Plot& add_stems(std::span<const double> x, std::span<const double> y, StemOptions options = {});
  Plot& add_hline(double y, RefLineOptions options = {});
  Plot& add_vline(double x, RefLineOptions options = {});

  const std::string& title() const { return title_; }
  const Axis& x_axis() const { return x_axis_; }
  const Axis& y_axis() const { return y_axis_; }
  Axis& x_axis() { return x_axis_; }
  Axis& y_axis() { return y_axis_; }
  LegendPosition legend() const { return legend_; }
  const std::vector<Series>& series() const { return series_; }

 private:
  std::string title_;
  Axis x_axis_;
  Axis y_axis_;
  LegendPosition legend_ = LegendPosition::kAuto;
  std::vector<Series> series_;
};

/// A figure: a small rows x cols grid of panels sharing one style, with an optional title and
/// caption. The id (pattern `[A-Za-z][A-Za-z0-9_-]*`, at most 64 characters) is the root
/// element's id and the prefix of every internal id, so several figures can be inlined in one
/// HTML page without clashes.
class Figure {
 public:
  /// @throws cmkf::Error for an invalid id or a grid outside 1..kMaxGrid per side.
  explicit Figure(std::string id, std::size_t rows = 1, std::size_t cols = 1);

  static constexpr std::size_t kMaxGrid = 4;

  Figure& set_title(std::string title);
  /// Caption text (plain, unescaped). Returned by render() for an HTML <figcaption> and, when
  /// RenderOptions::embed_caption is set, embedded as the SVG <desc>.
  Figure& set_caption(std::string caption);

  /// Panel at (row, col), row-major. @throws std::out_of_range outside the grid.
  Plot& panel(std::size_t row = 0, std::size_t col = 0);
  const Plot& panel(std::size_t row = 0, std::size_t col = 0) const;

  const std::string& id() const { return id_; }
  const std::string& title() const { return title_; }
  const std::string& caption() const { return caption_; }
  std::size_t rows() const { return rows_; }
  std::size_t cols() const { return cols_; }

 private:
  std::string id_;
  std::string title_;
  std::string caption_;
  std::size_t rows_;
  std::size_t cols_;
  std::vector<Plot> panels_;
};

// ---------------------------------------------------------------------------------------------
// Rendering
// ---------------------------------------------------------------------------------------------

/// Polyline decimation for long series (M4 aggregation, Jugel et al. 2014, "M4: a
/// visualization-oriented time series data aggregation", PVLDB 7(10)): consecutive points that
/// fall into the same pixel column keep only the first, the last, the lowest and the highest,
/// which leaves the rasterised line unchanged at that column width. Applies to lines and to
/// band edges; markers, error bars and stems are never decimated.
struct Decimation {
  bool enabled = true;     ///< default on: a 36 000-point series becomes ~4 points per column
  double column_px = 1.0;  ///< column width [px of the nominal figure size]; must be > 0
};

struct RenderOptions {
  double width = 720.0;         ///< total figure width [px]; panels share it equally
  double panel_height = 320.0;  ///< height of one row of panels [px]
  double font_size = 11.0;      ///< tick labels and legend [px]; titles are a little larger
  std::string font_family = "DejaVu Sans, Helvetica, Arial, sans-serif";
  bool grid = true;  ///< light grid lines at labelled ticks
  /// SVG <title> (the figure title, or the caption when there is no title) and <desc> (the
  /// caption, when there is a title), referenced by aria-labelledby.
  bool embed_caption = true;
  Decimation decimation;
};

/// Pixel rectangle in figure coordinates (y grows downwards, as in SVG).
struct Rect {
  double left = 0.0, top = 0.0, right = 0.0, bottom = 0.0;
};

struct RenderResult {
  std::string svg;                    ///< one <svg> element, UTF-8, no XML declaration
  std::string caption;                ///< Figure::caption() unescaped, for <figcaption>
  std::vector<std::string> warnings;  ///< everything skipped or adjusted, one line each
  std::vector<Rect> plot_areas;       ///< plot area of each panel, row-major
  std::string message;                ///< one-line summary
};

/// Renders the figure. Never throws for data problems (see the file comment).
/// @throws cmkf::Error when the options are unusable (non-positive sizes, a figure
/// too small to hold its axes) and says which value is wrong.
RenderResult render(const Figure& figure, const RenderOptions& options = {});

// ---------------------------------------------------------------------------------------------
// Building blocks (public so that they can be tested and reused by the report generator)
// ---------------------------------------------------------------------------------------------

/// Escapes text for XML character data and attribute values (XML 1.0, sections 2.4 and 3.3):
/// & < > " ' become entity references; characters XML 1.0 forbids (C0 controls other than tab,
/// LF, CR) and invalid UTF-8 sequences become U+FFFD, so the output is always well-formed.
std::string xml_escape(std::string_view text);

/// One axis tick. Labelled ticks and major ticks carry a grid line.
struct Tick {
  double value = 0.0;   ///< data units
  std::string label{};  ///< empty for unlabelled minor ticks
  bool major = true;    ///< major ticks get longer tick marks
};

/// Linear ticks on [lo, hi] at multiples of the smallest 1-2-5 x 10^k step that gives at most
/// `max_ticks` ticks (Heckbert 1990, "Nice numbers for graph labels", Graphics Gems I) — or,
/// if that step leaves fewer than two ticks, the next smaller one. Values are the doubles
/// nearest to the exact decimals (0.6, not 0.6000000000000001). Labels share one format:
/// fixed with as many decimals as the step needs ("0.0", "0.2"), or, when the largest
/// magnitude is >= 1e5 or < 1e-3, a common power of ten ("0.5×10⁻⁶"); negative numbers use
/// U+2212 MINUS SIGN.
/// @throws cmkf::Error unless lo < hi are finite and max_ticks >= 2.
std::vector<Tick> linear_ticks(double lo, double hi, int max_ticks);

/// Log10 ticks on [lo, hi]: labels at 1, 2 and 5 x 10^k when that gives between 2 and
/// `max_labels` labels (unlabelled minors at 3, 4, 6..9); otherwise labels at decades (every
/// n-th decade when there are more than max_labels, unlabelled minors at 2..9 only when there
/// are at most max_labels decades); when fewer than two decades lie inside, linear ticks.
/// Labels are plain decimals ("0.01", "20") when every label lies in [1e-3, 1e5), otherwise
/// powers of ten ("10⁻⁶", "2×10⁻⁶").
/// @throws cmkf::Error unless 0 < lo < hi are finite and max_labels >= 2.
std::vector<Tick> log10_ticks(double lo, double hi, int max_labels);

/// Maps data values on one axis to pixel coordinates: v = lo goes exactly to pixel_lo and
/// v = hi exactly to pixel_hi (pixel_lo > pixel_hi is allowed, e.g. for a y axis).
class AxisMap {
 public:
  /// @throws cmkf::Error unless lo < hi are finite (and positive on a log axis) and
  /// the pixel ends are finite and different.
  AxisMap(Scale scale, double lo, double hi, double pixel_lo, double pixel_hi);

  /// Pixel coordinate of v, or nothing when v is NaN/Inf or non-positive on a log axis.
  /// Values far outside the range are clamped to kMaxFraction axis lengths from the ends, which
  /// keeps every coordinate finite and moves a clipped line's visible part by less than
  /// 1/kMaxFraction of the axis.
  std::optional<double> to_pixel(double v) const;

  /// Position of v along the axis (0 at lo, 1 at hi), unclamped; NaN when not mappable.
  double fraction(double v) const;

  static constexpr double kMaxFraction = 1e6;

 private:
  Scale scale_;
  double flo_, fhi_;  // lo and hi after the scale transform
  double pixel_lo_, pixel_hi_;
};

struct PixelPoint {
  double x = 0.0, y = 0.0;
};

/// Indices (ascending, unique) kept by M4 decimation of a polyline: each run of consecutive
/// points with the same floor(x / column_px) keeps its first, last, lowest-y and highest-y point
/// (the first occurrence on ties). See Decimation.
/// @throws cmkf::Error unless column_px is finite and > 0.
std::vector<std::size_t> decimate_m4(std::span<const PixelPoint> points, double column_px);

}  // namespace cmkf::reports
