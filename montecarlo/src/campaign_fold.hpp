#pragma once
// The fold of a campaign's chunk files, in chunk order, into its outputs (docs/architecture.md,
// "The fold"): while the chunks are computed, by whichever worker finishes a chunk the fold can
// take next, or after them, by one thread.
#include <cstddef>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "campaign_engine.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/output_dir.hpp"

namespace cmkf::mc::detail {

class ChunkFold {
 public:
  /// Folds `files` (the chunk files of consecutive chunks, in chunk order) into the outputs in
  /// `dir`: ensemble.csv, runs.csv, blocks.csv and the raw files, then campaign.json and
  /// run.json. Nothing is in place under its final name before complete(); destroyed before,
  /// the fold leaves no output behind (io::OutputDir).
  ChunkFold(const Plan& plan, std::vector<std::filesystem::path> files,
            const std::filesystem::path& dir);
  ChunkFold(const ChunkFold&) = delete;
  ChunkFold& operator=(const ChunkFold&) = delete;
  ~ChunkFold();

  /// Records that files[j] is complete on disk (a chunk checkpointed by this process, received
  /// from another rank, or kept from an interrupted one), then, if `fold_now` and no other
  /// thread is folding, folds every chunk that is ready in order from the next one on. A chunk
  /// that becomes ready while another thread folds is folded by that thread before it returns.
  /// `data`, if given, is chunk j as serialised into its file (after finish()): folded from
  /// memory if this call reaches it, instead of reading the file back (the file is read when
  /// another thread folds chunk j: keeping finished chunks in memory until their turn measured
  /// no faster, docs/architecture.md, "The fold"). Thread-safe.
  /// Precondition: j < files.size(), each j once.
  /// @throws io::InputError if a chunk file cannot be read or parsed (the fold then stops).
  void mark_ready(std::size_t j, const ChunkData* data = nullptr, bool fold_now = true);

  /// After every chunk is ready and no other thread is in mark_ready(): folds what is left,
  /// writes ensemble.csv, commits the outputs, records their sizes and hashes in `meta`
  /// (campaign.json's deterministic content) and writes campaign.json and run.json
  /// (`execution`, this run's record, completed with the end time).
  void complete(nlohmann::json meta, nlohmann::json execution);

  /// Seconds spent folding chunks so far, summed over the threads that folded.
  double fold_seconds() const;

 private:
  void fold(const ChunkData& c);  ///< one chunk into the totals and the text outputs
  void fold_file(std::size_t j);  ///< files[j], read and parsed, folded

  const Plan& plan_;
  std::vector<std::filesystem::path> files_;
  std::filesystem::path dir_;
  Totals totals_;
  io::OutputDir out_;
  io::RecordedWriter runs_, blocks_;  ///< the outputs are hashed as they are written
  std::unique_ptr<io::OutputDir> raw_;
  std::vector<io::FileRecord> raw_records_;

  mutable std::mutex state_;  ///< guards what follows
  std::vector<bool> ready_;
  std::size_t next_ = 0;  ///< the next chunk to fold
  bool folding_ = false;  ///< a thread is folding (only that thread touches the outputs)
  bool failed_ = false;   ///< a fold threw: nothing more is folded
  double seconds_ = 0.0;
};

/// All of `files` are complete: folds them and writes the outputs (ChunkFold, one thread).
void fold_chunk_files(const Plan& plan, std::vector<std::filesystem::path> files,
                      const std::filesystem::path& dir, nlohmann::json meta,
                      nlohmann::json execution);

}  // namespace cmkf::mc::detail
