#include "cmkf/reports/svg_plot.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <iterator>
#include <limits>
#include <stdexcept>
#include <type_traits>
#include <utility>

namespace cmkf::reports {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Relative width below which a range counts as a single value: the tick arithmetic needs
// lo / step to stay far below 2^53, and a plot of a relative variation of 1e-12 carries no
// information anyway.
constexpr double kRelativeWidthFloor = 1e-12;

// Tolerance, in steps (or in relative value for log ticks), for a tick that lands on a range end
// after rounding: such a tick is kept, and it maps less than 1e-9 axis lengths off the end.
constexpr double kTickTolerance = 1e-9;

// Average advance of a sans-serif glyph relative to the font size, used to estimate text
// widths for the layout (there is no font engine; 0.6 errs on the wide side for digits).
constexpr double kGlyphAdvance = 0.6;

// Coordinates are written with 0.01 px resolution: 1/72000 of a 720 px figure, far below what
// a screen or a 1200 dpi printer resolves, and it keeps the files small.
constexpr int kCoordDecimals = 2;
constexpr int kStyleDecimals = 3;

// ------------------------------------------------------------------------------------------
// Numbers and text
// ------------------------------------------------------------------------------------------

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

// Exact powers of ten up to 1e22 are representable, so dividing an exact integer by one of them
// gives the double nearest to the decimal (IEEE division is correctly rounded).
double pow10_exact(int k) {
  static constexpr std::array<double, 23> kPow = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                  1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                                  1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  if (k >= 0 && k <= 22) return kPow[static_cast<std::size_t>(k)];
  return std::pow(10.0, k);
}

// The double nearest to mantissa * 10^exponent (exactly so while |mantissa| < 2^53 and the
// power is exact).
double decimal_value(long long mantissa, int exponent) {
  const auto m = static_cast<double>(mantissa);
  if (exponent >= 0) return m * pow10_exact(exponent);
  if (exponent >= -22) return m / pow10_exact(-exponent);
  return m * std::pow(10.0, exponent);
}

int decimal_digits(long long v) {
  int d = 1;
  for (v = v < 0 ? -v : v; v >= 10; v /= 10) ++d;
  return d;
}

// Fixed notation with trailing zeros removed; "-0" becomes "0". Non-finite values never reach
// here in normal operation; the counter lets render() report it if they ever do.
void put_num(std::string& out, double v, int decimals, std::size_t* nonfinite) {
  if (!std::isfinite(v)) {
    if (nonfinite != nullptr) ++*nonfinite;
    out += '0';
    return;
  }
  std::string s = fmt::format("{:.{}f}", v, decimals);
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  if (s == "-0") s = "0";
  out += s;
}

std::string num_str(double v, int decimals = kStyleDecimals) {
  std::string s;
  put_num(s, v, decimals, nullptr);
  return s;
}

// U+2212 MINUS SIGN instead of the hyphen, as in typeset numbers.
std::string typographic_minus(std::string s) {
  if (!s.empty() && s.front() == '-') s.replace(0, 1, "\u2212");
  return s;
}

std::string superscript(int k) {
  static constexpr std::array<const char*, 10> kDigits = {"\u2070", "\u00b9", "\u00b2", "\u00b3",
                                                          "\u2074", "\u2075", "\u2076", "\u2077",
                                                          "\u2078", "\u2079"};
  std::string s = k < 0 ? "\u207b" : "";
  for (const char c : std::to_string(k < 0 ? -static_cast<long long>(k) : k)) {
    s += kDigits[static_cast<std::size_t>(c - '0')];
  }
  return s;
}

std::size_t codepoints(std::string_view s) {
  std::size_t n = 0;
  for (const char c : s) {
    if ((static_cast<unsigned char>(c) & 0xC0U) != 0x80U) ++n;
  }
  return n;
}

double text_width(std::string_view s, double font_size) {
  return static_cast<double>(codepoints(s)) * kGlyphAdvance * font_size;
}

double ceil_half(double v) { return std::ceil(v * 2.0) / 2.0; }

std::string fmt_value(double v) { return fmt::format("{}", v); }

// ------------------------------------------------------------------------------------------
// Geometry
// ------------------------------------------------------------------------------------------

bool inside(const PixelPoint& p, const Rect& r) {
  constexpr double kEps = 1e-6;  // px; absorbs rounding of points that sit on the frame
  return p.x >= r.left - kEps && p.x <= r.right + kEps && p.y >= r.top - kEps &&
         p.y <= r.bottom + kEps;
}

// Liang & Barsky (1984), "A new concept and method for line clipping", ACM TOG 3(1).
// Returns the parameters [t0, t1] of the visible part of a + t (b - a), or nothing.
std::optional<std::pair<double, double>> clip_segment(const PixelPoint& a, const PixelPoint& b,
                                                      const Rect& r) {
  const double dx = b.x - a.x;
  const double dy = b.y - a.y;
  const std::array<double, 4> p = {-dx, dx, -dy, dy};
  const std::array<double, 4> q = {a.x - r.left, r.right - a.x, a.y - r.top, r.bottom - a.y};
  double t0 = 0.0;
  double t1 = 1.0;
  for (std::size_t k = 0; k < 4; ++k) {
    if (p[k] == 0.0) {
      if (q[k] < 0.0) return std::nullopt;
      continue;
    }
    const double t = q[k] / p[k];
    if (p[k] < 0.0) {
      if (t > t1) return std::nullopt;
      t0 = std::max(t0, t);
    } else {
      if (t < t0) return std::nullopt;
      t1 = std::min(t1, t);
    }
  }
  return std::make_pair(t0, t1);
}

PixelPoint along(const PixelPoint& a, const PixelPoint& b, double t) {
  if (t == 0.0) return a;
  if (t == 1.0) return b;
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
}

// Splits a polyline into the pieces visible inside r.
std::vector<std::vector<PixelPoint>> clip_polyline(const std::vector<PixelPoint>& pts,
                                                   const Rect& r) {
  std::vector<std::vector<PixelPoint>> out;
  std::vector<PixelPoint> cur;
  bool open = false;  // cur ends at an unclipped vertex that the next segment starts from
  for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
    const auto t = clip_segment(pts[i], pts[i + 1], r);
    if (!t) {
      if (cur.size() >= 2) out.push_back(std::move(cur));
      cur.clear();
      open = false;
      continue;
    }
    if (!(open && t->first == 0.0)) {
      if (cur.size() >= 2) out.push_back(std::move(cur));
      cur.clear();
      cur.push_back(along(pts[i], pts[i + 1], t->first));
    }
    cur.push_back(along(pts[i], pts[i + 1], t->second));
    open = t->second == 1.0;
    if (!open) {
      if (cur.size() >= 2) out.push_back(std::move(cur));
      cur.clear();
    }
  }
  if (cur.size() >= 2) out.push_back(std::move(cur));
  return out;
}

// Sutherland & Hodgman (1974), "Reentrant polygon clipping", CACM 17(1): clipping against the
// four half-planes of the (convex) plot rectangle in turn.
std::vector<PixelPoint> clip_polygon(std::vector<PixelPoint> poly, const Rect& r) {
  struct Edge {
    bool vertical;  // the boundary is x = c (true) or y = c
    double c;
    bool keep_greater;
  };
  const std::array<Edge, 4> edges = {Edge{true, r.left, true}, Edge{true, r.right, false},
                                     Edge{false, r.top, true}, Edge{false, r.bottom, false}};
  for (const Edge& e : edges) {
    if (poly.empty()) break;
    auto coord = [&](const PixelPoint& p) { return e.vertical ? p.x : p.y; };
    auto in = [&](const PixelPoint& p) {
      return e.keep_greater ? coord(p) >= e.c : coord(p) <= e.c;
    };
    auto cross = [&](const PixelPoint& a, const PixelPoint& b) {
      const double t = (e.c - coord(a)) / (coord(b) - coord(a));
      PixelPoint p = along(a, b, t);
      (e.vertical ? p.x : p.y) = e.c;  // exactly on the boundary
      return p;
    };
    std::vector<PixelPoint> next;
    next.reserve(poly.size() + 4);
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const PixelPoint& cur = poly[i];
      const PixelPoint& prev = poly[(i + poly.size() - 1) % poly.size()];
      if (in(cur)) {
        if (!in(prev)) next.push_back(cross(prev, cur));
        next.push_back(cur);
      } else if (in(prev)) {
        next.push_back(cross(prev, cur));
      }
    }
    poly = std::move(next);
  }
  return poly;
}

// ------------------------------------------------------------------------------------------
// SVG writing
// ------------------------------------------------------------------------------------------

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

std::string dash_array(Dash dash, double width) {
  const double w = std::max(width, 1.0);
  switch (dash) {
    case Dash::kSolid:
      return {};
    case Dash::kDashed:
      return num_str(4.0 * w) + " " + num_str(2.5 * w);
    case Dash::kDotted:
      return num_str(1.0 * w) + " " + num_str(1.5 * w);
    case Dash::kDashDot:
      return num_str(4.0 * w) + " " + num_str(2.0 * w) + " " + num_str(1.0 * w) + " " +
             num_str(2.0 * w);
  }
  return {};
}

