// The generic model kernel and the built-in multi-rate filter: MultirateAdaptiveFilter against
// KalmanFilter / AdaptiveKalmanFilter / the lifted estimator directly; the kernel's chunks
// byte-identical for 1 vs 2 threads; prediction-only steps at measure_every = 3; a user
// FilterUnderTest through filter_factory against the built-in "fixed" filter; the "cm"
// estimates on the seed's truth equal to the seed kernel's; NEES/NIS near their dof for the
// correct filter and clearly off with R doubled.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "campaign_engine.hpp"
#include "cmkf/adaptive_filter.hpp"
#include "cmkf/covariance_matching.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/kalman_filter.hpp"
#include "cmkf/lifting.hpp"
#include "cmkf/montecarlo/campaign.hpp"
#include "cmkf/multirate_filter.hpp"
#include "cmkf/random.hpp"
#include "cmkf/sized_kalman_filter.hpp"
#include "model_kernel.hpp"
#include "model_spec_fixtures.hpp"

namespace {

using cmkf::DynamicModel;
using cmkf::MatrixX;
using cmkf::MultirateAdaptiveFilter;
using cmkf::VectorX;
using cmkf::mc::CampaignOptions;
using cmkf::mc::Scenario;
using cmkf::mc::detail::ChunkData;
using cmkf::mc::detail::Plan;
namespace fx = cmkf::mc::testing;

// --- MultirateAdaptiveFilter against the library's filters ----------------------------------

DynamicModel tracker_model(double dt, double r) {
  const cmkf::mc::ModelSpec s = fx::tracker_spec(dt, 1, 0.01, 0.01, r, r);
  return DynamicModel(s.filter.F, s.filter.B, s.filter.H, s.filter.Q0, s.filter.Phi, s.filter.R);
}

// Simulated data of the tracker (any data will do for filter equivalence).
struct Data {
  std::vector<VectorX> u, z;  // u[k] = u_k, z[k] = z_k
};
Data tracker_data(const DynamicModel& m, std::int64_t K, std::uint64_t seed) {
  cmkf::RandomStream rng({seed, 0, 0});
  Data d;
  VectorX x(2);
  x << 1.0, 0.5;
  const MatrixX L = cmkf::mc::detail::psd_factor(m.Q(VectorX::Constant(1, 0.02)));
  for (std::int64_t k = 0; k <= K; ++k) {
    VectorX z(1);
    z(0) = x(0) + std::sqrt(m.R()(0, 0)) * rng.normal();
    d.z.push_back(z);
    VectorX u(1);
    u(0) = 0.3 * std::sin(0.1 * static_cast<double>(k));
    d.u.push_back(u);
    VectorX n(L.cols());
    for (Eigen::Index i = 0; i < n.size(); ++i) n(i) = rng.normal();
    x = m.F() * x + m.B() * u + L * n;
  }
  return d;
}

cmkf::FilterContext context(int every, const VectorX& theta0) {
  cmkf::FilterContext c;
  c.dt = 0.1;
  c.measure_every = every;
  c.x0 = VectorX::Zero(2);
  c.P0 = Eigen::Vector2d(4.0, 1.0).asDiagonal();
  c.theta0 = theta0;
  return c;
}

TEST(MultirateFilter, FixedIsTheKalmanFilterExactly) {
  const DynamicModel m = tracker_model(0.1, 0.04);
  const VectorX theta0 = VectorX::Constant(1, 0.02);
  for (int every : {1, 3}) {
    const cmkf::FilterContext c = context(every, theta0);
    MultirateAdaptiveFilter f(m, every, "fixed", theta0, c.P0);
    f.start(c);
    // The filter's Kalman part is SizedKalmanFilter (fixed-size arithmetic; it is checked
    // against KalmanFilter<Dynamic> in cmkf's sized_kalman_filter_test): same bits.
    cmkf::SizedKalmanFilter kf(m, c.x0, c.P0);
    const Data d = tracker_data(m, 300, 5);
    f.update(d.z[0]);
    kf.update(d.z[0]);
    const MatrixX Q = m.Q(theta0);
    for (std::int64_t k = 1; k <= 300; ++k) {
      f.predict(d.u[static_cast<std::size_t>(k - 1)]);
      kf.predict(d.u[static_cast<std::size_t>(k - 1)], Q);
      if (k % every == 0) {
        f.update(d.z[static_cast<std::size_t>(k)]);
        kf.update(d.z[static_cast<std::size_t>(k)]);
        ASSERT_EQ(f.innovation(), kf.last_innovation().nu) << "k " << k;
        ASSERT_EQ(f.innovation_covariance(), kf.last_innovation().S) << "k " << k;
      }
      ASSERT_EQ(f.state(), kf.x()) << "every " << every << " k " << k;
      ASSERT_EQ(f.covariance(), kf.P()) << "every " << every << " k " << k;
      ASSERT_EQ(f.parameters(), theta0);
    }
  }
}

TEST(MultirateFilter, SeedAtSingleRateIsTheAdaptiveKalmanFilter) {
  const DynamicModel m = tracker_model(0.1, 0.04);
  const VectorX theta0 = VectorX::Constant(1, 0.05);
  const cmkf::FilterContext c = context(1, theta0);
  const Data d = tracker_data(m, 2000, 9);
  MultirateAdaptiveFilter f(m, 1, "cm", theta0, c.P0);
  f.start(c);
  f.update(d.z[0]);
  // AdaptiveKalmanFilter starts from the prior already updated with z_0.
  cmkf::KalmanFilter<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic> first(m, c.x0, c.P0);
  first.update(d.z[0]);
  cmkf::AdaptiveKalmanFilter<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic> akf(
      m,
      std::make_unique<
          cmkf::CovarianceMatchingEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>>(m,
                                                                                          theta0),
      first.x(), first.P(), d.z[0]);
  int adapted = 0;
  for (std::size_t k = 1; k < d.z.size(); ++k) {
    f.predict(d.u[k - 1]);
    f.update(d.z[k]);
    akf.step(d.u[k - 1], d.z[k]);
    // The estimator sees the same data in the same order: the same theta bits. The Kalman
    // part runs at fixed sizes here, dynamic in akf: the same to rounding.
    ASSERT_TRUE(f.state().isApprox(akf.filter().x(), 1e-12)) << "k " << k;
    ASSERT_TRUE(f.covariance().isApprox(akf.filter().P(), 1e-12)) << "k " << k;
    ASSERT_EQ(f.parameters(), akf.estimator().estimate().theta) << "k " << k;
    adapted += f.parameters()(0) != theta0(0) ? 1 : 0;
  }
  EXPECT_GT(adapted, 1000);  // the estimate moved: the comparison covers adaptation
}

// The estimators that need no prior, run by hand on the lifted model.
std::unique_ptr<cmkf::NoiseEstimator<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic>> lifted_estimator(
    const std::string& name, const DynamicModel& lifted, const VectorX& theta0) {
  constexpr int D = cmkf::Dynamic;
  if (name == "gls") return std::make_unique<cmkf::GlsEstimator<D, D, D>>(lifted, theta0);
  if (name == "als") return std::make_unique<cmkf::AlsEstimator<D, D, D>>(lifted, theta0);
  return std::make_unique<cmkf::CovarianceMatchingEstimator<D, D, D>>(lifted, theta0);
}

TEST(MultirateFilter, MultirateEstimatorsRunOnTheLiftedModel) {
  const int every = 3;
  const DynamicModel m = tracker_model(0.1, 0.04);
  const DynamicModel lifted = cmkf::lift_model(m, every);
  const VectorX theta0 = VectorX::Constant(1, 0.05);
  const cmkf::FilterContext c = context(every, theta0);
  const Data d = tracker_data(m, 3000, 13);
  for (const std::string name : {"cm", "gls", "als"}) {
    SCOPED_TRACE(name);
    MultirateAdaptiveFilter f(m, every, name, theta0, c.P0);
    f.start(c);
    // Reference: the base-rate KalmanFilter with the lifted estimator's theta, written out.
    cmkf::KalmanFilter<cmkf::Dynamic, cmkf::Dynamic, cmkf::Dynamic> kf(m, c.x0, c.P0);
    const auto est = lifted_estimator(name, lifted, theta0);
    cmkf::LiftedInput lu(m.F(), m.B(), every);
    f.update(d.z[0]);
    kf.update(d.z[0]);
    est->start(d.z[0]);
    int adapted = 0;
    for (std::size_t k = 1; k < d.z.size(); ++k) {
      f.predict(d.u[k - 1]);
      kf.predict(d.u[k - 1], m.Q(est->estimate().theta));
      lu.add(d.u[k - 1]);
      if (k % every == 0) {
        f.update(d.z[k]);
        kf.update(d.z[k]);
        est->update(lu.value(), d.z[k]);
        lu.reset();
        adapted += f.parameters()(0) != theta0(0) ? 1 : 0;
      }
      ASSERT_TRUE(f.state().isApprox(kf.x(), 1e-12)) << "k " << k;
      ASSERT_TRUE(f.covariance().isApprox(kf.P(), 1e-12)) << "k " << k;
      ASSERT_EQ(f.parameters(), est->estimate().theta) << "k " << k;
    }
    EXPECT_EQ(f.name(), name);
    EXPECT_EQ(f.estimate().samples, est->estimate().samples);
    EXPECT_GT(f.estimate().samples, 900);
    EXPECT_GT(adapted, 800);  // the estimate moved: the comparison covers adaptation
  }
}

TEST(MultirateFilter, PriorMeanIsCarriedExactlyByTheEstimatorsThatFilterFromThePrior) {
  // The same data seen from a prior mean a (filter A) or, shifted by the free response
  // H F^{kj} a, from a zero prior mean (filter B): the estimates must agree.
  const int every = 2;
  const DynamicModel m0 = tracker_model(0.1, 0.04);
  // No input: the free response is the only offset.
  const DynamicModel m(m0.F(), MatrixX::Zero(2, 0), m0.H(), m0.Q0(), m0.Phi(), m0.R());
  const DynamicModel lifted = cmkf::lift_model(m, every);
  const VectorX theta0 = VectorX::Constant(1, 0.05);
  cmkf::FilterContext ca = context(every, theta0);
  ca.x0 << 3.0, -0.7;
  const cmkf::FilterContext cb = context(every, theta0);
  const Data d = tracker_data(m0, 1200, 17);
  for (const std::string name : {"ml", "sage_husa", "vb"}) {
    SCOPED_TRACE(name);
    MultirateAdaptiveFilter a(m, every, name, theta0, ca.P0), b(m, every, name, theta0, cb.P0);
    a.start(ca);
    b.start(cb);
    VectorX xbar = ca.x0;
    const VectorX none(0);
    for (std::size_t k = 0; k < d.z.size(); ++k) {
      if (k > 0) {
        a.predict(none);
        b.predict(none);
      }
      if (k % every == 0) {
        if (k > 0) xbar = lifted.F() * xbar;
        a.update(d.z[k]);
        b.update(d.z[k] - m.H() * xbar);
        ASSERT_NEAR(a.parameters()(0), b.parameters()(0), 1e-10 * b.parameters()(0)) << "k " << k;
      }
    }
    EXPECT_NE(a.parameters()(0), theta0(0));
  }
}

TEST(MultirateFilter, RunsEveryEstimatorTheConfigurationAccepts) {
  // filter.estimator is checked against known_estimators(); a model file runs the same names
  // through this filter (both the estimator registry's names).
  std::vector<std::string> a = cmkf::multirate_estimators(), b = cmkf::mc::known_estimators();
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b);
}

