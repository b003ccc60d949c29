#pragma once
/// @file pseudo_state_residual.hpp
/// The on-line residual Z_k of covariance matching, on its own so that estimators other than
/// the seed's (the multi-lag "gls") form exactly the same sequence:
///
///     xbar_{k-l+1} = O_l^+ (Y_k - Gu U_k),   Z_k = xbar_{k-l+1} - F xbar_{k-l} - B u_{k-l}
///
/// with the conventions of moving_average.hpp (oldest-first stacking; docs/math.md, "The
/// pseudo-state and the MA form of Z_k"). The first Z is formed once the window and one step are
/// filled (z_0 .. z_l, u_0 .. u_{l-1}), as in CovarianceMatchingEstimator; a property test checks
/// that both give the same Z_k. O(l (n m + n u) + n^2) work per step.
#include <vector>

#include "cmkf/lti_model.hpp"
#include "cmkf/moving_average.hpp"
#include "cmkf/noise_estimator.hpp"

namespace cmkf {

template <int N, int M, int U>
class PseudoStateResidual {
 public:
  using Model = LtiModel<N, M, U>;

  PseudoStateResidual(const Model& model, const MovingAverageForm& ma)
      : F_(model.F()), B_(model.B()), window_(ma.window), m_(model.measurements()),
        u_dim_(model.inputs()) {
    const int l = ma.window;
    for (int j = 0; j < l; ++j) Pz_.emplace_back(ma.pseudo_inverse.middleCols(j * m_, m_));
    // W_i = sum_j P_j Gu_(j,i): the input correction of the pseudo-state, per past input.
    for (int i = 0; i + 1 < l; ++i)
      Wu_.emplace_back(ma.pseudo_inverse * ma.input_map.middleCols(i * u_dim_, u_dim_));
    z_.assign(static_cast<std::size_t>(l), Vector<M>::Zero(m_));
    u_.assign(static_cast<std::size_t>(l), Vector<U>::Zero(u_dim_));
    xbar_prev_ = Vector<N>::Zero(model.states());
    Z_ = Vector<N>::Zero(model.states());
  }

  /// z_0. Returns whether a new Z was formed (never, for l >= 1).
  bool start(const Vector<M>& z0) {
    CMKF_ENSURE(fixes_ == 0, "start() called twice");
    push_fix(z0);
    return advance();
  }
  /// u_{k-1}, z_k. Returns whether a new Z_k was formed (then residual() is it).
  bool update(const Vector<U>& u_prev, const Vector<M>& z) {
    CMKF_ENSURE(fixes_ > 0, "update() before start()");
    detail::ensure_input(u_prev, u_dim_);
    u_[static_cast<std::size_t>(inputs_ % window_)] = u_prev;
    ++inputs_;
    push_fix(z);
    return advance();
  }
  const Vector<N>& residual() const { return Z_; }

 private:
  void push_fix(const Vector<M>& z) {
    detail::ensure_fix(z, m_);
    z_[static_cast<std::size_t>(fixes_ % window_)] = z;
    ++fixes_;
  }
  // fix(j) is z_{k-l+1+j} for the newest k (j = 0 oldest); input(i) is u_{k-l+i}.
  const Vector<M>& fix(int j) const {
    return z_[static_cast<std::size_t>((fixes_ - window_ + j) % window_)];
  }
  const Vector<U>& input(int i) const {
    return u_[static_cast<std::size_t>((inputs_ - window_ + i) % window_)];
  }
  bool advance() {
    const int l = window_;
    if (fixes_ < l) return false;
    Vector<N> xbar = Vector<N>::Zero(F_.rows());
    for (int j = 0; j < l; ++j) xbar.noalias() += Pz_[static_cast<std::size_t>(j)] * fix(j);
    for (int i = 0; i + 1 < l; ++i)
      xbar.noalias() -= Wu_[static_cast<std::size_t>(i)] * input(i + 1);
    const bool formed = fixes_ > l;
    if (formed) {
      Z_ = xbar;
      Z_.noalias() -= F_ * xbar_prev_;
      Z_.noalias() -= B_ * input(0);
    }
    xbar_prev_ = xbar;
    return formed;
  }

  Transition<N> F_;
  InputMatrix<N, U> B_;
  int window_, m_, u_dim_;
  std::vector<Matrix<N, M>> Pz_;
  std::vector<Matrix<N, U>> Wu_;
  std::vector<Vector<M>> z_;
  std::vector<Vector<U>> u_;
  std::int64_t fixes_ = 0, inputs_ = 0;
  Vector<N> xbar_prev_, Z_;
};

}  // namespace cmkf
