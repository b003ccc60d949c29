#include "cmkf/reports/svg_plot.hpp"
#include "cmkf/constants.hpp"
#include "cmkf/error.hpp"

#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <locale>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace cmkf::reports {
namespace {

using ::testing::HasSubstr;

constexpr double kEps = std::numeric_limits<double>::epsilon();

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

::testing::AssertionResult Near(double expected, double actual, double tol) {
  const double diff = actual - expected;
  if (std::abs(diff) <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << fmt::format(
             "expected {} actual {} difference {} (tolerance {})", expected, actual, diff, tol);
}

::testing::AssertionResult SameValues(const std::vector<double>& expected,
                                      const std::vector<Tick>& ticks) {
  std::vector<double> actual;
  for (const Tick& t : ticks) actual.push_back(t.value);
  if (actual == expected) return ::testing::AssertionSuccess();
  auto r = ::testing::AssertionFailure() << "tick values differ\n";
  for (std::size_t i = 0; i < std::max(actual.size(), expected.size()); ++i) {
    const std::string e = i < expected.size() ? fmt::format("{}", expected[i]) : "-";
    const std::string a = i < actual.size() ? fmt::format("{}", actual[i]) : "-";
    const std::string d =
        i < expected.size() && i < actual.size() ? fmt::format("{}", actual[i] - expected[i]) : "-";
    r << fmt::format("  [{}] expected {} actual {} difference {}\n", i, e, a, d);
  }
  return r;
}

std::vector<std::string> labels_of(const std::vector<Tick>& ticks, bool labelled_only = true) {
  std::vector<std::string> out;
  for (const Tick& t : ticks) {
    if (!labelled_only || !t.label.empty()) out.push_back(t.label);
  }
  return out;
}

std::vector<double> labelled_values(const std::vector<Tick>& ticks) {
  std::vector<double> out;
  for (const Tick& t : ticks) {
    if (!t.label.empty()) out.push_back(t.value);
  }
  return out;
}

// Coordinates as render() writes them: fixed, two decimals, trailing zeros removed.
std::string coord(double v) {
  std::string s = fmt::format("{:.2f}", v);
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

bool valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t len = c < 0x80                   ? 1
                      : (c >= 0xC2 && c <= 0xDF) ? 2
                      : (c >= 0xE0 && c <= 0xEF) ? 3
                      : (c >= 0xF0 && c <= 0xF4) ? 4
                                                 : 0;
    if (len == 0 || i + len > s.size()) return false;
    for (std::size_t k = 1; k < len; ++k) {
      if ((static_cast<unsigned char>(s[i + k]) & 0xC0U) != 0x80U) return false;
    }
    i += len;
  }
  return true;
}

// Minimal XML well-formedness check (XML 1.0 subset that render() may produce): one root
// element, properly nested and matching tags, quoted attributes without duplicates, no raw
// '<' in text or attributes, every '&' starting one of the five predefined entities or a
// character reference, valid UTF-8. Returns an empty string when well-formed.
std::string xml_error(std::string_view s) {
  if (!valid_utf8(s)) return "invalid UTF-8";
  auto is_name_start = [](char c) {
    return std::isalpha(static_cast<unsigned char>(c)) != 0 || c == '_' || c == ':';
  };
  auto is_name = [&](char c) {
    return is_name_start(c) || std::isdigit(static_cast<unsigned char>(c)) != 0 || c == '-' ||
           c == '.';
  };
  auto check_refs = [](std::string_view text) -> std::string {
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '<') return "raw '<' in character data";
      if (text[i] != '&') continue;
      const std::size_t semi = text.find(';', i);
      if (semi == std::string_view::npos) return "unterminated '&'";
      const std::string_view ref = text.substr(i + 1, semi - i - 1);
      static const std::set<std::string_view> kNamed = {"amp", "lt", "gt", "quot", "apos"};
      const bool numeric =
          ref.size() >= 2 && ref[0] == '#' && std::all_of(ref.begin() + 1, ref.end(), [](char c) {
            return std::isxdigit(static_cast<unsigned char>(c)) != 0 || c == 'x';
          });
      if (kNamed.count(ref) == 0 && !numeric) return fmt::format("bad reference &{};", ref);
      i = semi;
    }
    return {};
  };
  std::vector<std::string> stack;
  int roots = 0;
  std::size_t i = 0;
  while (i < s.size()) {
    if (s[i] != '<') {
      const std::size_t next = std::min(s.find('<', i), s.size());
      const std::string_view text = s.substr(i, next - i);
      if (stack.empty() && text.find_first_not_of(" \t\r\n") != std::string_view::npos) {
        return "text outside the root element";
      }
      if (auto e = check_refs(text); !e.empty()) return e;
      i = next;
      continue;
    }
    if (s.substr(i, 4) == "<!--") {
      const std::size_t end = s.find("-->", i);
      if (end == std::string_view::npos) return "unterminated comment";
      i = end + 3;
      continue;
    }
    if (s.substr(i, 2) == "</") {
      std::size_t j = i + 2;
      while (j < s.size() && is_name(s[j])) ++j;
      const std::string name(s.substr(i + 2, j - i - 2));
      if (j >= s.size() || s[j] != '>') return "bad end tag " + name;
      if (stack.empty() || stack.back() != name) {
        return fmt::format("end tag </{}> does not match <{}>", name,
                           stack.empty() ? "" : stack.back());
      }
      stack.pop_back();
      i = j + 1;
      continue;
    }
    std::size_t j = i + 1;
    if (j >= s.size() || !is_name_start(s[j])) return "bad start tag";
    while (j < s.size() && is_name(s[j])) ++j;
    const std::string name(s.substr(i + 1, j - i - 1));
    if (stack.empty() && ++roots > 1) return "more than one root element";
    std::set<std::string> attrs;
    bool self_closing = false;
    for (;;) {
      while (j < s.size() && std::isspace(static_cast<unsigned char>(s[j])) != 0) ++j;
      if (j >= s.size()) return "unterminated tag " + name;
      if (s[j] == '>') {
        ++j;
        break;
      }
      if (s.substr(j, 2) == "/>") {
        j += 2;
        self_closing = true;
        break;
      }
      const std::size_t a0 = j;
      while (j < s.size() && is_name(s[j])) ++j;
      const std::string attr(s.substr(a0, j - a0));
      if (attr.empty()) return fmt::format("bad attribute in <{}> at offset {}", name, j);
      if (!attrs.insert(attr).second)
        return fmt::format("duplicate attribute {} in <{}>", attr, name);
      if (j + 1 >= s.size() || s[j] != '=' || (s[j + 1] != '"' && s[j + 1] != '\'')) {
        return fmt::format("attribute {} in <{}> is not quoted", attr, name);
      }
      const char q = s[j + 1];
      const std::size_t v0 = j + 2;
      const std::size_t v1 = s.find(q, v0);
      if (v1 == std::string_view::npos) return "unterminated attribute " + attr;
      if (auto e = check_refs(s.substr(v0, v1 - v0)); !e.empty()) return e + " in " + attr;
      j = v1 + 1;
    }
    if (!self_closing) stack.push_back(name);
    i = j;
  }
  if (!stack.empty()) return "unclosed <" + stack.back() + ">";
  if (roots != 1) return "no root element";
  return {};
}

