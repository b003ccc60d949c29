#pragma once
// Strict reading of TOML tables: each accessor checks type, length and range and throws an
// io::InputError at the node's own file and line; finish() rejects any key nobody read.
#include <toml++/toml.h>
#include <array>
#include <set>
#include <string>
#include <vector>

#include "cmkf/format/input_error.hpp"

namespace cmkf::mc::detail {

inline std::string source_name(const toml::source_region& r, const std::string& fallback) {
  return r.path ? *r.path : fallback;
}

[[noreturn]] inline void fail_at(const toml::node& n, const std::string& fallback,
                                 const std::string& what) {
  throw io::InputError(source_name(n.source(), fallback), static_cast<long>(n.source().begin.line),
                   what);
}

/// Reads the keys of one table; `prefix` is its dotted path ("" at top level, "truth.").
class TableReader {
 public:
  TableReader(const toml::table& t, std::string prefix, std::string fallback_source)
      : t_(t), prefix_(std::move(prefix)), src_(std::move(fallback_source)) {}

  const toml::node* find(const std::string& key) {
    seen_.insert(key);
    return t_.get(key);
  }

  bool number(const std::string& key, double& out, double lo, bool lo_open, double hi = 1e300) {
    const toml::node* n = find(key);
    if (!n) return false;
    out = as_number(*n, prefix_ + key);
    check_range(*n, prefix_ + key, out, lo, lo_open, hi);
    return true;
  }

  template <std::size_t K>
  bool numbers(const std::string& key, std::array<double, K>& out, double lo, bool lo_open,
               double hi = 1e300) {
    const toml::node* n = find(key);
    if (!n) return false;
    const toml::array* a = n->as_array();
    if (!a || a->size() != K)
      fail_at(*n, src_, fmt::format("{} must be an array of {} numbers", prefix_ + key, K));
    for (std::size_t i = 0; i < K; ++i) {
      const toml::node& e = *a->get(i);
      const std::string name = fmt::format("{}{}[{}]", prefix_, key, i);
      out[i] = as_number(e, name);
      check_range(e, name, out[i], lo, lo_open, hi);
    }
    return true;
  }

  /// An array of any length (possibly empty) of numbers, each in range.
  bool number_list(const std::string& key, std::vector<double>& out, double lo, bool lo_open) {
    const toml::node* n = find(key);
    if (!n) return false;
    const toml::array* a = n->as_array();
    if (!a) fail_at(*n, src_, fmt::format("{} must be an array of numbers", prefix_ + key));
    out.clear();
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      const std::string name = fmt::format("{}{}[{}]", prefix_, key, i);
      out.push_back(as_number(e, name));
      check_range(e, name, out.back(), lo, lo_open, 1e300);
    }
    return true;
  }

  bool string(const std::string& key, std::string& out) {
    const toml::node* n = find(key);
    if (!n) return false;
    const auto v = n->value<std::string>();
    if (!n->is_string() || !v) fail_at(*n, src_, fmt::format("{} must be a string", prefix_ + key));
    out = *v;
    return true;
  }

  /// A string, or a non-empty array of strings (returned as a list of one or more).
  bool string_or_list(const std::string& key, std::vector<std::string>& out) {
    const toml::node* n = find(key);
    if (!n) return false;
    const std::string what =
        fmt::format("{} must be a string or a non-empty array of strings", prefix_ + key);
    out.clear();
    if (const auto v = n->value<std::string>(); n->is_string() && v) {
      out.push_back(*v);
      return true;
    }
    const toml::array* a = n->as_array();
    if (!a || a->empty()) fail_at(*n, src_, what);
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      const auto v = e.value<std::string>();
      if (!e.is_string() || !v) fail_at(e, src_, what);
      out.push_back(*v);
    }
    return true;
  }

  bool integer(const std::string& key, std::int64_t& out, std::int64_t lo, std::int64_t hi) {
    const toml::node* n = find(key);
    if (!n) return false;
    if (!n->is_integer()) fail_at(*n, src_, fmt::format("{} must be an integer", prefix_ + key));
    out = *n->value<std::int64_t>();
    if (out < lo || out > hi)
      fail_at(*n, src_, fmt::format("{} must be in [{}, {}], got {}", prefix_ + key, lo, hi, out));
    return true;
  }

  /// Sub-table, or nullptr when absent. Fails if the key holds something else.
  const toml::table* table(const std::string& key) {
    const toml::node* n = find(key);
    if (!n) return nullptr;
    if (!n->is_table()) fail_at(*n, src_, fmt::format("{} must be a table", prefix_ + key));
    return n->as_table();
  }

  /// Every key of the table must have been read.
  void finish() const {
    for (auto&& [k, v] : t_) {
      if (!seen_.count(std::string(k.str())))
        fail_at(v, src_, fmt::format("unknown key '{}{}'", prefix_, k.str()));
    }
  }

  const std::string& source() const { return src_; }
  const std::string& prefix() const { return prefix_; }

 private:
  double as_number(const toml::node& n, const std::string& name) const {
    if (!n.is_number()) fail_at(n, src_, fmt::format("{} must be a number", name));
    const double v = *n.value<double>();
    if (!std::isfinite(v)) fail_at(n, src_, fmt::format("{} must be finite, got {}", name, v));
    return v;
  }
  void check_range(const toml::node& n, const std::string& name, double v, double lo, bool lo_open,
                   double hi) const {
    if (lo_open ? !(v > lo) : !(v >= lo))
      fail_at(n, src_, fmt::format("{} must be {} {}, got {}", name, lo_open ? ">" : ">=", lo, v));
    if (v > hi) fail_at(n, src_, fmt::format("{} must be <= {}, got {}", name, hi, v));
  }

  const toml::table& t_;
  std::string prefix_;
  std::string src_;
  std::set<std::string> seen_;
};

/// Applies one `KEY=VALUE` overlay (dotted key, TOML value) to `root`. `index` is the
/// 1-based position of the --set option, used as its source name `--set[index]`.
void apply_override(toml::table& root, const std::string& assignment, int index);

}  // namespace cmkf::mc::detail
