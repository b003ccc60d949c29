#pragma once
/// @file gen_systems.hpp
/// Property-suite generators, part 2: observable and unobservable LTI pairs (F, H), generic
/// pairs, Q parameter bases (identifiable and not), full LTI models, filtering problems and
/// least-squares designs of a constructed rank and condition number.
#include "gen_primitives.hpp"

namespace cmkf::property {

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
// Either kind of constructed pair (observability properties)
// =============================================================================================

/// Either kind of constructed pair, with what the construction guarantees.
struct ConstructedPair {
  MatrixX F, H;
  bool observable = false;
  int index = 0;         ///< constructed index (n when unobservable, as the report defines it)
  int unobservable = 0;  ///< constructed number of unobservable directions
  /// Upper bound on cond(O_l) for observable pairs: O_l = (I (x) S) O_l^0 T, so
  /// cond(O_l) <= cond(S) cond(O_l^0) cond(T).
  double condition_bound = kInf;
  /// cond(T) of the similarity, for the rounding bounds of unobservable pairs.
  double transform_condition = 1.0;
};

inline void showValue(const ConstructedPair& p, std::ostream& os) {
  os << "ConstructedPair{observable = " << p.observable << ", index = " << p.index
     << ", unobservable = " << p.unobservable << ", condition_bound = " << p.condition_bound
     << ",\n F = " << format_matrix(p.F) << ",\n H = " << format_matrix(p.H) << "}";
}

/// What either kind of system gives a pair: (F, H) and cond(T) of its hiding similarity.
template <typename System>
ConstructedPair pair_of(const System& s) {
  ConstructedPair p;
  p.F = s.F;
  p.H = s.H;
  p.transform_condition = s.T.condition;
  return p;
}

inline ConstructedPair from(const ObservableSystem& s) {
  ConstructedPair p = pair_of(s);
  p.observable = true;
  p.index = s.index;
  p.condition_bound =
      s.S.condition * condition_number(observability_matrix(s.F0, s.H0, s.index)) * s.T.condition;
  return p;
}

inline ConstructedPair from(const UnobservableSystem& s) {
  ConstructedPair p = pair_of(s);
  p.index = s.n;
  p.unobservable = s.unobservable;
  return p;
}

inline rc::Gen<ConstructedPair> constructed_pair() {
  return rc::gen::oneOf(
      rc::gen::map(observable_system(), [](const ObservableSystem& s) { return from(s); }),
      rc::gen::map(unobservable_system(), [](const UnobservableSystem& s) { return from(s); }));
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
/// generic (random PSD matrices of random rank, at most three of them): its design has full rank
/// with probability one, but not by construction (the example of docs/math.md, "Identifiability"
/// shows the lag-0 map has a kernel), so properties that need full rank say how they check it.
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
// Filtering problems and least-squares designs
// =============================================================================================

/// A filtering problem: an LTI case with positive definite Q(theta), an SPD prior and a record
/// simulated from that prior (so the filter below is the exact conditional-mean filter).
struct FilterCase {
  LtiCase lti;
  PsdMatrix P0;
  VectorX x0;  ///< prior mean (the truth starts at x0 + N(0, P0))
  int steps = 0;
  std::uint64_t seed = 0;
};

inline void showValue(const FilterCase& c, std::ostream& os) {
  os << "FilterCase{steps = " << c.steps << ", seed = " << c.seed << ",\n";
  showValue(c.lti, os);
  os << ",\n P0 = " << format_matrix(c.P0.M) << ",\n x0 = " << format_matrix(c.x0) << "}";
}

inline rc::Gen<FilterCase> filter_case(int max_states, int max_steps,
                                       double max_transform_condition = 100.0) {
  return rc::gen::exec([=] {
    FilterCase c;
    SystemSpec spec;
    spec.max_states = max_states;
    spec.max_transform_condition = max_transform_condition;
    NoiseSpec noise;
    noise.definite_q = true;
    c.lti = *lti_case(spec, noise);
    c.P0 = *spd_matrix(c.lti.system.n, 1e4, 1e-2, 10.0);
    c.x0 = *matrix_entries(c.lti.system.n, 1);
    c.steps = *uniform_int(1, max_steps);
    c.seed = *stream_seed();
    return c;
  });
}

/// A dense rows x p matrix U diag(s) V^T with exactly `rank` >= 1 non-zero singular values in
/// [1/cond, 1] (extremes attained).
struct DesignCase {
  MatrixX A;
  int rank = 0;
  double condition = 1.0;
};

inline void showValue(const DesignCase& d, std::ostream& os) {
  os << "DesignCase{rank = " << d.rank << ", cond = " << d.condition
     << ", A = " << format_matrix(d.A) << "}";
}

inline rc::Gen<DesignCase> design_case(bool full_rank) {
  return rc::gen::exec([full_rank] {
    const int p = *uniform_int(full_rank ? 1 : 2, 10);
    const int rows = *uniform_int(p, 60);
    DesignCase d;
    d.rank = full_rank ? p : *uniform_int(1, p - 1);
    d.condition = d.rank <= 1 ? 1.0 : *log_uniform(1.0, 1e6);
    const MatrixX U = (*orthogonal(rows)).leftCols(p);
    const MatrixX V = *orthogonal(p);
    VectorX s = VectorX::Zero(p);
    for (int i = 0; i < d.rank; ++i) s(i) = std::pow(d.condition, -*unit_double());
    if (d.rank >= 1) s(0) = 1.0;
    if (d.rank >= 2) s(d.rank - 1) = 1.0 / d.condition;
    d.A = U * s.asDiagonal() * V.transpose();
    return d;
  });
}

}  // namespace cmkf::property