void stroke_attrs(SvgWriter& w, Color color, double width, Dash dash) {
  w.attr("stroke", color_hex(color)).attr("stroke-width", width, kStyleDecimals);
  const std::string d = dash_array(dash, width);
  if (!d.empty()) w.attr("stroke-dasharray", d);
}

// Appends one marker as a subpath, so that all markers of a series form one <path>.
void marker_path(SvgWriter& w, MarkerShape shape, const PixelPoint& c, double size) {
  const double r = 0.5 * size;
  switch (shape) {
    case MarkerShape::kCircle:
      w.raw("M").pt({c.x - r, c.y}).raw("a").num(r).raw(",").num(r).raw(" 0 1,0 ").num(2 * r);
      w.raw(",0a").num(r).raw(",").num(r).raw(" 0 1,0 ").num(-2 * r).raw(",0Z");
      return;
    case MarkerShape::kSquare: {
      const double h = 0.886 * r;  // same area as the circle: side r sqrt(pi)
      w.raw("M").pt({c.x - h, c.y - h}).raw("h").num(2 * h).raw("v").num(2 * h);
      w.raw("h").num(-2 * h).raw("Z");
      return;
    }
    case MarkerShape::kTriangle: {
      const double R = 1.3 * r;
      w.raw("M").pt({c.x, c.y - R}).raw("L").pt({c.x + 0.866 * R, c.y + 0.5 * R});
      w.raw("L").pt({c.x - 0.866 * R, c.y + 0.5 * R}).raw("Z");
      return;
    }
    case MarkerShape::kDiamond: {
      const double R = 1.25 * r;
      w.raw("M").pt({c.x, c.y - R}).raw("L").pt({c.x + R, c.y}).raw("L").pt({c.x, c.y + R});
      w.raw("L").pt({c.x - R, c.y}).raw("Z");
      return;
    }
    case MarkerShape::kCross: {
      const double R = 0.8 * r;
      w.raw("M").pt({c.x - R, c.y - R}).raw("L").pt({c.x + R, c.y + R});
      w.raw("M").pt({c.x - R, c.y + R}).raw("L").pt({c.x + R, c.y - R});
      return;
    }
  }
}

void marker_style(SvgWriter& w, MarkerShape shape, Color color, bool filled, double width) {
  if (filled && shape != MarkerShape::kCross) {
    w.attr("fill", color_hex(color)).attr("stroke", "none");
  } else {
    w.attr("fill", "none").attr("stroke", color_hex(color));
    w.attr("stroke-width", width, kStyleDecimals);
  }
}

// ------------------------------------------------------------------------------------------
// Axis ranges
// ------------------------------------------------------------------------------------------

bool usable(double v, Scale s) { return std::isfinite(v) && (s == Scale::kLinear || v > 0.0); }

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

void collect(const LineSeries& s, Extents& e) {
  for (std::size_t i = 0; i < s.x.size(); ++i) e.add_xy(s.x[i], s.y[i]);
}
void collect(const BandSeries& s, Extents& e) {
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (usable(s.x[i], e.xs) && usable(s.lower[i], e.ys) && usable(s.upper[i], e.ys)) {
      e.add_xy(s.x[i], s.lower[i]);
      e.add_y(s.upper[i]);
    }
  }
}
void collect(const MarkerSeries& s, Extents& e) {
  for (std::size_t i = 0; i < s.x.size(); ++i) e.add_xy(s.x[i], s.y[i]);
}
void collect(const ErrorBarSeries& s, Extents& e) {
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (!usable(s.x[i], e.xs)) continue;
    e.add_x(s.x[i]);
    e.add_y(s.y[i]);
    e.add_y(s.lower[i]);
    e.add_y(s.upper[i]);
  }
}
void collect(const StemSeries& s, Extents& e) {
  bool any = false;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    if (usable(s.x[i], e.xs) && usable(s.y[i], e.ys)) {
      e.add_xy(s.x[i], s.y[i]);
      any = true;
    }
  }
  if (any) e.add_y(s.options.baseline);  // stems start there, so it must be visible
}
void collect(const RefLine& s, Extents& e) {
  if (!s.options.include_in_range) return;
  if (s.horizontal) {
    e.add_y(s.value);
  } else {
    e.add_x(s.value);
  }
}

struct ResolvedAxis {
  Scale scale = Scale::kLinear;
  double lo = 0.0, hi = 1.0;
  std::vector<Tick> ticks;
};

// Range of one axis: the data extent padded on its automatic sides (in log10 space on a log
// axis), replaced by the manual limits where they are usable.
ResolvedAxis resolve_range(const Axis& axis, const Extent& e, const std::string& where,
                           std::string_view name, std::vector<std::string>& warnings) {
  const bool log = axis.scale == Scale::kLog10;
  auto fwd = [&](double v) { return log ? std::log10(v) : v; };
  auto inv = [&](double f) { return log ? std::pow(10.0, f) : f; };
  const double def_lo = log ? 1.0 : 0.0;
  const double def_hi = log ? 10.0 : 1.0;

  // Plain flags rather than std::optional: GCC 12 reports a false maybe-uninitialized here.
  bool has_mn = axis.min.has_value();
  bool has_mx = axis.max.has_value();
  const double mn = axis.min.value_or(0.0);
  const double mx = axis.max.value_or(0.0);
  auto check_limit = [&](bool& has, double lim, std::string_view which) {
    if (has && !usable(lim, axis.scale)) {
      warnings.push_back(
          fmt::format("{}: {} axis manual {} = {} ignored ({})", where, name, which, fmt_value(lim),
                      std::isfinite(lim) ? "a log axis needs positive limits" : "not finite"));
      has = false;
    }
  };
  check_limit(has_mn, mn, "min");
  check_limit(has_mx, mx, "max");
  if (has_mn && has_mx && !(mn < mx)) {
    warnings.push_back(fmt::format("{}: {} axis manual limits min = {} >= max = {} ignored", where,
                                   name, fmt_value(mn), fmt_value(mx)));
    has_mn = false;
    has_mx = false;
  }

  double flo = fwd(def_lo);
  double fhi = fwd(def_hi);
  if (e.n == 0) {
    if (!(has_mn && has_mx)) {
      warnings.push_back(
          fmt::format("{}: no plottable data for the {} axis; default range", where, name));
    }
  } else {
    flo = fwd(e.lo);
    fhi = fwd(e.hi);
    // Judged on the values themselves, on both scales: the ticks (linear ones also serve as the
    // fallback of a log axis narrower than a decade) need hi - lo well above the rounding of lo.
    if (e.hi - e.lo <= kRelativeWidthFloor * std::max(std::abs(e.lo), std::abs(e.hi))) {
      const double c = 0.5 * (flo + fhi);
      // Half a decade on a log axis; +-10 % (or +-1 around zero) on a linear one.
      const double half = log ? 0.5 : (c == 0.0 ? 1.0 : 0.1 * std::abs(c));
      flo = c - half;
      fhi = c + half;
      if (!(has_mn && has_mx)) {
        warnings.push_back(
            fmt::format("{}: all {} values equal {}; range widened", where, name, fmt_value(e.lo)));
      }
    } else {
      const double pad = axis.padding * (fhi - flo);
      flo -= pad;
      fhi += pad;
    }
  }

  ResolvedAxis r;
  r.scale = axis.scale;
  r.lo = has_mn ? mn : inv(flo);
  r.hi = has_mx ? mx : inv(fhi);
  if (!(r.lo < r.hi)) {  // a one-sided manual limit beyond all the data
    const double span = fhi - flo;
    if (has_mn) {
      r.hi = inv(fwd(r.lo) + span);
    } else {
      r.lo = inv(fwd(r.hi) - span);
    }
  }
  auto ok = [&](double a, double b) {
    if (!(usable(a, axis.scale) && usable(b, axis.scale) && a < b)) return false;
    return std::isfinite(fwd(b) - fwd(a)) && std::isfinite(b - a) &&
           b - a > kRelativeWidthFloor * std::max(std::abs(a), std::abs(b));
  };
  if (!ok(r.lo, r.hi)) {
    warnings.push_back(fmt::format("{}: {} axis range [{}, {}] cannot be drawn; default range",
                                   where, name, fmt_value(r.lo), fmt_value(r.hi)));
    r.lo = def_lo;
    r.hi = def_hi;
  }
  return r;
}

std::vector<Tick> make_ticks(const ResolvedAxis& a, int max_ticks) {
  std::vector<Tick> ticks = a.scale == Scale::kLog10 ? log10_ticks(a.lo, a.hi, max_ticks)
                                                     : linear_ticks(a.lo, a.hi, max_ticks);
  // Every tick must be mappable (the linear fallback of a log axis could in principle reach 0).
  std::erase_if(ticks, [&](const Tick& t) { return !usable(t.value, a.scale); });
  return ticks;
}

