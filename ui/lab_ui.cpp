// LabUi: the coordinator of the panels (one file each: panel_*.cpp, input.cpp, gui_config.cpp),
// the overlay over the 3D view (the view itself: view_panel.cpp), the main menu and the layout of
// the controls window.
#include "ui/lab_ui.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ui/link_panel.h"
#include "ui/panel_disturbances.h"
#include "ui/panel_gains.h"
#include "ui/panel_plots.h"
#include "ui/panel_runs.h"
#include "ui/panel_timeline.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

LabUi::LabUi(const HotKeys& keys, const std::string& config_dir, const std::string& scenario_dir)
    : keys_(keys), config_dir_(config_dir), scenario_dir_(scenario_dir) {
  view3d_ = std::make_unique<ViewPanel>(&scene_info_.path_d,
                                        [this](const Command& c) { commands_.push_back(c); });
  plots_ = std::make_unique<Plots>([this](const char* name) { Remember(name); });
  runs_ = std::make_unique<RunsPanel>(
      *plots_, [this](const char* name) { Remember(name); }, [this] { view3d_->ClearTrace(); });
  timeline_ = std::make_unique<TimelinePanel>(
      *plots_, *runs_, [this](CommandType t, int index, double value) { Post(t, index, value); },
      [this](const char* name) { Remember(name); }, [this] { view3d_->ClearTrace(); });
  link_ = std::make_unique<LinkPanel>();
  link_->SetItemCallback([this](const char* name) { Remember(name); });
  disturbances_ = std::make_unique<DisturbancesPanel>(
      [this](CommandType t, int index, double value) { Post(t, index, value); },
      [this](const char* name) { Remember(name); });
  scenario_ = std::make_unique<ScenarioPanel>(
      scenario_dir_,
      [this](CommandType t, int index, double value, const std::string& path) {
        Post(t, index, value, path);
      },
      [this](const char* name) { Remember(name); });
  help_ = std::make_unique<HelpWindow>(
      config_dir_, [this](const char* name) { Remember(name); },
      [this](const char* name) { PanelRect(name); });
  tune_ = std::make_unique<TunePanel>(
      config_dir_,
      [this](const std::string& path, std::string* message) {
        return gains_->LoadGainSet(path, message);
      },
      [this](const char* name) { Remember(name); });
  freq_ =
      std::make_unique<FrequencyPanel>(scenario_dir_, [this](const char* name) { Remember(name); });
  gains_ = std::make_unique<GainsPanel>(
      scene_info_, config_dir_, [this](const Command& c) { commands_.push_back(c); },
      [this](const char* name) { Remember(name); },
      [this](const std::string& name, const ImVec4& r) { rects_[name] = r; });
}

LabUi::~LabUi() = default;

std::string LabUi::link_state() const { return link_->state(); }
const LinkView& LabUi::link_view() const { return link_->view(); }
void LabUi::SetLinkChannel(LinkChannel* channel) { link_->SetChannel(channel); }
const std::vector<ImVec4>& LabUi::plot_backgrounds() const { return plots_->backgrounds(); }
const std::vector<ScopeLayout>& LabUi::scope_layouts() const { return plots_->layouts(); }
const std::vector<ScopeConfig>& LabUi::scopes() const { return plots_->scopes(); }
double LabUi::scope_window_s() const { return plots_->window().window_s; }
double LabUi::scope_t_end() const { return plots_->window().t_end; }
size_t LabUi::live_samples() const { return plots_->live_samples(); }
const RunHistory& LabUi::run_history() const { return runs_->history(); }
const std::vector<int>& LabUi::runs_shown() const { return runs_->shown(); }
bool LabUi::runs_held() const { return runs_->held(); }
const std::vector<std::array<std::string, 4>>& LabUi::runs_table() const { return runs_->table(); }
const std::vector<ParamView>& LabUi::params() const { return gains_->params(); }
const std::string& LabUi::gains_note() const { return gains_->note(); }
const std::string& LabUi::gain_set_shown() const { return gains_->gain_set_shown(); }
bool LabUi::gain_offer_resets_weights() const { return gains_->offer_resets_weights(); }

