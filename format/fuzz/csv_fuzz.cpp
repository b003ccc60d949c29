// Fuzz harness: the strict numeric CSV reader (format/csv.hpp), in both forms: a fixed header
// (the recordings' `t,dv_x,dv_y`) and any header with named columns (power summaries, user
// input profiles).
#include <cstdint>
#include <string>

#include "cmkf/format/csv.hpp"
#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::vector<cmkf::fuzz::Source> where{{"fuzz.csv", cmkf::fuzz::count_lines(text)}};
  cmkf::fuzz::expect_accepted_or_located(where, [&] {
    const auto t = cmkf::io::parse_csv(text, "fuzz.csv", {"t", "dv_x", "dv_y"});
    for (const auto& row : t.rows)
      if (row.size() != 3) cmkf::fuzz::fail("row with the wrong number of cells", "fixed header");
  });
  cmkf::fuzz::expect_accepted_or_located(where, [&] {
    const auto t = cmkf::io::parse_csv_any(text, "fuzz.csv");
    for (const auto& row : t.rows)
      if (row.size() != t.header.size())
        cmkf::fuzz::fail("row with the wrong number of cells", "any header");
    if (!t.header.empty()) (void)cmkf::io::column(t, t.header.back());
  });
  return 0;
}
