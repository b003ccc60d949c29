// Properties of the seed accelerometer model over its whole parameter range (docs/math.md, "The
// seed model and the Q_a correction"; paper eqs. (6), (7), (12), (17)): observability and
// identifiability for any dt > 0, tau > 0, the discretisation, and the consistency of the truth
// simulator with the filter's model.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/quadrature/gauss.hpp>
#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/kalman_filter.hpp"
#include "cmkf/observability.hpp"
#include "cmkf/seed_model.hpp"
#include "cmkf/simulator.hpp"
#include "generators.hpp"
#include "support.hpp"

namespace cmkf::property {
namespace {

// M_o = O_2 of the seed model has full column rank 6 and the window is 2, for any dt > 0 and
// tau > 0 (here dt in [1e-4, 100] s, tau in [0.1, 1e6] s, per axis) and any noise levels.
RC_GTEST_PROP(SeedModelProperty, MoFullRankSixWindowTwo, ()) {
  const auto c = *seed_case();
  const seed::Model model = seed::make_model(c.p);
  const ObservabilityReport r = analyze_observability(model.F(), model.H());
  RC_LOG() << r.message << "\n";
  RC_ASSERT(r.observable);
  RC_ASSERT(r.index == 2);
  RC_ASSERT(r.rank == 6);
  RC_ASSERT(r.O.rows() == 8);
  RC_ASSERT(std::isfinite(r.condition_number));
  // Independent check: sigma_min(O_2) is far above the rank tolerance. Per axis the bias
  // column [0 0 -T^2/2 -T] keeps a distance of order T from the span of the others.
  const VectorX sv = singular_values(r.O);
  RC_ASSERT(sv(5) > 1e3 * ObservabilityOptions{}.rank_tolerance * sv(0));
}

// theta = (S_vx, S_vy) is identifiable for any dt, tau (the estimator is built: the lag-0
// design has rank 2 of 2) and the exact Gamma(0) returns theta to the bound of
// CovarianceMatchingProperty.ExactMomentsReturnTheta.
RC_GTEST_PROP(SeedModelProperty, ThetaIdentifiableAndExactMomentsReturnIt, ()) {
  const auto c = *seed_case();
  const seed::Model model = seed::make_model(c.p);
  const CovarianceMatchingEstimator<6, 4, 2> est(model, c.theta);
  RC_ASSERT(est.least_squares_summary().rank == 2);
  const MovingAverageForm& ma = est.moving_average();
  RC_ASSERT(ma.window == 2);
  const MatrixX Q = model.Q(c.theta);
  const MatrixX gamma0 = autocovariance(ma, Q, model.R(), 0);
  const VectorX theta = est.theta_from_moment(gamma0);
  const VectorX s = singular_values(est.moment_model().design);
  const double kappa_d = s(0) / s(1);
  MatrixX mag = MatrixX::Zero(6, 6);
  for (int j = 0; j <= 2; ++j) {
    const auto jj = static_cast<std::size_t>(j);
    mag += ma.A[jj].cwiseAbs() * Q.cwiseAbs() * ma.A[jj].cwiseAbs().transpose() +
           ma.C[jj].cwiseAbs() * model.R().cwiseAbs() * ma.C[jj].cwiseAbs().transpose();
  }
  const double k = 3.0 * (6 + 4) + 2;
  const double tol = 8.0 * kEps / s(1) *
                     (k * ma.observability.condition_number * mag.norm() +
                      kappa_d * (gamma0.norm() + est.moment_model().K0.norm()));
  RC_LOG() << "cond(D) = " << kappa_d << ", cond(O) = " << ma.observability.condition_number
           << "\n";
  require_close("seed theta from exact Gamma(0)", c.theta, theta, tol,
                "8 eps / sigma_min(D) [k cond(O) |Gamma_mag|_F + cond(D) (|Gamma0|_F + |K0|_F)]");
}

// The truth transition is F = expm(A dt) with A = [0 1 0; 0 0 0; 0 0 -1/tau] (paper eq. 6).
// Scaling-and-squaring Pade has relative error ~ eps per squaring over |A dt|; det::exp is
// within 2 ulp: tolerance 16 eps (1 + |A dt|_1) |F|_1.
RC_GTEST_PROP(SeedModelProperty, TruthTransitionIsMatrixExponential, ()) {
  const auto t = *seed_timing();
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  A(0, 1) = 1.0;
  A(2, 2) = -1.0 / t.tau;
  const Eigen::Matrix3d Adt = A * t.dt;
  const Eigen::Matrix3d expected = Adt.exp();
  const Transition<3> F = seed::truth_axis_transition(t.dt, t.tau);
  const double l1 = Adt.cwiseAbs().colwise().sum().maxCoeff();
  require_close("truth F vs expm(A dt)", expected, F,
                16.0 * kEps * (1.0 + l1) * F.cwiseAbs().colwise().sum().maxCoeff(),
                "16 eps (1 + |A dt|_1) |F|_1");
}

// The filter's model is exact for the truth: (F - Fh) = Gh T e_b^T (so (F - Fh) x = Gh T b,
// docs/math.md, "The seed model and the Q_a correction"), Gh = [T/2; 1; 0], and the two-axis model
// is the block diagonal of the axis models (F, B, H, Q0, Phi_i on axis i's block, R). Entries agree
// to one rounding.
RC_GTEST_PROP(SeedModelProperty, FilterTransitionAndTwoAxisStructure, ()) {
  const auto c = *seed_case();
  const double T = c.p.dt;
  for (int a = 0; a < 2; ++a) {
    const auto i = static_cast<std::size_t>(a);
    const Transition<3> F = seed::truth_axis_transition(T, c.p.tau[i]);
    const Transition<3> Fh = seed::filter_axis_transition(T, c.p.tau[i]);
    const Eigen::Vector3d Gh(T / 2.0, 1.0, 0.0);
    const Eigen::Matrix3d coupling = Gh * T * Eigen::RowVector3d(0.0, 0.0, 1.0);
    require_close("F - Fh vs Gh T e_b^T", coupling, F - Fh, 2.0 * kEps * std::max(T * T, T),
                  "2 eps max(T^2, T): one rounding per entry");
  }
  const seed::Model m = seed::make_model(c.p);
  for (int a = 0; a < 2; ++a) {
    const auto i = static_cast<std::size_t>(a);
    const seed::AxisModel ax = seed::make_axis_model(
        T, c.p.tau[i], c.p.sigma_ss[i], c.p.R_diag[2 * i], c.p.R_diag[2 * i + 1], c.p.qa_form);
    RC_ASSERT(MatrixX(m.F().block<3, 3>(3 * a, 3 * a)) == MatrixX(ax.F()));
    RC_ASSERT(MatrixX(m.B().block<3, 1>(3 * a, a)) == MatrixX(ax.B()));
    RC_ASSERT(MatrixX(m.H().block<2, 3>(2 * a, 3 * a)) == MatrixX(ax.H()));
    RC_ASSERT(MatrixX(m.Q0().block<3, 3>(3 * a, 3 * a)) == MatrixX(ax.Q0()));
    RC_ASSERT(MatrixX(m.Phi()[i].block<3, 3>(3 * a, 3 * a)) == MatrixX(ax.Phi()[0]));
    RC_ASSERT(MatrixX(m.R().block<2, 2>(2 * a, 2 * a)) == MatrixX(ax.R()));
    RC_ASSERT(MatrixX(ax.B()) == MatrixX(Eigen::Vector3d(T / 2.0, 1.0, 0.0)));
    // Everything off the axis blocks is zero.
    const int o = 3 * (1 - a);
    RC_ASSERT((m.F().block<3, 3>(3 * a, o).isZero(0.0)));
    RC_ASSERT((m.Q0().block<3, 3>(3 * a, o).isZero(0.0)));
    RC_ASSERT((m.Phi()[i].block<3, 3>(o, o).isZero(0.0)));
  }
}

// The bias noise formula Q_b = (1 - exp(-2T/tau)) sigma^2 (paper eq. 7) equals the integral of
// the Ornstein-Uhlenbeck process' noise over a step, int_0^T exp(-2s/tau) (2 sigma^2 / tau) ds,
// by composite 20-point Gauss-Legendre quadrature on pieces of at most tau / 2 (one unit of
// the exponent 2s/tau: the rule's truncation error there is below 1e-50 relative). Beyond
// s = 40 tau the integrand is below e^-80 of its start, so the integral stops there (truncation
// < 1e-34). Tolerance: the rounding of the summed positive terms, 4 eps (pieces + 20) Q_b, plus
// 8 eps Q_b for the formula (det::expm1 within 4 ulp, a few roundings).
RC_GTEST_PROP(SeedModelProperty, BiasNoiseFormulaEqualsItsIntegral, ()) {
  const auto t = *seed_timing();
  const double sigma = *log_uniform(1e-6, 1.0);
  const double qb = seed::bias_noise_variance(t.dt, t.tau, sigma);
  const double q = 2.0 * sigma * sigma / t.tau;
  const double end = std::min(t.dt, 40.0 * t.tau);
  const int pieces = static_cast<int>(std::ceil(end / (0.5 * t.tau)));
  double integral = 0.0;
  for (int i = 0; i < pieces; ++i) {
    const double a = end * i / pieces, b = end * (i + 1) / pieces;
    integral += boost::math::quadrature::gauss<double, 20>::integrate(
        [&](double s) { return std::exp(-2.0 * s / t.tau) * q; }, a, b);
  }
  require_near("Q_b vs its integral", integral, qb, (4.0 * (pieces + 20) + 8.0) * kEps * qb,
               "4 eps (pieces + 20) Q_b + 8 eps Q_b");
}

// The Q_a bases (docs/math.md, "The seed model and the Q_a correction"): Note form = T Gh Gh^T
// (sensor noise nu ~ N(0, S_v T) on the measured increment, xi = -Gh nu);
// Paper form = int_0^T e^(As) G G^T e^(A^T s) ds for white acceleration noise, computed by
// Van Loan's method (exp of [-A GG^T; 0 A^T] T).
RC_GTEST_PROP(SeedModelProperty, QaBasesEqualTheirDefinitions, ()) {
  const double T = (*seed_timing()).dt;
  const Eigen::Vector3d Gh(T / 2.0, 1.0, 0.0);
  const Covariance<3> note = seed::qa_axis_basis(T, seed::QaForm::Note);
  require_close("Note Q_a basis vs T Gh Gh^T", Eigen::Matrix3d(T * Gh * Gh.transpose()), note,
                2.0 * kEps * note.cwiseAbs().maxCoeff(), "2 eps max|Q|: one rounding per entry");
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  A(0, 1) = 1.0;
  const Eigen::Vector3d G(0.0, 1.0, 0.0);
  M.topLeftCorner<3, 3>() = -A * T;
  M.topRightCorner<3, 3>() = G * G.transpose() * T;
  M.bottomRightCorner<3, 3>() = A.transpose() * T;
  const Eigen::Matrix<double, 6, 6> E = M.exp();
  const Eigen::Matrix3d Fd = E.bottomRightCorner<3, 3>().transpose();
  const Eigen::Matrix3d vanloan = Fd * E.topRightCorner<3, 3>();
  const Covariance<3> paper = seed::qa_axis_basis(T, seed::QaForm::Paper);
  const double l1 = M.cwiseAbs().colwise().sum().maxCoeff();
  require_close("Paper Q_a basis vs Van Loan integral", vanloan, paper,
                16.0 * kEps * (1.0 + l1) * (1.0 + l1) * paper.cwiseAbs().maxCoeff(),
                "16 eps (1 + |M|_1)^2 max|Q|: expm of M, then one product");
}

// The truth simulator obeys the filter's model exactly, so a Kalman filter with the true
// parameters (S_v, sigma_ss, tau, R) started from the first fix is consistent: its innovations
// are independent N(0, S_k), hence sum_k NIS_k ~ chi2(4 K). Two-sided test, false-alarm rate
// 1e-6 per case (1e-4 over the CI's 100 cases), over random parameters and table profiles.
RC_GTEST_PROP(SeedModelProperty, TruthSimulatorAndFilterAreNisConsistent, ()) {
  auto c = *seed_case();
  c.p.qa_form = seed::QaForm::Note;  // the form that matches the simulator's noise model
  seed::TruthParameters tp;
  tp.dt = c.p.dt;
  tp.S_v = {c.theta(0), c.theta(1)};
  tp.sigma_ss = c.p.sigma_ss;
  tp.tau = c.p.tau;
  tp.R_diag = c.p.R_diag;
  tp.profile.radius = *uniform_double(0.0, 5.0);
  tp.profile.period = *log_uniform(1.0, 100.0);
  const int K = *uniform_int(20, 400);
  const auto key = *stream_seed();
  const auto run = *stream_seed();
  const seed::Model model = seed::make_model(c.p);
  seed::TruthSimulator sim(tp, key, run);
  const auto init = seed::initial_state_from_fix(c.p, sim.fix());
  KalmanFilter<6, 4, 2> kf(model, init.x, init.P);
  const Covariance<6> Q = model.Q(c.theta);
  double sum = 0.0;
  for (int k = 1; k <= K; ++k) {
    const Vector<2> u = sim.advance();
    kf.predict(u, Q);
    sum += kf.update(sim.fix()).nis;
  }
  constexpr double alpha = 1e-6;
  const boost::math::chi_squared chi2(4.0 * K);
  const double lo = boost::math::quantile(chi2, alpha / 2),
               hi = boost::math::quantile(chi2, 1 - alpha / 2);
  RC_LOG() << "sum NIS = " << sum << ", chi2(" << 4 * K << ") region [" << lo << ", " << hi
           << "]\n";
  RC_ASSERT(sum >= lo);
  RC_ASSERT(sum <= hi);
}

}  // namespace
}  // namespace cmkf::property
