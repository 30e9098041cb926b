// Log files of a run, written by sinks fed row by row (`armlab run --log-format csv|h5|mat`):
// Open(path, columns, attributes), AppendRows(rows, count) any number of times, Close(). The
// rows are the session's log rows (LogLayout column order, SI units); a sink does not know
// where they come from, so the same sink serves a log written at the end of a run and one
// streamed to disk while it runs.
//
//   csv  log.csv: the project's one CSV writer (WriteCsvHeader / WriteCsvRow, 10 significant
//        digits); in-process.
//   h5   log.h5 (HDF5, libhdf5): one dataset per column group (q, q_d, tau, p, R, ...: the
//        record's keys; rows x joints, or rows for a one-column group), float64, chunked and
//        compressed (shuffle + deflate), extended as rows arrive; each dataset carries `units`
//        and `columns` (the CSV names of its columns) as attributes, the file the scenario,
//        controller and overrides as attributes of `/` and the gains as numeric attributes of
//        the group `/gains`.
//   mat  log.mat (MATLAB, libmatio): MAT v5 without compression (MATLAB's -v6): the struct
//        `log` with one field per CSV column (a rows x 1 double), `units` (a struct of the same
//        fields holding the unit strings), `info` (text attributes) and `gains`. v5 and not
//        v7.3 because scipy.io.loadmat reads v5 and not v7.3 (HDF5 inside: h5 covers that), and
//        MATLAB and Octave read both; uncompressed because matio's zlib cost 9x the CPU for 26 %
//        less (mat_sink.cpp; h5 is the compressed binary log). v5 holds at most 2 GiB per
//        variable (the 116-column paper log: 2.3 million rows, 38 min at 1 kHz; a longer log is
//        refused at Close, naming the file: use h5). A MAT v5 variable is written whole, so
//        this sink keeps the columns in memory until Close (8 bytes a value, as the session's
//        own log).
//
// h5 and mat live in a plugin, libarmlab_log_formats.so (app/log_formats), loaded only when one
// of them is asked for: HDF5 and matio bring 36 shared libraries (curl, ssl, kerberos, ...)
// that would otherwise load with every `armlab` process (+15-30 ms measured here per start).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace armlab::sim {

class Session;
struct LogLayout;

// One column: its CSV name ("q_1_rad"), its group (the record's key: "q"; "time" for the time
// column) and its unit ("rad", "" for quaternions and flags). A group's columns are adjacent.
struct SinkColumn {
  std::string name, group, unit;
};

// What a log file says about its run besides the rows.
struct LogAttributes {
  std::vector<std::pair<std::string, std::string>> text;  // scenario, controller, overrides, ...
  std::vector<std::pair<std::string, double>> gains;      // the controller's gains at the end
};

class LogSink {
 public:
  virtual ~LogSink() = default;
  // Creates (replaces) the file; throws std::runtime_error naming it.
  virtual void Open(const std::string& path, const std::vector<SinkColumn>& columns,
                    const LogAttributes& attributes) = 0;
  // `count` rows, row-major, columns.size() doubles each.
  virtual void AppendRows(const double* rows, size_t count) = 0;
  // One more text attribute of the file, before Close (a streamed log's "status" when the run
  // was interrupted); a CSV has no attributes and ignores it.
  virtual void AddText(const std::string& name, const std::string& value) {
    (void)name, (void)value;
  }
  // Writes what is buffered and closes; throws std::runtime_error naming the file.
  virtual void Close() = 0;
};

// "csv", "h5", "mat".
const std::vector<std::string>& LogFormats();
// "log.csv", "log.h5", "log.mat"; throws std::invalid_argument on another format.
std::string LogFileName(const std::string& format);
// A sink of the format (h5 / mat: from the plugin; std::runtime_error naming it when it cannot
// be loaded).
std::unique_ptr<LogSink> MakeLogSink(const std::string& format);

// The columns of a layout (the CSV's, with groups and units).
std::vector<SinkColumn> SinkColumns(const LogLayout& layout);
// The session's scenario (name, file, its text), controller, gain set, rate and gains.
LogAttributes RunLogAttributes(const Session& session);
// The session's log rows through a sink of `format` into `path` (attributes: RunLogAttributes
// plus `extra`).
void WriteLog(const Session& session, const std::string& path, const std::string& format,
              const std::vector<std::pair<std::string, std::string>>& extra = {});

}  // namespace armlab::sim

// The plugin's entry point (app/log_formats): a new sink for "h5" or "mat", nullptr otherwise.
extern "C" armlab::sim::LogSink* armlab_make_log_sink(const char* format);
