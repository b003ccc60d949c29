#include "model_kernel.hpp"
#include "model_truth.hpp"
#include "scenario_tables.hpp"

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string_view>
#include <utility>

#include "cmkf/constants.hpp"
#include "cmkf/error.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/multirate_filter.hpp"
#include "cmkf/normal_stream.hpp"
#include "cmkf/simulator.hpp"
#include "cmkf/sized_kalman_filter.hpp"

namespace cmkf::mc::detail {

namespace {

// Extra raw columns a truth source can fill (io::CampaignLayout::raw_extra). SeedPlanar: the
// seed's estimated-acceleration error u_k / T - b_hat_k - a_k per axis (the seed kernel's
// acc_err columns); it needs u_k, which arrives with step k+1.
struct RawExtra {
  std::string_view name;
  int axis;        ///< input / acceleration component
  int bias_state;  ///< index of b_hat in the seed's state order r_x v_x b_x r_y v_y b_y
};
constexpr std::array<RawExtra, 2> kSeedRawExtras{{{"acc_err_x", 0, 2}, {"acc_err_y", 1, 5}}};

class ModelKernel final : public RunKernel {
 public:
  ModelKernel(const Plan& plan, const CampaignOptions& o)
      : spec_(plan.scenario.model), truth_(*spec_, plan.dt, plan.K) {
    const ModelSpec& s = *spec_;
    const io::CampaignLayout& l = plan.layout;
    CMKF_ENSURE(l.n() == truth_.states() && l.m() == truth_.measurements() &&
                    l.p() == static_cast<int>(s.filter.Phi.size()),
                "the campaign layout ({} states, {} measurements, {} parameters) does not fit "
                "the model ({}, {}, {})",
                l.n(), l.m(), l.p(), truth_.states(), truth_.measurements(), s.filter.Phi.size());
    CMKF_ENSURE(plan.measure_every == s.measure_every && plan.measure_every >= 1,
                "the plan measures every {} steps, the model every {}", plan.measure_every,
                s.measure_every);
    for (const std::string& name : l.raw_extra) {
      const auto it = std::find_if(kSeedRawExtras.begin(), kSeedRawExtras.end(),
                                   [&](const RawExtra& e) { return e.name == name; });
      CMKF_ENSURE(truth_.seed_planar() && it != kSeedRawExtras.end(),
                  "raw column \"{}\" is not known for this truth", name);
      extras_.push_back(*it);
    }
    context_.dt = plan.dt;
    context_.measure_every = plan.measure_every;
    context_.x0 = s.filter_x0;
    context_.P0 = s.filter_P0;
    context_.theta0 = s.filter.theta;
    if (o.filter_factory) {
      factory_ = o.filter_factory;
    } else {
      // Built once (lifting, the estimator's setup) and copied per run.
      auto prototype = std::make_shared<const MultirateAdaptiveFilter>(
          s.filter_model(), s.measure_every, plan.scenario.filter.estimator, s.filter.theta,
          s.filter_P0, multirate_options(plan.scenario.filter));
      factory_ = [prototype] { return std::make_unique<MultirateAdaptiveFilter>(*prototype); };
    }
  }

  bool run_chunk(const Plan& plan, ChunkData& chunk, std::int64_t first_run, std::int64_t count,
                 const std::atomic<bool>* stop,
                 std::atomic<std::int64_t>& runs_done) const override;

 private:
  friend class ModelRecorder;
  std::shared_ptr<const ModelSpec> spec_;
  Truth truth_;
  std::vector<RawExtra> extras_;
  FilterContext context_;
  FilterFactory factory_;
};

// Feeds one run's steps into a ChunkData (runs.csv / blocks.csv rows, sums and theta at the
// recorded steps, the raw file): the generic counterpart of the seed kernel's recorder, with
// the same definitions. Reused run after run.
class ModelRecorder {
 public:
  ModelRecorder(const Plan& plan, const ModelKernel& kernel)
      : plan_(plan), kernel_(kernel), ix_{plan.layout.n()}, raw_header_(io::raw_header(plan.layout)) {
    const io::CampaignLayout& l = plan.layout;
    n_ = l.n();
    m_ = l.m();
    p_ = l.p();
    e_.resize(n_);
    y_.resize(n_);
    nc_.resize(n_);
    w_.resize(m_);
    blk_nc_.assign(static_cast<std::size_t>(n_), 0.0);
    final_err_.assign(static_cast<std::size_t>(n_), kNaN);
    final_sd_.assign(static_cast<std::size_t>(n_), kNaN);
    ck_values_.assign(2 * static_cast<std::size_t>(p_) * plan.ck_steps.size(), kNaN);
    const auto lags = static_cast<std::size_t>(kLags);
    ring_.assign(lags * static_cast<std::size_t>(m_), 0.0);
    num_.assign(lags * static_cast<std::size_t>(m_), 0.0);
    den_.assign(static_cast<std::size_t>(m_), 0.0);
    quad_.assign(static_cast<std::size_t>(m_), 0.0);
    pending_bias_.assign(kernel.extras_.size(), 0.0);
  }

