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

}  // namespace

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
      if (!pa || pa->size() != 2 || !pa->get(0)->is_number() || !pa->get(1)->is_number())
        fail_node(p, src, "each window must be [start, end] in seconds");
      const double a = *pa->get(0)->value<double>(), b = *pa->get(1)->value<double>();
      if (!(a >= 0.0 && b > a && std::isfinite(b)))
        fail_node(p, src, fmt::format("window [{}, {}] must satisfy 0 <= start < end", a, b));
      r.windows.emplace_back(a, b);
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
