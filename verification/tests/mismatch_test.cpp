// The moments of a mismatched filter's statistics (mismatch.hpp) against an independent exact
// computation: every error and innovation of a short run written as a linear map of the
// primitive noises (initial truth state and error, process and measurement noise of every step;
// the truth propagated in full, not reduced to the states entering the error), so that a
// window's sum of quadratic forms is one quadratic form xi^T A xi of a Gaussian vector with
// E = tr(A C) and Cov = 2 tr(A C B C). And the detection probabilities of the tests against
// their definitions.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>  // the reference uses plain inverses: independent of the library's solves
#include <boost/math/distributions/non_central_t.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "cmkf/error.hpp"
#include "cmkf/verification/mismatch.hpp"
#include "cmkf/verification/statistics.hpp"

namespace {

using cmkf::MatrixX;
using cmkf::verification::MismatchedFilter;
using cmkf::verification::Quadratic;
using cmkf::verification::QuadraticStep;
using cmkf::verification::QuadraticWindow;

// A position-velocity model with a slowly decaying velocity, a measurement of the position
// every second step, and every noise of the filter wrong.
MismatchedFilter small_model() {
  MismatchedFilter f;
  f.F = MatrixX{{1.0, 0.1}, {0.0, 0.95}};
  f.H = MatrixX{{1.0, 0.0}};
  f.Q_filter = MatrixX{{1e-4, 0.0}, {0.0, 2e-3}};
  f.Q_truth = MatrixX{{2e-4, 1e-5}, {1e-5, 1e-3}};
  f.R_filter = MatrixX{{0.02}};
  f.R_truth = MatrixX{{0.035}};
  f.P0_filter = MatrixX{{0.05, 0.0}, {0.0, 0.2}};
  f.P0_error = MatrixX{{0.03, 0.01}, {0.01, 0.3}};
  f.steps = 24;
  f.measure_every = 2;
  f.dt = 0.5;
  return f;
}

// The exact reference: per step the maps xi -> e_k^+ and xi -> nu_k, and the filter's own
// matrices.
struct Reference {
  int dim = 0;
  MatrixX C;                         // Cov(xi)
  std::vector<MatrixX> post, innov;  // per step k = 1..steps (index k - 1)
  std::vector<MatrixX> P, S;         // the filter's posterior covariance and S (measured)
  std::vector<bool> measured;
};

Reference reference(const MismatchedFilter& f) {
  const int n = static_cast<int>(f.F.rows()), m = static_cast<int>(f.H.rows());
  const int T = static_cast<int>(f.steps);
  const MatrixX Ft = f.F_truth.size() == 0 ? f.F : f.F_truth;
  Reference r;
  // xi = [x_0; e_0; w_1..w_T; v_1..v_T]
  const int w0 = 2 * n, v0 = 2 * n + T * n;
  r.dim = v0 + T * m;
  r.C = MatrixX::Zero(r.dim, r.dim);
  if (f.F_truth.size() != 0) {
    r.C.topLeftCorner(n, n) = f.P0_truth;
    r.C.block(0, n, n, n) = f.P0_truth_error;
    r.C.block(n, 0, n, n) = f.P0_truth_error.transpose();
  }
  r.C.block(n, n, n, n) = f.P0_error;
  for (int k = 0; k < T; ++k) {
    r.C.block(w0 + k * n, w0 + k * n, n, n) = f.Q_truth;
    r.C.block(v0 + k * m, v0 + k * m, m, m) = f.R_truth;
  }
  MatrixX x = MatrixX::Zero(n, r.dim);  // the truth's state x_0
  x.leftCols(n).setIdentity();
  MatrixX e = MatrixX::Zero(n, r.dim);  // e_0^+ = the initial error
  e.middleCols(n, n).setIdentity();
  MatrixX P = f.P0_filter;
  for (int k = 1; k <= T; ++k) {
    // x_k = F_t x_{k-1} + w_k; e_k^- = x_k - F xhat_{k-1}^+ = F e_{k-1}^+ + (F_t - F) x_{k-1} + w_k
    MatrixX prior = f.F * e + (Ft - f.F) * x;
    prior.block(0, w0 + (k - 1) * n, n, n) += MatrixX::Identity(n, n);
    x = Ft * x;
    x.block(0, w0 + (k - 1) * n, n, n) += MatrixX::Identity(n, n);
    const MatrixX Pp = f.F * P * f.F.transpose() + f.Q_filter;
    const bool meas = k % f.measure_every == 0;
    r.measured.push_back(meas);
    if (meas) {
      MatrixX nu = f.H * prior;  // nu_k = H e_k^- + v_k
      nu.block(0, v0 + (k - 1) * m, m, m) += MatrixX::Identity(m, m);
      const MatrixX S = f.H * Pp * f.H.transpose() + f.R_filter;
      const MatrixX K = Pp * f.H.transpose() * S.inverse();
      e = prior - K * nu;
      P = (MatrixX::Identity(n, n) - K * f.H) * Pp;
      r.innov.push_back(nu);
      r.S.push_back(S);
    } else {
      e = prior;
      P = Pp;
      r.innov.emplace_back();
      r.S.emplace_back();
    }
    r.post.push_back(e);
    r.P.push_back(P);
  }
  return r;
}

// The window's quadratic form in xi (sum over its steps of M^T A M).
MatrixX window_form(const Reference& r, const MismatchedFilter& f, const QuadraticWindow& w) {
  MatrixX A = MatrixX::Zero(r.dim, r.dim);
  for (int k = 1; k <= f.steps; ++k) {
    const double t = k * f.dt;
    if (!(t > w.start && t <= w.end)) continue;
    const auto i = static_cast<std::size_t>(k - 1);
    if (w.what == Quadratic::Nis) {
      if (!r.measured[i]) continue;
      A += r.innov[i].transpose() * r.S[i].inverse() * r.innov[i];
    } else if (w.what == Quadratic::Nees) {
      A += r.post[i].transpose() * r.P[i].inverse() * r.post[i];
    } else {
      const auto row = r.post[i].row(w.component);
      A += row.transpose() * row / r.P[i](w.component, w.component);
    }
  }
  return A;
}

int count(const Reference& r, const MismatchedFilter& f, const QuadraticWindow& w) {
  int c = 0;
  for (int k = 1; k <= f.steps; ++k)
    if (k * f.dt > w.start && k * f.dt <= w.end &&
        (w.what != Quadratic::Nis || r.measured[static_cast<std::size_t>(k - 1)]))
      ++c;
  return c;
}

// The same model with the truth's transition different: its velocity decays faster, so the
// truth's velocity (alone: its row reads only itself) enters the error.
MismatchedFilter dynamics_mismatch() {
  MismatchedFilter f = small_model();
  f.F_truth = MatrixX{{1.0, 0.1}, {0.0, 0.9}};
  // [x_0; e_0] jointly Gaussian: a fixed factor G, Cov = G G^T.
  const MatrixX G{
      {1.0, 0.0, 0.0, 0.0}, {0.2, 0.6, 0.0, 0.0}, {0.1, 0.0, 0.15, 0.0}, {0.0, 0.3, 0.05, 0.4}};
  const MatrixX C = G * G.transpose();
  f.P0_truth = C.topLeftCorner(2, 2);
  f.P0_truth_error = C.topRightCorner(2, 2);
  f.P0_error = C.bottomRightCorner(2, 2);
  return f;
}

void expect_exact_moments(const MismatchedFilter& f) {
  const std::vector<QuadraticWindow> windows{{Quadratic::Nees, 0, 2.0, 8.0},
                                             {Quadratic::Nees, 0, 8.0, 12.0},
                                             {Quadratic::Nis, 0, 2.0, 8.0},
                                             {Quadratic::Nis, 0, 3.0, 12.0},
                                             {Quadratic::NeesComponent, 1, 2.0, 12.0},
                                             {Quadratic::NeesComponent, 0, 0.0, 5.0}};
  const std::vector<QuadraticStep> steps{{Quadratic::Nees, 7}, {Quadratic::Nis, 10}};
  const auto mm = cmkf::verification::mismatch_moments(f, windows, steps, 0, 0);
  const Reference r = reference(f);
  ASSERT_EQ(mm.windows.size(), windows.size());
  for (std::size_t a = 0; a < windows.size(); ++a) {
    const MatrixX A = window_form(r, f, windows[a]);
    const double ca = count(r, f, windows[a]);
    EXPECT_EQ(mm.windows[a].count, ca) << a;
    EXPECT_NEAR(mm.windows[a].mean, (A * r.C).trace() / ca, 1e-10) << a;
    for (std::size_t b = 0; b < windows.size(); ++b) {
      const MatrixX B = window_form(r, f, windows[b]);
      const double cb = count(r, f, windows[b]);
      const double exact = 2.0 * (A * r.C * B * r.C).trace() / (ca * cb);
      EXPECT_NEAR(mm.window_covariance(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)),
                  exact, 1e-10 * (1.0 + std::abs(exact)))
          << a << ", " << b;
    }
  }
  // A single step: sum lambda = E q and sum lambda^2 = tr((A C)^2) / 1 of the step's form.
  {
    const MatrixX A = r.post[6].transpose() * r.P[6].inverse() * r.post[6];
    EXPECT_NEAR(mm.steps[0].mean, (A * r.C).trace(), 1e-10);
    EXPECT_NEAR(mm.steps[0].sum_sq, (A * r.C * A * r.C).trace(), 1e-10);
    const MatrixX B = r.innov[9].transpose() * r.S[9].inverse() * r.innov[9];
    EXPECT_NEAR(mm.steps[1].mean, (B * r.C).trace(), 1e-10);
    EXPECT_NEAR(mm.steps[1].sum_sq, (B * r.C * B * r.C).trace(), 1e-10);
  }
}

