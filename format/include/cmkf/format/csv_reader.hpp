#pragma once
/// @file csv_reader.hpp
/// The strict numeric CSV of csv.hpp read row by row, in memory that does not grow with the
/// file (long recordings: docs/cli.md, "File formats"), hashing the bytes as they are read. The rules
/// are csv.hpp's, and parse_csv is this reader collecting its rows: an exact header, rows of
/// finite numbers with as many cells as the header, only trailing empty lines, a final line
/// break. Each violation is an InputError at its file and line.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cmkf/format/sha256.hpp"

namespace cmkf::io {

/// The longest line the reader holds (1 MiB): a file without line breaks (/dev/zero, a binary
/// file) is refused at its first line instead of filling memory.
inline constexpr std::size_t kMaxCsvLineBytes = std::size_t{1} << 20;

class CsvReader {
 public:
  /// Reads `in`, named `source` in messages. With `expected_header` the header must match it
  /// exactly and empty cells are errors; without it any header of unique, non-empty names is
  /// taken and an empty cell reads as NaN. @throws InputError for a bad or missing header.
  CsvReader(std::unique_ptr<std::istream> in, std::string source,
            std::optional<std::vector<std::string>> expected_header);
  ~CsvReader();
  CsvReader(CsvReader&&) noexcept;
  CsvReader& operator=(CsvReader&&) noexcept;

  /// Opens `path` under read_text_file's rules (a directory, a missing or unreadable file:
  /// `PATH:0`). @throws InputError.
  static CsvReader open(const std::string& path,
                        std::optional<std::vector<std::string>> expected_header);

  /// With an expected header, read an empty cell as NaN instead of refusing it (a recording's
  /// component not measured at that row; docs/model-files.md, "Recordings").
  void allow_empty_cells() { empty_cells_ = true; }

  /// Advances to the next data row; false once the data have ended (the trailing lines and the
  /// final line break checked). @throws InputError at the offending line.
  bool next();
  const std::vector<double>& row() const { return row_; }
  long line() const { return row_line_; }  ///< file line of row() (1-based; the header is 1)
  const std::vector<std::string>& header() const { return header_; }
  const std::string& source() const { return source_; }
  /// SHA-256 of every byte of the file. @pre next() has returned false.
  std::string sha256_hex();
  /// Bytes read so far (the file's size once next() has returned false).
  std::uintmax_t bytes() const { return bytes_; }

 private:
  bool read_line(std::string_view& line, bool& newline);
  void parse_row(std::string_view line);

  std::unique_ptr<std::istream> in_;
  std::string source_;
  std::optional<std::vector<std::string>> expected_;
  std::vector<std::string> header_;
  std::vector<double> row_;
  std::string buffer_;
  std::size_t pos_ = 0;
  bool eof_ = false, done_ = false, last_newline_ = true, empty_cells_ = false;
  long lineno_ = 0, row_line_ = 0;
  std::uintmax_t bytes_ = 0;
  Sha256 hash_;
};

}  // namespace cmkf::io
