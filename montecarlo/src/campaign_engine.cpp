#include "campaign_engine.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cstring>
#include <limits>
#include <ostream>

#include "cmkf/constants.hpp"
#include "cmkf/det_math.hpp"
#include "cmkf/format/csv.hpp"
#include "cmkf/format/input_error.hpp"

namespace cmkf::mc::detail {

namespace {

constexpr char kChunkMagic[8] = {'C', 'M', 'K', 'F', 'C', 'H', 'N', 'K'};
// Histogram bin of the runs that recorded no theta (sorts last), and of non-positive values.
constexpr std::int32_t kNoBin = std::numeric_limits<std::int32_t>::max();
constexpr std::int32_t kLowestBin = std::numeric_limits<std::int32_t>::min();

// --- binary writer / reader for checkpoint files (little-endian host byte order) ----------
class Writer {
 public:
  void bytes(const void* p, std::size_t n) { s_.append(static_cast<const char*>(p), n); }
  template <typename T>
  void pod(T v) {
    bytes(&v, sizeof v);
  }
  void str(const std::string& v) {
    pod<std::uint64_t>(v.size());
    s_ += v;
  }
  template <typename T>
  void array(const std::vector<T>& v) {
    bytes(v.data(), v.size() * sizeof(T));
  }
  std::string& data() { return s_; }

 private:
  std::string s_;
};

class Reader {
 public:
  Reader(const std::string& s, const std::string& source) : s_(s), src_(source) {}
  void bytes(void* p, std::size_t n) {
    if (n > s_.size() - pos_) fail("truncated");
    std::memcpy(p, s_.data() + pos_, n);
    pos_ += n;
  }
  template <typename T>
  T pod() {
    T v{};
    bytes(&v, sizeof v);
    return v;
  }
  std::string str() { return std::string(view()); }
  std::string_view view() {
    const auto n = pod<std::uint64_t>();
    if (n > s_.size() - pos_) fail("truncated");
    const std::string_view v(s_.data() + pos_, n);
    pos_ += n;
    return v;
  }
  template <typename T>
  void array(std::vector<T>& v, std::size_t n) {
    if (n > (s_.size() - pos_) / sizeof(T)) fail("truncated");
    v.resize(n);
    bytes(v.data(), n * sizeof(T));
  }
  std::size_t pos() const { return pos_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw io::InputError(src_, 0,
                     fmt::format("corrupt campaign checkpoint ({}); delete it and rerun with "
                                 "--resume to recompute it",
                                 what));
  }

 private:
  const std::string& s_;
  std::string src_;
  std::size_t pos_ = 0;
};

}  // namespace

std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ULL;
  }
  return h;
}

std::uint64_t chunk_checksum(const void* data, std::size_t n) {
  // Four interleaved FNV-1a chains over 64-bit words (little-endian loads), then the tail
  // bytes: any change of one word changes its chain (xor, then a multiplication by an odd
  // number, is a bijection), at a quarter of a multiplication per 8 bytes instead of one per
  // byte, which dominated the fold of a campaign's chunks.
  constexpr std::uint64_t kPrime = 1099511628211ULL;
  std::uint64_t h[4] = {1469598103934665603ULL, 0x9e3779b97f4a7c15ULL, 0xc2b2ae3d27d4eb4fULL,
                        0x165667b19e3779f9ULL};
  const auto* p = static_cast<const unsigned char*>(data);
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    for (int c = 0; c < 4; ++c) {
      std::uint64_t w = 0;
      std::memcpy(&w, p + i + 8 * static_cast<std::size_t>(c), sizeof w);
      h[c] = (h[c] ^ w) * kPrime;
    }
  }
  std::uint64_t out = fnv1a(p + i, n - i, h[0]);
  for (int c = 1; c < 4; ++c) out = (out ^ h[c]) * kPrime;
  return (out ^ static_cast<std::uint64_t>(n)) * kPrime;
}

std::int32_t theta_bin(double v) {
  // 100 bins per decade: bin b holds [10^(b/100), 10^((b+1)/100)). Non-positive values (a
  // model's theta may be zero or negative where the admissibility rule lets it) share the
  // lowest bin: their quantiles are reported as the exact minimum (see Totals::quantile).
  if (!(v > 0.0)) return kLowestBin;
  constexpr double kBinsPerNeper = kThetaBinsPerDecade / 2.302585092994045684;
  const double b = std::floor(det::log(v) * kBinsPerNeper);
  return static_cast<std::int32_t>(std::clamp(b, -1e9, 1e9));
}

