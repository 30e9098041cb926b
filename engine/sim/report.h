// Files a headless run leaves behind: log.csv, metrics.json and SVG plots a person reads.
#pragma once

#include <string>
#include <vector>

#include "engine/sim/session.h"
#include "engine/sim/svg_plot.h"

namespace armlab::sim {

// One column of a session's log as a vector (empty when the column does not exist).
std::vector<double> LogColumn(const Session& session, const std::string& name);

// Writes DIR/log.csv (unless !csv), DIR/metrics.json and DIR/{tracking,errors,torques,
// disturbance,sliding}.svg. Creates DIR. Returns the files written.
std::vector<std::string> WriteRunOutputs(const Session& session, const std::string& dir,
                                         bool csv = true, bool plots = true);

// A one-line summary: "mse x/y/z = ... m^2, rms ... m, peak torque ..., RTF ...".
std::string Summary(const Session& session);

// Short "%.3g" formatting for tables.
std::string Fmt(double v);

}  // namespace armlab::sim
