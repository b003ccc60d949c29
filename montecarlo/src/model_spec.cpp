// ModelSpec as JSON (campaign.json config.model; merge and --resume rebuild the spec from it),
// its campaign layout, its models as library objects, and the input sequence's values
// (docs/model-files.md). Reading and validating a model file: model_file.cpp,
// model_validation.cpp.
#include "cmkf/montecarlo/model_spec.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <numbers>

#include "cmkf/det_math.hpp"
#include "cmkf/format/input_error.hpp"

namespace cmkf::mc {

namespace {

// The names of the enums in JSON (one table each, read both ways).
template <typename Enum>
struct EnumName {
  Enum value;
  const char* name;
};
constexpr EnumName<InputSequence::Kind> kInputKinds[] = {
    {InputSequence::Kind::Zero, "zero"},
    {InputSequence::Kind::Constant, "constant"},
    {InputSequence::Kind::Sine, "sine"},
    {InputSequence::Kind::File, "file"}};
constexpr EnumName<TruthSource> kTruthSources[] = {{TruthSource::Lti, "lti"},
                                                   {TruthSource::SeedPlanar, "seed-planar"}};
constexpr EnumName<seed::NoiseShape> kNoiseShapes[] = {{seed::NoiseShape::Gaussian, "gaussian"},
                                                       {seed::NoiseShape::StudentT4, "student_t4"}};

template <typename Enum, std::size_t K>
const char* name_of(const EnumName<Enum> (&table)[K], Enum v) {
  for (const auto& e : table)
    if (e.value == v) return e.name;
  return "";
}

// ---- reading JSON (every error: FILE:0 naming the key) ---------------------------------------

struct JsonReader {
  const nlohmann::json& j;
  std::string where;  // "model." prefix for messages
  const std::string& file;

