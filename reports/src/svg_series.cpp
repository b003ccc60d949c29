// Drawing the series of a panel: lines, bands, markers, error bars, stems, reference lines.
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

#include "cmkf/reports/svg_plot.hpp"
#include "svg_internal.hpp"

namespace cmkf::reports {
namespace svg_detail {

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

// The pixel of (x, y), or none (counted in c) when a coordinate cannot be drawn on its axis.
std::optional<PixelPoint> drawable_point(const PanelContext& ctx, double x, double y, Counts& c) {
  const Status st = worst(status(x, ctx.xs), status(y, ctx.ys));
  if (st != Status::kOk) {
    c.add(st);
    return std::nullopt;
  }
  return map_point(ctx, x, y);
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
    const auto p = drawable_point(ctx, s.x[i], s.y[i], c);
    if (!p) {
      flush();
      continue;
    }
    if (!inside(*p, ctx.area)) ++c.outside;
    cur.push_back(*p);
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
    const auto p = drawable_point(ctx, s.x[i], s.y[i], c);
    if (!p) continue;
    if (!inside(*p, ctx.area)) {
      ++c.outside;
      continue;
    }
    marker_path(d, s.options.shape, *p, s.options.size);
    ctx.occupancy.push_back(*p);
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

// Error bars and stems are written alike: one stroked path holding all the vertical segments,
// then one path holding all the (filled) markers; an empty path is left out.
void emit_segments_and_markers(const PanelContext& ctx, const SvgWriter& segments,
                               const SvgWriter& marks, MarkerShape shape, Color color,
                               double width) {
  if (!segments.out.empty()) {
    ctx.w.raw("<path fill=\"none\"");
    stroke_attrs(ctx.w, color, width, Dash::kSolid);
    ctx.w.raw(" d=\"").append(segments).raw("\"/>\n");
  }
  if (!marks.out.empty()) {
    ctx.w.raw("<path");
    marker_style(ctx.w, shape, color, true, width);
    ctx.w.raw(" d=\"").append(marks).raw("\"/>\n");
  }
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
  emit_segments_and_markers(ctx, bars, marks, s.options.shape, color, s.options.width);
}

void draw(const PanelContext& ctx, const StemSeries& s, Color color, const std::string& where) {
  Counts c;
  SvgWriter stems;
  SvgWriter marks;
  const double base_px = (ctx.ys == Scale::kLog10 && s.options.baseline <= 0.0)
                             ? ctx.area.bottom
                             : *ctx.ym.to_pixel(s.options.baseline);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const auto mapped = drawable_point(ctx, s.x[i], s.y[i], c);
    if (!mapped) continue;
    const PixelPoint p = *mapped;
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
  emit_segments_and_markers(ctx, stems, marks, s.options.shape, color, s.options.width);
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

}  // namespace svg_detail

}  // namespace cmkf::reports
