// Reading a model file's [model], [truth] and [filter] tables (docs/model-files.md): names,
// matrices with their shapes, the input sequence and the truth source. Every value is checked
// for type, shape and range here, at its own node; the checks that need the whole model are in
// model_validation.cpp.
#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <filesystem>
#include <set>

#include "cmkf/seed_model.hpp"
#include "model_file.hpp"
#include "scenario_tables.hpp"

namespace cmkf::mc::detail {

void fail_at_node(const toml::node* n, const toml::node& fallback, const std::string& source,
                  const std::string& what) {
  fail_at(n ? *n : fallback, source, what);
}

std::string error_text(const std::exception& e) {
  std::string w = e.what();
  if (const auto at = w.rfind(" (in "); at != std::string::npos) w.resize(at);
  return w;
}

namespace {

// Sizes fixed by the name lists.
struct Dims {
  Eigen::Index n = 0, u = 0, m = 0, p = 0;
};

// One side being read: its matrices and where they came from.
struct Side {
  io::ModelMatrices m;
  VectorX x0;
  MatrixX P0;
  SideNodes at;
};

// ---- names -------------------------------------------------------------------------------

bool valid_name(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
  });
}

// A list of names: letters, digits and '_' (they become parts of CSV column names), distinct.
std::vector<std::string> read_names(TableReader& r, const toml::node& table, const char* key,
                                    bool required, bool allow_empty) {
  const std::string name = fmt::format("model.{}", key);
  const toml::node* n = r.find(key);
  if (!n) {
    if (required) fail_at(table, r.source(), fmt::format("{} is required", name));
    return {};
  }
  const toml::array* a = n->as_array();
  if (!a) fail_at(*n, r.source(), fmt::format("{} must be an array of names", name));
  if (a->empty() && !allow_empty)
    fail_at(*n, r.source(), fmt::format("{} must name at least one entry", name));
  std::vector<std::string> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    const auto v = e.value<std::string>();
    if (!e.is_string() || !v || !valid_name(*v))
      fail_at(e, r.source(),
              fmt::format("{}[{}] must be a name of letters, digits and '_'", name, i));
    if (std::find(out.begin(), out.end(), *v) != out.end())
      fail_at(e, r.source(), fmt::format("{} lists \"{}\" twice", name, *v));
    out.push_back(*v);
  }
  return out;
}

// ---- numbers, vectors, matrices ----------------------------------------------------------

// Every number of a model file (matrix and vector entries, theta, input amplitudes) is at
// most this in magnitude: squares, products and sums over the longest run (2^40 steps) stay
// finite. A theta or an input amplitude of 1e300 used to pass validation and overflow in the
// middle of the campaign.
constexpr double kMaxModelNumber = 1e100;

double read_number(const toml::node& n, const std::string& name, const std::string& src) {
  if (!n.is_number()) fail_at(n, src, fmt::format("{} must be a number", name));
  const double v = *n.value<double>();
  if (!std::isfinite(v)) fail_at(n, src, fmt::format("{} must be finite, got {}", name, v));
  if (std::abs(v) > kMaxModelNumber)
    fail_at(n, src,
            fmt::format("{} = {} is beyond +-1e100, the bound that keeps the arithmetic finite",
                        name, v));
  return v;
}

const toml::array& read_array(const toml::node& n, const std::string& name, const std::string& src,
                              Eigen::Index size, const char* per) {
  const toml::array* a = n.as_array();
  if (!a) fail_at(n, src, fmt::format("{} must be an array of {} numbers ({})", name, size, per));
  if (static_cast<Eigen::Index>(a->size()) != size)
    fail_at(n, src, fmt::format("{} has {} entries, expected {} ({})", name, a->size(), size, per));
  return *a;
}

VectorX read_vector(const toml::node& n, const std::string& name, const std::string& src,
                    Eigen::Index size, const char* per) {
  const toml::array& a = read_array(n, name, src, size, per);
  VectorX v(size);
  for (Eigen::Index i = 0; i < size; ++i)
    v(i) = read_number(*a.get(static_cast<std::size_t>(i)), fmt::format("{}[{}]", name, i), src);
  return v;
}

