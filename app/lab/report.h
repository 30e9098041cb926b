// Files a headless run leaves behind: log.csv, metrics.json and SVG plots a person reads.
#pragma once

#include <string>
#include <vector>

#include "app/lab/log_stream.h"
#include "app/lab/session.h"
#include "app/lab/svg_plot.h"

namespace armlab::sim {

// Every logged value of one channel of the record, oldest first (empty when the record has no
// such channel). The plots, compare and the lessons address channels so, never by CSV name.
std::vector<double> ChannelSeries(const Session& session, const ChannelRef& channel);
// The time of every logged tick (the channel {"t"}).
std::vector<double> LoggedTimes(const Session& session);

// Writes DIR/log.csv (unless !csv), DIR/metrics.json and DIR/{tracking,errors,torques,
// disturbance,sliding}.svg. Creates DIR. Returns the files written.
// `status`, when not empty, replaces metrics.json's "status" (e.g. "interrupted", with
// `message`). Write errors throw std::runtime_error naming the file.
std::vector<std::string> WriteRunOutputs(const Session& session, const std::string& dir,
                                         bool csv = true, bool plots = true,
                                         const std::string& status = "",
                                         const std::string& message = "");
// A run whose log was streamed (log_stream.h, `armlab run`): the plots are drawn from its
// decimated copy instead of the session's log table, and metrics.json gets the log's "log"
// block (`log_json`, a JSON object: file, rows, rate, columns, complete). The log file itself
// is the stream's (not written here).
struct StreamedLog {
  const PlotHistory* history = nullptr;
  std::string log_json;
};
std::vector<std::string> WriteRunOutputs(const Session& session, const std::string& dir, bool plots,
                                         const std::string& status, const std::string& message,
                                         const StreamedLog& log);

// metrics.json of a run stopped by a signal before its first tick (loading, the reference's
// IK): the scenario, the controller, "status": "interrupted", `message`, 0 ticks.
std::string InterruptedMetricsJson(const Scenario& scenario, const std::string& message);

// Every file name WriteRunOutputs may write (what a later run into the same folder replaces).
const std::vector<std::string>& RunOutputNames();

// A one-line summary: "mse x/y/z = ... m^2, rms ... m, peak torque ..., RTF ...".
std::string Summary(const Session& session);

// Short "%.3g" formatting for tables; "n/a" for NaN (a figure that was not measured).
std::string Fmt(double v);
// A CSV cell: "%.10g", or empty for NaN and infinities (no "nan" in a shipped table).
std::string CsvNumber(double v);

}  // namespace armlab::sim