TEST(MismatchMoments, WindowMomentsAndCrossCovariancesAreExact) {
  expect_exact_moments(small_model());
}

TEST(MismatchMoments, ADynamicsMismatchIsExact) {
  const MismatchedFilter f = dynamics_mismatch();
  EXPECT_EQ(cmkf::verification::truth_states_entering(f.F_truth, f.F), std::vector<int>{1});
  expect_exact_moments(f);
  // A mismatch in the position's row: the truth's position reads its velocity, so both enter.
  MismatchedFilter g = f;
  g.F_truth = MatrixX{{0.99, 0.1}, {0.0, 0.95}};
  EXPECT_EQ(cmkf::verification::truth_states_entering(g.F_truth, g.F), (std::vector<int>{0, 1}));
  expect_exact_moments(g);
  // The mismatch changes the moments (the test would pass trivially otherwise).
  const std::vector<QuadraticWindow> w{{Quadratic::Nis, 0, 2.0, 12.0}};
  MismatchedFilter same = f;
  same.F_truth = MatrixX();
  EXPECT_GT(std::abs(cmkf::verification::mismatch_moments(f, w, {}, 0, 0).windows[0].mean -
                     cmkf::verification::mismatch_moments(same, w, {}, 0, 0).windows[0].mean),
            1e-4);
}

