// The plot and figure builders: palette, Plot and Figure with argument checks.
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

}  // namespace svg_detail

using namespace svg_detail;

// ---------------------------------------------------------------------------------------------
// Palette
// ---------------------------------------------------------------------------------------------

std::string_view color_hex(Color color) {
  // Indexed by Color, in its declaration order (the Okabe-Ito palette of svg_plot.hpp).
  static constexpr std::array<std::string_view, kPaletteSize> kHex = {
      "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442"};
  const auto i = static_cast<std::size_t>(color);
  return i < kHex.size() ? kHex[i] : "#000000";
}

Color palette_color(std::size_t index) { return static_cast<Color>(index % kPaletteSize); }

// ---------------------------------------------------------------------------------------------
// Plot and Figure
// ---------------------------------------------------------------------------------------------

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

}  // namespace cmkf::reports
