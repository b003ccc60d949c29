#include "campaign_fold.hpp"

#include <chrono>
#include <nlohmann/json.hpp>
#include <utility>

#include "campaign_dir.hpp"
#include "cmkf/error.hpp"
#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/sha256.hpp"
#include "provenance.hpp"

namespace cmkf::mc::detail {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

ChunkFold::ChunkFold(const Plan& plan, std::vector<fs::path> files, const fs::path& dir)
    : plan_(plan),
      files_(std::move(files)),
      dir_(dir),
      totals_(plan),
      out_(dir),
      runs_(out_.open(std::string(io::files::kRunsCsv)), std::string(io::files::kRunsCsv)),
      blocks_(out_.open(std::string(io::files::kBlocksCsv)), std::string(io::files::kBlocksCsv)),
      ready_(files_.size(), false) {
  runs_.write(io::runs_header(plan.layout, plan.scenario.campaign.checkpoints) + '\n');
  blocks_.write(io::blocks_header(plan.layout) + '\n');
}

ChunkFold::~ChunkFold() = default;

void ChunkFold::mark_ready(std::size_t j, const ChunkData* data, bool fold_now) {
  {
    std::lock_guard<std::mutex> lock(state_);
    CMKF_ENSURE(j < ready_.size() && !ready_[j], "ChunkFold::mark_ready({}): of {} chunks", j,
                ready_.size());
    ready_[j] = true;
    if (!fold_now || folding_ || failed_) return;
    folding_ = true;
  }
  // This thread folds until the next chunk is not ready; whether it is is decided under the
  // lock, so a chunk marked ready meanwhile is never left unfolded.
  for (;;) {
    std::size_t k = 0;
    {
      std::lock_guard<std::mutex> lock(state_);
      if (next_ == ready_.size() || !ready_[next_]) {
        folding_ = false;
        return;
      }
      k = next_++;
    }
    const auto start = Clock::now();
    try {
      if (data != nullptr && k == j) {
        fold(*data);
      } else {
        fold_file(k);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(state_);
      failed_ = true;
      folding_ = false;
      throw;
    }
    const double s = std::chrono::duration<double>(Clock::now() - start).count();
    std::lock_guard<std::mutex> lock(state_);
    seconds_ += s;
  }
}

double ChunkFold::fold_seconds() const {
  std::lock_guard<std::mutex> lock(state_);
  return seconds_;
}

void ChunkFold::fold_file(std::size_t j) {
  const fs::path& f = files_[j];
  const std::string blob = read_file(f);  // the parsed chunk's raw() points into it
  fold(ChunkData::parse(blob, plan_, f.string()));
}

void ChunkFold::fold(const ChunkData& c) {
  totals_.add(c);
  runs_.write(c.runs_text());
  blocks_.write(c.blocks_text());
  for (const auto& [run, text] : c.raw()) {
    if (!raw_) raw_ = std::make_unique<io::OutputDir>(dir_ / io::files::kRawDir);
    const std::string name = io::files::raw_file_name(run);
    std::string listed(io::files::kRawDir);
    listed.push_back('/');
    listed += name;
    raw_records_.push_back(
        io::RecordedWriter(raw_->open(name), std::move(listed)).write(text).record());
  }
}

void ChunkFold::complete(nlohmann::json meta, nlohmann::json execution) {
  {
    std::lock_guard<std::mutex> lock(state_);
    CMKF_ENSURE(!folding_ && !failed_, "ChunkFold::complete: a fold is running or failed");
  }
  for (std::size_t j = 0; j < ready_.size(); ++j)
    if (!ready_[j]) mark_ready(j, nullptr, false);
  // The chunks left (all ready now) are folded here, by this thread.
  {
    std::lock_guard<std::mutex> lock(state_);
    folding_ = true;
  }
  while (next_ < files_.size()) fold_file(next_++);
  {
    std::lock_guard<std::mutex> lock(state_);
    folding_ = false;
  }
  io::RecordedWriter ensemble(out_.open(std::string(io::files::kEnsembleCsv)),
                              std::string(io::files::kEnsembleCsv));
  totals_.write_ensemble(ensemble);
  // Evidence and a report left in the folder judged other data.
  io::supersede_judgement(out_, true);
  if (raw_) raw_->commit();
  out_.commit();
  meta["runs_in_outputs"] = totals_.runs();
  // Integrity records of the files now on disk (docs/architecture.md, "Integrity"), hashed as
  // they were written (runs.csv, blocks.csv and the raw files beside the computation).
  std::vector<io::FileRecord> records{ensemble.record(), runs_.record(), blocks_.record()};
  records.insert(records.end(), raw_records_.begin(), raw_records_.end());
  meta["files"] = io::file_records_json(records);
  const std::string campaign_text = meta.dump(2) + "\n";
  execution["end_time"] = utc_now();
  execution["campaign_json_sha256"] = io::sha256_hex(campaign_text);
  io::OutputDir json(dir_);
  json.open(std::string(io::files::kCampaignJson)) << campaign_text;
  json.open(std::string(io::files::kRunJson)) << execution.dump(2) << '\n';
  json.commit();
}

void fold_chunk_files(const Plan& plan, std::vector<fs::path> files, const fs::path& dir,
                      nlohmann::json meta, nlohmann::json execution) {
  ChunkFold fold(plan, std::move(files), dir);
  fold.complete(std::move(meta), std::move(execution));
}

}  // namespace cmkf::mc::detail
