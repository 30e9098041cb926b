// The plugin's one exported symbol: sim::MakeLogSink looks it up with dlsym.
#include <cstring>

#include "app/log_formats/sinks.h"

extern "C" __attribute__((visibility("default"))) armlab::sim::LogSink* armlab_make_log_sink(
    const char* format) {
  if (std::strcmp(format, "h5") == 0) return armlab::log_formats::MakeH5Sink().release();
  if (std::strcmp(format, "mat") == 0) return armlab::log_formats::MakeMatSink().release();
  return nullptr;
}
