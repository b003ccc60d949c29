#include "cmkf/observability.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <limits>

#include "cmkf/error.hpp"

namespace cmkf {
namespace {

int qr_rank(const MatrixX& O, double tolerance) {
  Eigen::ColPivHouseholderQR<MatrixX> qr(O);
  qr.setThreshold(tolerance);
  return static_cast<int>(qr.rank());
}

}  // namespace

ObservabilityReport analyze_observability(const MatrixX& F, const MatrixX& H,
                                          const ObservabilityOptions& options) {
  CMKF_ENSURE(F.rows() == F.cols() && F.rows() > 0, "F must be square, got {}x{}", F.rows(),
              F.cols());
  CMKF_ENSURE(H.cols() == F.rows() && H.rows() > 0, "H must be m x {}, got {}x{}", F.rows(),
              H.rows(), H.cols());
  CMKF_ENSURE(F.allFinite() && H.allFinite(), "F and H must be finite");
  CMKF_ENSURE(options.rank_tolerance > 0.0 && options.rank_tolerance < 1.0,
              "rank tolerance must be in (0, 1), got {}", options.rank_tolerance);
  const auto n = F.rows();
  const auto m = H.rows();
  ObservabilityReport r;
  r.states = static_cast<int>(n);
  MatrixX O(0, n);
  MatrixX HFj = H;
  for (int l = 1; l <= n; ++l) {
    O.conservativeResize(l * m, n);
    O.bottomRows(m) = HFj;
    HFj = HFj * F;
    r.rank = qr_rank(O, options.rank_tolerance);
    r.index = l;
    if (r.rank == n) break;
  }
  r.O = O;
  r.observable = (r.rank == n);
  r.unobservable_directions = static_cast<int>(n) - r.rank;
  const Eigen::JacobiSVD<MatrixX> svd(O);
  const auto& sv = svd.singularValues();
  r.condition_number =
      r.observable ? sv(0) / sv(sv.size() - 1) : std::numeric_limits<double>::infinity();
  if (r.observable) {
    r.message = fmt::format("observable: index l = {}, rank {} of {}, cond(O_l) = {:.4g}", r.index,
                            r.rank, n, r.condition_number);
  } else {
    r.message = fmt::format(
        "model is not observable: rank(O_{}) = {} of {} states, {} unobservable direction{} "
        "(rank tolerance {:.1e})",
        n, r.rank, n, r.unobservable_directions, r.unobservable_directions == 1 ? "" : "s",
        options.rank_tolerance);
  }
  return r;
}

const ObservabilityReport& ensure_observable(const ObservabilityReport& report) {
  if (!report.observable) throw Error(report.message);
  return report;
}

}  // namespace cmkf
