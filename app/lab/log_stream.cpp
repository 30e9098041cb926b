#include "app/lab/log_stream.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "app/lab/scenario.h"

namespace armlab::sim {
namespace {

std::string GroupOf(const Channel& c) { return c.key == "t" ? std::string("time") : c.key; }

}  // namespace

std::vector<std::string> LogColumnGroups(const LogLayout& layout) {
  std::vector<std::string> out;
  for (const Channel& c : layout.channels) {
    const std::string g = GroupOf(c);
    if (out.empty() || out.back() != g) out.push_back(g);
  }
  return out;
}

std::string LogColumnGroupList() {
  std::string out;
  for (const auto& g : LogColumnGroups(MakeLayout(1))) out += (out.empty() ? "" : ",") + g;
  return out;
}

std::vector<int> ParseLogColumns(const LogLayout& layout, const std::string& groups) {
  const std::vector<std::string> known = LogColumnGroups(layout);
  std::vector<std::string> asked;
  size_t start = 0;
  while (start <= groups.size()) {
    const size_t comma = std::min(groups.find(',', start), groups.size());
    asked.push_back(groups.substr(start, comma - start));
    start = comma + 1;
  }
  std::vector<char> take(known.size(), 0);
  take[0] = 1;  // time, always
  std::string list;
  for (const auto& g : known) list += (list.empty() ? "" : ", ") + g;
  for (const auto& a : asked) {
    if (a == "all") {
      std::fill(take.begin(), take.end(), 1);
      continue;
    }
    const auto it = std::find(known.begin(), known.end(), a);
    if (a.empty() || it == known.end()) {
      const std::string shown = a.size() > 40 ? a.substr(0, 40) + "..." : a;
      throw ScenarioError("--log-columns: unknown column group '" + shown + "' (groups: " + list +
                          ", or all)");
    }
    const size_t i = static_cast<size_t>(it - known.begin());
    if (take[i] && a != "time") {
      throw ScenarioError("--log-columns: the group '" + a + "' is named twice");
    }
    take[i] = 1;
  }
  std::vector<int> out;
  size_t group = 0;
  for (size_t c = 0; c < layout.channels.size(); ++c) {
    if (c > 0 && GroupOf(layout.channels[c]) != GroupOf(layout.channels[c - 1])) ++group;
    if (take[group]) out.push_back(static_cast<int>(c));
  }
  return out;
}

long LogRateStride(double rate_hz, double control_hz) {
  char buf[200];
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0) {
    std::snprintf(buf, sizeof buf, "--log-rate: %g Hz is not a positive rate", rate_hz);
    throw ScenarioError(buf);
  }
  if (rate_hz > control_hz * (1 + 1e-12)) {
    std::snprintf(buf, sizeof buf,
                  "--log-rate: %g Hz is above the control rate (%g Hz: a row per tick at most)",
                  rate_hz, control_hz);
    throw ScenarioError(buf);
  }
  const double ratio = control_hz / rate_hz;
  const double every = std::round(ratio);
  if (std::abs(ratio - every) > 1e-9 * ratio) {
    std::snprintf(buf, sizeof buf,
                  "--log-rate: %g Hz does not divide the control rate %g Hz (a row every whole "
                  "number of ticks: e.g. %g or %g Hz)",
                  rate_hz, control_hz, control_hz / std::ceil(ratio),
                  control_hz / std::floor(ratio));
    throw ScenarioError(buf);
  }
  return static_cast<long>(every);
}

// ------------------------------------------------------------------------------- PlotHistory

void PlotHistory::Configure(int columns, int time_column, size_t ticks, size_t buckets) {
  columns_ = columns;
  time_ = time_column;
  buckets_ = std::max<size_t>(1, buckets);
  per_bucket_ = std::max<size_t>(1, (ticks + buckets_ - 1) / buckets_);
  points_.assign(buckets_ * static_cast<size_t>(columns_), Point{0, 0, 0, 0, false});
  seen_ = 0;
}

void PlotHistory::Clear() {
  for (Point& p : points_) p.any = false;
  seen_ = 0;
}

