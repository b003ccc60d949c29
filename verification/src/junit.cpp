// evidence.json's check table as JUnit XML (cmkf/verification/junit.hpp). The structure is
// the common JUnit schema's, the one Jenkins and GitLab read; docs/schemas/junit.xsd holds
// exactly what is written here, and the tests validate against it.
#include "cmkf/verification/junit.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string_view>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/output_dir.hpp"
#include "cmkf/format/xml_text.hpp"

namespace cmkf::verification {

namespace {

// A character XML 1.0 cannot carry even as a reference (a control character other than tab,
// newline and carriage return, U+FFFE, U+FFFF) or a byte that is not UTF-8 is written
// visibly, as \xNN or \u{XXXX}, so that the document stays well-formed and nothing is lost
// silently. In an attribute value tab, newline and carriage return are character references
// (a parser turns them into spaces otherwise); in text only the carriage return is (a parser
// drops it before a newline otherwise).
void append_escaped(std::string& out, std::string_view s, bool attribute) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto b = static_cast<unsigned char>(s[i]);
    if (b < 0x80) {
      if (const char* entity = io::xml_entity(s[i]))
        out += entity;
      else if (b == '\t')
        out += attribute ? "&#9;" : "\t";
      else if (b == '\n')
        out += attribute ? "&#10;" : "\n";
      else if (b == '\r')
        out += "&#13;";
      else if (b < 0x20)
        out += fmt::format("\\x{:02x}", b);
      else
        out.push_back(static_cast<char>(b));
      ++i;
      continue;
    }
    const auto u = io::decode_utf8(s, i);
    if (!u) {
      out += fmt::format("\\x{:02x}", b);
      ++i;
    } else if (u->code_point == 0xFFFE || u->code_point == 0xFFFF) {
      out += fmt::format("\\u{{{:04x}}}", static_cast<std::uint32_t>(u->code_point));
      i += u->length;
    } else {
      out.append(s.substr(i, u->length));
      i += u->length;
    }
  }
}

// An attribute value.
std::string esc(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  append_escaped(out, s, true);
  return out;
}

// Element text.
std::string esc_text(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  append_escaped(out, s, false);
  return out;
}

struct Counts {
  std::size_t tests = 0, failures = 0, errors = 0, skipped = 0;
};

bool failed(const io::CheckResult& c) { return c.applicable && !c.passed; }

Counts count(const std::vector<const io::CheckResult*>& cases) {
  Counts n;
  for (const io::CheckResult* c : cases) {
    ++n.tests;
    if (failed(*c)) ++n.failures;
    // A check that applies but could not be made is an error (the verdict is incomplete); one
    // that does not apply to this kind of evidence is skipped.
    if (c->not_verified) ++n.errors;
    if (!c->applicable && !c->not_verified) ++n.skipped;
  }
  return n;
}

// The acceptance region as evidence.json gives it (at the Bonferroni level, for display:
// docs/math.md, "Holm's family and the designed false-alarm rate"); a missing bound is open.
std::string region(const io::CheckResult& c) {
  if (!c.lower && !c.upper) return {};
  return fmt::format("[{}, {}]", c.lower ? fmt::format("{:.6g}", *c.lower) : "-inf",
                     c.upper ? fmt::format("{:.6g}", *c.upper) : "inf");
}

// The one-line reason of a rejection: the statistic, its region, the p-value, the
// Holm-adjusted p and the check's note.
std::string failure_message(const io::CheckResult& c, double alpha_family) {
  std::string m = fmt::format("rejected: statistic {:.6g}", c.statistic);
  if (c.dof) m += fmt::format(" ({:g} dof)", *c.dof);
  if (const std::string reg = region(c); !reg.empty()) m += ", region " + reg;
  m += fmt::format(", p = {:.3g}, Holm-adjusted p = {:.3g} (family-wise alpha {:g})", c.p_value,
                   c.p_adjusted, alpha_family);
  if (!c.window.empty()) m += ", window " + c.window;
  if (!c.note.empty()) m += ": " + c.note;
  return m;
}

