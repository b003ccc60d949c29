// The moments of a mismatched Kalman filter's test statistics (mismatch.hpp; docs/math.md,
// "Planning a campaign"): one forward pass over the run with the filter's Riccati recursion,
// the actual covariance of the error (and of the truth states entering it under a dynamics
// mismatch) under the true noises, and per requested window the accumulator of the cross-step
// covariances of its quadratic form.
#include "cmkf/verification/mismatch.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <deque>

#include "cmkf/error.hpp"

namespace cmkf::verification {

namespace {

// Bartlett's formula bounds: the steady-state autocorrelation is summed over at most this many
// lags (the closed loop of a detectable filter decays long before).
constexpr std::int64_t kMaxBartlettLags = 20000;

void require_square(const MatrixX& m, Eigen::Index n, const char* what) {
  CMKF_ENSURE(m.rows() == n && m.cols() == n, "{} must be {} x {}, got {} x {}", what, n, n,
              m.rows(), m.cols());
  CMKF_ENSURE(m.allFinite(), "{} has a non-finite entry", what);
  CMKF_ENSURE((m - m.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * (1.0 + m.cwiseAbs().maxCoeff()),
              "{} must be symmetric", what);
}

void validate(const MismatchedFilter& f) {
  const Eigen::Index n = f.F.rows(), m = f.H.rows();
  CMKF_ENSURE(n > 0 && m > 0, "F and H must not be empty");
  CMKF_ENSURE(f.F.cols() == n && f.F.allFinite(), "F must be a finite {} x {} matrix", n, n);
  CMKF_ENSURE(f.F_truth.size() == 0 ||
                  (f.F_truth.rows() == n && f.F_truth.cols() == n && f.F_truth.allFinite()),
              "F_truth must be empty or a finite {} x {} matrix", n, n);
  CMKF_ENSURE(f.H.cols() == n && f.H.allFinite(), "H must be a finite {} x {} matrix", m, n);
  require_square(f.Q_filter, n, "Q_filter");
  require_square(f.Q_truth, n, "Q_truth");
  require_square(f.R_filter, m, "R_filter");
  require_square(f.R_truth, m, "R_truth");
  require_square(f.P0_filter, n, "P0_filter");
  require_square(f.P0_error, n, "P0_error");
  CMKF_ENSURE(f.R_filter.llt().info() == Eigen::Success, "R_filter must be positive definite");
  CMKF_ENSURE(f.steps >= 1, "steps must be >= 1, got {}", f.steps);
  CMKF_ENSURE(f.measure_every >= 1, "measure_every must be >= 1, got {}", f.measure_every);
  CMKF_ENSURE(std::isfinite(f.dt) && f.dt > 0.0, "dt must be finite and > 0, got {}", f.dt);
}

// The truth states J, the error and its closed loop in the joint [x_J; e] of size nj + n:
// A the transition of [x_J; e^+] to [x_J; e^-] at the next step, Qa the covariance of its
// noise [w_J; w] (one w drives both), Z0 the covariance of [x_J,0; e_0].
struct JointModel {
  std::vector<int> J;
  MatrixX A, Qa, Z0;
};

JointModel joint_model(const MismatchedFilter& f) {
  const Eigen::Index n = f.F.rows();
  const MatrixX& Ft = f.F_truth.size() == 0 ? f.F : f.F_truth;
  JointModel j;
  j.J = truth_states_entering(Ft, f.F);
  const auto nj = static_cast<Eigen::Index>(j.J.size()), na = nj + n;
  if (nj > 0) {
    require_square(f.P0_truth, n, "P0_truth");
    CMKF_ENSURE(f.P0_truth_error.rows() == n && f.P0_truth_error.cols() == n &&
                    f.P0_truth_error.allFinite(),
                "P0_truth_error must be a finite {} x {} matrix", n, n);
  }
  j.A = MatrixX::Zero(na, na);
  j.Qa = MatrixX::Zero(na, na);
  j.Z0 = MatrixX::Zero(na, na);
  j.A.bottomRightCorner(n, n) = f.F;
  j.Qa.bottomRightCorner(n, n) = f.Q_truth;
  j.Z0.bottomRightCorner(n, n) = f.P0_error;
  for (Eigen::Index a = 0; a < nj; ++a) {
    const Eigen::Index ja = j.J[static_cast<std::size_t>(a)];
    for (Eigen::Index b = 0; b < nj; ++b) {
      const Eigen::Index jb = j.J[static_cast<std::size_t>(b)];
      j.A(a, b) = Ft(ja, jb);
      j.Qa(a, b) = f.Q_truth(ja, jb);
      j.Z0(a, b) = f.P0_truth(ja, jb);
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      j.A(nj + i, a) = Ft(i, ja) - f.F(i, ja);
      j.Qa(a, nj + i) = j.Qa(nj + i, a) = f.Q_truth(ja, i);
      j.Z0(a, nj + i) = j.Z0(nj + i, a) = f.P0_truth_error(ja, i);
    }
  }
  if (nj > 0) {
    const Eigen::SelfAdjointEigenSolver<MatrixX> eig(j.Z0, Eigen::EigenvaluesOnly);
    CMKF_ENSURE(eig.eigenvalues().minCoeff() >= -1e-12 * (1.0 + j.Z0.cwiseAbs().maxCoeff()),
                "the joint covariance of the initial truth states and error is not PSD");
  }
  return j;
}

// A window's running sums: E sum q, Var sum q, and the cross-step accumulator S.
struct WindowAccumulator {
  double mean = 0.0;
  std::int64_t count = 0;
  MatrixX S;
};

// The quadratic-form matrices B of one step, computed only when a request needs them.
struct StepForms {
  const MatrixX* nis = nullptr;  // null at a step without a measurement
  MatrixX nees;
  MatrixX post;                   // L with e^+ = L x (n x d)
  Eigen::VectorXd post_variance;  // the filter's reported P^+_ii
  MatrixX component;              // the last component form built
};

}  // namespace

std::vector<int> truth_states_entering(const MatrixX& F_truth, const MatrixX& F_filter) {
  const Eigen::Index n = F_filter.rows();
  CMKF_ENSURE(F_filter.cols() == n && F_truth.rows() == n && F_truth.cols() == n,
              "F_truth ({} x {}) and F ({} x {}) must be square of one size", F_truth.rows(),
              F_truth.cols(), F_filter.rows(), F_filter.cols());
  std::vector<bool> in(static_cast<std::size_t>(n), false);
  std::vector<Eigen::Index> open;
  for (Eigen::Index j = 0; j < n; ++j)
    if ((F_truth.col(j) - F_filter.col(j)).cwiseAbs().maxCoeff() > 0.0) {
      in[static_cast<std::size_t>(j)] = true;
      open.push_back(j);
    }
  while (!open.empty()) {  // x_J,k+1 = F_t,JJ x_J,k needs every state a row of J reads
    const Eigen::Index i = open.back();
    open.pop_back();
    for (Eigen::Index j = 0; j < n; ++j)
      if (!in[static_cast<std::size_t>(j)] && F_truth(i, j) != 0.0) {
        in[static_cast<std::size_t>(j)] = true;
        open.push_back(j);
      }
  }
  std::vector<int> J;
  for (Eigen::Index j = 0; j < n; ++j)
    if (in[static_cast<std::size_t>(j)]) J.push_back(static_cast<int>(j));
  return J;
}

MismatchMoments mismatch_moments(const MismatchedFilter& f,
                                 std::span<const QuadraticWindow> windows,
                                 std::span<const QuadraticStep> steps, std::int64_t white_start,
                                 int lags) {
  validate(f);
  CMKF_ENSURE(lags >= 0, "lags must be >= 0, got {}", lags);
  const Eigen::Index n = f.F.rows(), m = f.H.rows();
  const JointModel jm = joint_model(f);
  const auto nj = static_cast<Eigen::Index>(jm.J.size()), na = nj + n, d = na + m;
  for (const auto& w : windows)
    CMKF_ENSURE(w.what != Quadratic::NeesComponent || (w.component >= 0 && w.component < n),
                "state component {} is not in [0, {})", w.component, n);

  const MatrixX I = MatrixX::Identity(n, n);
  MatrixX Pf = f.P0_filter;  // the filter's posterior covariance
  MatrixX Za = jm.Z0;        // the actual covariance of [x_J; e^+]
  MatrixX Phi = MatrixX::Zero(d, d);
  Phi.topLeftCorner(na, na) = jm.A;  // step 0 has no update: the initial state comes from it
  // [x_J; e^+] = M z: the identity on x_J and the gain's closed loop on [e^-; v].
  MatrixX M = MatrixX::Zero(na, d);
  M.topLeftCorner(nj, nj).setIdentity();
  MatrixX Pi = MatrixX::Zero(d, d);
  Pi.bottomRightCorner(m, m) = f.R_truth;

  std::vector<WindowAccumulator> acc(windows.size());
  struct Contribution {
    std::size_t window;
    MatrixX B, BP;
  };
  std::vector<Contribution> active;
  MatrixX cross = MatrixX::Zero(static_cast<Eigen::Index>(windows.size()),
                                static_cast<Eigen::Index>(windows.size()));
  for (auto& a : acc) a.S = MatrixX::Zero(d, d);
  MismatchMoments out;
  out.steps.resize(steps.size());
  WhitenessMoments& wm = out.whiteness;
  wm.mean = MatrixX::Zero(m, lags);
  wm.variance = MatrixX::Zero(m, lags);
  Eigen::VectorXd white_den = Eigen::VectorXd::Zero(m);
  MatrixX white_num = MatrixX::Zero(m, lags);
  std::deque<MatrixX> ring;  // Phi_{now<-s} Pi_s C_s^T of the last `lags` measured steps s
  MatrixX last_C, last_Pi, last_Phi_measured;

  MatrixX Hv = MatrixX::Zero(m, d);  // nu = [0 H I] z
  Hv.middleCols(nj, n) = f.H;
  Hv.rightCols(m).setIdentity();
  StepForms forms;
  MatrixX nis_form;
  for (std::int64_t k = 1; k <= f.steps; ++k) {
    const double t = static_cast<double>(k) * f.dt;
    // Propagate: x_k = Phi_{k-1} x_{k-1} + noise, and the accumulators with it.
    for (auto& a : acc)  // (kept beyond its window: later windows' cross terms need it)
      if (a.count > 0) a.S = Phi * a.S * Phi.transpose();
    for (auto& g : ring) g = Phi * g;
    const MatrixX Pf_prior = f.F * Pf * f.F.transpose() + f.Q_filter;
    Pi.topLeftCorner(na, na) = jm.A * Za * jm.A.transpose() + jm.Qa;

    const bool measured = k % f.measure_every == 0;
    bool white_step = false;
    forms.post = MatrixX::Zero(n, d);
    if (measured) {
      const MatrixX S = f.H * Pf_prior * f.H.transpose() + f.R_filter;
      const Eigen::LLT<MatrixX> llt(S);
      CMKF_ENSURE(llt.info() == Eigen::Success,
                  "the filter's S is not positive definite at step {}", k);
      const MatrixX K = llt.solve(f.H * Pf_prior).transpose();  // P H^T S^-1
      const MatrixX IKH = I - K * f.H;
      Pf = IKH * Pf_prior * IKH.transpose() + K * f.R_filter * K.transpose();  // Joseph form
      forms.post.middleCols(nj, n) = IKH;
      forms.post.rightCols(m) = -K;
      nis_form = Hv.transpose() * llt.solve(Hv);
      forms.nis = &nis_form;
      if (k > white_start && lags > 0) {
        // w = L^-1 nu: C = L^-1 [H I].
        const MatrixX C = llt.matrixL().solve(Hv);
        white_den += (C * Pi * C.transpose()).diagonal();
        for (std::size_t l = 0; l < ring.size(); ++l)
          white_num.col(static_cast<Eigen::Index>(l)) += (C * ring[l]).diagonal();
        ring.push_front(Pi * C.transpose());
        if (ring.size() > static_cast<std::size_t>(lags)) ring.pop_back();
        ++wm.count;
        last_C = C;
        last_Pi = Pi;
        white_step = true;
      }
    } else {
      Pf = Pf_prior;
      forms.post.middleCols(nj, n) = I;
      forms.nis = nullptr;
    }
    M.bottomRows(n) = forms.post;
    Phi.topRows(na) = jm.A * M;
    if (white_step) last_Phi_measured = Phi;
    Pf = 0.5 * (Pf + Pf.transpose());
    forms.post_variance = Pf.diagonal();
    const Eigen::LDLT<MatrixX> ldlt(Pf);
    CMKF_ENSURE(ldlt.info() == Eigen::Success && ldlt.isPositive(),
                "the filter's covariance is not positive definite at step {}", k);
    bool nees_ready = false;
    const auto form = [&](Quadratic what, int component) -> const MatrixX* {
      if (what == Quadratic::Nis) return forms.nis;
      if (what == Quadratic::NeesComponent) {
        forms.component = forms.post.row(component).transpose() * forms.post.row(component) /
                          forms.post_variance(component);
        return &forms.component;
      }
      if (!nees_ready) {
        forms.nees = forms.post.transpose() * ldlt.solve(forms.post);
        nees_ready = true;
      }
      return &forms.nees;
    };

    // The windows this step contributes to, with their forms B and B Pi.
    active.clear();
    for (std::size_t w = 0; w < windows.size(); ++w) {
      const QuadraticWindow& q = windows[w];
      if (!(t > q.start + 1e-9 * f.dt && t <= q.end + 1e-9 * f.dt)) continue;
      const MatrixX* B = form(q.what, q.component);
      if (B == nullptr) continue;  // no innovation at this step
      active.push_back({w, *B, *B * Pi});
    }
    // Cov(sum_a, sum_b) = E(a, b) + D(a, b) + D(b, a): E the same-step terms, D(a, b) the terms
    // of a at this step with b at earlier steps (through b's accumulator).
    for (std::size_t i = 0; i < active.size(); ++i) {
      const Contribution& ca = active[i];
      for (std::size_t b = 0; b < acc.size(); ++b)
        if (acc[b].count > 0) {
          const double d_ab = 2.0 * ca.B.cwiseProduct(acc[b].S).sum();  // 2 tr(A S^b)
          cross(ca.window, b) += d_ab;
          cross(b, ca.window) += d_ab;
        }
      for (std::size_t j = 0; j < active.size(); ++j)
        cross(ca.window, active[j].window) += 2.0 * (ca.BP * active[j].BP).trace();
    }
    for (const Contribution& c : active) {
      WindowAccumulator& a = acc[c.window];
      a.mean += c.BP.trace();
      a.S += Pi * c.BP;
      ++a.count;
    }
    for (std::size_t s = 0; s < steps.size(); ++s) {
      if (steps[s].step != k) continue;
      const MatrixX* B = form(steps[s].what, 0);
      CMKF_ENSURE(B != nullptr, "the NIS is requested at step {}, which has no measurement", k);
      const MatrixX BP = *B * Pi;
      out.steps[s].mean = BP.trace();
      out.steps[s].sum_sq = (BP * BP).trace();
    }
    Za = M * Pi * M.transpose();
    Za = 0.5 * (Za + Za.transpose());
  }

  out.windows.resize(windows.size());
  out.window_covariance = cross;
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const auto c = static_cast<double>(acc[w].count);
    out.windows[w].count = acc[w].count;
    if (acc[w].count == 0) continue;
    out.windows[w].mean = acc[w].mean / c;
    out.window_covariance.row(static_cast<Eigen::Index>(w)) /= c;
    out.window_covariance.col(static_cast<Eigen::Index>(w)) /= c;
  }
  for (std::size_t w = 0; w < windows.size(); ++w) {
    const auto i = static_cast<Eigen::Index>(w);
    out.window_covariance(i, i) = std::max(0.0, out.window_covariance(i, i));
    out.windows[w].variance = out.window_covariance(i, i);
  }

