// The report's configuration and provenance section: the campaign, the model (names, sizes,
// rates) and its truth and filter matrices side by side with the differences highlighted, the
// seed scenario's named parameters, and the provenance of the build that ran it.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "cmkf/format/csv.hpp"
#include "report_builder.hpp"
#include "report_text.hpp"

namespace cmkf::reports::detail {

namespace {

using Row = std::vector<Cell>;

void add_row(TableBlock& t, const std::string& k, const std::string& v,
             const std::string& cls = {}) {
  t.rows.push_back({cell(k), cell(v, cls)});
}

std::string names_text(const std::vector<std::string>& v) {
  return v.empty() ? std::string("none") : fmt::format("{} ({})", v.size(), fmt::join(v, ", "));
}

std::string matrix_text(const Eigen::MatrixXd& m) {
  if (m.size() == 0) return fmt::format("{}×{} (empty)", m.rows(), m.cols());
  std::vector<std::string> rows;
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    std::vector<std::string> r;
    for (Eigen::Index k = 0; k < m.cols(); ++k) r.push_back(shortest(m(i, k)));
    rows.push_back(join(r, ", "));
  }
  return "[" + join(rows, "; ") + "]";
}

bool same(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
}

// Flattens an object into dotted keys (profile.radius), keeping nlohmann's sorted order.
void flatten(const nlohmann::json& j, const std::string& prefix,
             std::vector<std::pair<std::string, const nlohmann::json*>>& out) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string key = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it->is_object())
      flatten(*it, key, out);
    else
      out.emplace_back(key, &*it);
  }
}

std::string json_text(const nlohmann::json* j) {
  if (!j) return "—";
  if (j->is_string()) return j->get<std::string>();
  if (j->is_number_float()) return shortest(j->get<double>());
  if (j->is_array()) {
    std::string s = "[";
    for (std::size_t i = 0; i < j->size(); ++i) {
      if (i) s += ", ";
      s += json_text(&(*j)[i]);
    }
    return s + "]";
  }
  return j->dump();
}

}  // namespace

void Builder::model_table() {
  const auto& info = in.campaign.info;
  const auto& l = info.layout;
  TableBlock t{{"Item", "Value"}, {}, {}};
  add_row(t, "model",
          info.kind == "seed" ? "the built-in seed scenario"
                              : fmt::format("model file '{}'", info.name));
  add_row(t, "states (n, NEES dof)", names_text(l.states));
  add_row(t, "measured components (m, NIS dof)", names_text(l.measurements));
  add_row(t, "noise parameters θ (p)", names_text(l.parameters));
  if (!l.raw_extra.empty())
    add_row(t, "extra raw columns", fmt::format("{}", fmt::join(l.raw_extra, ", ")));
  add_row(t, "inputs", std::to_string(info.truth.B.cols()));
  add_row(t, "time step dt [s]", shortest(info.dt));
  add_row(t, "measurement",
          info.measure_every == 1 ? std::string("every step")
                                  : fmt::format("every {} steps ({} s)", info.measure_every,
                                                shortest(info.dt * info.measure_every)));
  add_row(t, "duration [s]", fmt::format("{} ({} steps)", shortest(info.duration), info.steps));
  add_row(
      t, "estimator",
      fmt::format("{}{}", info.estimator, info.adaptive ? " (estimates θ online)" : " (θ fixed)"));
  std::vector<std::string> cps;
  for (const double c : info.checkpoints) cps.push_back(shortest(c));
  add_row(t, "checkpoints [s]", cps.empty() ? std::string("none") : join(cps, ", "));
  add_row(t, "whiteness lags", fmt::format("1 to {}", l.lags));
  doc.blocks.emplace_back(Heading{3, "model", "Model"});
  doc.blocks.emplace_back(std::move(t));
}