void LabUi::PushSample(const PlotSample& s) {
  if (s.n != plots_->history().channels()) return;  // from a session whose scene has not arrived
  if (s.run < runs_->live_run()) return;            // the end of a run that is already kept
  if (s.run > runs_->live_run())                    // reset, loop, load, lesson
    runs_->StartRun(s.run, s.lesson, s.lesson_arm, scene_info_);
  plots_->history().Push(s.t, s.v.data());
}

bool LabUi::TakeSettingsChanged() {
  const bool c = settings_dirty_;
  settings_dirty_ = false;
  return c;
}

void LabUi::Post(CommandType t, int index, double value, const std::string& path) {
  Command c;
  c.type = t;
  c.index = index;
  c.value = value;
  if (!path.empty()) c.SetPath(path);
  commands_.push_back(c);
}

void LabUi::Remember(const char* name) {
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  rects_[name] = ImVec4(a.x, a.y, b.x, b.y);
  // The content region of the window it is drawn in (a scrolling child, a popup, a panel;
  // without its scrollbar): what may clip it.
  const ImVec2 p = ImGui::GetWindowPos(), lo = ImGui::GetWindowContentRegionMin(),
               hi = ImGui::GetWindowContentRegionMax(), pad = ImGui::GetStyle().WindowPadding;
  clips_[name] = {
      ImVec4(p.x + lo.x - pad.x, p.y + lo.y - pad.y, p.x + hi.x + 1, p.y + hi.y + pad.y),
      ImGui::GetScrollMaxY() > 0.f};
}

void LabUi::OnScene(const SceneInfo& scene) {
  const bool new_scenario = !have_scene_ || scene.scenario_path != scene_info_.scenario_path;
  gains_->OnScene(scene, new_scenario);  // a new scenario: its own gains
  const std::vector<Eigen::Vector3d> old_path = scene_info_.path_d;
  scene_info_ = scene;
  if (!scene.model) {  // a failed load without any session
    scene_info_.path_d = old_path;
    return;
  }
  have_scene_ = true;
  if (plots_->NeedsNewHistory(scene.channels))
    runs_->EndRun();  // the run so far is kept before its channels go
  plots_->OnChannels(scene.channels, scene.dof);
  view3d_->OnModel(scene.model);
  if (new_scenario && !scene.scenario_path.empty()) {
    if (scene.loop_trajectory && !settings_.loop_trajectory) {
      settings_.loop_trajectory = true;
      Changed();
    }
    last_scenario_ = scene.scenario_path;
    scenario_->OnScenario(scene.scenario_path);
    view3d_->OnScenario(scene.path_d);
  }
}

void LabUi::ViewRegion(int fb_w, int fb_h, int* x, int* y, int* w, int* h) const {
  const ImGuiIO& io = ImGui::GetIO();
  const float sx = io.DisplaySize.x > 0 ? fb_w / io.DisplaySize.x : 1.f;
  const float sy = io.DisplaySize.y > 0 ? fb_h / io.DisplaySize.y : 1.f;
  *x = static_cast<int>(view_x0_ * sx);
  *w = std::max(1, fb_w - *x);
  *y = static_cast<int>((io.DisplaySize.y - view_y1_) * sy);
  *h = std::max(1, static_cast<int>((view_y1_ - view_y0_) * sy));
}

void LabUi::SavedWindow(int* x, int* y, int* w, int* h) const {
  *x = win_pos_known_ ? win_x_ : 0;
  *y = win_pos_known_ ? win_y_ : 0;
  *w = win_w_;
  *h = win_h_;
}

void LabUi::SetWindow(int x, int y, int w, int h) {
  win_x_ = x;
  win_y_ = y;
  win_w_ = w;
  win_h_ = h;
  win_pos_known_ = true;
}

void LabUi::PanelRect(const char* name) {
  const ImVec2 a = ImGui::GetWindowPos(), sz = ImGui::GetWindowSize();
  panel_rects_[name] = ImVec4(a.x, a.y, a.x + sz.x, a.y + sz.y);
}

