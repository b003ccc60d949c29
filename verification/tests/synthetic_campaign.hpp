#pragma once
// Synthetic campaign directories in the campaign format (cmkf/format/campaign_format.hpp) for
// the `cmkf verify` tests: campaign.json from io::CampaignInfo::model_json(), and tables whose
// statistics are drawn from the null distributions the checks assume, or from a named
// departure. Every column of the format's headers is written; the columns no check reads hold
// zeros.
#include <unistd.h>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/file_records.hpp"

namespace cmkf::verification::testing {

struct Synthetic {
  io::CampaignInfo info;         ///< layout, sizes, matrices; runs and seed are taken from here
  double block = 60.0;           ///< blocks.csv block length, s
  double ensemble_every = 60.0;  ///< ensemble.csv row spacing, s
  /// sd of the raw estimate of parameter i at checkpoint t (what the estimator should show).
  std::function<double(double t, int i)> theta_sd;
  double nees_scale = 1.0;  // departure: NEES inflated (covariance too small)
  double nis_scale = 1.0;   // departure: NIS inflated (R too small)
  double theta_bias = 0.0;  // departure: relative bias of the estimate
  double rho_mean = 0.0;    // departure: coloured innovations
  double kurt_shift = 0.0;  // departure: heavy-tailed innovations
  /// Departure: run `diverged_run` diverges at `diverged_at` (a block start): its block
  /// statistics from then on, its per-run innovation statistics and the ensemble means from then
  /// on are undefined (empty cells), as the campaign writes them for a filter gone non-finite.
  int diverged_run = -1;
  double diverged_at = 0.0;
};

inline std::vector<std::string> split_header(const std::string& h) {
  std::vector<std::string> out;
  std::stringstream ss(h);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}

// One CSV row in the header's order; columns not in `v` hold 0, an entry NaN an empty cell.
inline void write_row(std::ostream& os, const std::vector<std::string>& header,
                      const std::map<std::string, double>& v) {
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (i) os << ',';
    const auto it = v.find(header[i]);
    const double x = it == v.end() ? 0.0 : it->second;
    if (!std::isnan(x)) os << io::format_double(x);
  }
  os << '\n';
}

inline void write_campaign_json(const io::CampaignInfo& c, const std::filesystem::path& dir) {
  const nlohmann::json j = {{"format", io::kCampaignFormat},
                            {"runs", c.runs},
                            {"seed", c.seed},
                            {"config", nlohmann::json::object()},
                            {"model", c.model_json()}};
  std::ofstream(dir / io::files::kCampaignJson) << j.dump(2);
  io::seal_campaign_files(dir);  // the records of the data files already there
}

inline std::filesystem::path write_campaign(const Synthetic& s, const std::string& name) {
  namespace fs = std::filesystem;
  const io::CampaignInfo& c = s.info;
  const io::CampaignLayout& l = c.layout;
  const fs::path dir =
      fs::temp_directory_path() / ("cmkf_verify_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::mt19937_64 g(c.seed);
  std::normal_distribution<double> n01;
  const int runs = static_cast<int>(c.runs);
  const double n = l.n(), m = l.m();
  write_campaign_json(c, dir);
  {
    // Per-run offsets make consecutive blocks correlated (as in a real filter), which the window
    // test must tolerate: it only relies on independence across runs.
    std::ofstream b(dir / io::files::kBlocksCsv);
    const std::string header = io::blocks_header(l);
    b << header << '\n';
    const auto cols = split_header(header);
    const int nb = static_cast<int>(std::round(c.duration / s.block));
    for (int r = 0; r < runs; ++r) {
      const double off = 0.3 * n01(g);
      for (int k = 0; k < nb; ++k) {
        std::map<std::string, double> v{{"run", r},
                                        {"block", k},
                                        {"t_start", k * s.block},
                                        {"t_end", (k + 1) * s.block},
                                        {"nees_avg", s.nees_scale * (n + off + 0.2 * n01(g))},
                                        {"nis_avg", s.nis_scale * (m + 0.5 * off + 0.1 * n01(g))},
                                        {"steps", s.block / c.dt}};
        for (const auto& st : l.states)
          v[io::col::nees_comp_avg(st)] = s.nees_scale * (1.0 + off / n + 0.05 * n01(g));
        if (r == s.diverged_run && k * s.block >= s.diverged_at)
          for (auto& [column, x] : v)
            if (column.starts_with("nees") || column.starts_with("nis")) x = NAN;
        write_row(b, cols, v);
      }
    }
  }
  {
    std::ofstream e(dir / io::files::kEnsembleCsv);
    const std::string header = io::ensemble_header(l);
    e << header << '\n';
    const auto cols = split_header(header);
    std::chi_squared_distribution<double> cn(n * runs), cm(m * runs);
    const int rows = static_cast<int>(std::round(c.duration / s.ensemble_every));
    for (int k = 0; k <= rows; ++k) {
      const double t = s.ensemble_every * k;
      const double step = std::round(t / c.dt);
      const bool fix = k > 0 && std::fmod(step, c.measure_every) == 0.0;
      const bool lost = s.diverged_run >= 0 && t >= s.diverged_at;
      const double nees = s.nees_scale * cn(g) / runs, nis = s.nis_scale * cm(g) / runs;
      write_row(e, cols,
                {{"step", step},
                 {"t", t},
                 {"runs", runs},
                 {"nees_mean", lost ? NAN : nees},
                 {"nis_mean", fix && !lost ? nis : NAN}});
    }
  }
  {
    std::ofstream f(dir / io::files::kRunsCsv);
    const std::string header = io::runs_header(l, c.checkpoints);
    f << header << '\n';
    const auto cols = split_header(header);
    // Per-run sample kurtosis of w Gaussian steps: mean 3w/(w+2), sd sqrt(24/w).
    const double w = 30000.0;
    for (int r = 0; r < runs; ++r) {
      std::map<std::string, double> v{{"run", r}, {"seed", static_cast<double>(c.seed)}};
      for (const double t : c.checkpoints)
        for (int i = 0; i < l.p(); ++i) {
          const std::string& p = l.parameters[static_cast<std::size_t>(i)];
          const double truth = c.truth.theta[i];
          const double raw = c.adaptive ? truth * (1 + s.theta_bias) + s.theta_sd(t, i) * n01(g)
                                        : c.filter.theta[i];
          v[io::col::theta_raw_at(p, t)] = raw;
          v[io::col::theta_at(p, t)] = std::abs(raw);
        }
      for (const auto& j : l.measurements)
        for (int L = 1; L <= l.lags; ++L)
          v[io::col::rho(j, L)] = s.rho_mean + n01(g) / std::sqrt(w);
      v["white_steps"] = w;
      for (const auto& j : l.measurements)
        v[io::col::kurt(j)] = 3.0 * w / (w + 2.0) + s.kurt_shift + std::sqrt(24.0 / w) * n01(g);
      if (r == s.diverged_run)
        for (auto& [column, x] : v)
          if (column.starts_with("rho") || column.starts_with("kurt") ||
              column.starts_with("nees") || column.starts_with("nis"))
            x = NAN;
      write_row(f, cols, v);
    }
  }
  io::seal_campaign_files(dir);
  return dir;
}

}  // namespace cmkf::verification::testing
