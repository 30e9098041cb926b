#include "app/lab/log_sink.h"

#include <dlfcn.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "app/lab/session.h"
#include "engine/model/input_file.h"

namespace armlab::sim {
namespace {

// CSV: the writer of Log::WriteCsv (the same header, rows and 1 MiB stdio buffer), so that a
// log.csv through this sink is byte-identical to Session::WriteCsv's.
class CsvSink final : public LogSink {
 public:
  ~CsvSink() override {
    if (f_) std::fclose(f_);
  }
  void Open(const std::string& path, const std::vector<SinkColumn>& columns,
            const LogAttributes&) override {
    path_ = path;
    columns_ = static_cast<int>(columns.size());
    f_ = std::fopen(path.c_str(), "w");
    if (!f_) throw std::runtime_error("cannot write " + path);
    buffer_.resize(size_t{1} << 20);
    std::setvbuf(f_, buffer_.data(), _IOFBF, buffer_.size());
    std::vector<std::string> names;
    for (const auto& c : columns) names.push_back(c.name);
    WriteCsvHeader(f_, names);
  }
  void AppendRows(const double* rows, size_t count) override {
    for (size_t i = 0; i < count; ++i) {
      WriteCsvRow(f_, rows + i * static_cast<size_t>(columns_), columns_);
    }
  }
  void Close() override {
    const bool failed = std::ferror(f_) != 0;
    const int closed = std::fclose(f_);
    f_ = nullptr;
    if (closed != 0 || failed) throw std::runtime_error("cannot write " + path_);
  }

 private:
  std::string path_;
  int columns_ = 0;
  std::FILE* f_ = nullptr;
  std::vector<char> buffer_;
};

using MakeFn = LogSink* (*)(const char*);

// The plugin: beside the running executable (armlab, armlab-gui), else where the build put it.
MakeFn PluginEntry() {
  static MakeFn entry = nullptr;
  static std::string error;
  if (entry || !error.empty()) {
    if (!entry) throw std::runtime_error(error);
    return entry;
  }
  const char* kName = "libarmlab_log_formats.so";
  std::vector<std::string> candidates;
  std::error_code ec;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) candidates.push_back((self.parent_path() / kName).string());
#ifdef ARMLAB_LOG_FORMATS_PLUGIN
  candidates.push_back(ARMLAB_LOG_FORMATS_PLUGIN);
#endif
  std::string tried;
  for (const auto& path : candidates) {
    if (!std::filesystem::exists(path, ec)) {
      tried += (tried.empty() ? "" : ", ") + path;
      continue;
    }
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      error = std::string("cannot load ") + path + " (" + dlerror() + ")";
      throw std::runtime_error(error);
    }
    entry = reinterpret_cast<MakeFn>(dlsym(handle, "armlab_make_log_sink"));
    if (!entry) {
      error = path + ": no armlab_make_log_sink (not armlab's log-format plugin)";
      throw std::runtime_error(error);
    }
    return entry;
  }
  error = std::string("the h5 and mat log formats need ") + kName + " (not found: " + tried +
          "); build it with scripts/build.sh release armlab";
  throw std::runtime_error(error);
}

}  // namespace

const std::vector<std::string>& LogFormats() {
  static const std::vector<std::string> formats = {"csv", "h5", "mat"};
  return formats;
}

std::string LogFileName(const std::string& format) {
  const auto& f = LogFormats();
  if (std::find(f.begin(), f.end(), format) == f.end()) {
    throw std::invalid_argument("unknown log format '" + format + "' (csv, h5 or mat)");
  }
  return "log." + format;
}

std::unique_ptr<LogSink> MakeLogSink(const std::string& format) {
  LogFileName(format);  // known
  if (format == "csv") return std::make_unique<CsvSink>();
  std::unique_ptr<LogSink> sink(PluginEntry()(format.c_str()));
  if (!sink) throw std::runtime_error("the log-format plugin does not write '" + format + "'");
  return sink;
}

std::vector<SinkColumn> SinkColumns(const LogLayout& layout) {
  std::vector<SinkColumn> out;
  out.reserve(layout.channels.size());
  for (const auto& c : layout.channels) {
    out.push_back({c.name, c.key == "t" ? std::string("time") : c.key, c.unit});
  }
  return out;
}

LogAttributes RunLogAttributes(const Session& s) {
  LogAttributes a;
  const Scenario& sc = s.scenario();
  a.text.emplace_back("scenario", sc.name);
  a.text.emplace_back("scenario_file", sc.path);
  a.text.emplace_back("scenario_json",
                      sc.path.empty() ? std::string() : ReadInputFile(sc.path, kScenarioFile));
  a.text.emplace_back("urdf", sc.urdf);
  a.text.emplace_back("controller", s.controller_name());
  a.text.emplace_back("gain_set", s.gain_set());
  a.text.emplace_back("control_hz", nlohmann::json(sc.rates.control_hz).dump());
  a.text.emplace_back("duration_s", nlohmann::json(sc.duration_s).dump());
  a.text.emplace_back("model_uncertainty", nlohmann::json(s.uncertainty()).dump());
  for (const auto& p : s.Params()) a.gains.emplace_back(p.name, *p.value);
  return a;
}

void WriteLog(const Session& s, const std::string& path, const std::string& format,
              const std::vector<std::pair<std::string, std::string>>& extra) {
  LogAttributes attributes = RunLogAttributes(s);
  attributes.text.insert(attributes.text.end(), extra.begin(), extra.end());
  auto sink = MakeLogSink(format);
  sink->Open(path, SinkColumns(s.layout()), attributes);
  // Row by row, as a log streamed while the run goes would feed it (the rows of a ring log
  // are not contiguous in memory).
  const Log& log = s.log();
  for (size_t i = 0; i < log.rows(); ++i) sink->AppendRows(log.Row(i), 1);
  sink->Close();
}

}  // namespace armlab::sim
