// Properties of the input parsers (docs/cli.md, "File formats", "Scenario keys", "Bad input"): the
// CSV reader and the recorded-data checks of `cmkf estimate` (montecarlo/csv.hpp,
// recorded_data.hpp), the scenario TOML reader with its --set overlays (scenario.hpp), and the
// `cmkf` binary itself. Valid generated inputs read back exactly; every generated invalid input
// (generators.hpp: one defect at a known line, pinned against reference oracles in
// text_generator_properties.cpp) is refused with an io::InputError naming its file and that line,
// and by the CLI with the one line `cmkf: error: FILE:LINE: what is wrong` and exit code 2,
// never a crash.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <toml++/toml.h>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <typeinfo>
#include <vector>

#include "cmkf/format/csv.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/montecarlo/recorded_data.hpp"
#include "cmkf/montecarlo/scenario.hpp"
#include "generators.hpp"
#include "mc_support.hpp"
#include "support.hpp"

namespace cmkf::property {
namespace {

namespace fs = std::filesystem;

/// The `cmkf` binary of this build (CMakeLists.txt passes $<TARGET_FILE:cmkf_cli>).
const std::string kCli = CMKF_CLI_PATH;

/// What an io::InputError must look like: file and line as generated, and what() the located text
/// `FILE:LINE: reason` with a non-empty one-line reason. `lower_bound`: the line may be later
/// (an unclosed multi-line TOML array is noticed where it should have closed).
void require_located(const io::InputError& e, const std::string& file, int line, bool lower_bound,
                     const std::string& defect) {
  const std::string what = e.what();
  RC_LOG() << "io::InputError: " << what << "\n";
  require(e.file() == file, "error names file '" + e.file() + "', expected '" + file +
                                "' (defect: " + defect + "): " + what);
  require(lower_bound ? e.line() >= line : e.line() == line,
          "error names line " + std::to_string(e.line()) + ", expected " +
              (lower_bound ? "at least " : "") + std::to_string(line) + " (defect: " + defect +
              "): " + what);
  const std::string prefix = file + ":" + std::to_string(e.line()) + ": ";
  require(what.rfind(prefix, 0) == 0 && what.size() > prefix.size() &&
              what.find('\n') == std::string::npos,
          "message is not 'FILE:LINE: reason' on one line: '" + what + "'");
}

/// Runs `parse`, which must throw an io::InputError; anything else fails the case.
template <typename Parse>
void require_refused(Parse&& parse, const std::string& file, int line, bool lower_bound,
                     const std::string& defect) {
  try {
    parse();
  } catch (const io::InputError& e) {
    require_located(e, file, line, lower_bound, defect);
    return;
  } catch (const std::exception& e) {
    RC_FAIL("defect '" + defect + "' raised a " + typeid(e).name() +
            " instead of an io::InputError: " + e.what());
  }
  RC_FAIL("invalid input accepted (defect: " + defect + ", expected " + file + ":" +
          std::to_string(line) + ")");
}

/// The text with "\r\n" line ends and/or trailing empty lines, which the reader tolerates.
std::string variant_line_ends(const std::string& text, bool crlf, int trailing_blank) {
  std::string out;
  for (char ch : text) {
    if (ch == '\n' && crlf) out += '\r';
    out += ch;
  }
  for (int i = 0; i < trailing_blank; ++i) out += crlf ? "\r\n" : "\n";
  return out;
}

// ---------------------------------------------------------------------------------------------
// CSV
// ---------------------------------------------------------------------------------------------

// A valid imu/fixes/truth file reads back exactly: header, every value bit for bit (printed
// with 17 digits), each row's line number; also with CRLF line ends and trailing empty lines;
// and the campaign writer's shortest form (io::format_double) reads back to the same bits.
RC_GTEST_PROP(CsvParserProperty, ValidFilesReadBackExactly, ()) {
  const auto file = *rc::gen::element(CsvFile::Imu, CsvFile::Fixes, CsvFile::Truth);
  const auto valid = *valid_csv(file);
  const bool crlf = *rc::gen::arbitrary<bool>();
  const int blank = *uniform_int(0, 2);
  const auto cols = csv_columns(file);
  const io::CsvTable t =
      io::parse_csv(variant_line_ends(valid.text, crlf, blank), valid.file, cols);
  RC_ASSERT(t.path == valid.file);
  RC_ASSERT(t.header == cols);
  require(same_bits(t.rows, valid.rows), "rows differ from the generated values");
  RC_ASSERT(t.lines.size() == valid.rows.size());
  for (std::size_t i = 0; i < t.lines.size(); ++i)
    RC_ASSERT(t.lines[i] == static_cast<long>(i) + 2);
  std::string shortest;
  for (std::size_t j = 0; j < cols.size(); ++j) {
    shortest += j ? "," : "";
    shortest += cols[j];
  }
  shortest += "\n";
  for (const auto& row : valid.rows) {
    for (std::size_t j = 0; j < row.size(); ++j) {
      shortest += j ? "," : "";
      shortest += io::format_double(row[j]);
    }
    shortest += "\n";
  }
  require(same_bits(io::parse_csv(shortest, valid.file, cols).rows, valid.rows),
          "io::format_double does not round-trip:\n" + shortest);
}

// Every invalid file (wrong header, too few or too many cells, a non-numeric, empty, NaN, Inf
// or overflowing cell, an empty file) is refused with an io::InputError at the generated file and
// line. A repeated time is not a CSV defect (the table reader accepts it; the recording's time
// rules are RecordedDataProperty's).
RC_GTEST_PROP(CsvParserProperty, InvalidFilesRefusedAtTheirLine, ()) {
  const auto file = *rc::gen::element(CsvFile::Imu, CsvFile::Fixes, CsvFile::Truth);
  const auto bad = *invalid_csv(file);
  RC_TAG(bad.defect);
  const bool time_rule = bad.defect.rfind("time", 0) == 0;
  if (time_rule) {
    RC_ASSERT(io::parse_csv(bad.text, bad.file, csv_columns(file)).rows.size() >= 2);
    return;
  }
  require_refused([&] { io::parse_csv(bad.text, bad.file, csv_columns(file)); }, bad.file,
                  bad.bad_line, false, bad.defect);
}

// ---------------------------------------------------------------------------------------------
// Recorded data (`cmkf estimate --imu --fixes`)
// ---------------------------------------------------------------------------------------------

/// Writes the recording's files into `dir`; returns their paths.
std::pair<std::string, std::string> write_recording(const ScratchDir& dir, const std::string& imu,
                                                    const std::string& fixes) {
  const std::string ip = dir / "imu.csv", fp = dir / "fixes.csv";
  write_text(ip, imu);
  write_text(fp, fixes);
  return {ip, fp};
}

// A valid recording reads back exactly: the fix times and fixes bit for bit, the IMU increments
// of the intervals that end in a fix (all but the last IMU row when the counts are equal), and
// dt = (t_K - t_0) / K to the rounding of that formula: t_k = fl(t0 + k dt) is within eps/2 t_k
// of the exact time, the difference and the quotient add eps each, so
// |dt_read - dt| <= 2 eps (t_K / K + dt).
RC_GTEST_PROP(RecordedDataProperty, ValidRecordingReadBackExactly, ()) {
  const auto rec = *valid_recording();
  ScratchDir dir;
  const auto [ip, fp] = write_recording(dir, rec.imu.text, rec.fixes.text);
  const mc::RecordedData d = mc::read_recorded_data(ip, fp);
  const auto& fr = rec.fixes.rows;
  RC_ASSERT(d.t.size() == fr.size());
  RC_ASSERT(d.z.size() == fr.size());
  RC_ASSERT(d.u.size() == fr.size() - 1);
  for (std::size_t k = 0; k < fr.size(); ++k) {
    RC_ASSERT(std::bit_cast<std::uint64_t>(d.t[k]) == std::bit_cast<std::uint64_t>(fr[k][0]));
    for (int j = 0; j < 4; ++j)
      RC_ASSERT(std::bit_cast<std::uint64_t>(d.z[k](j)) ==
                std::bit_cast<std::uint64_t>(fr[k][static_cast<std::size_t>(j) + 1]));
  }
  for (std::size_t k = 0; k + 1 < fr.size(); ++k)
    for (int j = 0; j < 2; ++j)
      RC_ASSERT(std::bit_cast<std::uint64_t>(d.u[k](j)) ==
                std::bit_cast<std::uint64_t>(rec.imu.rows[k][static_cast<std::size_t>(j) + 1]));
  const double K = static_cast<double>(fr.size() - 1);
  require_near("dt", rec.dt, d.dt, 2.0 * kEps * (fr.back()[0] / K + rec.dt),
               "2 eps (t_K / K + dt): rounding of the times, the difference and the quotient");
}

// One defect in either file of a valid recording (any invalid_csv defect, including a time that
// does not increase) is refused with an io::InputError at that file's path and the generated line.
RC_GTEST_PROP(RecordedDataProperty, InvalidFileRefusedAtItsLine, ()) {
  auto rec = *valid_recording();
  const bool in_imu = *rc::gen::arbitrary<bool>();
  TextCase& target = in_imu ? rec.imu : rec.fixes;
  target = *corrupt_csv(in_imu ? CsvFile::Imu : CsvFile::Fixes, target);
  RC_TAG(std::string(in_imu ? "imu: " : "fixes: ") + target.defect);
  ScratchDir dir;
  // Named, not a structured binding: clang 14 (ci/sanitize) cannot capture a binding in a lambda.
  const std::pair<std::string, std::string> files =
      write_recording(dir, rec.imu.text, rec.fixes.text);
  const std::string& ip = files.first;
  const std::string& fp = files.second;
  require_refused([&] { mc::read_recorded_data(ip, fp); }, in_imu ? ip : fp, target.bad_line, false,
                  target.defect);
}

// ---------------------------------------------------------------------------------------------
// Scenario TOML
// ---------------------------------------------------------------------------------------------

/// The resolved scenario as one JSON document: to_json plus the [campaign] table.
nlohmann::json resolved(const mc::Scenario& s) {
  nlohmann::json j = mc::to_json(s);
  j["campaign"] = mc::campaign_to_json(s.campaign);
  return j;
}

/// `j` at the dotted `path` ("truth.profile.radius"), or null.
nlohmann::json at_path(const nlohmann::json& j, const std::string& path) {
  const nlohmann::json* p = &j;
  std::size_t start = 0;
  for (;;) {
    const auto dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? dot : dot - start);
    if (!p->is_object() || !p->contains(part)) return nullptr;
    p = &(*p)[part];
    if (dot == std::string::npos) return *p;
    start = dot + 1;
  }
}

/// Whether a TOML value equals the resolved JSON value exactly (numbers bit for bit).
bool same_value(const toml::node& n, const nlohmann::json& j) {
  if (const auto* a = n.as_array()) {
    if (!j.is_array() || j.size() != a->size()) return false;
    for (std::size_t i = 0; i < a->size(); ++i)
      if (!same_value(*a->get(i), j[i])) return false;
    return true;
  }
  if (n.is_string()) return j.is_string() && j.get<std::string>() == *n.value<std::string>();
  if (n.is_integer() && (j.is_number_integer() || j.is_number_unsigned())) {
    const std::int64_t v = *n.value<std::int64_t>();
    return j.is_number_unsigned()
               ? v >= 0 && j.get<std::uint64_t>() == static_cast<std::uint64_t>(v)
               : j.get<std::int64_t>() == v;
  }
  if (n.is_number() && j.is_number())
    return std::bit_cast<std::uint64_t>(*n.value<double>()) ==
           std::bit_cast<std::uint64_t>(j.get<double>());
  return false;
}

/// The resolved scenario written back as a scenario file (numbers with 17 digits, floats
/// always with a '.' or an exponent so that they stay floats).
std::string to_toml(const nlohmann::json& j) {
  auto scalar = [](const nlohmann::json& v, auto&& self) -> std::string {
    if (v.is_array()) {
      std::string s = "[";
      for (std::size_t i = 0; i < v.size(); ++i) {
        s += i ? ", " : "";
        s += self(v[i], self);
      }
      return s + "]";
    }
    if (v.is_string()) return "\"" + v.get<std::string>() + "\"";
    if (v.is_number_float()) {
      std::string s = io::format_double(v.get<double>());
      if (s.find_first_of(".en") == std::string::npos) s += ".0";
      return s;
    }
    return v.dump();
  };
  std::string out;
  auto table = [&](const nlohmann::json& t, const std::string& name, auto&& self) -> void {
    if (!name.empty()) out += "[" + name + "]\n";
    for (auto it = t.begin(); it != t.end(); ++it)
      if (!it.value().is_object() &&
          (!name.empty() || (it.key() != "source" && it.key() != "overrides")))
        out += it.key() + " = " + scalar(it.value(), scalar) + "\n";
    for (auto it = t.begin(); it != t.end(); ++it)
      if (it.value().is_object())
        self(it.value(), name.empty() ? it.key() : name + "." + it.key(), self);
  };
  table(j, "", table);
  return out;
}

static_assert(kSchemaRunsLo == mc::kMinCampaignRuns && kSchemaRunsHi == mc::kMaxCampaignRuns &&
                  kSchemaChunkRunsHi == mc::kMaxChunkRuns,
              "the generators' campaign ranges are the scenario reader's");

// A valid scenario file is read exactly: every key it holds has its value in the resolved
// scenario (numbers bit for bit), every key it omits has the built-in seed scenario's value
// (campaign.chunk_runs: clamp(ceil(runs / 256), 4, 256) of the resolved runs; given or not, at
// most the resolved runs: a chunk larger than the campaign is the campaign), and the resolved
// scenario written back as TOML reads back to the same resolved scenario.
RC_GTEST_PROP(ScenarioParserProperty, ValidScenariosReadBackExactly, ()) {
  const auto valid = *valid_toml();
  mc::Scenario s;
  try {
    s = mc::parse_scenario(valid.text, valid.file);
  } catch (const io::InputError& e) {
    RC_FAIL(std::string("valid scenario refused: ") + e.what());
  }
  const nlohmann::json j = resolved(s);
  const nlohmann::json defaults = resolved(mc::parse_scenario("", "defaults"));
  const toml::table t = toml::parse(valid.text, valid.file);
  const auto runs = at_path(j, "campaign.runs").get<std::int64_t>();
  for (const auto& k : scenario_schema()) {
    const std::string path = k.table.empty() ? k.key : k.table + "." + k.key;
    const auto view = t.at_path(path);
    if (path == "campaign.chunk_runs") {
      const toml::node* n = view.node();
      const std::int64_t given = n != nullptr
                                     ? *n->value<std::int64_t>()
                                     : std::clamp<std::int64_t>((runs + 255) / 256, 4, 256);
      RC_ASSERT(at_path(j, path).get<std::int64_t>() == std::min(given, runs));
    } else if (const toml::node* n = view.node(); n != nullptr) {
      std::ostringstream file_value;
      file_value << view;
      require(same_value(*n, at_path(j, path)),
              path + " reads as " + at_path(j, path).dump() + ", the file has " + file_value.str());
    } else {
      require(at_path(j, path) == at_path(defaults, path),
              path + " absent from the file reads as " + at_path(j, path).dump() +
                  ", the default is " + at_path(defaults, path).dump());
    }
  }
  const std::string again = to_toml(j);
  RC_LOG() << "written back:\n" << again << "\n";
  mc::Scenario s2;
  try {
    s2 = mc::parse_scenario(again, valid.file);
  } catch (const io::InputError& e) {
    RC_FAIL(std::string("written-back scenario refused: ") + e.what());
  }
  require(resolved(s2) == j,
          "written back and read again: " + resolved(s2).dump() + "\nexpected: " + j.dump());
}

// Every invalid scenario file (TOML syntax errors, unknown keys, wrong types, wrong array
// lengths, non-positive values, strings outside their choices, integers out of range or not
// integers) is refused with an io::InputError at the file and the generated line.
RC_GTEST_PROP(ScenarioParserProperty, InvalidScenariosRefusedAtTheirLine, ()) {
  const auto bad = *invalid_toml();
  RC_TAG(bad.defect);
  require_refused([&] { mc::parse_scenario(bad.text, bad.file); }, bad.file, bad.bad_line,
                  bad.line_is_lower_bound, bad.defect);
}

/// `text` (valid_toml's layout: top-level keys first, then "[table]" sections) with
/// `table.key = value` set: the key's line replaced, or added to its table (the table appended
/// when absent).
std::string set_in_file(const std::string& text, const TomlKey& k, const std::string& value) {
  std::vector<std::string> lines;
  {
    std::istringstream is(text);
    for (std::string l; std::getline(is, l);) lines.push_back(l);
  }
  const std::string entry = k.key + " = " + value;
  std::string table;
  int header = k.table.empty() ? -1 : -2;  // -1: top level (insert at 0); -2: table absent
  bool done = false;
  for (std::size_t i = 0; i < lines.size() && !done; ++i) {
    const std::string& l = lines[i];
    if (!l.empty() && l.front() == '[') {
      table = l.substr(1, l.size() - 2);
      if (table == k.table) header = static_cast<int>(i);
    } else if (table == k.table && l.rfind(k.key + " = ", 0) == 0) {
      lines[i] = entry;
      done = true;
    }
  }
  if (!done) {
    if (header == -2) {
      lines.push_back("[" + k.table + "]");
      lines.push_back(entry);
    } else {
      lines.insert(lines.begin() + (header + 1), entry);
    }
  }
  std::string out;
  for (const auto& l : lines) out += l + "\n";
  return out;
}

// `--set KEY=VALUE` is the same as writing `KEY = VALUE` in the file: a valid scenario with 1-3
// valid overlays (later ones win) resolves to the scenario of the edited file. One invalid
// overlay among them (malformed, unknown key or table, wrong type, length or range; placed
// after any valid overlay of the same key, which would replace it) is refused at `--set[i]:1`,
// i its 1-based position.
RC_GTEST_PROP(ScenarioParserProperty, SetOverlaysEqualEditingTheFile, ()) {
  const auto valid = *valid_toml();
  const std::vector<TomlKey> keys = independent_keys();
  const int count = *uniform_int(1, 3);
  std::vector<std::string> sets;
  std::string edited = valid.text;
  for (int i = 0; i < count; ++i) {
    const TomlKey k = *rc::gen::elementOf(keys);
    const std::string value = *toml_value(k);
    sets.push_back(dotted(k) + "=" + value);
    edited = set_in_file(edited, k, value);
  }
  RC_LOG() << "edited file:\n" << edited << "\n";
  nlohmann::json a = resolved(mc::parse_scenario(valid.text, valid.file, sets));
  nlohmann::json b = resolved(mc::parse_scenario(edited, valid.file));
  a.erase("overrides");
  b.erase("overrides");
  require(a == b, "with --set: " + a.dump() + "\nedited file: " + b.dump());

  const std::string wrong = *invalid_overlay();
  // Later overlays win: a valid overlay after the wrong one replaces it before the scenario is
  // validated when its key is the same or an enclosing table ("truth.profile.period" after
  // "truth.profile.period.x=1.0"), and one below it ("truth.S_v" after "truth=1.0") is refused
  // itself; so the wrong one goes after the last overlay whose key overlaps its own.
  const std::string wrong_key = wrong.substr(0, wrong.find('='));
  auto within = [](const std::string& key, const std::string& table) {  // key is or is below
    return key == table || key.rfind(table + ".", 0) == 0;
  };
  int first = 0;
  for (int i = 0; i < count; ++i) {
    const std::string& set = sets[static_cast<std::size_t>(i)];
    const std::string key = set.substr(0, set.find('='));
    if (within(key, wrong_key) || within(wrong_key, key)) first = i + 1;
  }
  const int at = *uniform_int(first, count);
  sets.insert(sets.begin() + at, wrong);
  RC_TAG(wrong);
  require_refused([&] { mc::parse_scenario(valid.text, valid.file, sets); },
                  "--set[" + std::to_string(at + 1) + "]", 1, false, "--set " + wrong);
}

// ---------------------------------------------------------------------------------------------
// The CLI
// ---------------------------------------------------------------------------------------------

/// The CLI's refusal: not killed by a signal, exit code 2, nothing on stdout, exactly one line
/// `cmkf: error: FILE:LINE: reason` on stderr (LINE as generated, or later for a lower bound),
/// and no output directory left behind.
void require_cli_refusal(const ProcessResult& r, const std::string& file, int line,
                         bool lower_bound, const std::string& defect, const std::string& out_dir) {
  RC_LOG() << "exit " << r.exit_code << ", stderr: " << r.err << "\n";
  require(r.exited, "cmkf was killed by signal " + std::to_string(r.signal) +
                        " (defect: " + defect + "), stderr: " + r.err);
  require(r.exit_code == 2, "exit code " + std::to_string(r.exit_code) +
                                ", expected 2 (defect: " + defect + "), stderr: " + r.err);
  require(r.out.empty(), "stdout not empty: " + r.out);
  const std::string prefix = "cmkf: error: " + file + ":";
  require(r.err.rfind(prefix, 0) == 0 && !r.err.empty() && r.err.back() == '\n' &&
              std::count(r.err.begin(), r.err.end(), '\n') == 1,
          "stderr is not one line '" + prefix + "LINE: reason': " + r.err);
  const std::string rest = r.err.substr(prefix.size());
  const auto colon = rest.find(": ");
  require(colon != std::string::npos && colon > 0 &&
              rest.find_first_not_of("0123456789") == colon && colon + 3 < rest.size(),
          "no 'LINE: reason' after the file: " + r.err);
  const long got = std::stol(rest.substr(0, colon));
  require(lower_bound ? got >= line : got == line,
          "cmkf names line " + std::to_string(got) + ", expected " +
              (lower_bound ? "at least " : "") + std::to_string(line) + " (defect: " + defect +
              "): " + r.err);
  require(!fs::exists(out_dir), "output directory created for a refused input: " + out_dir);
}

// The binary on a valid input succeeds and on any invalid one refuses it: `cmkf estimate` on a
// valid recording exits 0 with estimate.json and one history.csv row per fix; with one defect
// in either file, `cmkf simulate --scenario` on an invalid scenario file, and `cmkf simulate`
// with an invalid `--set` after 0-2 valid ones, it exits 2 with the one located line on stderr,
// nothing on stdout and no output directory; never a crash.
RC_GTEST_PROP(CliProperty, ValidInputRunsAndEveryInvalidInputExitsTwoWithOneLocatedLine, ()) {
  ScratchDir dir;
  // 0: a valid recording, then a corrupted one; 1, 2: a scenario file; 3: --set overlays.
  const int kind = *uniform_int(0, 3);
  if (kind == 0) {
    auto rec = *valid_recording();
    auto [ip, fp] = write_recording(dir, rec.imu.text, rec.fixes.text);
    const ProcessResult ok = run_process(
        kCli, {"estimate", "--imu", ip, "--fixes", fp, "--out", dir / "ok", "--quiet"}, dir);
    require(ok.exited && ok.exit_code == 0,
            "valid recording: exit " + std::to_string(ok.exit_code) + ", stderr: " + ok.err);
    RC_ASSERT(fs::exists(dir / "ok/estimate.json"));
    const std::string hist = read_text(dir / "ok/history.csv");
    RC_ASSERT(static_cast<std::size_t>(std::count(hist.begin(), hist.end(), '\n')) ==
              rec.fixes.rows.size() + 1);
    const bool in_imu = *rc::gen::arbitrary<bool>();
    TextCase& target = in_imu ? rec.imu : rec.fixes;
    target = *corrupt_csv(in_imu ? CsvFile::Imu : CsvFile::Fixes, target);
    RC_TAG(std::string(in_imu ? "imu: " : "fixes: ") + target.defect);
    write_text(in_imu ? ip : fp, target.text);
    const ProcessResult r = run_process(
        kCli, {"estimate", "--imu", ip, "--fixes", fp, "--out", dir / "out", "--quiet"}, dir);
    require_cli_refusal(r, in_imu ? ip : fp, target.bad_line, false, target.defect, dir / "out");
  } else if (kind == 3) {
    std::vector<std::string> args{"simulate", "--seed", "1", "--out", dir / "out"};
    const int valid = *uniform_int(0, 2);
    for (int i = 0; i < valid; ++i) {
      const TomlKey k = *rc::gen::elementOf(independent_keys());
      args.insert(args.end(), {"--set", dotted(k) + "=" + *toml_value(k)});
    }
    const std::string wrong = *invalid_overlay();
    RC_TAG("--set " + wrong);
    args.insert(args.end(), {"--set", wrong});
    const ProcessResult r = run_process(kCli, args, dir);
    require_cli_refusal(r, "--set[" + std::to_string(valid + 1) + "]", 1, false, "--set " + wrong,
                        dir / "out");
  } else {
    const auto bad = *invalid_toml();
    RC_TAG("toml: " + bad.defect);
    const std::string path = dir / "scenario.toml";
    write_text(path, bad.text);
    const ProcessResult r = run_process(
        kCli, {"simulate", "--scenario", path, "--seed", "1", "--out", dir / "out"}, dir);
    require_cli_refusal(r, path, bad.bad_line, bad.line_is_lower_bound, bad.defect, dir / "out");
  }
}

}  // namespace
}  // namespace cmkf::property
