// The project's own scope widget (ImPlot is not packaged in Debian): several time series drawn
// with ImDrawList, a legend whose entries toggle series, autoscale or a fixed range, a sliding
// window of 1..60 s, freeze, a hover read-out, and min/max decimation over a two-level block
// pyramid so that 60 s of 1 kHz data in many series costs O(pixels) per frame, not O(samples).
#pragma once

#include <imgui.h>

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace armlab::ui {

// A ring of samples (time + `channels` float values) with min/max over blocks of 16 and 256
// samples. Sample indices are global and monotonic: [begin(), end()) are available.
class SignalHistory {
 public:
  static constexpr size_t kBlock1 = 16, kBlock2 = 256;
  explicit SignalHistory(int channels, size_t capacity_pow2 = size_t{1} << 16);

  void Clear();
  void Push(double t, const float* values);  // values[channels()]; t must not decrease
  // Drops the samples from index n on (begin() <= n <= end()): the next Push is sample n
  // (a branch of the timeline continues the run from an earlier moment).
  void Truncate(size_t n);
  int channels() const { return channels_; }
  size_t begin() const { return end_ > capacity_ ? end_ - capacity_ : 0; }
  size_t end() const { return end_; }
  size_t capacity() const { return capacity_; }
  double Time(size_t i) const { return t_[i & mask_]; }
  float Value(int ch, size_t i) const {
    return v_[static_cast<size_t>(ch) * capacity_ + (i & mask_)];
  }
  size_t LowerBound(double t) const;  // first index in [begin, end) with Time >= t, or end
  // Min and max of channel ch over [i0, i1) (i0 < i1, both inside [begin, end)).
  void MinMax(int ch, size_t i0, size_t i1, float& mn, float& mx) const;

 private:
  int channels_;
  size_t capacity_, mask_, end_ = 0;
  std::vector<double> t_;
  std::vector<float> v_;                              // channel-major rings
  std::vector<float> b1min_, b1max_, b2min_, b2max_;  // per channel, capacity/kBlock rings
};

struct ScopeSeries {
  std::string label;
  int channel = 0;
  ImU32 color = 0xffffffff;
  bool visible = true;
  int ghost_channel = -1;  // the same signal in the reference run's history, -1: none
};

// A vertical line at a time of the run, with a short label (an event's peak, its settling).
struct ScopeMarker {
  double t = 0.0;
  ImU32 color = 0xffffffff;
  const char* label = "";  // a literal
};

struct ScopeConfig {
  std::string title, unit;
  std::vector<ScopeSeries> series;
  std::vector<ScopeMarker> markers;  // drawn when inside the window
  bool autoscale = true;
  float fixed_min = -1.f, fixed_max = 1.f;
  float scale = 1.f;  // display multiplier (e.g. 1000 for mm)
};

struct ScopeView {
  double t_end = 0.0;    // right edge (s)
  double window = 10.0;  // width (s); under kMillisecondWindow the time axis reads in ms
  // The timeline's moment (s): a vertical cursor in every scope; NaN: none.
  double cursor_t = std::numeric_limits<double>::quiet_NaN();
};
constexpr ImU32 kTimelineCursor = IM_COL32(255, 214, 90, 230);
constexpr double kMillisecondWindow = 0.1;

// A ghost trace's colour: a pale shade of the series colour (drawn dashed, over the live trace).
ImU32 GhostColor(ImU32 color);

// The least size a scope is drawn at (pixels).
constexpr float kScopeMinWidth = 120.f, kScopeMinHeight = 60.f;

// Draws one scope filling `size` (negative or zero components take the available region).
// Returns true while hovered. Right-click opens its options (autoscale, fixed range).
// With plot_bg == nullptr the plot area's background is filled with ImDrawList; otherwise its
// rectangle is returned there and the caller fills it (e.g. with a scissored glClear, which a
// software rasterizer does far faster than blended triangles). With a `ghost` (a pinned
// reference run, its own time from 0), every series with a ghost_channel also draws that
// channel of the ghost, pale and dashed over the live traces, at the same times.
// Where a scope drew its parts (screen pixels x0 y0 x1 y1), for the layout tests: the legend
// is outside the plot area (on the title's row, on rows of its own, or collapsed into a toggle
// that opens it); the tick labels never overlap each other or the unit.
struct ScopeLayout {
  ImVec4 scope, plot, title, legend, x_unit;
  std::vector<ImVec4> x_labels;
  bool legend_collapsed = false;
};
// The least plot-area height a scope keeps (the plots scroll below it), and the scope's least
// height for it at the current font (title row and time axis included).
constexpr float kScopeMinPlotHeight = 120.f;
float ScopeMinHeight(const ScopeConfig& cfg, float width);
// Rows the legend needs below the title at `width` (0: it fits on the title's row).
int LegendRowsBelowTitle(const ScopeConfig& cfg, float width);

bool DrawScope(const char* id, ScopeConfig& cfg, const SignalHistory& h, const ScopeView& view,
               ImVec2 size, ImVec4* plot_bg = nullptr, const SignalHistory* ghost = nullptr,
               ScopeLayout* layout = nullptr);

constexpr ImU32 kScopeBackground = IM_COL32(20, 22, 27, 255);

// Nice tick step (1, 2, 5 x 10^k) for a range that should show about `target` ticks.
double NiceStep(double range, int target);

}  // namespace armlab::ui
