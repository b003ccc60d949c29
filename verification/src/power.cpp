#include "cmkf/verification/power.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cmkf/format/csv.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/format/text_file.hpp"
#include "cmkf/verification/statistics.hpp"

namespace cmkf::verification {

using io::InputError;

std::vector<PowerRecord> read_power_results(const std::string& path) {
  // Text columns (class, label) keep this off the numeric CSV reader; the format is simple and
  // fixed, so parse it here with the same strictness.
  std::istringstream in(io::read_text_file(path));
  std::string line;
  long lineno = 0;
  std::vector<PowerRecord> out;
  const std::string header = "class,magnitude,label,seed,runs,duration,failed";
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (lineno == 1) {
      if (line != header)
        throw io::InputError(path, 1, fmt::format("wrong header '{}', expected '{}'", line, header));
      continue;
    }
    if (line.empty()) continue;
    std::vector<std::string> c;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    if (c.size() != 7)
      throw io::InputError(path, lineno, fmt::format("expected 7 cells, got {}", c.size()));
    // The numeric cells through the strict CSV reader, under their own names.
    const std::vector<std::string> names{"magnitude", "seed", "runs", "duration", "failed"};
    const std::string num = fmt::format("{},{},{},{},{}", c[1], c[3], c[4], c[5], c[6]);
    const auto t = io::parse_csv(fmt::format("{}\n{}\n", fmt::join(names, ","), num), path, names);
    const auto& v = t.rows.at(0);
    // Whole numbers in range before any conversion (a cast of 1e300 to int is undefined).
    const auto whole_in = [&](double x, double lo, double hi, const char* what) {
      if (!(x >= lo && x <= hi && x == std::floor(x)))
        throw io::InputError(
            path, lineno,
            fmt::format("{} must be a whole number in [{:g}, {:g}], got {}", what, lo, hi, x));
    };
    whole_in(v[1], 0.0, 9007199254740992.0, "seed");  // 2^53: exact in the double it was read as
    // 1: one recording's single-run verdict (ci/model-recordings); campaigns have >= 2.
    whole_in(v[2], 1.0, 2147483647.0, "runs");
    PowerRecord r;
    r.fault_class = c[0];
    r.label = c[2];
    r.magnitude = v[0];
    r.seed = static_cast<std::uint64_t>(v[1]);
    r.runs = static_cast<int>(v[2]);
    r.duration = v[3];
    if (r.fault_class.empty()) throw io::InputError(path, lineno, "empty class");
    if (v[4] != 0.0 && v[4] != 1.0) throw io::InputError(path, lineno, "failed must be 0 or 1");
    if (!(r.magnitude > 0.0)) throw io::InputError(path, lineno, "magnitude must be > 0");
    r.failed = v[4] == 1.0;
    out.push_back(std::move(r));
  }
  if (lineno == 0) throw io::InputError(path, 1, "empty file, expected a header line");
  if (out.empty())
    throw io::InputError(path, lineno, "no results: the file has its header but no campaign");
  return out;
}

namespace {
void finish(PowerCell& c) {
  const Interval iv = clopper_pearson(c.alarms, c.campaigns, 0.95);
  c.rate = iv.estimate;
  c.lower = iv.lower;
  c.upper = iv.upper;
}
nlohmann::json cell_json(const PowerCell& c) {
  return {{"class", c.fault_class},   {"magnitude", c.magnitude}, {"label", c.label},
          {"campaigns", c.campaigns}, {"detections", c.alarms},   {"alarms", c.alarms},
          {"rate", c.rate},           {"lower", c.lower},         {"upper", c.upper}};
}
}  // namespace

