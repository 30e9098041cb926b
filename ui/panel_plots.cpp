// The scopes: channels of the tick record (SceneInfo::channels) into the history and the grid.
#include "ui/panel_plots.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "ui/gui_settings.h"
#include "ui/panels.h"
#include "ui/run_history.h"

namespace armlab::ui {

namespace {

constexpr int kScopeNdo = 3, kScopeRbf = 4;

const ImU32 kJointColors[8] = {IM_COL32(86, 180, 233, 255),  IM_COL32(230, 159, 0, 255),
                               IM_COL32(0, 200, 140, 255),   IM_COL32(240, 228, 66, 255),
                               IM_COL32(213, 94, 0, 255),    IM_COL32(204, 121, 167, 255),
                               IM_COL32(170, 170, 255, 255), IM_COL32(200, 200, 200, 255)};
const ImU32 kAxisColors[3] = {IM_COL32(235, 80, 70, 255), IM_COL32(90, 200, 90, 255),
                              IM_COL32(80, 140, 245, 255)};

// The history channel of a record field (key, joint or axis), -1 when the record has none.
int FindChannel(const std::vector<ChannelInfo>& channels, const char* key, int joint, int axis) {
  for (size_t i = 0; i < channels.size(); ++i) {
    const ChannelInfo& c = channels[i];
    if (c.key == key && c.joint == joint && c.axis == axis) return static_cast<int>(i);
  }
  return -1;
}

// A scope with one series per joint of a record field.
ScopeConfig JointScope(const std::vector<ChannelInfo>& channels, const char* title,
                       const char* unit, const char* key, const char* prefix, float scale) {
  ScopeConfig c;
  c.title = title;
  c.unit = unit;
  c.scale = scale;
  for (int j = 0; j < kMaxJoints; ++j) {
    const int ch = FindChannel(channels, key, j, -1);
    if (ch < 0) break;
    c.series.push_back(
        {std::string(prefix) + std::to_string(j + 1), ch, kJointColors[j % 8], true});
  }
  return c;
}

}  // namespace

void SetNdoRbfSeries(const std::vector<ChannelInfo>& channels, std::vector<ScopeConfig>& scopes,
                     int j) {
  const std::string n = std::to_string(j + 1);
  auto keep = [](const ScopeConfig& c, size_t i) {
    return i < c.series.size() ? c.series[i].visible : true;
  };
  auto pair = [&](ScopeConfig& scope, const char* est, const char* truth, const char* extra,
                  bool extra_shown) {
    const int a = FindChannel(channels, est, j, -1), b = FindChannel(channels, truth, j, -1);
    const int c = extra ? FindChannel(channels, extra, j, -1) : -1;
    const bool va = keep(scope, 0), vb = keep(scope, 1);
    const bool vc = scope.series.size() > 2 ? scope.series[2].visible : extra_shown;
    scope.series.clear();
    if (a >= 0) scope.series.push_back({est + n, a, IM_COL32(255, 170, 60, 255), va});
    if (b >= 0) scope.series.push_back({truth + n, b, IM_COL32(120, 200, 255, 255), vb});
    if (c >= 0) scope.series.push_back({extra + n, c, IM_COL32(200, 120, 255, 255), vc});
  };
  // The observer estimates rho_lumped; the plant-only rho is off by default.
  pair(scopes[kScopeNdo], "rho_hat", "rho_lumped", "rho", false);
  // With the observer on (its model is the nominal one) the networks learn f_nominal, and the
  // observer carries f - f_nominal; with it off they learn the true f, shown beside it.
  pair(scopes[kScopeRbf], "f_hat", "f_nominal", "f", true);
}

// The lab's scopes over the record's channels (any joint count). Ranges and visibility of
// existing scopes are kept.
constexpr const char* kCartesianErrorTitle = "Cartesian error p_d - p";
void BuildScopes(const std::vector<ChannelInfo>& ch, std::vector<ScopeConfig>& scopes, int joint) {
  std::vector<ScopeConfig> s;
  s.push_back(JointScope(ch, "joint error q_d - q", "mrad", "e", "e", 1000.f));
  ScopeConfig cart;
  cart.title = kCartesianErrorTitle;
  cart.unit = "mm";
  cart.scale = 1000.f;
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    const int c = FindChannel(ch, "e_p", -1, a);
    if (c >= 0) cart.series.push_back({axes[a], c, kAxisColors[a], true});
  }
  s.push_back(cart);
  s.push_back(JointScope(ch, "joint torque tau", "N m", "tau", "tau", 1.f));
  ScopeConfig ndo, rbf;
  ndo.title = "NDO: rho_hat vs rho_lumped";
  ndo.unit = "N m";
  rbf.title = "RBF: f_hat vs f_nominal and true f";
  rbf.unit = "N m";
  s.push_back(ndo);
  s.push_back(rbf);
  s.push_back(JointScope(ch, "sliding variable r", "rad/s", "r", "r", 1.f));
  for (size_t i = 0; i < s.size() && i < scopes.size(); ++i) {
    s[i].autoscale = scopes[i].autoscale;
    s[i].fixed_min = scopes[i].fixed_min;
    s[i].fixed_max = scopes[i].fixed_max;
    for (size_t k = 0; k < s[i].series.size() && k < scopes[i].series.size(); ++k) {
      s[i].series[k].visible = scopes[i].series[k].visible;
    }
  }
  scopes = std::move(s);
  SetNdoRbfSeries(ch, scopes, joint);
}

