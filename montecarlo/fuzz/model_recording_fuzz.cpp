// Fuzz harness: a model file's recording for `cmkf estimate --scenario MODEL.toml`, the
// measurements file and the inputs file separated by a NUL byte, read against the shipped
// gnss-10hz model (cmkf/montecarlo/model_recording.hpp): headers, empty cells, numbers, bounds,
// the time grid and the inputs' coverage; an accepted recording replays what its layout says.
#include <cmath>
#include <cstdint>
#include <string>

#include "cmkf/format/text_file.hpp"
#include "cmkf/montecarlo/model_recording.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const cmkf::mc::ModelSpec spec = cmkf::mc::parse_model_spec(
      cmkf::io::read_text_file(CMKF_FUZZ_MODEL_FILE), CMKF_FUZZ_MODEL_FILE);
  std::vector<std::string> parts = cmkf::fuzz::split_at_nul(data, size, 2);
  parts.resize(2);
  cmkf::fuzz::expect_accepted_or_located(
      {{"measurements.csv", cmkf::fuzz::count_lines(parts[0])},
       {"inputs.csv", cmkf::fuzz::count_lines(parts[1])}},
      [&] {
        const auto rec = cmkf::mc::ModelRecording::from_text(spec, parts[0], "measurements.csv",
                                                             parts[1], "inputs.csv");
        const auto& L = rec.layout();
        std::int64_t rows = 0, inputs = 0, missing = 0, partial = 0, last = -1;
        bool ordered = true, finite = true;
        rec.replay(
            {[&](std::int64_t e, double, const cmkf::VectorX& z, const cmkf::MeasurementRows& r) {
               ordered = ordered && e > last && !r.empty();
               for (int j : r) finite = finite && std::isfinite(z(j));
               partial += static_cast<int>(r.size()) < z.size() ? 1 : 0;
               last = e;
               ++rows;
             },
             [&](const cmkf::VectorX& u) { finite = finite && u.allFinite(), ++inputs; },
             [&](std::int64_t e, double) {
               ordered = ordered && e > last;
               last = e;
               ++missing;
             }});
        if (rows != L.rows || inputs != L.steps || missing != L.missing_epochs ||
            partial != L.partial_rows || last + 1 != L.epochs || !ordered || !finite)
          cmkf::fuzz::fail("accepted a recording whose replay differs from its layout",
                           "rows, inputs, missing or partial epochs");
      });
  return 0;
}