::testing::AssertionResult WellFormed(const std::string& svg) {
  const std::string e = xml_error(svg);
  if (e.empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "not well-formed: " << e;
}

bool contains_ci(std::string s, const std::string& needle) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s.find(needle) != std::string::npos;
}

std::size_t count(const std::string& s, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t p = s.find(needle); p != std::string::npos; p = s.find(needle, p + 1)) ++n;
  return n;
}

double parse(std::string_view s) {
  double v = kNaN;
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

std::vector<std::vector<PixelPoint>> elements(const std::string& svg, const std::string& tag) {
  // Plain string search: std::regex recurses per character and overflows the stack on the
  // 36 000-point polyline.
  std::vector<std::vector<PixelPoint>> out;
  const std::string open = "<" + tag + " points=\"";
  for (std::size_t at = svg.find(open); at != std::string::npos; at = svg.find(open, at + 1)) {
    const std::size_t b = at + open.size();
    const std::string_view body(svg.data() + b, svg.find('"', b) - b);
    std::vector<PixelPoint> pts;
    std::size_t p = 0;
    while (p < body.size()) {
      const std::size_t sp = std::min(body.find(' ', p), body.size());
      const std::string_view tok = body.substr(p, sp - p);
      const std::size_t comma = tok.find(',');
      pts.push_back({parse(tok.substr(0, comma)), parse(tok.substr(comma + 1))});
      p = sp + 1;
    }
    out.push_back(std::move(pts));
  }
  return out;
}

std::vector<std::vector<PixelPoint>> polylines(const std::string& svg) {
  return elements(svg, "polyline");
}

bool has_warning(const RenderResult& r, const std::string& needle) {
  return std::any_of(r.warnings.begin(), r.warnings.end(),
                     [&](const std::string& w) { return w.find(needle) != std::string::npos; });
}

std::string all_warnings(const RenderResult& r) {
  std::string s;
  for (const auto& w : r.warnings) s += "  " + w + "\n";
  return s;
}

// Each of `needles` is part of one of r's warnings.
void expect_warnings(const RenderResult& r, std::initializer_list<std::string> needles) {
  for (const std::string& n : needles)
    EXPECT_TRUE(has_warning(r, n)) << n << "\n" << all_warnings(r);
}

// A figure exercising every series type, used by several tests.
Figure full_figure(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  Figure fig("full", 1, 2);
  fig.set_title("All series").set_caption("Every series type, both scales.");
  std::vector<double> t, e, lo, up;
  for (int k = 0; k < 500; ++k) {
    t.push_back(0.1 * k);
    e.push_back(n01(rng));
    lo.push_back(-3.0);
    up.push_back(3.0);
  }
  Plot& a = fig.panel(0, 0);
  a.set_title("x axis").set_x_axis({"time [s]"}).set_y_axis({"error [m/s]"});
  a.add_band(t, lo, up, {.legend = "±3σ", .color = Color::kSkyBlue});
  a.add_line(t, e, {.legend = "error"});
  a.add_hline(0.0, {.legend = "truth", .label = "0"});
  a.add_vline(25.0, {.label = "half"});
  std::vector<double> mag, p, plo, pup, lag, acf;
  for (int k = 0; k < 12; ++k) {
    mag.push_back(1e-6 * std::pow(10.0, k / 4.0));
    p.push_back(std::min(1.0, 0.08 * k + 0.01));
    plo.push_back(std::max(0.0, p.back() - 0.1));
    pup.push_back(std::min(1.0, p.back() + 0.1));
    lag.push_back(k);
    acf.push_back(k == 0 ? 1.0 : 0.2 * n01(rng));
  }
  Plot& b = fig.panel(0, 1);
  b.set_x_axis({"magnitude [m/s²]", Scale::kLog10}).set_y_axis({"P(detect)"});
  b.add_errorbars(mag, p, plo, pup, {.legend = "Clopper-Pearson 95 %"});
  b.add_markers(mag, p, {.shape = MarkerShape::kDiamond, .filled = false});
  b.add_stems(mag, acf, {.legend = "stems"});
  return fig;
}

// ---------------------------------------------------------------------------------------------
// Linear ticks
// ---------------------------------------------------------------------------------------------

TEST(LinearTicks, UnitIntervalGivesFifths) {
  const auto ticks = linear_ticks(0.0, 1.0, 7);
  // Exact equality: the values must be the doubles nearest to the decimals, as the literals are.
  EXPECT_TRUE(SameValues({0.0, 0.2, 0.4, 0.6, 0.8, 1.0}, ticks));
  EXPECT_THAT(labels_of(ticks), ::testing::ElementsAre("0.0", "0.2", "0.4", "0.6", "0.8", "1.0"));
}

TEST(LinearTicks, NarrowRangeGivesHundredths) {
  const auto ticks = linear_ticks(0.013, 0.087, 7);
  EXPECT_TRUE(SameValues({0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08}, ticks));
  EXPECT_THAT(labels_of(ticks),
              ::testing::ElementsAre("0.02", "0.03", "0.04", "0.05", "0.06", "0.07", "0.08"));
}

TEST(LinearTicks, RangeAcrossZeroUsesMinusSign) {
  const auto ticks = linear_ticks(-3.0, 7.0, 7);
  EXPECT_TRUE(SameValues({-2.0, 0.0, 2.0, 4.0, 6.0}, ticks));
  EXPECT_THAT(labels_of(ticks), ::testing::ElementsAre("\u22122", "0", "2", "4", "6"));
}

TEST(LinearTicks, TinyAndLargeMagnitudesUseACommonPowerOfTen) {
  EXPECT_THAT(labels_of(linear_ticks(0.0, 2e-6, 7)),
              ::testing::ElementsAre("0", "0.5×10⁻⁶", "1.0×10⁻⁶", "1.5×10⁻⁶", "2.0×10⁻⁶"));
  EXPECT_THAT(labels_of(linear_ticks(0.0, 3e5, 7)),
              ::testing::ElementsAre("0", "0.5×10⁵", "1.0×10⁵", "1.5×10⁵", "2.0×10⁵", "2.5×10⁵",
                                     "3.0×10⁵"));
  EXPECT_THAT(
      labels_of(linear_ticks(-4e-7, -1e-7, 4)),
      ::testing::ElementsAre("\u22124×10⁻⁷", "\u22123×10⁻⁷", "\u22122×10⁻⁷", "\u22121×10⁻⁷"));
}

// Properties over many random ranges: at least two ticks, at most max_ticks unless the next
// 1-2-5 step would leave fewer than two, uniform 1-2-5 x 10^k spacing, ticks inside the range,
// distinct labels, and no tick missing at either end.
TEST(LinearTicks, PropertiesHoldOnRandomRanges) {
  std::mt19937_64 rng(0x5eed'7ac5ULL);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 3000; ++trial) {
    const double scale = std::pow(10.0, -9.0 + 18.0 * u(rng));
    const double lo = scale * (2.0 * u(rng) - 1.0);
    const double hi = lo + scale * std::pow(10.0, -3.0 * u(rng)) * (0.01 + u(rng));
    const int max_ticks = 2 + static_cast<int>(u(rng) * 9.0);
    SCOPED_TRACE(fmt::format("trial {}: [{}, {}] max_ticks {}", trial, lo, hi, max_ticks));
    const auto ticks = linear_ticks(lo, hi, max_ticks);
    ASSERT_GE(ticks.size(), 2U);
    const double step = ticks[1].value - ticks[0].value;
    const int e = static_cast<int>(std::floor(std::log10(step) + 1e-9));
    const double m = step / std::pow(10.0, e);
    // The spacing of adjacent doubles near the ticks bounds the rounding of each tick value.
    const double tol = 8.0 * kEps * std::max(std::abs(lo), std::abs(hi));
    EXPECT_TRUE(std::abs(m - 1.0) < 1e-6 || std::abs(m - 2.0) < 1e-6 || std::abs(m - 5.0) < 1e-6)
        << "step " << step;
    std::set<std::string> labels;
    for (std::size_t i = 0; i < ticks.size(); ++i) {
      EXPECT_GE(ticks[i].value, lo - 1e-9 * step - tol);
      EXPECT_LE(ticks[i].value, hi + 1e-9 * step + tol);
      if (i > 0) {
        EXPECT_TRUE(Near(step, ticks[i].value - ticks[i - 1].value, 2 * tol + 1e-9 * step));
      }
      EXPECT_TRUE(labels.insert(ticks[i].label).second) << "duplicate label " << ticks[i].label;
    }
    EXPECT_LT(ticks.front().value - step, lo + tol) << "a tick is missing at the low end";
    EXPECT_GT(ticks.back().value + step, hi - tol) << "a tick is missing at the high end";
    if (static_cast<int>(ticks.size()) > max_ticks) {
      const double next = m < 1.5 ? 2.0 * step : (m < 3.5 ? 2.5 * step : 2.0 * step);
      const double n_next = std::floor(hi / next + 1e-9) - std::ceil(lo / next - 1e-9) + 1.0;
      EXPECT_LT(n_next, 2.0) << ticks.size() << " ticks exceed max_ticks without need";
    }
  }
}

TEST(LinearTicks, RejectsInvalidInput) {
  EXPECT_THROW(linear_ticks(1.0, 1.0, 7), cmkf::Error);
  EXPECT_THROW(linear_ticks(2.0, 1.0, 7), cmkf::Error);
  EXPECT_THROW(linear_ticks(kNaN, 1.0, 7), cmkf::Error);
  EXPECT_THROW(linear_ticks(0.0, kInf, 7), cmkf::Error);
  EXPECT_THROW(linear_ticks(0.0, 1.0, 1), cmkf::Error);
  try {
    linear_ticks(2.0, 1.0, 7);
  } catch (const cmkf::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("[2, 1]"));
  }
}

