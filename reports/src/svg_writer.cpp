// SVG text output: numbers written deterministically, XML escaping, stroke and marker attributes.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <iterator>
#include <limits>
#include <type_traits>
#include <utility>

#include "cmkf/error.hpp"
#include "cmkf/format/xml_text.hpp"
#include "cmkf/reports/svg_plot.hpp"
#include "svg_internal.hpp"

namespace cmkf::reports {
namespace svg_detail {

// ------------------------------------------------------------------------------------------
// Numbers and text
// ------------------------------------------------------------------------------------------

[[noreturn]] void fail(const std::string& what) { throw cmkf::Error(what); }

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

std::string num_str(double v, int decimals) {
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

}  // namespace svg_detail

using namespace svg_detail;

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  constexpr std::string_view kReplacement = "\xEF\xBF\xBD";  // U+FFFD
  std::size_t i = 0;
  while (i < text.size()) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      if (const char* entity = io::xml_entity(text[i])) {
        out += entity;
      } else if (c == '\t' || c == '\n' || c == '\r' || (c >= 0x20 && c != 0x7F)) {
        out += static_cast<char>(c);
      } else {
        out += kReplacement;
      }
      ++i;
      continue;
    }
    // Multi-byte UTF-8; U+FFFE and U+FFFF are not XML 1.0 characters either.
    const auto u = io::decode_utf8(text, i);
    if (u && u->code_point != 0xFFFE && u->code_point != 0xFFFF) {
      out.append(text.substr(i, u->length));
      i += u->length;
    } else {
      out += kReplacement;
      ++i;
    }
  }
  return out;
}

}  // namespace cmkf::reports