  void begin(std::int64_t run, ChunkData& chunk) {
    chunk_ = &chunk;
    run_ = run;
    slot_ = run - chunk.first_run();
    nees_sum_ = nis_sum_ = 0.0;
    nis_n_ = 0;
    blk_ = 0;
    blk_end_ = plan_.block_end.front();
    reset_block();
    rec_ = 0;
    next_rec_ = plan_.rec_steps.front();
    ck_ = 0;
    next_ck_ = plan_.ck_steps.empty() ? -1 : plan_.ck_steps.front();
    std::fill(ck_values_.begin(), ck_values_.end(), kNaN);
    std::fill(ring_.begin(), ring_.end(), 0.0);
    std::fill(num_.begin(), num_.end(), 0.0);
    std::fill(den_.begin(), den_.end(), 0.0);
    std::fill(quad_.begin(), quad_.end(), 0.0);
    white_n_ = 0;
    inadmissible_ = 0;
    pending_ = false;
    raw_ = nullptr;
    if (run < plan_.raw_runs) {
      raw_ = &chunk.raw_text(run);
      raw_->reserve(static_cast<std::size_t>(plan_.K / plan_.raw_every + 2) *
                    static_cast<std::size_t>(24 * (3 * n_ + 2 * p_ + 2) + 32));
      *raw_ = raw_header_;
      raw_->push_back('\n');
    }
  }

  // Step k, after the filter's calls of that step. `u_prev` is u_{k-1} (k >= 1).
  void step(std::int64_t k, bool measured, const Truth::Run& truth, const FilterUnderTest& f) {
    const VectorX& x = f.state();
    const MatrixX& P = f.covariance();
    CMKF_ENSURE(x.size() == n_ && P.rows() == n_ && P.cols() == n_,
                "filter \"{}\": state {} and covariance {}x{}, the model has {} states", f.name(),
                x.size(), P.rows(), P.cols(), n_);
    if (raw_ != nullptr && pending_) finish_raw_row(truth);
    e_ = x - truth.x;
    CMKF_ENSURE(cmkf::sized_whiten(e_, P, y_),
                "filter \"{}\": covariance not positive definite (run {}, step {})", f.name(), run_,
                k);
    const double nees = y_.squaredNorm();
    for (int s = 0; s < n_; ++s) nc_(s) = e_(s) * e_(s) / P(s, s);
    double nis = kNaN;
    if (measured) {
      const VectorX& nu = f.innovation();
      const MatrixX& S = f.innovation_covariance();
      CMKF_ENSURE(nu.size() == m_ && S.rows() == m_ && S.cols() == m_,
                  "filter \"{}\": innovation {} and its covariance {}x{}, the model has {} "
                  "measurements",
                  f.name(), nu.size(), S.rows(), S.cols(), m_);
      CMKF_ENSURE(cmkf::sized_whiten(nu, S, w_),
                  "filter \"{}\": innovation covariance not positive definite (run {}, step {})",
                  f.name(), run_, k);
      nis = w_.squaredNorm();
    }
    const VectorX& theta = f.parameters();
    const VectorX& raw = f.parameters_raw();
    CMKF_ENSURE(theta.size() == 0 || (theta.size() == p_ && raw.size() == p_),
                "filter \"{}\": {} parameters (raw {}), the model has {}", f.name(), theta.size(),
                raw.size(), p_);
    if (k > 0) {
      nees_sum_ += nees;
      blk_nees_ += nees;
      for (int s = 0; s < n_; ++s) blk_nc_[static_cast<std::size_t>(s)] += nc_(s);
      ++blk_n_;
      if (measured) {
        nis_sum_ += nis;
        ++nis_n_;
        blk_nis_ += nis;
        ++blk_nis_n_;
        if (k > plan_.white_start) whiteness();
      }
      if (k == blk_end_) flush_block();
    }
    if (k == next_rec_) record(k, nees, nis, P, theta, raw);
    if (k == next_ck_) checkpoint(k, theta, raw);
    if (raw_ != nullptr && (k % plan_.raw_every == 0 || k == plan_.K))
      raw_row(k, truth, x, P, theta, raw, nees, nis);
    if (k == plan_.K) {
      for (int s = 0; s < n_; ++s) {
        final_err_[static_cast<std::size_t>(s)] = e_(s);
        final_sd_[static_cast<std::size_t>(s)] = std::sqrt(P(s, s));
      }
      inadmissible_ = f.inadmissible_steps();
    }
  }

