#include "report_facts.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include "cmkf/verification/statistics.hpp"
#include "report_text.hpp"

namespace cmkf::reports::detail {

std::vector<RequirementStatus> requirement_status(const Inputs& in,
                                                  std::vector<std::string>& warnings) {
  const io::Evidence& e = in.evidence;
  std::vector<RequirementStatus> out;
  std::map<std::string, std::size_t> index;
  for (const auto& r : e.requirements) {
    index[r.id] = out.size();
    out.push_back({&r, r.id, {}, false});
  }
  for (const auto& t : e.tests) {
    auto it = index.find(t.requirement);
    if (it == index.end()) {
      warnings.push_back(
          fmt::format("evidence.json: test '{}' names requirement '{}', which is "
                      "not in the requirements list",
                      t.id, t.requirement));
      it = index.emplace(t.requirement, out.size()).first;
      out.push_back({nullptr, t.requirement, {}, false});
    }
    out[it->second].tests.push_back(&t);
  }
  const std::set<std::string> failed(e.failed_requirements.begin(), e.failed_requirements.end());
  for (const auto& id : failed)
    if (!index.count(id))
      warnings.push_back(fmt::format(
          "evidence.json: failed requirement '{}' is not in the requirements list", id));
  for (auto& s : out) {
    const bool any_failed_test = std::any_of(s.tests.begin(), s.tests.end(),
                                             [](const io::CheckResult* t) { return !t->passed; });
    s.failed = failed.count(s.id) > 0 || s.tests.empty();
    if (any_failed_test && !failed.count(s.id))
      warnings.push_back(fmt::format(
          "evidence.json: requirement '{}' has a failed test but is not listed as failed", s.id));
  }
  const bool any_failed =
      std::any_of(out.begin(), out.end(), [](const auto& s) { return s.failed; });
  if (e.pass == (any_failed || e.incomplete))
    warnings.push_back(
        fmt::format("evidence.json: verdict '{}' disagrees with the requirement "
                    "results ({} failed or without a test)",
                    in.verdict(), any_failed ? "some" : "none"));
  return out;
}

NeesEpisodes nees_episodes(const Inputs& in, double alpha) {
  NeesEpisodes out;
  const auto t = in.ensemble.col(fixed_col::kT);
  const auto runs = in.ensemble.col(fixed_col::kRuns);
  const auto nees = in.ensemble.col(fixed_col::kNeesMean);
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (std::isfinite(nees[i]) && runs[i] >= 1.0) rows.push_back(i);
  if (rows.size() < 10) return out;
  const double t0 = t[rows.front()], t1 = t[rows.back()];
  if (!(t1 > t0)) return out;
  out.available = true;
  out.t_end = t1;
  constexpr int kSegments = 10;
  std::array<int, kSegments> n{}, above{}, below{};
  std::map<int, verification::ChiSquareRegion> cache;
  const int dof = in.layout().n();
  for (const std::size_t i : rows) {
    const int r = static_cast<int>(std::lround(runs[i]));
    auto it = cache.find(r);
    if (it == cache.end())
      it = cache.emplace(r, verification::chi2_average_region(r, dof, alpha)).first;
    const int seg = std::min(kSegments - 1, static_cast<int>((t[i] - t0) / (t1 - t0) * kSegments));
    const auto s = static_cast<std::size_t>(seg);
    ++n[s];
    if (nees[i] > it->second.upper) ++above[s];
    if (nees[i] < it->second.lower) ++below[s];
  }
  auto spans = [&](const std::array<int, kSegments>& count) {
    std::vector<std::pair<double, double>> v;
    for (int s = 0; s < kSegments; ++s) {
      const auto u = static_cast<std::size_t>(s);
      if (n[u] == 0 || 2 * count[u] <= n[u]) continue;
      const double a = t0 + (t1 - t0) * s / kSegments, b = t0 + (t1 - t0) * (s + 1) / kSegments;
      if (!v.empty() && v.back().second == a)
        v.back().second = b;
      else
        v.emplace_back(a, b);
    }
    return v;
  };
  out.above = spans(above);
  out.below = spans(below);
  return out;
}

std::string span_text(const std::pair<double, double>& s, double t_end) {
  // The spans are multiples of a tenth of the run, hence "roughly".
  if (s.first <= 0.0) return fmt::format("during roughly its first {}", human_duration(s.second));
  if (s.second >= t_end) return fmt::format("from roughly {} to the end", human_duration(s.first));
  return fmt::format("roughly between {} and {}", human_duration(s.first),
                     human_duration(s.second));
}

namespace {

// Words of a test or its requirement and what a failure of that kind means (first match).
struct Meaning {
  std::array<const char*, 4> words;  // unused entries null
  const char* text;                  // empty: the NEES/NIS wording by side
};
constexpr std::array<Meaning, 4> kMeanings = {
    {{{"white", "autocorr", "rho", nullptr},
      "the innovations are correlated in time, a sign that the filter's model does not match "
      "the sensor (wrong noise levels, a delay or an unmodelled effect)"},
     {{"nees", "nis", nullptr, nullptr}, ""},
     {{"exceed", "converg", "slope", "rate"},
      "the noise-parameter estimate does not converge to the truth as fast as required"},
     {{"bias", "mean", nullptr, nullptr},
      "the estimates are biased (their average error is not zero)"}}};

}  // namespace

std::string failure_meaning(const io::CheckResult& t, const io::Requirement* r) {
  const std::string key =
      lower(t.id + " " + (r ? r->check + " " + r->statement + " " + r->method : std::string()));
  const bool high = std::isfinite(t.statistic) && t.upper && t.statistic > *t.upper;
  const bool low = std::isfinite(t.statistic) && t.lower && t.statistic < *t.lower;
  auto has = [&](const char* w) { return w != nullptr && key.find(w) != std::string::npos; };
  for (const auto& m : kMeanings) {
    if (!std::any_of(m.words.begin(), m.words.end(), has)) continue;
    if (*m.text) return m.text;
    const std::string what = has("nees") ? "estimation errors" : "measurement residuals";
    if (high)
      return fmt::format(
          "the {} are larger than the filter claims: it is overconfident and "
          "its reported uncertainty cannot be trusted",
          what);
    if (low)
      return fmt::format(
          "the {} are smaller than the filter claims: it is pessimistic "
          "(safe, but it wastes information)",
          what);
    return fmt::format("the {} are not consistent with the filter's covariance", what);
  }
  return "the measured statistic lies outside its accepted range";
}

}  // namespace cmkf::reports::detail
