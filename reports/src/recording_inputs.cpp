#include "recording_inputs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>

#include "cmkf/format/campaign_format.hpp"
#include "cmkf/format/csv_reader.hpp"
#include "cmkf/format/estimate_format.hpp"
#include "cmkf/format/file_records.hpp"
#include "cmkf/format/input_error.hpp"
#include "cmkf/format/sha256.hpp"

namespace cmkf::reports::detail {

namespace fs = std::filesystem;

RowReducer::RowReducer(std::uintmax_t rows, std::vector<Series> series)
    : rows_(rows),
      series_(std::move(series)),
      keep_all_(rows <= kKeepAll),
      low_(series_.size()),
      high_(series_.size()),
      undefined_(series_.size()) {}

void RowReducer::take(Pick& p, const std::vector<double>& row, double value) {
  p.index = index_;
  p.value = value;
  p.set = true;
  p.row.assign(row.begin(), row.end());  // no allocation once the row's size is reached
}

void RowReducer::add(const std::vector<double>& row) {
  if (keep_all_) {
    kept_.push_back(row);
    return;
  }
  const std::uintmax_t bucket =
      std::min(index_ / ((rows_ + kBuckets - 1) / kBuckets), kBuckets - 1);
  if (open_ && bucket != bucket_) flush();
  bucket_ = bucket;
  if (!open_) take(first_, row, 0.0);
  open_ = true;
  take(last_, row, 0.0);
  for (std::size_t j = 0; j < series_.size(); ++j) {
    const double v = series_[j](row);
    if (!std::isfinite(v)) {
      if (!undefined_[j].set) take(undefined_[j], row, v);
      continue;
    }
    // Strict comparisons: the first of equal values, as the renderer's M4.
    if (!low_[j].set || v < low_[j].value) take(low_[j], row, v);
    if (!high_[j].set || v > high_[j].value) take(high_[j], row, v);
  }
  ++index_;
}

void RowReducer::flush() {
  std::vector<const Pick*> picks{&first_, &last_};
  for (std::size_t j = 0; j < series_.size(); ++j)
    for (const Pick* p : {&low_[j], &high_[j], &undefined_[j]})
      if (p->set) picks.push_back(p);
  std::sort(picks.begin(), picks.end(),
            [](const Pick* a, const Pick* b) { return a->index < b->index; });
  for (std::size_t i = 0; i < picks.size(); ++i)
    if (i == 0 || picks[i]->index != picks[i - 1]->index) kept_.push_back(picks[i]->row);
  for (auto* v : {&low_, &high_, &undefined_})
    for (Pick& p : *v) p.set = false;
  open_ = false;
}

std::vector<std::vector<double>> RowReducer::finish() {
  if (open_) flush();
  return std::move(kept_);
}

std::size_t column_index(const std::vector<std::string>& header, const std::string& name,
                         const std::string& source) {
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) throw io::InputError(source, 1, fmt::format("missing column '{}'", name));
  return static_cast<std::size_t>(it - header.begin());
}