// --- ChunkData -------------------------------------------------------------------------------

ChunkData::ChunkData(const Plan& plan)
    : nrec_(plan.rec_steps.size()),
      np_(static_cast<std::size_t>(plan.layout.p())),
      sums_per_step_(sums_per_step(plan.layout.n())),
      chunk_runs_(plan.chunk_runs) {
  sums_.assign(nrec_ * sums_per_step_, 0.0);
  th_.assign(np_ * nrec_, verification::Welford{});
  adm_.assign(np_ * nrec_, 0);
  min_.assign(np_ * nrec_, kInf);
  max_.assign(np_ * nrec_, -kInf);
  bins_.assign(np_ * nrec_ * static_cast<std::size_t>(chunk_runs_), kNoBin);
}

void ChunkData::reset(std::int64_t index) {
  index_ = index;
  first_run_ = index * chunk_runs_;
  runs_ = 0;
  std::fill(sums_.begin(), sums_.end(), 0.0);
  std::fill(th_.begin(), th_.end(), verification::Welford{});
  std::fill(adm_.begin(), adm_.end(), 0u);
  std::fill(min_.begin(), min_.end(), kInf);
  std::fill(max_.begin(), max_.end(), -kInf);
  std::fill(bins_.begin(), bins_.end(), kNoBin);
  hist_offset_.clear();
  hist_.clear();
  runs_text_.clear();
  blocks_text_.clear();
  raw_.clear();
  raw_view_.clear();
}

void ChunkData::add_theta(std::size_t rec, int param, std::int64_t slot, double theta,
                          bool admissible) {
  const std::size_t i = at(rec, param);
  th_[i].add(theta);
  adm_[i] += admissible ? 1u : 0u;
  min_[i] = std::min(min_[i], theta);
  max_[i] = std::max(max_[i], theta);
  bins_[i * static_cast<std::size_t>(chunk_runs_) + static_cast<std::size_t>(slot)] =
      theta_bin(theta);
}

std::string& ChunkData::raw_text(std::int64_t run) {
  raw_.emplace_back(run, std::string());
  return raw_.back().second;
}

void ChunkData::finish() {
  // raw() reads the same whether the chunk was filled here or parsed from a blob.
  raw_view_.clear();
  for (const auto& [run, text] : raw_) raw_view_.emplace_back(run, text);
  const std::size_t cells = np_ * nrec_;
  hist_offset_.assign(cells + 1, 0);
  hist_.clear();
  const auto n = static_cast<std::size_t>(runs_);
  for (std::size_t i = 0; i < cells; ++i) {
    hist_offset_[i] = static_cast<std::uint32_t>(hist_.size());
    auto* b = bins_.data() + i * static_cast<std::size_t>(chunk_runs_);
    std::sort(b, b + n);
    // kNoBin (runs that gave no value) sorts last.
    for (std::size_t j = 0; j < n && b[j] != kNoBin; ++j) {
      if (hist_.size() > hist_offset_[i] && hist_.back().first == b[j]) {
        ++hist_.back().second;
      } else {
        hist_.emplace_back(b[j], 1u);
      }
    }
  }
  hist_offset_[cells] = static_cast<std::uint32_t>(hist_.size());
}

std::pair<const HistEntry*, std::size_t> ChunkData::histogram(std::size_t rec, int param) const {
  const std::size_t i = at(rec, param);
  return {hist_.data() + hist_offset_[i], hist_offset_[i + 1] - hist_offset_[i]};
}

std::string ChunkData::serialize(const Plan& plan) const {
  Writer w;
  w.bytes(kChunkMagic, sizeof kChunkMagic);
  w.pod<std::uint32_t>(kChunkFormatVersion);
  w.pod<std::uint64_t>(plan.fingerprint_hash);
  w.pod<std::int64_t>(index_);
  w.pod<std::int64_t>(first_run_);
  w.pod<std::int64_t>(runs_);
  w.pod<std::uint64_t>(nrec_);
  w.pod<std::uint64_t>(np_);
  w.pod<std::uint64_t>(sums_per_step_);
  w.str(runs_text_);
  w.str(blocks_text_);
  w.array(sums_);
  for (const auto& s : th_) {
    w.pod<std::int64_t>(s.count());
    w.pod<double>(s.count() > 0 ? s.mean() : 0.0);
    w.pod<double>(s.m2());
  }
  w.array(adm_);
  w.array(min_);
  w.array(max_);
  w.array(hist_offset_);
  w.pod<std::uint64_t>(hist_.size());
  for (const auto& [bin, count] : hist_) {
    w.pod<std::int32_t>(bin);
    w.pod<std::uint32_t>(count);
  }
  w.pod<std::uint64_t>(raw_.size());
  for (const auto& [run, text] : raw_) {
    w.pod<std::int64_t>(run);
    w.str(text);
  }
  const std::uint64_t sum = chunk_checksum(w.data().data(), w.data().size());
  w.pod<std::uint64_t>(sum);
  return std::move(w.data());
}

