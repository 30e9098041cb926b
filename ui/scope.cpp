#include "ui/scope.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace armlab::ui {

SignalHistory::SignalHistory(int channels, size_t capacity_pow2)
    : channels_(channels), capacity_(capacity_pow2), mask_(capacity_pow2 - 1) {
  const size_t c = static_cast<size_t>(channels);
  t_.assign(capacity_, 0.0);
  v_.assign(c * capacity_, 0.f);
  b1min_.assign(c * (capacity_ / kBlock1), 0.f);
  b1max_ = b1min_;
  b2min_.assign(c * (capacity_ / kBlock2), 0.f);
  b2max_ = b2min_;
}

void SignalHistory::Clear() { end_ = 0; }

void SignalHistory::Push(double t, const float* values) {
  const size_t n = end_;
  t_[n & mask_] = t;
  const size_t n1 = capacity_ / kBlock1, n2 = capacity_ / kBlock2;
  const size_t b1 = (n / kBlock1) & (n1 - 1), b2 = (n / kBlock2) & (n2 - 1);
  const bool first1 = n % kBlock1 == 0, first2 = n % kBlock2 == 0;
  for (int ch = 0; ch < channels_; ++ch) {
    const size_t c = static_cast<size_t>(ch);
    const float x = values[ch];
    v_[c * capacity_ + (n & mask_)] = x;
    float& mn1 = b1min_[c * n1 + b1];
    float& mx1 = b1max_[c * n1 + b1];
    if (first1) {
      mn1 = mx1 = x;
    } else {
      mn1 = std::min(mn1, x);
      mx1 = std::max(mx1, x);
    }
    float& mn2 = b2min_[c * n2 + b2];
    float& mx2 = b2max_[c * n2 + b2];
    if (first2) {
      mn2 = mx2 = x;
    } else {
      mn2 = std::min(mn2, x);
      mx2 = std::max(mx2, x);
    }
  }
  end_ = n + 1;
}

void SignalHistory::Truncate(size_t n) {
  if (n >= end_ || n < begin()) return;
  end_ = n;
  // The blocks n falls inside of hold the dropped samples' extremes: again those of the
  // samples before n (the next Push extends them).
  const size_t n1 = capacity_ / kBlock1, n2 = capacity_ / kBlock2;
  const size_t s1 = n - n % kBlock1, s2 = n - n % kBlock2;
  for (int ch = 0; ch < channels_; ++ch) {
    const size_t c = static_cast<size_t>(ch);
    auto refold = [&](size_t from, float& mn, float& mx) {
      for (size_t i = std::max(from, begin()); i < n; ++i) {
        const float x = v_[c * capacity_ + (i & mask_)];
        mn = i == std::max(from, begin()) ? x : std::min(mn, x);
        mx = i == std::max(from, begin()) ? x : std::max(mx, x);
      }
    };
    if (s1 < n)
      refold(s1, b1min_[c * n1 + ((n / kBlock1) & (n1 - 1))],
             b1max_[c * n1 + ((n / kBlock1) & (n1 - 1))]);
    if (s2 < n)
      refold(s2, b2min_[c * n2 + ((n / kBlock2) & (n2 - 1))],
             b2max_[c * n2 + ((n / kBlock2) & (n2 - 1))]);
  }
}