void LabUi::UpdateScene(const Snapshot& snap) {
  Eigen::VectorXd q;
  const bool ghost = view3d_->model() && link_->Ghost(view3d_->model()->dof(), &q);
  view3d_->Update(snap, ghost ? &q : nullptr);
}

void LabUi::Draw(const Snapshot& snap, const FrameInfo& frame) {
  commands_.clear();
  requests_.screenshot = false;
  requests_.video_toggle = false;
  rects_.clear();
  clips_.clear();
  panel_rects_.clear();
  plots_->BeginFrame();
  if (lesson_parked_ && !snap.lesson_parked && snap.lesson < 0) CloseLesson();  // Reset, a load
  lesson_parked_ = snap.lesson_parked;
  link_->Update();
  freq_->Update();                    // the Frequency section, its window, the menu
  gains_->Update(snap, have_scene_);  // the live controller, its gains as the loop has them
  // A new run (reset, load, loop, lesson arm) without samples yet, e.g. a reset while paused:
  // the one before goes into the history now, the scopes are empty at once.
  if (snap.run_id > runs_->live_run())
    runs_->StartRun(snap.run_id, snap.lesson, snap.lesson_arm, scene_info_);
  runs_->DescribeRun(snap, scene_info_, gains_->controller(), gains_->params());
  runs_->ApplyEndedRun(snap);
  plots_->UpdateGhosts(runs_->history());
  gains_->ApplyPending(have_scene_);
  HandleKeys(snap);
  runs_->BeginFrame();  // the Runs tab holds its rows again this frame if the pointer is over them
  if (panels_hidden_) {
    menu_h_ = 0.f;
  } else {
    DrawMenu(snap, frame);
    DrawControls(snap);
    DrawPlots(snap);
  }
  UpdateViewRect();
  view3d_->HandleMouse();
  DrawOverlay(snap, frame);
  help_->Draw(menu_h_);
  freq_->DrawWindow(view_rect(), panels_hidden_);
  if (freq_->plot_shown()) rects_["freq_window"] = freq_->window_rect();
  UpdateScene(snap);
  view3d_->LabelGhost();
}