namespace {

// The data rows estimate.json records for `name` (its line count less the header), which
// check_file_records has held the file to.
std::uintmax_t recorded_rows(const std::vector<io::FileRecord>& records, std::string_view name) {
  for (const auto& r : records)
    if (r.name == name) return r.lines > 0 ? static_cast<std::uintmax_t>(r.lines) - 1 : 0;
  return 0;
}

// The SHA-256 of the bytes read, which must still be the record's: what the report shows is
// what was checked.
std::string read_hash(io::CsvReader& reader, const std::vector<io::FileRecord>& records,
                      std::string_view name) {
  std::string hash = reader.sha256_hex();
  for (const auto& r : records)
    if (r.name == name && r.sha256 != hash)
      throw io::InputError(reader.source(), 0,
                           "changed while the report read it (its SHA-256 is no longer the one "
                           "estimate.json records)");
  return hash;
}

void read_history(const fs::path& dir, const std::vector<io::FileRecord>& records,
                  RecordingInputs& in) {
  const std::string path = (dir / io::files::kHistoryCsv).string();
  auto reader = io::CsvReader::open(path, std::nullopt);
  const auto& h = reader.header();
  std::vector<std::size_t> cols{column_index(h, "t", path)};
  for (const auto& name : in.parameters) {
    cols.push_back(column_index(h, name, path));
    cols.push_back(column_index(h, "sd_" + name, path));
  }
  // What the estimate figure draws: per parameter the estimate and its band's edges.
  std::vector<RowReducer::Series> series;
  for (std::size_t a = 0; a < in.parameters.size(); ++a) {
    const std::size_t s = 1 + 2 * a, sd = 2 + 2 * a;
    series.emplace_back([s](const std::vector<double>& r) { return r[s]; });
    series.emplace_back([s, sd](const std::vector<double>& r) { return r[s] - kZ95 * r[sd]; });
    series.emplace_back([s, sd](const std::vector<double>& r) { return r[s] + kZ95 * r[sd]; });
  }
  RowReducer reducer(recorded_rows(records, io::files::kHistoryCsv), std::move(series));
  std::vector<double> row(cols.size());
  std::uintmax_t rows = 0;
  while (reader.next()) {
    for (std::size_t i = 0; i < cols.size(); ++i) row[i] = reader.row()[cols[i]];
    reducer.add(row);
    ++rows;
  }
  in.history = reducer.finish();
  in.history_rows = rows;
  in.history_reduced = reducer.reduces();
  in.files.emplace_back(std::string(io::files::kHistoryCsv),
                        read_hash(reader, records, io::files::kHistoryCsv));
}

void read_innovations(const fs::path& dir, const std::vector<io::FileRecord>& records,
                      RecordingInputs& in) {
  const std::string path = (dir / io::files::kInnovationsCsv).string();
  in.innovations_header = io::innovations_header(in.names);
  auto reader = io::CsvReader::open(path, in.innovations_header);
  // A model file's partial measurements: the components an epoch did not measure are empty
  // (NaN), and each component's sums run over the epochs that measured it (as `cmkf verify`'s).
  if (in.model_file) reader.allow_empty_cells();
  const auto& h = in.innovations_header;
  const std::size_t m = in.names.size();
  const std::size_t t_col = column_index(h, "t", path), nis_col = column_index(h, "nis", path),
                    edited_col = column_index(h, "edited", path);
  std::vector<std::size_t> w_col, nu_col, sd_col;
  for (const auto& n : in.names) {
    w_col.push_back(column_index(h, "w_" + n, path));
    nu_col.push_back(column_index(h, "nu_" + n, path));
    sd_col.push_back(column_index(h, "nu_sd_" + n, path));
  }
  // What the innovations figure draws: per component the innovation and its +-3 sigma band.
  std::vector<RowReducer::Series> series;
  for (std::size_t k = 0; k < m; ++k) {
    series.emplace_back([c = nu_col[k]](const std::vector<double>& r) { return r[c]; });
    series.emplace_back([c = sd_col[k]](const std::vector<double>& r) { return 3.0 * r[c]; });
    series.emplace_back([c = sd_col[k]](const std::vector<double>& r) { return -3.0 * r[c]; });
  }
  const std::uintmax_t expected = recorded_rows(records, io::files::kInnovationsCsv);
  RowReducer reducer(expected, std::move(series));
  RowReducer average(expected >= kNisAverage ? expected - kNisAverage + 1 : 0,
                     {[](const std::vector<double>& r) { return r[1]; }});
  // The NIS window and the last kFigureLags normalised innovations, for sums taken in the
  // order the whole record's would be (the same bits).
  std::deque<double> window;
  double sum = 0.0;
  std::vector<double> average_row(2);
  std::vector<std::deque<double>> recent(m);
  in.w_square_sum.assign(m, 0.0);
  in.w_lag_sum.assign(m, std::vector<double>(kFigureLags, 0.0));
  std::uintmax_t rows = 0;
  while (reader.next()) {
    const std::vector<double>& r = reader.row();
    reducer.add(r);
    const double q = r[nis_col];
    sum += q;
    window.push_back(q);
    if (window.size() > kNisAverage) {
      sum -= window.front();
      window.pop_front();
    }
    if (window.size() == kNisAverage) {
      average_row[0] = r[t_col];
      average_row[1] = sum / static_cast<double>(kNisAverage);
      average.add(average_row);
    }
    for (std::size_t k = 0; k < m; ++k) {
      const double w = r[w_col[k]];
      if (std::isnan(w)) continue;
      in.w_square_sum[k] += w * w;
      auto& past = recent[k];
      // Lag L pairs w_{i-L} with w_i: in the whole record's sum over i of w_i w_{i+L}, the
      // term of index i - L, so the terms come in its order.
      for (std::size_t L = 1; L <= past.size(); ++L)
        in.w_lag_sum[k][L - 1] += past[past.size() - L] * w;
      past.push_back(w);
      if (past.size() > static_cast<std::size_t>(kFigureLags)) past.pop_front();
    }
    if (r[edited_col] != 0.0) {
      if (in.edited.size() < kEditedMarked) in.edited.push_back(r);
      ++in.edited_count;
    }
    ++rows;
  }
  // Lags the record is too short for are not drawn.
  for (auto& lags : in.w_lag_sum)
    lags.resize(
        std::min<std::size_t>(lags.size(), rows > 0 ? static_cast<std::size_t>(rows - 1) : 0));
  in.innovations = reducer.finish();
  in.nis_average = average.finish();
  in.updates = rows;
  in.innovations_reduced = reducer.reduces();
  in.files.emplace_back(std::string(io::files::kInnovationsCsv),
                        read_hash(reader, records, io::files::kInnovationsCsv));
}

}  // namespace

void read_recording_data(const fs::path& dir, RecordingInputs& in) {
  const std::string where = (dir / io::files::kEstimateJson).string();
  const std::vector<io::FileRecord> records = io::file_records_from_json(in.estimate, where);
  in.names = in.estimate.at("measurement_names").get<std::vector<std::string>>();
  in.model_file = in.estimate.value("format", std::string()) == io::kModelEstimateFormat;
  in.parameters = in.model_file ? in.estimate.at("parameters").get<std::vector<std::string>>()
                                : std::vector<std::string>{"S_vx", "S_vy"};
  read_history(dir, records, in);
  read_innovations(dir, records, in);
}

}  // namespace cmkf::reports::detail
