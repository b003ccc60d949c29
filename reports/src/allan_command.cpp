// `cmkf allan` (allan.hpp): the curves of every axis, their JSON/CSV records and the figure.
#include "cmkf/reports/allan.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "allan_figure.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/reports/svg_plot.hpp"
#include "cmkf/verification/allan.hpp"

namespace cmkf::reports {

namespace {

using verification::AllanCurve;

nlohmann::json optional_number(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

std::string figure_svg(const AllanCommandOptions& o, const std::vector<AllanCurve>& curves) {
  Figure fig = detail::allan_figure("allan", curves, o.axes);
  fig.set_caption(fmt::format(
      "Overlapping Allan deviation of each accelerometer axis of {} (dt = {} s) with its {:g}% "
      "chi-square interval (equivalent degrees of freedom for white noise), and the -1/2 line "
      "fitted to the white-noise region: its value at tau = 1 s is the VRW coefficient N, and "
      "N² is comparable with the filter's S_v.",
      o.imu, o.dt, 100.0 * o.confidence));
  return render(fig).svg;
}

}  // namespace

Figure detail::allan_figure(std::string id, const std::vector<AllanCurve>& curves,
                            const std::vector<std::string>& axes) {
  Figure fig(std::move(id));
  Plot& p = fig.panel();
  p.set_x_axis({"averaging time tau [s]", Scale::kLog10});
  p.set_y_axis({"Allan deviation [m/s²]", Scale::kLog10});
  for (std::size_t a = 0; a < curves.size() && a < axes.size(); ++a) {
    std::vector<double> tau, adev, low, high, line;
    for (const auto& q : curves[a].points) {
      tau.push_back(q.tau);
      adev.push_back(q.adev);
      low.push_back(q.low);
      high.push_back(q.high);
      line.push_back(curves[a].N / std::sqrt(q.tau));
    }
    p.add_band(tau, low, high, {.legend = ""});
    p.add_line(tau, adev, {.legend = fmt::format("axis {}", axes[a])});
    p.add_line(tau, line,
               {.legend = fmt::format("N/√τ, axis {} (N² = {:.4g} m²/s³)", axes[a],
                                      curves[a].N * curves[a].N),
                .dash = Dash::kDashed,
                .width = 1.0});
  }
  return fig;
}

io::CommandSummary run_allan(const AllanCommandOptions& o) {
  if (!(o.confidence > 0.0 && o.confidence < 1.0))
    throw io::InputError("<command line>", 0,
                         fmt::format("--confidence must be in (0, 1), got {}", o.confidence));
  if (o.dv.empty() || o.dv.front().size() < 3)
    throw io::InputError(o.imu, 0, "need at least 3 IMU rows for an Allan deviation");
  const std::size_t n = o.dv.front().size();
  std::vector<std::int64_t> extra;
  for (const double tau : o.taus) {
    const double m = tau / o.dt;
    const double whole = std::round(m);
    if (!(std::isfinite(m) && whole >= 1.0 && std::abs(m - whole) <= 1e-6 * whole))
      throw io::InputError(
          "<command line>", 0,
          fmt::format("--tau {} s is not a whole multiple of the IMU period {} s", tau, o.dt));
    if (whole > static_cast<double>((n - 1) / 2))
      throw io::InputError("<command line>", 0,
                           fmt::format("--tau {} s is beyond half the record ({} s)", tau,
                                       static_cast<double>((n - 1) / 2) * o.dt));
    extra.push_back(static_cast<std::int64_t>(whole));
  }
  const auto factors = verification::allan_factors(n, extra);
  std::vector<AllanCurve> curves;
  for (std::size_t a = 0; a < o.dv.size(); ++a) {
    curves.push_back(verification::overlapping_allan(o.dv[a], o.dt, factors, o.confidence));
    if (const std::string why = verification::allan_fit_problem(o.dv[a], o.dt, curves.back());
        !why.empty())
      throw io::InputError(o.imu, 0, fmt::format("axis {}: {}", o.axes[a], why));
    for (const auto& q : curves.back().points)
      if (!(q.adev > 0.0))
        throw io::InputError(o.imu, 0,
                             fmt::format("axis {}: the Allan deviation at tau = {:g} s is 0 (the "
                                         "acceleration is constant there): no noise to "
                                         "characterise",
                                         o.axes[a], q.tau));
  }

  nlohmann::json j;
  j["format"] = "cmkf-allan-1";
  j["imu"] = o.imu;
  j["imu_sha256"] = o.imu_sha256;
  j["dt"] = o.dt;
  j["samples"] = n;
  j["confidence"] = o.confidence;
  j["axes"] = o.axes;
  j["tau"] = nlohmann::json::array();
  j["m"] = factors;
  for (const auto& q : curves.front().points) j["tau"].push_back(q.tau);
  for (const char* key :
       {"adev", "adev_low", "adev_high", "edf", "N", "N_low", "N_high", "N_squared",
        "white_region_tau", "bias_instability", "bias_instability_tau"})
    j[key] = nlohmann::json::array();
  for (const auto& c : curves) {
    nlohmann::json adev, low, high, edf;
    for (const auto& q : c.points) {
      adev.push_back(q.adev);
      low.push_back(q.low);
      high.push_back(q.high);
      edf.push_back(q.edf);
    }
    j["adev"].push_back(adev);
    j["adev_low"].push_back(low);
    j["adev_high"].push_back(high);
    j["edf"].push_back(edf);
    j["N"].push_back(c.N);
    j["N_low"].push_back(c.N_low);
    j["N_high"].push_back(c.N_high);
    j["N_squared"].push_back(c.N * c.N);
    j["white_region_tau"].push_back({c.points.front().tau, c.points[c.white_points - 1].tau});
    j["bias_instability"].push_back(optional_number(c.bias_instability));
    j["bias_instability_tau"].push_back(optional_number(c.bias_instability_tau));
  }

  io::OutputDir dir(o.out);
  dir.open("allan.json") << j.dump(2) << "\n";
  auto& csv = dir.open("allan.csv");
  csv << "tau,m";
  for (const auto& a : o.axes)
    csv << fmt::format(",adev_{0},adev_low_{0},adev_high_{0},edf_{0}", a);
  csv << "\n";
  for (std::size_t k = 0; k < factors.size(); ++k) {
    csv << io::format_double(curves.front().points[k].tau) << "," << factors[k];
    for (const auto& c : curves)
      csv << "," << io::format_double(c.points[k].adev) << "," << io::format_double(c.points[k].low)
          << "," << io::format_double(c.points[k].high) << ","
          << io::format_double(c.points[k].edf);
    csv << "\n";
  }
  dir.open("allan.svg") << figure_svg(o, curves) << "\n";
  dir.commit();
  io::CommandSummary summary;
  for (std::size_t a = 0; a < curves.size(); ++a) {
    const AllanCurve& c = curves[a];
    summary.message += fmt::format(
        "axis {}: N = {:.4g} m/s/sqrt(s) [{:.4g}, {:.4g}] (N^2 = {:.4g} m^2/s^3, white region "
        "tau {:g}-{:g} s); bias instability {}\n",
        o.axes[a], c.N, c.N_low, c.N_high, c.N * c.N, c.points.front().tau,
        c.points[c.white_points - 1].tau,
        c.bias_instability ? fmt::format("{:.4g} m/s^2 at tau = {:g} s", *c.bias_instability,
                                         *c.bias_instability_tau)
                           : std::string("none (the curve still falls at the longest tau)"));
  }
  return summary;
}

}  // namespace cmkf::reports