// What the rows and columns of a matrix count, for messages.
struct Shape {
  Eigen::Index rows, cols;
  const char* rows_per;
  const char* cols_per;
};

MatrixX read_matrix(const toml::node& n, const std::string& name, const std::string& src,
                    const Shape& s) {
  const toml::array* a = n.as_array();
  if (!a)
    fail_at(n, src,
            fmt::format("{} must be a {}x{} matrix (an array of rows)", name, s.rows, s.cols));
  if (static_cast<Eigen::Index>(a->size()) != s.rows)
    fail_at(n, src,
            fmt::format("{} has {} rows, expected {} ({})", name, a->size(), s.rows, s.rows_per));
  MatrixX m(s.rows, s.cols);
  for (Eigen::Index i = 0; i < s.rows; ++i) {
    const toml::node& row = *a->get(static_cast<std::size_t>(i));
    const std::string rname = fmt::format("{}[{}]", name, i);
    const toml::array* ra = row.as_array();
    if (!ra) fail_at(row, src, fmt::format("{} must be an array of {} numbers", rname, s.cols));
    if (static_cast<Eigen::Index>(ra->size()) != s.cols)
      fail_at(row, src,
              fmt::format("{} has {} entries, expected {} ({}): rows of different lengths", rname,
                          ra->size(), s.cols, s.cols_per));
    for (Eigen::Index j = 0; j < s.cols; ++j)
      m(i, j) =
          read_number(*ra->get(static_cast<std::size_t>(j)), fmt::format("{}[{}]", rname, j), src);
  }
  return m;
}

// ---- one side's matrices -----------------------------------------------------------------

constexpr const char* kPerState = "one per state";
constexpr const char* kPerInput = "one per input";
constexpr const char* kPerMeasurement = "one per measurement";

// A matrix's rows or columns: which model size they count, and its name for messages.
struct Extent {
  Eigen::Index Dims::*size;
  const char* per;
};
constexpr Extent kStates{&Dims::n, kPerState};
constexpr Extent kInputs{&Dims::u, kPerInput};
constexpr Extent kMeasurements{&Dims::m, kPerMeasurement};

template <MatrixX io::ModelMatrices::*M>
MatrixX& model_matrix(Side& s) {
  return s.m.*M;
}
MatrixX& initial_covariance(Side& s) { return s.P0; }

// The matrix keys a [model], [truth] or [filter] table may give, with their shapes; each
// replaces what the side had (the [model] value, for a [truth]/[filter] override).
struct MatrixKey {
  const char* key;
  Extent rows, cols;
  MatrixX& (*target)(Side&);
  const toml::node* SideNodes::*node;

  Shape shape(const Dims& d) const { return Shape{d.*rows.size, d.*cols.size, rows.per, cols.per}; }
};

const MatrixKey kMatrixKeys[] = {
    {"B", kStates, kInputs, model_matrix<&io::ModelMatrices::B>, &SideNodes::B},
    {"H", kMeasurements, kStates, model_matrix<&io::ModelMatrices::H>, &SideNodes::H},
    {"Q0", kStates, kStates, model_matrix<&io::ModelMatrices::Q0>, &SideNodes::Q0},
    {"R", kMeasurements, kMeasurements, model_matrix<&io::ModelMatrices::R>, &SideNodes::R},
    {"P0", kStates, kStates, initial_covariance, &SideNodes::P0},
};