TEST(MultirateFilter, RefusesWhatItCannotRun) {
  const DynamicModel m = tracker_model(0.1, 0.04);
  const VectorX theta0 = VectorX::Constant(1, 0.05);
  const MatrixX P0 = MatrixX::Identity(2, 2);
  EXPECT_THROW(MultirateAdaptiveFilter(m, 1, "sage-husa", theta0, P0), cmkf::Error);
  EXPECT_THROW(MultirateAdaptiveFilter(m, 0, "cm", theta0, P0), cmkf::Error);
  EXPECT_THROW(MultirateAdaptiveFilter(m, 1, "cm", VectorX::Constant(2, 0.1), P0), cmkf::Error);
  MultirateAdaptiveFilter f(m, 2, "fixed", theta0, P0);
  EXPECT_THROW(f.start(context(3, theta0)), cmkf::Error);
}

// --- the kernel --------------------------------------------------------------------------

// All chunks of a plan, computed by `threads` workers (chunk c by worker c % threads), then
// serialized in chunk order: the bytes the engine checkpoints and folds.
std::vector<std::string> run_chunks(const Plan& plan, const CampaignOptions& o, int threads) {
  const auto kernel = cmkf::mc::detail::make_model_kernel(plan, o);
  std::vector<std::string> out(static_cast<std::size_t>(plan.chunks));
  std::atomic<std::int64_t> done{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      ChunkData chunk(plan);
      for (std::int64_t c = t; c < plan.chunks; c += threads) {
        chunk.reset(c);
        EXPECT_TRUE(
            kernel->run_chunk(plan, chunk, plan.first_run(c), plan.chunk_size(c), nullptr, done));
        chunk.finish();
        out[static_cast<std::size_t>(c)] = chunk.serialize(plan);
      }
    });
  }
  for (auto& th : pool) th.join();
  EXPECT_EQ(done.load(), plan.runs);
  return out;
}

