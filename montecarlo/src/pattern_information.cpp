#include "pattern_information.hpp"

#include <cmath>
#include <memory>

namespace cmkf::mc::detail {

std::vector<std::optional<VectorX>> pattern_sd(const ModelRecording& rec, const DynamicModel& model,
                                               int measure_every,
                                               const MultirateFilterOptions& options,
                                               const std::vector<PatternStretch>& stretches,
                                               const std::set<std::int64_t>& skipped) {
  MultirateFilterOptions frozen = options;
  frozen.ml.adapt = false;
  frozen.ml.conservative_sigmas = 0.0;
  std::vector<std::unique_ptr<MultirateAdaptiveFilter>> f(stretches.size());
  std::vector<bool> usable(stretches.size());
  for (std::size_t i = 0; i < stretches.size(); ++i) {
    const VectorX& th = stretches[i].theta;
    usable[i] = th.size() == model.parameters() && th.allFinite() && (th.array() > 0.0).all();
  }
  std::int64_t epoch = 0;
  rec.replay({[&](std::int64_t e, double, const VectorX& z, const MeasurementRows& rows) {
                epoch = e;
                for (std::size_t i = 0; i < stretches.size(); ++i) {
                  const PatternStretch& s = stretches[i];
                  if (!usable[i] || e < s.first || e > s.last) continue;
                  if (e == s.first) {
                    f[i] = std::make_unique<MultirateAdaptiveFilter>(model, measure_every, "ml",
                                                                     s.theta, s.P0, frozen);
                    FilterContext c;
                    c.measure_every = measure_every;
                    c.x0 = s.x0;
                    c.P0 = s.P0;
                    c.theta0 = s.theta;
                    f[i]->start(c);
                    f[i]->update(z);
                  } else if (skipped.count(e) > 0) {
                    f[i]->skip();
                  } else if (static_cast<int>(rows.size()) == model.measurements()) {
                    f[i]->update(z);
                  } else {
                    f[i]->update_rows(z, rows);
                  }
                }
              },
              [&](const VectorX& u) {
                for (std::size_t i = 0; i < stretches.size(); ++i)
                  if (f[i] && epoch < stretches[i].last) f[i]->predict(u);
              },
              [&](std::int64_t e, double) {
                epoch = e;
                for (std::size_t i = 0; i < stretches.size(); ++i)
                  if (f[i] && e <= stretches[i].last) f[i]->skip();
              }});
  std::vector<std::optional<VectorX>> sd(stretches.size());
  for (std::size_t i = 0; i < stretches.size(); ++i) {
    if (!f[i]) continue;
    const NoiseEstimate& e = f[i]->estimate();
    if (e.theta_sd.size() == e.theta.size() && e.theta_sd.allFinite())
      sd[i] = e.theta.cwiseProduct(e.theta_sd);  // sd(theta) = theta sd(log theta)
  }
  return sd;
}

}  // namespace cmkf::mc::detail