void Builder::matrix_table() {
  const auto& info = in.campaign.info;
  const io::ModelMatrices& tr = info.truth;
  const io::ModelMatrices& fi = info.filter;
  TableBlock t{{"Matrix", "Truth (simulation)", "Filter (model)", "Note"}, {}, "params"};
  auto row = [&](const std::string& name, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                 bool expected_to_differ, const std::string& differ_note) {
    const bool differ = !same(a, b);
    const bool flag = differ && !expected_to_differ;
    const std::string cls = flag ? "mismatch" : "";
    t.rows.push_back({cell({code(name)}), cell(matrix_text(a), cls),
                      cell(differ ? matrix_text(b) : std::string("same as the truth"), cls),
                      cell(differ ? differ_note : std::string(), cls)});
  };
  const std::string mismatch = "the filter's model differs from the simulated truth";
  row("F", tr.F, fi.F, false, mismatch);
  row("B", tr.B, fi.B, false, mismatch);
  row("H", tr.H, fi.H, false, mismatch);
  row("Q0", tr.Q0, fi.Q0, false, mismatch);
  for (std::size_t i = 0; i < tr.Phi.size() && i < fi.Phi.size(); ++i)
    row(fmt::format("Phi[{}] ({})", i, info.layout.parameters[i]), tr.Phi[i], fi.Phi[i], false,
        mismatch);
  row("R", tr.R, fi.R, false, mismatch);
  // The filter's theta is its initial guess theta0 when it estimates theta online.
  row("θ", tr.theta, fi.theta, info.adaptive,
      info.adaptive ? "filter value is the initial guess θ0; the filter estimates θ online"
                    : "the filter uses fixed θ that differ from the truth");
  add_section(
      doc, 3, "matrices", "Truth and filter matrices",
      {text("The model as simulated and as the filter assumes it, at the base step dt: "
            "x⁺ = F x + B u + ξ, z = H x + η, Cov(ξ) = Q0 + Σ θ_i Phi_i, Cov(η) = R "
            "(campaign.json). Highlighted rows (marked ≠ in the Markdown version) are where the "
            "filter's model differs from the simulated truth.")},
      "note");
  doc.blocks.emplace_back(std::move(t));
}