ChunkData ChunkData::parse(const std::string& blob, const Plan& plan, const std::string& source) {
  ChunkData c(plan);
  Reader r(blob, source);
  if (blob.size() < sizeof kChunkMagic + sizeof(std::uint64_t)) r.fail("too short");
  std::uint64_t stored_sum = 0;
  std::memcpy(&stored_sum, blob.data() + blob.size() - sizeof stored_sum, sizeof stored_sum);
  if (chunk_checksum(blob.data(), blob.size() - sizeof stored_sum) != stored_sum)
    r.fail("bad checksum");
  char magic[sizeof kChunkMagic];
  r.bytes(magic, sizeof magic);
  if (std::memcmp(magic, kChunkMagic, sizeof magic) != 0) r.fail("not a chunk file");
  if (r.pod<std::uint32_t>() != kChunkFormatVersion)
    throw io::InputError(source, 0, "campaign checkpoint written by another version of cmkf");
  if (r.pod<std::uint64_t>() != plan.fingerprint_hash)
    throw io::InputError(source, 0, "campaign checkpoint belongs to a different configuration");
  c.index_ = r.pod<std::int64_t>();
  c.first_run_ = r.pod<std::int64_t>();
  c.runs_ = r.pod<std::int64_t>();
  if (c.index_ < 0 || c.index_ >= plan.chunks || c.first_run_ != plan.first_run(c.index_) ||
      c.runs_ != plan.chunk_size(c.index_))
    r.fail("chunk index or run range inconsistent with the campaign");
  if (r.pod<std::uint64_t>() != c.nrec_) r.fail("wrong number of recorded steps");
  if (r.pod<std::uint64_t>() != c.np_) r.fail("wrong number of parameters");
  if (r.pod<std::uint64_t>() != c.sums_per_step_) r.fail("wrong number of sums per step");
  c.runs_text_ = r.str();
  c.blocks_text_ = r.str();
  r.array(c.sums_, c.nrec_ * c.sums_per_step_);
  for (auto& s : c.th_) {
    const auto n = r.pod<std::int64_t>();
    const auto mean = r.pod<double>();
    const auto m2 = r.pod<double>();
    try {
      s = verification::Welford::from_moments(n, mean, m2);
    } catch (const cmkf::Error& e) {
      r.fail(e.what());
    }
  }
  const std::size_t cells = c.np_ * c.nrec_;
  r.array(c.adm_, cells);
  r.array(c.min_, cells);
  r.array(c.max_, cells);
  r.array(c.hist_offset_, cells + 1);
  const auto nh = r.pod<std::uint64_t>();
  if (nh > blob.size()) r.fail("histogram size");
  c.hist_.resize(nh);
  for (auto& [bin, count] : c.hist_) {
    bin = r.pod<std::int32_t>();
    count = r.pod<std::uint32_t>();
  }
  for (std::size_t i = 0; i < cells; ++i)
    if (c.hist_offset_[i] > c.hist_offset_[i + 1] || c.hist_offset_[i + 1] > nh)
      r.fail("histogram offsets");
  const auto nraw = r.pod<std::uint64_t>();
  if (nraw > static_cast<std::uint64_t>(c.runs_)) r.fail("raw file count");
  for (std::uint64_t i = 0; i < nraw; ++i) {
    const auto run = r.pod<std::int64_t>();
    c.raw_view_.emplace_back(run, r.view());
  }
  if (r.pos() + sizeof stored_sum != blob.size()) r.fail("trailing data");
  return c;
}

// --- Totals ----------------------------------------------------------------------------------

Totals::Totals(const Plan& plan) : plan_(plan), np_(static_cast<std::size_t>(plan.layout.p())) {
  const std::size_t cells = np_ * plan.rec_steps.size();
  sums_.assign(plan.rec_steps.size() * sums_per_step(plan.layout.n()), 0.0);
  th_.assign(cells, verification::Welford{});
  adm_.assign(cells, 0);
  min_.assign(cells, kInf);
  max_.assign(cells, -kInf);
  window_.assign(cells, BinWindow(kWindowBins));
  hist_.resize(cells);
  pending_.resize(cells);
}