void LabUi::DrawControls(const Snapshot& snap) {
  const ImGuiIO& io = ImGui::GetIO();
  const float fs = ImGui::GetFontSize(), H = io.DisplaySize.y - menu_h_;
  // Width: 26 font heights by default, the user's drag kept, between 18 font heights (or 60 %
  // of a narrow window) and 60 % of the window.
  const float max_w = 0.6f * io.DisplaySize.x, min_w = std::min(18.f * fs, max_w);
  if (left_w_ <= 0.f) left_w_ = std::min(26.f * fs, 0.45f * io.DisplaySize.x);
  left_w_ = std::clamp(left_w_, min_w, max_w);
  // A short window (a projector at 1024x600, a large UI scale): the metrics go into a tab and
  // the pacing figures stay in the menu bar only.
  compact_ = H < 44.f * fs;
  ImGui::SetNextWindowPos(ImVec2(0, menu_h_), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(left_w_, H), ImGuiCond_Always);
  ImGui::SetNextWindowSizeConstraints(ImVec2(min_w, H), ImVec2(max_w, H));
  ImGui::Begin("Controls", nullptr,
               ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoTitleBar |
                   ImGuiWindowFlags_NoScrollbar | ImGuiWindowFlags_NoSavedSettings);
  left_w_ = ImGui::GetWindowSize().x;
  PanelRect("controls");
  ImGui::PushItemWidth(-fs * 8.5f);
  DrawRunBar(snap);
  // Metrics stay visible under the tabs; the tabs' contents scroll.
  // 8.6 lines of figures, 2.9 of the last disturbance event's.
  const float metrics_h = compact_ ? 0.f : ImGui::GetTextLineHeightWithSpacing() * 11.5f;
  // The tabs: a strip of buttons whose labels are never cut (ImGui's tab bar shrinks and
  // clips them): the full names on one row when they fit, else the short names, else the short
  // names wrapped onto as many rows as they need.
  struct TabDef {
    const char* full;
    const char* brief;
    const char* key;
  };
  static const TabDef kTabs[] = {
      {"Controller", "Control", "tab:controller"}, {"Disturbances", "Disturb", "tab:disturbances"},
      {"Scenario", "Scenario", "tab:scenario"},    {"Runs", "Runs", "tab:runs"},
      {"Robot link", "Robot", "tab:link"},         {"Metrics", "Metrics", "tab:metrics"}};
  const int n_tabs = compact_ ? 6 : 5;
  if (active_tab_ >= n_tabs) active_tab_ = 0;
  const ImGuiStyle& st = ImGui::GetStyle();
  auto need = [&](const char* label) {
    return ImGui::CalcTextSize(label).x + 2 * st.FramePadding.x;
  };
  auto row_w = [&](bool full) {
    float w = -st.ItemSpacing.x;
    for (int i = 0; i < n_tabs; ++i)
      w += need(full ? kTabs[i].full : kTabs[i].brief) + st.ItemSpacing.x;
    return w;
  };
  const float avail_w = ImGui::GetContentRegionAvail().x;
  const bool full_names = row_w(true) <= avail_w;
  for (int i = 0; i < n_tabs; ++i) {
    const char* label = full_names ? kTabs[i].full : kTabs[i].brief;
    if (i > 0) SameLineIfFits(need(label));
    const bool on = i == active_tab_;
    ImGui::PushStyleColor(ImGuiCol_Button,
                          ImGui::GetStyleColorVec4(on ? ImGuiCol_TabActive : ImGuiCol_Tab));
    ImGui::PushStyleColor(ImGuiCol_ButtonHovered, ImGui::GetStyleColorVec4(ImGuiCol_TabHovered));
    if (ImGui::Button(label)) active_tab_ = i;
    ImGui::PopStyleColor(2);
    Remember(kTabs[i].key);
    if (!full_names && ImGui::IsItemHovered()) ImGui::SetTooltip("%s", kTabs[i].full);
    tab_need_[kTabs[i].key] = need(label);
  }
  ImGui::Separator();
  const float tabs_h = ImGui::GetContentRegionAvail().y - metrics_h;
  ImGui::BeginChild(kTabs[active_tab_].key,
                    ImVec2(0, std::max(tabs_h, 2 * ImGui::GetFrameHeight())), false);
  switch (active_tab_) {
    case 0:
      DrawController(snap);
      break;
    case 1:
      disturbances_->Draw(snap);
      break;
    case 2:
      scenario_->Draw(snap, scene_info_, &requests_);
      break;
    case 3:
      runs_->Draw();
      break;
    case 4:
      link_->Draw(scene_info_);
      break;
    default:
      DrawMetrics(snap);
      break;
  }
  ImGui::EndChild();
  if (!compact_) {
    ImGui::SetCursorPosY(ImGui::GetWindowHeight() - metrics_h);
    ImGui::Separator();
    ImGui::TextDisabled("METRICS SINCE RESET");
    DrawMetrics(snap);
  }
  ImGui::PopItemWidth();
  ImGui::End();
}

void LabUi::DrawPlots(const Snapshot& snap) {
  const ImGuiIO& io = ImGui::GetIO();
  // A share of the window below the menu bar (never a fixed height), kept when the user drags
  // its top edge; the 3D view keeps at least a fifth.
  const float H = io.DisplaySize.y - menu_h_, W = io.DisplaySize.x - left_w_;
  plots_share_ = std::clamp(plots_share_, 0.15f, 0.8f);
  ImGui::SetNextWindowPos(ImVec2(left_w_, io.DisplaySize.y - plots_share_ * H), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(W, plots_share_ * H), ImGuiCond_Always);
  ImGui::SetNextWindowSizeConstraints(ImVec2(W, 0.15f * H), ImVec2(W, 0.8f * H));
  ImGui::Begin("Plots", nullptr,
               ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoTitleBar |
                   ImGuiWindowFlags_NoSavedSettings);
  plots_h_ = ImGui::GetWindowSize().y;
  if (H > 0) plots_share_ = std::clamp(plots_h_ / H, 0.15f, 0.8f);
  PanelRect("plots");
  plots_->Draw(snap, scene_info_.dof, runs_->history(),
               [&] { timeline_->Draw(snap, scene_info_.dt); });
  ImGui::End();
}