// The densest ticks (at most 10) whose labels keep a clear gap on an axis of `len` px: 2 em
// between label edges horizontally, 3.5 em between label centres vertically (a y axis with a
// label every line would be unreadable). If even the sparsest set is too dense, thin_labels()
// blanks the colliding labels later.
std::vector<Tick> choose_ticks(const ResolvedAxis& a, double len, double fs, bool horizontal) {
  const AxisMap m(a.scale, a.lo, a.hi, 0.0, len);
  std::vector<Tick> ticks;
  for (int max_ticks = 10; max_ticks >= 3; --max_ticks) {
    ticks = make_ticks(a, max_ticks);
    std::vector<std::pair<double, double>> spans;  // centre, half extent
    for (const Tick& t : ticks) {
      if (t.label.empty()) continue;
      spans.emplace_back(*m.to_pixel(t.value), horizontal ? 0.5 * text_width(t.label, fs) : 0.0);
    }
    std::sort(spans.begin(), spans.end());
    bool fits = true;
    for (std::size_t i = 1; i < spans.size() && fits; ++i) {
      const double gap =
          spans[i].first - spans[i - 1].first - spans[i].second - spans[i - 1].second;
      fits = gap >= (horizontal ? 2.0 : 3.5) * fs;
    }
    if (fits) break;
  }
  return ticks;
}

// ------------------------------------------------------------------------------------------
// Series drawing
// ------------------------------------------------------------------------------------------

enum class Status { kOk, kNonFinite, kNonPositive };

Status status(double v, Scale s) {
  if (!std::isfinite(v)) return Status::kNonFinite;
  if (s == Scale::kLog10 && v <= 0.0) return Status::kNonPositive;
  return Status::kOk;
}

Status worst(Status a, Status b) {
  if (a == Status::kNonFinite || b == Status::kNonFinite) return Status::kNonFinite;
  if (a == Status::kNonPositive || b == Status::kNonPositive) return Status::kNonPositive;
  return Status::kOk;
}

struct Counts {
  std::size_t nonfinite = 0, nonpositive = 0, outside = 0, isolated = 0, swapped = 0,
              floor_clamped = 0;
  void add(Status s) {
    if (s == Status::kNonFinite) ++nonfinite;
    if (s == Status::kNonPositive) ++nonpositive;
  }
};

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

void report(const PanelContext& ctx, const std::string& where, const Counts& c, std::size_t total) {
  auto warn = [&](std::size_t n, std::string_view what) {
    if (n > 0) ctx.warnings.push_back(fmt::format("{}: {} of {} {}", where, n, total, what));
  };
  warn(c.nonfinite, "points skipped (NaN or Inf)");
  warn(c.nonpositive, "points skipped (value <= 0 on a log axis)");
  warn(c.outside, "points outside the axis limits (clipped)");
  warn(c.isolated, "points isolated between gaps, not drawn as a line");
  warn(c.swapped, "intervals with lower > upper (ends swapped)");
  warn(c.floor_clamped, "intervals reaching 0 or below on a log axis (drawn to the axis bottom)");
}

// Records the drawn polyline, subdivided so that long segments also count as covering the
// pixels between their ends.
void occupy(std::vector<PixelPoint>& occ, const std::vector<PixelPoint>& pts) {
  constexpr double kStep = 8.0;  // px
  for (std::size_t i = 0; i < pts.size(); ++i) {
    occ.push_back(pts[i]);
    if (i + 1 == pts.size()) break;
    const double len = std::hypot(pts[i + 1].x - pts[i].x, pts[i + 1].y - pts[i].y);
    const auto n = static_cast<int>(std::min(len / kStep, 1000.0));
    for (int k = 1; k < n; ++k)
      occ.push_back(along(pts[i], pts[i + 1], k / static_cast<double>(n)));
  }
}

PixelPoint map_point(const PanelContext& ctx, double x, double y) {
  return {*ctx.xm.to_pixel(x), *ctx.ym.to_pixel(y)};
}

std::vector<PixelPoint> decimate(const PanelContext& ctx, std::vector<PixelPoint> run) {
  if (!ctx.opt.decimation.enabled || run.size() <= 4) return run;
  const std::vector<std::size_t> keep = decimate_m4(run, ctx.opt.decimation.column_px);
  std::vector<PixelPoint> out;
  out.reserve(keep.size());
  for (const std::size_t i : keep) out.push_back(run[i]);
  return out;
}

void draw_polylines(const PanelContext& ctx, const std::vector<std::vector<PixelPoint>>& runs) {
  for (const auto& run : runs) {
    for (const auto& piece : clip_polyline(run, ctx.area)) {
      ctx.w.raw("<polyline points=\"");
      ctx.w.points(piece);
      ctx.w.raw("\"/>\n");
      occupy(ctx.occupancy, piece);
    }
  }
}

void draw(const PanelContext& ctx, const LineSeries& s, Color color, const std::string& where) {
  Counts c;
  std::vector<std::vector<PixelPoint>> runs;
  std::vector<PixelPoint> cur;
  auto flush = [&] {
    if (cur.size() == 1) ++c.isolated;
    if (cur.size() >= 2) runs.push_back(decimate(ctx, std::move(cur)));
    cur.clear();
  };
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const Status st = worst(status(s.x[i], ctx.xs), status(s.y[i], ctx.ys));
    if (st != Status::kOk) {
      c.add(st);
      flush();
      continue;
    }
    const PixelPoint p = map_point(ctx, s.x[i], s.y[i]);
    if (!inside(p, ctx.area)) ++c.outside;
    cur.push_back(p);
  }
  flush();
  report(ctx, where, c, s.x.size());
  if (runs.empty()) return;
  ctx.w.raw("<g fill=\"none\"");
  stroke_attrs(ctx.w, color, s.options.width, s.options.dash);
  ctx.w.raw(" stroke-linejoin=\"round\">\n");
  draw_polylines(ctx, runs);
  ctx.w.raw("</g>\n");
}

void draw(const PanelContext& ctx, const BandSeries& s, Color color, const std::string& where) {
  Counts c;
  std::vector<std::pair<std::vector<PixelPoint>, std::vector<PixelPoint>>> segs;
  std::vector<PixelPoint> up;
  std::vector<PixelPoint> lo;
  auto flush = [&] {
    if (up.size() == 1) ++c.isolated;
    if (up.size() >= 2)
      segs.emplace_back(decimate(ctx, std::move(up)), decimate(ctx, std::move(lo)));
    up.clear();
    lo.clear();
  };
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const Status st = worst(status(s.x[i], ctx.xs),
                            worst(status(s.lower[i], ctx.ys), status(s.upper[i], ctx.ys)));
    if (st != Status::kOk) {
      c.add(st);
      flush();
      continue;
    }
    up.push_back(map_point(ctx, s.x[i], s.upper[i]));
    lo.push_back(map_point(ctx, s.x[i], s.lower[i]));
    if (!inside(up.back(), ctx.area) || !inside(lo.back(), ctx.area)) ++c.outside;
  }
  flush();
  report(ctx, where, c, s.x.size());
  if (segs.empty()) return;
  ctx.w.raw("<g").attr("fill", color_hex(color));
  ctx.w.attr("fill-opacity", s.options.opacity, kStyleDecimals).raw(" stroke=\"none\">\n");
  for (const auto& [u, l] : segs) {
    std::vector<PixelPoint> poly = u;
    poly.insert(poly.end(), l.rbegin(), l.rend());
    poly = clip_polygon(std::move(poly), ctx.area);
    if (poly.size() < 3) continue;
    ctx.w.raw("<polygon points=\"");
    ctx.w.points(poly);
    ctx.w.raw("\"/>\n");
  }
  ctx.w.raw("</g>\n");
  std::vector<std::vector<PixelPoint>> edges;
  for (const auto& [u, l] : segs) {
    edges.push_back(u);
    edges.push_back(l);
  }
  if (s.options.outline) {
    ctx.w.raw("<g fill=\"none\"");
    stroke_attrs(ctx.w, color, s.options.outline_width, Dash::kSolid);
    ctx.w.raw(">\n");
    draw_polylines(ctx, edges);
    ctx.w.raw("</g>\n");
  } else {
    for (const auto& e : edges) {
      for (const auto& piece : clip_polyline(e, ctx.area)) occupy(ctx.occupancy, piece);
    }
  }
}

void draw(const PanelContext& ctx, const MarkerSeries& s, Color color, const std::string& where) {
  Counts c;
  SvgWriter d;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const Status st = worst(status(s.x[i], ctx.xs), status(s.y[i], ctx.ys));
    if (st != Status::kOk) {
      c.add(st);
      continue;
    }
    const PixelPoint p = map_point(ctx, s.x[i], s.y[i]);
    if (!inside(p, ctx.area)) {
      ++c.outside;
      continue;
    }
    marker_path(d, s.options.shape, p, s.options.size);
    ctx.occupancy.push_back(p);
  }
  report(ctx, where, c, s.x.size());
  if (d.out.empty()) return;
  ctx.w.raw("<path");
  marker_style(ctx.w, s.options.shape, color, s.options.filled, s.options.width);
  ctx.w.raw(" d=\"").append(d).raw("\"/>\n");
}

// Vertical segment at pixel x from y0 to y1 (either order), limited to the plot area.
std::optional<std::pair<double, double>> clip_vertical(double y0, double y1, const Rect& r) {
  const double a = std::max(std::min(y0, y1), r.top);
  const double b = std::min(std::max(y0, y1), r.bottom);
  if (a > b) return std::nullopt;
  return std::make_pair(a, b);
}