  void end() {
    std::string& s = chunk_->runs_text();
    fmt::format_to(std::back_inserter(s), "{},{},{}", run_, plan_.seed, inadmissible_);
    cell_sep(s, nees_sum_ / static_cast<double>(plan_.K));
    cell_sep(s, nis_n_ > 0 ? nis_sum_ / static_cast<double>(nis_n_) : kNaN);
    for (int i = 0; i < n_; ++i) {
      cell_sep(s, final_err_[static_cast<std::size_t>(i)]);
      cell_sep(s, final_sd_[static_cast<std::size_t>(i)]);
    }
    for (double v : ck_values_) cell_sep(s, v);
    for (int j = 0; j < m_; ++j) {
      const double den = den_[static_cast<std::size_t>(j)];
      for (int L = 1; L <= kLags; ++L)
        cell_sep(s, white_n_ > L && den > 0.0 ? num_[lag_index(L, j)] / den : kNaN);
    }
    // Sample kurtosis n sum w^4 / (sum w^2)^2 per component over the same window (its mean
    // under white Gaussian innovations is 3n / (n + 2); verification's kurtosis check).
    fmt::format_to(std::back_inserter(s), ",{}", white_n_);
    for (int j = 0; j < m_; ++j) {
      const double den = den_[static_cast<std::size_t>(j)];
      cell_sep(s, white_n_ > 0 && den > 0.0
                      ? static_cast<double>(white_n_) * quad_[static_cast<std::size_t>(j)] /
                            (den * den)
                      : kNaN);
    }
    s.push_back('\n');
    chunk_->end_run();
  }

 private:
  static constexpr int kLags = io::kWhitenessLags;
  std::size_t lag_index(int L, int j) const {
    return static_cast<std::size_t>(L - 1) * static_cast<std::size_t>(m_) +
           static_cast<std::size_t>(j);
  }

  void reset_block() {
    blk_n_ = blk_nis_n_ = 0;
    blk_nees_ = blk_nis_ = 0.0;
    std::fill(blk_nc_.begin(), blk_nc_.end(), 0.0);
  }

  void flush_block() {
    std::string& s = chunk_->blocks_text();
    const double n = static_cast<double>(blk_n_);
    fmt::format_to(std::back_inserter(s), "{},{},", run_, plan_.block_index[blk_]);
    cell(s, plan_.block_t0[blk_]);
    cell_sep(s, plan_.block_t1[blk_]);
    cell_sep(s, blk_nees_ / n);
    cell_sep(s, blk_nis_n_ > 0 ? blk_nis_ / static_cast<double>(blk_nis_n_) : kNaN);
    for (double v : blk_nc_) cell_sep(s, v / n);
    fmt::format_to(std::back_inserter(s), ",{}\n", blk_n_);
    ++blk_;
    blk_end_ = blk_ < plan_.block_end.size() ? plan_.block_end[blk_] : -1;
    reset_block();
  }

  // rho_j(L) = sum w_j(i) w_j(i+L) / sum w_j(i)^2 over the window's measurement steps i.
  void whiteness() {
    const std::int64_t n = white_n_;
    const std::int64_t lags = std::min<std::int64_t>(n, kLags);
    for (int j = 0; j < m_; ++j) {
      const double w = w_(j);
      const double sq = w * w;
      den_[static_cast<std::size_t>(j)] += sq;
      quad_[static_cast<std::size_t>(j)] += sq * sq;
      for (std::int64_t L = 1; L <= lags; ++L) {
        const auto slot = static_cast<int>((n - L) % kLags);
        num_[lag_index(static_cast<int>(L), j)] += ring_[lag_index(slot + 1, j)] * w;
      }
    }
    const auto slot = static_cast<int>(n % kLags);
    for (int j = 0; j < m_; ++j) ring_[lag_index(slot + 1, j)] = w_(j);
    ++white_n_;
  }