void LabUi::DrawMenu(const Snapshot& snap, const FrameInfo& frame) {
  if (!ImGui::BeginMainMenuBar()) return;
  menu_h_ = ImGui::GetWindowSize().y;
  PanelRect("menu");
  const bool file_open = ImGui::BeginMenu("File");
  Remember("menu:file");
  if (file_open) {
    if (ImGui::MenuItem("Screenshot", "F12")) {
      requests_.screenshot = true;
      requests_.screenshot_path = scenario_->screenshot_path();
    }
    if (ImGui::MenuItem(snap.recording ? "Stop recording" : "Record CSV")) {
      if (snap.recording) {
        Post(CommandType::kStopRecording);
      } else {
        Post(CommandType::kStartRecording, 0, 0, scenario_->record_path());
      }
    }
    ImGui::Separator();
    gains_->DrawMenuItems();  // Save gains, Load gains, Restore last gains at start
    // The divergence watch (app/loops/sim_loop.h) pauses the run where it warns.
    if (ImGui::MenuItem("Pause on runaway", nullptr, &settings_.pause_on_runaway)) Changed();
    Remember("pause_on_runaway");
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) requests_.quit = true;
    ImGui::EndMenu();
  }
  const bool view_open = ImGui::BeginMenu("View");
  Remember("menu:view");
  if (view_open) {
    view3d_->DrawMenuItems();
    ImGui::Separator();
    ImGui::MenuItem("Vsync", nullptr, &vsync_);
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 7);
    ImGui::SliderInt("frame cap", &fps_cap_, 30, 240, fps_cap_ >= 240 ? "off" : "%d fps");
    ImGui::Separator();
    // Applied when the slider is let go: the app re-rasterises the font at the new size.
    if (!scale_editing_) scale_edit_ = ui_scale_;
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 7);
    ImGui::SliderFloat("UI scale", &scale_edit_, kMinUiScale, kMaxUiScale, "%.2fx",
                       ImGuiSliderFlags_AlwaysClamp);
    Remember("ui_scale");
    scale_editing_ = ImGui::IsItemActive();
    if (ImGui::IsItemDeactivatedAfterEdit())
      ui_scale_ = std::clamp(scale_edit_, kMinUiScale, kMaxUiScale);
    ImGui::SameLine();
    HelpMarker("For a projector or a HiDPI screen: the font is rasterised at the new size.");
    ImGui::MenuItem("Hide panels", "Tab", &panels_hidden_);
    ImGui::EndMenu();
  }
  const bool lessons_open = ImGui::BeginMenu("Lessons");
  Remember("menu:lessons");
  if (lessons_open) {
    for (size_t i = 0; i < scene_info_.lessons.size(); ++i) {
      const LessonInfo& l = scene_info_.lessons[i];
      if (ImGui::MenuItem(l.title.c_str())) StartLesson(i);
      Remember(("lesson:" + l.name).c_str());
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", l.caption.c_str());
    }
    // The bandwidth lesson, on the Frequency section's worker.
    if (freq_->DrawLessonItem()) welcome_closed_ = true;  // the pointer has done its job
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Help")) {
    ImGui::MenuItem("Keys and mouse", "F1", help_->shown());
    ImGui::EndMenu();
  }
  // Right side: pacing at a glance, as much of it as fits.
  char full[256], shorter[96], least[32];
  std::snprintf(least, sizeof least, "t %.3f s", snap.t);
  if (snap.rtf_desired > 0) {
    std::snprintf(full, sizeof full,
                  "t %7.3f s | RTF %.2fx / %.3fx | late %lld | p99 %.2f ms | %4.0f fps", snap.t,
                  snap.rtf_desired, snap.rtf_measured, static_cast<long long>(snap.late_ticks),
                  snap.lateness_p99_ms, frame.fps);
    std::snprintf(shorter, sizeof shorter, "t %.3f s | RTF %.2fx / %.3fx", snap.t, snap.rtf_desired,
                  snap.rtf_measured);
  } else {
    std::snprintf(full, sizeof full, "t %7.3f s | RTF max / %.2fx | %4.0f fps", snap.t,
                  snap.rtf_measured, frame.fps);
    std::snprintf(shorter, sizeof shorter, "t %.3f s | RTF max / %.2fx", snap.t, snap.rtf_measured);
  }
  const float pad = ImGui::GetStyle().ItemSpacing.x * 2;
  const float room = ImGui::GetWindowWidth() - ImGui::GetCursorPosX() - pad;
  for (const char* text : {full, shorter, least}) {
    const float w = ImGui::CalcTextSize(text).x;
    if (w > room) continue;
    ImGui::SetCursorPosX(ImGui::GetWindowWidth() - w - pad);
    ImGui::TextUnformatted(text);
    Remember("menu:status");
    break;
  }
  ImGui::EndMainMenuBar();
}

