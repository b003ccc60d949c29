#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>

#include "cmkf/format/csv.hpp"
#include "cmkf/format/csv_reader.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/format/input_error.hpp"

namespace {
namespace io = cmkf::io;

using cmkf::io::InputError;
using cmkf::io::parse_csv;
const std::vector<std::string> kHeader{"t", "a", "b"};

void expect_error(const std::string& text, const std::string& where, const std::string& frag) {
  try {
    (void)io::parse_csv(text, "f.csv", kHeader);
    FAIL() << "accepted";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(where + ": ", 0), 0u) << what;
    EXPECT_NE(what.find(frag), std::string::npos) << what;
  }
}

TEST(Csv, ParsesNumbersAndLines) {
  const auto t = io::parse_csv("t,a,b\n0,1.5,-2e-3\r\n0.1, +3 ,4\n\n", "f.csv", kHeader);
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[1][1], 3.0);
  EXPECT_EQ(t.rows[0][2], -2e-3);
  EXPECT_EQ(t.lines[1], 3);
}

// A bad text, the FILE:LINE its one error line starts with, and a fragment of its reason.
struct BadCsv {
  const char* text;
  const char* where;
  const char* fragment;
};

TEST(Csv, RejectsBadInputAtItsLine) {
  const BadCsv files[] = {
      {"t,a\n0,1\n", "f.csv:1", "wrong header"},
      {"", "f.csv:1", "empty file"},
      {"t,a,b\n0,1,2\n0,x,2\n", "f.csv:3", "column 'a': 'x' is not a number"},
      {"t,a,b\n0,1,2\n\n1,2,3\n", "f.csv:3", "empty line inside data"},
      // Cut in the middle of its last line: "2.5" may be the start of "2.5013", so the missing
      // line break is what tells (exit 2 instead of a verdict from a shortened recording).
      {"t,a,b\n0,1,2\n0.1,1,2.5", "f.csv:3", "cut short"},
      {"t,a,b", "f.csv:1", "cut short"},
  };
  for (const auto& f : files) {
    SCOPED_TRACE(f.text);
    expect_error(f.text, f.where, f.fragment);
  }
  // The one data row after a good header, refused at its line 2: the row and the reason.
  const std::pair<const char*, const char*> rows[] = {
      {"0,1,nan", "not finite"},          {"0,1,inf", "not finite"},
      {"0,1", "expected 3 cells, got 2"}, {"0,1,2,3", "expected 3 cells, got 4"},
      {"0,1,", "is not a number"},        {"0,1,2e", "is not a number"},
  };
  for (const auto& [row, fragment] : rows) {
    SCOPED_TRACE(row);
    expect_error(std::string("t,a,b\n") + row + "\n", "f.csv:2", fragment);
  }
}

TEST(Csv, AnyHeaderFormReadsEmptyCellsAsNaN) {
  const auto t = cmkf::io::parse_csv_any("x,y\n1,\n,2\n", "g.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_TRUE(std::isnan(t.rows[0][1]));
  EXPECT_TRUE(std::isnan(t.rows[1][0]));
  EXPECT_EQ(cmkf::io::column(t, "y"), 1u);
  EXPECT_THROW((void)cmkf::io::column(t, "z"), io::InputError);
  EXPECT_THROW((void)cmkf::io::parse_csv_any("x,x\n1,2\n", "g.csv"), io::InputError);
  EXPECT_THROW((void)cmkf::io::parse_csv_any("x,,y\n1,2,3\n", "g.csv"), io::InputError);
  EXPECT_THROW((void)cmkf::io::parse_csv_any("x,y\n1,nan\n", "g.csv"), io::InputError);
}

TEST(Csv, FormatDoubleRoundTrips) {
  for (double v : {0.1, 1.0 / 3.0, -2.5e-300, 1e-6, 123456789.123456789}) {
    const auto t = io::parse_csv("t,a,b\n0,0," + cmkf::io::format_double(v) + "\n", "f", kHeader);
    EXPECT_EQ(t.rows[0][2], v);
  }
}

// The streaming reader: the rows parse_csv gives, a hash of every byte (a trailing empty line
// included), lines longer than its bound refused at their line instead of held.
TEST(CsvReader, StreamsTheRowsAndHashesEveryByte) {
  std::string text = "t,a,b\r\n";
  for (int i = 0; i < 20000; ++i) text += std::to_string(i) + ",1.5,-2\n";  // > one block
  text += "\n";
  io::CsvReader r(std::make_unique<std::istringstream>(text), "s.csv", kHeader);
  const auto t = io::parse_csv(text, "s.csv", kHeader);
  std::size_t i = 0;
  while (r.next()) {
    ASSERT_LT(i, t.rows.size());
    EXPECT_EQ(r.row(), t.rows[i]);
    EXPECT_EQ(r.line(), t.lines[i]);
    ++i;
  }
  EXPECT_EQ(i, 20000u);
  EXPECT_EQ(r.sha256_hex(), io::sha256_hex(text));
}

TEST(Csv, AFileIsParsedAsReadWithTheDigestOfItsBytes) {
  // read_csv_any streams the file (never its text beside the table): the same table as the
  // parse of the text, the SHA-256 and size of the bytes, and a cut file still refused.
  const auto p = std::filesystem::temp_directory_path() /
                 ("cmkf_csv_digest_" + std::to_string(::getpid()) + ".csv");
  std::string text = "t,a,b\n";
  for (int i = 0; i < 30000; ++i) text += std::to_string(i) + ",," + std::to_string(i % 7) + "\n";
  std::ofstream(p, std::ios::binary) << text;
  io::CsvDigest digest;
  const auto t = io::read_csv_any(p.string(), digest);
  const auto want = io::parse_csv_any(text, p.string());
  EXPECT_EQ(t.header, want.header);
  ASSERT_EQ(t.rows.size(), 30000u);
  EXPECT_EQ(t.rows[29999][2], want.rows[29999][2]);
  EXPECT_TRUE(std::isnan(t.rows[5][1]));
  EXPECT_EQ(t.lines, want.lines);
  EXPECT_EQ(digest.sha256, io::sha256_hex(text));
  EXPECT_EQ(digest.bytes, text.size());
  try {
    (void)io::read_csv(p.string(), kHeader);  // with a fixed header an empty cell is an error
    FAIL() << "accepted an empty cell";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 2);
  }
  std::ofstream(p, std::ios::binary) << text.substr(0, text.size() - 1);  // no final newline
  try {
    (void)io::read_csv_any(p.string(), digest);
    FAIL() << "accepted a cut file";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 30001);
    EXPECT_NE(e.reason().find("cut short"), std::string::npos) << e.what();
  }
  std::filesystem::remove(p);
}

TEST(CsvReader, AFileWithoutLineBreaksIsRefusedAtItsFirstLine) {
  try {
    (void)io::CsvReader::open("/dev/zero", kHeader);
    FAIL() << "accepted /dev/zero";
  } catch (const io::InputError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_NE(e.reason().find("line longer than"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)io::CsvReader::open("/nonexistent/x.csv", kHeader), io::InputError);
}

}  // namespace