// One chunk's texts, for inspection.
struct Texts {
  std::string runs, blocks;
  std::vector<std::string> raw;
};
Texts run_all(const Plan& plan, const CampaignOptions& o) {
  const auto kernel = cmkf::mc::detail::make_model_kernel(plan, o);
  Texts t;
  std::atomic<std::int64_t> done{0};
  for (std::int64_t c = 0; c < plan.chunks; ++c) {
    ChunkData chunk(plan);
    chunk.reset(c);
    EXPECT_TRUE(
        kernel->run_chunk(plan, chunk, plan.first_run(c), plan.chunk_size(c), nullptr, done));
    chunk.finish();
    t.runs += chunk.runs_text();
    t.blocks += chunk.blocks_text();
    // Raw files through a parsed checkpoint (the engine's own view of them).
    const std::string blob = chunk.serialize(plan);
    const ChunkData parsed = ChunkData::parse(blob, plan, "<test>");
    for (const auto& [run, text] : parsed.raw()) t.raw.emplace_back(text);
  }
  return t;
}

std::vector<std::vector<std::string>> rows(const std::string& text) {
  std::vector<std::vector<std::string>> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream ls(line);
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    out.push_back(cells);
  }
  return out;
}

double num(const std::string& s) {
  return s.empty() ? std::numeric_limits<double>::quiet_NaN() : std::stod(s);
}