// ---------------------------------------------------------------------------------------------
// Log ticks
// ---------------------------------------------------------------------------------------------

TEST(LogTicks, FourDecadesAreLabelledAtPowersOfTen) {
  const auto ticks = log10_ticks(1e-7, 1e-3, 7);
  EXPECT_EQ(labelled_values(ticks), (std::vector<double>{1e-7, 1e-6, 1e-5, 1e-4, 1e-3}));
  EXPECT_THAT(labels_of(ticks), ::testing::ElementsAre("10⁻⁷", "10⁻⁶", "10⁻⁵", "10⁻⁴", "10⁻³"));
  // Five decades fit the label budget, so the unlabelled minors 2..9 are there: 4 x 8.
  const auto minors = std::count_if(ticks.begin(), ticks.end(),
                                    [](const Tick& t) { return t.label.empty() && !t.major; });
  EXPECT_EQ(minors, 32);
  EXPECT_TRUE(std::is_sorted(ticks.begin(), ticks.end(),
                             [](const Tick& a, const Tick& b) { return a.value < b.value; }));
}

TEST(LogTicks, TwoDecadesGetOneTwoFiveLabels) {
  const auto ticks = log10_ticks(1.0, 100.0, 7);
  EXPECT_THAT(labels_of(ticks), ::testing::ElementsAre("1", "2", "5", "10", "20", "50", "100"));
  EXPECT_EQ(labelled_values(ticks), (std::vector<double>{1, 2, 5, 10, 20, 50, 100}));
  EXPECT_THAT(
      labels_of(log10_ticks(1e-7, 1e-5, 7)),
      ::testing::ElementsAre("10⁻⁷", "2×10⁻⁷", "5×10⁻⁷", "10⁻⁶", "2×10⁻⁶", "5×10⁻⁶", "10⁻⁵"));
}

TEST(LogTicks, ManyDecadesAreThinned) {
  const auto ticks = log10_ticks(1e-12, 1e2, 5);
  // 15 decades, at most 5 labels: every third decade, on exponents divisible by three.
  EXPECT_THAT(labels_of(ticks), ::testing::ElementsAre("10⁻¹²", "10⁻⁹", "10⁻⁶", "10⁻³", "10⁰"));
  EXPECT_EQ(ticks.size(), 15U);  // only decade ticks: minors would be too dense
}

TEST(LogTicks, WithinOneDecadeFallsBackToLinearTicks) {
  const auto ticks = log10_ticks(2.5, 4.5, 7);
  EXPECT_TRUE(SameValues({2.5, 3.0, 3.5, 4.0, 4.5}, ticks));
  EXPECT_THAT(labels_of(ticks), ::testing::ElementsAre("2.5", "3.0", "3.5", "4.0", "4.5"));
}

TEST(LogTicks, RejectsInvalidInput) {
  EXPECT_THROW(log10_ticks(0.0, 1.0, 7), cmkf::Error);
  EXPECT_THROW(log10_ticks(-1.0, 1.0, 7), cmkf::Error);
  EXPECT_THROW(log10_ticks(1.0, kInf, 7), cmkf::Error);
  EXPECT_THROW(log10_ticks(1.0, 10.0, 1), cmkf::Error);
}

// ---------------------------------------------------------------------------------------------
// Mapping to pixels
// ---------------------------------------------------------------------------------------------

