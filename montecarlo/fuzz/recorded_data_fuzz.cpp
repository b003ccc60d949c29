// Fuzz harness: a recording for `cmkf estimate`, the IMU file and the fix file separated by a
// NUL byte (montecarlo/recorded_data.hpp): headers, numbers, bounds, times and their match.
#include <cstdint>
#include <string>

#include "cmkf/montecarlo/recorded_data.hpp"
#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> parts = cmkf::fuzz::split_at_nul(data, size, 2);
  parts.resize(2);
  cmkf::fuzz::expect_accepted_or_located(
      {{"imu.csv", cmkf::fuzz::count_lines(parts[0])},
       {"fixes.csv", cmkf::fuzz::count_lines(parts[1])}},
      [&] {
        const auto d = cmkf::mc::parse_recorded_data(parts[0], "imu.csv", parts[1], "fixes.csv");
        // The fixes sit at increasing epochs of the grid, the first at 0; the IMU rows used
        // are the last fix's epoch times k.
        bool epochs_increase = !d.epoch.empty() && d.epoch.front() == 0;
        for (std::size_t i = 1; epochs_increase && i < d.epoch.size(); ++i)
          epochs_increase = d.epoch[i] > d.epoch[i - 1];
        if (!(d.dt > 0.0) || d.measure_every < 1 || d.z.size() < 2 || !epochs_increase ||
            d.epoch.size() != d.z.size() ||
            d.u.size() != static_cast<std::size_t>(d.epoch.back()) *
                              static_cast<std::size_t>(d.measure_every) ||
            d.t.size() != d.z.size())
          cmkf::fuzz::fail("accepted an inconsistent recording", "sizes, epochs or dt");
      });
  return 0;
}