void draw(const PanelContext& ctx, const ErrorBarSeries& s, Color color, const std::string& where) {
  Counts c;
  SvgWriter bars;
  SvgWriter marks;
  const double bottom_px = ctx.area.bottom;
  const double half_cap = 0.5 * s.options.cap_width;
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    double lower = s.lower[i];
    double upper = s.upper[i];
    const Status sx = status(s.x[i], ctx.xs);
    if (sx != Status::kOk || !std::isfinite(lower) || !std::isfinite(upper) ||
        !std::isfinite(s.y[i])) {
      c.add(sx == Status::kOk ? Status::kNonFinite : sx);
      continue;
    }
    if (lower > upper) {
      std::swap(lower, upper);
      ++c.swapped;
    }
    if (ctx.ys == Scale::kLog10 && upper <= 0.0) {
      ++c.nonpositive;
      continue;
    }
    const double px = *ctx.xm.to_pixel(s.x[i]);
    if (px < ctx.area.left - 1e-6 || px > ctx.area.right + 1e-6) {
      ++c.outside;
      continue;
    }
    const bool floor_lower = ctx.ys == Scale::kLog10 && lower <= 0.0;
    if (floor_lower) ++c.floor_clamped;
    const double ylo = floor_lower ? bottom_px : *ctx.ym.to_pixel(lower);
    const double yup = *ctx.ym.to_pixel(upper);
    const auto seg = clip_vertical(ylo, yup, ctx.area);
    // The estimate can be 0 on a log axis (no detections) while its interval is drawable.
    const auto py = ctx.ym.to_pixel(s.y[i]);
    const bool marker_in = py && inside({px, *py}, ctx.area);
    auto count_marker = [&] { py ? ++c.outside : ++c.nonpositive; };
    if (!seg && !marker_in) {
      count_marker();
      continue;
    }
    if (seg) {
      bars.raw("M").pt({px, seg->first}).raw("V").num(seg->second);
      occupy(ctx.occupancy, {{px, seg->first}, {px, seg->second}});
      if (half_cap > 0.0) {
        for (const double ye : {ylo, yup}) {
          if (ye >= ctx.area.top - 1e-6 && ye <= ctx.area.bottom + 1e-6 &&
              !(floor_lower && ye == ylo)) {
            bars.raw("M").pt({px - half_cap, ye}).raw("h").num(2 * half_cap);
          }
        }
      }
    }
    if (marker_in && s.options.marker_size > 0.0) {
      marker_path(marks, s.options.shape, {px, *py}, s.options.marker_size);
      ctx.occupancy.push_back({px, *py});
    } else if (!marker_in) {
      count_marker();
    }
  }
  report(ctx, where, c, s.x.size());
  if (!bars.out.empty()) {
    ctx.w.raw("<path fill=\"none\"");
    stroke_attrs(ctx.w, color, s.options.width, Dash::kSolid);
    ctx.w.raw(" d=\"").append(bars).raw("\"/>\n");
  }
  if (!marks.out.empty()) {
    ctx.w.raw("<path");
    marker_style(ctx.w, s.options.shape, color, true, s.options.width);
    ctx.w.raw(" d=\"").append(marks).raw("\"/>\n");
  }
}

void draw(const PanelContext& ctx, const StemSeries& s, Color color, const std::string& where) {
  Counts c;
  SvgWriter stems;
  SvgWriter marks;
  const double base_px = (ctx.ys == Scale::kLog10 && s.options.baseline <= 0.0)
                             ? ctx.area.bottom
                             : *ctx.ym.to_pixel(s.options.baseline);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const Status st = worst(status(s.x[i], ctx.xs), status(s.y[i], ctx.ys));
    if (st != Status::kOk) {
      c.add(st);
      continue;
    }
    const PixelPoint p = map_point(ctx, s.x[i], s.y[i]);
    if (p.x < ctx.area.left - 1e-6 || p.x > ctx.area.right + 1e-6) {
      ++c.outside;
      continue;
    }
    const auto seg = clip_vertical(base_px, p.y, ctx.area);
    if (seg) {
      stems.raw("M").pt({p.x, seg->first}).raw("V").num(seg->second);
      occupy(ctx.occupancy, {{p.x, seg->first}, {p.x, seg->second}});
    }
    if (inside(p, ctx.area)) {
      if (s.options.marker_size > 0.0)
        marker_path(marks, s.options.shape, p, s.options.marker_size);
    } else {
      ++c.outside;
    }
  }
  report(ctx, where, c, s.x.size());
  if (!stems.out.empty()) {
    ctx.w.raw("<path fill=\"none\"");
    stroke_attrs(ctx.w, color, s.options.width, Dash::kSolid);
    ctx.w.raw(" d=\"").append(stems).raw("\"/>\n");
  }
  if (!marks.out.empty()) {
    ctx.w.raw("<path");
    marker_style(ctx.w, s.options.shape, color, true, s.options.width);
    ctx.w.raw(" d=\"").append(marks).raw("\"/>\n");
  }
}

void draw(const PanelContext& ctx, const RefLine& s, Color color, const std::string& where) {
  const Scale sc = s.horizontal ? ctx.ys : ctx.xs;
  const char* axis_name = s.horizontal ? "y" : "x";
  if (status(s.value, sc) != Status::kOk) {
    ctx.warnings.push_back(
        fmt::format("{}: {} = {} skipped ({})", where, axis_name, fmt_value(s.value),
                    std::isfinite(s.value) ? "value <= 0 on a log axis" : "NaN or Inf"));
    return;
  }
  const double p = s.horizontal ? *ctx.ym.to_pixel(s.value) : *ctx.xm.to_pixel(s.value);
  const double lo = s.horizontal ? ctx.area.top : ctx.area.left;
  const double hi = s.horizontal ? ctx.area.bottom : ctx.area.right;
  if (p < lo - 1e-6 || p > hi + 1e-6) {
    ctx.warnings.push_back(fmt::format("{}: {} = {} lies outside the axis limits (not drawn)",
                                       where, axis_name, fmt_value(s.value)));
    return;
  }
  ctx.w.raw("<path fill=\"none\"");
  stroke_attrs(ctx.w, color, s.options.width, s.options.dash);
  ctx.w.raw(" d=\"M");
  std::vector<PixelPoint> line;
  if (s.horizontal) {
    line = {{ctx.area.left, p}, {ctx.area.right, p}};
    ctx.w.pt(line[0]).raw("H").num(ctx.area.right);
  } else {
    line = {{p, ctx.area.top}, {p, ctx.area.bottom}};
    ctx.w.pt(line[0]).raw("V").num(ctx.area.bottom);
  }
  ctx.w.raw("\"/>\n");
  occupy(ctx.occupancy, line);
  if (!s.options.label.empty()) {
    const double fs = 0.9 * ctx.opt.font_size;
    ctx.w.raw("<text").attr("fill", color_hex(color));
    if (s.horizontal) {
      ctx.w.attr("x", ctx.area.right - 4.0).attr("y", p - 3.0).attr("text-anchor", "end");
    } else {
      ctx.w.attr("x", p + 3.0).attr("y", ctx.area.top + fs + 2.0);
    }
    ctx.w.attr("font-size", fs, kStyleDecimals).raw(">").text(s.options.label).raw("</text>\n");
  }
}

// ------------------------------------------------------------------------------------------
// Legend
// ------------------------------------------------------------------------------------------

struct LegendEntry {
  const Series* series;
  Color color;
  std::string text;
};

const std::string& legend_text(const Series& s) {
  return std::visit([](const auto& v) -> const std::string& { return v.options.legend; }, s);
}

void draw_legend_sample(SvgWriter& w, const LegendEntry& e, double x0, double cy) {
  constexpr double kLen = 24.0;
  const Series& s = *e.series;
  auto vertical_mark = [&](MarkerShape shape, double marker, double width, bool caps) {
    w.raw("<path fill=\"none\"");
    stroke_attrs(w, e.color, width, Dash::kSolid);
    w.raw(" d=\"M").pt({x0 + kLen / 2, cy - 6}).raw("V").num(cy + 6);
    if (caps) {
      w.raw("M").pt({x0 + kLen / 2 - 3, cy - 6}).raw("h6");
      w.raw("M").pt({x0 + kLen / 2 - 3, cy + 6}).raw("h6");
    }
    w.raw("\"/>\n");
    if (marker > 0.0) {
      w.raw("<path");
      marker_style(w, shape, e.color, true, width);
      w.raw(" d=\"");
      marker_path(w, shape, {x0 + kLen / 2, caps ? cy : cy - 6}, marker);
      w.raw("\"/>\n");
    }
  };
  if (const auto* l = std::get_if<LineSeries>(&s)) {
    w.raw("<path fill=\"none\"");
    stroke_attrs(w, e.color, l->options.width, l->options.dash);
    w.raw(" d=\"M").pt({x0, cy}).raw("h").num(kLen).raw("\"/>\n");
  } else if (const auto* b = std::get_if<BandSeries>(&s)) {
    w.raw("<rect").attr("x", x0).attr("y", cy - 5).attr("width", kLen).attr("height", 10.0);
    w.attr("fill", color_hex(e.color)).attr("fill-opacity", b->options.opacity, kStyleDecimals);
    w.raw("/>\n");
  } else if (const auto* m = std::get_if<MarkerSeries>(&s)) {
    w.raw("<path");
    marker_style(w, m->options.shape, e.color, m->options.filled, m->options.width);
    w.raw(" d=\"");
    marker_path(w, m->options.shape, {x0 + kLen / 2, cy}, m->options.size);
    w.raw("\"/>\n");
  } else if (const auto* eb = std::get_if<ErrorBarSeries>(&s)) {
    vertical_mark(eb->options.shape, eb->options.marker_size, eb->options.width, true);
  } else if (const auto* st = std::get_if<StemSeries>(&s)) {
    vertical_mark(st->options.shape, st->options.marker_size, st->options.width, false);
  } else if (const auto* r = std::get_if<RefLine>(&s)) {
    w.raw("<path fill=\"none\"");
    stroke_attrs(w, e.color, r->options.width, r->options.dash);
    if (r->horizontal) {
      w.raw(" d=\"M").pt({x0, cy}).raw("h").num(kLen).raw("\"/>\n");
    } else {
      w.raw(" d=\"M").pt({x0 + kLen / 2, cy - 6}).raw("V").num(cy + 6).raw("\"/>\n");
    }
  }
}

