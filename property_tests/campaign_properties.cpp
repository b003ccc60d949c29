// Properties of Monte Carlo campaigns (docs/cli.md, "Monte Carlo campaigns", campaign.hpp): the
// outputs are a fold of fixed chunks in chunk order, so how the chunks are computed (threads,
// shards merged in any order) never changes a byte of ensemble.csv, runs.csv, blocks.csv or the
// raw files. Small campaigns (1-8 runs of 0.3-5 s of the seed scenario) keep a case to a few
// tens of milliseconds.
#include <gtest/gtest.h>
#include <rapidcheck/gtest.h>

#include <fmt/format.h>
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <numeric>
#include <set>
#include <string>
#include <vector>

#include "cmkf/montecarlo/campaign.hpp"
#include "generators.hpp"
#include "mc_support.hpp"
#include "support.hpp"

namespace cmkf::property {
namespace {

namespace fs = std::filesystem;

/// Every output file a campaign folds from its chunks, relative to its directory.
std::set<std::string> folded_files(const fs::path& dir) {
  std::set<std::string> files;
  for (const char* f : {"ensemble.csv", "runs.csv", "blocks.csv"})
    if (fs::exists(dir / f)) files.insert(f);
  if (fs::exists(dir / "raw"))
    for (const auto& e : fs::directory_iterator(dir / "raw"))
      files.insert("raw/" + e.path().filename().string());
  return files;
}

// A campaign computed whole (1-3 threads) and the same campaign computed as M shards (M from 1
// to the number of chunks, 1-2 threads each) merged with the shard directories in a random
// order give the same set of files and byte-identical ensemble.csv, runs.csv, blocks.csv and
// raw/run_NNNN.csv.
RC_GTEST_PROP(CampaignProperty, ShardsMergedInAnyOrderEqualTheWholeCampaign, ()) {
  const auto c = *small_campaign();
  const int shards = *uniform_int(1, c.chunks);
  ScratchDir dir;
  mc::CampaignOptions whole;
  whole.sets = c.sets;
  whole.runs = c.runs;
  whole.seed = c.seed;
  whole.threads = *uniform_int(1, 3);
  whole.out = dir / "whole";
  RC_ASSERT(mc::run_campaign(whole).outcome == cmkf::io::Outcome::Done);

  mc::MergeOptions merge;
  for (int k = 0; k < shards; ++k) {
    mc::CampaignOptions part = whole;
    part.threads = *uniform_int(1, 2);
    part.shard = fmt::format("{}/{}", k, shards);
    part.out = dir / fmt::format("shard{}", k);
    RC_ASSERT(mc::run_campaign(part).outcome == cmkf::io::Outcome::Done);
    merge.inputs.push_back(part.out);
  }
  // A random order of the shard directories: sort by random keys.
  const auto keys = *rc::gen::container<std::vector<int>>(static_cast<std::size_t>(shards),
                                                          uniform_int(0, 1 << 20));
  std::vector<std::size_t> order(static_cast<std::size_t>(shards));
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
  std::vector<std::string> shuffled;
  for (std::size_t i : order) shuffled.push_back(merge.inputs[i]);
  merge.inputs = shuffled;
  merge.out = dir / "merged";
  RC_LOG() << "shards " << shards << ", merge order:";
  for (std::size_t i : order) RC_LOG() << " " << i;
  RC_LOG() << "\n";
  RC_ASSERT(mc::run_merge(merge).outcome == cmkf::io::Outcome::Done);

  const auto files = folded_files(dir.path() / "whole");
  RC_ASSERT(files.count("ensemble.csv") == 1);
  RC_ASSERT(files.count("runs.csv") == 1);
  RC_ASSERT(files.count("blocks.csv") == 1);
  const auto merged_files = folded_files(dir.path() / "merged");
  require(merged_files == files, "the merged campaign has another set of output files");
  for (const auto& f : files) {
    const std::string a = read_text(dir / ("whole/" + f));
    const std::string b = read_text(dir / ("merged/" + f));
    require(a == b, f + " differs between the whole campaign (" + std::to_string(a.size()) +
                        " bytes) and its " + std::to_string(shards) + " shards merged (" +
                        std::to_string(b.size()) + " bytes)");
  }
}

}  // namespace
}  // namespace cmkf::property
