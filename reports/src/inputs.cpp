#include "inputs.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/format/text_file.hpp"
#include "cmkf/verification/evidence.hpp"

namespace cmkf::reports::detail {

namespace fs = std::filesystem;
using io::InputError;

bool Table::has(const std::string& name) const {
  return std::find(t_.header.begin(), t_.header.end(), name) != t_.header.end();
}

std::vector<double> Table::col(const std::string& name) const {
  const std::size_t c = io::column(t_, name);
  std::vector<double> out;
  out.reserve(t_.rows.size());
  for (const auto& row : t_.rows) out.push_back(row[c]);
  return out;
}

void Table::require(const std::vector<std::string>& names) const {
  for (const auto& n : names) (void)io::column(t_, n);
}

const io::ParameterConvergence* find_convergence(const io::Evidence& e, std::string_view name) {
  for (const auto& c : e.convergence)
    if (c.parameter == name) return &c;
  return nullptr;
}

namespace {

struct Reader {
  fs::path dir;
  std::vector<InputFile>* files;

  std::string display(std::string_view rel) const { return (dir / fs::path(rel)).string(); }

  // Reads and hashes one file; the text is what gets parsed.
  std::string read(std::string_view rel) const {
    std::string text = io::read_text_file(display(rel));
    files->push_back({std::string(rel), io::sha256_hex(text), text.size()});
    return text;
  }
  // Parsed as it is read and hashed (the same bytes), never held whole beside its table.
  Table csv(std::string_view rel) const {
    io::CsvDigest digest;
    Table t(io::read_csv_any(display(rel), digest));
    files->push_back({std::string(rel), std::move(digest.sha256), digest.bytes});
    return t;
  }
  std::shared_ptr<const JsonDoc> json(std::string_view rel) const {
    return parse_json(read(rel), display(rel));
  }
};

double opt_number(const JsonView& v, const std::string& key) {
  const auto f = v.find(key);
  return f ? f->number() : kNaN;
}

std::string opt_text(const JsonView& v, const std::string& key) {
  const auto f = v.find(key);
  return f ? f->text() : std::string();
}

Campaign read_campaign(const Reader& r) {
  Campaign c;
  c.doc = r.json(io::files::kCampaignJson);
  const std::string campaign_sha256 = r.files->back().sha256;
  c.info = io::campaign_info_from_json(c.doc->root, c.doc->file);
  // Before any data file is read: every one the campaign wrote, as it wrote it; then
  // run.json's tie to these bytes of campaign.json, which hold those records.
  io::check_file_records(r.dir, c.doc->root, c.doc->file);
  io::check_run_tie(r.dir, "campaign_json_sha256", io::files::kCampaignJson, campaign_sha256);
  c.run = r.json(io::files::kRunJson);
  {
    const JsonView run = JsonView::root(c.run);
    if (!run.is_object()) run.fail("expected a JSON object");
    if (run.at("format").string() != io::kRunFormat)
      run.at("format").fail(fmt::format("format is not \"{}\"", io::kRunFormat));
  }
  if (c.is_seed()) {
    // The seed filter's Q_a entry (seed Fig. 6 and the configuration table only).
    const JsonView root = JsonView::root(c.doc);
    if (const auto config = root.find("config"))
      if (const auto filter = config->find("filter"))
        if (const auto q = filter->find("qa_form")) {
          c.qa_form = q->string();
          if (c.qa_form != "note" && c.qa_form != "paper")
            q->fail(fmt::format("qa_form '{}' is neither \"note\" nor \"paper\"", c.qa_form));
        }
  }
  return c;
}

Power read_power(const Reader& r) {
  Power p;
  const auto doc = r.json(kPowerJson);
  const JsonView root = JsonView::root(doc);
  if (!root.is_object()) root.fail("expected a JSON object");
  p.alpha_family = opt_number(root, "alpha_family");
  if (const auto size = root.find("campaign_size")) {
    p.runs = opt_number(*size, "runs");
    p.duration = opt_number(*size, "duration");
  }
  if (const auto fa = root.find("false_alarm")) {
    p.fa_campaigns = opt_number(*fa, "campaigns");
    p.fa_alarms = opt_number(*fa, "alarms");
    p.fa_rate = opt_number(*fa, "rate");
    p.fa_lower = opt_number(*fa, "lower");
    p.fa_upper = opt_number(*fa, "upper");
  }
  const auto cells = [](const JsonView& a, std::vector<PowerClass>& out) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      const JsonView c = a.at(i);
      PowerClass pc;
      pc.cls = c.at("class").string();
      pc.label = opt_text(c, "label");
      pc.magnitude = c.at("magnitude").number();
      pc.campaigns = opt_number(c, "campaigns");
      pc.detections = opt_number(c, "detections");
      pc.rate = opt_number(c, "rate");
      pc.lower = opt_number(c, "lower");
      pc.upper = opt_number(c, "upper");
      out.push_back(std::move(pc));
    }
  };
  if (const auto fas = root.find("false_alarms")) cells(*fas, p.false_alarms);
  cells(root.at("classes"), p.classes);
  if (const auto ts = root.find("thresholds"))
    for (std::size_t i = 0; i < ts->size(); ++i) {
      const JsonView t = ts->at(i);
      PowerThresholdRow row;
      row.cls = t.at("class").string();
      row.direction = t.at("direction").string();
      row.status = t.at("status").string();
      row.level = t.at("level").number();
      row.magnitude = t.at("magnitude").number_or_nan();
      row.low = t.at("low").number_or_nan();
      row.high = t.at("high").number_or_nan();
      p.thresholds.push_back(std::move(row));
    }
  return p;
}