TEST(AxisMap, LinearCornersMapExactly) {
  struct Case {
    double lo, hi, p0, p1;
  };
  for (const Case& c :
       {Case{0.0, 1.0, 60.0, 700.0}, Case{0.013, 0.087, 0.1, 0.3}, Case{-3.0, 7.0, 287.5, 10.0},
        Case{-1e-6, 3e-7, -5.0, 5.0}, Case{1e5, 1e5 + 1.0, 33.3, 678.9},
        // 33.3 + (0.7 - 33.3) != 0.7 in binary: the naive affine form misses
        // this corner, so the map must be exact at t = 1 by construction.
        Case{0.0, 1.0, 33.3, 0.7}, Case{-1.1, 2.0, -1.1, -5.3}}) {
    const AxisMap m(Scale::kLinear, c.lo, c.hi, c.p0, c.p1);
    EXPECT_EQ(*m.to_pixel(c.lo), c.p0);
    EXPECT_EQ(*m.to_pixel(c.hi), c.p1);
    // Interior points: an affine map evaluated with a handful of roundings, each at most half
    // an ulp of the pixel magnitude.
    const double mid = *m.to_pixel(0.5 * (c.lo + c.hi));
    const double tol = 8.0 * kEps * std::max(std::abs(c.p0), std::abs(c.p1)) +
                       std::abs(c.p1 - c.p0) * 8.0 * kEps * std::abs(c.hi) / (c.hi - c.lo);
    EXPECT_TRUE(Near(0.5 * (c.p0 + c.p1), mid, tol));
  }
}

TEST(AxisMap, LogAxisMapsDecadesEvenly) {
  const AxisMap m(Scale::kLog10, 1e-7, 1e-3, 400.0, 0.0);
  EXPECT_EQ(*m.to_pixel(1e-7), 400.0);
  EXPECT_EQ(*m.to_pixel(1e-3), 0.0);
  // log10 is accurate to about an ulp of |log10 v| <= 7; relative to the 4-decade span that is
  // ~7 eps / 4 per term, times 400 px; a factor 8 covers the few operations.
  const double tol = 8.0 * 400.0 * 7.0 * kEps;
  for (int k = -7; k <= -3; ++k) {
    EXPECT_TRUE(Near(400.0 - 100.0 * (k + 7), *m.to_pixel(std::pow(10.0, k)), tol)) << k;
  }
  EXPECT_TRUE(Near(400.0 - 100.0 * std::log10(2.0), *m.to_pixel(2e-7), tol));
  EXPECT_FALSE(m.to_pixel(0.0).has_value());
  EXPECT_FALSE(m.to_pixel(-1e-5).has_value());
  EXPECT_FALSE(m.to_pixel(kNaN).has_value());
  EXPECT_FALSE(m.to_pixel(kInf).has_value());
}

TEST(AxisMap, FarValuesStayFinite) {
  const AxisMap m(Scale::kLinear, 0.0, 1.0, 0.0, 100.0);
  EXPECT_EQ(*m.to_pixel(1e300), 100.0 * AxisMap::kMaxFraction);
  EXPECT_EQ(*m.to_pixel(-1e300), -100.0 * AxisMap::kMaxFraction);
  EXPECT_FALSE(m.to_pixel(kNaN).has_value());
  EXPECT_THROW(AxisMap(Scale::kLog10, 0.0, 1.0, 0.0, 1.0), cmkf::Error);
  EXPECT_THROW(AxisMap(Scale::kLinear, 1.0, 1.0, 0.0, 1.0), cmkf::Error);
  EXPECT_THROW(AxisMap(Scale::kLinear, 0.0, 1.0, 5.0, 5.0), cmkf::Error);
}

// ---------------------------------------------------------------------------------------------
// Escaping
// ---------------------------------------------------------------------------------------------

TEST(XmlEscape, EscapesTheFiveSpecialCharacters) {
  EXPECT_EQ(xml_escape("a<b & \"c\" 'd' >"), "a&lt;b &amp; &quot;c&quot; &apos;d&apos; &gt;");
  EXPECT_EQ(xml_escape("&amp;"), "&amp;amp;");  // no double-unescaping shortcut
  EXPECT_EQ(xml_escape("σ χ² 10⁻⁶ ±3σ"), "σ χ² 10⁻⁶ ±3σ");
}

TEST(XmlEscape, ReplacesCharactersXmlForbids) {
  const std::string rep = "\xEF\xBF\xBD";
  EXPECT_EQ(xml_escape(std::string("a\x01z", 3)), "a" + rep + "z");
  EXPECT_EQ(xml_escape(std::string("a\0z", 3)), "a" + rep + "z");
  EXPECT_EQ(xml_escape("tab\tnl\n"), "tab\tnl\n");
  EXPECT_EQ(xml_escape("\xC3("), rep + "(");               // truncated sequence
  EXPECT_EQ(xml_escape("\xC0\xAF"), rep + rep);            // overlong '/'
  EXPECT_EQ(xml_escape("\xED\xA0\x80"), rep + rep + rep);  // surrogate
  EXPECT_EQ(xml_escape("\xFF"), rep);
  EXPECT_TRUE(valid_utf8(xml_escape("\xF5\x80\x80\x80 \xE2\x82")));
}

TEST(Render, EscapesEveryTextAndStaysWellFormed) {
  const std::string nasty = "a<b & \"c\" 'd'";
  const std::string escaped = "a&lt;b &amp; &quot;c&quot; &apos;d&apos;";
  Figure fig("esc");
  fig.set_title(nasty).set_caption(nasty);
  Plot& p = fig.panel();
  p.set_title(nasty).set_x_axis({nasty}).set_y_axis({nasty});
  const std::vector<double> x = {0, 1, 2};
  const std::vector<double> y = {1, 3, 2};
  p.add_line(x, y, {.legend = nasty});
  p.add_hline(2.5, {.legend = nasty, .label = nasty});
  RenderOptions opt;
  opt.font_family = "Font <\"x\">";
  const RenderResult r = render(fig, opt);
  EXPECT_TRUE(WellFormed(r.svg)) << r.svg;
  // figure title (text and <title>), caption (<desc>), panel title, two axis labels, two legend
  // entries, one reference-line label.
  EXPECT_EQ(count(r.svg, escaped), 9U) << r.svg;
  EXPECT_EQ(r.svg.find("a<b"), std::string::npos);
  EXPECT_NE(r.svg.find("Font &lt;&quot;x&quot;&gt;"), std::string::npos);
  EXPECT_EQ(r.caption, nasty);  // raw: the HTML generator escapes it for <figcaption>
}

TEST(WellFormedCheck, RejectsBrokenDocuments) {
  // The checker itself must be able to fail.
  EXPECT_FALSE(xml_error("<a><b></a></b>").empty());
  EXPECT_FALSE(xml_error("<a x=\"1\" x=\"2\"/>").empty());
  EXPECT_FALSE(xml_error("<a>1 < 2</a>").empty());
  EXPECT_FALSE(xml_error("<a>R&D</a>").empty());
  EXPECT_FALSE(xml_error("<a/><b/>").empty());
  EXPECT_FALSE(xml_error("<a y=1/>").empty());
  EXPECT_FALSE(xml_error("<a>").empty());
  EXPECT_TRUE(xml_error("<a x=\"&lt;&#955;\"><b/>t&amp;<c></c></a>\n").empty());
}

// ---------------------------------------------------------------------------------------------
// Rendering: determinism, robustness, references
// ---------------------------------------------------------------------------------------------