// Reads the matrix keys present in table `t` (dotted path `prefix`) into `side`.
void read_side_keys(TableReader& r, const std::string& prefix, const Dims& d, double dt,
                    Side& side) {
  const std::string& src = r.source();
  const toml::node* F = r.find("F");
  const toml::node* A = r.find("A");
  if (F && A)
    fail_at(*A, src, fmt::format("give either {0}F or {0}A (F = expm(A dt)), not both", prefix));
  const Shape square{d.n, d.n, kPerState, kPerState};
  if (F) {
    side.m.F = read_matrix(*F, prefix + "F", src, square);
    side.at.F = F;
  }
  if (A) {
    const MatrixX a = read_matrix(*A, prefix + "A", src, square);
    const MatrixX f = (a * dt).exp();
    if (!f.allFinite())
      fail_at(*A, src, fmt::format("expm({}A dt) is not finite (dt = {} s)", prefix, dt));
    side.m.F = f;
    side.at.F = A;
  }
  for (const auto& k : kMatrixKeys) {
    const toml::node* n = r.find(k.key);
    if (!n) continue;
    if (std::string_view(k.key) == "B" && d.u == 0)
      fail_at(*n, src, fmt::format("{}B is given, but model.inputs is empty", prefix));
    k.target(side) = read_matrix(*n, prefix + k.key, src, k.shape(d));
    side.at.*k.node = n;
  }
  if (const toml::node* n = r.find("Phi")) {
    const toml::array* a = n->as_array();
    if (!a || static_cast<Eigen::Index>(a->size()) != d.p)
      fail_at(*n, src,
              fmt::format("{}Phi must be an array of {} matrices (one per parameter), got {}",
                          prefix, d.p, a ? fmt::format("{}", a->size()) : std::string("none")));
    side.m.Phi.clear();
    side.at.Phi_i.clear();
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& e = *a->get(i);
      side.m.Phi.push_back(read_matrix(e, fmt::format("{}Phi[{}]", prefix, i), src, square));
      side.at.Phi_i.push_back(&e);
    }
    side.at.Phi = n;
  }
  if (const toml::node* n = r.find("x0")) {
    side.x0 = read_vector(*n, prefix + "x0", src, d.n, kPerState);
    side.at.x0 = n;
  }
}

// theta (truth, >= 0) or theta0 (filter, > 0: the estimators need a positive start).
VectorX read_theta(TableReader& r, const toml::node& table, const char* key,
                   const std::string& prefix, const Dims& d, bool positive, SideNodes& at) {
  const toml::node* n = r.find(key);
  if (!n) fail_at(table, r.source(), fmt::format("{}{} is required", prefix, key));
  const VectorX v = read_vector(*n, prefix + key, r.source(), d.p, "one per parameter");
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (positive ? !(v(i) > 0.0) : !(v(i) >= 0.0))
      fail_at(*n->as_array()->get(static_cast<std::size_t>(i)), r.source(),
              fmt::format("{}{}[{}] must be {} 0, got {}", prefix, key, i,
                          positive ? ">" : ">=", v(i)));
  at.theta = n;
  return v;
}

// ---- the input sequence --------------------------------------------------------------------

struct InputContext {
  TableReader& r;
  const Dims& d;
  ParsedModel& pm;
};

std::vector<double> input_values(InputContext& c, const char* key, bool required, double lo,
                                 bool lo_open, double fallback) {
  const std::string name = fmt::format("model.input.{}", key);
  const toml::node* n = c.r.find(key);
  if (!n) {
    if (required) fail_at(*c.pm.input_kind, c.r.source(), fmt::format("{} is required", name));
    return std::vector<double>(static_cast<std::size_t>(c.d.u), fallback);
  }
  const VectorX v = read_vector(*n, name, c.r.source(), c.d.u, kPerInput);
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (lo_open ? !(v(i) > lo) : !(v(i) >= lo))
      fail_at(*n->as_array()->get(static_cast<std::size_t>(i)), c.r.source(),
              fmt::format("{}[{}] must be {} {}, got {}", name, i, lo_open ? ">" : ">=", lo, v(i)));
  return {v.data(), v.data() + v.size()};
}

constexpr double kAny = -1e300;

struct InputKind {
  const char* name;
  InputSequence::Kind kind;
  void (*read)(InputContext&, InputSequence&);
};

