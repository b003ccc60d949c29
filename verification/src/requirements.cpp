#include <fmt/format.h>
#include <fmt/ranges.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "checks.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/text_file.hpp"
#include "cmkf/verification/alpha.hpp"
#include "cmkf/verification/evidence.hpp"

namespace cmkf::verification {

namespace {

[[noreturn]] void fail_node(const toml::node& n, const std::string& src, const std::string& what) {
  throw io::InputError(n.source().path ? *n.source().path : src,
                       static_cast<long>(n.source().begin.line), what);
}

std::string read_string(const toml::table& t, const char* key, const std::string& src,
                        const toml::node& where) {
  const toml::node* n = t.get(key);
  if (!n) fail_node(where, src, fmt::format("requirement is missing '{}'", key));
  if (!n->is_string()) fail_node(*n, src, fmt::format("'{}' must be a string", key));
  return *n->value<std::string>();
}

// A window bound: a number (seconds) or a string, a fraction of the record's duration
// written "a/b", "p%" or a decimal in [0, 1] ("1/6", "50%", "1").
io::WindowBound read_bound(const toml::node& n, const std::string& src) {
  if (n.is_number()) {
    const double v = *n.value<double>();
    if (!(std::isfinite(v) && v >= 0.0))
      fail_node(n, src, fmt::format("window bound {} s must be finite and >= 0", v));
    return {v, false};
  }
  if (!n.is_string())
    fail_node(n, src,
              "a window bound is seconds (a number) or a fraction of the record (\"1/6\", "
              "\"50%\", \"1\")");
  const std::string text = *n.value<std::string>();
  const auto number = [&](const std::string& t) {
    double v = 0.0;
    std::size_t used = 0;
    try {
      v = std::stod(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != t.size() || !std::isfinite(v))
      fail_node(n, src,
                fmt::format("window bound \"{}\" is not a fraction of the record (\"1/6\", "
                            "\"50%\", \"1\")",
                            text));
    return v;
  };
  double f = 0.0;
  if (const auto slash = text.find('/'); slash != std::string::npos) {
    const double den = number(text.substr(slash + 1));
    if (!(den > 0.0))
      fail_node(n, src, fmt::format("window bound \"{}\": divides by {}", text, den));
    f = number(text.substr(0, slash)) / den;
  } else if (!text.empty() && text.back() == '%') {
    f = number(text.substr(0, text.size() - 1)) / 100.0;
  } else {
    f = number(text);
  }
  if (!(f >= 0.0 && f <= 1.0))
    fail_node(n, src,
              fmt::format("window bound \"{}\" = {:g} of the record must lie in [0, 1]", text, f));
  return {f, true};
}

}  // namespace

void resolve_windows(RequirementSet& set, double duration) {
  for (io::Requirement& r : set.requirements) {
    if (r.given_windows.empty()) continue;  // a set built in code: its windows are seconds
    r.windows.clear();
    for (const auto& [a, b] : r.given_windows) {
      const auto at = [duration](const io::WindowBound& x) {
        return x.of_record ? x.value * duration : x.value;
      };
      r.windows.emplace_back(at(a), at(b));
    }
  }
}

RequirementSet parse_requirements(const std::string& text, const std::string& src) {
  toml::table root;
  try {
    root = toml::parse(text, std::string_view(src));
  } catch (const toml::parse_error& e) {
    throw io::InputError(src, static_cast<long>(e.source().begin.line),
                         std::string(e.description()));
  }
  RequirementSet set;
  set.source = src;
  set.applied_as = src;
  set.text = text;
  for (auto&& [k, v] : root) {
    if (k.str() != "alpha_family" && k.str() != "requirement")
      fail_node(v, src, fmt::format("unknown key '{}'", k.str()));
  }
  if (const toml::node* a = root.get("alpha_family")) {
    if (!a->is_number()) fail_node(*a, src, "alpha_family must be a number");
    set.alpha_family = *a->value<double>();
    if (const std::string why = alpha_problem("alpha_family", set.alpha_family); !why.empty())
      fail_node(*a, src, why);
  }
  const toml::node* reqs = root.get("requirement");
  if (!reqs || !reqs->is_array_of_tables())
    throw io::InputError(src, 0, "no [[requirement]] tables");
  for (const toml::node& n : *reqs->as_array()) {
    const toml::table& t = *n.as_table();
    static const std::vector<std::string> keys{"id",      "statement", "method",    "check",
                                               "windows", "level",     "applies_to"};
    for (auto&& [k, v] : t)
      if (std::find(keys.begin(), keys.end(), std::string(k.str())) == keys.end())
        fail_node(v, src, fmt::format("unknown requirement key '{}'", k.str()));
    io::Requirement r;
    r.id = read_string(t, "id", src, n);
    r.statement = read_string(t, "statement", src, n);
    r.method = read_string(t, "method", src, n);
    r.check = read_string(t, "check", src, n);
    r.level = read_string(t, "level", src, n);
    r.applies_to = read_string(t, "applies_to", src, n);
    if (!find_check(r.check))
      fail_node(
          *t.get("check"), src,
          fmt::format("unknown check '{}' (known: {})", r.check, fmt::join(known_checks(), ", ")));
    if (r.applies_to != "all" && r.applies_to != "adaptive")
      fail_node(*t.get("applies_to"), src, "applies_to must be \"all\" or \"adaptive\"");
    for (const auto& other : set.requirements)
      if (other.id == r.id) fail_node(*t.get("id"), src, fmt::format("duplicate id '{}'", r.id));
    const toml::node* w = t.get("windows");
    if (!w || !w->is_array() || w->as_array()->empty())
      fail_node(w ? *w : n, src, "windows must be a non-empty array of [start, end] pairs");
    for (const toml::node& p : *w->as_array()) {
      const toml::array* pa = p.as_array();
      if (!pa || pa->size() != 2)
        fail_node(p, src, "each window must be [start, end]: seconds, or fractions of the record");
      const io::WindowBound a = read_bound(*pa->get(0), src), b = read_bound(*pa->get(1), src);
      // Bounds of one kind are ordered here; a mixed window is ordered on the record.
      if (a.of_record == b.of_record && !(b.value > a.value))
        fail_node(p, src,
                  fmt::format("window [{:g}, {:g}]{} must satisfy 0 <= start < end", a.value,
                              b.value, a.of_record ? " (of the record)" : ""));
      r.given_windows.emplace_back(a, b);
      // Seconds until resolved against a record (resolve_windows).
      r.windows.emplace_back(a.of_record ? 0.0 : a.value, b.of_record ? 0.0 : b.value);
    }
    r.windows_line = static_cast<long>(w->source().begin.line);
    set.requirements.push_back(std::move(r));
  }
  return set;
}

RequirementSet load_requirements(const std::string& name) {
  RequirementSet set = name == "builtin"
                           ? parse_requirements(builtin_requirements_toml(), "requirements.toml")
                           : parse_requirements(io::read_text_file(name), name);
  set.applied_as = name;
  return set;
}

}  // namespace cmkf::verification