  if (wm.count > 0 && lags > 0) {
    for (int l = 0; l < lags; ++l) wm.mean.col(l) = white_num.col(l).cwiseQuotient(white_den);
    // Bartlett: Var r(L) ~ (1/T) sum_v [rho_v^2 + rho_{v+L} rho_{v-L} - 4 rho_L rho_v rho_{v-L}
    // + 2 rho_v^2 rho_L^2], with the steady-state autocorrelation of the last measured step
    // propagated over whole measurement periods.
    MatrixX Phi_unmeasured = MatrixX::Zero(d, d);
    Phi_unmeasured.topLeftCorner(na, na) = jm.A;
    MatrixX period = last_Phi_measured;
    for (int i = 1; i < f.measure_every; ++i) period = Phi_unmeasured * period;
    const std::int64_t V = std::min<std::int64_t>(wm.count, kMaxBartlettLags);
    const auto span = static_cast<Eigen::Index>(V + lags + 1);
    MatrixX rho(m, span);
    const Eigen::VectorXd g0 = (last_C * last_Pi * last_C.transpose()).diagonal();
    MatrixX G = last_Pi * last_C.transpose();
    rho.col(0).setOnes();
    for (Eigen::Index v = 1; v < span; ++v) {
      G = period * G;
      rho.col(v) = (last_C * G).diagonal().cwiseQuotient(g0);
    }
    const auto at = [&](Eigen::Index c, std::int64_t v) {
      const std::int64_t a = v < 0 ? -v : v;
      return a < span ? rho(c, static_cast<Eigen::Index>(a)) : 0.0;
    };
    for (Eigen::Index c = 0; c < m; ++c)
      for (int L = 1; L <= lags; ++L) {
        const double rL = at(c, L);
        double sum = 0.0;
        for (std::int64_t v = -V; v <= V; ++v) {
          const double rv = at(c, v);
          sum += rv * rv + at(c, v + L) * at(c, v - L) - 4.0 * rL * rv * at(c, v - L) +
                 2.0 * rv * rv * rL * rL;
        }
        wm.variance(c, L - 1) = std::max(0.0, sum) / static_cast<double>(wm.count);
      }
  }
  return out;
}

}  // namespace cmkf::verification
