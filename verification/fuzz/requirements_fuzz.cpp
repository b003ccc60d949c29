// Fuzz harness: a requirements file (`cmkf verify --requirements FILE`) as
// load_requirements reads it: every requirement a row of the check table, windows and levels
// in range (verification/evidence.hpp).
#include <cstdint>
#include <string>

#include "cmkf/verification/evidence.hpp"
#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  cmkf::fuzz::expect_accepted_or_located({{"reqs.toml", cmkf::fuzz::count_lines(text)}}, [&] {
    const auto set = cmkf::verification::parse_requirements(text, "reqs.toml");
    if (!(set.alpha_family > 0.0 && set.alpha_family < 0.5))
      cmkf::fuzz::fail("accepted a family level outside (0, 0.5)", text);
  });
  return 0;
}
