#include "cmkf/sized_kalman_filter.hpp"

#include <array>

#include "sized_kalman_core.hpp"

namespace cmkf {

namespace {

template <int N>
bool whiten_at(const VectorX& e, const MatrixX& P, VectorX& y) {
  detail::SmallCholesky<N> llt;
  if (!llt.compute(Eigen::Map<const Covariance<N>>(P.data()))) return false;
  Vector<N> w = e;
  detail::forward_substitute(llt.L(), llt.inv_diag(), w);
  y = w;
  return true;
}

template <int... Ns>
constexpr auto whiten_table(std::integer_sequence<int, Ns...>) {
  return std::array<bool (*)(const VectorX&, const MatrixX&, VectorX&), sizeof...(Ns)>{
      &whiten_at<Ns + 1>...};
}
constexpr auto kWhiten = whiten_table(std::make_integer_sequence<int, kSizedMaxWhiten>{});

const std::vector<detail::SizedKalmanEntry>& table() {
  static const std::vector<detail::SizedKalmanEntry> t = [] {
    std::vector<detail::SizedKalmanEntry> all;
#if CMKF_SIZED_KALMAN
    for (auto band : {detail::sized_kalman_band_small, detail::sized_kalman_band_medium,
                      detail::sized_kalman_band_large})
      for (auto& e : band()) all.push_back(e);
#endif
    // Built without the table (CMake option CMKF_SIZED_KALMAN=OFF, docs/build.md): every
    // size runs with dynamic types.
    return all;
  }();
  return t;
}

}  // namespace

const std::vector<std::pair<int, int>>& sized_kalman_sizes() {
  static const std::vector<std::pair<int, int>> sizes = [] {
    std::vector<std::pair<int, int>> v;
    for (const auto& e : table()) v.emplace_back(e.states, e.measurements);
    return v;
  }();
  return sizes;
}

bool sized_whiten(const VectorX& e, const MatrixX& P, VectorX& y) {
  CMKF_ENSURE(P.rows() == e.size() && P.cols() == e.size(), "P must be {}x{}, got {}x{}",
              e.size(), e.size(), P.rows(), P.cols());
  const auto n = e.size();
  if (n >= 1 && n <= kSizedMaxWhiten) return kWhiten[static_cast<std::size_t>(n - 1)](e, P, y);
  if (!P.allFinite()) return false;  // as SmallCholesky: a NaN matrix is not positive definite
  const Eigen::LLT<MatrixX> llt(P);
  if (llt.info() != Eigen::Success) return false;
  y = llt.matrixL().solve(e);
  return true;
}

SizedKalmanFilter::SizedKalmanFilter(const DynamicModel& model, const VectorX& x0,
                                     const MatrixX& P0, const KalmanFilterOptions& options) {
  for (const auto& e : table()) {
    if (e.states == model.states() && e.measurements == model.measurements()) {
      core_ = e.make(model, options);
      break;
    }
  }
  if (!core_) core_ = detail::make_sized_core<Dynamic, Dynamic>(model, options);
  core_->reset(x0, P0);
}

}  // namespace cmkf
