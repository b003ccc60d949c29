#pragma once
/// @file gen_text.hpp
/// Property-suite generators, part 4: valid and invalid CSV and TOML inputs of the CLI
/// formats, each with the line a parser must name, invalid `--set` overlays, recordings and
/// small campaign configurations (--set overlays of the seed scenario).
#include "gen_numerics.hpp"

namespace cmkf::property {

// =============================================================================================
// Text inputs (the CLI's CSV and TOML formats)
// =============================================================================================

/// One generated input file. For an invalid file, `bad_line` is the 1-based line a parser
/// must name (`cmkf: error: FILE:LINE: reason`, exit code 2).
struct TextCase {
  std::string file;  ///< the name a parser would report
  std::string text;
  bool valid = true;
  int bad_line = 0;    ///< 0 when valid
  std::string defect;  ///< what is wrong ("" when valid)
  /// CSV only: the numeric rows a parser must return for a valid file (exactly: every value
  /// is printed with 17 significant digits).
  std::vector<std::vector<double>> rows;
  /// TOML only: a syntax error (invalid TOML) rather than a schema error (valid TOML that
  /// breaks the scenario schema).
  bool syntax_error = false;
  /// The defect may only be detectable later than bad_line (an unclosed multi-line TOML
  /// array): a parser must then name bad_line or a later line.
  bool line_is_lower_bound = false;
};

inline void showValue(const TextCase& t, std::ostream& os) {
  os << "TextCase{file = " << t.file << ", valid = " << t.valid << ", bad_line = " << t.bad_line
     << ", defect = \"" << t.defect << "\", text =\n"
     << t.text << "\n}";
}

inline std::string format_double(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}

/// Which CSV file of the CLI formats (docs/cli.md, "File formats").
enum class CsvFile { Imu, Fixes, Truth };

/// A CSV file's name and columns, one row per CsvFile in its order.
struct CsvFormat {
  const char* name;
  std::vector<std::string> columns;
};

inline const CsvFormat& csv_format(CsvFile f) {
  static const CsvFormat kFormats[] = {
      {"imu.csv", {"t", "dv_x", "dv_y"}},
      {"fixes.csv", {"t", "r_x", "v_x", "r_y", "v_y"}},
      {"truth.csv", {"t", "r_x", "v_x", "b_x", "r_y", "v_y", "b_y"}},
  };
  return kFormats[static_cast<std::size_t>(f)];
}

inline std::vector<std::string> csv_columns(CsvFile f) { return csv_format(f).columns; }

inline const char* csv_name(CsvFile f) { return csv_format(f).name; }

inline void showValue(CsvFile f, std::ostream& os) { os << csv_name(f); }

/// A valid file: the header, then 1..40 rows with t = k dt (uniform) and finite values.
inline rc::Gen<TextCase> valid_csv(CsvFile f) {
  return rc::gen::exec([f] {
    TextCase c;
    c.file = csv_name(f);
    const auto cols = csv_columns(f);
    for (std::size_t j = 0; j < cols.size(); ++j) {
      if (j) c.text += ',';
      c.text += cols[j];
    }
    c.text += "\n";
    const double dt = *rc::gen::element(0.01, 0.1, 0.5, 1.0);
    const int rows = *uniform_int(1, 40);
    for (int k = 0; k < rows; ++k) {
      std::vector<double> row{static_cast<double>(k) * dt};
      for (std::size_t j = 1; j < cols.size(); ++j)
        row.push_back(*signed_unit() * std::pow(10.0, *uniform_int(-8, 3)));
      for (std::size_t j = 0; j < row.size(); ++j) {
        if (j) c.text += ',';
        c.text += format_double(row[j]);
      }
      c.text += "\n";
      c.rows.push_back(std::move(row));
    }
    return c;
  });
}

/// `valid` (a valid file of format f) with exactly one defect, at a known line.
inline rc::Gen<TextCase> corrupt_csv(CsvFile f, TextCase valid) {
  return rc::gen::exec([f, valid] {
    TextCase c = valid;
    c.valid = false;
    c.rows.clear();
    std::vector<std::string> lines;
    {
      std::istringstream is(c.text);
      for (std::string line; std::getline(is, line);) lines.push_back(line);
    }
    const auto ncols = csv_columns(f).size();
    const int data_rows = static_cast<int>(lines.size()) - 1;
    enum Defect { Header, Missing, Extra, NonNumeric, NonFinite, TimeOrder, Empty };
    const std::vector<Defect> defects =
        data_rows >= 2
            ? std::vector<Defect>{Header, Missing, Extra, NonNumeric, NonFinite, TimeOrder, Empty}
            : std::vector<Defect>{Header, Missing, Extra, NonNumeric, NonFinite, Empty};
    const Defect d = *rc::gen::elementOf(defects);
    const int row = *uniform_int(1, data_rows);  // line index (0 is the header)
    auto fields = [&](int i) {
      std::vector<std::string> out;
      std::string cell;
      std::istringstream is(lines[static_cast<std::size_t>(i)]);
      while (std::getline(is, cell, ',')) out.push_back(cell);
      return out;
    };
    auto join = [](const std::vector<std::string>& v) {
      std::string s;
      for (std::size_t j = 0; j < v.size(); ++j) {
        if (j) s += ',';
        s += v[j];
      }
      return s;
    };
    // A column index in [first, ncols); NonFinite starts at 1 to leave the time column alone.
    auto column = [&](int first) {
      return static_cast<std::size_t>(*uniform_int(first, static_cast<int>(ncols) - 1));
    };
    // Line i (0 is the header) rewritten with `edit` applied to its fields: the one defect.
    auto edit_line = [&](int i, std::string defect, auto edit) {
      auto v = fields(i);
      edit(v);
      lines[static_cast<std::size_t>(i)] = join(v);
      c.bad_line = i + 1;
      c.defect = std::move(defect);
    };
    using Fields = std::vector<std::string>;
    switch (d) {
      case Header:
        edit_line(0, "header is not " + join(csv_columns(f)), [&](Fields& h) {
          const auto j = column(0);
          h[j] = *rc::gen::element<std::string>("time", "dvx", "x", "", h[j] + "_");
        });
        break;
      case Missing:
        edit_line(row, "row has too few fields", [](Fields& v) { v.pop_back(); });
        break;
      case Extra:
        edit_line(row, "row has too many fields", [](Fields& v) { v.push_back("0"); });
        break;
      case NonNumeric:
        edit_line(row, "field is not a number", [&](Fields& v) {
          const auto j = column(0);  // drawn first: the order of the draws fixes what a seed gives
          v[j] = *rc::gen::element<std::string>("abc", "1.0x", "", "--1", "1e", "1.5.2");
        });
        break;
      case NonFinite:
        edit_line(row, "field is not finite", [&](Fields& v) {
          const auto j = column(1);  // drawn first: the order of the draws fixes what a seed gives
          v[j] = *rc::gen::element<std::string>("nan", "NaN", "inf", "-inf", "1e999");
        });
        break;
      case TimeOrder: {
        // Row >= 2: repeat the previous row's time (zero step), not uniform.
        const int r2 = std::max(row, 2);
        edit_line(r2, "time does not advance by dt", [&](Fields& v) { v[0] = fields(r2 - 1)[0]; });
        break;
      }
      case Empty: {
        lines.clear();
        c.bad_line = 1;
        c.defect = "file is empty (no header)";
        break;
      }
    }
    c.text.clear();
    for (const auto& line : lines) c.text += line + "\n";
    return c;
  });
}

/// A file with exactly one defect, at a known line.
inline rc::Gen<TextCase> invalid_csv(CsvFile f) {
  return rc::gen::exec([f] { return *corrupt_csv(f, *valid_csv(f)); });
}

/// A recording as `cmkf estimate` reads it (docs/cli.md, "File formats"): imu.csv with 2..40 rows and
/// fixes.csv with as many rows or one more, at the shared times t0 + k dt (t0 a multiple of dt
/// up to 1000 dt), every value finite and printed with 17 significant digits.
struct Recording {
  double dt = 0.0;
  TextCase imu;    ///< rows t, dv_x, dv_y
  TextCase fixes;  ///< rows t, r_x, v_x, r_y, v_y
};

inline void showValue(const Recording& r, std::ostream& os) {
  os << "Recording{dt = " << format_double(r.dt) << ",\n imu = ";
  showValue(r.imu, os);
  os << ",\n fixes = ";
  showValue(r.fixes, os);
  os << "}";
}

inline rc::Gen<Recording> valid_recording() {
  return rc::gen::exec([] {
    Recording r;
    r.dt = *rc::gen::element(0.01, 0.1, 0.5, 1.0);
    const double t0 = r.dt * *uniform_int(0, 1000);
    const int imu_rows = *uniform_int(2, 40);
    const int fix_rows = imu_rows + *uniform_int(0, 1);
    auto make = [&](CsvFile f, int rows) {
      TextCase c;
      c.file = csv_name(f);
      const auto cols = csv_columns(f);
      for (std::size_t j = 0; j < cols.size(); ++j) {
        c.text += j ? "," : "";
        c.text += cols[j];
      }
      c.text += "\n";
      for (int k = 0; k < rows; ++k) {
        std::vector<double> row{t0 + static_cast<double>(k) * r.dt};
        for (std::size_t j = 1; j < cols.size(); ++j)
          row.push_back(*signed_unit() * std::pow(10.0, *uniform_int(-8, 3)));
        for (std::size_t j = 0; j < row.size(); ++j) {
          c.text += j ? "," : "";
          c.text += format_double(row[j]);
        }
        c.text += "\n";
        c.rows.push_back(std::move(row));
      }
      return c;
    };
    r.imu = make(CsvFile::Imu, imu_rows);
    r.fixes = make(CsvFile::Fixes, fix_rows);
    return r;
  });
}

/// A scenario file (docs/cli.md, "Scenario keys", montecarlo/include/cmkf/montecarlo/scenario.hpp):
/// `dt`, `duration`, `[truth]`, `[truth.profile]`, `[filter]` and `[campaign]`, every key present
/// or absent at random (absent keys take the built-in seed scenario's values), all values of
/// the right type, length and range. Two cross-key rules of the format hold by construction:
/// duration >= 3 dt (at least 3 steps) and campaign.block >= dt (the default block, 60 s,
/// bounds dt: dt <= 10 s here).
struct TomlKey {
  std::string table;  ///< "" (top level), "truth", "truth.profile", "filter" or "campaign"
  std::string key;
  int length = 0;  ///< 0 for a scalar, else the array length
  bool is_string = false;
  std::vector<std::string> choices;  ///< the values a string key accepts
  bool is_integer = false;
  std::int64_t lo = 0, hi = 0;  ///< the integer's range
};

inline void showValue(const TomlKey& k, std::ostream& os) {
  os << "TomlKey{" << (k.table.empty() ? k.key : k.table + "." + k.key);
  if (k.is_string) {
    os << ", one of";
    for (const auto& c : k.choices) os << " \"" << c << "\"";
  } else if (k.is_integer) {
    os << ", integer in [" << k.lo << ", " << k.hi << "]";
  } else {
    os << (k.length ? ", array of " + std::to_string(k.length) + " numbers" : ", number");
  }
  os << "}";
}

/// The ranges of campaign.runs and campaign.chunk_runs (the montecarlo module's
/// kMinCampaignRuns, kMaxCampaignRuns, kMaxChunkRuns: this header does not depend on that
/// module; parser_properties.cpp asserts that they agree).
inline constexpr std::int64_t kSchemaRunsLo = 2;
inline constexpr std::int64_t kSchemaRunsHi = std::int64_t{1} << 40;
inline constexpr std::int64_t kSchemaChunkRunsHi = std::int64_t{1} << 16;

inline std::vector<TomlKey> scenario_schema() {
  constexpr std::int64_t kMax = std::numeric_limits<std::int64_t>::max();
  auto number = [](std::string table, std::string key, int length) {
    TomlKey k;
    k.table = std::move(table);
    k.key = std::move(key);
    k.length = length;
    return k;
  };
  auto choice = [](std::string table, std::string key, std::vector<std::string> values) {
    TomlKey k;
    k.table = std::move(table);
    k.key = std::move(key);
    k.is_string = true;
    k.choices = std::move(values);
    return k;
  };
  auto integer = [](std::string table, std::string key, std::int64_t lo, std::int64_t hi) {
    TomlKey k;
    k.table = std::move(table);
    k.key = std::move(key);
    k.is_integer = true;
    k.lo = lo;
    k.hi = hi;
    return k;
  };
  // [truth] and [filter] hold the same noise model (docs/cli.md, "Scenario keys"): the rate
  // `s_v` (S_v, for the filter its start S_v0), sigma_ss and tau per axis, R_diag per fix entry.
  auto noise = [&](const std::string& table, const std::string& s_v) {
    return std::vector<TomlKey>{number(table, s_v, 2), number(table, "sigma_ss", 2),
                                number(table, "tau", 2), number(table, "R_diag", 4)};
  };
  std::vector<TomlKey> keys{number("", "dt", 0), number("", "duration", 0)};
  auto add = [&keys](std::vector<TomlKey> more) {
    keys.insert(keys.end(), more.begin(), more.end());
  };
  add(noise("truth", "S_v"));
  add({choice("truth", "vrw_shape", {"gaussian", "student_t4"}),
       integer("truth", "fix_delay", 0, 1000), number("truth.profile", "radius", 0),
       number("truth.profile", "period", 0)});
  add(noise("filter", "S_v0"));
  add({choice("filter", "estimator", {"cm", "fixed"}),
       choice("filter", "qa_form", {"note", "paper"}),
       integer("campaign", "runs", kSchemaRunsLo, kSchemaRunsHi),
       integer("campaign", "seed", 0, kMax), integer("campaign", "record_every", 1, kMax),
       integer("campaign", "raw_runs", 0, kMax), integer("campaign", "raw_every", 1, kMax),
       number("campaign", "block", 0), integer("campaign", "chunk_runs", 1, kSchemaChunkRunsHi)});
  return keys;
}

/// A valid value (TOML text) of key `k` on its own: a string among its choices, an integer in its
/// range (small values mostly, the extremes sometimes), a positive number log-uniform on
/// [1e-3, 1e3], an array of positive numbers log-uniform on [1e-9, 1e4]. (dt, duration and
/// campaign.block are bound together; valid_toml draws them.)
inline rc::Gen<std::string> toml_value(TomlKey k) {
  return rc::gen::exec([k] {
    if (k.is_string) return "\"" + *rc::gen::elementOf(k.choices) + "\"";
    if (k.is_integer) {
      const std::int64_t hi = std::min<std::int64_t>(k.hi, k.lo + 100000);
      const std::int64_t v = *rc::gen::weightedOneOf<std::int64_t>(
          {{8, rc::gen::resize(kFullSize, rc::gen::inRange<std::int64_t>(k.lo, hi + 1))},
           {1, rc::gen::just(k.lo)},
           {1, rc::gen::just(k.hi)}});
      return std::to_string(v);
    }
    if (k.length == 0) return format_double(*log_uniform(1e-3, 1e3));
    std::string value = "[";
    for (int i = 0; i < k.length; ++i) {
      if (i) value += ", ";
      value += format_double(*log_uniform(1e-9, 1e4));
    }
    return value + "]";
  });
}

/// The scenario keys whose every valid value (toml_value) is valid on its own: all but dt,
/// duration and campaign.block, which the cross-key rules bind together.
inline std::vector<TomlKey> independent_keys() {
  std::vector<TomlKey> keys;
  for (const auto& k : scenario_schema())
    if (k.key != "dt" && k.key != "duration" && k.key != "block") keys.push_back(k);
  return keys;
}

/// The dotted name of a key, as `--set` takes it.
inline std::string dotted(const TomlKey& k) {
  return k.table.empty() ? k.key : k.table + "." + k.key;
}

inline rc::Gen<TextCase> valid_toml() {
  return rc::gen::exec([] {
    TextCase c;
    c.file = "scenario.toml";
    std::string current = "";
    double dt = 0.1;  // the seed scenario's, when absent
    for (const auto& k : scenario_schema()) {
      if (!*rc::gen::arbitrary<bool>() && k.key != "dt") continue;
      if (k.table != current) {
        c.text += "\n[" + k.table + "]\n";
        current = k.table;
      }
      std::string value;
      if (k.key == "dt") {
        dt = *log_uniform(1e-3, 10.0);
        value = format_double(dt);
      } else if (k.key == "duration") {
        value = format_double(dt * *log_uniform(3.0, 1e5));  // >= 3 steps
      } else if (k.key == "block") {
        value = format_double(dt * *log_uniform(1.0, 1e3));  // >= one step
      } else {
        value = *toml_value(k);
      }
      c.text += k.key + " = " + value + "\n";
    }
    return c;
  });
}

/// A scenario with one defect at a known line: a TOML syntax error, or valid TOML that breaks
/// the schema (unknown key, wrong type, wrong array length, non-positive value, a string
/// outside its choices, an integer out of its range or not an integer).
inline rc::Gen<TextCase> invalid_toml() {
  return rc::gen::exec([] {
    TextCase c = *valid_toml();
    c.valid = false;
    std::vector<std::string> lines;
    {
      std::istringstream is(c.text);
      for (std::string line; std::getline(is, line);) lines.push_back(line);
    }
    // Lines holding a key = value pair (dt is always present, so there is at least one).
    std::vector<int> kv;
    for (int i = 0; i < static_cast<int>(lines.size()); ++i)
      if (lines[static_cast<std::size_t>(i)].find(" = ") != std::string::npos) kv.push_back(i);
    const int at = *rc::gen::elementOf(kv);
    std::string& line = lines[static_cast<std::size_t>(at)];
    const std::string key = line.substr(0, line.find(" = "));
    const std::string value = line.substr(line.find(" = ") + 3);
    const bool is_array = !value.empty() && value.front() == '[';
    const bool is_string = !value.empty() && value.front() == '"';
    std::string table;  // the table the line is in: the last "[...]" header above it
    for (int i = 0; i < at; ++i) {
      const std::string& l = lines[static_cast<std::size_t>(i)];
      if (!l.empty() && l.front() == '[') table = l.substr(1, l.size() - 2);
    }
    TomlKey spec;
    for (const auto& k : scenario_schema())
      if (k.table == table && k.key == key) spec = k;
    const bool is_integer = spec.is_integer && !is_array && !is_string;
    enum Defect {
      Unterminated,
      MissingEquals,
      BareWord,
      UnclosedArray,
      Duplicate,
      UnknownKey,
      WrongType,
      WrongLength,
      NonPositive,
      NotAChoice,
      OutOfRange,
      NotAnInteger
    };
    std::vector<Defect> defects{Unterminated, MissingEquals, BareWord,
                                Duplicate,    UnknownKey,    WrongType};
    if (is_array) {
      defects.push_back(UnclosedArray);
      defects.push_back(WrongLength);
    }
    if (!is_array && !is_string) defects.push_back(NonPositive);
    if (is_string) defects.push_back(NotAChoice);
    if (is_integer) {
      defects.push_back(OutOfRange);
      defects.push_back(NotAnInteger);
    }
    const Defect d = *rc::gen::elementOf(defects);
    c.bad_line = at + 1;
    // The defects of the TOML syntax itself, refused before any key is looked at.
    c.syntax_error = d == Unterminated || d == MissingEquals || d == BareWord ||
                     d == UnclosedArray || d == Duplicate;
    // The reader's reason for each defect, in the order of Defect.
    static const char* const kReason[] = {"unterminated string",
                                          "missing '='",
                                          "bare word is not a value",
                                          "unclosed array",
                                          "duplicate key",
                                          "unknown key",
                                          "wrong type",
                                          "wrong array length",
                                          "value must be positive",
                                          "string is not one of its choices",
                                          "integer out of range",
                                          "not an integer"};
    c.defect = kReason[d];
    switch (d) {
      case Unterminated:
        line = key + " = \"abc";
        break;
      case MissingEquals:
        line = key + " " + value;
        break;
      case BareWord:
        line = key + " = fast";
        break;
      case UnclosedArray:
        line = key + " = " + value.substr(0, value.size() - 1);
        // TOML allows multi-line arrays: the error shows where the array should have closed.
        c.line_is_lower_bound = true;
        break;
      case Duplicate:
        lines.insert(lines.begin() + at + 1, line);
        c.bad_line = at + 2;
        break;
      case UnknownKey:
        line = key + "_typo = " + value;
        break;
      case WrongType:
        line = key + " = " + (is_string ? std::string("1.5") : std::string("\"1.5\""));
        break;
      case WrongLength: {
        const std::string inner = value.substr(1, value.size() - 2);
        line = key + " = [" + inner + ", 1.0]";
        break;
      }
      case NonPositive:
        // The table radius may be zero (a sensor at the centre); every other scalar must be
        // positive (an integer key refuses these as not integers).
        line = key + " = " +
               (key == "radius" ? *rc::gen::element<std::string>("-1.0", "-1e-9")
                                : *rc::gen::element<std::string>("0.0", "-1.0", "-1e-9"));
        break;
      case NotAChoice:
        line = key + " = " +
               *rc::gen::element<std::string>("\"\"", "\"Seed\"", "\"other\"", "\"note \"");
        break;
      case OutOfRange: {
        std::vector<std::int64_t> out{spec.lo - 1};
        if (spec.hi < std::numeric_limits<std::int64_t>::max()) out.push_back(spec.hi + 1);
        line = key + " = " + std::to_string(*rc::gen::elementOf(out));
        break;
      }
      case NotAnInteger:
        line = key + " = " + *rc::gen::element<std::string>("1.5", "2.0", "1e3");
        break;
    }
    c.text.clear();
    for (const auto& l : lines) c.text += l + "\n";
    return c;
  });
}

/// An invalid `--set KEY=VALUE` overlay of the seed scenario, each refused at `--set[i]:1`:
/// no '=', an empty or malformed key, a value that is not TOML, an unknown key or table, a
/// wrong type, array length or range, a string outside its choices.
inline rc::Gen<std::string> invalid_overlay() {
  return rc::gen::element<std::string>(
      "truth.S_v=[1e-6]", "truth.sigma_ss=\"x\"", "filter.nosuch=1.0", "nosuch.key=1.0",
      "truth.profile.radius=-1.0", "filter.estimator=\"kalman\"", "campaign.runs=0", "dt=[0.1,",
      "no_equals_sign", "=1.0", "truth..S_v=[1e-6,1e-6]", "dt=fast", "truth.tau=[1.0, 0.0]",
      "truth=1.0", "truth.profile.period.x=1.0");
}

// =============================================================================================
// Campaign configurations
// =============================================================================================

/// A small campaign configuration: the seed scenario with these --set overlays.
struct SmallCampaign {
  std::int64_t runs = 1;
  std::uint64_t seed = 0;
  int chunks = 1;
  std::vector<std::string> sets;
};

inline void showValue(const SmallCampaign& c, std::ostream& os) {
  os << "SmallCampaign{runs = " << c.runs << ", seed = " << c.seed << ", chunks = " << c.chunks
     << ", sets =";
  for (const auto& s : c.sets) os << " '" << s << "'";
  os << "}";
}

/// 2-8 runs, 3-50 steps of 0.1 s, any chunk size, any recording decimation, raw files for some
/// runs, blocks shorter or longer than the run, checkpoints or none, either estimator, and the
/// fault-injection keys, so that every output column is exercised.
inline rc::Gen<SmallCampaign> small_campaign() {
  return rc::gen::exec([] {
    SmallCampaign c;
    c.runs = *uniform_int(2, 8);
    c.seed =
        *rc::gen::resize(kFullSize, rc::gen::inRange<std::uint64_t>(0, std::uint64_t{1} << 62));
    const int chunk_runs = *uniform_int(1, static_cast<int>(c.runs));
    c.chunks = static_cast<int>((c.runs + chunk_runs - 1) / chunk_runs);
    const int steps = *uniform_int(3, 50);
    const double duration = 0.1 * steps;
    c.sets = {
        fmt::format("duration={}", format_double(duration)),
        fmt::format("campaign.chunk_runs={}", chunk_runs),
        fmt::format("campaign.record_every={}", *uniform_int(1, steps + 2)),
        fmt::format("campaign.raw_runs={}", *uniform_int(0, static_cast<int>(c.runs))),
        fmt::format("campaign.raw_every={}", *uniform_int(1, 5)),
        fmt::format("campaign.block={}", *rc::gen::element(0.3, 1.0, 60.0)),
        fmt::format("filter.estimator=\"{}\"", *rc::gen::element<std::string>("cm", "fixed")),
        fmt::format("truth.vrw_shape=\"{}\"",
                    *rc::gen::element<std::string>("gaussian", "student_t4")),
        fmt::format("truth.fix_delay={}", *uniform_int(0, 2))};
    if (*rc::gen::arbitrary<bool>())
      c.sets.push_back(fmt::format("campaign.checkpoints=[{}, {}]", format_double(duration / 2),
                                   format_double(duration)));
    return c;
  });
}

}  // namespace cmkf::property
