#pragma once
// A model file's truth (model_kernel.hpp, "truth"): the constants shared by all runs of a
// campaign, and run r's state, stepped one base step at a time. The campaign kernel and
// `cmkf simulate --scenario MODEL.toml` both draw from it, so a simulated recording's data are
// exactly those of run r of the campaign with the same seed.
#include <cstdint>
#include <optional>

#include "cmkf/error.hpp"
#include "cmkf/montecarlo/model_spec.hpp"
#include "cmkf/normal_stream.hpp"
#include "cmkf/simulator.hpp"

namespace cmkf::mc::detail {

MatrixX psd_factor(const MatrixX& M);  // model_kernel.hpp

// Random stream ids of the LTI truth (model_kernel.hpp).
constexpr std::uint64_t kStreamInitial = 0;
constexpr std::uint64_t kStreamProcess = 1;
constexpr std::uint64_t kStreamMeasurement = 2;

// The known input u_k, k = 0 .. K-1, one column per step: the same in every run, so tabulated
// once (InputSequence::at defines it).
inline MatrixX input_table(const InputSequence& in, int inputs, double dt, std::int64_t K) {
  MatrixX U = MatrixX::Zero(inputs, K);
  if (inputs == 0) return U;
  for (std::int64_t k = 0; k < K; ++k) {
    const VectorX u = in.at(k, dt);
    CMKF_ENSURE(u.size() == inputs, "the input has {} entries at step {}, the model {} inputs",
                u.size(), k, inputs);
    U.col(k) = u;
  }
  return U;
}

// One campaign's truth: the constants shared by all runs.
class Truth {
 public:
  Truth(const ModelSpec& spec, double dt, std::int64_t K)
      : spec_(spec), dt_(dt), seed_planar_(spec.truth_source == TruthSource::SeedPlanar) {
    const io::ModelMatrices& t = spec.truth;
    n_ = static_cast<int>(t.F.rows());
    m_ = static_cast<int>(t.H.rows());
    nu_ = static_cast<int>(t.B.cols());
    if (seed_planar_) {
      CMKF_ENSURE(n_ == seed::kStates && m_ == seed::kMeasurements && nu_ == seed::kInputs,
                  "the seed-planar truth has 6 states, 4 measurements and 2 inputs; the model "
                  "has {}, {}, {}",
                  n_, m_, nu_);
      CMKF_ENSURE(std::abs(spec.seed_truth.dt - dt) <= 1e-12 * dt,
                  "the seed-planar truth's dt {} differs from the campaign's {}",
                  spec.seed_truth.dt, dt);
      seed::validate(spec.seed_truth);
      return;
    }
    F_ = t.F;
    B_ = t.B;
    H_ = t.H;
    const DynamicModel model = spec.truth_model();  // validates the truth's matrices
    A0_ = psd_factor(spec.P0);
    AQ_ = psd_factor(model.Q(t.theta));
    AR_ = psd_factor(t.R);
    U_ = input_table(spec.input, nu_, dt, K);
  }

  bool seed_planar() const { return seed_planar_; }
  int states() const { return n_; }
  int measurements() const { return m_; }
  int inputs() const { return nu_; }
  double dt() const { return dt_; }

  // Per-run state, reused run after run (no allocation per step).
  struct Run {
    std::optional<seed::TruthSimulator> sim;
    std::optional<NormalStream> process, measurement;
    VectorX x, x_next, z, u, noise_q, noise_r;
    Vector<2> acc_prev = Vector<2>::Zero();  ///< SeedPlanar: a_{k-1}, held over the last step
    std::int64_t k = 0;
  };

  void begin(Run& r, std::uint64_t seed, std::uint64_t run) const {
    r.k = 0;
    r.z.resize(m_);
    r.u = VectorX::Zero(nu_);
    if (seed_planar_) {
      r.sim.emplace(spec_.seed_truth, seed, run);
      r.x = r.sim->state();
      r.z = r.sim->fix();
      return;
    }
    NormalStream initial({seed, run, kStreamInitial});
    r.process.emplace(StreamKey{seed, run, kStreamProcess});
    r.measurement.emplace(StreamKey{seed, run, kStreamMeasurement});
    r.noise_q.resize(AQ_.cols());
    r.noise_r.resize(AR_.cols());
    VectorX n0(A0_.cols());
    for (Eigen::Index i = 0; i < n0.size(); ++i) n0(i) = initial.normal();
    r.x = spec_.x0;
    r.x.noalias() += A0_ * n0;
    r.x_next.resize(n_);
    measure(r);
  }

  // x_k -> x_{k+1} with u_k; draws z_{k+1} if `measured` (SeedPlanar draws its fix every step,
  // as TruthSimulator does, so its streams are the seed scenario's). r.u is u_k afterwards;
  // with `want_acc` r.acc_prev is a_k (the raw files' extras only: it costs a sincos).
  void advance(Run& r, bool measured, bool want_acc) const {
    if (seed_planar_) {
      if (want_acc) r.acc_prev = r.sim->acceleration();
      const Vector<2> u = r.sim->advance();
      r.u(0) = u(0);
      r.u(1) = u(1);
      r.x = r.sim->state();
      r.z = r.sim->fix();
    } else {
      r.u = U_.col(r.k);
      for (Eigen::Index i = 0; i < r.noise_q.size(); ++i) r.noise_q(i) = r.process->normal();
      r.x_next.noalias() = F_ * r.x;
      r.x_next.noalias() += B_ * r.u;
      r.x_next.noalias() += AQ_ * r.noise_q;
      r.x.swap(r.x_next);
      if (measured) measure(r);
    }
    ++r.k;
  }

 private:
  void measure(Run& r) const {
    for (Eigen::Index i = 0; i < r.noise_r.size(); ++i) r.noise_r(i) = r.measurement->normal();
    r.z.noalias() = H_ * r.x;
    r.z.noalias() += AR_ * r.noise_r;
  }

  const ModelSpec& spec_;
  double dt_;
  bool seed_planar_;
  int n_ = 0, m_ = 0, nu_ = 0;
  MatrixX F_, B_, H_, A0_, AQ_, AR_, U_;
};

}  // namespace cmkf::mc::detail
