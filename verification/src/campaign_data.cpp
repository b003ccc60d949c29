#include "campaign_data.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cmkf/format/input_error.hpp"

namespace cmkf::verification {

CampaignData read_campaign_data(const std::filesystem::path& dir) {
  CampaignData d;
  d.info = io::read_campaign_info((dir / io::files::kCampaignJson).string(), &d.judged);
  // Every test across runs needs a sample spread: one run cannot be verified.
  if (d.info.runs < 2)
    throw io::InputError(d.info.file, 0, fmt::format("need at least 2 runs, got {}", d.info.runs));
  d.ensemble = io::read_csv_any((dir / io::files::kEnsembleCsv).string());
  d.runs = io::read_csv_any((dir / io::files::kRunsCsv).string());
  d.blocks = io::read_csv_any((dir / io::files::kBlocksCsv).string());
  if (static_cast<std::int64_t>(d.runs.rows.size()) != d.info.runs)
    throw io::InputError(
        d.runs.path, 0,
        fmt::format("{} rows, campaign.json says {} runs", d.runs.rows.size(), d.info.runs));
  for (double t : d.info.checkpoints)
    if (t <= d.info.duration + 0.5 * d.info.dt) d.checkpoints.push_back(t);
  // The NEES is defined at every step of a filter whose covariance stays finite and positive
  // definite, and the NIS at every measurement, so an undefined block average (of the NIS: in a
  // block that holds a measurement) marks the run as diverged from that block on.
  const io::CsvTable& b = d.blocks;
  const std::size_t ir = io::column(b, "run"), i0 = io::column(b, "t_start"),
                    i1 = io::column(b, "t_end"), iv = io::column(b, "nees_avg"),
                    is = io::column(b, "nis_avg");
  const auto measured = [&](const std::vector<double>& row) {
    const double k = static_cast<double>(d.info.measure_every);
    return std::floor(std::round(row[i1] / d.info.dt) / k) >
           std::floor(std::round(row[i0] / d.info.dt) / k);
  };
  d.diverged_from.assign(static_cast<std::size_t>(d.info.runs),
                         std::numeric_limits<double>::infinity());
  for (std::size_t k = 0; k < b.rows.size(); ++k) {
    const auto& row = b.rows[k];
    if (!(row[ir] >= 0 && row[ir] < static_cast<double>(d.info.runs)) ||
        row[ir] != std::floor(row[ir]))
      throw io::InputError(b.path, b.lines[k], fmt::format("run index {} out of range", row[ir]));
    double& from = d.diverged_from[static_cast<std::size_t>(row[ir])];
    if (!std::isfinite(row[iv]) || (!std::isfinite(row[is]) && measured(row)))
      from = std::min(from, row[i0]);
  }
  return d;
}

std::vector<int> CampaignData::diverged_runs(double t) const {
  std::vector<int> out;
  for (std::size_t r = 0; r < diverged_from.size(); ++r)
    if (diverged(r, t)) out.push_back(static_cast<int>(r));
  return out;
}

std::string window_text(double a, double b) { return fmt::format("[{:g}, {:g}] s", a, b); }

std::vector<double> window_averages(const CampaignData& d, const std::string& column, double a,
                                    double b) {
  const io::CsvTable& blocks = d.blocks;
  const std::size_t ir = io::column(blocks, "run"), i0 = io::column(blocks, "t_start"),
                    i1 = io::column(blocks, "t_end"), iv = io::column(blocks, column);
  const int runs = d.run_count();
  std::vector<double> sum(static_cast<std::size_t>(runs), 0.0), w(sum.size(), 0.0);
  const double tol = 0.5 * d.info.dt;
  for (std::size_t k = 0; k < blocks.rows.size(); ++k) {
    const auto& row = blocks.rows[k];
    const double r = row[ir];  // a valid index: read_campaign_data checked it
    if (row[i0] >= a - tol && row[i1] <= b + tol) {
      const double len = row[i1] - row[i0];
      if (!std::isfinite(row[iv]) && !d.diverged(static_cast<std::size_t>(r), row[i1]))
        throw io::InputError(blocks.path, blocks.lines[k], fmt::format("{} is undefined", column));
      sum[static_cast<std::size_t>(r)] += row[iv] * len;
      w[static_cast<std::size_t>(r)] += len;
    }
  }
  for (std::size_t r = 0; r < sum.size(); ++r) {
    if (!(w[r] > 0.0))
      throw io::InputError(blocks.path, 0,
                           fmt::format("run {} has no block inside {}", r, window_text(a, b)));
    sum[r] /= w[r];
  }
  return sum;
}

std::size_t ensemble_row(const CampaignData& d, double t) {
  const std::size_t it = io::column(d.ensemble, "t");
  for (std::size_t k = 0; k < d.ensemble.rows.size(); ++k)
    if (std::abs(d.ensemble.rows[k][it] - t) <= 0.5 * d.info.dt) return k;
  throw io::InputError(d.ensemble.path, 0, fmt::format("no row at the checkpoint t = {:g} s", t));
}

std::vector<double> run_column(const CampaignData& d, const std::string& name) {
  const io::CsvTable& runs = d.runs;
  const std::size_t i = io::column(runs, name);
  std::vector<double> v;
  v.reserve(runs.rows.size());
  for (std::size_t k = 0; k < runs.rows.size(); ++k) {
    if (!std::isfinite(runs.rows[k][i]) && !d.diverged(k))
      throw io::InputError(runs.path, runs.lines[k], fmt::format("{} is undefined", name));
    v.push_back(runs.rows[k][i]);
  }
  return v;
}

double measurements_until(double t, double dt, int measure_every) {
  // A checkpoint on a measurement epoch counts that measurement (io::step_at's tolerance).
  return static_cast<double>(io::step_at(t, dt * measure_every));
}

}  // namespace cmkf::verification
