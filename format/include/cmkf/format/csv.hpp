#pragma once
/// @file csv.hpp
/// Strict numeric CSV: an exact header line, then rows of finite decimal numbers with exactly
/// as many cells as the header. Anything else is an InputError at its file and line.
#include <cstdint>
#include <string>
#include <vector>

namespace cmkf::io {

struct CsvTable {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::vector<long> lines;  ///< file line of each row (1-based; the header is line 1)
};

/// Reads `path`; `expected_header` must match the first line exactly (after trimming a
/// trailing CR). @throws InputError.
CsvTable read_csv(const std::string& path, const std::vector<std::string>& expected_header);

/// Parses CSV text (for tests and in-memory data). @throws InputError naming `source`.
CsvTable parse_csv(const std::string& text, const std::string& source,
                   const std::vector<std::string>& expected_header);

/// Reads a numeric CSV with any header (column names unique and non-empty); an empty cell
/// reads as NaN (undefined), every other cell must be a finite number. Use column() to find a
/// column by name. @throws InputError.
CsvTable read_csv_any(const std::string& path);

/// What read_csv_any hashed as it parsed: the bytes the table was read from.
struct CsvDigest {
  std::string sha256;  ///< 64 lowercase hex digits
  std::uintmax_t bytes = 0;
};
/// read_csv_any, also giving the SHA-256 and size of the bytes parsed (one read of the file,
/// so what is hashed is what the table holds). @throws InputError.
CsvTable read_csv_any(const std::string& path, CsvDigest& digest);

CsvTable parse_csv_any(const std::string& text, const std::string& source);

/// Index of column `name` in t.header. @throws InputError (`path:1: missing column NAME`).
std::size_t column(const CsvTable& t, const std::string& name);

/// Shortest decimal text that reads back to the same double (fmt's round-trip format).
std::string format_double(double v);

}  // namespace cmkf::io
