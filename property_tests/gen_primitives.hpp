#pragma once
/// @file gen_primitives.hpp
/// Property-suite generators, part 1 (generators.hpp includes all parts): showValue for
/// the library's types and Eigen matrices, uniform integers and doubles that ignore
/// RapidCheck's size and shrink towards simple values, orthogonal / conditioned / SPD / PSD
/// matrices with a condition-number bound, and the reference numerics (SVD condition number,
/// O_t) that the later generators state their bounds with.
#include <rapidcheck.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "cmkf/covariance_matching.hpp"
#include "cmkf/least_squares.hpp"
#include "cmkf/lti_model.hpp"
#include "cmkf/random.hpp"
#include "cmkf/seed_model.hpp"


namespace cmkf {
/// Found by argument-dependent lookup (StreamKey lives in cmkf).
inline void showValue(const StreamKey& k, std::ostream& os) {
  os << "StreamKey{seed = " << k.seed << ", run = " << k.run << ", stream = " << k.stream << "}";
}
inline void showValue(LeastSquaresBackend b, std::ostream& os) {
  os << (b == LeastSquaresBackend::Dense      ? "Dense"
         : b == LeastSquaresBackend::SparseQR ? "SparseQR"
                                              : "Automatic");
}
inline void showValue(Admissibility a, std::ostream& os) {
  os << (a == Admissibility::PositiveParameters ? "PositiveParameters" : "PsdCovariance");
}
}  // namespace cmkf

namespace cmkf::property {

// =============================================================================================
// Printing (used by every showValue below and by the assertion helpers)
// =============================================================================================

/// A matrix at full precision (17 significant digits: every double round-trips), one row a line.
inline std::string format_matrix(const MatrixX& m) {
  std::ostringstream os;
  os << m.rows() << "x" << m.cols();
  if (m.size() == 0) return os.str();
  os << " [\n";
  os << std::setprecision(17);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    os << "  ";
    for (Eigen::Index j = 0; j < m.cols(); ++j) os << (j ? ", " : "") << m(i, j);
    os << (i + 1 < m.rows() ? ";\n" : "\n");
  }
  os << "]";
  return os.str();
}

}  // namespace cmkf::property

namespace Eigen {
/// Matrices and vectors a property draws directly (`*matrix_entries(...)`, `*orthogonal(n)`)
/// print in a counterexample at full precision, like the generated structs (found by
/// argument-dependent lookup; without it RapidCheck would use Eigen's 6-digit operator<<).
template <typename Scalar, int Rows, int Cols, int Options, int MaxRows, int MaxCols>
void showValue(const Matrix<Scalar, Rows, Cols, Options, MaxRows, MaxCols>& m, std::ostream& os) {
  os << cmkf::property::format_matrix(m.template cast<double>());
}
}  // namespace Eigen