void draw_legend(SvgWriter& w, const std::vector<LegendEntry>& entries, LegendPosition pos,
                 const Rect& area, const std::vector<PixelPoint>& occupancy, double fs) {
  if (entries.empty() || pos == LegendPosition::kNone) return;
  const double row = fs + 6.0;
  double text_w = 0.0;
  for (const auto& e : entries) text_w = std::max(text_w, text_width(e.text, fs));
  const double bw = ceil_half(8.0 + 24.0 + 6.0 + text_w + 8.0);
  const double bh = ceil_half(8.0 + static_cast<double>(entries.size()) * row);
  constexpr double kInset = 6.0;
  const std::array<std::pair<LegendPosition, PixelPoint>, 4> corners = {{
      {LegendPosition::kTopRight, {area.right - kInset - bw, area.top + kInset}},
      {LegendPosition::kTopLeft, {area.left + kInset, area.top + kInset}},
      {LegendPosition::kBottomRight, {area.right - kInset - bw, area.bottom - kInset - bh}},
      {LegendPosition::kBottomLeft, {area.left + kInset, area.bottom - kInset - bh}},
  }};
  PixelPoint origin = corners[0].second;
  if (pos == LegendPosition::kAuto) {
    std::size_t best = std::numeric_limits<std::size_t>::max();
    for (const auto& [p, o] : corners) {
      const Rect box{o.x, o.y, o.x + bw, o.y + bh};
      const auto n = static_cast<std::size_t>(std::count_if(
          occupancy.begin(), occupancy.end(), [&](const PixelPoint& q) { return inside(q, box); }));
      if (n < best) {
        best = n;
        origin = o;
      }
    }
  } else {
    for (const auto& [p, o] : corners) {
      if (p == pos) origin = o;
    }
  }
  w.raw("<g>\n<rect").attr("x", origin.x).attr("y", origin.y).attr("width", bw).attr("height", bh);
  w.raw(" fill=\"#ffffff\" fill-opacity=\"0.85\" stroke=\"#999999\" stroke-width=\"0.6\"/>\n");
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const double cy = origin.y + 4.0 + (static_cast<double>(i) + 0.5) * row;
    draw_legend_sample(w, entries[i], origin.x + 8.0, cy);
    w.raw("<text").attr("x", origin.x + 8.0 + 24.0 + 6.0).attr("y", cy + 0.35 * fs);
    w.raw(">").text(entries[i].text).raw("</text>\n");
  }
  w.raw("</g>\n");
}

// ------------------------------------------------------------------------------------------
// Ticks and labels
// ------------------------------------------------------------------------------------------

// Blanks labels that would overlap an already kept one (estimated extents along the axis).
// Major ticks are placed first, so a decade label is never lost to a 2 or 5 label.
void thin_labels(std::vector<Tick>& ticks, const AxisMap& m, double fs, bool horizontal) {
  std::vector<std::pair<double, double>> kept;
  for (const bool majors : {true, false}) {
    for (Tick& t : ticks) {
      if (t.label.empty() || t.major != majors) continue;
      const double p = *m.to_pixel(t.value);
      const double half = horizontal ? 0.5 * text_width(t.label, fs) + 2.0 : 0.5 * fs + 1.0;
      const bool clash = std::any_of(kept.begin(), kept.end(), [&](const auto& k) {
        return p - half < k.second && p + half > k.first;
      });
      if (clash) {
        t.label.clear();
      } else {
        kept.emplace_back(p - half, p + half);
      }
    }
  }
}

struct PanelLayout {
  const Plot* plot = nullptr;
  std::size_t row = 0, col = 0;
  std::string where;
  ResolvedAxis x, y;
  std::vector<Color> colors;
  Rect area;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Palette
// ---------------------------------------------------------------------------------------------

std::string_view color_hex(Color color) {
  switch (color) {
    case Color::kBlue:
      return "#0072B2";
    case Color::kVermillion:
      return "#D55E00";
    case Color::kBluishGreen:
      return "#009E73";
    case Color::kReddishPurple:
      return "#CC79A7";
    case Color::kOrange:
      return "#E69F00";
    case Color::kSkyBlue:
      return "#56B4E9";
    case Color::kBlack:
      return "#000000";
    case Color::kYellow:
      return "#F0E442";
  }
  return "#000000";
}

Color palette_color(std::size_t index) { return static_cast<Color>(index % kPaletteSize); }

// ---------------------------------------------------------------------------------------------
// Plot and Figure
// ---------------------------------------------------------------------------------------------

namespace {

void check_same_size(std::string_view fn, std::string_view name, std::size_t n,
                     std::size_t expected) {
  if (n != expected) {
    fail(fmt::format("{}: {} has {} values but x has {}", fn, name, n, expected));
  }
}

void check_positive(std::string_view fn, std::string_view name, double v) {
  if (!(std::isfinite(v) && v > 0.0))
    fail(fmt::format("{}: {} must be finite and > 0, got {}", fn, name, v));
}

void check_non_negative(std::string_view fn, std::string_view name, double v) {
  if (!(std::isfinite(v) && v >= 0.0))
    fail(fmt::format("{}: {} must be finite and >= 0, got {}", fn, name, v));
}

std::vector<double> copy(std::span<const double> s) { return {s.begin(), s.end()}; }

}  // namespace

Plot& Plot::set_title(std::string title) {
  title_ = std::move(title);
  return *this;
}
Plot& Plot::set_x_axis(Axis axis) {
  x_axis_ = std::move(axis);
  return *this;
}
Plot& Plot::set_y_axis(Axis axis) {
  y_axis_ = std::move(axis);
  return *this;
}
Plot& Plot::set_legend(LegendPosition position) {
  legend_ = position;
  return *this;
}

Plot& Plot::add_line(std::span<const double> x, std::span<const double> y, LineOptions options) {
  check_same_size("add_line", "y", y.size(), x.size());
  check_positive("add_line", "width", options.width);
  series_.emplace_back(LineSeries{copy(x), copy(y), std::move(options)});
  return *this;
}

Plot& Plot::add_band(std::span<const double> x, std::span<const double> lower,
                     std::span<const double> upper, BandOptions options) {
  check_same_size("add_band", "lower", lower.size(), x.size());
  check_same_size("add_band", "upper", upper.size(), x.size());
  if (!(options.opacity >= 0.0 && options.opacity <= 1.0)) {
    fail(fmt::format("add_band: opacity must be in [0, 1], got {}", options.opacity));
  }
  check_positive("add_band", "outline_width", options.outline_width);
  series_.emplace_back(BandSeries{copy(x), copy(lower), copy(upper), std::move(options)});
  return *this;
}

Plot& Plot::add_markers(std::span<const double> x, std::span<const double> y,
                        MarkerOptions options) {
  check_same_size("add_markers", "y", y.size(), x.size());
  check_positive("add_markers", "size", options.size);
  check_positive("add_markers", "width", options.width);
  series_.emplace_back(MarkerSeries{copy(x), copy(y), std::move(options)});
  return *this;
}

Plot& Plot::add_errorbars(std::span<const double> x, std::span<const double> y,
                          std::span<const double> lower, std::span<const double> upper,
                          ErrorBarOptions options) {
  check_same_size("add_errorbars", "y", y.size(), x.size());
  check_same_size("add_errorbars", "lower", lower.size(), x.size());
  check_same_size("add_errorbars", "upper", upper.size(), x.size());
  check_non_negative("add_errorbars", "marker_size", options.marker_size);
  check_non_negative("add_errorbars", "cap_width", options.cap_width);
  check_positive("add_errorbars", "width", options.width);
  series_.emplace_back(
      ErrorBarSeries{copy(x), copy(y), copy(lower), copy(upper), std::move(options)});
  return *this;
}

Plot& Plot::add_stems(std::span<const double> x, std::span<const double> y, StemOptions options) {
  check_same_size("add_stems", "y", y.size(), x.size());
  if (!std::isfinite(options.baseline)) {
    fail(fmt::format("add_stems: baseline must be finite, got {}", options.baseline));
  }
  check_non_negative("add_stems", "marker_size", options.marker_size);
  check_positive("add_stems", "width", options.width);
  series_.emplace_back(StemSeries{copy(x), copy(y), std::move(options)});
  return *this;
}

Plot& Plot::add_hline(double y, RefLineOptions options) {
  check_positive("add_hline", "width", options.width);
  series_.emplace_back(RefLine{true, y, std::move(options)});
  return *this;
}

Plot& Plot::add_vline(double x, RefLineOptions options) {
  check_positive("add_vline", "width", options.width);
  series_.emplace_back(RefLine{false, x, std::move(options)});
  return *this;
}

Figure::Figure(std::string id, std::size_t rows, std::size_t cols)
    : id_(std::move(id)), rows_(rows), cols_(cols) {
  auto alpha = [](char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); };
  auto idchar = [&](char c) { return alpha(c) || (c >= '0' && c <= '9') || c == '_' || c == '-'; };
  if (id_.empty() || id_.size() > 64 || !alpha(id_.front()) ||
      !std::all_of(id_.begin(), id_.end(), idchar)) {
    fail(
        fmt::format("Figure: id must match [A-Za-z][A-Za-z0-9_-]* with at most 64 characters, "
                    "got \"{}\"",
                    id_));
  }
  if (rows < 1 || rows > kMaxGrid || cols < 1 || cols > kMaxGrid) {
    fail(fmt::format("Figure: grid must be 1..{} x 1..{} panels, got {} x {}", kMaxGrid, kMaxGrid,
                     rows, cols));
  }
  panels_.resize(rows * cols);
}