size_t SignalHistory::LowerBound(double t) const {
  size_t lo = begin(), hi = end_;
  while (lo < hi) {
    const size_t mid = lo + (hi - lo) / 2;
    if (Time(mid) < t) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return lo;
}

void SignalHistory::MinMax(int ch, size_t i0, size_t i1, float& mn, float& mx) const {
  const size_t c = static_cast<size_t>(ch);
  const size_t n1 = capacity_ / kBlock1, n2 = capacity_ / kBlock2;
  const float* v = &v_[c * capacity_];
  mn = std::numeric_limits<float>::infinity();
  mx = -mn;
  size_t i = i0;
  while (i < i1) {
    if (i % kBlock2 == 0 && i + kBlock2 <= i1) {
      const size_t b = (i / kBlock2) & (n2 - 1);
      mn = std::min(mn, b2min_[c * n2 + b]);
      mx = std::max(mx, b2max_[c * n2 + b]);
      i += kBlock2;
    } else if (i % kBlock1 == 0 && i + kBlock1 <= i1) {
      const size_t b = (i / kBlock1) & (n1 - 1);
      mn = std::min(mn, b1min_[c * n1 + b]);
      mx = std::max(mx, b1max_[c * n1 + b]);
      i += kBlock1;
    } else {
      const float x = v[i & mask_];
      mn = std::min(mn, x);
      mx = std::max(mx, x);
      ++i;
    }
  }
}

double NiceStep(double range, int target) {
  if (!(range > 0.0) || !std::isfinite(range)) return 1.0;
  const double raw = range / std::max(target, 1);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p;
  return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

namespace {

void FormatValue(char* buf, size_t n, double v, double step) {
  const double a = std::fabs(v);
  if (a != 0.0 && (a < 1e-3 || a >= 1e5)) {
    std::snprintf(buf, n, "%.1e", v);
  } else {
    const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step))), 0, 6);
    std::snprintf(buf, n, "%.*f", decimals, v);
  }
}

// Column boundaries of [t0, t0 + window) in `cols` columns: idx[c] is the first sample of
// column c (O(cols log n), independent of the samples in view).
void Columns(const SignalHistory& h, double t0, double window, int cols, std::vector<size_t>* idx) {
  idx->resize(static_cast<size_t>(cols) + 1);
  const size_t k0 = h.begin() < h.end() ? h.LowerBound(t0) : h.end();
  for (int c = 0; c <= cols; ++c) {
    (*idx)[static_cast<size_t>(c)] = c == 0 ? k0 : h.LowerBound(t0 + window * c / cols);
  }
}

}  // namespace

ImU32 GhostColor(ImU32 color) {
  const ImU32 r = (color >> IM_COL32_R_SHIFT) & 0xff, g = (color >> IM_COL32_G_SHIFT) & 0xff,
              b = (color >> IM_COL32_B_SHIFT) & 0xff;
  // A third of the colour, two thirds a mid grey: a pale shade of the same hue, which no blend
  // of the live colour with the dark background can give (those only darken it).
  auto mix = [](ImU32 c) { return (c + 300) / 3; };
  return IM_COL32(mix(r), mix(g), mix(b), 255);
}

namespace {

float EntryWidth(const ScopeSeries& s, float fh) {
  return fh * 0.9f + ImGui::CalcTextSize(s.label.c_str()).x + fh * 0.5f;
}

}  // namespace

// Rows the legend takes below the title in a scope `width` wide: 0 when it fits on the title's
// row (DrawScope's layout).
int LegendRowsBelowTitle(const ScopeConfig& cfg, float width) {
  const float fh = ImGui::GetFontSize();
  const float left = fh * 3.6f, right = 6.f;
  float legend_w = 0.f;
  for (const auto& s : cfg.series) legend_w += EntryWidth(s, fh);
  const std::string unit = cfg.unit.empty() ? "" : "[" + cfg.unit + "]";
  const float title_w = ImGui::CalcTextSize(cfg.title.c_str()).x +
                        (unit.empty() ? 0.f : fh * 0.5f + ImGui::CalcTextSize(unit.c_str()).x);
  if (cfg.series.empty() || 2 + title_w + fh + legend_w <= width - right) return 0;
  int rows = 0;
  float lx = 0.f;
  const float room = width - left - right - 8;
  for (const auto& s : cfg.series) {
    const float w = EntryWidth(s, fh);
    if (rows == 0 || (lx + w > room && lx > 0)) {
      ++rows;
      lx = 0.f;
    }
    lx += w;
  }
  return rows;
}