namespace cmkf::property {

inline std::string format_ints(const std::vector<int>& v) {
  std::ostringstream os;
  os << "(";
  for (std::size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
  os << ")";
  return os.str();
}

// =============================================================================================
// Primitives
// =============================================================================================

/// RapidCheck scales integer ranges by its size parameter; size 100 is the nominal full range.
inline constexpr int kFullSize = 100;

/// Integer uniform on [lo, hi] at any case number; shrinks towards lo.
inline rc::Gen<int> uniform_int(int lo, int hi) {
  return rc::gen::resize(kFullSize, rc::gen::inRange(lo, hi + 1));
}

/// Resolution of the generated doubles: 2^-32 of their range. Coarse enough that shrinking
/// reaches short decimal values, fine enough that no property depends on the grid.
inline constexpr std::int64_t kGrid = std::int64_t{1} << 32;

/// Uniform on [0, 1]; shrinks towards 0.
inline rc::Gen<double> unit_double() {
  return rc::gen::map(
      rc::gen::resize(kFullSize, rc::gen::inRange<std::int64_t>(0, kGrid + 1)),
      [](std::int64_t k) { return static_cast<double>(k) / static_cast<double>(kGrid); });
}

/// Uniform on [-1, 1]; shrinks towards 0 (zig-zag map of a non-negative integer).
inline rc::Gen<double> signed_unit() {
  return rc::gen::map(rc::gen::resize(kFullSize, rc::gen::inRange<std::int64_t>(0, 2 * kGrid + 1)),
                      [](std::int64_t k) {
                        const std::int64_t v = (k % 2 == 0) ? k / 2 : -(k + 1) / 2;
                        return static_cast<double>(v) / static_cast<double>(kGrid);
                      });
}

/// Uniform on [lo, hi]; shrinks towards lo.
inline rc::Gen<double> uniform_double(double lo, double hi) {
  return rc::gen::map(unit_double(), [lo, hi](double u) { return lo + (hi - lo) * u; });
}

/// Log-uniform on [lo, hi] (lo > 0): every decade equally likely; shrinks towards lo.
inline rc::Gen<double> log_uniform(double lo, double hi) {
  return rc::gen::map(unit_double(),
                      [lo, hi](double u) { return u >= 1.0 ? hi : lo * std::pow(hi / lo, u); });
}

/// A 64-bit seed for the project's counter-based streams (shrinks towards 0).
inline rc::Gen<std::uint64_t> stream_seed() {
  return rc::gen::resize(
      kFullSize, rc::gen::inRange<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max()));
}

/// A key of the project's random streams, every component over its whole range.
inline rc::Gen<StreamKey> stream_key() {
  return rc::gen::exec([] {
    StreamKey k;
    k.seed = *stream_seed();
    k.run = *stream_seed();
    k.stream = *stream_seed();
    return k;
  });
}

/// rows x cols, entries uniform on [-1, 1]; shrinks towards the zero matrix.
inline rc::Gen<MatrixX> matrix_entries(int rows, int cols) {
  return rc::gen::map(
      rc::gen::container<std::vector<double>>(static_cast<std::size_t>(rows * cols), signed_unit()),
      [rows, cols](const std::vector<double>& v) {
        return MatrixX(Eigen::Map<const MatrixX>(v.data(), rows, cols));
      });
}

/// An n x n orthogonal matrix: the Q factor of a random matrix (a product of Householder
/// reflections, orthogonal to rounding whatever the input). One case in ten is the identity,
/// and shrinking goes to the identity in one step rather than entry by entry: an n^2-entry
/// matrix that shrinks element-wise makes shrinking of a filter case take minutes, and a
/// rotated counterexample is no easier to read than the original one.
inline rc::Gen<MatrixX> orthogonal(int n) {
  return rc::gen::exec([n] {
    if (*uniform_int(0, 9) == 0) return MatrixX(MatrixX::Identity(n, n));
    const MatrixX g = *rc::gen::noShrink(matrix_entries(n, n));
    const Eigen::HouseholderQR<MatrixX> qr(g);
    return MatrixX(qr.householderQ() * MatrixX::Identity(n, n));
  });
}

/// Square matrix M = U diag(s) V^T with s in [1, condition], extremes attained, so that the
/// 2-norm condition number is `condition` (to rounding), and its inverse built the same way.
struct ConditionedMatrix {
  MatrixX M;
  MatrixX inverse;
  double condition = 1.0;
};

inline void showValue(const ConditionedMatrix& c, std::ostream& os) {
  os << "ConditionedMatrix{cond = " << c.condition << ", M = " << format_matrix(c.M) << "}";
}

inline rc::Gen<ConditionedMatrix> conditioned_matrix(int n, double max_condition) {
  return rc::gen::exec([n, max_condition] {
    const MatrixX U = *orthogonal(n);
    const MatrixX V = *orthogonal(n);
    const double cond = n == 1 ? 1.0 : *log_uniform(1.0, max_condition);
    VectorX s(n);
    for (int i = 0; i < n; ++i) s(i) = std::pow(cond, *unit_double());
    s(0) = 1.0;
    s(n - 1) = cond;
    ConditionedMatrix c;
    c.M = U * s.asDiagonal() * V.transpose();
    c.inverse = V * s.cwiseInverse().asDiagonal() * U.transpose();
    c.condition = cond;
    return c;
  });
}

/// Symmetric PSD matrix U diag(lambda) U^T of a given rank: the non-zero eigenvalues lie in
/// [scale / condition, scale] with both extremes attained (condition bounds the ratio of the
/// non-zero eigenvalues), the others are exactly zero. Exactly symmetric.
struct PsdMatrix {
  MatrixX M;
  VectorX eigenvalues;  ///< as constructed, in U's column order
  int rank = 0;
  double condition = 1.0;  ///< ratio of largest to smallest non-zero eigenvalue
  double scale = 1.0;      ///< largest eigenvalue
};

inline void showValue(const PsdMatrix& p, std::ostream& os) {
  os << "PsdMatrix{rank = " << p.rank << ", cond = " << p.condition << ", scale = " << p.scale
     << ", M = " << format_matrix(p.M) << "}";
}

inline PsdMatrix make_psd(const MatrixX& U, VectorX lambda, int rank, double condition,
                          double scale) {
  PsdMatrix p;
  MatrixX m = U * lambda.asDiagonal() * U.transpose();
  p.M = 0.5 * (m + m.transpose());
  p.eigenvalues = std::move(lambda);
  p.rank = rank;
  p.condition = condition;
  p.scale = scale;
  return p;
}

/// PSD n x n of rank `rank` (0..n); scale log-uniform on [scale_lo, scale_hi].
inline rc::Gen<PsdMatrix> psd_matrix(int n, int rank, double max_condition, double scale_lo,
                                     double scale_hi) {
  return rc::gen::exec([=] {
    const MatrixX U = *orthogonal(n);
    const double scale = *log_uniform(scale_lo, scale_hi);
    const double cond = rank <= 1 ? 1.0 : *log_uniform(1.0, max_condition);
    VectorX lambda = VectorX::Zero(n);
    for (int i = 0; i < rank; ++i) lambda(i) = scale / std::pow(cond, *unit_double());
    if (rank >= 1) lambda(0) = scale;
    if (rank >= 2) lambda(rank - 1) = scale / cond;
    return make_psd(U, lambda, rank, cond, scale);
  });
}

/// Symmetric positive definite n x n with condition number in [1, max_condition].
inline rc::Gen<PsdMatrix> spd_matrix(int n, double max_condition, double scale_lo,
                                     double scale_hi) {
  return psd_matrix(n, n, max_condition, scale_lo, scale_hi);
}

// =============================================================================================
// Reference numerics (the bounds some generators state, and the properties' references)
// =============================================================================================

inline constexpr double kEps = std::numeric_limits<double>::epsilon();
inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// Singular values, largest first (JacobiSVD: the accurate reference).
inline VectorX singular_values(const MatrixX& a) {
  if (a.size() == 0) return VectorX();
  return Eigen::JacobiSVD<MatrixX>(a).singularValues();
}

/// 2-norm.
inline double norm2(const MatrixX& a) {
  const VectorX s = singular_values(a);
  return s.size() ? s(0) : 0.0;
}

/// sigma_max / sigma_min over min(rows, cols) singular values (inf if one is zero).
inline double condition_number(const MatrixX& a) {
  const VectorX s = singular_values(a);
  if (s.size() == 0) return 1.0;
  const double smin = s(s.size() - 1);
  return smin > 0.0 ? s(0) / smin : kInf;
}

/// O_t = [H; HF; ...; HF^(t-1)] formed directly (the reference for the library's O).
inline MatrixX observability_matrix(const MatrixX& F, const MatrixX& H, int t) {
  MatrixX O(t * H.rows(), F.cols());
  MatrixX blk = H;
  for (int j = 0; j < t; ++j) {
    O.middleRows(j * H.rows(), H.rows()) = blk;
    blk = blk * F;
  }
  return O;
}

}  // namespace cmkf::property