void expect_whiteness_mean(const MismatchedFilter& f, const cmkf::verification::MismatchMoments& mm,
                           const Reference& r, std::int64_t white_start, int lags) {
  // w_k = L_k^-1 nu_k (S = L L^T) over the measured steps k > white_start.
  std::vector<MatrixX> w;
  for (int k = static_cast<int>(white_start) + 1; k <= f.steps; ++k) {
    const auto i = static_cast<std::size_t>(k - 1);
    if (!r.measured[i]) continue;
    const MatrixX L = r.S[i].llt().matrixL();
    w.push_back(L.triangularView<Eigen::Lower>().solve(r.innov[i]));
  }
  ASSERT_EQ(mm.whiteness.count, static_cast<std::int64_t>(w.size()));
  double den = 0.0;
  for (const auto& x : w) den += (x * r.C * x.transpose())(0, 0);
  for (int L = 1; L <= lags; ++L) {
    double num = 0.0;
    for (std::size_t t = 0; t + static_cast<std::size_t>(L) < w.size(); ++t)
      num += (w[t + static_cast<std::size_t>(L)] * r.C * w[t].transpose())(0, 0);
    EXPECT_NEAR(mm.whiteness.mean(0, L - 1), num / den, 1e-12) << L;
    EXPECT_GT(mm.whiteness.variance(0, L - 1), 0.0);
  }
}

TEST(MismatchMoments, WhitenessMeanIsTheRatioOfExpectedSums) {
  const MismatchedFilter f = small_model();
  const int lags = 3;
  const std::int64_t white_start = 6;
  const auto mm = cmkf::verification::mismatch_moments(f, {}, {}, white_start, lags);
  const Reference r = reference(f);
  expect_whiteness_mean(f, mm, r, white_start, lags);
}