namespace {

// Where one scope draws this frame and its axes' mapping, shared by DrawScope's parts.
struct ScopeFrame {
  ImDrawList* dl = nullptr;
  float fh = 13.f;
  ImVec2 p0, size, a, b;  // the scope, the plot area's corners
  float W = 1.f, H = 1.f;
  double window = 1.0, t0 = 0.0, t1 = 1.0;
  bool ms = false;  // the time axis in ms
  float ymin = -1.f, ymax = 1.f, scale = 1.f;
  int cols = 1;  // decimation columns
  float X(double t) const { return a.x + static_cast<float>((t - t0) / window) * W; }
  float Y(float v) const {
    return std::clamp(b.y - (v - ymin) / (ymax - ymin) * H, a.y - 1e4f, b.y + 1e4f);
  }
};

enum class LegendMode { kInline, kRows, kCollapsed };

struct LegendEntry {
  size_t index;
  ImVec2 min, max;
  bool hovered;
};

constexpr ImU32 kLabelColor = IM_COL32(170, 175, 185, 255);

// The collapsed legend's toggle and popup, or the legend's entries as buttons (click: hide /
// show a series), before the plot's own button so that they win the mouse. Returns the room
// left for the title.
float LegendButtons(ScopeConfig& cfg, const ScopeFrame& f, LegendMode mode, float title_h,
                    std::vector<LegendEntry>* legend, ScopeLayout* lay) {
  const float fh = f.fh, row_h = fh + 2, x_hi = f.p0.x + f.size.x - 6.f;
  float legend_w = 0.f;
  for (const auto& s : cfg.series) legend_w += EntryWidth(s, fh);
  float title_room = x_hi - (f.p0.x + 2);
  if (mode == LegendMode::kCollapsed) {
    const char* toggle = "legend";
    const float toggle_w = ImGui::CalcTextSize(toggle).x + fh * 0.6f;
    const ImVec2 t0(x_hi - toggle_w, f.p0.y + 1), t1(x_hi, f.p0.y + 1 + row_h);
    ImGui::SetCursorScreenPos(t0);
    if (ImGui::InvisibleButton("##legend_toggle", ImVec2(toggle_w, row_h)))
      ImGui::OpenPopup("##legend_popup");
    const bool hov = ImGui::IsItemHovered();
    f.dl->AddRectFilled(t0, t1, hov ? IM_COL32(60, 64, 74, 255) : IM_COL32(40, 44, 52, 255));
    f.dl->AddText(ImVec2(t0.x + fh * 0.3f, t0.y + 1), IM_COL32(200, 204, 214, 255), toggle);
    lay->legend = ImVec4(t0.x, t0.y, t1.x, t1.y);
    if (ImGui::BeginPopup("##legend_popup")) {
      for (auto& s : cfg.series) {
        ImGui::PushStyleColor(ImGuiCol_CheckMark, ImGui::ColorConvertU32ToFloat4(s.color));
        ImGui::Checkbox(s.label.c_str(), &s.visible);
        ImGui::PopStyleColor();
      }
      ImGui::EndPopup();
    }
    return t0.x - fh * 0.5f - (f.p0.x + 2);
  }
  if (cfg.series.empty()) return title_room;
  const bool inline_row = mode == LegendMode::kInline;
  float lx = inline_row ? x_hi - legend_w : f.a.x;
  float ly = inline_row ? f.p0.y + 1 : f.p0.y + title_h;
  if (inline_row) title_room = lx - fh * 0.5f - (f.p0.x + 2);
  const ImVec2 first(lx, ly);
  float lx1 = lx, ly1 = ly;
  for (size_t i = 0; i < cfg.series.size(); ++i) {
    auto& s = cfg.series[i];
    const float w = EntryWidth(s, fh);
    if (mode == LegendMode::kRows && lx + w > f.b.x - 4 && lx > f.a.x) {
      lx = f.a.x;
      ly += row_h;
    }
    ImGui::SetCursorScreenPos(ImVec2(lx, ly));
    ImGui::PushID(static_cast<int>(i));
    if (ImGui::InvisibleButton("##leg", ImVec2(w - fh * 0.3f + 2, row_h))) s.visible = !s.visible;
    const bool hov = ImGui::IsItemHovered();
    if (hov) ImGui::SetTooltip("click: show/hide %s", s.label.c_str());
    ImGui::PopID();
    legend->push_back({i, ImVec2(lx, ly), ImVec2(lx + w - fh * 0.3f + 2, ly + row_h), hov});
    lx1 = std::max(lx1, lx + w - fh * 0.3f + 2);
    ly1 = std::max(ly1, ly + row_h);
    lx += w;
  }
  lay->legend = ImVec4(first.x, first.y, lx1, ly1);
  return title_room;
}

// The plot's button (hover, the right-click options: autoscale, fixed range, series).
bool PlotButton(ScopeConfig& cfg, const ScopeFrame& f) {
  ImGui::SetCursorScreenPos(f.p0);
  ImGui::InvisibleButton("##plot", f.size);
  const bool hovered = ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenOverlapped);
  if (ImGui::BeginPopupContextItem("##opts")) {
    ImGui::Checkbox("Autoscale", &cfg.autoscale);
    ImGui::BeginDisabled(cfg.autoscale);
    ImGui::SetNextItemWidth(f.fh * 8);
    ImGui::InputFloat("min", &cfg.fixed_min, 0, 0, "%.4g");
    ImGui::SetNextItemWidth(f.fh * 8);
    ImGui::InputFloat("max", &cfg.fixed_max, 0, 0, "%.4g");
    ImGui::EndDisabled();
    for (auto& s : cfg.series) ImGui::Checkbox(s.label.c_str(), &s.visible);
    ImGui::EndPopup();
  }
  return hovered;
}