void LabUi::DrawOverlay(const Snapshot& snap, const FrameInfo& frame) {
  const float pad = 8.f;
  ImGui::SetNextWindowPos(ImVec2(view_x0_ + pad, view_y0_ + pad));
  ImGui::SetNextWindowBgAlpha(0.45f);
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                                 ImGuiWindowFlags_NoSavedSettings |
                                 ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav |
                                 ImGuiWindowFlags_NoMove;
  if (ImGui::Begin("##overlay", nullptr, flags)) {
    const std::string name = scene_info_.scenario_path.empty()
                                 ? ""
                                 : fs::path(scene_info_.scenario_path).stem().string();
    const auto& names = scene_info_.controller_names;
    const char* ctrl = snap.controller >= 0 && snap.controller < static_cast<int>(names.size())
                           ? names[static_cast<size_t>(snap.controller)].c_str()
                           : "";
    ImGui::Text("%s  |  %s", name.c_str(), ctrl);
    ImGui::Text("t %.3f s   %s", snap.t, snap.paused ? "PAUSED" : "running");
    if (!compact_) {
      ImGui::Text("|e_p| %.3f mm   |tau|max %.1f N m", (snap.p_d - snap.p).norm() * 1e3,
                  snap.tau.size() ? snap.tau.cwiseAbs().maxCoeff() : 0.0);
    }
    if (!compact_) ImGui::TextDisabled("%.0f fps  %.2f ms/frame", frame.fps, frame.frame_ms);
    view3d_->DrawGrabStatus(snap);
    if (panels_hidden_) ImGui::TextDisabled("Tab: show the panels");
    if (!shot_message_.empty() && ImGui::GetTime() - shot_time_ < 8.0) {
      ImGui::TextColored(ImVec4(0.5f, 0.9f, 0.6f, 1), "%s", shot_message_.c_str());
      Remember("screenshot_message");
    }
    const std::string& note = view3d_->model_note();
    if (!note.empty() && !compact_) ImGui::TextDisabled("%s", note.c_str());
  }
  ImGui::End();
  if (lesson_shown_ >= 0 && lesson_shown_ < static_cast<int>(scene_info_.lessons.size())) {
    const LessonInfo& l = scene_info_.lessons[static_cast<size_t>(lesson_shown_)];
    const ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(view_x0_ + pad, view_y1_ - pad), ImGuiCond_Always,
                            ImVec2(0.f, 1.f));
    ImGui::SetNextWindowBgAlpha(0.75f);
    ImGui::SetNextWindowSizeConstraints(ImVec2(0, 0),
                                        ImVec2(view_x1_ - view_x0_ - 2 * pad, io.DisplaySize.y));
    if (ImGui::Begin("##caption", nullptr, flags)) {
      ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s", l.title.c_str());
      ImGui::PushTextWrapPos(view_x1_ - view_x0_ - 3 * pad);  // window-local
      ImGui::TextUnformatted(l.caption.c_str());
      ImGui::PopTextWrapPos();
      ImGui::TextDisabled(
          "A (pale, pinned): %s    B (live): %s%s", l.label_a.c_str(), l.label_b.c_str(),
          snap.lesson >= 0 ? (snap.lesson_arm ? "   - running B" : "   - running A") : "");
      if (ImGui::SmallButton(lesson_parked_ ? "close (back to your session)" : "close"))
        CloseLesson();
      Remember("caption_close");
      const ImVec2 a = ImGui::GetWindowPos(), sz = ImGui::GetWindowSize();
      rects_["caption"] = ImVec4(a.x, a.y, a.x + sz.x, a.y + sz.y);
    }
    ImGui::End();
  }
  DrawNotices();
  if (snap.diverged || snap.finished || snap.status[0]) {
    const float vx = 0.5f * (view_x0_ + view_x1_), vy = 0.5f * (view_y0_ + view_y1_);
    ImGui::SetNextWindowPos(ImVec2(vx, vy), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowBgAlpha(0.85f);
    if (ImGui::Begin("##status", nullptr, flags)) {
      const ImVec4 col = snap.diverged ? ImVec4(1, 0.35f, 0.3f, 1) : ImVec4(1, 0.85f, 0.4f, 1);
      if (snap.diverged) ImGui::TextColored(col, "SIMULATION DIVERGED - paused");
      ImGui::TextColored(col, "%s", snap.status.data());
      if (snap.diverged) ImGui::TextUnformatted("Backspace (or Reset) restarts from t = 0.");
    }
    ImGui::End();
  }
}