Plots::Plots(std::function<void(const char*)> on_item)
    : on_item_(std::move(on_item)), history_(std::make_unique<SignalHistory>(1)) {
  BuildScopes({}, scopes_, scope_joint_);
}

Plots::~Plots() = default;

std::vector<std::string> Plots::ChannelNames() const {
  std::vector<std::string> names;
  for (const auto& c : channels_) names.push_back(c.name);
  return names;
}

bool Plots::NeedsNewHistory(const std::vector<ChannelInfo>& channels) const {
  return static_cast<int>(channels.size()) != history_->channels() ||
         channels_.size() != channels.size();
}

void Plots::OnChannels(const std::vector<ChannelInfo>& channels, int dof) {
  if (NeedsNewHistory(channels))
    history_ = std::make_unique<SignalHistory>(std::max<int>(1, static_cast<int>(channels.size())));
  bool same_channels = channels_.size() == channels.size();
  for (size_t i = 0; same_channels && i < channels_.size(); ++i) {
    same_channels = channels_[i].name == channels[i].name;
  }
  if (!same_channels) {
    channels_ = channels;
    scope_joint_ = std::clamp(scope_joint_, 0, std::max(0, dof - 1));
    BuildScopes(channels_, scopes_, scope_joint_);
  }
}

void Plots::SetWindow(const Window& w) {
  window_s_ = w.window_s;
  view_.t_end = w.t_end;
  freeze_ = w.freeze;
}

void Plots::BeginFrame() {
  plot_bgs_.clear();
  scope_layouts_.clear();
}

void Plots::UpdateGhosts(const RunHistory& runs) {
  for (auto& scope : scopes_) {
    for (auto& s : scope.series) {
      s.ghost_channel = s.channel >= 0 && s.channel < static_cast<int>(channels_.size())
                            ? runs.GhostChannel(channels_[static_cast<size_t>(s.channel)].name)
                            : -1;
    }
  }
}