  void record(std::int64_t k, double nees, double nis, const MatrixX& P, const VectorX& theta,
              const VectorX& raw) {
    double* s = chunk_->sums(rec_);
    s[SumIndex::nees()] += nees;
    if (k > 0 && plan_.measured(k)) s[SumIndex::nis()] += nis;
    for (int i = 0; i < n_; ++i) {
      s[ix_.err(i)] += e_(i);
      s[ix_.err2(i)] += e_(i) * e_(i);
      s[ix_.sd(i)] += std::sqrt(P(i, i));
      s[ix_.nees_comp(i)] += nc_(i);
    }
    if (theta.size() > 0) {
      for (int i = 0; i < p_; ++i)
        chunk_->add_theta(rec_, i, slot_, theta(i), plan_.adaptive ? raw(i) > 0.0 : true);
    }
    ++rec_;
    next_rec_ = rec_ < plan_.rec_steps.size() ? plan_.rec_steps[rec_] : -1;
  }

  void checkpoint(std::int64_t k, const VectorX& theta, const VectorX& raw) {
    const auto p = static_cast<std::size_t>(p_);
    while (ck_ < plan_.ck_steps.size() && plan_.ck_steps[ck_] == k) {
      if (theta.size() > 0) {
        for (std::size_t i = 0; i < p; ++i) {
          ck_values_[2 * p * ck_ + i] = theta(static_cast<Eigen::Index>(i));
          ck_values_[2 * p * ck_ + p + i] = raw(static_cast<Eigen::Index>(i));
        }
      }
      ++ck_;
    }
    next_ck_ = ck_ < plan_.ck_steps.size() ? plan_.ck_steps[ck_] : -1;
  }

  void raw_row(std::int64_t k, const Truth::Run& truth, const VectorX& x, const MatrixX& P,
               const VectorX& theta, const VectorX& raw, double nees, double nis) {
    std::string& s = *raw_;
    time_cell(s, static_cast<double>(k) * plan_.dt);
    for (int i = 0; i < n_; ++i) cell_sep(s, truth.x(i));
    for (int i = 0; i < n_; ++i) cell_sep(s, x(i));
    for (int i = 0; i < n_; ++i) cell_sep(s, std::sqrt(P(i, i)));
    for (int i = 0; i < p_; ++i) cell_sep(s, theta.size() > 0 ? theta(i) : kNaN);
    for (int i = 0; i < p_; ++i) cell_sep(s, theta.size() > 0 ? raw(i) : kNaN);
    cell_sep(s, nees);
    cell_sep(s, k > 0 ? nis : kNaN);  // NIS from k = 1 on in every file (the seed's convention)
    if (kernel_.extras_.empty()) {
      s.push_back('\n');
      return;
    }
    if (k == plan_.K) {
      // u_K does not exist: the extras of the last row are empty.
      for (std::size_t i = 0; i < kernel_.extras_.size(); ++i) s.push_back(',');
      s.push_back('\n');
      return;
    }
    for (std::size_t i = 0; i < kernel_.extras_.size(); ++i)
      pending_bias_[i] = x(kernel_.extras_[i].bias_state);
    pending_ = true;
  }

  // The extras of the previous raw row, now that u_k (truth.u) and a_k are known.
  void finish_raw_row(const Truth::Run& truth) {
    std::string& s = *raw_;
    for (std::size_t i = 0; i < kernel_.extras_.size(); ++i) {
      const int a = kernel_.extras_[i].axis;
      cell_sep(s, truth.u(a) / plan_.dt - pending_bias_[i] - truth.acc_prev(a));
    }
    s.push_back('\n');
    pending_ = false;
  }