// The y range: the fixed one, or the visible series' (and their ghosts') extremes padded; any
// range finite, ordered and resolvable, else -1 .. 1.
void YRange(const ScopeConfig& cfg, const SignalHistory& h, const std::vector<size_t>& idx,
            const SignalHistory* ghost, const std::vector<size_t>& gidx, ScopeFrame* f) {
  float ymin = cfg.fixed_min, ymax = cfg.fixed_max;
  if (cfg.autoscale) {
    ymin = std::numeric_limits<float>::infinity();
    ymax = -ymin;
    auto extend = [&](const SignalHistory& src, const std::vector<size_t>& ix, int ch) {
      const size_t i0 = ix.front(), i1 = ix.back();
      if (ch < 0 || ch >= src.channels() || i1 <= i0) return;
      float mn, mx;
      src.MinMax(ch, i0, i1, mn, mx);
      ymin = std::min(ymin, mn * f->scale);
      ymax = std::max(ymax, mx * f->scale);
    };
    for (const auto& s : cfg.series) {
      if (!s.visible) continue;
      extend(h, idx, s.channel);
      if (ghost) extend(*ghost, gidx, s.ghost_channel);
    }
    if (!std::isfinite(ymin) || !std::isfinite(ymax)) {
      ymin = -1.f;
      ymax = 1.f;
    }
    // A flat trace gets a span of 10 % of its level (at least 1e-3 display units).
    const float mid = 0.5f * (ymin + ymax);
    const float min_half = std::max(1e-3f, 0.05f * std::fabs(mid));
    if (ymax - ymin < 2 * min_half) {
      ymin = mid - min_half;
      ymax = mid + min_half;
    }
    const float pad = (ymax - ymin) * 0.08f;
    ymin -= pad;
    ymax += pad;
  }
  const float level = std::max(std::fabs(ymin), std::fabs(ymax));
  if (!std::isfinite(ymin) || !std::isfinite(ymax) || !(ymax > ymin) || level > 1e30f ||
      !(ymax - ymin > 1e-5f * std::max(level, 1e-6f))) {
    ymin = -1.f;
    ymax = 1.f;
  }
  f->ymin = ymin;
  f->ymax = ymax;
}

