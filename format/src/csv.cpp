#include "cmkf/format/csv.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "cmkf/format/csv_reader.hpp"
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

CsvReader::CsvReader(std::unique_ptr<std::istream> in, std::string source,
                     std::optional<std::vector<std::string>> expected_header)
    : in_(std::move(in)), source_(std::move(source)), expected_(std::move(expected_header)) {
  std::string_view v;
  bool newline = false;
  if (!read_line(v, newline)) throw InputError(source_, 1, "empty file, expected a header line");
  if (!v.empty() && v.back() == '\r') v.remove_suffix(1);
  std::vector<std::string> got;
  for (auto c : split(v)) got.emplace_back(trim(c));
  if (expected_ && got != *expected_)
    throw InputError(source_, lineno_,
                     fmt::format("wrong header '{}', expected '{}'", std::string(v),
                                 fmt::join(*expected_, ",")));
  for (std::size_t i = 0; i < got.size(); ++i) {
    if (got[i].empty())
      throw InputError(source_, lineno_, fmt::format("empty column name {}", i + 1));
    for (std::size_t j = 0; j < i; ++j)
      if (got[i] == got[j])
        throw InputError(source_, lineno_, fmt::format("duplicate column '{}'", got[i]));
  }
  header_ = std::move(got);
  last_newline_ = newline;
  row_.reserve(header_.size());
}

CsvReader::~CsvReader() = default;
CsvReader::CsvReader(CsvReader&&) noexcept = default;
CsvReader& CsvReader::operator=(CsvReader&&) noexcept = default;

CsvReader CsvReader::open(const std::string& path,
                          std::optional<std::vector<std::string>> expected_header) {
  return CsvReader(open_input_file(path), path, std::move(expected_header));
}

// The next line (without its '\n') from a buffer of at most kMaxCsvLineBytes plus one read;
// every byte read is hashed.
bool CsvReader::read_line(std::string_view& line, bool& newline) {
  constexpr std::size_t kBlock = std::size_t{1} << 16;
  for (;;) {
    const auto nl = buffer_.find('\n', pos_);
    if (nl != std::string::npos) {
      line = std::string_view(buffer_).substr(pos_, nl - pos_);
      pos_ = nl + 1;
      newline = true;
      ++lineno_;
      return true;
    }
    if (buffer_.size() - pos_ > kMaxCsvLineBytes)
      throw InputError(
          source_, lineno_ + 1,
          fmt::format("line longer than {} bytes: not a CSV text file", kMaxCsvLineBytes));
    if (eof_) {
      if (pos_ == buffer_.size()) return false;
      line = std::string_view(buffer_).substr(pos_);
      pos_ = buffer_.size();
      newline = false;
      ++lineno_;
      return true;
    }
    buffer_.erase(0, pos_);
    pos_ = 0;
    const std::size_t old = buffer_.size();
    buffer_.resize(old + kBlock);
    in_->read(buffer_.data() + old, static_cast<std::streamsize>(kBlock));
    const auto got = static_cast<std::size_t>(in_->gcount());
    buffer_.resize(old + got);
    hash_.update(std::string_view(buffer_).substr(old, got));
    bytes_ += got;
    if (in_->bad()) throw InputError(source_, 0, "read error");
    if (got < kBlock) eof_ = true;
  }
}

