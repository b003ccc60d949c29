// checked_evidence: an evidence.json is shown as a verdict only if it is the verdict of the data
// now in its folder (docs/architecture.md, "Integrity"). A report that trusted the file would
// show PASS for a copied, stale or edited one.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/json_file.hpp"
#include "cmkf/format/sha256.hpp"
#include "cmkf/format/text_file.hpp"
#include "cmkf/verification/evidence.hpp"

namespace cmkf::verification {

namespace {

// The first place two documents differ, as a JSON pointer with both values, for the message.
std::string first_difference(const nlohmann::json& file, const nlohmann::json& now) {
  const nlohmann::json patch = nlohmann::json::diff(file, now);
  if (patch.empty()) return "the same values, other bytes";
  const auto& op = patch.front();
  const std::string path = op.value("path", std::string("/"));
  nlohmann::json was;
  try {
    was = file.at(nlohmann::json::json_pointer(path));
  } catch (const nlohmann::json::exception&) {
    was = "(absent)";
  }
  const std::string is = op.contains("value") ? op.at("value").dump() : "(absent)";
  std::string a = was.dump(), b = is;
  constexpr std::size_t kShown = 60;
  if (a.size() > kShown) a = a.substr(0, kShown) + "...";
  if (b.size() > kShown) b = b.substr(0, kShown) + "...";
  return fmt::format("{}: the file has {}, the data give {}", path.empty() ? "/" : path, a, b);
}

}  // namespace

void check_judged(const std::filesystem::path& dir, const io::Evidence& ev,
                  const std::string& where) {
  const std::string root(io::is_estimate_folder(dir) ? io::files::kEstimateJson
                                                     : io::files::kCampaignJson);
  if (ev.judged.size() != 1 || ev.judged.front().name != root)
    throw io::InputError(where, 0,
                         fmt::format("'judged' must record {} alone: this evidence was made for "
                                     "another kind of folder; rerun cmkf verify",
                                     root));
  const io::FileRecord now = io::record_file(dir, root);
  if (now.sha256 != ev.judged.front().sha256 || now.bytes != ev.judged.front().bytes)
    throw io::InputError(where, 0,
                         fmt::format("judged {} with SHA-256 {}, which is now {}: the folder's "
                                     "data changed after cmkf verify made this evidence (stale or "
                                     "copied evidence); rerun cmkf verify",
                                     root, ev.judged.front().sha256, now.sha256));
}

io::Evidence checked_evidence(const std::filesystem::path& dir) {
  const std::string where = (dir / io::files::kEvidenceJson).string();
  const std::string text = io::read_text_file(where);
  const nlohmann::json file = io::parse_json_text(text, where);
  const io::Evidence recorded = io::evidence_from_json(file, where);

  // 1. The data it judged: the folder's root file, as it was then (it binds every data file).
  check_judged(dir, recorded, where);
  const bool recording = io::is_estimate_folder(dir);

  // 2. The requirements it applied: intact, and this build's own when built in.
  if (io::sha256_hex(recorded.requirements_toml) != recorded.requirements_sha256)
    throw io::InputError(where, 0,
                         "'requirements_applied.toml' does not match its SHA-256: evidence.json "
                         "was edited; rerun cmkf verify");
  if (recorded.requirements_source == "builtin" &&
      recorded.requirements_toml != builtin_requirements_toml())
    throw io::InputError(where, 0,
                         "made with other built-in requirements than this cmkf's (another "
                         "version); rerun cmkf verify");
  RequirementSet reqs =
      parse_requirements(recorded.requirements_toml, where + " (requirements_applied.toml)");
  reqs.applied_as = recorded.requirements_source;

  // 3. The verdict: computed again from the checked data, it must be these very bytes.
  VerifyOptions options;
  options.requirement_set = std::move(reqs);
  options.alpha_family = recorded.alpha_family;
  io::Evidence now = recording ? verify_recording(dir, options) : verify_campaign(dir, options);
  if (now.file_text() != text)
    throw io::InputError(
        where, 0,
        fmt::format("is not what cmkf verify computes from this folder's data ({}): "
                    "evidence.json was edited, or made by another build of cmkf; rerun cmkf "
                    "verify",
                    first_difference(file, now.to_json())));
  return now;
}

}  // namespace cmkf::verification
