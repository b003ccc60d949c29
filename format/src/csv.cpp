#include "cmkf/format/csv.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "cmkf/format/input_error.hpp"
#include "cmkf/format/text_file.hpp"

namespace cmkf::io {

namespace {

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  for (;;) {
    const auto comma = line.find(',', start);
    cells.push_back(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

}  // namespace

namespace {

// One parser for both forms: with `expected` the header must match exactly and empty cells are
// errors; without it any unique header is taken and empty cells read as NaN.
CsvTable parse(const std::string& text, const std::string& source,
               const std::vector<std::string>* expected) {
  CsvTable t;
  t.path = source;
  std::istringstream in(text);
  std::string line;
  long lineno = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++lineno;
    std::string_view v = line;
    if (!v.empty() && v.back() == '\r') v.remove_suffix(1);
    if (!have_header) {
      const auto cells = split(v);
      std::vector<std::string> got;
      for (auto c : cells) got.emplace_back(trim(c));
      if (expected && got != *expected)
        throw InputError(source, lineno,
                         fmt::format("wrong header '{}', expected '{}'", std::string(v),
                                     fmt::join(*expected, ",")));
      for (std::size_t i = 0; i < got.size(); ++i) {
        if (got[i].empty())
          throw InputError(source, lineno, fmt::format("empty column name {}", i + 1));
        for (std::size_t j = 0; j < i; ++j)
          if (got[i] == got[j])
            throw InputError(source, lineno, fmt::format("duplicate column '{}'", got[i]));
      }
      t.header = got;
      have_header = true;
      continue;
    }
    if (trim(v).empty()) {
      // Only trailing empty lines are tolerated.
      std::string rest;
      while (std::getline(in, rest)) {
        ++lineno;
        if (!trim(rest).empty()) throw InputError(source, lineno - 1, "empty line inside data");
      }
      break;
    }
    const auto cells = split(v);
    const std::vector<std::string>& names = t.header;
    if (cells.size() != names.size())
      throw InputError(source, lineno,
                       fmt::format("expected {} cells, got {}", names.size(), cells.size()));
    std::vector<double> row;
    row.reserve(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string_view cell = trim(cells[c]);
      double x = 0.0;
      if (cell.empty() && !expected) {
        row.push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      const auto* first = cell.data();
      const auto* last = cell.data() + cell.size();
      if (!cell.empty() && *first == '+') ++first;
      const auto res = std::from_chars(first, last, x);
      if (cell.empty() || res.ec != std::errc() || res.ptr != last)
        throw InputError(
            source, lineno,
            fmt::format("column '{}': '{}' is not a number", names[c], std::string(cell)));
      if (!std::isfinite(x))
        throw InputError(
            source, lineno,
            fmt::format("column '{}': value {} is not finite", names[c], std::string(cell)));
      row.push_back(x);
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(lineno);
  }
  if (!have_header) throw InputError(source, 1, "empty file, expected a header line");
  // Every line ends with a line break: a file that stops inside its last line was cut short
  // (a number cut in the middle still reads as a number).
  if (text.back() != '\n')
    throw InputError(source, lineno,
                     "the last line does not end with a line break: the file was cut short "
                     "(a complete file ends with a newline)");
  return t;
}

}  // namespace

CsvTable parse_csv(const std::string& text, const std::string& source,
                   const std::vector<std::string>& expected_header) {
  return parse(text, source, &expected_header);
}

CsvTable parse_csv_any(const std::string& text, const std::string& source) {
  return parse(text, source, nullptr);
}

CsvTable read_csv(const std::string& path, const std::vector<std::string>& expected_header) {
  return parse_csv(read_text_file(path), path, expected_header);
}

CsvTable read_csv_any(const std::string& path) { return parse_csv_any(read_text_file(path), path); }

std::size_t column(const CsvTable& t, const std::string& name) {
  for (std::size_t i = 0; i < t.header.size(); ++i)
    if (t.header[i] == name) return i;
  throw InputError(t.path, 1, fmt::format("missing column '{}'", name));
}

std::string format_double(double v) { return fmt::format("{}", v); }

}  // namespace cmkf::io
