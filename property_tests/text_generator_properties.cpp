// Self-checks of the CSV and TOML text generators (generators.hpp) against reference oracles,
// independent of the project's parsers: parser_properties.cpp trusts each invalid case's
// `bad_line` when it requires the parsers (and the CLI) to name exactly that line, so the
// generators are pinned here first. The TOML oracle is toml++ itself (syntax) plus the schema
// of docs/cli.md, "Scenario keys"; the CSV oracle is the small reader below. They are not counted
// among the library's properties.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <toml++/toml.h>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "generators.hpp"
#include "support.hpp"

namespace cmkf::property {
namespace {

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream is(text);
  for (std::string line; std::getline(is, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    out.push_back(
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

/// Reference CSV reader: header must equal the columns; each row has as many fields, each a
/// complete finite decimal (std::from_chars, general format); time advances by the same dt
/// (relative 1e-9). Returns the first defective line (0 if none) and the rows.
struct CsvResult {
  int bad_line = 0;
  std::vector<std::vector<double>> rows;
};

CsvResult read_csv(const std::string& text, const std::vector<std::string>& columns) {
  CsvResult r;
  const auto lines = split_lines(text);
  if (lines.empty() || split_fields(lines[0]) != columns) {
    r.bad_line = 1;
    return r;
  }
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const auto f = split_fields(lines[i]);
    const int line = static_cast<int>(i) + 1;
    if (f.size() != columns.size()) {
      r.bad_line = line;
      return r;
    }
    std::vector<double> row;
    for (const auto& cell : f) {
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
      if (cell.empty() || ec != std::errc() || ptr != cell.data() + cell.size() ||
          !std::isfinite(v)) {
        r.bad_line = line;
        return r;
      }
      row.push_back(v);
    }
    if (r.rows.size() >= 2) {
      const double dt = r.rows[1][0] - r.rows[0][0];
      const double step = row[0] - r.rows.back()[0];
      if (!(std::abs(step - dt) <= 1e-9 * std::abs(dt))) {
        r.bad_line = line;
        return r;
      }
    } else if (r.rows.size() == 1 && !(row[0] > r.rows[0][0])) {
      r.bad_line = line;
      return r;
    }
    r.rows.push_back(std::move(row));
  }
  return r;
}

/// Schema check of a parsed scenario (the scenario keys and [campaign]): unknown keys, wrong types,
/// wrong array lengths, non-positive values, strings outside their choices and integers outside
/// their range; returns the first defective line (0 if none).
int first_schema_defect(const toml::table& root) {
  std::map<std::string, TomlKey> schema;
  for (const auto& k : scenario_schema())
    schema[k.table.empty() ? k.key : k.table + "." + k.key] = k;
  int first = 0;
  auto flag = [&](const toml::node& n) {
    const int line = static_cast<int>(n.source().begin.line);
    if (first == 0 || line < first) first = line;
  };
  auto positive = [](const toml::node& n) {
    const auto v = n.value<double>();
    return v && std::isfinite(*v) && *v > 0.0;
  };
  std::function<void(const toml::table&, const std::string&)> walk =
      [&](const toml::table& t, const std::string& prefix) {
        for (auto&& [key, node] : t) {
          const std::string path =
              prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
          if (const auto* sub = node.as_table()) {
            if (path == "truth" || path == "truth.profile" || path == "filter" ||
                path == "campaign") {
              walk(*sub, path);
            } else {
              flag(node);
            }
            continue;
          }
          const auto it = schema.find(path);
          if (it == schema.end()) {
            flag(node);
            continue;
          }
          const TomlKey& k = it->second;
          if (k.is_string) {
            const auto v = node.value<std::string>();
            if (!node.is_string() || !v ||
                std::find(k.choices.begin(), k.choices.end(), *v) == k.choices.end())
              flag(node);
          } else if (k.is_integer) {
            const auto v = node.value<std::int64_t>();
            if (!node.is_integer() || !v || *v < k.lo || *v > k.hi) flag(node);
          } else if (k.length == 0) {
            if (!node.is_number()) {
              flag(node);
            } else if (k.key == "radius" ? !(*node.value<double>() >= 0.0) : !positive(node)) {
              flag(node);
            }
          } else {
            const auto* arr = node.as_array();
            if (!arr || static_cast<int>(arr->size()) != k.length) {
              flag(node);
            } else {
              for (auto&& e : *arr)
                if (!e.is_number() || !positive(e)) flag(node);
            }
          }
        }
      };
  walk(root, "");
  return first;
}

// Valid CSV files read back exactly (every value round-trips through 17 digits); every
// invalid one is refused by the reference reader at exactly the line the generator recorded.
RC_GTEST_PROP(TextGeneratorsProperty, CsvOracleAgreesWithGenerator, ()) {
  const auto file = *rc::gen::element(CsvFile::Imu, CsvFile::Fixes, CsvFile::Truth);
  const auto valid = *valid_csv(file);
  const CsvResult v = read_csv(valid.text, csv_columns(file));
  RC_ASSERT(v.bad_line == 0);
  RC_ASSERT(v.rows == valid.rows);
  const auto invalid = *invalid_csv(file);
  RC_TAG(invalid.defect);
  const CsvResult w = read_csv(invalid.text, csv_columns(file));
  RC_LOG() << "reference reader: line " << w.bad_line << "\n";
  RC_ASSERT(w.bad_line == invalid.bad_line);
}

// Valid scenarios parse (toml++) and pass the schema; syntax-invalid ones fail to parse at the
// recorded line (or later, for an unclosed multi-line array); schema-invalid ones parse but the
// schema check flags exactly the recorded line.
RC_GTEST_PROP(TextGeneratorsProperty, TomlOracleAgreesWithGenerator, ()) {
  const auto valid = *valid_toml();
  try {
    const toml::table t = toml::parse(valid.text, valid.file);
    RC_ASSERT(first_schema_defect(t) == 0);
  } catch (const toml::parse_error& e) {
    RC_FAIL(std::string("valid scenario does not parse: ") + std::string(e.description()) +
            " at line " + std::to_string(e.source().begin.line));
  }
  const auto invalid = *invalid_toml();
  RC_TAG(invalid.defect);
  try {
    const toml::table t = toml::parse(invalid.text, invalid.file);
    RC_ASSERT(!invalid.syntax_error);
    const int line = first_schema_defect(t);
    RC_LOG() << "schema defect at line " << line << "\n";
    RC_ASSERT(line == invalid.bad_line);
  } catch (const toml::parse_error& e) {
    const auto line = static_cast<int>(e.source().begin.line);
    RC_LOG() << "toml++: " << e.description() << " at line " << line << "\n";
    RC_ASSERT(invalid.syntax_error);
    if (invalid.line_is_lower_bound) {
      RC_ASSERT(line >= invalid.bad_line);
    } else {
      RC_ASSERT(line == invalid.bad_line);
    }
  }
}

}  // namespace
}  // namespace cmkf::property