Figure& Figure::set_title(std::string title) {
  title_ = std::move(title);
  return *this;
}
Figure& Figure::set_caption(std::string caption) {
  caption_ = std::move(caption);
  return *this;
}

Plot& Figure::panel(std::size_t row, std::size_t col) {
  return const_cast<Plot&>(std::as_const(*this).panel(row, col));
}

const Plot& Figure::panel(std::size_t row, std::size_t col) const {
  if (row >= rows_ || col >= cols_) {
    throw std::out_of_range(
        fmt::format("Figure::panel: ({}, {}) is outside the {} x {} grid", row, col, rows_, cols_));
  }
  return panels_[row * cols_ + col];
}

// ---------------------------------------------------------------------------------------------
// Building blocks
// ---------------------------------------------------------------------------------------------

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      switch (c) {
        case '&':
          out += "&amp;";
          break;
        case '<':
          out += "&lt;";
          break;
        case '>':
          out += "&gt;";
          break;
        case '"':
          out += "&quot;";
          break;
        case '\'':
          out += "&apos;";
          break;
        case '\t':
        case '\n':
        case '\r':
          out += static_cast<char>(c);
          break;
        default:
          if (c < 0x20 || c == 0x7F) {
            out += kReplacement;
          } else {
            out += static_cast<char>(c);
          }
      }
      ++i;
      continue;
    }
    // Multi-byte UTF-8 (RFC 3629): reject overlong forms, surrogates and values > U+10FFFF.
    std::size_t len = 0;
    std::uint32_t cp = 0;
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
      cp = c & 0x1FU;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      cp = c & 0x0FU;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      cp = c & 0x07U;
    }
    bool valid = len > 0 && i + len <= text.size();
    for (std::size_t k = 1; valid && k < len; ++k) {
      const auto cc = static_cast<unsigned char>(text[i + k]);
      if ((cc & 0xC0U) != 0x80U) {
        valid = false;
      } else {
        cp = (cp << 6U) | (cc & 0x3FU);
      }
    }
    if (valid) {
      const bool overlong = (len == 3 && cp < 0x800) || (len == 4 && cp < 0x10000);
      const bool surrogate = cp >= 0xD800 && cp <= 0xDFFF;
      // U+FFFE and U+FFFF are not XML 1.0 characters either.
      valid = !overlong && !surrogate && cp <= 0x10FFFF && cp != 0xFFFE && cp != 0xFFFF;
    }
    if (valid) {
      out.append(text.substr(i, len));
      i += len;
    } else {
      out += kReplacement;
      ++i;
    }
  }
  return out;
}

std::vector<Tick> linear_ticks(double lo, double hi, int max_ticks) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi)) {
    fail(fmt::format("linear_ticks: need finite lo < hi, got [{}, {}]", lo, hi));
  }
  if (max_ticks < 2) fail(fmt::format("linear_ticks: max_ticks must be >= 2, got {}", max_ticks));
  const double range = hi - lo;
  if (!std::isfinite(range)) fail(fmt::format("linear_ticks: range [{}, {}] overflows", lo, hi));

  struct Candidate {
    long long m;
    int e;
    long long i0, i1;
  };
  const double raw = range / (max_ticks - 1);
  // Start one decade below the raw step: that candidate always gives more than max_ticks ticks.
  const int e0 = static_cast<int>(std::floor(std::log10(raw))) - 1;
  std::optional<Candidate> prev;
  std::optional<Candidate> chosen;
  for (int e = e0; e <= e0 + 3 && !chosen; ++e) {
    for (const long long m : {1LL, 2LL, 5LL}) {
      const double step = decimal_value(m, e);
      const double a = lo / step;
      const double b = hi / step;
      if (std::abs(a) > 1e15 || std::abs(b) > 1e15) {
        fail(fmt::format("linear_ticks: range [{}, {}] is too narrow for its magnitude", lo, hi));
      }
      const Candidate c{m, e, static_cast<long long>(std::ceil(a - kTickTolerance)),
                        static_cast<long long>(std::floor(b + kTickTolerance))};
      if (c.i1 - c.i0 + 1 <= max_ticks) {
        chosen = (c.i1 - c.i0 + 1 >= 2 || !prev) ? c : *prev;
        break;
      }
      prev = c;
    }
  }
  if (!chosen) chosen = prev;  // not reached: the last candidate step exceeds the range

  const Candidate& c = *chosen;
  long long max_abs = 0;
  for (long long i = c.i0; i <= c.i1; ++i) max_abs = std::max(max_abs, std::abs(i * c.m));
  const double max_value = std::abs(decimal_value(max_abs, c.e));
  const bool sci = max_value >= 1e5 || (max_value > 0.0 && max_value < 1e-3);
  // Common exponent of the largest tick, from its exact decimal digits (no log10 rounding).
  const int big_e = c.e + decimal_digits(max_abs) - 1;

  std::vector<Tick> ticks;
  for (long long i = c.i0; i <= c.i1; ++i) {
    Tick t;
    t.value = decimal_value(i * c.m, c.e);
    if (i == 0) {
      t.label = sci ? "0" : fmt::format("{:.{}f}", 0.0, std::max(0, -c.e));
    } else if (sci) {
      const int decimals = std::max(0, big_e - c.e);
      t.label =
          typographic_minus(fmt::format("{:.{}f}", decimal_value(i * c.m, c.e - big_e), decimals)) +
          "\u00d710" + superscript(big_e);
    } else {
      t.label = typographic_minus(fmt::format("{:.{}f}", t.value, std::max(0, -c.e)));
    }
    ticks.push_back(std::move(t));
  }
  return ticks;
}

std::vector<Tick> log10_ticks(double lo, double hi, int max_labels) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo > 0.0 && lo < hi)) {
    fail(fmt::format("log10_ticks: need finite 0 < lo < hi, got [{}, {}]", lo, hi));
  }
  if (max_labels < 2) fail(fmt::format("log10_ticks: max_labels must be >= 2, got {}", max_labels));
  const double llo = std::log10(lo);
  const double lhi = std::log10(hi);
  const int kmin = static_cast<int>(std::floor(llo));
  const int kmax = static_cast<int>(std::ceil(lhi));
  auto in = [&](double v) {
    return v >= lo * (1.0 - kTickTolerance) && v <= hi * (1.0 + kTickTolerance);
  };
  auto label_of = [](long long m, int k, bool plain) {
    if (plain) return fmt::format("{}", decimal_value(m, k));
    return m == 1 ? "10" + superscript(k) : fmt::format("{}\u00d710", m) + superscript(k);
  };
  auto plain_ok = [](const std::vector<std::pair<long long, int>>& labels) {
    return std::all_of(labels.begin(), labels.end(), [](const auto& l) {
      const double v = decimal_value(l.first, l.second);
      return v >= 1e-3 * (1.0 - kTickTolerance) && v < 1e5;
    });
  };

  // 1-2-5 labels when they fit.
  std::vector<std::pair<long long, int>> labels125;
  for (int k = kmin; k <= kmax; ++k) {
    for (const long long m : {1LL, 2LL, 5LL}) {
      if (in(decimal_value(m, k))) labels125.emplace_back(m, k);
    }
  }
  std::vector<Tick> ticks;
  if (labels125.size() >= 2 && labels125.size() <= static_cast<std::size_t>(max_labels)) {
    const bool plain = plain_ok(labels125);
    for (int k = kmin; k <= kmax; ++k) {
      for (long long m = 1; m <= 9; ++m) {
        const double v = decimal_value(m, k);
        if (!in(v)) continue;
        const bool labelled = m == 1 || m == 2 || m == 5;
        ticks.push_back({v, labelled ? label_of(m, k, plain) : std::string{}, m == 1});
      }
    }
    return ticks;
  }

  // Decades.
  std::vector<int> decades;
  for (int k = kmin; k <= kmax; ++k) {
    if (in(decimal_value(1, k))) decades.push_back(k);
  }
  if (decades.size() < 2) return linear_ticks(lo, hi, max_labels);
  const auto n = static_cast<int>(decades.size());
  const int stride = (n + max_labels - 1) / max_labels;
  auto pmod = [](int a, int b) { return ((a % b) + b) % b; };
  int labelled_by_mod = 0;
  for (const int k : decades) labelled_by_mod += pmod(k, stride) == 0 ? 1 : 0;
  // Prefer exponents that are multiples of the stride (10^-6, 10^-4, ...); fall back to counting
  // from the first decade when that would leave fewer than two labels.
  auto labelled = [&](int k) {
    return labelled_by_mod >= 2 ? pmod(k, stride) == 0 : pmod(k - decades.front(), stride) == 0;
  };
  std::vector<std::pair<long long, int>> label_list;
  for (const int k : decades) {
    if (labelled(k)) label_list.emplace_back(1, k);
  }
  const bool plain = plain_ok(label_list);
  const bool minors = n <= max_labels;
  for (int k = kmin; k <= kmax; ++k) {
    for (long long m = 1; m <= (minors ? 9 : 1); ++m) {
      const double v = decimal_value(m, k);
      if (!in(v)) continue;
      ticks.push_back({v, m == 1 && labelled(k) ? label_of(1, k, plain) : std::string{}, m == 1});
    }
  }
  return ticks;
}