// A numpunct facet that would turn 0.5 into "0,5" and 1000 into "1.000" if anything consulted
// the global C++ locale.
struct CommaPunct : std::numpunct<char> {
  char do_decimal_point() const override { return ','; }
  char do_thousands_sep() const override { return '.'; }
  std::string do_grouping() const override { return "\3"; }
};

TEST(Render, IsDeterministic) {
  const RenderResult a = render(full_figure(42));
  const RenderResult b = render(full_figure(42));
  EXPECT_EQ(a.svg, b.svg);
  EXPECT_EQ(a.warnings, b.warnings);
  const Figure f = full_figure(42);
  EXPECT_EQ(render(f).svg, render(f).svg);

  const std::locale previous =
      std::locale::global(std::locale(std::locale::classic(), new CommaPunct));
  const RenderResult c = render(full_figure(42));
  std::locale::global(previous);
  EXPECT_EQ(a.svg, c.svg) << "output depends on the global locale";
  EXPECT_TRUE(WellFormed(a.svg));
  EXPECT_NE(a.svg, render(full_figure(43)).svg);  // the data does reach the output
}

TEST(Render, NonFiniteAndNonPositiveValuesAreSkippedWithWarnings) {
  Figure fig("bad");
  Plot& p = fig.panel();
  p.set_y_axis({"NEES", Scale::kLog10});
  const std::vector<double> x = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  const std::vector<double> y = {1, 2, kNaN, 4, kInf, -kInf, 0.0, -1.0, 9, 10};
  p.add_line(x, y, {.legend = "run"});
  p.add_markers(x, y);
  p.add_band(x, y, y);
  p.add_stems(x, y, {.baseline = 0.0});
  p.add_errorbars(x, y, y, y);
  p.add_hline(kNaN);
  p.add_hline(-2.0);
  const RenderResult r = render(fig);
  EXPECT_TRUE(WellFormed(r.svg));
  EXPECT_FALSE(contains_ci(r.svg, "nan")) << r.svg;
  EXPECT_FALSE(contains_ci(r.svg, "inf")) << r.svg;
  expect_warnings(r, {"line \"run\": 3 of 10 points skipped (NaN or Inf)",
                      "line \"run\": 2 of 10 points skipped (value <= 0 on a log axis)",
                      "markers #2: 3 of 10 points skipped (NaN or Inf)",
                      "band #3: 2 of 10 points skipped (value <= 0", "stems #4: 3 of 10",
                      "error bars #5: 3 of 10 points skipped (NaN or Inf)",
                      "y = nan skipped (NaN or Inf)", "y = -2 skipped (value <= 0 on a log axis)"});
  // The line breaks at every gap: runs {0,1}, {3}, {8,9} -> two polylines, one isolated point.
  EXPECT_EQ(polylines(r.svg).size(), 2U);
  EXPECT_TRUE(has_warning(r, "line \"run\": 1 of 10 points isolated")) << all_warnings(r);
  // The automatic range comes from the usable values only (1..10), so the drawn points lie
  // strictly inside the plot area, away from the frame by the padding.
  const Rect& a = r.plot_areas[0];
  for (const auto& line : polylines(r.svg)) {
    for (const PixelPoint& q : line) {
      EXPECT_GT(q.y, a.top + 1.0);
      EXPECT_LT(q.y, a.bottom - 1.0);
    }
  }
}

TEST(Render, EmptyFigureIsValidWithAWarning) {
  const RenderResult r = render(Figure("empty"));
  EXPECT_TRUE(WellFormed(r.svg)) << r.svg;
  EXPECT_THAT(r.warnings, ::testing::ElementsAre("panel (0,0): no series; drawn as empty axes"));
  ASSERT_EQ(r.plot_areas.size(), 1U);
  EXPECT_GT(r.plot_areas[0].right - r.plot_areas[0].left, 20.0);
  EXPECT_THAT(r.svg, HasSubstr(">0.0</text>"));  // default range [0, 1] with ticks
  EXPECT_THAT(r.svg, HasSubstr(">1.0</text>"));
  EXPECT_FALSE(contains_ci(r.svg, "nan"));

  Figure grid("grid", 2, 2);
  grid.panel(1, 1).set_y_axis({"log", Scale::kLog10});
  const RenderResult g = render(grid);
  EXPECT_TRUE(WellFormed(g.svg));
  EXPECT_EQ(g.warnings.size(), 4U);
  EXPECT_THAT(g.svg, HasSubstr(">10</text>"));  // default log range [1, 10]
}

TEST(Render, ConstantAndDegenerateDataGetAUsableRange) {
  Figure fig("flat", 1, 3);
  const std::vector<double> x = {0, 1, 2, 3};
  const std::vector<double> six = {6, 6, 6, 6};
  const std::vector<double> zero = {0, 0, 0, 0};
  const std::vector<double> nans = {kNaN, kNaN, kNaN, kNaN};
  fig.panel(0, 0).add_line(x, six);
  fig.panel(0, 1).add_line(six, zero);
  fig.panel(0, 2).set_y_axis({"", Scale::kLog10}).add_line(x, nans);
  const RenderResult r = render(fig);
  // Nearly constant data (differences at the rounding level) on both scales, and manual limits
  // one ulp apart: still drawn, never an exception from the tick generator.
  Figure near("near", 1, 3);
  near.panel(0, 0).add_line(x, std::vector<double>{1e6, 1e6 + 1e-9, 1e6, 1e6});
  near.panel(0, 1)
      .set_y_axis({"", Scale::kLog10})
      .add_line(x, std::vector<double>{1, 1 + 4 * kEps, 1, 1});
  near.panel(0, 2).set_y_axis({"", Scale::kLinear, 1.0, 1.0 + kEps});
  near.panel(0, 2).add_line(x, six);
  RenderResult nr;
  ASSERT_NO_THROW(nr = render(near));
  EXPECT_TRUE(WellFormed(nr.svg));
  expect_warnings(nr,
                  {"panel (0,0): all y values equal 1000000", "panel (0,1): all y values equal 1",
                   "panel (0,2): y axis range [1, 1.0000000000000002] cannot be drawn"});
  EXPECT_TRUE(WellFormed(r.svg));
  EXPECT_FALSE(contains_ci(r.svg, "nan"));
  expect_warnings(
      r, {"panel (0,0): all y values equal 6; range widened", "panel (0,1): all x values equal 6",
          "panel (0,1): all y values equal 0", "panel (0,2): no plottable data for the y axis"});
  // +-10 % around 6: the flat line sits at mid-height of panel (0,0).
  const auto lines = polylines(r.svg);
  ASSERT_GE(lines.size(), 1U);
  const Rect& a = r.plot_areas[0];
  // Output has two decimals: the written value is within 0.005 px (plus rounding) of the truth.
  EXPECT_TRUE(Near(0.5 * (a.top + a.bottom), lines[0][0].y, 0.005 + 1e-9));
}