// The failure's text: the same, one item a line, with the requirement's statement.
std::string failure_text(const io::CheckResult& c, const io::Requirement* r) {
  std::string t = fmt::format("check: {}\nrequirement: {}\n", c.id, c.requirement);
  if (r) t += fmt::format("statement: {}\n", r->statement);
  if (!c.window.empty()) t += fmt::format("window: {}\n", c.window);
  t += fmt::format("statistic: {:.17g}\n", c.statistic);
  if (c.dof) t += fmt::format("dof: {:g}\n", *c.dof);
  if (const std::string reg = region(c); !reg.empty())
    t += fmt::format("region: {} (Bonferroni level, for display)\n", reg);
  t += fmt::format("p: {:.6g}\nHolm-adjusted p: {:.6g}\n", c.p_value, c.p_adjusted);
  if (!c.note.empty()) t += fmt::format("note: {}\n", c.note);
  if (!c.figure.empty()) t += fmt::format("figure: {}\n", c.figure);
  return t;
}

void property(std::string& out, std::string_view name, std::string_view value) {
  out += fmt::format("      <property name=\"{}\" value=\"{}\"/>\n", esc(name), esc(value));
}

void suite(std::string& out, const JunitSource& src, const std::string& requirement,
           const std::vector<const io::CheckResult*>& cases) {
  const io::Evidence& ev = src.evidence;
  const auto r_it = std::find_if(ev.requirements.begin(), ev.requirements.end(),
                                 [&](const io::Requirement& r) { return r.id == requirement; });
  const io::Requirement* r = r_it == ev.requirements.end() ? nullptr : &*r_it;
  const std::string name = src.label.empty() ? requirement : src.label + "/" + requirement;
  const Counts n = count(cases);
  out += fmt::format(
      "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" skipped=\"{}\" "
      "time=\"0\">\n",
      esc(name), n.tests, n.failures, n.errors, n.skipped);
  out += "    <properties>\n";
  property(out, "requirement", requirement);
  if (r) {
    property(out, "statement", r->statement);
    property(out, "check", r->check);
    property(out, "level", r->level);
  }
  property(out, "verdict", io::verdict_name(ev));
  property(out, "verdict_message", ev.message);
  property(out, "alpha_family", fmt::format("{:g}", ev.alpha_family));
  property(out, "model", ev.model);
  property(out, "model_kind", ev.model_kind);
  property(out, "estimator", ev.estimator);
  property(out, "runs", std::to_string(ev.runs));
  if (src.seed) property(out, "seed", std::to_string(*src.seed));
  out += "    </properties>\n";
  for (const io::CheckResult* c : cases) {
    const std::string head =
        fmt::format("    <testcase name=\"{}\" classname=\"{}\" time=\"0\"", esc(c->id), esc(name));
    if (c->not_verified) {
      out += head + fmt::format(
                        ">\n      <error message=\"{}\" type=\"not_verified\"/>\n    </testcase>\n",
                        esc(c->note));
    } else if (!c->applicable) {
      out += head + fmt::format(">\n      <skipped message=\"{}\"/>\n    </testcase>\n",
                                esc(c->note.empty() ? "not applicable" : c->note));
    } else if (failed(*c)) {
      out += head + fmt::format(">\n      <failure message=\"{}\" type=\"{}\">{}</failure>\n",
                                esc(failure_message(*c, ev.alpha_family)),
                                esc(r ? r->check : "rejected"), esc_text(failure_text(*c, r)));
      out += "    </testcase>\n";
    } else {
      out += head + "/>\n";
    }
  }
  out += "  </testsuite>\n";
}

// The requirements' ids in evidence.json's order, then any a check names that the list does
// not hold (a hand-made evidence file), so that every check is in one suite.
std::vector<std::string> suite_ids(const io::Evidence& ev) {
  std::vector<std::string> ids;
  for (const auto& r : ev.requirements) ids.push_back(r.id);
  for (const auto& c : ev.tests)
    if (std::find(ids.begin(), ids.end(), c.requirement) == ids.end()) ids.push_back(c.requirement);
  return ids;
}

}  // namespace