// Bottom right of the 3D view: on a first start, where the lessons and the help are; then what the
// settings file (or a path it named) made the window reset or refuse, until dismissed.
void LabUi::DrawNotices() {
  const bool welcome = !welcome_seen_ && !welcome_closed_;
  const bool notes = !config_messages_.empty() && !notices_dismissed_;
  if ((!welcome && !notes) || panels_hidden_) return;  // Tab: the 3D view alone
  const float pad = 8.f, fs = ImGui::GetFontSize();
  // Bottom right of the view: clear of the overlay (top left), the lesson caption (bottom
  // left) and the arm, which the camera frames in the middle.
  const float max_w =
      std::max(10.f * fs, std::min(26.f * fs, 0.55f * (view_x1_ - view_x0_) - 2 * pad));
  ImGui::SetNextWindowPos(ImVec2(view_x1_ - pad, view_y1_ - pad), ImGuiCond_Always,
                          ImVec2(1.f, 1.f));
  ImGui::SetNextWindowBgAlpha(0.85f);
  ImGui::SetNextWindowSizeConstraints(ImVec2(0, 0), ImVec2(max_w, view_y1_ - view_y0_ - 2 * pad));
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                                 ImGuiWindowFlags_NoSavedSettings |
                                 ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav |
                                 ImGuiWindowFlags_NoMove;
  if (ImGui::Begin("##notices", nullptr, flags)) {
    ImGui::PushTextWrapPos(max_w - 2 * ImGui::GetStyle().WindowPadding.x);
    if (welcome) {
      ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "New here?");
      // The short form where the view is short (a large UI scale in a small window).
      welcome_text_ = WelcomeText(view_y1_ - view_y0_ < 14.f * fs);
      ImGui::TextUnformatted(welcome_text_.c_str());
      if (ImGui::SmallButton("got it")) welcome_closed_ = true;
      Remember("welcome_close");
      const ImVec2 a = ImGui::GetItemRectMin();
      rects_["welcome"] = ImVec4(ImGui::GetWindowPos().x, ImGui::GetWindowPos().y,
                                 ImGui::GetWindowPos().x + ImGui::GetWindowSize().x, a.y);
    }
    if (notes) {
      if (welcome) ImGui::Separator();
      ImGui::TextColored(ImVec4(1, 0.6f, 0.35f, 1), "Settings (%zu):", config_messages_.size());
      const size_t shown = std::min<size_t>(config_messages_.size(), 8);
      for (size_t i = 0; i < shown; ++i) ImGui::BulletText("%s", config_messages_[i].c_str());
      if (shown < config_messages_.size())
        ImGui::TextDisabled("... and %zu more (all of them on stderr)",
                            config_messages_.size() - shown);
      if (ImGui::SmallButton("dismiss")) notices_dismissed_ = true;
      Remember("notices_dismiss");
    }
    ImGui::PopTextWrapPos();
    const ImVec2 a = ImGui::GetWindowPos(), sz = ImGui::GetWindowSize();
    if (notes) rects_["notices"] = ImVec4(a.x, a.y, a.x + sz.x, a.y + sz.y);
  }
  ImGui::End();
}