// Grid lines and tick labels (at most kMaxTicks per axis, counted), the time unit, the zero line.
void DrawAxes(const ScopeFrame& f, ScopeLayout* lay) {
  const ImU32 grid = IM_COL32(255, 255, 255, 22);
  ImDrawList* dl = f.dl;
  const float fh = f.fh;
  char buf[64];
  const double ys = NiceStep(f.ymax - f.ymin, std::max(2, static_cast<int>(f.H / (fh * 2.2f))));
  constexpr int kMaxTicks = 64;
  const double y_first = std::ceil(f.ymin / ys) * ys;
  const int y_ticks = static_cast<int>(
      std::clamp(std::floor((f.ymax - y_first) / ys) + 1.0, 0.0, static_cast<double>(kMaxTicks)));
  for (int k = 0; k < y_ticks; ++k) {
    const double y = y_first + k * ys;
    const float py = f.Y(static_cast<float>(y));
    dl->AddLine(ImVec2(f.a.x, py), ImVec2(f.b.x, py), grid);
    FormatValue(buf, sizeof buf, std::fabs(y) < ys * 1e-6 ? 0.0 : y, ys);
    const ImVec2 ts = ImGui::CalcTextSize(buf);
    dl->AddText(ImVec2(f.a.x - ts.x - 4, py - ts.y * 0.5f), kLabelColor, buf);
  }
  const double xs = NiceStep(f.window, std::max(2, static_cast<int>(f.W / (fh * 5))));
  const char* x_unit = f.ms ? "t [ms]" : "t [s]";
  dl->AddText(ImVec2(f.p0.x + 2, f.b.y + 1), kLabelColor, x_unit);
  float label_right = f.p0.x + 2 + ImGui::CalcTextSize(x_unit).x;
  lay->x_unit = ImVec4(f.p0.x + 2, f.b.y + 1, label_right, f.b.y + 1 + fh);
  const double x_first = std::max(0.0, std::ceil(f.t0 / xs) * xs);
  const int x_ticks = static_cast<int>(
      std::clamp(std::floor((f.t1 - x_first) / xs) + 1.0, 0.0, static_cast<double>(kMaxTicks)));
  for (int k = 0; k < x_ticks; ++k) {
    const double t = x_first + k * xs;
    const float px = f.X(t);
    dl->AddLine(ImVec2(px, f.a.y), ImVec2(px, f.b.y), grid);
    FormatValue(buf, sizeof buf, f.ms ? t * 1e3 : t, f.ms ? xs * 1e3 : xs);
    // A tick label never runs into the unit ("t [ms]"), the one before it or the scope's edge.
    const float tw = ImGui::CalcTextSize(buf).x, lx = px - tw * 0.5f;
    if (lx < label_right + fh * 0.4f || lx + tw > f.p0.x + f.size.x) continue;
    dl->AddText(ImVec2(lx, f.b.y + 1), kLabelColor, buf);
    lay->x_labels.push_back(ImVec4(lx, f.b.y + 1, lx + tw, f.b.y + 1 + fh));
    label_right = lx + tw;
  }
  if (f.ymin < 0 && f.ymax > 0)
    dl->AddLine(ImVec2(f.a.x, f.Y(0)), ImVec2(f.b.x, f.Y(0)), IM_COL32(255, 255, 255, 50));
}

// The markers (an event's peak, its settling) and the timeline's cursor, inside the window.
void DrawMarkers(const ScopeConfig& cfg, const ScopeView& view, const ScopeFrame& f) {
  for (size_t k = 0; k < cfg.markers.size(); ++k) {
    const ScopeMarker& mk = cfg.markers[k];
    if (mk.t < f.t0 || mk.t > f.t1) continue;
    const float px = f.X(mk.t);
    f.dl->AddLine(ImVec2(px, f.a.y), ImVec2(px, f.b.y), mk.color);
    f.dl->AddText(ImVec2(px + 2, f.a.y + 1 + static_cast<float>(k) * f.fh), mk.color, mk.label);
  }
  if (std::isfinite(view.cursor_t) && view.cursor_t >= f.t0 && view.cursor_t <= f.t1) {
    const float px = f.X(view.cursor_t);
    f.dl->AddLine(ImVec2(px, f.a.y), ImVec2(px, f.b.y), kTimelineCursor, 2.f);
  }
}

