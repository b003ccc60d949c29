#pragma once
// What `cmkf report ESTIMATE_DIR` reads from an estimate folder, in memory that does not grow
// with the recording: history.csv and innovations.csv (one row per fix; days of 10 Hz fixes
// are gigabytes) are read once, row by row, hashing every byte, and only what the figures and
// tables need is kept: every row of a short record, and of a long one the rows that shape its
// figures (RowReducer); the NIS moving average and the autocorrelation are summed as the rows
// pass, in the order the whole record would be.
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "cmkf/constants.hpp"
#include "cmkf/format/evidence_format.hpp"

namespace cmkf::reports::detail {

/// Rows of a long table reduced, as they stream by, for line figures: up to kKeepAll rows are
/// all kept; beyond, the rows are cut into kBuckets runs of consecutive rows, and each run
/// keeps its first and last row, and for each series (a value computed from a row) the row of
/// its lowest and of its highest value and its first undefined one. This is the M4 rule the
/// renderer applies per pixel column (svg_plot.hpp, Decimation) applied to runs far narrower
/// than a pixel column (kBuckets against a figure's few hundred columns), so a reduced series
/// draws as the whole one would.
class RowReducer {
 public:
  using Series = std::function<double(const std::vector<double>&)>;
  static constexpr std::uintmax_t kKeepAll = std::uintmax_t{1} << 17;
  static constexpr std::uintmax_t kBuckets = 1024;

  /// `rows`: how many rows will be added (the file record's count); more are put in the last
  /// run.
  RowReducer(std::uintmax_t rows, std::vector<Series> series);
  void add(const std::vector<double>& row);
  /// The rows kept, in their order. Call once, after the last add().
  std::vector<std::vector<double>> finish();
  bool reduces() const { return !keep_all_; }

 private:
  struct Pick {
    std::uintmax_t index = 0;
    double value = 0.0;
    bool set = false;
    std::vector<double> row;
  };
  void take(Pick& p, const std::vector<double>& row, double value);
  void flush();

  std::uintmax_t rows_;
  std::vector<Series> series_;
  bool keep_all_;
  std::uintmax_t index_ = 0, bucket_ = 0;
  bool open_ = false;
  Pick first_, last_;
  std::vector<Pick> low_, high_, undefined_;
  std::vector<std::vector<double>> kept_;
};

/// The estimate figure's 95% band: +- kZ95 standard errors.
using cmkf::kZ95;
/// The figure lags of the innovations' autocorrelation (the checks test 1..5).
inline constexpr int kFigureLags = 50;
/// The NIS is drawn as its moving average over this many updates, with that average's region.
inline constexpr std::size_t kNisAverage = 600;
/// The edited fixes listed in the report's table (innovations.csv marks all of them).
inline constexpr std::size_t kEditedListed = 200;
/// Edited fixes marked in the innovations figure (the first ones; the table counts them all).
inline constexpr std::size_t kEditedMarked = 20000;

struct RecordingInputs {
  nlohmann::json estimate;
  io::Evidence evidence;
  std::vector<std::string> names;                          ///< measurement components
  /// The noise parameters as history.csv names them (the seed's: S_vx, S_vy; a model file's
  /// estimate.json `parameters`).
  std::vector<std::string> parameters;
  /// A model file's recording (io::kModelEstimateFormat): innovations may have empty
  /// cells (components an epoch did not measure).
  bool model_file = false;
  std::vector<std::pair<std::string, std::string>> files;  ///< (relative name, sha256) read
  /// history.csv: t, then per parameter its value and sd (S_vx, sd_S_vx, ...), of the rows kept.
  std::vector<std::vector<double>> history;
  std::uintmax_t history_rows = 0;
  bool history_reduced = false;
  /// innovations.csv: its rows kept, as in the file (header innovations_header(names)).
  std::vector<std::string> innovations_header;
  std::vector<std::vector<double>> innovations;
  std::uintmax_t updates = 0;
  bool innovations_reduced = false;
  /// (t, moving average) of the NIS over kNisAverage updates, reduced.
  std::vector<std::vector<double>> nis_average;
  /// Per component: sum of w^2 and, for lags 1..kFigureLags (fewer in a short record), the
  /// lag sums sum_i w_i w_{i+L}.
  std::vector<double> w_square_sum;
  std::vector<std::vector<double>> w_lag_sum;
  /// Edited fixes: how many; the first kEditedMarked rows (as innovations' rows).
  std::uintmax_t edited_count = 0;
  std::vector<std::vector<double>> edited;
};

/// Reads ESTIMATE_DIR's history.csv and innovations.csv into `in` (its estimate already read,
/// and the files checked against its records; each file's hash is appended to in.files).
/// @throws io::InputError located in the offending file.
void read_recording_data(const std::filesystem::path& dir, RecordingInputs& in);

/// Index of `name` in `header`. @throws io::InputError (`source:1: missing column NAME`).
std::size_t column_index(const std::vector<std::string>& header, const std::string& name,
                         const std::string& source);

}  // namespace cmkf::reports::detail