AxisMap::AxisMap(Scale scale, double lo, double hi, double pixel_lo, double pixel_hi)
    : scale_(scale), flo_(0.0), fhi_(1.0), pixel_lo_(pixel_lo), pixel_hi_(pixel_hi) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi) ||
      (scale == Scale::kLog10 && !(lo > 0.0))) {
    fail(fmt::format("AxisMap: need finite lo < hi{}, got [{}, {}]",
                     scale == Scale::kLog10 ? " with lo > 0 on a log axis" : "", lo, hi));
  }
  if (!(std::isfinite(pixel_lo) && std::isfinite(pixel_hi) && pixel_lo != pixel_hi)) {
    fail(fmt::format("AxisMap: need finite, different pixel ends, got {} and {}", pixel_lo,
                     pixel_hi));
  }
  flo_ = scale == Scale::kLog10 ? std::log10(lo) : lo;
  fhi_ = scale == Scale::kLog10 ? std::log10(hi) : hi;
  if (!(fhi_ > flo_) || !std::isfinite(fhi_ - flo_)) {
    fail(fmt::format("AxisMap: range [{}, {}] has no representable width", lo, hi));
  }
}

double AxisMap::fraction(double v) const {
  if (!std::isfinite(v) || (scale_ == Scale::kLog10 && v <= 0.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const double fv = scale_ == Scale::kLog10 ? std::log10(v) : v;
  // At v = hi numerator and denominator are the same double, so the fraction is exactly 1.
  return (fv - flo_) / (fhi_ - flo_);
}

std::optional<double> AxisMap::to_pixel(double v) const {
  const double t = fraction(v);
  if (std::isnan(t)) return std::nullopt;
  // std::lerp is exact at t = 0 and t = 1, so the range ends land exactly on the pixel ends.
  return std::lerp(pixel_lo_, pixel_hi_, std::clamp(t, -kMaxFraction, kMaxFraction));
}

std::vector<std::size_t> decimate_m4(std::span<const PixelPoint> points, double column_px) {
  if (!(std::isfinite(column_px) && column_px > 0.0)) {
    fail(fmt::format("decimate_m4: column_px must be finite and > 0, got {}", column_px));
  }
  std::vector<std::size_t> keep;
  std::size_t i = 0;
  while (i < points.size()) {
    const double col = std::floor(points[i].x / column_px);
    std::size_t j = i;
    std::size_t imin = i;
    std::size_t imax = i;
    while (j + 1 < points.size() && std::floor(points[j + 1].x / column_px) == col) {
      ++j;
      if (points[j].y < points[imin].y) imin = j;
      if (points[j].y > points[imax].y) imax = j;
    }
    std::array<std::size_t, 4> idx = {i, imin, imax, j};
    std::sort(idx.begin(), idx.end());
    for (std::size_t k = 0; k < idx.size(); ++k) {
      if (k == 0 || idx[k] != idx[k - 1]) keep.push_back(idx[k]);
    }
    i = j + 1;
  }
  return keep;
}

// ---------------------------------------------------------------------------------------------
// render
// ---------------------------------------------------------------------------------------------

RenderResult render(const Figure& figure, const RenderOptions& options) {
  check_positive("render", "RenderOptions::width", options.width);
  check_positive("render", "RenderOptions::panel_height", options.panel_height);
  check_positive("render", "RenderOptions::font_size", options.font_size);
  if (options.decimation.enabled) {
    check_positive("render", "RenderOptions::decimation.column_px", options.decimation.column_px);
  }

  RenderResult result;
  result.caption = figure.caption();
  std::vector<std::string>& warnings = result.warnings;
  const std::string& fid = figure.id();
  const double fs = options.font_size;
  const double title_fs = 1.15 * fs;
  const double fig_title_fs = 1.3 * fs;

  // Pass 1: ranges and colours per panel.
  std::vector<PanelLayout> panels;
  bool any_title = false;
  bool any_xlabel = false;
  bool any_ylabel = false;
  std::size_t series_count = 0;
  for (std::size_t r = 0; r < figure.rows(); ++r) {
    for (std::size_t c = 0; c < figure.cols(); ++c) {
      const Plot& plot = figure.panel(r, c);
      for (const Axis* a : {&plot.x_axis(), &plot.y_axis()}) {
        if (!(a->padding >= 0.0 && a->padding <= 1.0)) {
          fail(fmt::format("render: panel ({},{}) axis padding must be in [0, 1], got {}", r, c,
                           a->padding));
        }
      }
      PanelLayout p;
      p.plot = &plot;
      p.row = r;
      p.col = c;
      p.where = plot.title().empty() ? fmt::format("panel ({},{})", r, c)
                                     : fmt::format("panel ({},{}) \"{}\"", r, c, plot.title());
      Extents e{plot.x_axis().scale, plot.y_axis().scale, {}, {}};
      std::size_t auto_index = 0;
      for (const Series& s : plot.series()) {
        std::visit([&](const auto& v) { collect(v, e); }, s);
        std::optional<Color> col = std::visit([](const auto& v) { return v.options.color; }, s);
        if (std::holds_alternative<RefLine>(s)) {
          p.colors.push_back(col.value_or(Color::kBlack));
        } else if (std::holds_alternative<BandSeries>(s)) {
          // A band does not advance the cycle: it shares the colour of the series that follows,
          // which is the usual pairing (a +-3 sigma band, then its estimate).
          p.colors.push_back(col ? *col : palette_color(auto_index));
        } else {
          p.colors.push_back(col ? *col : palette_color(auto_index++));
        }
      }
      series_count += plot.series().size();
      if (plot.series().empty()) {
        warnings.push_back(fmt::format("{}: no series; drawn as empty axes", p.where));
        // One warning is enough for an empty panel: resolve ranges without the no-data notes.
        std::vector<std::string> ignored;
        p.x = resolve_range(plot.x_axis(), e.x, p.where, "x", ignored);
        p.y = resolve_range(plot.y_axis(), e.y, p.where, "y", ignored);
      } else {
        p.x = resolve_range(plot.x_axis(), e.x, p.where, "x", warnings);
        p.y = resolve_range(plot.y_axis(), e.y, p.where, "y", warnings);
      }
      any_title = any_title || !plot.title().empty();
      any_xlabel = any_xlabel || !plot.x_axis().label.empty();
      any_ylabel = any_ylabel || !plot.y_axis().label.empty();
      panels.push_back(std::move(p));
    }
  }

  // Pass 2: layout. All panels share the margins so that their frames line up.
  constexpr double kTickLen = 4.0;
  constexpr double kMinorTickLen = 2.5;
  constexpr double kGap = 3.0;
  const double fig_title_h = figure.title().empty() ? 0.0 : ceil_half(fig_title_fs + 12.0);
  const double panel_w = options.width / static_cast<double>(figure.cols());
  const double panel_h = options.panel_height;
  const double m_top = ceil_half(any_title ? title_fs + 12.0 : 10.0);
  const double m_bottom = ceil_half(kTickLen + kGap + fs + (any_xlabel ? 6.0 + fs : 0.0) + 6.0);
  const double plot_h = panel_h - m_top - m_bottom;
  if (plot_h < 20.0) {
    fail(fmt::format("render: panel_height {} leaves a plot area of {} px (need >= 20)", panel_h,
                     plot_h));
  }
  double label_w = 0.0;
  for (auto& p : panels) {
    p.y.ticks = choose_ticks(p.y, plot_h, fs, false);
    for (const Tick& t : p.y.ticks) label_w = std::max(label_w, text_width(t.label, fs));
  }
  const double m_left = ceil_half(kTickLen + kGap + label_w + (any_ylabel ? 6.0 + fs : 0.0) + 6.0);
  double m_right = 16.0;
  const double plot_w0 = panel_w - m_left - m_right;
  if (plot_w0 < 20.0) {
    fail(fmt::format("render: width {} leaves a plot area of {} px per panel (need >= 20)",
                     options.width, plot_w0));
  }
  for (auto& p : panels) {
    p.x.ticks = choose_ticks(p.x, plot_w0, fs, true);
    if (!p.x.ticks.empty()) {
      // The last label is centred on the right end of the axis and must fit in the margin.
      for (auto it = p.x.ticks.rbegin(); it != p.x.ticks.rend(); ++it) {
        if (!it->label.empty()) {
          m_right = std::max(m_right, ceil_half(0.5 * text_width(it->label, fs) + 4.0));
          break;
        }
      }
    }
  }
  if (panel_w - m_left - m_right < 20.0) {
    fail(fmt::format("render: width {} leaves a plot area of {} px per panel (need >= 20)",
                     options.width, panel_w - m_left - m_right));
  }
  const double total_h = fig_title_h + panel_h * static_cast<double>(figure.rows());
  for (auto& p : panels) {
    const double x0 = panel_w * static_cast<double>(p.col);
    const double y0 = fig_title_h + panel_h * static_cast<double>(p.row);
    p.area = {x0 + m_left, y0 + m_top, x0 + panel_w - m_right, y0 + panel_h - m_bottom};
    result.plot_areas.push_back(p.area);
  }

  // Pass 3: SVG.
  SvgWriter w;
  w.raw("<svg xmlns=\"http://www.w3.org/2000/svg\"").attr("id", fid);
  w.attr("width", options.width).attr("height", total_h);
  w.raw(" viewBox=\"0 0 ").num(options.width).raw(" ").num(total_h).raw("\"");
  w.attr("font-family", options.font_family).attr("font-size", fs, kStyleDecimals);
  w.raw(" role=\"img\"");
  // <title> is the accessible name: the figure title, or the caption when there is no title
  // (then a <desc> would only repeat it).
  const std::string& title_text = figure.title().empty() ? figure.caption() : figure.title();
  const bool has_title = options.embed_caption && !title_text.empty();
  const bool has_desc =
      options.embed_caption && !figure.title().empty() && !figure.caption().empty();
  if (has_title || has_desc) {
    std::string ids;
    if (has_title) ids += fid + "-title";
    if (has_desc) ids += (ids.empty() ? "" : " ") + fid + "-desc";
    w.attr("aria-labelledby", ids);
  }
  w.raw(">\n");
  if (has_title)
    w.raw("<title").attr("id", fid + "-title").raw(">").text(title_text).raw("</title>\n");
  if (has_desc)
    w.raw("<desc").attr("id", fid + "-desc").raw(">").text(figure.caption()).raw("</desc>\n");
  w.raw("<defs>\n");
  for (const auto& p : panels) {
    w.raw("<clipPath").attr("id", fmt::format("{}-clip-{}-{}", fid, p.row, p.col)).raw(">");
    w.raw("<rect").attr("x", p.area.left).attr("y", p.area.top);
    w.attr("width", p.area.right - p.area.left).attr("height", p.area.bottom - p.area.top);
    w.raw("/></clipPath>\n");
  }
  w.raw("</defs>\n");
  w.raw("<rect").attr("width", options.width).attr("height", total_h).raw(" fill=\"#ffffff\"/>\n");
  if (!figure.title().empty()) {
    w.raw("<text").attr("x", 0.5 * options.width).attr("y", fig_title_fs + 4.0);
    w.raw(" text-anchor=\"middle\" font-weight=\"bold\"")
        .attr("font-size", fig_title_fs, kStyleDecimals);
    w.raw(">").text(figure.title()).raw("</text>\n");
  }

  for (auto& p : panels) {
    const Rect& a = p.area;
    const AxisMap xm(p.x.scale, p.x.lo, p.x.hi, a.left, a.right);
    const AxisMap ym(p.y.scale, p.y.lo, p.y.hi, a.bottom, a.top);
    thin_labels(p.x.ticks, xm, fs, true);
    thin_labels(p.y.ticks, ym, fs, false);
    w.raw("<g").attr("id", fmt::format("{}-panel-{}-{}", fid, p.row, p.col)).raw(">\n");

    // Grid at labelled and major ticks.
    if (options.grid) {
      SvgWriter g;
      for (const Tick& t : p.x.ticks) {
        if (t.label.empty() && !t.major) continue;
        g.raw("M").pt({*xm.to_pixel(t.value), a.top}).raw("V").num(a.bottom);
      }
      for (const Tick& t : p.y.ticks) {
        if (t.label.empty() && !t.major) continue;
        g.raw("M").pt({a.left, *ym.to_pixel(t.value)}).raw("H").num(a.right);
      }
      if (!g.out.empty()) {
        w.raw("<path fill=\"none\" stroke=\"#d4d4d4\" stroke-width=\"0.6\" d=\"").append(g);
        w.raw("\"/>\n");
      }
    }

    // Series, clipped to the plot area.
    std::vector<PixelPoint> occupancy;
    w.raw("<g").attr("clip-path", fmt::format("url(#{}-clip-{}-{})", fid, p.row, p.col)).raw(">\n");
    const PanelContext ctx{w, xm, ym, p.x.scale, p.y.scale, a, options, warnings, occupancy};
    std::vector<LegendEntry> legend;
    const auto& series = p.plot->series();
    for (std::size_t i = 0; i < series.size(); ++i) {
      const Series& s = series[i];
      static constexpr std::array<const char*, 6> kKinds = {
          "line", "band", "markers", "error bars", "stems", "reference line"};
      const std::string& lt = legend_text(s);
      const std::string where =
          fmt::format("{}, {} {}", p.where, kKinds[s.index()],
                      lt.empty() ? fmt::format("#{}", i + 1) : fmt::format("\"{}\"", lt));
      std::visit([&](const auto& v) { draw(ctx, v, p.colors[i], where); }, s);
      if (!lt.empty()) legend.push_back({&s, p.colors[i], lt});
    }
    w.raw("</g>\n");

    // Frame and ticks.
    w.raw("<rect").attr("x", a.left).attr("y", a.top).attr("width", a.right - a.left);
    w.attr("height", a.bottom - a.top)
        .raw(" fill=\"none\" stroke=\"#000000\" stroke-width=\"0.8\"/>\n");
    SvgWriter tk;
    for (const Tick& t : p.x.ticks) {
      const double len = t.major || !t.label.empty() ? kTickLen : kMinorTickLen;
      tk.raw("M").pt({*xm.to_pixel(t.value), a.bottom}).raw("v").num(len);
    }
    for (const Tick& t : p.y.ticks) {
      const double len = t.major || !t.label.empty() ? kTickLen : kMinorTickLen;
      tk.raw("M").pt({a.left, *ym.to_pixel(t.value)}).raw("h").num(-len);
    }
    if (!tk.out.empty()) {
      w.raw("<path fill=\"none\" stroke=\"#000000\" stroke-width=\"0.8\" d=\"").append(tk);
      w.raw("\"/>\n");
    }
    w.raw("<g text-anchor=\"middle\">\n");
    for (const Tick& t : p.x.ticks) {
      if (t.label.empty()) continue;
      w.raw("<text").attr("x", *xm.to_pixel(t.value)).attr("y", a.bottom + kTickLen + kGap + fs);
      w.raw(">").text(t.label).raw("</text>\n");
    }
    if (!p.plot->x_axis().label.empty()) {
      w.raw("<text").attr("x", 0.5 * (a.left + a.right));
      w.attr("y", a.bottom + kTickLen + kGap + fs + 6.0 + fs).raw(">");
      w.text(p.plot->x_axis().label).raw("</text>\n");
    }
    if (!p.plot->y_axis().label.empty()) {
      const double lx = a.left - m_left + 6.0 + fs;
      const double ly = 0.5 * (a.top + a.bottom);
      w.raw("<text").attr("x", lx).attr("y", ly);
      w.attr("transform", fmt::format("rotate(-90 {} {})", num_str(lx, 2), num_str(ly, 2)));
      w.raw(">").text(p.plot->y_axis().label).raw("</text>\n");
    }
    if (!p.plot->title().empty()) {
      w.raw("<text").attr("x", 0.5 * (a.left + a.right)).attr("y", a.top - 8.0);
      w.raw(" font-weight=\"bold\"").attr("font-size", title_fs, kStyleDecimals).raw(">");
      w.text(p.plot->title()).raw("</text>\n");
    }
    w.raw("</g>\n<g text-anchor=\"end\">\n");
    for (const Tick& t : p.y.ticks) {
      if (t.label.empty()) continue;
      w.raw("<text").attr("x", a.left - kTickLen - kGap);
      w.attr("y", *ym.to_pixel(t.value) + 0.35 * fs).raw(">").text(t.label).raw("</text>\n");
    }
    w.raw("</g>\n");
    draw_legend(w, legend, p.plot->legend(), a, occupancy, fs);
    w.raw("</g>\n");
  }
  w.raw("</svg>\n");

  if (w.nonfinite > 0) {
    warnings.push_back(fmt::format(
        "internal: {} non-finite coordinates were written as 0 (please report)", w.nonfinite));
  }
  result.svg = std::move(w.out);
  result.message =
      fmt::format("figure \"{}\": {} x {} panels, {} series, {} bytes, {} warnings", fid,
                  figure.rows(), figure.cols(), series_count, result.svg.size(), warnings.size());
  return result;
}

}  // namespace cmkf::reports