void Plots::Draw(const Snapshot& snap, int dof, const RunHistory& runs,
                 const std::function<void()>& draw_timeline) {
  DrawTools(dof);
  if (!freeze_ && history_->end() > history_->begin())
    view_.t_end = history_->Time(history_->end() - 1);
  view_.t_end = std::max(view_.t_end, window_s_ * 0.0);
  view_.window = window_s_;
  ScopeView v = view_;
  if (v.t_end < v.window) v.t_end = v.window;  // fill from the left at the start
  if (snap.timeline.back) v.cursor_t = snap.timeline.t_shown;
  // The scopes' grid above the timeline's row; when the scopes scroll (a large UI scale), the
  // timeline goes above them instead, so that it stays in sight.
  ImVec2 avail = ImGui::GetContentRegionAvail();
  avail.y -= ImGui::GetFrameHeightWithSpacing();
  int cols = 1;
  float w = 0.f, h = 0.f;
  ScopeGrid(avail, &cols, &w, &h);
  const int rows = (static_cast<int>(scopes_.size()) + cols - 1) / cols;
  const bool scrolls = rows * h + (rows - 1) * ImGui::GetStyle().ItemSpacing.y > avail.y + 0.5f;
  if (scrolls) draw_timeline();
  MarkLastEvent(snap.last_event);
  for (size_t i = 0; i < scopes_.size(); ++i) {
    if (i % static_cast<size_t>(cols) != 0) ImGui::SameLine();
    char id[32];
    std::snprintf(id, sizeof id, "scope%zu", i);
    ImVec4 bg;
    const KeptRun* ref = runs.pinned();
    ScopeLayout layout;
    DrawScope(id, scopes_[i], *history_, v, ImVec2(w, h), &bg, ref ? ref->trace.get() : nullptr,
              &layout);
    scope_layouts_.push_back(std::move(layout));
    plot_bgs_.push_back(bg);
    on_item_(id);
  }
  if (!scrolls) draw_timeline();
}

// The tool row: the window and freeze, then the rest on the same row when it fits, else in a
// popup ("plot options"), so that the scopes keep the height.
void Plots::DrawTools(int dof) {
  const float fh = ImGui::GetFontSize();
  // At most 9 font heights, less when the panel is narrow (its label stays inside).
  ImGui::SetNextItemWidth(std::max(
      3.f * fh, std::min(fh * 9, ImGui::GetContentRegionAvail().x - LabelledWidth("window", 0.f) -
                                     ImGui::GetStyle().ItemInnerSpacing.x)));
  if (SliderD("window", &window_s_, 0.005, 60.0, window_s_ < 1.0 ? "%.3f s" : "%.0f s", true) &&
      window_s_ >= 1.0) {
    window_s_ = std::round(window_s_);
  }
  on_item_("plot_window");
  SameLineIfFits(LabelledWidth("freeze", ImGui::GetFrameHeight()));
  ImGui::Checkbox("freeze", &freeze_);
  on_item_("freeze");
  const ImGuiStyle& st = ImGui::GetStyle();
  const char* hint = "right-click: range | legend: toggle";
  const float rest = LabelledWidth("NDO/RBF joint", fh * 7) +
                     ImGui::CalcTextSize("autoscale all").x + 2 * st.FramePadding.x +
                     LabelledWidth("columns", fh * 5) + ImGui::CalcTextSize(hint).x +
                     4 * st.ItemSpacing.x;
  const float right = ImGui::GetWindowPos().x + ImGui::GetWindowContentRegionMax().x;
  const bool one_row = ImGui::GetItemRectMax().x + st.ItemSpacing.x + rest <= right;
  auto options = [&] {
    ImGui::SetNextItemWidth(fh * 7);
    int joint1 = scope_joint_ + 1;  // shown 1-based like the series names
    const int joints = std::max(1, dof);
    if (ImGui::SliderInt("NDO/RBF joint", &joint1, 1, joints, "joint %d"))
      scope_joint_ = std::clamp(joint1 - 1, 0, joints - 1);
    if (ImGui::IsItemEdited()) SetNdoRbfSeries(channels_, scopes_, scope_joint_);
    on_item_("plot_joint");
    if (one_row) ImGui::SameLine();
    if (ImGui::Button("autoscale all")) {
      for (auto& s : scopes_) s.autoscale = true;
    }
    on_item_("autoscale_all");
    if (one_row) ImGui::SameLine();
    ImGui::SetNextItemWidth(fh * 5);
    ImGui::SliderInt("columns", &plot_columns_, 1, 6);
    on_item_("plot_columns");
    if (one_row) ImGui::SameLine();
    ImGui::TextDisabled("%s", hint);
  };
  if (one_row) {
    ImGui::SameLine();
    options();
    return;
  }
  SameLineIfFits(ImGui::CalcTextSize("plot options").x + 2 * st.FramePadding.x);
  if (ImGui::Button("plot options")) ImGui::OpenPopup("plot_options");
  on_item_("plot_options");
  if (ImGui::BeginPopup("plot_options")) {
    options();
    ImGui::EndPopup();
  }
}