void CsvReader::parse_row(std::string_view v) {
  const auto cells = split(v);
  if (cells.size() != header_.size())
    throw InputError(source_, lineno_,
                     fmt::format("expected {} cells, got {}", header_.size(), cells.size()));
  row_.clear();
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const std::string_view cell = trim(cells[c]);
    double x = 0.0;
    if (cell.empty() && (!expected_ || empty_cells_)) {
      row_.push_back(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
    const auto* first = cell.data();
    const auto* last = cell.data() + cell.size();
    if (!cell.empty() && *first == '+') ++first;
    const auto res = std::from_chars(first, last, x);
    if (cell.empty() || res.ec != std::errc() || res.ptr != last)
      throw InputError(
          source_, lineno_,
          fmt::format("column '{}': '{}' is not a number", header_[c], std::string(cell)));
    if (!std::isfinite(x))
      throw InputError(
          source_, lineno_,
          fmt::format("column '{}': value {} is not finite", header_[c], std::string(cell)));
    row_.push_back(x);
  }
  row_line_ = lineno_;
}

bool CsvReader::next() {
  if (done_) return false;
  // Every line ends with a line break: a file that stops inside its last line was cut short
  // (a number cut in the middle still reads as a number).
  const auto cut_short = [&] {
    throw InputError(source_, lineno_,
                     "the last line does not end with a line break: the file was cut short "
                     "(a complete file ends with a newline)");
  };
  if (!last_newline_) {
    done_ = true;
    cut_short();
  }
  std::string_view v;
  bool newline = false;
  if (!read_line(v, newline)) {
    done_ = true;
    return false;
  }
  if (!v.empty() && v.back() == '\r') v.remove_suffix(1);
  if (trim(v).empty()) {
    // Only trailing empty lines are tolerated.
    done_ = true;
    while (read_line(v, newline)) {
      if (!trim(v).empty()) throw InputError(source_, lineno_ - 1, "empty line inside data");
    }
    if (!newline) cut_short();
    return false;
  }
  parse_row(v);
  last_newline_ = newline;
  if (!newline) {
    // The row itself is valid; the file still ends inside it.
    done_ = true;
    cut_short();
  }
  return true;
}

std::string CsvReader::sha256_hex() {
  if (!(done_ && eof_)) throw std::logic_error("CsvReader::sha256_hex before the end of the file");
  return hash_.hex_digest();
}

namespace {

// Every reader's rows collected into a table.
CsvTable collect(CsvReader& reader) {
  CsvTable t;
  t.path = reader.source();
  t.header = reader.header();
  while (reader.next()) {
    t.rows.push_back(reader.row());
    t.lines.push_back(reader.line());
  }
  return t;
}

CsvTable parse(const std::string& text, const std::string& source,
               std::optional<std::vector<std::string>> expected) {
  CsvReader reader(std::make_unique<std::istringstream>(text), source, std::move(expected));
  return collect(reader);
}

// A file is read as it is parsed, never held whole beside its table (blocks.csv of a
// 1000-run campaign is 10 MB: docs/architecture.md, "Memory"); the size limit is
// read_text_file's.
CsvTable read(const std::string& path, std::optional<std::vector<std::string>> expected,
              CsvDigest* digest = nullptr) {
  check_file_size(path);
  auto reader = CsvReader::open(path, std::move(expected));
  CsvTable t = collect(reader);
  if (digest != nullptr) *digest = {reader.sha256_hex(), reader.bytes()};
  return t;
}

}  // namespace

CsvTable parse_csv(const std::string& text, const std::string& source,
                   const std::vector<std::string>& expected_header) {
  return parse(text, source, expected_header);
}

CsvTable parse_csv_any(const std::string& text, const std::string& source) {
  return parse(text, source, std::nullopt);
}

CsvTable read_csv(const std::string& path, const std::vector<std::string>& expected_header) {
  return read(path, expected_header);
}

CsvTable read_csv_any(const std::string& path) { return read(path, std::nullopt); }

CsvTable read_csv_any(const std::string& path, CsvDigest& digest) {
  return read(path, std::nullopt, &digest);
}

std::size_t column(const CsvTable& t, const std::string& name) {
  for (std::size_t i = 0; i < t.header.size(); ++i)
    if (t.header[i] == name) return i;
  throw InputError(t.path, 1, fmt::format("missing column '{}'", name));
}

std::string format_double(double v) { return fmt::format("{}", v); }

}  // namespace cmkf::io