void Builder::seed_parameter_table(const JsonView& config) {
  static const std::map<std::string, std::string> kUnits = {{"S_v", "m²/s³"},
                                                            {"sigma_ss", "m/s²"},
                                                            {"tau", "s"},
                                                            {"R_diag", "m², m²/s², m², m²/s²"},
                                                            {"profile.radius", "m"},
                                                            {"profile.period", "s"},
                                                            {"fix_delay", "steps"}};
  std::vector<std::pair<std::string, const nlohmann::json*>> truth, filter;
  if (const auto t = config.find("truth"); t && t->is_object()) flatten(t->json(), "", truth);
  if (const auto f = config.find("filter"); f && f->is_object()) flatten(f->json(), "", filter);
  auto get = [](const auto& v, const std::string& k) -> const nlohmann::json* {
    for (const auto& [key, j] : v)
      if (key == k) return j;
    return nullptr;
  };
  const bool adaptive = in.campaign.info.adaptive;
  TableBlock tab{
      {"Parameter", "Truth (simulation)", "Filter (model)", "Unit", "Note"}, {}, "params"};
  std::set<std::string> done;
  auto row = [&](const std::string& name, const std::string& tv, const std::string& fv,
                 const std::string& unit, bool mismatch, const std::string& note) {
    const std::string cls = mismatch ? "mismatch" : "";
    tab.rows.push_back(
        {cell({code(name)}), cell(tv, cls), cell(fv, cls), cell(unit), cell(note, cls)});
  };
  // Paired parameters (the filter's S_v0 is its initial guess of the truth's S_v).
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"S_v", "S_v0"}, {"sigma_ss", "sigma_ss"}, {"tau", "tau"}, {"R_diag", "R_diag"}};
  for (const auto& [tk, fk] : pairs) {
    const auto* tj = get(truth, tk);
    const auto* fj = get(filter, fk);
    if (!tj && !fj) continue;
    done.insert("t:" + tk);
    done.insert("f:" + fk);
    const bool differ = !tj || !fj || *tj != *fj;
    std::string note;
    bool flag = differ;
    if (tk == "S_v") {
      if (adaptive) {
        flag = false;
        note = "filter value is the initial guess S_v0; the filter estimates S_v online";
      } else if (differ) {
        note = "the filter uses a fixed, wrong S_v";
      }
    } else if (differ) {
      note = "the filter's model differs from the simulated truth";
    }
    row(tk == fk ? tk : tk + " / " + fk, json_text(tj), json_text(fj),
        kUnits.count(tk) ? kUnits.at(tk) : "", flag, note);
  }
  // Truth-only entries, with the filter's implicit assumption where there is one.
  for (const auto& [k, j] : truth) {
    if (done.count("t:" + k)) continue;
    if (k == "vrw_shape") {
      const std::string v = lower(json_text(j));
      row(k, json_text(j), "gaussian (assumed)", "", v.find("gauss") == std::string::npos,
          v.find("gauss") == std::string::npos ? "injected fault: non-Gaussian sensor noise" : "");
    } else if (k == "fix_delay") {
      const bool fault = j->is_number() && j->get<double>() != 0.0;
      row(k, json_text(j), "0 (assumed)", kUnits.at(k), fault,
          fault ? "injected fault: fixes arrive late" : "");
    } else {
      row(k, json_text(j), "— (truth only)", kUnits.count(k) ? kUnits.at(k) : "", false, "");
    }
  }
  for (const auto& [k, j] : filter) {
    if (done.count("f:" + k)) continue;
    if (k == "qa_form") {
      const bool paper = json_text(j) == "paper";
      row(k, "note form (T³/4)", json_text(j), "", paper,
          paper ? "the filter uses the seed paper's T³/3 entry; the simulated sensor noise "
                  "enters with T³/4 (docs/math.md, The seed model and the Q_a correction)"
                : "Q_a per axis S_v [T³/4, T²/2; T²/2, T]");
    } else {
      row(k, "— (filter only)", json_text(j), "", false, "");
    }
  }
  doc.blocks.emplace_back(Heading{3, "parameters", "Scenario and filter parameters"});
  if (tab.rows.empty()) {
    doc.blocks.emplace_back(
        Paragraph{{text("Parameters: not recorded in campaign.json.")}, "note"});
    return;
  }
  doc.blocks.emplace_back(
      Paragraph{{text("The seed scenario's named parameters, truth and filter side by side; "
                      "highlighted rows (marked ≠ in the Markdown version) are where the filter's "
                      "model differs from the simulated truth.")},
                "note"});
  doc.blocks.emplace_back(std::move(tab));
}

void Builder::configuration() {
  const JsonView root = campaign_root();
  doc.blocks.emplace_back(Heading{2, "configuration", "Configuration and provenance"});
  const auto config = root.find("config");
  const auto& info = in.campaign.info;

  TableBlock gen{{"Item", "Value"}, {}, {}};
  if (config) {
    add_row(gen, "scenario source", text_or(config->find("source"), kNotRecorded));
    if (const auto ov = config->find("overrides"); ov && ov->is_array() && ov->size() > 0) {
      std::vector<std::string> v;
      for (std::size_t i = 0; i < ov->size(); ++i) v.push_back("--set " + ov->at(i).text());
      add_row(gen, "overrides", join(v, " "));
    } else {
      add_row(gen, "overrides", "none");
    }
  }
  add_row(gen, "seed", std::to_string(info.seed));
  add_row(gen, "runs", std::to_string(info.runs));
  if (root.has("shard")) {
    const JsonView sh = root.at("shard");
    if (sh.is_null())
      add_row(gen, "shards", "not sharded (one process ran every run)");
    else
      add_row(gen, "shards",
              fmt::format("shard index {} of {}", text_or(sh.find("index"), kNotRecorded),
                          text_or(sh.find("count"), kNotRecorded)));
  } else {
    add_row(gen, "shards", kNotRecorded);
  }
  if (config)
    if (const auto camp = config->find("campaign"); camp && camp->is_object())
      for (auto it = camp->json().begin(); it != camp->json().end(); ++it) {
        const std::string k = it.key();
        // Shown above from the model description.
        if (k == "runs" || k == "seed" || k == "checkpoints") continue;
        add_row(gen, "campaign." + k, camp->at(k).text());
      }
  doc.blocks.emplace_back(Heading{3, "campaign", "Campaign"});
  doc.blocks.emplace_back(std::move(gen));

  model_table();
  matrix_table();
  if (in.campaign.is_seed() && config) seed_parameter_table(*config);
  provenance();
}

