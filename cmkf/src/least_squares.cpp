#include "cmkf/least_squares.hpp"

#include <Eigen/QR>
#include <Eigen/SPQRSupport>
#include <Eigen/SparseCore>
#include <optional>

#include "cmkf/error.hpp"

namespace cmkf {

namespace {

LeastSquaresBackend resolve(const MatrixX& A, const LeastSquaresOptions& o) {
  if (o.backend != LeastSquaresBackend::Automatic) return o.backend;
  return A.cols() >= o.sparse_from_unknowns ? LeastSquaresBackend::SparseQR
                                            : LeastSquaresBackend::Dense;
}

void check_input(const MatrixX& A, const LeastSquaresOptions& o) {
  CMKF_ENSURE(A.rows() > 0 && A.cols() > 0, "least-squares design is empty ({}x{})", A.rows(),
              A.cols());
  CMKF_ENSURE(A.allFinite(), "least-squares design has a non-finite entry");
  // Fewer rows than unknowns is rank deficiency too: say so in the words of the rank check.
  CMKF_ENSURE(A.rows() >= A.cols(),
              "the parameters are not identifiable: the design matrix has fewer rows ({}) than "
              "unknowns ({}), rank at most {} of {} unknowns",
              A.rows(), A.cols(), A.rows(), A.cols());
  CMKF_ENSURE(o.rank_tolerance > 0.0 && o.rank_tolerance < 1.0,
              "rank tolerance must be in (0, 1), got {}", o.rank_tolerance);
}

}  // namespace

struct LinearLeastSquares::Impl {
  std::optional<Eigen::ColPivHouseholderQR<MatrixX>> dense;
  Eigen::SparseMatrix<double> sparse_A;
  std::optional<Eigen::SPQR<Eigen::SparseMatrix<double>>> sparse;

  int factor(const MatrixX& A, LeastSquaresBackend backend, double tol) {
    if (backend == LeastSquaresBackend::Dense) {
      dense.emplace(A.rows(), A.cols());
      dense->setThreshold(tol);
      dense->compute(A);
      return static_cast<int>(dense->rank());
    }
    sparse_A = A.sparseView();
    sparse_A.makeCompressed();
    sparse.emplace();
    // SPQR's threshold is absolute on column 2-norms: scale it by the largest column norm.
    sparse->setPivotThreshold(tol * A.colwise().norm().maxCoeff());
    sparse->compute(sparse_A);
    CMKF_ENSURE(sparse->info() == Eigen::Success, "SuiteSparseQR factorisation failed");
    return static_cast<int>(sparse->rank());
  }
};

LeastSquaresSummary LinearLeastSquares::analyze(const MatrixX& A,
                                                const LeastSquaresOptions& options) {
  check_input(A, options);
  Impl impl;
  LeastSquaresSummary s;
  s.backend = resolve(A, options);
  s.rows = static_cast<int>(A.rows());
  s.unknowns = static_cast<int>(A.cols());
  s.rank = impl.factor(A, s.backend, options.rank_tolerance);
  s.full_rank = s.rank == s.unknowns;
  s.message =
      s.full_rank
          ? fmt::format("design {}x{} has full column rank", s.rows, s.unknowns)
          : fmt::format(
                "the parameters are not identifiable: the design matrix has rank {} of "
                "{} unknowns ({} direction{} of the parameter space unobserved)",
                s.rank, s.unknowns, s.unknowns - s.rank, s.unknowns - s.rank == 1 ? "" : "s");
  return s;
}

LinearLeastSquares::LinearLeastSquares(const MatrixX& A, const LeastSquaresOptions& options)
    : impl_(std::make_unique<Impl>()) {
  check_input(A, options);
  summary_.backend = resolve(A, options);
  summary_.rows = static_cast<int>(A.rows());
  summary_.unknowns = static_cast<int>(A.cols());
  summary_.rank = impl_->factor(A, summary_.backend, options.rank_tolerance);
  summary_.full_rank = summary_.rank == summary_.unknowns;
  if (!summary_.full_rank) {
    throw Error(fmt::format(
        "the parameters are not identifiable: the design matrix has rank {} of {} unknowns",
        summary_.rank, summary_.unknowns));
  }
  summary_.message =
      fmt::format("design {}x{} has full column rank ({})", summary_.rows, summary_.unknowns,
                  summary_.backend == LeastSquaresBackend::Dense ? "dense QR" : "SuiteSparseQR");
}

LinearLeastSquares::~LinearLeastSquares() = default;
LinearLeastSquares::LinearLeastSquares(LinearLeastSquares&&) noexcept = default;
LinearLeastSquares& LinearLeastSquares::operator=(LinearLeastSquares&&) noexcept = default;

VectorX LinearLeastSquares::solve(const VectorX& b) const {
  CMKF_ENSURE(b.size() == summary_.rows, "right-hand side has {} entries, the design {} rows",
              b.size(), summary_.rows);
  if (impl_->dense) return impl_->dense->solve(b);
  VectorX x = impl_->sparse->solve(b);
  return x;
}

MatrixX LinearLeastSquares::pseudo_inverse() const {
  MatrixX pinv(summary_.unknowns, summary_.rows);
  VectorX e = VectorX::Zero(summary_.rows);
  for (int j = 0; j < summary_.rows; ++j) {
    e.setZero();
    e(j) = 1.0;
    pinv.col(j) = solve(e);
  }
  return pinv;
}

}  // namespace cmkf