// The first start's pointer: the Lessons menu's entries counted as the menu lists them (the
// A/B lessons and the Frequency section's bandwidth lesson).
std::string LabUi::WelcomeText(bool short_form) const {
  if (short_form) return "Lessons menu: guided experiments. F1: keys and mouse.";
  static const char* const kWords[] = {"no",    "one",   "two",  "three", "four",   "five",  "six",
                                       "seven", "eight", "nine", "ten",   "eleven", "twelve"};
  const size_t n = scene_info_.lessons.size() + (freq_->has_lesson() ? 1 : 0);
  const std::string count = n < sizeof kWords / sizeof kWords[0] ? kWords[n] : std::to_string(n);
  return "Lessons (menu bar): " + count +
         " guided experiments with captions. Help > Keys and mouse (F1): every key, Tab hides "
         "the panels, Ctrl + right-drag pulls a link.";
}

void LabUi::StartLesson(size_t i) {
  const LessonInfo& l = scene_info_.lessons[i];
  Plots::Window w = plots_->window();
  if (!before_lesson_.saved) {  // a second lesson keeps the view from before the first
    before_lesson_ = {true, w.window_s, w.t_end, w.freeze};
  }
  Post(CommandType::kRunLesson, static_cast<int>(i), 0.0,
       (fs::path(scenario_dir_).parent_path() / l.scenario).string());
  lesson_shown_ = static_cast<int>(i);
  welcome_closed_ =
      true;  // the pointer to the lessons has done its job (and would cover the caption)
  if (l.window_s > 0) {  // a millisecond lesson: its window, held still
    w = {l.window_s, l.t_end_s, true};
  } else {
    w.window_s = std::max(w.window_s, 10.0);
    w.freeze = false;
  }
  plots_->SetWindow(w);
}

// The caption's close, Space at a lesson's end: the loop brings the user's session back, the
// plot window returns to what it was.
void LabUi::CloseLesson() {
  if (lesson_parked_) Post(CommandType::kCloseLesson);
  lesson_parked_ = false;  // asked once
  lesson_shown_ = -1;
  if (before_lesson_.saved) {
    plots_->SetWindow({before_lesson_.window_s, before_lesson_.t_end, before_lesson_.freeze});
    before_lesson_.saved = false;
  }
}

std::string LabUi::lesson_caption() const {
  return lesson_shown_ >= 0 && lesson_shown_ < static_cast<int>(scene_info_.lessons.size())
             ? scene_info_.lessons[static_cast<size_t>(lesson_shown_)].caption
             : std::string();
}

std::string LabUi::lesson_shown() const {
  return lesson_shown_ >= 0 && lesson_shown_ < static_cast<int>(scene_info_.lessons.size())
             ? scene_info_.lessons[static_cast<size_t>(lesson_shown_)].title
             : std::string();
}

bool LabUi::StartLessonByName(const std::string& name) {
  for (size_t i = 0; i < scene_info_.lessons.size(); ++i) {
    if (scene_info_.lessons[i].name == name) {
      StartLesson(i);
      return true;
    }
  }
  return false;
}

void LabUi::ScreenshotDone(bool ok, const std::string& where) {
  shot_message_ = ok ? "screenshot: " + where : where;
  shot_time_ = ImGui::GetTime();
}

}  // namespace armlab::ui