TEST(MismatchMoments, WhitenessMeanIsExactUnderADynamicsMismatch) {
  const MismatchedFilter f = dynamics_mismatch();
  const auto mm = cmkf::verification::mismatch_moments(f, {}, {}, 6, 3);
  expect_whiteness_mean(f, mm, reference(f), 6, 3);
}

TEST(MismatchMoments, AConsistentFilterHasItsNominalMomentsInSteadyState) {
  // Truth = filter and the filter started at its steady state: NEES mean n, NIS mean m,
  // white innovations (variance of the window-average NIS 2m / T, r(L) mean 0, variance ~1/T).
  MismatchedFilter f = small_model();
  f.measure_every = 1;
  f.Q_truth = f.Q_filter;
  f.R_truth = f.R_filter;
  MatrixX P = f.P0_filter;
  for (int i = 0; i < 5000; ++i) {
    const MatrixX Pp = f.F * P * f.F.transpose() + f.Q_filter;
    const MatrixX K = Pp * f.H.transpose() * (f.H * Pp * f.H.transpose() + f.R_filter).inverse();
    P = (MatrixX::Identity(2, 2) - K * f.H) * Pp;
  }
  f.P0_filter = f.P0_error = 0.5 * (P + P.transpose());
  f.steps = 400;
  const std::vector<QuadraticWindow> windows{{Quadratic::Nees, 0, 0.0, 200.0},
                                             {Quadratic::Nis, 0, 0.0, 200.0}};
  const auto mm = cmkf::verification::mismatch_moments(f, windows, {}, 0, 2);
  EXPECT_NEAR(mm.windows[0].mean, 2.0, 1e-9);
  EXPECT_NEAR(mm.windows[1].mean, 1.0, 1e-9);
  EXPECT_NEAR(mm.windows[1].variance, 2.0 / 400.0, 1e-9);
  EXPECT_NEAR(mm.whiteness.mean(0, 0), 0.0, 1e-9);
  EXPECT_NEAR(mm.whiteness.variance(0, 0), 1.0 / 400.0, 1e-9);
}

TEST(MismatchMoments, RefusesAnInvalidModel) {
  MismatchedFilter f = small_model();
  f.R_filter = MatrixX{{0.0}};
  EXPECT_THROW((void)cmkf::verification::mismatch_moments(f, {}, {}, 0, 0), cmkf::Error);
  f = small_model();
  f.Q_truth(0, 1) = 1.0;  // not symmetric
  EXPECT_THROW((void)cmkf::verification::mismatch_moments(f, {}, {}, 0, 0), cmkf::Error);
}

TEST(Detection, TTestKeepsItsSizeAndFollowsTheNonCentralT) {
  using cmkf::verification::t_test_detection;
  EXPECT_NEAR(t_test_detection(0.0, 20, 0.01), 0.01, 1e-9);
  // Against the definition: P(|T'| > t_c) with T' ~ non-central t(19, 0.5 sqrt(20)).
  const boost::math::students_t_distribution<> t(19.0);
  const double tc = boost::math::quantile(boost::math::complement(t, 0.005));
  const boost::math::non_central_t_distribution<> nct(19.0, 0.5 * std::sqrt(20.0));
  const double exact =
      boost::math::cdf(boost::math::complement(nct, tc)) + boost::math::cdf(nct, -tc);
  EXPECT_NEAR(t_test_detection(0.5, 20, 0.01), exact, 1e-9);
  EXPECT_NEAR(t_test_detection(-0.5, 20, 0.01), exact, 1e-9);
  // More runs detect more; at very many, the normal form.
  EXPECT_LT(t_test_detection(0.1, 100, 0.01), t_test_detection(0.1, 200, 0.01));
  EXPECT_NEAR(t_test_detection(0.001, 10'000'000, 0.01), t_test_detection(0.001, 9'999'999, 0.01),
              1e-4);
  EXPECT_DOUBLE_EQ(t_test_detection(10.0, 100, 0.01), 1.0);
  EXPECT_THROW((void)t_test_detection(0.1, 1, 0.01), cmkf::Error);
}