namespace {

// The magnitude at which rate(c) crosses `level`, walking out from 1 through `cells` (sorted
// by |log magnitude|), interpolated in log |magnitude|; NaN if it never does. at_most: the
// first cell already reaches it.
double crossing(const std::vector<const PowerCell*>& cells, double level,
                double (*rate)(const PowerCell&), bool& at_most) {
  at_most = false;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    const double r = rate(*cells[k]);
    if (r < level) continue;
    if (k == 0) {
      at_most = true;
      return cells[0]->magnitude;
    }
    const double r0 = rate(*cells[k - 1]);
    const double x0 = std::log(cells[k - 1]->magnitude), x1 = std::log(cells[k]->magnitude);
    const double w = r > r0 ? (level - r0) / (r - r0) : 1.0;
    return std::exp(x0 + w * (x1 - x0));
  }
  return std::numeric_limits<double>::quiet_NaN();
}

std::vector<PowerThreshold> locate_thresholds(const std::vector<PowerCell>& classes) {
  std::vector<std::pair<std::string, int>> order;
  std::map<std::pair<std::string, int>, std::vector<const PowerCell*>> curves;
  for (const auto& c : classes) {
    if (c.magnitude == 1.0) continue;  // no direction: a fault of its own kind (delay, t4)
    const auto key = std::make_pair(c.fault_class, c.magnitude < 1.0 ? -1 : 1);
    if (!curves.count(key)) order.push_back(key);
    curves[key].push_back(&c);
  }
  std::vector<PowerThreshold> out;
  for (const auto& key : order) {
    auto& cells = curves[key];
    std::sort(cells.begin(), cells.end(), [](const PowerCell* a, const PowerCell* b) {
      return std::abs(std::log(a->magnitude)) < std::abs(std::log(b->magnitude));
    });
    for (const double level : kPowerLevels) {
      PowerThreshold t;
      t.fault_class = key.first;
      t.direction = key.second < 0 ? "below" : "above";
      t.level = level;
      bool at_most = false, unused = false;
      t.magnitude = crossing(
          cells, level, [](const PowerCell& c) { return c.rate; }, at_most);
      // The upper bound's curve crosses nearest 1, the lower bound's farthest (NaN: beyond the
      // magnitudes measured).
      const double near = crossing(
          cells, level, [](const PowerCell& c) { return c.upper; }, unused);
      const double far = crossing(
          cells, level, [](const PowerCell& c) { return c.lower; }, unused);
      t.low = key.second < 0 ? far : near;
      t.high = key.second < 0 ? near : far;
      t.status = std::isnan(t.magnitude) ? "not reached" : at_most ? "at most" : "interpolated";
      out.push_back(std::move(t));
    }
  }
  return out;
}

}  // namespace

PowerSummary summarize_power(const std::vector<PowerRecord>& records, double alpha_family) {
  PowerSummary s;
  s.alpha_family = alpha_family;
  s.false_alarm.fault_class = "correct";
  s.false_alarm.label = "correct filter";
  std::vector<std::pair<std::string, double>> order;
  std::map<std::pair<std::string, double>, PowerCell> cells;
  std::vector<std::string> correct_order;
  std::map<std::string, PowerCell> correct;
  for (const auto& r : records) {
    s.runs = r.runs;
    s.duration = r.duration;
    if (r.fault_class.starts_with("correct")) {
      if (!correct.count(r.fault_class)) {
        correct_order.push_back(r.fault_class);
        correct[r.fault_class] = PowerCell{r.fault_class, r.label, 1.0};
      }
      auto& c = correct[r.fault_class];
      ++c.campaigns;
      c.alarms += r.failed;
      continue;
    }
    const auto key = std::make_pair(r.fault_class, r.magnitude);
    if (!cells.count(key)) {
      order.push_back(key);
      cells[key] = PowerCell{r.fault_class, r.label, r.magnitude};
    }
    auto& c = cells[key];
    ++c.campaigns;
    c.alarms += r.failed;
  }
  for (const auto& k : correct_order) {
    finish(correct[k]);
    s.false_alarms.push_back(correct[k]);
    if (k == "correct") s.false_alarm = correct[k];
  }
  for (const auto& k : order) {
    finish(cells[k]);
    s.classes.push_back(cells[k]);
  }
  // Smallest magnitude (distance from 1 in log scale) detected with rate >= 0.99, per class
  // and direction.
  std::map<std::pair<std::string, int>, const PowerCell*> best;
  for (const auto& c : s.classes) {
    const int dir = c.magnitude < 1.0 ? -1 : 1;
    if (c.rate < 0.99) continue;
    auto& b = best[{c.fault_class, dir}];
    if (!b || std::abs(std::log(c.magnitude)) < std::abs(std::log(b->magnitude))) b = &c;
  }
  for (const auto& [k, c] : best)
    s.smallest_detected.push_back(
        {k.first, k.second < 0 ? "below" : "above", c->magnitude, c->rate, c->label});
  s.thresholds = locate_thresholds(s.classes);
  return s;
}