const InputKind kInputKinds[] = {
    {"zero", InputSequence::Kind::Zero, [](InputContext&, InputSequence&) {}},
    {"constant", InputSequence::Kind::Constant,
     [](InputContext& c, InputSequence& in) {
       in.offset = input_values(c, "offset", true, kAny, false, 0.0);
     }},
    {"sine", InputSequence::Kind::Sine,
     [](InputContext& c, InputSequence& in) {
       in.amplitude = input_values(c, "amplitude", true, kAny, false, 0.0);
       in.period = input_values(c, "period", true, 0.0, true, 0.0);
       in.phase = input_values(c, "phase", false, kAny, false, 0.0);
       in.offset = input_values(c, "offset", false, kAny, false, 0.0);
     }},
    {"file", InputSequence::Kind::File,
     [](InputContext& c, InputSequence& in) {
       if (!c.r.string("file", in.file) || in.file.empty())
         fail_at_node(c.pm.input_kind, *c.pm.input_kind, c.r.source(),
                      "model.input.file (a CSV t,<inputs>) is required for kind \"file\"");
       c.pm.input_file = c.r.find("file");
       const std::filesystem::path p(in.file);
       c.pm.input_path = p.is_absolute()
                             ? p.string()
                             : (std::filesystem::path(c.pm.spec.source).parent_path() / p).string();
     }},
};

void read_input(TableReader& mr, const Dims& d, ParsedModel& pm) {
  InputSequence& in = pm.spec.input;
  in.inputs = static_cast<int>(d.u);
  in.samples.resize(0, d.u);  // a file's rows are loaded at validation
  const toml::table* t = mr.table("input");
  if (!t) return;
  TableReader r(*t, "model.input.", mr.source());
  std::string kind;
  if (!r.string("kind", kind))
    fail_at(*t, mr.source(),
            "model.input.kind is required (\"zero\", \"constant\", \"sine\" or "
            "\"file\")");
  pm.input_kind = t->get("kind");
  const auto* k = std::find_if(std::begin(kInputKinds), std::end(kInputKinds),
                               [&](const InputKind& x) { return kind == x.name; });
  if (k == std::end(kInputKinds))
    fail_at(*pm.input_kind, mr.source(),
            fmt::format("model.input.kind must be \"zero\", \"constant\", \"sine\" or \"file\", "
                        "got \"{}\"",
                        kind));
  if (d.u == 0 && k->kind != InputSequence::Kind::Zero)
    fail_at(*pm.input_kind, mr.source(),
            fmt::format("model.input.kind = \"{}\", but model.inputs is empty", kind));
  in.kind = k->kind;
  InputContext c{r, d, pm};
  k->read(c, in);
  r.finish();
}

// ---- the truth source ------------------------------------------------------------------------

struct TruthReaderContext {
  TableReader& r;
  const toml::node& table;
  const Dims& d;
  double dt;
  ParsedModel& pm;
  Side& truth;
};

// The seed simulator's fixed sizes (seed_model.hpp).
void require_seed_sizes(TruthReaderContext& c) {
  const Dims& d = c.d;
  if (d.n != seed::kStates || d.m != seed::kMeasurements || d.u != seed::kInputs || d.p != 2)
    fail_at(*c.pm.truth_simulator, c.r.source(),
            fmt::format("truth.simulator = \"seed-planar\" needs the seed's sizes: {} states, {} "
                        "measurements, {} inputs, 2 parameters (S_v per axis); the model has {}, "
                        "{}, {}, {}",
                        seed::kStates, seed::kMeasurements, seed::kInputs, d.n, d.m, d.u, d.p));
}

struct TruthSimulator {
  const char* name;
  TruthSource source;
  void (*read)(TruthReaderContext&);
};