TEST(Render, ManualLimitsClipAndUnusableLimitsAreIgnored) {
  Figure fig("clip", 1, 2);
  const std::vector<double> x = {-5, 15};
  const std::vector<double> y = {0.5, 0.5};
  Plot& p = fig.panel(0, 0);
  p.set_x_axis({"x", Scale::kLinear, 0.0, 10.0}).set_y_axis({"y", Scale::kLinear, 0.0, 1.0});
  p.add_line(x, y);
  Plot& q = fig.panel(0, 1);
  q.set_y_axis({"y", Scale::kLog10, 0.0, kNaN});
  q.set_x_axis({"x", Scale::kLinear, 3.0, 1.0});
  q.add_line(x, std::vector<double>{1.0, 100.0});
  const RenderResult r = render(fig);
  EXPECT_TRUE(WellFormed(r.svg));
  const auto lines = polylines(r.svg);
  ASSERT_EQ(lines.size(), 2U);
  const Rect& a = r.plot_areas[0];
  ASSERT_EQ(lines[0].size(), 2U);
  EXPECT_EQ(coord(lines[0][0].x), coord(a.left));  // clipped exactly at the frame
  EXPECT_EQ(coord(lines[0][1].x), coord(a.right));
  expect_warnings(r, {"panel (0,0), line #1: 2 of 2 points outside the axis limits",
                      "y axis manual min = 0 ignored (a log axis needs positive limits)",
                      "y axis manual max = nan ignored (not finite)",
                      "x axis manual limits min = 3 >= max = 1 ignored"});
}

// Tick labels along x, read back from the SVG: (centre x, estimated width) in panel order.
std::vector<std::pair<double, double>> x_tick_labels(const std::string& svg, const Rect& area,
                                                     double fs) {
  const std::string y = fmt::format("y=\"{}\">", coord(area.bottom + 4.0 + 3.0 + fs));
  std::vector<std::pair<double, double>> out;
  const std::regex re("<text x=\"([^\"]*)\" " + y + "([^<]*)</text>");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), re); it != std::sregex_iterator();
       ++it) {
    const double x = parse((*it)[1].str());
    if (x < area.left - 1.0 || x > area.right + 1.0) continue;  // another panel
    const std::string label = (*it)[2];
    const auto glyphs = std::count_if(label.begin(), label.end(), [](char c) {
      return (static_cast<unsigned char>(c) & 0xC0U) != 0x80U;
    });
    out.emplace_back(x, 0.6 * fs * static_cast<double>(glyphs));
  }
  return out;
}

// Labels are as dense as the axis allows and never collide: at least one em between the
// estimated extents, whether the panel is wide or narrow.
TEST(Render, TickLabelDensityFollowsTheAxisLength) {
  const std::vector<double> t = {0.0, 36000.0};
  const std::vector<double> v = {0.0, 1.0};
  for (const std::size_t cols : {1U, 3U}) {
    Figure fig("dense", 1, cols);
    for (std::size_t c = 0; c < cols; ++c) fig.panel(0, c).add_line(t, v);
    const RenderResult r = render(fig);
    const double fs = RenderOptions{}.font_size;
    const auto labels = x_tick_labels(r.svg, r.plot_areas[0], fs);
    SCOPED_TRACE(fmt::format("{} columns, {} labels", cols, labels.size()));
    EXPECT_GE(labels.size(), cols == 1 ? 6U : 2U);
    for (std::size_t i = 1; i < labels.size(); ++i) {
      const double gap =
          labels[i].first - labels[i - 1].first - 0.5 * (labels[i].second + labels[i - 1].second);
      EXPECT_GE(gap, fs) << "labels " << i - 1 << " and " << i << " crowd";
    }
  }
}

TEST(Render, DataCornersLandOnPlotCorners) {
  Figure fig("corners");
  Plot& p = fig.panel();
  p.set_x_axis({"t [s]", Scale::kLinear, 0.0, 10.0});
  p.set_y_axis({"|e| [m]", Scale::kLog10, 1e-3, 10.0});
  p.add_line(std::vector<double>{0.0, 10.0}, std::vector<double>{1e-3, 10.0});
  const RenderResult r = render(fig);
  EXPECT_TRUE(r.warnings.empty()) << all_warnings(r);
  const auto lines = polylines(r.svg);
  ASSERT_EQ(lines.size(), 1U);
  const Rect& a = r.plot_areas[0];
  const std::string expected = fmt::format("<polyline points=\"{},{} {},{}\"/>", coord(a.left),
                                           coord(a.bottom), coord(a.right), coord(a.top));
  EXPECT_THAT(r.svg, HasSubstr(expected));
}

TEST(Render, NoExternalReferences) {
  const Figure fig = full_figure(7);
  const RenderResult r = render(fig);
  std::string svg = r.svg;
  const std::string ns = "xmlns=\"http://www.w3.org/2000/svg\"";
  ASSERT_EQ(svg.find(ns), 5U);  // the namespace is required for a standalone .svg file
  svg.erase(svg.find(ns), ns.size());
  EXPECT_FALSE(contains_ci(svg, "http")) << svg;
  EXPECT_FALSE(contains_ci(svg, "href"));
  EXPECT_FALSE(contains_ci(svg, "<script"));
  EXPECT_FALSE(contains_ci(svg, "<image"));
  EXPECT_FALSE(contains_ci(svg, "<style"));
  EXPECT_FALSE(contains_ci(svg, "<foreignobject"));
  EXPECT_FALSE(contains_ci(svg, "@import"));
  // Every url() points at an internal id of this figure.
  const std::regex url(R"(url\(([^)]*)\))");
  std::size_t urls = 0;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), url); it != std::sregex_iterator();
       ++it, ++urls) {
    EXPECT_EQ((*it)[1].str().rfind("#full-", 0), 0U) << (*it)[0];
  }
  EXPECT_EQ(urls, 2U);
  // Every id is the figure id or derived from it.
  const std::regex id(R"( id="([^"]*)\")");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), id); it != std::sregex_iterator();
       ++it) {
    const std::string v = (*it)[1];
    EXPECT_TRUE(v == "full" || v.rfind("full-", 0) == 0) << v;
  }
  EXPECT_THAT(svg, HasSubstr("viewBox=\"0 0 720 "));
  EXPECT_THAT(svg, HasSubstr("<title id=\"full-title\">All series</title>"));
  EXPECT_THAT(svg, HasSubstr("<desc id=\"full-desc\">Every series type, both scales.</desc>"));
}

TEST(Render, CaptionCanBeKeptOutOfTheSvg) {
  RenderOptions opt;
  opt.embed_caption = false;
  const RenderResult r = render(full_figure(7), opt);
  EXPECT_EQ(r.svg.find("<desc"), std::string::npos);
  EXPECT_EQ(r.svg.find("<title"), std::string::npos);
  EXPECT_EQ(r.caption, "Every series type, both scales.");
  EXPECT_TRUE(WellFormed(r.svg));

  // Without a figure title the caption is the accessible name, and is not repeated in <desc>.
  Figure untitled("untitled");
  untitled.set_caption("Average NEES.");
  const RenderResult u = render(untitled);
  EXPECT_THAT(u.svg, HasSubstr("aria-labelledby=\"untitled-title\""));
  EXPECT_THAT(u.svg, HasSubstr("<title id=\"untitled-title\">Average NEES.</title>"));
  EXPECT_EQ(u.svg.find("<desc"), std::string::npos);
}

