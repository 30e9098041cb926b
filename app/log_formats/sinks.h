// The sinks of the log-format plugin (libarmlab_log_formats.so): HDF5 and MATLAB log files
// (app/lab/log_sink.h describes both; sim::MakeLogSink loads this plugin for them).
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "app/lab/log_sink.h"

namespace armlab::log_formats {

std::unique_ptr<sim::LogSink> MakeH5Sink();
std::unique_ptr<sim::LogSink> MakeMatSink();

// Appends a MAT v5 variable to `out`: the 1 x 1 struct `name` with one field per name, each a
// rows x 1 double column whose bytes `column(i, out)` writes (rows doubles, native order: the
// file's, matio writes native MAT v5); false on a write error (mat_log_element.cpp).
bool WriteLogStruct(std::FILE* out, const std::string& name, const std::vector<std::string>& fields,
                    uint64_t rows, const std::function<bool(size_t, std::FILE*)>& column);

}  // namespace armlab::log_formats