void Totals::add(const ChunkData& c) {
  runs_ += c.runs();
  const auto& s = c.all_sums();
  for (std::size_t i = 0; i < sums_.size(); ++i) sums_[i] += s[i];
  for (std::size_t rec = 0; rec < plan_.rec_steps.size(); ++rec) {
    for (std::size_t a = 0; a < np_; ++a) {
      const std::size_t i = rec * np_ + a;
      const int param = static_cast<int>(a);
      th_[i].merge(c.theta(rec, param));
      adm_[i] += c.admissible(rec, param);
      min_[i] = std::min(min_[i], c.theta_min(rec, param));
      max_[i] = std::max(max_[i], c.theta_max(rec, param));
      // The chunk's bins go to the cell's window; what it cannot take (and what a full bin of
      // the window lets go) waits in pending_ until kMaxPending entries have come, then they
      // are sorted and merged in one pass (integer counts: exact in any order). Merging every
      // chunk into one run-length list cost the list's length per chunk (0.3 s of the default
      // campaign's 0.35 s fold).
      const auto [h, nh] = c.histogram(rec, param);
      auto& pending = pending_[i];
      for (std::size_t e = 0; e < nh; ++e)
        if (!window_[i].add(h[e].first, h[e].second, pending)) pending.push_back(h[e]);
      if (pending.size() >= kMaxPending) compact(i, merged_);
    }
  }
}

void merge_histogram(std::vector<HistEntry>& dst, const std::vector<HistEntry>& add,
                     std::vector<HistEntry>& scratch, std::uint32_t max_count) {
  scratch.clear();
  scratch.reserve(dst.size() + add.size());
  std::size_t x = 0, y = 0;
  while (x < dst.size() || y < add.size()) {
    const HistEntry next =
        (y == add.size() || (x < dst.size() && dst[x].first <= add[y].first)) ? dst[x++] : add[y++];
    // As much as the last entry of the same bin holds; the rest continues in new entries.
    std::uint32_t left = next.second;
    if (!scratch.empty() && scratch.back().first == next.first) {
      const std::uint32_t moved = std::min(max_count - scratch.back().second, left);
      scratch.back().second += moved;
      left -= moved;
    }
    while (left > 0) {
      const std::uint32_t piece = std::min(left, max_count);
      scratch.emplace_back(next.first, piece);
      left -= piece;
    }
  }
  dst.swap(scratch);
}

bool BinWindow::add(std::int32_t bin, std::uint32_t count, std::vector<HistEntry>& spill) {
  if (bin == kLowestBin || count == 0) return false;
  const std::int64_t b = bin;
  const auto size = static_cast<std::int64_t>(counts_.size());
  if (size == 0) {
    lo_ = b;
    counts_.assign(1, 0);
  } else if (b < lo_ || b >= lo_ + size) {
    // Widen to include b, with a quarter of the span as room on that side (fewer widenings
    // for little memory), within max_bins_ in all.
    const std::int64_t need = b < lo_ ? lo_ - b : b - (lo_ + size) + 1;
    if (size + need > max_bins_) return false;
    const std::int64_t grow = std::min<std::int64_t>(need + size / 4, max_bins_ - size);
    if (b < lo_) {
      counts_.insert(counts_.begin(), static_cast<std::size_t>(grow), 0);
      lo_ -= grow;
    } else {
      counts_.resize(static_cast<std::size_t>(size + grow), 0);
    }
  }
  std::uint16_t& c = counts_[static_cast<std::size_t>(b - lo_)];
  if (count > kMaxWindowCount - c) {
    // The bin's count so far leaves as one entry; a count too large for the window, too.
    if (c > 0) spill.emplace_back(bin, c);
    c = 0;
    if (count > kMaxWindowCount) {
      spill.emplace_back(bin, count);
      return true;
    }
  }
  c = static_cast<std::uint16_t>(c + count);
  return true;
}

void BinWindow::append_entries(std::vector<HistEntry>& out) const {
  for (std::size_t j = 0; j < counts_.size(); ++j)
    if (counts_[j] > 0)
      out.emplace_back(static_cast<std::int32_t>(lo_ + static_cast<std::int64_t>(j)), counts_[j]);
}