TEST(Render, MultiPanelSharesLayoutWithDistinctIds) {
  const RenderResult r = render(full_figure(1));
  ASSERT_EQ(r.plot_areas.size(), 2U);
  const Rect& a = r.plot_areas[0];
  const Rect& b = r.plot_areas[1];
  EXPECT_DOUBLE_EQ(a.right - a.left, b.right - b.left);
  EXPECT_EQ(a.top, b.top);
  EXPECT_EQ(a.bottom, b.bottom);
  EXPECT_LT(a.right, b.left);
  EXPECT_THAT(r.svg, HasSubstr("<clipPath id=\"full-clip-0-0\">"));
  EXPECT_THAT(r.svg, HasSubstr("<clipPath id=\"full-clip-0-1\">"));
  EXPECT_THAT(r.svg, HasSubstr("id=\"full-panel-0-1\""));
  // The colour cycle restarts in each panel: both first automatic series are Okabe-Ito blue.
  const std::size_t split = r.svg.find("id=\"full-panel-0-1\"");
  ASSERT_NE(split, std::string::npos);
  const std::string blue(color_hex(Color::kBlue));
  EXPECT_NE(r.svg.substr(0, split).find(blue), std::string::npos);
  EXPECT_NE(r.svg.substr(split).find(blue), std::string::npos);
  Figure f("f", 2, 3);
  EXPECT_NO_THROW(f.panel(1, 2));
  EXPECT_THROW(f.panel(2, 0), std::out_of_range);
  EXPECT_THROW(f.panel(0, 3), std::out_of_range);
}

TEST(Render, LegendColoursAndStyles) {
  Figure fig("leg");
  Plot& p = fig.panel();
  const std::vector<double> x = {0, 1, 2};
  p.add_band(x, std::vector<double>{-1, 0, -1}, std::vector<double>{1, 2, 1}, {.legend = "band"});
  p.add_line(x, std::vector<double>{0, 1, 0}, {.legend = "first"});
  p.add_line(x, std::vector<double>{1, 0, 1}, {.legend = "second", .dash = Dash::kDashed});
  p.add_hline(0.5, {.legend = "bound"});
  p.set_legend(LegendPosition::kBottomLeft);
  const RenderResult r = render(fig);
  EXPECT_TRUE(WellFormed(r.svg));
  // Line and legend sample each: Okabe-Ito blue then vermillion, reference lines black.
  EXPECT_EQ(count(r.svg, "stroke=\"#0072B2\""), 2U);
  EXPECT_EQ(count(r.svg, "stroke=\"#D55E00\" stroke-width=\"1.5\" stroke-dasharray=\"6 3.75\""),
            2U);
  EXPECT_EQ(count(r.svg, "stroke=\"#000000\" stroke-width=\"1.2\" stroke-dasharray"), 2U);
  // The band takes the colour of the line after it without advancing the cycle (band + legend).
  EXPECT_EQ(count(r.svg, "fill=\"#0072B2\" fill-opacity=\"0.2\""), 2U);
  for (const char* t : {">band</text>", ">first</text>", ">second</text>", ">bound</text>"}) {
    EXPECT_THAT(r.svg, HasSubstr(t));
  }
  EXPECT_EQ(color_hex(palette_color(kPaletteSize)), color_hex(Color::kBlue));  // cycle wraps
}

TEST(Render, LegendAutoPlacementAvoidsTheData) {
  // A line hugging the top edge: the automatic legend must go to a bottom corner.
  Figure fig("auto");
  Plot& p = fig.panel();
  std::vector<double> x, y;
  for (int k = 0; k <= 100; ++k) {
    x.push_back(k);
    y.push_back(k == 0 || k == 100 ? 0.0 : 1.0);
  }
  p.add_line(x, y, {.legend = "data"});
  const RenderResult r = render(fig);
  const std::regex box(R"re(<g>\n<rect x="([^"]*)" y="([^"]*)")re");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.svg, m, box)) << r.svg;
  EXPECT_GT(parse(m[2].str()), 0.5 * (r.plot_areas[0].top + r.plot_areas[0].bottom));
}

TEST(Render, ErrorBarsOnLogAxisReachingZeroAreDrawnToTheBottom) {
  Figure fig("cp");
  Plot& p = fig.panel();
  p.set_y_axis({"P(miss)", Scale::kLog10});
  const std::vector<double> x = {1, 2, 3, 4};
  const std::vector<double> y = {0.02, 0.1, 0.3, 0.0};
  const std::vector<double> lo = {0.0, 0.05, 0.35, 0.0};   // a zero lower bound,
  const std::vector<double> up = {0.06, 0.2, 0.25, 0.04};  // a reversed interval, k = 0
  p.add_errorbars(x, y, lo, up);
  const RenderResult r = render(fig);
  EXPECT_TRUE(WellFormed(r.svg));
  expect_warnings(r, {"2 of 4 intervals reaching 0 or below on a log axis",
                      "1 of 4 intervals with lower > upper",
                      // The zero estimate loses its marker, not its interval.
                      "1 of 4 points skipped (value <= 0 on a log axis)"});
  const std::size_t bars = r.svg.find("<path fill=\"none\" stroke=\"#0072B2\"");
  ASSERT_NE(bars, std::string::npos);
  const std::string bar_path = r.svg.substr(bars, r.svg.find("/>", bars) - bars);
  EXPECT_EQ(count(bar_path, "V" + coord(r.plot_areas[0].bottom)), 2U) << bar_path;
}

TEST(Render, BandIsSplitAtGaps) {
  Figure fig("band");
  std::vector<double> x, lo, up;
  for (int k = 0; k < 20; ++k) {
    x.push_back(k);
    lo.push_back(k == 10 ? kNaN : -1.0 - 0.1 * k);
    up.push_back(1.0 + 0.1 * k);
  }
  fig.panel().add_band(x, lo, up, {.outline = true});
  const RenderResult r = render(fig);
  EXPECT_TRUE(WellFormed(r.svg));
  const auto polys = elements(r.svg, "polygon");
  ASSERT_EQ(polys.size(), 2U);
  EXPECT_EQ(polys[0].size(), 20U);  // 10 upper + 10 lower vertices
  EXPECT_EQ(polys[1].size(), 18U);
  EXPECT_EQ(polylines(r.svg).size(), 4U);  // outlines: two edges per piece
}

// ---------------------------------------------------------------------------------------------
// Decimation
// ---------------------------------------------------------------------------------------------