  const nlohmann::json& at(const std::string& key) const {
    if (!j.is_object() || !j.contains(key))
      throw io::InputError(file, 0, fmt::format("missing key '{}{}'", where, key));
    return j.at(key);
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw io::InputError(file, 0, fmt::format("'{}{}' {}", where, key, what));
  }
  std::string string(const std::string& key) const {
    const auto& v = at(key);
    if (!v.is_string()) fail(key, "must be a string");
    return v.get<std::string>();
  }
  std::vector<std::string> strings(const std::string& key) const {
    const auto& v = at(key);
    if (!v.is_array()) fail(key, "must be an array of strings");
    std::vector<std::string> out;
    for (const auto& e : v) {
      if (!e.is_string()) fail(key, "must be an array of strings");
      out.push_back(e.get<std::string>());
    }
    return out;
  }
  std::vector<double> numbers(const std::string& key) const {
    const Eigen::VectorXd v = io::vector_from_json(at(key), where + key, file);
    return {v.data(), v.data() + v.size()};
  }
  double number(const std::string& key) const {
    const auto& v = at(key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(key, "must be a finite number");
    return v.get<double>();
  }
  std::int64_t integer(const std::string& key, std::int64_t lo, std::int64_t hi) const {
    const auto& v = at(key);
    if (!v.is_number_integer() || v.get<std::int64_t>() < lo || v.get<std::int64_t>() > hi)
      fail(key, fmt::format("must be an integer in [{}, {}]", lo, hi));
    return v.get<std::int64_t>();
  }
  Eigen::MatrixXd matrix(const std::string& key, Eigen::Index rows, Eigen::Index cols) const {
    Eigen::MatrixXd m = io::matrix_from_json(at(key), where + key, file);
    // An n x 0 matrix (no inputs) is written as n empty rows, or [] when n rows are empty.
    if (cols == 0 && m.size() == 0) return Eigen::MatrixXd(rows, 0);
    if (m.rows() != rows || m.cols() != cols)
      fail(key, fmt::format("must be {}x{}, got {}x{}", rows, cols, m.rows(), m.cols()));
    return m;
  }
  Eigen::VectorXd vector(const std::string& key, Eigen::Index size) const {
    Eigen::VectorXd v = io::vector_from_json(at(key), where + key, file);
    if (v.size() != size) fail(key, fmt::format("must have {} entries, got {}", size, v.size()));
    return v;
  }
  template <typename Enum, std::size_t K>
  Enum enumeration(const std::string& key, const EnumName<Enum> (&table)[K]) const {
    const std::string s = string(key);
    for (const auto& e : table)
      if (s == e.name) return e.value;
    fail(key, fmt::format("has an unknown value \"{}\"", s));
  }
  JsonReader sub(const std::string& key) const {
    const auto& v = at(key);
    if (!v.is_object()) fail(key, "must be an object");
    return JsonReader{v, where + key + ".", file};
  }
};

template <std::size_t K>
std::array<double, K> fixed_numbers(const JsonReader& r, const std::string& key) {
  const std::vector<double> v = r.numbers(key);
  if (v.size() != K) r.fail(key, fmt::format("must have {} entries", K));
  std::array<double, K> a{};
  std::copy(v.begin(), v.end(), a.begin());
  return a;
}

nlohmann::json side_to_json(const io::ModelMatrices& m) {
  nlohmann::json phi = nlohmann::json::array();
  for (const auto& p : m.Phi) phi.push_back(io::matrix_to_json(p));
  return {{"F", io::matrix_to_json(m.F)},
          {"B", io::matrix_to_json(m.B)},
          {"H", io::matrix_to_json(m.H)},
          {"Q0", io::matrix_to_json(m.Q0)},
          {"Phi", phi},
          {"R", io::matrix_to_json(m.R)},
          {"theta", io::vector_to_json(m.theta)}};
}

io::ModelMatrices side_from_json(const JsonReader& r, Eigen::Index n, Eigen::Index u,
                                 Eigen::Index m, Eigen::Index p) {
  io::ModelMatrices s;
  s.F = r.matrix("F", n, n);
  s.B = r.matrix("B", n, u);
  s.H = r.matrix("H", m, n);
  s.Q0 = r.matrix("Q0", n, n);
  s.R = r.matrix("R", m, m);
  const auto& phi = r.at("Phi");
  if (!phi.is_array() || static_cast<Eigen::Index>(phi.size()) != p)
    r.fail("Phi", fmt::format("must hold {} matrices", p));
  for (std::size_t i = 0; i < phi.size(); ++i) {
    const std::string what = fmt::format("{}Phi[{}]", r.where, i);
    Eigen::MatrixXd v = io::matrix_from_json(phi[i], what, r.file);
    if (v.rows() != n || v.cols() != n)
      throw io::InputError(r.file, 0, fmt::format("'{}' must be {}x{}", what, n, n));
    s.Phi.push_back(std::move(v));
  }
  s.theta = r.vector("theta", p);
  return s;
}

nlohmann::json seed_truth_to_json(const seed::TruthParameters& t) {
  return {{"dt", t.dt},
          {"S_v", t.S_v},
          {"sigma_ss", t.sigma_ss},
          {"tau", t.tau},
          {"R_diag", t.R_diag},
          {"profile", {{"radius", t.profile.radius}, {"period", t.profile.period}}},
          {"vrw_shape", name_of(kNoiseShapes, t.vrw_shape)},
          {"fix_delay", t.fix_delay}};
}

seed::TruthParameters seed_truth_from_json(const JsonReader& r) {
  seed::TruthParameters t;
  t.dt = r.number("dt");
  t.S_v = fixed_numbers<2>(r, "S_v");
  t.sigma_ss = fixed_numbers<2>(r, "sigma_ss");
  t.tau = fixed_numbers<2>(r, "tau");
  t.R_diag = fixed_numbers<4>(r, "R_diag");
  const JsonReader pr = r.sub("profile");
  t.profile.radius = pr.number("radius");
  t.profile.period = pr.number("period");
  t.vrw_shape = r.enumeration("vrw_shape", kNoiseShapes);
  t.fix_delay = static_cast<int>(r.integer("fix_delay", 0, 1000));
  try {
    seed::validate(t);
  } catch (const cmkf::Error& e) {
    throw io::InputError(r.file, 0, fmt::format("'{}': {}", r.where, e.what()));
  }
  return t;
}

}  // namespace

VectorX InputSequence::at(std::int64_t k, double dt) const {
  CMKF_ENSURE(k >= 0, "input step must be >= 0, got {}", k);
  VectorX u = VectorX::Zero(inputs);
  switch (kind) {
    case Kind::Zero:
      break;
    case Kind::Constant:
      for (int i = 0; i < inputs; ++i) u(i) = offset[static_cast<std::size_t>(i)];
      break;
    case Kind::Sine: {
      const double t = static_cast<double>(k) * dt;
      for (int i = 0; i < inputs; ++i) {
        const auto j = static_cast<std::size_t>(i);
        double s = 0.0, c = 0.0;
        // det::sincos: the same bits on every machine (docs/model-files.md, "[model.input]").
        det::sincos(2.0 * std::numbers::pi * t / period[j] + phase[j], s, c);
        u(i) = offset[j] + amplitude[j] * s;
      }
      break;
    }
    case Kind::File:
      CMKF_ENSURE(k < samples.rows(), "input step {} is beyond the input file's {} rows", k,
                  samples.rows());
      u = samples.row(k).transpose();
      break;
  }
  return u;
}

DynamicModel to_model(const io::ModelMatrices& m) {
  return DynamicModel(m.F, m.B, m.H, m.Q0, m.Phi, m.R);
}

DynamicModel ModelSpec::truth_model() const { return to_model(truth); }
DynamicModel ModelSpec::filter_model() const { return to_model(filter); }

io::CampaignLayout ModelSpec::layout() const {
  io::CampaignLayout l;
  l.states = states;
  l.measurements = measurements;
  l.parameters = parameters;
  l.raw_extra = raw_extra;
  return l;
}

nlohmann::json ModelSpec::to_json() const {
  nlohmann::json j;
  j["source"] = source;
  j["name"] = name;
  j["states"] = states;
  j["state_units"] = state_units;
  j["inputs"] = inputs;
  j["measurements"] = measurements;
  j["parameters"] = parameters;
  j["dt"] = dt;
  j["measure_every"] = measure_every;
  j["truth_source"] = name_of(kTruthSources, truth_source);
  j["truth"] = side_to_json(truth);
  j["filter"] = side_to_json(filter);
  j["x0"] = io::vector_to_json(x0);
  j["P0"] = io::matrix_to_json(P0);
  j["filter_x0"] = io::vector_to_json(filter_x0);
  j["filter_P0"] = io::matrix_to_json(filter_P0);
  j["input"] = {{"kind", name_of(kInputKinds, input.kind)},
                {"inputs", input.inputs},
                {"offset", input.offset},
                {"amplitude", input.amplitude},
                {"period", input.period},
                {"phase", input.phase},
                {"file", input.file},
                {"samples", io::matrix_to_json(input.samples)}};
  if (truth_source == TruthSource::SeedPlanar) j["seed_truth"] = seed_truth_to_json(seed_truth);
  j["raw_extra"] = raw_extra;
  // Per-component intervals (recordings only: a campaign refuses them, so campaign.json never
  // has the key).
  if (!component_every.empty()) j["component_every"] = component_every;
  return j;
}

ModelSpec model_spec_from_json(const nlohmann::json& j, const std::string& file) {
  const JsonReader r{j, "model.", file};
  ModelSpec s;
  s.source = r.string("source");
  s.name = r.string("name");
  s.states = r.strings("states");
  s.state_units = r.strings("state_units");
  s.inputs = r.strings("inputs");
  s.measurements = r.strings("measurements");
  s.parameters = r.strings("parameters");
  const auto n = static_cast<Eigen::Index>(s.states.size());
  const auto u = static_cast<Eigen::Index>(s.inputs.size());
  const auto m = static_cast<Eigen::Index>(s.measurements.size());
  const auto p = static_cast<Eigen::Index>(s.parameters.size());
  if (n == 0 || m == 0 || p == 0) r.fail("states", "measurements and parameters must be non-empty");
  if (!s.state_units.empty() && static_cast<Eigen::Index>(s.state_units.size()) != n)
    r.fail("state_units", fmt::format("must be empty or have {} entries", n));
  s.dt = r.number("dt");
  if (!(s.dt > 0.0)) r.fail("dt", "must be > 0");
  s.measure_every = static_cast<int>(r.integer("measure_every", 1, 1000000));
  if (j.contains("component_every")) {
    for (const auto v : r.vector("component_every", m)) {
      if (!(v >= 1.0 && v <= 1e6 && v == std::floor(v)))
        r.fail("component_every", "must hold whole numbers in [1, 1000000]");
      s.component_every.push_back(static_cast<int>(v));
    }
  }
  s.truth_source = r.enumeration("truth_source", kTruthSources);
  s.truth = side_from_json(r.sub("truth"), n, u, m, p);
  s.filter = side_from_json(r.sub("filter"), n, u, m, p);
  s.x0 = r.vector("x0", n);
  s.P0 = r.matrix("P0", n, n);
  s.filter_x0 = r.vector("filter_x0", n);
  s.filter_P0 = r.matrix("filter_P0", n, n);
  const JsonReader ir = r.sub("input");
  s.input.kind = ir.enumeration("kind", kInputKinds);
  s.input.inputs = static_cast<int>(ir.integer("inputs", u, u));
  s.input.offset = ir.numbers("offset");
  s.input.amplitude = ir.numbers("amplitude");
  s.input.period = ir.numbers("period");
  s.input.phase = ir.numbers("phase");
  s.input.file = ir.string("file");
  s.input.samples = io::matrix_from_json(ir.at("samples"), "model.input.samples", file);
  if (s.input.samples.size() == 0) s.input.samples.resize(0, u);
  const auto per_input = [&](const std::vector<double>& v, const char* key, bool needed) {
    if (needed && static_cast<Eigen::Index>(v.size()) != u)
      ir.fail(key, fmt::format("must have {} entries (one per input)", u));
  };
  const bool sine = s.input.kind == InputSequence::Kind::Sine;
  per_input(s.input.offset, "offset", sine || s.input.kind == InputSequence::Kind::Constant);
  per_input(s.input.amplitude, "amplitude", sine);
  per_input(s.input.period, "period", sine);
  per_input(s.input.phase, "phase", sine);
  if (s.input.kind == InputSequence::Kind::File && s.input.samples.cols() != u)
    ir.fail("samples", fmt::format("must have {} columns (one per input)", u));
  if (s.truth_source == TruthSource::SeedPlanar)
    s.seed_truth = seed_truth_from_json(r.sub("seed_truth"));
  s.raw_extra = r.strings("raw_extra");
  // The matrices must still make valid models (a hand-edited campaign.json).
  for (const auto* side : {&s.truth, &s.filter}) {
    try {
      (void)to_model(*side);
    } catch (const cmkf::Error& e) {
      throw io::InputError(
          file, 0, fmt::format("'model.{}': {}", side == &s.truth ? "truth" : "filter", e.what()));
    }
  }
  return s;
}

}  // namespace cmkf::mc