// A polyline drawn dashed (6 px on, 4 off along x), so that what it covers shows between.
void DashedPolyline(ImDrawList* dl, const std::vector<ImVec2>& pts, ImU32 color, float x0) {
  constexpr float kOn = 6.f, kPeriod = 10.f;
  static thread_local std::vector<ImVec2> run;
  run.clear();
  auto flush = [&] {
    if (run.size() >= 2)
      dl->AddPolyline(run.data(), static_cast<int>(run.size()), color, ImDrawFlags_None, 1.5f);
    run.clear();
  };
  auto phase = [&](float x) {
    const float ph = std::fmod(x - x0, kPeriod);
    return ph < 0 ? ph + kPeriod : ph;
  };
  auto add = [&](ImVec2 p, ImVec2 q) {
    if (run.empty() || run.back().x != p.x || run.back().y != p.y) {
      flush();
      run.push_back(p);
    }
    run.push_back(q);
  };
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const ImVec2 p = pts[i], q = pts[i + 1];
    if (!(q.x > p.x)) {  // vertical (a min/max column)
      if (phase(p.x) < kOn) {
        add(p, q);
      } else {
        flush();
      }
      continue;
    }
    for (float x = p.x; x < q.x;) {  // the segment cut at the dashes' ends
      const float ph = phase(x);
      const bool on = ph < kOn;
      float nx = std::min(q.x, x + (on ? kOn - ph : kPeriod - ph));
      if (!(nx > x)) nx = q.x;
      if (on) {
        auto at = [&](float xx) {
          return ImVec2(xx, p.y + (q.y - p.y) * (xx - p.x) / (q.x - p.x));
        };
        add(at(x), at(nx));
      } else {
        flush();
      }
      x = nx;
    }
  }
  flush();
}

// One series: a raw polyline when sparse, a min/max envelope per decimation column when dense;
// dashed for a ghost.
void DrawTrace(const ScopeFrame& f, const SignalHistory& src, const std::vector<size_t>& ix, int ch,
               ImU32 color, bool dashed) {
  if (ch < 0 || ch >= src.channels()) return;
  static thread_local std::vector<ImVec2> pts;
  const size_t sbeg = src.begin(), send = src.end();
  const bool dense = ix.back() - ix.front() > static_cast<size_t>(f.cols) * 2;
  pts.clear();
  if (!dense) {
    const size_t i0 = ix.front() > sbeg ? ix.front() - 1 : ix.front();
    for (size_t i = i0; i < send && i <= ix.back(); ++i) {
      pts.emplace_back(f.X(src.Time(i)), f.Y(src.Value(ch, i) * f.scale));
    }
  } else {
    float last_y = 0.f;
    for (int c = 0; c < f.cols; ++c) {
      const size_t i0 = ix[static_cast<size_t>(c)], i1 = ix[static_cast<size_t>(c) + 1];
      if (i1 <= i0) continue;
      float mn, mx;
      src.MinMax(ch, i0, i1, mn, mx);
      const float x = f.a.x + (c + 0.5f) * f.W / f.cols, ya = f.Y(mx * f.scale),
                  yb = f.Y(mn * f.scale);
      const bool down = !pts.empty() && std::fabs(last_y - ya) > std::fabs(last_y - yb);
      pts.emplace_back(x, down ? yb : ya);
      if (ya != yb) pts.emplace_back(x, down ? ya : yb);
      last_y = down ? ya : yb;
    }
  }
  if (pts.size() < 2) return;
  if (dashed) {
    DashedPolyline(f.dl, pts, color, f.a.x);
  } else {
    // Thickness 1: ImGui draws it as textured anti-aliased quads (two triangles a segment).
    f.dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), color, ImDrawFlags_None, 1.0f);
  }
}

// Title and unit on the top line, cut with "..." to the room left of the legend.
void DrawTitle(const ScopeConfig& cfg, const ScopeFrame& f, float title_room, ScopeLayout* lay) {
  const std::string unit = cfg.unit.empty() ? "" : "[" + cfg.unit + "]";
  std::string title = cfg.title + (unit.empty() ? "" : "  " + unit);
  if (ImGui::CalcTextSize(title.c_str()).x > title_room) {
    while (!title.empty() && ImGui::CalcTextSize((title + "...").c_str()).x > title_room)
      title.pop_back();
    title += "...";
  }
  const ImVec2 ts = ImGui::CalcTextSize(title.c_str());
  const ImVec2 tp(f.p0.x + 2, f.p0.y + 1);
  f.dl->AddText(tp, IM_COL32(230, 232, 238, 255), title.c_str());
  lay->title = ImVec4(tp.x, tp.y, tp.x + ts.x, tp.y + ts.y);
  if (ImGui::IsMouseHoveringRect(tp, ImVec2(tp.x + ts.x, tp.y + ts.y)) && title.size() >= 3 &&
      title.compare(title.size() - 3, 3, "...") == 0)
    ImGui::SetTooltip("%s %s", cfg.title.c_str(), unit.c_str());
}