const TruthSimulator kTruthSimulators[] = {
    {"lti", TruthSource::Lti,
     [](TruthReaderContext& c) {
       c.truth.m.theta = read_theta(c.r, c.table, "theta", "truth.", c.d, false, c.truth.at);
       read_side_keys(c.r, "truth.", c.d, c.dt, c.truth);
     }},
    {"seed-planar", TruthSource::SeedPlanar,
     [](TruthReaderContext& c) {
       require_seed_sizes(c);
       if (c.pm.input_kind)
         fail_at(*c.pm.input_kind, c.r.source(),
                 "[model.input] is not used with truth.simulator = \"seed-planar\": the "
                 "simulator provides the measured inputs");
       seed::TruthParameters& tp = c.pm.spec.seed_truth;
       tp.dt = c.dt;
       if (const toml::table* st = c.r.table("seed"))
         read_seed_truth(*st, "truth.seed.", c.r.source(), tp);
       // The truth's LTI form, for the Cramer-Rao bound: the seed model with the truth's tau,
       // sigma_ss and fix noise, and the corrected Q_a of docs/math.md (sensor noise on the
       // increment: the simulator's VRW; docs/model-files.md, "The seed as a model file").
       seed::FilterParameters fp;
       fp.dt = c.dt;
       fp.tau = tp.tau;
       fp.sigma_ss = tp.sigma_ss;
       fp.R_diag = tp.R_diag;
       fp.qa_form = seed::QaForm::Note;
       const DynamicModel tm = to_dynamic(seed::make_model(fp));
       c.truth.m.F = tm.F();
       c.truth.m.B = tm.B();
       c.truth.m.H = tm.H();
       c.truth.m.Q0 = tm.Q0();
       c.truth.m.Phi.assign(tm.Phi().begin(), tm.Phi().end());
       c.truth.m.R = tm.R();
       c.truth.m.theta = Eigen::Vector2d(tp.S_v[0], tp.S_v[1]);
       c.truth.at = SideNodes{};  // computed, not given: errors go to truth.simulator
     }},
};

const toml::node* default_node(const toml::node* n, const toml::node* fallback) {
  return n ? n : fallback;
}

}  // namespace