TEST(Decimation, KeepsFirstLastAndExtremaOfEveryColumn) {
  std::mt19937_64 rng(0xdec1'3a7eULL);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<PixelPoint> pts;
  double x = 0.0;
  for (int k = 0; k < 20000; ++k) {
    x += 0.02 * u(rng);
    pts.push_back({x, 100.0 * u(rng)});
  }
  const double col_px = 1.0;
  const auto keep = decimate_m4(pts, col_px);
  ASSERT_TRUE(std::is_sorted(keep.begin(), keep.end()));
  ASSERT_EQ(std::adjacent_find(keep.begin(), keep.end()), keep.end());
  const std::set<std::size_t> kept(keep.begin(), keep.end());
  std::map<double, std::vector<std::size_t>> columns;
  for (std::size_t i = 0; i < pts.size(); ++i) columns[std::floor(pts[i].x / col_px)].push_back(i);
  EXPECT_LE(keep.size(), 4 * columns.size());
  for (const auto& [c, idx] : columns) {
    const auto [mn, mx] = std::minmax_element(idx.begin(), idx.end(),
                                              [&](auto a, auto b) { return pts[a].y < pts[b].y; });
    for (const std::size_t i : {idx.front(), idx.back(), *mn, *mx}) {
      EXPECT_EQ(kept.count(i), 1U) << "column " << c << " index " << i;
    }
  }
  EXPECT_TRUE(decimate_m4(std::vector<PixelPoint>{}, 1.0).empty());
  EXPECT_THROW(decimate_m4(pts, 0.0), cmkf::Error);
}

// A 36 000-point series (one hour at 10 Hz) with a spike: the decimated SVG is small, and for
// every pixel column the drawn vertical extent is the same as without decimation.
TEST(Decimation, LongSeriesIsSmallAndKeepsItsShape) {
  std::mt19937_64 rng(0x36000ULL);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<double> t, y;
  for (int k = 0; k < 36000; ++k) {
    t.push_back(0.1 * k);
    y.push_back(std::sin(k * 1e-3) + 0.1 * n01(rng) + (k == 12345 ? 8.0 : 0.0));
  }
  auto make = [&] {
    Figure fig("long");
    fig.panel().set_x_axis({"time [s]"}).set_y_axis({"innovation [m/s]"}).add_line(t, y);
    return fig;
  };
  RenderOptions full;
  full.decimation.enabled = false;
  const RenderResult dec = render(make());
  const RenderResult raw = render(make(), full);
  const auto dl = polylines(dec.svg);
  const auto rl = polylines(raw.svg);
  ASSERT_EQ(dl.size(), 1U);
  ASSERT_EQ(rl.size(), 1U);
  EXPECT_EQ(rl[0].size(), 36000U);
  const Rect& a = dec.plot_areas[0];
  const double columns = std::ceil(a.right - a.left) + 1.0;
  EXPECT_LE(static_cast<double>(dl[0].size()), 4.0 * columns);
  // About 14 bytes per written point plus a fixed overhead for axes and labels.
  EXPECT_LT(dec.svg.size(), static_cast<std::size_t>(14.0 * 4.0 * columns) + 8000U)
      << dec.svg.size();
  EXPECT_LT(dec.svg.size() * 10, raw.svg.size());
  // Vertical extent of the drawn points per pixel column. The written x is rounded to 0.01 px,
  // which can move a point across a column boundary, so each window is widened by 0.006 px on
  // both sides: with ~0.018 px between points, a widening sliver holds at most one point, and
  // that point is the first or last of its true column, which M4 always keeps. Hence the
  // windowed extents of the decimated and of the full polyline must agree exactly.
  auto extents = [](const std::vector<PixelPoint>& pts, double c) {
    const auto by_x = [](const PixelPoint& p, double v) { return p.x < v; };
    auto it = std::lower_bound(pts.begin(), pts.end(), c - 0.006, by_x);
    std::pair<double, double> e{kInf, -kInf};
    for (; it != pts.end() && it->x <= c + 1.006; ++it) {
      e = {std::min(e.first, it->y), std::max(e.second, it->y)};
    }
    return e;
  };
  ASSERT_TRUE(std::is_sorted(rl[0].begin(), rl[0].end(),
                             [](const PixelPoint& p, const PixelPoint& q) { return p.x < q.x; }));
  // The premise: points 0.012..0.03 px apart (several per column, at most one per sliver).
  const double spacing = (rl[0].back().x - rl[0].front().x) / static_cast<double>(rl[0].size() - 1);
  EXPECT_GT(spacing, 0.012);
  EXPECT_LT(spacing, 0.03);
  for (double c = std::floor(a.left); c <= a.right; c += 1.0) {
    const auto d = extents(dl[0], c);
    const auto f = extents(rl[0], c);
    EXPECT_EQ(d, f) << "column " << c << ": decimated [" << d.first << ", " << d.second
                    << "] vs full [" << f.first << ", " << f.second << "]";
  }
  const auto by_y = [](const PixelPoint& p, const PixelPoint& q) { return p.y < q.y; };
  EXPECT_EQ(std::min_element(dl[0].begin(), dl[0].end(), by_y)->y,
            std::min_element(rl[0].begin(), rl[0].end(), by_y)->y);  // the spike
  EXPECT_EQ(dl[0].front().x, rl[0].front().x);
  EXPECT_EQ(dl[0].back().x, rl[0].back().x);
}

// ---------------------------------------------------------------------------------------------
// Preconditions
// ---------------------------------------------------------------------------------------------

TEST(Preconditions, ProgrammingErrorsThrowWithTheOffendingValue) {
  Plot p;
  const std::vector<double> three = {1, 2, 3};
  const std::vector<double> two = {1, 2};
  try {
    p.add_line(three, two);
    ADD_FAILURE() << "no throw";
  } catch (const cmkf::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("y has 2 values but x has 3"));
  }
  EXPECT_THROW(p.add_band(three, three, two), cmkf::Error);
  EXPECT_THROW(p.add_errorbars(three, three, three, two), cmkf::Error);
  EXPECT_THROW(p.add_line(three, three, {.width = 0.0}), cmkf::Error);
  EXPECT_THROW(p.add_band(three, three, three, {.opacity = 1.5}), cmkf::Error);
  EXPECT_THROW(p.add_stems(three, three, {.baseline = kNaN}), cmkf::Error);
  EXPECT_THROW(p.add_hline(1.0, {.width = -1.0}), cmkf::Error);
  EXPECT_TRUE(p.series().empty());
  for (const char* bad : {"", "1abc", "a b", "a\"b", "a#b", "a.b"}) {
    EXPECT_THROW(Figure{bad}, cmkf::Error) << bad;
  }
  EXPECT_THROW(Figure("ok", 0, 1), cmkf::Error);
  EXPECT_THROW(Figure("ok", 1, Figure::kMaxGrid + 1), cmkf::Error);
  RenderOptions opt;
  opt.width = 30.0;
  try {
    (void)render(Figure("small"), opt);
    ADD_FAILURE() << "no throw";
  } catch (const cmkf::Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("width 30"));
  }
  opt = {};
  opt.decimation.column_px = kNaN;
  EXPECT_THROW((void)render(Figure("ok"), opt), cmkf::Error);
  Figure fig("pad");
  fig.panel().x_axis().padding = -0.1;
  EXPECT_THROW((void)render(fig), cmkf::Error);
}

}  // namespace
}  // namespace cmkf::reports