std::string junit_xml(const std::vector<JunitSource>& sources) {
  Counts total;
  std::string body;
  for (const JunitSource& src : sources) {
    for (const std::string& id : suite_ids(src.evidence)) {
      std::vector<const io::CheckResult*> cases;
      for (const auto& c : src.evidence.tests)
        if (c.requirement == id) cases.push_back(&c);
      const Counts n = count(cases);
      total.tests += n.tests;
      total.failures += n.failures;
      total.errors += n.errors;
      total.skipped += n.skipped;
      suite(body, src, id, cases);
    }
  }
  // The common schema's <testsuites> carries no skipped count: the suites' add up to it.
  return fmt::format(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<testsuites name=\"cmkf verify\" tests=\"{}\" failures=\"{}\" errors=\"{}\" time=\"0\">\n"
      "{}</testsuites>\n",
      total.tests, total.failures, total.errors, body);
}

JunitSource junit_source(const std::filesystem::path& dir, io::Evidence evidence,
                         std::string label) {
  JunitSource s;
  s.label = std::move(label);
  s.evidence = std::move(evidence);
  // The seed is a property for display; verify has read and checked campaign.json already.
  const std::filesystem::path campaign = dir / std::string(io::files::kCampaignJson);
  std::error_code ec;
  if (std::filesystem::is_regular_file(campaign, ec)) {
    const nlohmann::json j = io::read_json_file(campaign.string());
    if (j.is_object() && j.contains("seed") && j["seed"].is_number_unsigned())
      s.seed = j["seed"].get<std::uint64_t>();
  }
  return s;
}

void check_junit_path(const std::string& path, const std::filesystem::path& campaign_dir) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::error_code ec;
  const auto fail = [&](const std::string& why) { throw io::InputError(path, 0, why); };
  if (fs::is_directory(p, ec))
    fail("--junit names a folder; give the JUnit file's name (e.g. FOLDER/junit.xml)");
  if (fs::exists(p, ec) && !fs::is_regular_file(p, ec))
    fail("--junit names something other than a regular file");
  if (!p.has_filename()) fail("--junit names no file");
  // Inside the campaign's folder the file would sit among data the campaign records and
  // files the report writes (docs/architecture.md, "Integrity").
  const fs::path file = fs::weakly_canonical(fs::absolute(p, ec), ec);
  const fs::path inside =
      campaign_dir.empty() ? fs::path() : fs::weakly_canonical(fs::absolute(campaign_dir, ec), ec);
  if (!inside.empty() && !file.empty()) {
    const auto a = std::mismatch(inside.begin(), inside.end(), file.begin(), file.end()).first;
    if (a == inside.end() || (std::next(a) == inside.end() && a->empty()))
      fail(fmt::format("the JUnit file may not be inside the campaign folder '{}'",
                       campaign_dir.string()));
  }
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::exists(parent, ec)) fail(fmt::format("the folder '{}' does not exist", parent.string()));
  if (!fs::is_directory(parent, ec)) fail(fmt::format("'{}' is not a folder", parent.string()));
  // access() says yes to root for any folder on a writable mount (also /proc), so the test
  // is to create the partial file OutputDir would write, and remove it again.
  if (::access(parent.c_str(), W_OK | X_OK) != 0)
    fail(fmt::format("cannot write in the folder '{}': {}", parent.string(), std::strerror(errno)));
  const fs::path probe = parent / fmt::format(".{}.partial", p.filename().string());
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
  if (fd < 0) {
    if (errno != EEXIST)
      fail(fmt::format("cannot write in the folder '{}': {}", parent.string(),
                       std::strerror(errno)));
  } else {
    ::close(fd);
    ::unlink(probe.c_str());
  }
}

void write_junit(const std::string& path, const std::vector<JunitSource>& sources) {
  const std::filesystem::path p(path);
  io::OutputDir out(p.has_parent_path() ? p.parent_path() : std::filesystem::path("."));
  out.open(p.filename().string()) << junit_xml(sources);
  out.commit();
}

}  // namespace cmkf::verification
