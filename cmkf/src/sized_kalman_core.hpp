#pragma once
// Internal: the fixed-size implementations behind SizedKalmanFilter and the pieces of its
// size table. Each sized_kalman_*.cpp instantiates a band of state counts (to spread the
// compile time over translation units); sized_kalman_filter.cpp joins the bands.
#include <array>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "cmkf/sized_kalman_filter.hpp"

namespace cmkf::detail {

template <int N, int M>
class SizedKalmanCoreAt final : public SizedKalmanCore {
  using Model = LtiModel<N, M, Dynamic>;

 public:
  SizedKalmanCoreAt(const DynamicModel& m, const KalmanFilterOptions& options)
      : model_(convert(m)), options_(options) {}

  std::unique_ptr<SizedKalmanCore> clone() const override {
    return std::make_unique<SizedKalmanCoreAt>(*this);
  }

  void reset(const VectorX& x0, const MatrixX& P0) override {
    const auto n = model_.states();
    CMKF_ENSURE(x0.size() == n && P0.rows() == n && P0.cols() == n,
                "the prior must have {} states, got x0 {} and P0 {}x{}", n, x0.size(), P0.rows(),
                P0.cols());
    kf_.emplace(model_, Vector<N>(x0), Covariance<N>(P0), options_);
    mirror_state();
    last.nu.setZero(model_.measurements());
    last.S.setZero(model_.measurements(), model_.measurements());
    last.nis = 0.0;
  }

  void predict(const VectorX& u, const MatrixX& Q) override {
    CMKF_ENSURE(u.size() == model_.inputs(), "input must have {} entries, got {}",
                model_.inputs(), u.size());
    CMKF_ENSURE(Q.rows() == model_.states() && Q.cols() == model_.states(),
                "Q must be {}x{}", model_.states(), model_.states());
    if constexpr (N == Dynamic) {
      kf_->predict(u, Q);
    } else {
      Q_ = Q;
      kf_->predict(u, Q_);
    }
    mirror_state();
  }

  void update(const VectorX& z) override {
    CMKF_ENSURE(z.size() == model_.measurements(), "measurement must have {} entries, got {}",
                model_.measurements(), z.size());
    Innovation<M> const* inn = nullptr;
    if constexpr (M == Dynamic) {
      inn = &kf_->update(z);
    } else {
      z_ = z;
      inn = &kf_->update(z_);
    }
    last.nu = inn->nu;
    last.S = inn->S;
    last.nis = inn->nis;
    mirror_state();
  }

  void update_rows(const VectorX& z, const MeasurementRows& rows) override {
    last = kf_->update_rows(z, rows);
    mirror_state();
  }

  bool fixed_size() const override { return N != Dynamic; }

 private:
  static Model convert(const DynamicModel& m) {
    std::vector<Covariance<N>> phi;
    phi.reserve(m.Phi().size());
    for (const auto& p : m.Phi()) phi.emplace_back(p);
    return Model(Transition<N>(m.F()), m.B(), MeasurementMatrix<M, N>(m.H()),
                 Covariance<N>(m.Q0()), std::move(phi), Covariance<M>(m.R()));
  }
  void mirror_state() {
    x = kf_->x();
    P = kf_->P();
  }

  Model model_;
  KalmanFilterOptions options_;
  std::optional<KalmanFilter<N, M, Dynamic>> kf_;
  Covariance<N> Q_;
  Vector<M> z_;
};

/// One row of the size table.
struct SizedKalmanEntry {
  int states;
  int measurements;
  std::unique_ptr<SizedKalmanCore> (*make)(const DynamicModel&, const KalmanFilterOptions&);
};

template <int N, int M>
std::unique_ptr<SizedKalmanCore> make_sized_core(const DynamicModel& m,
                                                 const KalmanFilterOptions& o) {
  return std::make_unique<SizedKalmanCoreAt<N, M>>(m, o);
}

/// Rows (N, 1) ... (N, kMaxMeasurements) for each N of the band.
inline constexpr int kSizedMaxMeasurements = 4;

template <int N, int... Ms>
void append_band_row(std::vector<SizedKalmanEntry>& table, std::integer_sequence<int, Ms...>) {
  (table.push_back({N, Ms + 1, &make_sized_core<N, Ms + 1>}), ...);
}

template <int... Ns>
std::vector<SizedKalmanEntry> sized_band() {
  std::vector<SizedKalmanEntry> table;
  (append_band_row<Ns>(table, std::make_integer_sequence<int, kSizedMaxMeasurements>{}), ...);
  return table;
}

// The bands (one per translation unit).
std::vector<SizedKalmanEntry> sized_kalman_band_small();   // 1-3 states
std::vector<SizedKalmanEntry> sized_kalman_band_medium();  // 4-6 states
std::vector<SizedKalmanEntry> sized_kalman_band_large();   // 7-9 states

}  // namespace cmkf::detail