void PlotHistory::Add(const double* row) {
  if (columns_ == 0) return;
  const size_t b = std::min(seen_ / per_bucket_, buckets_ - 1);
  ++seen_;
  const double t = row[time_];
  Point* p = points_.data() + b * static_cast<size_t>(columns_);
  for (int c = 0; c < columns_; ++c, ++p) {
    const double y = row[c];
    if (!std::isfinite(y)) continue;
    if (!p->any) {
      *p = Point{t, y, t, y, true};
      continue;
    }
    if (y < p->y_min) p->t_min = t, p->y_min = y;
    if (y > p->y_max) p->t_max = t, p->y_max = y;
  }
}

void PlotHistory::Series(int column, std::vector<double>* t, std::vector<double>* y) const {
  t->clear();
  y->clear();
  if (column < 0 || column >= columns_) return;
  for (size_t b = 0; b < buckets_; ++b) {
    const Point& p = points_[b * static_cast<size_t>(columns_) + static_cast<size_t>(column)];
    if (!p.any) continue;
    const bool min_first = p.t_min <= p.t_max;
    t->push_back(min_first ? p.t_min : p.t_max);
    y->push_back(min_first ? p.y_min : p.y_max);
    if (p.t_min != p.t_max) {
      t->push_back(min_first ? p.t_max : p.t_min);
      y->push_back(min_first ? p.y_max : p.y_min);
    }
  }
}

// --------------------------------------------------------------------------------- LogStream

LogStream::~LogStream() = default;

void LogStream::Open(const Options& options, const LogLayout& layout,
                     const LogAttributes& attributes) {
  options_ = options;
  if (options_.columns.empty()) {
    for (size_t c = 0; c < layout.channels.size(); ++c)
      options_.columns.push_back(static_cast<int>(c));
  }
  options_.every = std::max(1L, options_.every);
  options_.buffer_rows = std::max<size_t>(1, options_.buffer_rows);
  const std::vector<SinkColumn> all = SinkColumns(layout);
  columns_.clear();
  for (int c : options_.columns) columns_.push_back(all[static_cast<size_t>(c)]);
  attributes_ = attributes;
  buffer_.assign(options_.buffer_rows * columns_.size(), 0.0);
  last_.assign(layout.channels.size(), 0.0);
  history_.Configure(static_cast<int>(layout.channels.size()), layout.time, options_.ticks);
  Start();
}

void LogStream::Start() {
  open_ = true;
  if (!options_.path.empty()) {
    sink_ = MakeLogSink(options_.format);
    sink_->Open(options_.path, columns_, attributes_);
  }
  buffered_ = 0;
  seen_ = written_ = 0;
  last_written_ = true;
  history_.Clear();
}

void LogStream::Keep(const double* row) {
  if (!sink_) return;
  double* out = buffer_.data() + buffered_ * columns_.size();
  for (size_t i = 0; i < columns_.size(); ++i) out[i] = row[options_.columns[i]];
  ++written_;
  if (++buffered_ == options_.buffer_rows) Flush();
}

void LogStream::Flush() {
  if (buffered_ == 0) return;
  const size_t n = buffered_;
  buffered_ = 0;
  if (!error_.empty() || !sink_) return;
  try {
    sink_->AppendRows(buffer_.data(), n);
  } catch (const std::exception& e) {
    error_ = e.what();
  }
}

void LogStream::OnRow(const double* row) noexcept {
  if (!open_) return;
  history_.Add(row);
  if (seen_++ % options_.every == 0) {
    Keep(row);
    last_written_ = true;
  } else {
    std::copy(row, row + last_.size(), last_.begin());
    last_written_ = false;
  }
}

void LogStream::OnReset() noexcept {
  if (!open_ || seen_ == 0) return;  // nothing written yet: the file stays as opened
  try {
    sink_.reset();  // the sink's destructor closes the file; Start() replaces it
    Start();
  } catch (const std::exception& e) {
    error_ = e.what();
  }
}

void LogStream::Close(const std::vector<std::pair<std::string, std::string>>& text, bool last_row) {
  if (!open_) return;
  open_ = false;
  if (last_row && !last_written_) Keep(last_.data());
  last_written_ = true;
  Flush();
  if (error_.empty() && sink_) {
    try {
      for (const auto& [name, value] : text) sink_->AddText(name, value);
      sink_->Close();
    } catch (const std::exception& e) {
      error_ = e.what();
    }
  }
  sink_.reset();
  if (!error_.empty()) throw std::runtime_error(error_);
}

}  // namespace armlab::sim