// The legend's entries: a swatch and the label, greyed when hidden.
void DrawLegend(const ScopeConfig& cfg, const std::vector<LegendEntry>& legend,
                const ScopeFrame& f) {
  const float fh = f.fh;
  for (const auto& e : legend) {
    const auto& s = cfg.series[e.index];
    f.dl->AddRectFilled(e.min, e.max,
                        e.hovered ? IM_COL32(60, 64, 74, 220) : IM_COL32(20, 22, 27, 190));
    const ImU32 col = s.visible ? s.color : IM_COL32(90, 90, 90, 255);
    f.dl->AddRectFilled(ImVec2(e.min.x + 2, e.min.y + fh * 0.3f),
                        ImVec2(e.min.x + 2 + fh * 0.6f, e.min.y + fh * 0.9f), col);
    f.dl->AddText(ImVec2(e.min.x + 2 + fh * 0.8f, e.min.y + 1),
                  s.visible ? kLabelColor : IM_COL32(100, 100, 100, 255), s.label.c_str());
  }
}

// Hover read-out: a cursor line and the value of every visible series at that time.
void HoverReadout(const ScopeConfig& cfg, const SignalHistory& h, const ScopeFrame& f, bool hovered,
                  const std::vector<LegendEntry>& legend) {
  const ImVec2 m = ImGui::GetIO().MousePos;
  bool legend_hovered = false;
  for (const auto& e : legend) legend_hovered |= e.hovered;
  const size_t beg = h.begin(), end = h.end();
  if (!hovered || legend_hovered || m.x < f.a.x || m.x > f.b.x || m.y < f.a.y || m.y > f.b.y ||
      end <= beg)
    return;
  const double tm = f.t0 + (m.x - f.a.x) / f.W * f.window;
  size_t i = h.LowerBound(tm);
  if (i >= end) i = end - 1;
  if (i > beg && std::fabs(h.Time(i - 1) - tm) < std::fabs(h.Time(i) - tm)) --i;
  f.dl->AddLine(ImVec2(m.x, f.a.y), ImVec2(m.x, f.b.y), IM_COL32(255, 255, 255, 90));
  ImGui::BeginTooltip();
  if (f.ms) {
    ImGui::Text("t = %.2f ms", 1e3 * h.Time(i));
  } else {
    ImGui::Text("t = %.3f s", h.Time(i));
  }
  for (const auto& s : cfg.series) {
    if (!s.visible) continue;
    ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(s.color), "%-8s % .5g %s", s.label.c_str(),
                       static_cast<double>(h.Value(s.channel, i) * f.scale), cfg.unit.c_str());
  }
  ImGui::EndTooltip();
}

}  // namespace