  const Plan& plan_;
  const ModelKernel& kernel_;
  const SumIndex ix_;
  const std::string raw_header_;
  int n_ = 0, m_ = 0, p_ = 0;
  ChunkData* chunk_ = nullptr;
  std::int64_t run_ = 0, slot_ = 0;
  // Per-step work vectors and factorisations (sized once).
  VectorX e_, y_, nc_, w_;
  // Run averages.
  double nees_sum_ = 0.0, nis_sum_ = 0.0;
  std::int64_t nis_n_ = 0;
  // Current block.
  std::size_t blk_ = 0;
  std::int64_t blk_end_ = 0, blk_n_ = 0, blk_nis_n_ = 0;
  double blk_nees_ = 0.0, blk_nis_ = 0.0;
  std::vector<double> blk_nc_;
  // Recorded steps and checkpoints.
  std::size_t rec_ = 0, ck_ = 0;
  std::int64_t next_rec_ = 0, next_ck_ = -1;
  std::vector<double> ck_values_;  ///< per checkpoint: theta per parameter, raw per parameter
  // Whiteness: ring of the last kLags w (slot-major, m per slot), lag sums, w^2 and w^4 sums.
  std::vector<double> ring_, num_, den_, quad_;
  std::int64_t white_n_ = 0;
  // Final step.
  std::int64_t inadmissible_ = 0;
  std::vector<double> final_err_, final_sd_;
  // Raw file of this run (nullptr if none); a row with extras waits for u_k of the next step.
  std::string* raw_ = nullptr;
  bool pending_ = false;
  std::vector<double> pending_bias_;
};

bool ModelKernel::run_chunk(const Plan& plan, ChunkData& chunk, std::int64_t first_run,
                            std::int64_t count, const std::atomic<bool>* stop,
                            std::atomic<std::int64_t>& runs_done) const {
  ModelRecorder recorder(plan, *this);
  Truth::Run tr;
  FilterContext ctx = context_;
  ctx.seed = plan.seed;
  for (std::int64_t run = first_run; run < first_run + count; ++run) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) return false;
    const auto r = static_cast<std::uint64_t>(run);
    truth_.begin(tr, plan.seed, r);
    const std::unique_ptr<FilterUnderTest> filter = factory_();
    CMKF_ENSURE(filter != nullptr, "the filter factory returned no filter");
    ctx.run = r;
    filter->start(ctx);
    filter->update(tr.z);
    recorder.begin(run, chunk);
    const bool wants_acc = run < plan.raw_runs && !extras_.empty();
    recorder.step(0, true, tr, *filter);
    for (std::int64_t k = 1; k <= plan.K; ++k) {
      // Every step (kStopPollSteps): a stop abandons the run, and its chunk is not written.
      if (stop != nullptr && stop->load(std::memory_order_relaxed)) return false;
      const bool measured = plan.measured(k);
      truth_.advance(tr, measured, wants_acc);
      filter->predict(tr.u);
      if (measured) filter->update(tr.z);
      recorder.step(k, measured, tr, *filter);
    }
    recorder.end();
    runs_done.fetch_add(1, std::memory_order_relaxed);
  }
  return true;
}

}  // namespace

MatrixX psd_factor(const MatrixX& M) {
  CMKF_ENSURE(M.rows() == M.cols(), "a covariance must be square, got {}x{}", M.rows(), M.cols());
  const auto n = M.rows();
  if (n == 0) return MatrixX(0, 0);
  const Eigen::LDLT<MatrixX> ldlt(M);
  CMKF_ENSURE(ldlt.info() == Eigen::Success, "LDL^T factorisation failed");
  // M = P^T L D L^T P  =>  A = P^T L D^{1/2}; columns with D = 0 carry nothing.
  const MatrixX L = ldlt.transpositionsP().transpose() * MatrixX(ldlt.matrixL());
  const VectorX d = ldlt.vectorD();
  const double scale = std::max(d.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < n; ++i)
    if (d(i) > 1e-14 * scale) keep.push_back(i);
  MatrixX A(n, static_cast<Eigen::Index>(keep.size()));
  for (std::size_t c = 0; c < keep.size(); ++c)
    A.col(static_cast<Eigen::Index>(c)) = L.col(keep[c]) * std::sqrt(d(keep[c]));
  return A;
}

std::unique_ptr<RunKernel> make_model_kernel(const Plan& plan, const CampaignOptions& options) {
  CMKF_ENSURE(plan.scenario.model != nullptr, "the model kernel needs a model file's plan");
  return std::make_unique<ModelKernel>(plan, options);
}

}  // namespace cmkf::mc::detail