TEST(Detection, ChiSquareAverageKeepsItsSizeUnderTheNull) {
  using cmkf::verification::chi2_average_detection;
  // Each run chi2(6): eigenvalues 1, sum 6, sum of squares 6.
  EXPECT_NEAR(chi2_average_detection(6.0, 6.0, 100, 6, 0.01), 0.01, 1e-9);
  EXPECT_GT(chi2_average_detection(6.6, 7.26, 100, 6, 0.01), 0.05);
  EXPECT_NEAR(chi2_average_detection(6.0, 6.0, std::int64_t{1} << 30, 6, 0.01), 0.01, 1e-4);
}

TEST(Detection, NormalRectangleProbability) {
  using cmkf::verification::normal_rectangle_probability;
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Bivariate orthant: 1/4 + asin(rho) / (2 pi).
  const MatrixX R{{1.0, 0.5}, {0.5, 1.0}};
  EXPECT_NEAR(normal_rectangle_probability(R, Eigen::Vector2d(-inf, -inf), Eigen::Vector2d(0, 0)),
              0.25 + std::asin(0.5) / (2.0 * std::numbers::pi), 2e-3);
  // Independent: the product of the marginals.
  const MatrixX I = MatrixX::Identity(3, 3);
  const Eigen::Vector3d lo(-1.0, -2.0, -inf), hi(1.0, 0.5, 1.5);
  const auto Phi = [](double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); };
  EXPECT_NEAR(normal_rectangle_probability(I, lo, hi),
              (Phi(1) - Phi(-1)) * (Phi(0.5) - Phi(-2)) * Phi(1.5), 2e-3);
  // Perfectly correlated: the intersection of the intervals.
  const MatrixX one = MatrixX::Ones(2, 2);
  EXPECT_NEAR(normal_rectangle_probability(one, Eigen::Vector2d(-1, -0.5), Eigen::Vector2d(1, 2)),
              Phi(1) - Phi(-0.5), 2e-3);
  EXPECT_THROW((void)normal_rectangle_probability(R, Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)),
               cmkf::Error);
}

}  // namespace

namespace {

// The steady state against the moments' forward pass run long: the window mean over whole
// measurement intervals after the transient is the steady-state mean of every statistic.
TEST(SteadyStateMeans, AgreeWithTheForwardPassRunLong) {
  MismatchedFilter f = small_model();
  f.steps = 4000;
  using cmkf::verification::Quadratic;
  // Steps 2001..4000: 1000 whole intervals (a measurement every 2nd step); the NIS at the
  // measured ones.
  const double t0 = 2000 * f.dt, t1 = 4000 * f.dt;
  const std::vector<QuadraticWindow> windows{{Quadratic::Nees, 0, t0, t1},
                                             {Quadratic::Nis, 0, t0, t1},
                                             {Quadratic::NeesComponent, 0, t0, t1},
                                             {Quadratic::NeesComponent, 1, t0, t1}};
  const auto mm = cmkf::verification::mismatch_moments(f, windows, {}, 0, 0);
  const auto ss = cmkf::verification::steady_state_means(f);
  EXPECT_NEAR(ss.nees, mm.windows[0].mean, 1e-9 * ss.nees);
  EXPECT_NEAR(ss.nis, mm.windows[1].mean, 1e-9 * ss.nis);
  EXPECT_NEAR(ss.components(0), mm.windows[2].mean, 1e-9);
  EXPECT_NEAR(ss.components(1), mm.windows[3].mean, 1e-9);
  EXPECT_GT(std::abs(ss.nees - 2.0), 0.1);  // the mismatch shows
}

// A filter that knows the truth's noise is consistent: NEES n, each component 1, NIS m.
TEST(SteadyStateMeans, MatchedFilterIsConsistent) {
  MismatchedFilter f = small_model();
  f.Q_filter = f.Q_truth;
  f.R_filter = f.R_truth;
  const auto ss = cmkf::verification::steady_state_means(f);
  EXPECT_NEAR(ss.nees, 2.0, 1e-9);
  EXPECT_NEAR(ss.components(0), 1.0, 1e-9);
  EXPECT_NEAR(ss.components(1), 1.0, 1e-9);
  EXPECT_NEAR(ss.nis, 1.0, 1e-9);
  // No steady state of this form for a dynamics mismatch.
  f.F_truth = MatrixX{{1.0, 0.1}, {0.0, 0.9}};
  EXPECT_THROW((void)cmkf::verification::steady_state_means(f), cmkf::Error);
}

}  // namespace