bool DrawScope(const char* id, ScopeConfig& cfg, const SignalHistory& h, const ScopeView& view,
               ImVec2 size, ImVec4* plot_bg, const SignalHistory* ghost, ScopeLayout* layout) {
  ImGui::PushID(id);
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  if (size.x <= 0) size.x = avail.x;
  if (size.y <= 0) size.y = avail.y;
  size.x = std::max(size.x, kScopeMinWidth);
  size.y = std::max(size.y, kScopeMinHeight);
  ScopeFrame f;
  f.dl = ImGui::GetWindowDrawList();
  f.fh = ImGui::GetFontSize();
  f.p0 = ImGui::GetCursorScreenPos();
  f.size = size;
  const float fh = f.fh, left = fh * 3.6f, bottom = fh * 1.2f, right = 6.f, title_h = fh * 1.35f;
  // The header: the title, then the legend outside the plot area: on the title's row when both
  // fit, else on rows of its own when the plot keeps kScopeMinPlotHeight, else collapsed into a
  // "legend" button that opens it as a popup.
  const int legend_rows = LegendRowsBelowTitle(cfg, size.x);
  LegendMode mode = LegendMode::kInline;
  if (legend_rows > 0) {
    mode = size.y - title_h - legend_rows * (fh + 2) - 2 - bottom >= kScopeMinPlotHeight - 0.5f
               ? LegendMode::kRows
               : LegendMode::kCollapsed;
  }
  const float top = title_h + (mode == LegendMode::kRows ? legend_rows * (fh + 2) + 2 : 0.f);
  f.a = ImVec2(f.p0.x + left, f.p0.y + top);
  f.b = ImVec2(f.p0.x + size.x - right, f.p0.y + size.y - bottom);
  f.W = std::max(f.b.x - f.a.x, 1.f);
  f.H = std::max(f.b.y - f.a.y, 1.f);
  ScopeLayout lay;
  lay.scope = ImVec4(f.p0.x, f.p0.y, f.p0.x + size.x, f.p0.y + size.y);
  lay.plot = ImVec4(f.a.x, f.a.y, f.b.x, f.b.y);
  lay.legend_collapsed = mode == LegendMode::kCollapsed;
  static thread_local std::vector<LegendEntry> legend;
  legend.clear();
  const float title_room = LegendButtons(cfg, f, mode, title_h, &legend, &lay);
  const bool hovered = PlotButton(cfg, f);
  if (plot_bg) {
    *plot_bg = ImVec4(f.a.x, f.a.y, f.b.x, f.b.y);
  } else {
    f.dl->AddRectFilled(f.a, f.b, kScopeBackground);
  }
  f.window = std::isfinite(view.window) && view.window > 0 ? view.window : 1.0;
  f.t1 = std::isfinite(view.t_end) ? view.t_end : f.window;
  f.t0 = f.t1 - f.window;
  f.scale = cfg.scale;
  f.ms = f.window < kMillisecondWindow;
  // Column boundaries (shared by every series). Two pixels per decimation column: half the
  // line segments of one per pixel, which matters on a software rasterizer (each segment is two
  // triangles), and still reads as a trace.
  constexpr int kPxPerColumn = 2;
  f.cols = std::max(1, static_cast<int>(f.W) / kPxPerColumn);
  static thread_local std::vector<size_t> idx, gidx;
  Columns(h, f.t0, f.window, f.cols, &idx);
  if (ghost && ghost->end() <= ghost->begin()) ghost = nullptr;
  if (ghost) Columns(*ghost, f.t0, f.window, f.cols, &gidx);
  YRange(cfg, h, idx, ghost, gidx, &f);
  DrawAxes(f, &lay);
  // The live traces, then the ghosts (the reference run) on top of them, dashed, so that a
  // reference the live run covers still shows.
  f.dl->PushClipRect(f.a, f.b, true);
  DrawMarkers(cfg, view, f);
  for (const auto& s : cfg.series) {
    if (s.visible) DrawTrace(f, h, idx, s.channel, s.color, false);
  }
  if (ghost) {
    for (const auto& s : cfg.series) {
      if (s.visible) DrawTrace(f, *ghost, gidx, s.ghost_channel, GhostColor(s.color), true);
    }
  }
  f.dl->PopClipRect();
  f.dl->AddRect(f.a, f.b, IM_COL32(255, 255, 255, 40));
  DrawTitle(cfg, f, title_room, &lay);
  DrawLegend(cfg, legend, f);
  HoverReadout(cfg, h, f, hovered, legend);
  ImGui::PopID();
  if (layout) *layout = std::move(lay);
  return hovered;
}

float ScopeMinHeight(const ScopeConfig& cfg, float width) {
  const float fh = ImGui::GetFontSize();
  return fh * 1.35f + LegendRowsBelowTitle(cfg, width) * (fh + 2) + 2 + kScopeMinPlotHeight +
         fh * 1.2f;
}

}  // namespace armlab::ui
