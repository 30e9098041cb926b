// A run's log streamed to disk while it runs (`armlab run`): every row the session records goes
// through a bounded buffer to the chosen format's sink (log_sink.h), so that memory does not
// grow with the run's length; a decimated copy of every column (PlotHistory, a fixed budget)
// is kept for the run's plots. Smaller logs: a row every N ticks (--log-rate) and only some
// column groups (--log-columns).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "app/lab/log.h"
#include "app/lab/log_sink.h"

namespace armlab::sim {

// The column groups of a layout, in column order: "time", then the record's keys ("q_d", "q",
// "qd_d", "qd", "e", "p_d", "p", "R_d", "R", "e_p", "e_rot", "tau", ...; the h5 log's datasets).
std::vector<std::string> LogColumnGroups(const LogLayout& layout);
// The same for any arm (the keys do not depend on the joint count), comma-separated: --help.
std::string LogColumnGroupList();
// "q,q_d,tau" (or "all"): the columns of those groups, in the layout's order, "time" always
// first. ScenarioError naming --log-columns on an empty list, an unknown or repeated group.
std::vector<int> ParseLogColumns(const LogLayout& layout, const std::string& groups);
// --log-rate HZ as a tick stride: HZ > 0, at most control_hz, and control_hz / HZ a whole number
// (the rows are ticks, sampled: see LogStream). ScenarioError naming --log-rate otherwise.
long LogRateStride(double rate_hz, double control_hz);

// Min/max decimation of every column within a fixed budget: the run's ticks (known when it
// starts) are split into `buckets` equal runs of ticks, and each bucket keeps, per column, the
// samples where the column is smallest and largest (with their times), in time order. The
// extremes of every column show in a plot drawn from it at any width up to `buckets` points;
// memory is columns x buckets x 4 doubles whatever the run's length (1024 buckets, 129
// columns: 4.2 MB). A run of at most `buckets` ticks is kept whole. Non-finite values are left
// out (as the plots leave them out).
class PlotHistory {
 public:
  static constexpr size_t kBuckets = 1024;
  void Configure(int columns, int time_column, size_t ticks, size_t buckets = kBuckets);
  void Clear();
  void Add(const double* row);  // one row per tick, in order
  // The kept points of `column`, in time order.
  void Series(int column, std::vector<double>* t, std::vector<double>* y) const;
  size_t rows_seen() const { return seen_; }

 private:
  struct Point {
    double t_min, y_min, t_max, y_max;
    bool any;
  };
  int columns_ = 0, time_ = 0;
  size_t buckets_ = 0, per_bucket_ = 1, seen_ = 0;
  std::vector<Point> points_;  // bucket-major: points_[bucket * columns_ + column]
};

// The log of a run as it goes: a LogObserver (SessionOptions::log_observer) that writes the
// selected columns of every `every`-th row (ticks 0, every, 2 every, ...: sampled, not averaged,
// so that each row is a tick as it happened, flags and quaternions included; Close can add the
// run's last row, a divergence's, when it is not one of them) through a buffer of
// `buffer_rows` rows to a sink,
// and feeds every row to a PlotHistory. A write error while streaming is kept and thrown by
// Close (the session's Step() never throws); a Reset (the next pass) starts the file again.
class LogStream final : public LogObserver {
 public:
  struct Options {
    std::string path, format = "csv";  // no path: no file, only the PlotHistory
    std::vector<int> columns;          // empty: every column
    long every = 1;
    size_t buffer_rows = 256;
    size_t ticks = 0;  // the run's length, for the PlotHistory's buckets
  };
  ~LogStream() override;
  // Opens the file (std::runtime_error naming it). `attributes` as log_sink.h's.
  void Open(const Options& options, const LogLayout& layout, const LogAttributes& attributes);
  void OnRow(const double* row) noexcept override;
  void OnReset() noexcept override;
  // Writes the buffered rows (and, with `last_row`, the run's last row when it was not
  // written), adds `text` to the file's attributes (h5, mat; a CSV has none: metrics.json
  // describes it), closes. Throws std::runtime_error naming the file, also for a write error
  // seen while streaming.
  void Close(const std::vector<std::pair<std::string, std::string>>& text = {},
             bool last_row = false);
  const PlotHistory& history() const { return history_; }
  long rows_written() const { return written_; }
  long ticks_seen() const { return seen_; }
  const Options& options() const { return options_; }

 private:
  void Start();
  void Flush();
  void Keep(const double* row);
  Options options_;
  std::vector<SinkColumn> columns_;
  LogAttributes attributes_;
  std::unique_ptr<LogSink> sink_;
  std::vector<double> buffer_, last_;
  size_t buffered_ = 0;
  long seen_ = 0, written_ = 0;
  bool last_written_ = true, open_ = false;
  std::string error_;
  PlotHistory history_;
};

}  // namespace armlab::sim