nlohmann::json PowerSummary::to_json() const {
  nlohmann::json j;
  j["format"] = "cmkf-power-1";
  j["alpha_family"] = alpha_family;
  j["campaign_size"] = {{"runs", runs}, {"duration", duration}};
  j["false_alarm"] = cell_json(false_alarm);
  j["false_alarms"] = nlohmann::json::array();
  for (const auto& c : false_alarms) j["false_alarms"].push_back(cell_json(c));
  j["classes"] = nlohmann::json::array();
  for (const auto& c : classes) j["classes"].push_back(cell_json(c));
  // One JSON object per element, in order.
  const auto array_of = [](const auto& items, const auto& object) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& x : items) a.push_back(object(x));
    return a;
  };
  j["smallest_detected_at_0.99"] = array_of(smallest_detected, [](const auto& d) {
    return nlohmann::json{{"class", d.fault_class},
                          {"direction", d.direction},
                          {"magnitude", d.magnitude},
                          {"rate", d.rate},
                          {"label", d.label}};
  });
  const auto number_or_null = [](double x) {
    return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
  };
  j["thresholds"] = array_of(thresholds, [&](const auto& t) {
    return nlohmann::json{{"class", t.fault_class},
                          {"direction", t.direction},
                          {"level", t.level},
                          {"status", t.status},
                          {"magnitude", number_or_null(t.magnitude)},
                          {"low", number_or_null(t.low)},
                          {"high", number_or_null(t.high)}};
  });
  return j;
}

io::CommandSummary run_power_summary(const PowerSummaryCommandOptions& o) {
  const double alpha_family = o.alpha_family;
  if (const std::string why = alpha_problem("--alpha", alpha_family); !why.empty())
    throw io::InputError("<command line>", 0, why);
  const auto s = summarize_power(read_power_results(o.results), alpha_family);
  io::OutputDir dir(o.out);
  dir.open("power.json") << s.to_json().dump(2) << "\n";
  auto& csv = dir.open("power.csv");
  csv << "class,magnitude,label,campaigns,alarms,rate,lower,upper\n";
  auto row = [&](const PowerCell& c) {
    csv << fmt::format("{},{},{},{},{},{},{},{}\n", c.fault_class, io::format_double(c.magnitude),
                       c.label, c.campaigns, c.alarms, io::format_double(c.rate),
                       io::format_double(c.lower), io::format_double(c.upper));
  };
  for (const auto& c : s.false_alarms) row(c);
  for (const auto& c : s.classes) row(c);
  dir.commit();
  io::CommandSummary summary;
  for (const auto& c : s.false_alarms)
    summary.message +=
        fmt::format("false-alarm rate, {}: {}/{} = {:.4f} [{:.4f}, {:.4f}] (designed {})\n",
                    c.label, c.alarms, c.campaigns, c.rate, c.lower, c.upper, alpha_family);
  for (const auto& c : s.classes)
    summary.message +=
        fmt::format("  {:<10} x{:<6g} detected {}/{} = {:.3f} [{:.3f}, {:.3f}]\n", c.fault_class,
                    c.magnitude, c.alarms, c.campaigns, c.rate, c.lower, c.upper);
  for (const auto& t : s.thresholds)
    summary.message += fmt::format(
        "  {:<10} {} 1: detected with probability {:g} at x{:.4g} [{:.4g}, "
        "{:.4g}] ({})\n",
        t.fault_class, t.direction, t.level, t.magnitude, t.low, t.high, t.status);
  return summary;
}

}  // namespace cmkf::verification
