#pragma once
// What the recording readers (recorded_data.cpp, model_recording.cpp) and the commands that
// write recordings share: the passes' readers, the check that a file's bytes did not change
// between passes, and the time text of the files.
#include <fmt/format.h>

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cmkf/format/command_summary.hpp"
#include "cmkf/format/csv_reader.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/montecarlo/scenario.hpp"

namespace cmkf::mc::detail {

/// A reader of the file at `path`, or of `text` (named `path`) when the recording is in memory.
inline io::CsvReader recording_reader(bool in_memory, const std::string& text,
                                      const std::string& path,
                                      const std::vector<std::string>& header) {
  if (in_memory) return io::CsvReader(std::make_unique<std::istringstream>(text), path, header);
  return io::CsvReader::open(path, header);
}

/// The bytes of one file must be those validated: a file rewritten between the passes is refused
/// instead of being estimated from a mixture. @pre reader.next() returned false.
inline void expect_same_bytes(io::CsvReader& reader, const std::string& validated) {
  if (reader.sha256_hex() != validated)
    throw io::InputError(reader.source(), 0,
                         "the file changed while it was being read (its SHA-256 differs between "
                         "the validation and the estimation passes)");
}

/// A time as the recordings write it (12 significant digits: exact for the grid's times).
inline std::string time_text(double t) { return fmt::format("{:.12g}", t); }

/// Ends `cmkf simulate`: simulation.json (`j` with the resolved scenario added) and the folder
/// committed; the summary carries the scenario's notes.
inline io::CommandSummary finish_simulation(io::OutputDir& out, nlohmann::json j,
                                            const Scenario& s) {
  j["scenario"] = to_json(s);
  out.open("simulation.json") << j.dump(2) << "\n";
  out.commit();
  io::CommandSummary summary;
  summary.notes = s.notes;
  return summary;
}

}  // namespace cmkf::mc::detail