// Column index of `name` in a header line.
std::size_t column(const std::string& header, const std::string& name) {
  const auto h = rows(header).front();
  for (std::size_t i = 0; i < h.size(); ++i)
    if (h[i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

Scenario tracker_scenario(int every, const std::string& estimator, double r_filter = 0.04,
                          double duration = 60.0) {
  Scenario s = fx::model_scenario(fx::tracker_spec(0.1, every, 0.02, 0.05, 0.04, r_filter),
                                  duration, estimator);
  s.campaign.runs = 12;
  s.campaign.seed = 21;
  s.campaign.record_every = 3 * every;
  s.campaign.block = 6.0;
  s.campaign.raw_runs = 2;
  s.campaign.raw_every = 1;
  return s;
}

TEST(ModelKernel, ByteIdenticalForOneAndTwoThreads) {
  for (const char* est : {"cm", "ml", "fixed"}) {
    for (int every : {1, 3}) {
      const Plan plan = cmkf::mc::detail::make_plan(tracker_scenario(every, est));
      const CampaignOptions o;
      const auto one = run_chunks(plan, o, 1);
      const auto two = run_chunks(plan, o, 2);
      ASSERT_EQ(one.size(), 3u);
      for (std::size_t c = 0; c < one.size(); ++c)
        EXPECT_EQ(one[c], two[c]) << est << " every " << every << " chunk " << c;
    }
  }
}

TEST(CampaignPlan, WhitenessWindowStartsAfterTheFirstSixthOfTheRun) {
  // dt 0.1: the steps k > K / 6, where the built-in requirements' windows start (600 s of an
  // hour: step 6000).
  const auto plan_for = [](double duration) {
    return cmkf::mc::detail::make_plan(tracker_scenario(1, "fixed", 0.04, duration));
  };
  EXPECT_EQ(plan_for(3600.0).white_start, 6000);
  EXPECT_EQ(plan_for(800.0).white_start, 1333);  // 8000 / 6, rounded down
  EXPECT_EQ(plan_for(600.0).white_start, 1000);
  EXPECT_EQ(plan_for(60.0).white_start, 100);
}

TEST(CampaignPlan, HugeBlockIsOneBlockNotAnEndlessLoop) {
  for (double block : {1e18, 1e300}) {
    Scenario s = tracker_scenario(1, "fixed");
    s.campaign.block = block;
    const Plan plan = cmkf::mc::detail::make_plan(s);
    ASSERT_EQ(plan.block_end.size(), 1u) << block;
    EXPECT_EQ(plan.block_end.front(), plan.K);
    EXPECT_EQ(plan.block_t1.front(), static_cast<double>(plan.K) * plan.dt);
  }
}

TEST(CampaignPlan, ChunkThatCannotFitInMemoryIsRefusedBeforeAnyRun) {
  Scenario s = tracker_scenario(1, "fixed");
  s.campaign.runs = 65536;
  s.campaign.chunk_runs = 65536;
  s.campaign.record_every = 1;
  s.duration = 36000.0 * s.dt;  // 36001 recorded steps x 65536 runs: ~18 GiB of bins
  try {
    (void)cmkf::mc::detail::make_plan(s);
    FAIL() << "a chunk of ~18 GiB was planned";
  } catch (const cmkf::io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("GiB of memory per worker"), std::string::npos)
        << e.what();
  }
  s.campaign.chunk_runs = 16;  // the same campaign in small chunks is fine
  EXPECT_NO_THROW((void)cmkf::mc::detail::make_plan(s));
}

TEST(ModelKernel, MeasureEveryThreeHasPredictionOnlySteps) {
  const int every = 3;
  const Plan plan = cmkf::mc::detail::make_plan(tracker_scenario(every, "cm"));
  const Texts t = run_all(plan, CampaignOptions{});
  ASSERT_EQ(t.raw.size(), 2u);
  const std::string header = cmkf::io::raw_header(plan.layout);
  const auto raw = rows(t.raw[0]);
  ASSERT_EQ(raw.front(), rows(header).front());
  ASSERT_EQ(raw.size(), static_cast<std::size_t>(plan.K) + 2);
  const std::size_t inis = column(header, "nis"), inees = column(header, "nees");
  for (std::int64_t k = 0; k <= plan.K; ++k) {
    const auto& row = raw[static_cast<std::size_t>(k) + 1];
    ASSERT_FALSE(row[inees].empty()) << "k " << k;  // NEES at every step
    EXPECT_EQ(row[inis].empty(), k == 0 || k % every != 0) << "k " << k;
  }
  // Whiteness counts measurement steps after white_start; blocks count base steps.
  const std::string rh = cmkf::io::runs_header(plan.layout, plan.scenario.campaign.checkpoints);
  std::int64_t white = 0;
  for (std::int64_t k = plan.white_start + 1; k <= plan.K; ++k) white += k % every == 0 ? 1 : 0;
  for (const auto& row : rows(t.runs)) {
    EXPECT_EQ(row[column(rh, "white_steps")], std::to_string(white));
    EXPECT_FALSE(row[column(rh, "rho_p_5")].empty());
    EXPECT_FALSE(row[column(rh, "nis_avg")].empty());
  }
  const std::string bh = cmkf::io::blocks_header(plan.layout);
  for (const auto& row : rows(t.blocks)) {
    EXPECT_EQ(row[column(bh, "steps")], "60");  // 6 s blocks at dt = 0.1 s
    EXPECT_FALSE(row[column(bh, "nis_avg")].empty());
  }
}

// A user's filter, written from the textbook (not from KalmanFilter's code): same model, Q at
// theta0, Joseph update; it reports theta0 as its (fixed) parameters.
class TinyKf final : public cmkf::FilterUnderTest {
 public:
  explicit TinyKf(const cmkf::mc::ModelSpec& s)
      : F_(s.filter.F), B_(s.filter.B), H_(s.filter.H), R_(s.filter.R), theta_(s.filter.theta) {
    Q_ = s.filter.Q0;
    for (std::size_t i = 0; i < s.filter.Phi.size(); ++i)
      Q_ += theta_(static_cast<Eigen::Index>(i)) * s.filter.Phi[i];
  }
  std::string_view name() const override { return "tiny"; }
  void start(const cmkf::FilterContext& c) override {
    x_ = c.x0;
    P_ = c.P0;
  }
  void predict(const VectorX& u) override {
    x_ = F_ * x_ + B_ * u;
    P_ = F_ * P_ * F_.transpose() + Q_;
  }
  void update(const VectorX& z) override {
    nu_ = z - H_ * x_;
    S_ = H_ * P_ * H_.transpose() + R_;
    const MatrixX K = P_ * H_.transpose() * S_.llt().solve(MatrixX::Identity(S_.rows(), S_.cols()));
    x_ += K * nu_;
    const MatrixX A = MatrixX::Identity(P_.rows(), P_.cols()) - K * H_;
    P_ = A * P_ * A.transpose() + K * R_ * K.transpose();
  }
  const VectorX& state() const override { return x_; }
  const MatrixX& covariance() const override { return P_; }
  const VectorX& innovation() const override { return nu_; }
  const MatrixX& innovation_covariance() const override { return S_; }
  const VectorX& parameters() const override { return theta_; }

 private:
  MatrixX F_, B_, H_, R_, Q_, P_, S_;
  VectorX theta_, x_, nu_;
};

// Every cell equal, numbers to a relative 1e-9 (two implementations round differently).
void expect_same_cells(const std::string& a, const std::string& b, const std::string& what) {
  const auto ra = rows(a), rb = rows(b);
  ASSERT_EQ(ra.size(), rb.size()) << what;
  for (std::size_t i = 0; i < ra.size(); ++i) {
    ASSERT_EQ(ra[i].size(), rb[i].size()) << what << " row " << i;
    for (std::size_t j = 0; j < ra[i].size(); ++j) {
      const std::string &x = ra[i][j], &y = rb[i][j];
      ASSERT_EQ(x.empty(), y.empty()) << what << " row " << i << " col " << j;
      if (x.empty() || x == y) continue;
      const double u = num(x), v = num(y);
      ASSERT_NEAR(u, v, 1e-9 * std::max(1e-12, std::abs(v)))
          << what << " row " << i << " col " << j << ": " << x << " vs " << y;
    }
  }
}

TEST(ModelKernel, UserFilterThroughTheFactoryEqualsTheBuiltinFixedFilter) {
  for (int every : {1, 3}) {
    const Plan plan = cmkf::mc::detail::make_plan(tracker_scenario(every, "fixed"));
    const Texts builtin = run_all(plan, CampaignOptions{});
    CampaignOptions user;
    const auto spec = plan.scenario.model;
    user.filter_factory = [spec] { return std::make_unique<TinyKf>(*spec); };
    user.filter_name = "tiny";
    const cmkf::mc::detail::UserFilterInfo info{"tiny", true};
    const Plan uplan = cmkf::mc::detail::make_plan(tracker_scenario(every, "fixed"), &info);
    const Texts mine = run_all(uplan, user);
    expect_same_cells(builtin.runs, mine.runs, "runs");
    expect_same_cells(builtin.blocks, mine.blocks, "blocks");
    ASSERT_EQ(builtin.raw.size(), mine.raw.size());
    for (std::size_t i = 0; i < mine.raw.size(); ++i)
      expect_same_cells(builtin.raw[i], mine.raw[i], "raw " + std::to_string(i));
  }
}

TEST(ModelKernel, SeedEstimatesOnTheSeedTruthEqualTheSeedKernel) {
  Scenario seed = cmkf::mc::load_scenario("seed", {"duration=120.0"});
  Scenario s = fx::model_scenario(fx::seed_planar_spec(seed), 120.0, "cm");
  s.campaign.runs = 4;
  s.campaign.seed = 3;
  s.campaign.record_every = 10;
  s.campaign.raw_runs = 1;
  s.campaign.checkpoints = {0.5, 10.0, 60.0, 119.9, 120.0};
  const Plan plan = cmkf::mc::detail::make_plan(s);
  const Texts t = run_all(plan, CampaignOptions{});
  const std::string rh = cmkf::io::runs_header(plan.layout, s.campaign.checkpoints);
  const auto runs = rows(t.runs);
  ASSERT_EQ(runs.size(), 4u);
  int compared = 0;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    const auto steps = cmkf::mc::trace_run(seed, 3, r);
    for (std::size_t c = 0; c < s.campaign.checkpoints.size(); ++c) {
      const double ck = s.campaign.checkpoints[c];
      const auto k = static_cast<std::size_t>(plan.ck_steps[c]);
      for (int a = 0; a < 2; ++a) {
        const std::string p = plan.layout.parameters[static_cast<std::size_t>(a)];
        const double want = steps[k].theta_raw[static_cast<std::size_t>(a)];
        const std::string& got = runs[r][column(rh, cmkf::io::col::theta_raw_at(p, ck))];
        if (std::isnan(want)) {
          EXPECT_TRUE(got.empty()) << "run " << r << " ck " << ck;
          continue;
        }
        EXPECT_NEAR(num(got), want, 1e-9 * std::abs(want)) << "run " << r << " ck " << ck;
        const double in_force = steps[k].theta[static_cast<std::size_t>(a)];
        EXPECT_NEAR(num(runs[r][column(rh, cmkf::io::col::theta_at(p, ck))]), in_force,
                    1e-9 * in_force);
        ++compared;
      }
    }
  }
  EXPECT_GE(compared, 4 * 4 * 2);
}

double mean_column(const std::string& text, const std::string& header, const std::string& name) {
  double sum = 0.0;
  int n = 0;
  for (const auto& row : rows(text)) {
    sum += num(row[column(header, name)]);
    ++n;
  }
  return sum / n;
}

TEST(ModelKernel, CorrectFilterIsConsistentAndRDoubledIsNot) {
  // The fixed filter at the true q: mean NEES ~ n = 2, NIS ~ m = 1 (40 runs x 600 steps; sd of
  // these means ~0.02). With R doubled in the filter, NIS falls well below 1.
  for (int every : {1, 3}) {
    Scenario good = tracker_scenario(every, "fixed", 0.04);
    Scenario bad = tracker_scenario(every, "fixed", 0.08);
    for (Scenario* s : {&good, &bad}) {
      s->campaign.runs = 40;
      auto spec = std::make_shared<cmkf::mc::ModelSpec>(*s->model);
      spec->filter.theta = spec->truth.theta;
      s->model = spec;
    }
    const Plan pg = cmkf::mc::detail::make_plan(good), pb = cmkf::mc::detail::make_plan(bad);
    const std::string rh = cmkf::io::runs_header(pg.layout, good.campaign.checkpoints);
    const Texts tg = run_all(pg, CampaignOptions{}), tb = run_all(pb, CampaignOptions{});
    const double nees = mean_column(tg.runs, rh, "nees_avg");
    const double nis = mean_column(tg.runs, rh, "nis_avg");
    EXPECT_NEAR(nees, 2.0, 0.15) << "every " << every;
    EXPECT_NEAR(nis, 1.0, 0.1) << "every " << every;
    const double nis_bad = mean_column(tb.runs, rh, "nis_avg");
    EXPECT_LT(nis_bad, 0.8) << "every " << every;
    EXPECT_LT(mean_column(tb.runs, rh, "nees_avg"), nees) << "every " << every;
  }
}

}  // namespace
