#pragma once
/// @file generators.hpp
/// Every generator of the property suite, in one place, so that later modules (campaign
/// parsers, estimators) draw from the same families:
///
///  - primitives: uniform integers and doubles that ignore RapidCheck's size (the suite wants
///    the whole range at every case count) and shrink towards simple values (0, the lower
///    bound, the identity matrix);
///  - matrices: orthogonal, well-conditioned with an exact condition number, SPD and PSD with a
///    condition-number bound;
///  - systems: observable LTI pairs (F, H) with a chosen observability index, built in a chain
///    (observability-index canonical) form and hidden by a random similarity and output
///    transform; pairs unobservable by construction with a known number of unobservable
///    directions; generic (F, H) pairs with no structure;
///  - noise models: random Q parameter bases, identifiable and deliberately not;
///  - text: valid and invalid CSV and TOML inputs of the CLI formats (issue 2), each with the
///    line a parser must name.
///
/// Every generated struct has a `showValue` overload, so a shrunk counterexample prints the
/// matrices it involves at full precision.
#include <rapidcheck.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "cmkf/lti_model.hpp"
#include "cmkf/random.hpp"

namespace cmkf {
/// Found by argument-dependent lookup (StreamKey lives in cmkf).
inline void showValue(const StreamKey& k, std::ostream& os) {
  os << "StreamKey{seed = " << k.seed << ", run = " << k.run << ", stream = " << k.stream << "}";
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
// LTI pairs (F, H)
// =============================================================================================

/// Bounds for the system generators.
struct SystemSpec {
  int min_states = 1;
  int max_states = 12;
  /// Observability index to construct; 0 draws it uniformly from the admissible 1..n.
  int index = 0;
  /// Bound on cond(T) of the similarity x = T x' that hides the canonical form.
  double max_transform_condition = 100.0;
  /// Bound on cond(S) of the output transform H = S H0 T.
  double max_output_condition = 10.0;
};

/// An observable pair built in chain form. State block i (a "chain" of length nu_i) holds
/// c_(i,0..nu_i-1); H0 row i measures c_(i,0); F0 shifts c_(i,k) <- c_(i,k+1) and the last row of
/// each chain is free but restricted to the states c_(j,k) with k < nu_i. Then the row space of
/// O_t is span{e_c(j,k) : k < min(t, nu_j)}, of dimension sum_j min(t, nu_j), so the
/// observability index is exactly max nu_i = `index` (proof by induction on t: a free row lies
/// in V_(nu_i) and e_c(j,k)^T F0 lies in V_(k+2)). O_l of the canonical pair contains an
/// identity (permuted), so sigma_min(O_l) >= 1; |F0|_inf <= 1 keeps powers bounded.
/// The pair returned is F = T^-1 F0 T, H = S H0 T.
struct ObservableSystem {
  int n = 0;
  int m = 0;
  int index = 0;            ///< constructed observability index l
  std::vector<int> chains;  ///< chain lengths nu_i (observability indices), max = index
  int rank_H = 0;           ///< number of independent rows of H (= number of chains)
  MatrixX F0, H0;           ///< canonical form
  ConditionedMatrix T;      ///< similarity
  ConditionedMatrix S;      ///< output transform
  MatrixX F, H;             ///< the system under test
};

inline void showValue(const ObservableSystem& s, std::ostream& os) {
  os << "ObservableSystem{n = " << s.n << ", m = " << s.m << ", index = " << s.index
     << ", chains = " << format_ints(s.chains) << ", rank_H = " << s.rank_H
     << ", cond(T) = " << s.T.condition << ", cond(S) = " << s.S.condition
     << ",\n F = " << format_matrix(s.F) << ",\n H = " << format_matrix(s.H)
     << ",\n F0 = " << format_matrix(s.F0) << ",\n H0 = " << format_matrix(s.H0)
     << ",\n T = " << format_matrix(s.T.M) << "}";
}

/// Builds F0 with its free rows; `free` supplies one value in [-1, 1] per call.
template <typename Free>
MatrixX chain_transition(const std::vector<int>& chains, int n, Free&& free) {
  std::vector<int> offset(chains.size(), 0);
  for (std::size_t i = 1; i < chains.size(); ++i) offset[i] = offset[i - 1] + chains[i - 1];
  MatrixX F0 = MatrixX::Zero(n, n);
  for (std::size_t i = 0; i < chains.size(); ++i) {
    for (int k = 0; k + 1 < chains[i]; ++k) F0(offset[i] + k, offset[i] + k + 1) = 1.0;
    const int last = offset[i] + chains[i] - 1;
    for (std::size_t j = 0; j < chains.size(); ++j)
      for (int k = 0; k < std::min(chains[i], chains[j]); ++k) F0(last, offset[j] + k) = free();
    // |F0|_inf <= 1: the shift rows have one unit entry, the free row is scaled to L1 <= 1.
    const double l1 = F0.row(last).cwiseAbs().sum();
    if (l1 > 1.0) F0.row(last) /= l1;
  }
  return F0;
}

inline rc::Gen<ObservableSystem> observable_system(const SystemSpec& spec = {}) {
  return rc::gen::exec([spec] {
    ObservableSystem s;
    const int lo = std::max(spec.min_states, std::max(spec.index, 1));
    s.n = *uniform_int(lo, std::max(lo, spec.max_states));
    const int n = s.n;
    s.index = spec.index > 0 ? spec.index : *uniform_int(1, n);
    const int l = s.index;
    // r chains of lengths in [1, l], one of length l, summing to n: ceil(n/l) <= r <= n-l+1.
    const int r = *uniform_int((n + l - 1) / l, n - l + 1);
    s.chains.assign(static_cast<std::size_t>(r), 1);
    s.chains[0] = l;
    for (int extra = n - l - (r - 1); extra > 0; --extra) {
      std::vector<int> open;
      for (int i = 1; i < r; ++i)
        if (s.chains[static_cast<std::size_t>(i)] < l) open.push_back(i);
      ++s.chains[static_cast<std::size_t>(*rc::gen::elementOf(open))];
    }
    s.rank_H = r;
    s.m = *uniform_int(r, n);
    s.F0 = chain_transition(s.chains, n, [] { return *signed_unit(); });
    // H0: one row per chain head, then m - r rows that are combinations of those.
    s.H0 = MatrixX::Zero(s.m, n);
    int off = 0;
    for (int i = 0; i < r; ++i) {
      s.H0(i, off) = 1.0;
      off += s.chains[static_cast<std::size_t>(i)];
    }
    if (s.m > r) {
      const MatrixX W = *matrix_entries(s.m - r, r);
      s.H0.bottomRows(s.m - r) = W * s.H0.topRows(r);
    }
    s.T = *conditioned_matrix(n, spec.max_transform_condition);
    s.S = *conditioned_matrix(s.m, spec.max_output_condition);
    s.F = s.T.inverse * s.F0 * s.T.M;
    s.H = s.S.M * s.H0 * s.T.M;
    return s;
  });
}

/// A pair with exactly `unobservable` unobservable directions: the Kalman decomposition
/// F0 = [F_o 0; F_uo F_u], H0 = [H_o 0] with (F_o, H_o) observable (so the unobservable
/// subspace is {x_o = 0}, of dimension d), optionally coupled (F_uo != 0), then F = T^-1 F0 T,
/// H = H0 T. With d = n the measurement matrix is zero.
struct UnobservableSystem {
  int n = 0;
  int m = 0;
  int unobservable = 0;  ///< d, the constructed number of unobservable directions
  bool coupled = false;
  MatrixX F0, H0;
  ConditionedMatrix T;
  MatrixX F, H;
};

inline void showValue(const UnobservableSystem& s, std::ostream& os) {
  os << "UnobservableSystem{n = " << s.n << ", m = " << s.m << ", unobservable = " << s.unobservable
     << ", coupled = " << s.coupled << ", cond(T) = " << s.T.condition
     << ",\n F = " << format_matrix(s.F) << ",\n H = " << format_matrix(s.H)
     << ",\n F0 = " << format_matrix(s.F0) << ",\n H0 = " << format_matrix(s.H0) << "}";
}

inline rc::Gen<UnobservableSystem> unobservable_system(const SystemSpec& spec = {}) {
  return rc::gen::exec([spec] {
    UnobservableSystem s;
    s.n = *uniform_int(std::max(spec.min_states, 1), spec.max_states);
    s.unobservable = *uniform_int(1, s.n);
    const int no = s.n - s.unobservable, d = s.unobservable;
    MatrixX Fo, Ho;
    if (no > 0) {
      SystemSpec part = spec;
      part.min_states = part.max_states = no;
      part.index = 0;
      const ObservableSystem o = *observable_system(part);
      Fo = o.F;
      Ho = o.H;
      s.m = o.m;
    } else {
      s.m = *uniform_int(1, s.n);
      Ho = MatrixX::Zero(s.m, 0);
      Fo = MatrixX::Zero(0, 0);
    }
    MatrixX Fu = *matrix_entries(d, d);
    if (const double norm = Fu.cwiseAbs().rowwise().sum().maxCoeff(); norm > 1.0) Fu /= norm;
    s.coupled = no > 0 && *rc::gen::arbitrary<bool>();
    s.F0 = MatrixX::Zero(s.n, s.n);
    s.F0.topLeftCorner(no, no) = Fo;
    s.F0.bottomRightCorner(d, d) = Fu;
    if (s.coupled) s.F0.bottomLeftCorner(d, no) = *matrix_entries(d, no);
    s.H0 = MatrixX::Zero(s.m, s.n);
    s.H0.leftCols(no) = Ho;
    s.T = *conditioned_matrix(s.n, spec.max_transform_condition);
    s.F = s.T.inverse * s.F0 * s.T.M;
    s.H = s.H0 * s.T.M;
    return s;
  });
}

/// A pair with no structure at all (entries uniform, each zeroed with probability 1/3): may
/// or may not be observable. For properties that must hold for every pair.
struct GenericPair {
  MatrixX F, H;
};

inline void showValue(const GenericPair& p, std::ostream& os) {
  os << "GenericPair{F = " << format_matrix(p.F) << ",\n H = " << format_matrix(p.H) << "}";
}

inline rc::Gen<GenericPair> generic_pair(int max_states = 12) {
  return rc::gen::exec([max_states] {
    const int n = *uniform_int(1, max_states);
    const int m = *uniform_int(1, n);
    auto sparse = [](int r, int c) {
      MatrixX a = *matrix_entries(r, c);
      for (Eigen::Index i = 0; i < a.size(); ++i)
        if (*uniform_int(0, 2) == 0) a(i) = 0.0;
      return a;
    };
    GenericPair p;
    p.F = sparse(n, n);
    p.H = sparse(m, n);
    return p;
  });
}

// =============================================================================================
// Noise models and parameter bases
// =============================================================================================

/// How a parameter basis was built.
enum class BasisKind {
  Identifiable,  ///< p independent random PSD matrices (generic position)
  Duplicated,    ///< one member repeated
  Proportional,  ///< one member c times another, c > 0
  Combination,   ///< one member a Phi_i + b Phi_j, a, b > 0
};

inline const char* to_string(BasisKind k) {
  switch (k) {
    case BasisKind::Identifiable:
      return "identifiable";
    case BasisKind::Duplicated:
      return "duplicated";
    case BasisKind::Proportional:
      return "proportional";
    case BasisKind::Combination:
      return "combination";
  }
  return "?";
}

/// Q = Q0 + sum theta_i Phi_i with PSD Phi_i. `independent` is the dimension of span{Phi_i}
/// by construction; the lag-0 design can have at most that rank. The identifiable family is
/// generic (random PSD matrices of random rank, at most three of them): its design has full
/// rank with probability one, but not by construction (the note's section 2 example shows the
/// lag-0 map has a kernel), so properties that need full rank say how they check it.
struct ParameterBasis {
  BasisKind kind = BasisKind::Identifiable;
  std::vector<MatrixX> Phi;
  int independent = 0;
  int dependent_index = -1;  ///< which member is the dependent one (-1 if none)
};

inline void showValue(const ParameterBasis& b, std::ostream& os) {
  os << "ParameterBasis{kind = " << to_string(b.kind) << ", p = " << b.Phi.size()
     << ", independent = " << b.independent << ", dependent_index = " << b.dependent_index;
  for (std::size_t i = 0; i < b.Phi.size(); ++i)
    os << ",\n Phi_" << i << " = " << format_matrix(b.Phi[i]);
  os << "}";
}

/// p PSD matrices (p in [1, max_params], capped at n(n+1)/2), each of random rank 1..n, scale
/// log-uniform on [0.1, 10].
inline rc::Gen<ParameterBasis> identifiable_basis(int n, int max_params = 3) {
  return rc::gen::exec([n, max_params] {
    ParameterBasis b;
    const int p = *uniform_int(1, std::min(max_params, n * (n + 1) / 2));
    for (int i = 0; i < p; ++i) {
      const int rank = *uniform_int(1, n);
      b.Phi.push_back((*psd_matrix(n, rank, 10.0, 0.1, 10.0)).M);
    }
    b.independent = p;
    return b;
  });
}

/// An identifiable basis with one dependent member inserted at a random position.
inline rc::Gen<ParameterBasis> unidentifiable_basis(int n, int max_params = 3) {
  return rc::gen::exec([n, max_params] {
    ParameterBasis b = *identifiable_basis(n, max_params);
    const int p = static_cast<int>(b.Phi.size());
    std::vector<BasisKind> kinds{BasisKind::Duplicated, BasisKind::Proportional};
    if (p >= 2) kinds.push_back(BasisKind::Combination);
    b.kind = *rc::gen::elementOf(kinds);
    const auto i = static_cast<std::size_t>(*uniform_int(0, p - 1));
    MatrixX extra;
    if (b.kind == BasisKind::Duplicated) {
      extra = b.Phi[i];
    } else if (b.kind == BasisKind::Proportional) {
      extra = *log_uniform(0.1, 10.0) * b.Phi[i];
    } else {
      auto j = static_cast<std::size_t>(*uniform_int(0, p - 2));
      if (j >= i) ++j;
      extra = *uniform_double(0.1, 1.0) * b.Phi[i] + *uniform_double(0.1, 1.0) * b.Phi[j];
    }
    b.dependent_index = *uniform_int(0, p);
    b.Phi.insert(b.Phi.begin() + b.dependent_index, extra);
    return b;
  });
}

/// A full LTI model around an observable pair: B (n x u, u in 1..2), Q0 PSD (random rank,
/// possibly zero), a parameter basis, R SPD (cond <= 1e3), and admissible theta (entries in
/// [0.1, 10], log-uniform).
struct LtiCase {
  ObservableSystem system;
  MatrixX B;
  PsdMatrix Q0;
  ParameterBasis basis;
  PsdMatrix R;
  VectorX theta;

  DynamicModel model() const { return DynamicModel(system.F, B, system.H, Q0.M, basis.Phi, R.M); }
  MatrixX Q() const {
    MatrixX q = Q0.M;
    for (std::size_t i = 0; i < basis.Phi.size(); ++i)
      q += theta(static_cast<Eigen::Index>(i)) * basis.Phi[i];
    return q;
  }
};

inline void showValue(const LtiCase& c, std::ostream& os) {
  os << "LtiCase{";
  showValue(c.system, os);
  os << ",\n B = " << format_matrix(c.B) << ",\n Q0 = " << format_matrix(c.Q0.M) << ",\n ";
  showValue(c.basis, os);
  os << ",\n R = " << format_matrix(c.R.M) << ",\n theta = " << format_matrix(c.theta) << "}";
}

struct NoiseSpec {
  int max_params = 3;
  bool identifiable = true;
  /// Require a positive definite Q(theta) (Q0 is then SPD): for filters that simulate with it.
  bool definite_q = false;
  double max_r_condition = 1e3;
};

inline rc::Gen<LtiCase> lti_case(const SystemSpec& system = {}, const NoiseSpec& noise = {}) {
  return rc::gen::exec([system, noise] {
    LtiCase c;
    c.system = *observable_system(system);
    const int n = c.system.n, m = c.system.m;
    c.B = *matrix_entries(n, *uniform_int(1, 2));
    const int q0_rank = noise.definite_q ? n : *uniform_int(0, n);
    c.Q0 = *psd_matrix(n, q0_rank, 100.0, 1e-3, 1.0);
    c.basis = noise.identifiable ? *identifiable_basis(n, noise.max_params)
                                 : *unidentifiable_basis(n, noise.max_params);
    c.R = *spd_matrix(m, noise.max_r_condition, 1e-3, 1.0);
    c.theta.resize(static_cast<Eigen::Index>(c.basis.Phi.size()));
    for (Eigen::Index i = 0; i < c.theta.size(); ++i) c.theta(i) = *log_uniform(0.1, 10.0);
    return c;
  });
}

// =============================================================================================
// Seed-model parameters
// =============================================================================================

/// Sample time and bias time constant over the whole physically meaningful range: dt from
/// 0.1 ms to 100 s (log-uniform), tau from 0.1 s to 10^6 s, with tau raised to dt / 700 when
/// needed so that det::exp(-dt / tau) stays in its documented range |x| <= 700.
struct SeedTiming {
  double dt = 0.1;
  double tau = 3600.0;
};

inline void showValue(const SeedTiming& t, std::ostream& os) {
  os << std::setprecision(17) << "SeedTiming{dt = " << t.dt << ", tau = " << t.tau << "}";
}

inline rc::Gen<SeedTiming> seed_timing() {
  return rc::gen::exec([] {
    SeedTiming t;
    t.dt = *log_uniform(1e-4, 100.0);
    t.tau = std::max(*log_uniform(0.1, 1e6), t.dt / 700.0);
    return t;
  });
}

// =============================================================================================
// Text inputs (CSV and TOML of issue 2)
// =============================================================================================

/// One generated input file. For an invalid file, `bad_line` is the 1-based line a parser
/// must name (`cmkf: error: FILE:LINE: reason`, exit code 2).
struct TextCase {
  std::string file;  ///< the name a parser would report
  std::string text;
  bool valid = true;
  int bad_line = 0;    ///< 0 when valid
  std::string defect;  ///< what is wrong ("" when valid)
  /// CSV only: the numeric rows a parser must return for a valid file (exactly: every value
  /// is printed with 17 significant digits).
  std::vector<std::vector<double>> rows;
  /// TOML only: a syntax error (invalid TOML) rather than a schema error (valid TOML that
  /// breaks the scenario schema).
  bool syntax_error = false;
  /// The defect may only be detectable later than bad_line (an unclosed multi-line TOML
  /// array): a parser must then name bad_line or a later line.
  bool line_is_lower_bound = false;
};

inline void showValue(const TextCase& t, std::ostream& os) {
  os << "TextCase{file = " << t.file << ", valid = " << t.valid << ", bad_line = " << t.bad_line
     << ", defect = \"" << t.defect << "\", text =\n"
     << t.text << "\n}";
}

inline std::string format_double(double v) {
  std::ostringstream os;
  os << std::setprecision(17) << v;
  return os.str();
}

/// Which CSV file of issue 2.
enum class CsvFile { Imu, Fixes, Truth };

inline std::vector<std::string> csv_columns(CsvFile f) {
  switch (f) {
    case CsvFile::Imu:
      return {"t", "dv_x", "dv_y"};
    case CsvFile::Fixes:
      return {"t", "r_x", "v_x", "r_y", "v_y"};
    case CsvFile::Truth:
      return {"t", "r_x", "v_x", "b_x", "r_y", "v_y", "b_y"};
  }
  return {};
}

inline const char* csv_name(CsvFile f) {
  switch (f) {
    case CsvFile::Imu:
      return "imu.csv";
    case CsvFile::Fixes:
      return "fixes.csv";
    case CsvFile::Truth:
      return "truth.csv";
  }
  return "?";
}

/// A valid file: the header, then 1..40 rows with t = k dt (uniform) and finite values.
inline rc::Gen<TextCase> valid_csv(CsvFile f) {
  return rc::gen::exec([f] {
    TextCase c;
    c.file = csv_name(f);
    const auto cols = csv_columns(f);
    for (std::size_t j = 0; j < cols.size(); ++j) {
      if (j) c.text += ',';
      c.text += cols[j];
    }
    c.text += "\n";
    const double dt = *rc::gen::element(0.01, 0.1, 0.5, 1.0);
    const int rows = *uniform_int(1, 40);
    for (int k = 0; k < rows; ++k) {
      std::vector<double> row{static_cast<double>(k) * dt};
      for (std::size_t j = 1; j < cols.size(); ++j)
        row.push_back(*signed_unit() * std::pow(10.0, *uniform_int(-8, 3)));
      for (std::size_t j = 0; j < row.size(); ++j) {
        if (j) c.text += ',';
        c.text += format_double(row[j]);
      }
      c.text += "\n";
      c.rows.push_back(std::move(row));
    }
    return c;
  });
}

/// A file with exactly one defect, at a known line.
inline rc::Gen<TextCase> invalid_csv(CsvFile f) {
  return rc::gen::exec([f] {
    TextCase c = *valid_csv(f);
    c.valid = false;
    c.rows.clear();
    std::vector<std::string> lines;
    {
      std::istringstream is(c.text);
      for (std::string line; std::getline(is, line);) lines.push_back(line);
    }
    const auto ncols = csv_columns(f).size();
    const int data_rows = static_cast<int>(lines.size()) - 1;
    enum Defect { Header, Missing, Extra, NonNumeric, NonFinite, TimeOrder, Empty };
    const std::vector<Defect> defects =
        data_rows >= 2
            ? std::vector<Defect>{Header, Missing, Extra, NonNumeric, NonFinite, TimeOrder, Empty}
            : std::vector<Defect>{Header, Missing, Extra, NonNumeric, NonFinite, Empty};
    const Defect d = *rc::gen::elementOf(defects);
    const int row = *uniform_int(1, data_rows);  // line index (0 is the header)
    auto fields = [&](int i) {
      std::vector<std::string> out;
      std::string cell;
      std::istringstream is(lines[static_cast<std::size_t>(i)]);
      while (std::getline(is, cell, ',')) out.push_back(cell);
      return out;
    };
    auto join = [](const std::vector<std::string>& v) {
      std::string s;
      for (std::size_t j = 0; j < v.size(); ++j) {
        if (j) s += ',';
        s += v[j];
      }
      return s;
    };
    switch (d) {
      case Header: {
        auto h = fields(0);
        const auto j = static_cast<std::size_t>(*uniform_int(0, static_cast<int>(ncols) - 1));
        h[j] = *rc::gen::element<std::string>("time", "dvx", "x", "", h[j] + "_");
        lines[0] = join(h);
        c.bad_line = 1;
        c.defect = "header is not " + join(csv_columns(f));
        break;
      }
      case Missing: {
        auto v = fields(row);
        v.pop_back();
        lines[static_cast<std::size_t>(row)] = join(v);
        c.bad_line = row + 1;
        c.defect = "row has too few fields";
        break;
      }
      case Extra: {
        auto v = fields(row);
        v.push_back("0");
        lines[static_cast<std::size_t>(row)] = join(v);
        c.bad_line = row + 1;
        c.defect = "row has too many fields";
        break;
      }
      case NonNumeric: {
        auto v = fields(row);
        const auto j = static_cast<std::size_t>(*uniform_int(0, static_cast<int>(ncols) - 1));
        v[j] = *rc::gen::element<std::string>("abc", "1.0x", "", "--1", "1e", "1.5.2");
        lines[static_cast<std::size_t>(row)] = join(v);
        c.bad_line = row + 1;
        c.defect = "field is not a number";
        break;
      }
      case NonFinite: {
        auto v = fields(row);
        const auto j = static_cast<std::size_t>(*uniform_int(1, static_cast<int>(ncols) - 1));
        v[j] = *rc::gen::element<std::string>("nan", "NaN", "inf", "-inf", "1e999");
        lines[static_cast<std::size_t>(row)] = join(v);
        c.bad_line = row + 1;
        c.defect = "field is not finite";
        break;
      }
      case TimeOrder: {
        // Row >= 2: repeat the previous row's time (zero step), not uniform.
        const int r2 = std::max(row, 2);
        auto v = fields(r2);
        v[0] = fields(r2 - 1)[0];
        lines[static_cast<std::size_t>(r2)] = join(v);
        c.bad_line = r2 + 1;
        c.defect = "time does not advance by dt";
        break;
      }
      case Empty: {
        lines.clear();
        c.bad_line = 1;
        c.defect = "file is empty (no header)";
        break;
      }
    }
    c.text.clear();
    for (const auto& line : lines) c.text += line + "\n";
    return c;
  });
}

/// A scenario file with the keys of issue 2 (`dt`, `duration`, `[truth]`, `[truth.profile]`,
/// `[filter]`), every key present or absent at random (absent keys take the built-in seed
/// scenario's values), all values of the right type, length and sign.
struct TomlKey {
  std::string table;  ///< "" (top level), "truth", "truth.profile" or "filter"
  std::string key;
  int length = 0;  ///< 0 for a scalar, else the array length
  bool is_string = false;
};

inline std::vector<TomlKey> scenario_schema() {
  return {{"", "dt", 0, false},
          {"", "duration", 0, false},
          {"truth", "S_v", 2, false},
          {"truth", "sigma_ss", 2, false},
          {"truth", "tau", 2, false},
          {"truth", "R_diag", 4, false},
          {"truth.profile", "radius", 0, false},
          {"truth.profile", "period", 0, false},
          {"filter", "S_v0", 2, false},
          {"filter", "sigma_ss", 2, false},
          {"filter", "tau", 2, false},
          {"filter", "R_diag", 4, false},
          {"filter", "estimator", 0, true}};
}

inline rc::Gen<TextCase> valid_toml() {
  return rc::gen::exec([] {
    TextCase c;
    c.file = "scenario.toml";
    std::string current = "";
    for (const auto& k : scenario_schema()) {
      if (!*rc::gen::arbitrary<bool>() && k.key != "dt") continue;
      if (k.table != current) {
        c.text += "\n[" + k.table + "]\n";
        current = k.table;
      }
      std::string value;
      if (k.is_string) {
        value = *rc::gen::element<std::string>("\"seed\"", "\"fixed\"");
      } else if (k.length == 0) {
        value = format_double(*log_uniform(1e-3, 1e3));
      } else {
        value = "[";
        for (int i = 0; i < k.length; ++i) {
          if (i) value += ", ";
          value += format_double(*log_uniform(1e-9, 1e4));
        }
        value += "]";
      }
      c.text += k.key + " = " + value + "\n";
    }
    return c;
  });
}

/// A scenario with one defect at a known line: a TOML syntax error, or valid TOML that breaks
/// the schema (unknown key, wrong type, wrong array length, non-positive value).
inline rc::Gen<TextCase> invalid_toml() {
  return rc::gen::exec([] {
    TextCase c = *valid_toml();
    c.valid = false;
    std::vector<std::string> lines;
    {
      std::istringstream is(c.text);
      for (std::string line; std::getline(is, line);) lines.push_back(line);
    }
    // Lines holding a key = value pair (dt is always present, so there is at least one).
    std::vector<int> kv;
    for (int i = 0; i < static_cast<int>(lines.size()); ++i)
      if (lines[static_cast<std::size_t>(i)].find(" = ") != std::string::npos) kv.push_back(i);
    const int at = *rc::gen::elementOf(kv);
    std::string& line = lines[static_cast<std::size_t>(at)];
    const std::string key = line.substr(0, line.find(" = "));
    const std::string value = line.substr(line.find(" = ") + 3);
    const bool is_array = !value.empty() && value.front() == '[';
    const bool is_string = !value.empty() && value.front() == '"';
    enum Defect {
      Unterminated,
      MissingEquals,
      BareWord,
      UnclosedArray,
      Duplicate,
      UnknownKey,
      WrongType,
      WrongLength,
      NonPositive
    };
    std::vector<Defect> defects{Unterminated, MissingEquals, BareWord,
                                Duplicate,    UnknownKey,    WrongType};
    if (is_array) {
      defects.push_back(UnclosedArray);
      defects.push_back(WrongLength);
    }
    if (!is_array && !is_string) defects.push_back(NonPositive);
    const Defect d = *rc::gen::elementOf(defects);
    c.bad_line = at + 1;
    switch (d) {
      case Unterminated:
        line = key + " = \"abc";
        c.syntax_error = true;
        c.defect = "unterminated string";
        break;
      case MissingEquals:
        line = key + " " + value;
        c.syntax_error = true;
        c.defect = "missing '='";
        break;
      case BareWord:
        line = key + " = fast";
        c.syntax_error = true;
        c.defect = "bare word is not a value";
        break;
      case UnclosedArray:
        line = key + " = " + value.substr(0, value.size() - 1);
        c.syntax_error = true;
        c.defect = "unclosed array";
        // TOML allows multi-line arrays: the error shows where the array should have closed.
        c.line_is_lower_bound = true;
        break;
      case Duplicate:
        lines.insert(lines.begin() + at + 1, line);
        c.bad_line = at + 2;
        c.syntax_error = true;
        c.defect = "duplicate key";
        break;
      case UnknownKey:
        line = key + "_typo = " + value;
        c.defect = "unknown key";
        break;
      case WrongType:
        line = key + " = " + (is_string ? std::string("1.5") : std::string("\"1.5\""));
        c.defect = "wrong type";
        break;
      case WrongLength: {
        const std::string inner = value.substr(1, value.size() - 2);
        line = key + " = [" + inner + ", 1.0]";
        c.defect = "wrong array length";
        break;
      }
      case NonPositive:
        // The table radius may be zero (a sensor at the centre); every other scalar must be
        // positive.
        line = key + " = " +
               (key == "radius" ? *rc::gen::element<std::string>("-1.0", "-1e-9")
                                : *rc::gen::element<std::string>("0.0", "-1.0", "-1e-9"));
        c.defect = "value must be positive";
        break;
    }
    c.text.clear();
    for (const auto& l : lines) c.text += l + "\n";
    return c;
  });
}

}  // namespace cmkf::property