// Columns as chosen, as many as fit the scope's least width (9 font heights, 120 px at
// least), more when the rows would leave a plot area under 120 px; below that the plots
// scroll (a large UI scale: fewer columns, each plot keeps its 120 px).
void Plots::ScopeGrid(ImVec2 avail, int* cols_out, float* w, float* h) const {
  const float fh = ImGui::GetFontSize();
  const int n_scopes = std::max(1, static_cast<int>(scopes_.size()));
  const float sp = ImGui::GetStyle().ItemSpacing.x;
  const float min_w = std::max(kScopeMinWidth, 9.f * fh);
  const int fit = std::clamp(static_cast<int>((avail.x + sp) / (min_w + sp)), 1, n_scopes);
  auto row_h = [&](int c) {
    const int r = (n_scopes + c - 1) / c;
    return (avail.y - ImGui::GetStyle().ItemSpacing.y * (r - 1)) / r;
  };
  // The least scope height at c columns: 120 px of plot area under the title and the legend.
  auto least_h = [&](int c) {
    const float wc = (avail.x - sp * (c - 1)) / c;
    float m = kScopeMinHeight;
    for (const auto& s : scopes_) m = std::max(m, ScopeMinHeight(s, wc));
    return m;
  };
  int cols = std::clamp(plot_columns_, 1, fit);
  for (int c = cols; c <= fit; ++c) {  // more columns only when that lets every row fit
    if (row_h(c) >= least_h(c)) {
      cols = c;
      break;
    }
  }
  const float min_h = least_h(cols);
  const int rows = (static_cast<int>(scopes_.size()) + cols - 1) / cols;
  *cols_out = cols;
  *w = (avail.x - sp * (cols - 1)) / cols;
  *h = std::max(min_h, (avail.y - ImGui::GetStyle().ItemSpacing.y * (rows - 1)) / rows);
}

// The Cartesian error scope marks the last disturbance event's peak and settling time.
void Plots::MarkLastEvent(const EventView& e) {
  for (ScopeConfig& sc : scopes_) {
    if (sc.title != kCartesianErrorTitle) continue;
    sc.markers.clear();
    if (!e.valid) break;
    sc.markers.push_back({e.t, IM_COL32(200, 200, 200, 140), ""});
    sc.markers.push_back({e.t + e.time_to_peak_s, IM_COL32(255, 120, 90, 220), "peak"});
    if (std::isfinite(e.settling_s))
      sc.markers.push_back({e.t + e.settling_s, IM_COL32(110, 220, 130, 220), "settled"});
  }
}

void Plots::Load(const GuiSettings& g) {
  if (g.plot_window_s) window_s_ = *g.plot_window_s;
  if (g.plot_columns) plot_columns_ = *g.plot_columns;
  if (g.scope_joint) scope_joint_ = *g.scope_joint;
  SetNdoRbfSeries(channels_, scopes_, scope_joint_);
  for (size_t i = 0; i < scopes_.size() && i < g.scopes.size(); ++i) {
    const GuiScopeSettings& s = g.scopes[i];
    if (s.min && s.max) {
      scopes_[i].fixed_min = *s.min;
      scopes_[i].fixed_max = *s.max;
      scopes_[i].autoscale = s.autoscale.value_or(true);
    } else if (s.autoscale) {
      scopes_[i].autoscale = *s.autoscale;
    }
    for (size_t k = 0; k < scopes_[i].series.size() && k < s.visible.size(); ++k) {
      if (s.visible[k]) scopes_[i].series[k].visible = *s.visible[k];
    }
  }
}

void Plots::Save(nlohmann::json* j) const {
  (*j)["plot_window_s"] = window_s_;
  (*j)["plot_columns"] = plot_columns_;
  (*j)["scope_joint"] = scope_joint_;
  for (const auto& s : scopes_) {
    nlohmann::json o;
    o["autoscale"] = s.autoscale;
    o["min"] = s.fixed_min;
    o["max"] = s.fixed_max;
    for (const auto& se : s.series) o["visible"].push_back(se.visible);
    (*j)["scopes"].push_back(o);
  }
}

}  // namespace armlab::ui