// raw/run_NNNN.csv files (the names io::files::raw_file_name writes), sorted by NNNN.
std::vector<std::pair<long, std::string>> list_raw(const fs::path& dir) {
  std::vector<std::pair<long, std::string>> out;
  const fs::path raw = dir / fs::path(io::files::kRawDir);
  std::error_code ec;
  if (!fs::is_directory(raw, ec)) return out;
  for (const auto& entry : fs::directory_iterator(raw, ec)) {
    const std::string name = entry.path().filename().string();
    // The run number is the only digits in the name: parse them and check the name round-trips.
    std::string digits;
    for (const char ch : name)
      if (ch >= '0' && ch <= '9') digits += ch;
    if (digits.empty() || digits.size() > 9) continue;
    const long run = std::stol(digits);
    if (io::files::raw_file_name(run) != name) continue;
    out.emplace_back(run, std::string(io::files::kRawDir) + "/" + name);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The raw columns the report draws: time and the parameter estimates in use of every run (the
// seed's Fig. 6), and of the first run the state traces and the model's extra columns.
std::vector<std::string> raw_columns(const io::CampaignLayout& l, bool full) {
  std::vector<std::string> names{fixed_col::kT};
  for (const auto& p : l.parameters) names.push_back(io::col::raw_theta(p));
  if (!full) return names;
  for (const auto& s : l.states) {
    names.push_back(io::col::raw_true(s));
    names.push_back(io::col::raw_est(s));
    names.push_back(io::col::raw_sd(s));
  }
  for (const auto& e : l.raw_extra) names.push_back(e);
  return names;
}

void require_time(const Table& t, const std::vector<double>& time) {
  // Time is the x axis of every figure drawn from the table.
  for (std::size_t i = 0; i < time.size(); ++i)
    if (std::isnan(time[i]))
      throw InputError(t.path(), t.line(i), fmt::format("column '{}': empty cell", fixed_col::kT));
}

io::Evidence read_evidence_file(const Reader& r, std::string& file) {
  // Hashed from the same bytes that are parsed; located syntax errors from parse_json.
  const auto doc = r.json(io::files::kEvidenceJson);
  file = doc->file;
  return io::evidence_from_json(doc->root, doc->file);
}

}  // namespace

Inputs load_inputs(const fs::path& dir, std::size_t max_raw_runs, EvidenceCheck check) {
  Inputs in;
  in.dir = dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir.string(), 0, "not a directory (expected a campaign directory)");
  const Reader r{dir, &in.files};

  in.campaign = read_campaign(r);
  const io::CampaignLayout& l = in.campaign.layout();

  in.ensemble = r.csv(io::files::kEnsembleCsv);
  {
    // Only the columns the report draws are required, so that the report keeps working when
    // the campaign adds or drops columns it does not use.
    std::vector<std::string> need{fixed_col::kT, fixed_col::kRuns, fixed_col::kNeesMean,
                                  fixed_col::kNisMean};
    for (const auto& s : l.states) need.push_back(io::col::nees_comp_mean(s));
    for (const auto& p : l.parameters) {
      need.push_back(io::col::theta_mean(p));
      need.push_back(io::col::theta_q05(p));
      need.push_back(io::col::theta_q50(p));
      need.push_back(io::col::theta_q95(p));
    }
    in.ensemble.require(need);
    require_time(in.ensemble, in.ensemble.col(fixed_col::kT));
  }

  in.runs = r.csv(io::files::kRunsCsv);
  {
    std::vector<std::string> need{fixed_col::kRun};
    for (const auto& j : l.measurements)
      for (int lag = 1; lag <= l.lags; ++lag) need.push_back(io::col::rho(j, lag));
    in.runs.require(need);
  }

  if (fs::exists(dir / fs::path(io::files::kBlocksCsv), ec)) {
    in.blocks = r.csv(io::files::kBlocksCsv);
    in.blocks->require({fixed_col::kRun, fixed_col::kBlock, fixed_col::kTStart, fixed_col::kTEnd,
                        fixed_col::kNeesAvg, fixed_col::kNisAvg});
  }

  const auto raw_files = list_raw(dir);
  for (std::size_t k = 0; k < raw_files.size() && k < max_raw_runs; ++k) {
    const Table t = r.csv(raw_files[k].second);
    RawRun run;
    run.relative = raw_files[k].second;
    run.run = raw_files[k].first;
    const auto names = raw_columns(l, k == 0);
    t.require(names);
    for (const auto& n : names) run.cols.emplace(n, t.col(n));
    require_time(t, run.cols.at(fixed_col::kT));
    in.raw.push_back(std::move(run));
  }

  in.evidence = read_evidence_file(r, in.evidence_file);
  // The verdict shown is the one the checked data give, never the file's word for it.
  if (check == EvidenceCheck::kRecomputed)
    in.evidence = verification::checked_evidence(dir);
  else
    verification::check_judged(dir, in.evidence, in.evidence_file);
  // Evidence of another model (a campaign rerun after cmkf verify) would be reported against
  // the wrong names.
  if (!in.evidence.parameters.empty() && in.evidence.parameters != l.parameters)
    throw InputError(
        in.evidence_file, 0,
        fmt::format("parameters [{}], but campaign.json's model has [{}] (stale "
                    "evidence.json? rerun cmkf verify)",
                    fmt::join(in.evidence.parameters, ", "), fmt::join(l.parameters, ", ")));
  if (fs::exists(dir / fs::path(kPowerJson), ec)) in.power = read_power(r);
  return in;
}

}  // namespace cmkf::reports::detail