double histogram_quantile(const std::vector<HistEntry>& h, std::uint64_t N, double q, double lo,
                          double hi) {
  if (N == 0) return kNaN;
  // The ceil(q N)-th smallest value (q in percent, integer arithmetic), located within its bin
  // and interpolated geometrically by its rank inside the bin; clamped to the exact extremes.
  const auto pct = static_cast<std::uint64_t>(std::llround(q * 100.0));
  const std::uint64_t rank = std::max<std::uint64_t>(1, (pct * N + 99) / 100);
  std::uint64_t cum = 0;
  for (std::size_t j = 0; j < h.size();) {
    // A bin's count may continue over several entries (merge_histogram).
    const std::int32_t bin = h[j].first;
    std::uint64_t count = 0;
    for (; j < h.size() && h[j].first == bin; ++j) count += h[j].second;
    if (cum + count >= rank) {
      if (bin == kLowestBin) return lo;
      const double within = (static_cast<double>(rank - cum) - 0.5) / static_cast<double>(count);
      const double v = det::exp((static_cast<double>(bin) + within) *
                                (2.302585092994045684 / kThetaBinsPerDecade));
      return std::clamp(v, lo, hi);
    }
    cum += count;
  }
  return hi;
}

void Totals::compact(std::size_t i, std::vector<HistEntry>& scratch) {
  auto& pending = pending_[i];
  std::sort(pending.begin(), pending.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  merge_histogram(hist_[i], pending, scratch);
  pending.clear();
}

void Totals::finish_histograms() {
  std::vector<HistEntry> entries;
  for (std::size_t i = 0; i < window_.size(); ++i) {
    if (!pending_[i].empty()) compact(i, merged_);
    entries.clear();
    window_[i].append_entries(entries);
    merge_histogram(hist_[i], entries, merged_);
    window_[i] = BinWindow(kWindowBins);
  }
}

void Totals::write_ensemble(io::RecordedWriter& out) {
  finish_histograms();
  out.write(io::ensemble_header(plan_.layout) + '\n');
  // A few hundred rows at a time: the text is never held whole.
  constexpr std::size_t kRows = 256;
  const std::size_t nrec = plan_.rec_steps.size();
  for (std::size_t lo = 0; lo < nrec; lo += kRows)
    out.write(ensemble_rows(lo, std::min(nrec, lo + kRows)));
}

std::string Totals::ensemble_rows(std::size_t rec_begin, std::size_t rec_end) const {
  std::string rows;
  std::string s;
  const double n = static_cast<double>(runs_);
  const int ns = plan_.layout.n();
  const SumIndex ix{ns};
  const std::size_t per = sums_per_step(ns);
  for (std::size_t rec = rec_begin; rec < rec_end; ++rec) {
    s.clear();
    const std::int64_t k = plan_.rec_steps[rec];
    const double* S = sums_.data() + rec * per;
    fmt::format_to(std::back_inserter(s), "{},", k);
    time_cell(s, static_cast<double>(k) * plan_.dt);
    fmt::format_to(std::back_inserter(s), ",{}", runs_);
    cell_sep(s, S[SumIndex::nees()] / n);
    // No NIS before the first innovation and at steps without a measurement.
    cell_sep(s, k > 0 && plan_.measured(k) ? S[SumIndex::nis()] / n : kNaN);
    for (int i = 0; i < ns; ++i) {
      cell_sep(s, S[ix.err(i)] / n);
      cell_sep(s, std::sqrt(S[ix.err2(i)] / n));
      cell_sep(s, S[ix.sd(i)] / n);
      cell_sep(s, S[ix.nees_comp(i)] / n);
    }
    for (std::size_t a = 0; a < np_; ++a) {
      const std::size_t i = rec * np_ + a;
      const auto& w = th_[i];
      cell_sep(s, w.count() > 0 ? w.mean() : kNaN);
      cell_sep(s, w.count() > 1 ? w.standard_deviation() : kNaN);
      const auto N = static_cast<std::uint64_t>(w.count());
      for (const double q : {0.05, 0.50, 0.95})
        cell_sep(s, histogram_quantile(hist_[i], N, q, min_[i], max_[i]));
      cell_sep(s, w.count() > 0 ? static_cast<double>(adm_[i]) / static_cast<double>(w.count())
                                : kNaN);
    }
    for (std::size_t a = 0; a < np_; ++a) {
      const std::size_t i = rec * np_ + a;
      cell_sep(s, th_[i].count() > 0 ? min_[i] : kNaN);
      cell_sep(s, th_[i].count() > 0 ? max_[i] : kNaN);
    }
    s.push_back('\n');
    rows += s;
  }
  return rows;
}

}  // namespace cmkf::mc::detail
