// The sinks of the log-format plugin (libarmlab_log_formats.so): HDF5 and MATLAB log files
// (app/lab/log_sink.h describes both; sim::MakeLogSink loads this plugin for them).
#pragma once

#include <memory>

#include "app/lab/log_sink.h"

namespace armlab::log_formats {

std::unique_ptr<sim::LogSink> MakeH5Sink();
std::unique_ptr<sim::LogSink> MakeMatSink();

}  // namespace armlab::log_formats