void Builder::provenance() {
  const JsonView root = campaign_root();
  doc.blocks.emplace_back(Heading{3, "provenance", "Provenance"});
  const auto prov = root.find("provenance");
  if (!prov || !prov->is_object()) {
    doc.blocks.emplace_back(
        Paragraph{{text("Provenance: not recorded in campaign.json.")}, "note"});
    return;
  }
  // The build from campaign.json; the execution (host, times, command) from run.json.
  const JsonView run = run_root();
  const std::set<std::string> run_keys{"host", "start_time", "end_time", "command"};
  const auto find = [&](const std::string& k) {
    return run_keys.count(k) ? run.find(k) : prov->find(k);
  };
  TableBlock pt{{"Item", "Value"}, {}, {}};
  const std::vector<std::pair<const char*, const char*>> known = {
      {"git_commit", "git commit"}, {"git_dirty", "uncommitted changes (dirty tree)"},
      {"compiler", "compiler"},     {"flags", "compiler flags"},
      {"build_type", "build type"}, {"host", "host"},
      {"start_time", "started"},    {"end_time", "finished"}};
  std::set<std::string> shown{"dependencies", "command"};
  for (const auto& [k, label] : known) {
    shown.insert(k);
    const auto v = find(k);
    if (std::string_view(k) == "git_dirty" && v && v->json().is_boolean()) {
      const bool dirty = v->boolean();
      add_row(pt, label,
              dirty ? "yes: the build had uncommitted changes, so the commit alone does not "
                      "reproduce it"
                    : "no",
              dirty ? "mismatch" : "");
    } else {
      add_row(pt, label, text_or(v, kNotRecorded));
    }
  }
  for (auto it = prov->json().begin(); it != prov->json().end(); ++it)
    if (!shown.count(it.key())) add_row(pt, it.key(), prov->at(it.key()).text());
  doc.blocks.emplace_back(std::move(pt));

  if (const auto deps = prov->find("dependencies");
      deps && deps->is_object() && !deps->json().empty()) {
    TableBlock dt{{"Dependency", "Version"}, {}, {}};
    for (auto it = deps->json().begin(); it != deps->json().end(); ++it)
      dt.rows.push_back({cell({code(it.key())}), cell(deps->at(it.key()).text())});
    doc.blocks.emplace_back(Paragraph{{text("Dependency versions:")}, {}});
    doc.blocks.emplace_back(std::move(dt));
  } else {
    doc.blocks.emplace_back(Paragraph{{text("Dependency versions: not recorded.")}, "note"});
  }

  doc.blocks.emplace_back(
      Paragraph{{text("The exact command that reproduces this campaign (run from the "
                      "repository at the commit above):")},
                {}});
  const auto cmd = find("command");
  if (!cmd) {
    doc.blocks.emplace_back(Paragraph{{text("Command: not recorded.")}, "note"});
  } else if (cmd->is_array()) {
    std::vector<std::string> words;
    for (std::size_t i = 0; i < cmd->size(); ++i) words.push_back(shell_word(cmd->at(i).text()));
    doc.blocks.emplace_back(Pre{join(words, " ")});
  } else {
    doc.blocks.emplace_back(Pre{cmd->text()});
  }
}

}  // namespace cmkf::reports::detail