ParsedModel read_model_file(TableReader& top, const toml::table& root, Scenario& s) {
  ParsedModel pm;
  ModelSpec& spec = pm.spec;
  const std::string& src = top.source();
  spec.source = s.source;
  spec.name = std::filesystem::path(s.source).stem().string();
  spec.dt = s.dt;
  pm.duration = root.get("duration");

  // [model]
  const toml::table* mt = top.table("model");
  pm.model_table = mt;
  TableReader mr(*mt, "model.", src);
  spec.states = read_names(mr, *mt, "states", true, false);
  spec.inputs = read_names(mr, *mt, "inputs", false, true);
  spec.measurements = read_names(mr, *mt, "measurements", true, false);
  spec.parameters = read_names(mr, *mt, "parameters", true, false);
  const Dims d{static_cast<Eigen::Index>(spec.states.size()),
               static_cast<Eigen::Index>(spec.inputs.size()),
               static_cast<Eigen::Index>(spec.measurements.size()),
               static_cast<Eigen::Index>(spec.parameters.size())};
  if (const toml::node* n = mr.find("state_units")) {
    const toml::array* a = n->as_array();
    if (!a || static_cast<Eigen::Index>(a->size()) != d.n)
      fail_at(*n, src,
              fmt::format("model.state_units must be an array of {} strings (one per "
                          "state)",
                          d.n));
    for (std::size_t i = 0; i < a->size(); ++i) {
      const auto v = a->get(i)->value<std::string>();
      if (!a->get(i)->is_string() || !v)
        fail_at(*a->get(i), src, fmt::format("model.state_units[{}] must be a string", i));
      spec.state_units.push_back(*v);
    }
  }
  // measure_every: one interval for every component, or one per component (docs/model-files.md,
  // "Keys"): then the epochs' grid is their greatest common divisor, and an epoch measures the
  // components whose interval divides its step.
  std::int64_t every = 1;
  const toml::node* every_node = mt->get("measure_every");
  if (every_node && every_node->is_array()) {
    const toml::array& a = *every_node->as_array();
    mr.find("measure_every");
    if (static_cast<Eigen::Index>(a.size()) != d.m)
      fail_at(*every_node, src,
              fmt::format("model.measure_every must be an integer or an array of {} integers "
                          "(one per measurement)",
                          d.m));
    std::int64_t g = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const auto v = a.get(i)->value<std::int64_t>();
      if (!a.get(i)->is_integer() || !v || *v < 1 || *v > 1000000)
        fail_at(*a.get(i), src,
                fmt::format("model.measure_every[{}] must be an integer in [1, 1000000]", i));
      spec.component_every.push_back(static_cast<int>(*v));
      g = std::gcd(g, *v);
    }
    every = g;
    pm.measure_every = every_node;
  } else if (mr.integer("measure_every", every, 1, 1000000)) {
    pm.measure_every = every_node;
  }
  spec.measure_every = static_cast<int>(every);

  Side base;
  base.m.B = MatrixX::Zero(d.n, d.u);
  base.m.Q0 = MatrixX::Zero(d.n, d.n);
  read_side_keys(mr, "model.", d, s.dt, base);
  read_input(mr, d, pm);
  mr.finish();  // an unknown key is reported before a missing one (it may be a misspelling)
  // Required in [model] (the truth and the filter share them unless they override).
  struct Required {
    const char* key;
    const toml::node* given;
  };
  const Required required[] = {{"F (or A)", base.at.F}, {"H", base.at.H},   {"Phi", base.at.Phi},
                               {"R", base.at.R},        {"x0", base.at.x0}, {"P0", base.at.P0}};
  for (const auto& q : required)
    if (!q.given) fail_at(*mt, src, fmt::format("model.{} is required", q.key));
  if (d.u > 0 && !base.at.B)
    fail_at(*mt, src,
            fmt::format("model.B is required: the model has {} input{}", d.u, d.u == 1 ? "" : "s"));

  // [truth]
  Side truth = base;
  const toml::table* tt = top.table("truth");
  if (!tt) fail_at(root, src, "a model file needs a [truth] table (truth.theta at least)");
  {
    TableReader tr(*tt, "truth.", src);
    std::string sim = "lti";
    if (tr.string("simulator", sim)) pm.truth_simulator = tt->get("simulator");
    const auto* ts = std::find_if(std::begin(kTruthSimulators), std::end(kTruthSimulators),
                                  [&](const TruthSimulator& x) { return sim == x.name; });
    if (ts == std::end(kTruthSimulators))
      fail_at(*pm.truth_simulator, src,
              fmt::format("truth.simulator must be \"lti\" or \"seed-planar\", got \"{}\"", sim));
    spec.truth_source = ts->source;
    TruthReaderContext c{tr, *tt, d, s.dt, pm, truth};
    ts->read(c);
    tr.finish();
  }

  // [filter]
  Side filter = base;
  const toml::table* ft = top.table("filter");
  if (!ft) fail_at(root, src, "a model file needs a [filter] table (filter.theta0 at least)");
  {
    TableReader fr(*ft, "filter.", src);
    filter.m.theta = read_theta(fr, *ft, "theta0", "filter.", d, true, filter.at);
    read_estimators(fr, *ft, s.filter, s.notes);
    pm.estimator = ft->get("estimator");
    read_side_keys(fr, "filter.", d, s.dt, filter);
    fr.finish();
  }

  spec.truth = std::move(truth.m);
  spec.filter = std::move(filter.m);
  spec.x0 = truth.x0;
  spec.P0 = truth.P0;
  spec.filter_x0 = filter.x0;
  spec.filter_P0 = filter.P0;
  pm.base = base.at;
  pm.truth = truth.at;
  pm.filter = filter.at;
  // A computed truth side reports its errors at truth.simulator.
  if (spec.truth_source == TruthSource::SeedPlanar) pm.truth.theta = pm.truth_simulator;
  pm.truth_simulator = default_node(pm.truth_simulator, tt);
  return pm;
}

}  // namespace cmkf::mc::detail
