// The lab's panels (Simulation, Controller, Disturbances, Plots, Metrics, Robot link, Help), the
// scopes and the 3D view's scene. Reads Snapshots and SceneInfo, writes Settings and queues
// Commands; the app forwards both to its loop thread. Never opens a window.
#pragma once

#include <imgui.h>

#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "ui/exchange/freq_view.h"
#include "ui/exchange/snapshot.h"
#include "ui/exchange/tune_view.h"
#include "ui/panel_frequency.h"
#include "ui/panel_help.h"
#include "ui/panel_scenario.h"  // VideoStatus
#include "ui/panel_tune.h"
#include "ui/run_history.h"
#include "ui/scope.h"
#include "ui/view_panel.h"

namespace armlab::ui {

class LinkPanel;
class DisturbancesPanel;
class Plots;
class RunsPanel;
class TimelinePanel;
class GainsPanel;
class LinkChannel;
struct LinkView;

// Key codes of the window system (the app passes GLFW's), for the lab's shortcuts.
struct HotKeys {
  int space = -1, backspace = -1, right = -1, left = -1, f12 = -1, f1 = -1, kp_add = -1,
      kp_sub = -1;
  int tab = -1;
};

// Figures of the render loop the UI shows.
struct FrameInfo {
  double fps = 0.0, frame_ms = 0.0;
  int fb_width = 0, fb_height = 0;  // framebuffer pixels
  float content_scale = 1.f;
};

// What the UI asks of the app this frame.
struct AppRequests {
  bool screenshot = false;
  std::string screenshot_path;
  bool quit = false;
  // Start or stop the window's video (an MP4 at a fixed rate in simulated time).
  bool video_toggle = false;
  std::string video_path;
  bool video_view_only = false;  // the 3D view alone, else the whole window
};

// The window's video, as the app reports it every frame.
class LabUi {
 public:
  // config_dir: where gui.json (and imgui.ini) live; scenario_dir: the chooser's folder.
  LabUi(const HotKeys& keys, const std::string& config_dir, const std::string& scenario_dir);
  ~LabUi();

  void OnScene(const SceneInfo& scene);
  // A key press or repeat from the window system (queued: ImGui 1.86 polls key state once a
  // frame and would miss a press and release that both fall between two frames).
  void QueueKey(int key) { key_queue_.push_back(key); }
  void PushSample(const PlotSample& s);
  // Builds every window for this frame. Call between ImGui::NewFrame() and ImGui::Render().
  void Draw(const Snapshot& snap, const FrameInfo& frame);

  // Outputs of the frame.
  std::vector<Command>& commands() { return commands_; }
  const Settings& settings() const { return settings_; }
  // The pacing a script asks for (`armlab gui --speed X|max`), as if set in the panel.
  void SetPacing(double rtf, bool as_fast_as_possible) {
    settings_.rtf = rtf;
    settings_.as_fast_as_possible = as_fast_as_possible;
    Changed();
  }
  bool TakeSettingsChanged();
  AppRequests& requests() { return requests_; }

  // 3D view: the region (framebuffer pixels, origin bottom-left) and the scene to draw.
  void ViewRegion(int fb_w, int fb_h, int* x, int* y, int* w, int* h) const;
  const Scene& scene() const { return view3d_->scene(); }
  // The model drawn (the session's true model), nullptr before the first scene.
  const ArmModel* model() const { return view3d_->model(); }
  const OrbitCamera& camera() const { return view3d_->camera(); }
  const ViewPanel& view3d() const { return *view3d_; }  // the 3D view (its floor, its arms)
  bool vsync() const { return vsync_; }
  int fps_cap() const { return fps_cap_; }
  // View > UI scale (0.75 .. 2.5, gui.json): the app re-rasterises the font at this size and
  // scales the style's sizes; the layout follows the font size.
  float ui_scale() const { return ui_scale_; }
  static constexpr float kMinUiScale = 0.75f, kMaxUiScale = 2.5f;
  // Tab: the panels hidden, the 3D view fills the window.
  bool panels_hidden() const { return panels_hidden_; }
  // The window's size and position as gui.json had them (0: none saved), and as they are now.
  void SavedWindow(int* x, int* y, int* w, int* h) const;
  void SetWindow(int x, int y, int w, int h);
  // The 3D view (display pixels x0 y0 x1 y1) and the panels (for the widget map).
  ImVec4 view_rect() const { return ImVec4(view_x0_, view_y0_, view_x1_, view_y1_); }
  const std::map<std::string, ImVec4>& panel_rects() const { return panel_rects_; }
  bool grabbing() const { return view3d_->grabbing(); }
  int grab_body() const { return view3d_->grab_body(); }
  // The overlay's "pulling LINK: F N" (-1 when it shows none) and its "no link there".
  double grab_force_shown_N() const { return view3d_->grab_force_shown_N(); }
  bool grab_missed() const { return view3d_->grab_missed(); }
  float grab_pick_px() const { return view3d_->grab_pick_px(); }
  // Where each drawn body shows in the window (display pixels): the centre of its largest
  // geometry, projected; for scripted tests that grab a link. Empty before the first frame.
  using BodyOnScreen = ViewPanel::BodyOnScreen;
  std::vector<BodyOnScreen> BodiesOnScreen() const { return view3d_->BodiesOnScreen(); }
  // The ghost arm's label as drawn this frame ("measured" and its rectangle; empty: none).
  using GhostLabel = ViewPanel::GhostLabel;
  const GhostLabel& ghost_label() const { return view3d_->ghost_label(); }

  // Persistence (gui.json beside imgui.ini): plots, view, pacing, gains per controller.
  // LoadConfig checks every field (ui/gui_settings.h): a bad one keeps its default and is named
  // in notices(); a broken file is moved to gui.json.bad. SaveConfig writes gui.json through a
  // temporary file; false (and why) when it cannot.
  void LoadConfig();
  bool SaveConfig(std::string* error = nullptr) const;
  // Messages for the user (a bad settings field, a refused last scenario, a file written or
  // not): shown in the window until dismissed; the app also prints them on stderr.
  const std::vector<std::string>& notices() const { return config_messages_; }
  void AddNotice(const std::string& text);
  bool config_writable() const { return config_writable_; }
  bool welcome_shown() const { return !welcome_seen_ && !welcome_closed_; }
  // A screenshot the UI asked for (F12, File > Screenshot) was written to `where` (an absolute
  // path), or not (`where`: why): the window says so for a few seconds.
  void ScreenshotDone(bool ok, const std::string& where);
  void SetVideoStatus(const VideoStatus& status) { scenario_->SetVideoStatus(status); }
  // Runs a lesson as the Lessons menu does (`armlab gui --lesson NAME`); false when the scene
  // has no lesson of that name (the scene must have arrived: OnScene).
  bool StartLessonByName(const std::string& name);
  const std::string& screenshot_message() const { return shot_message_; }
  const std::string& last_scenario() const { return last_scenario_; }
  // Screen rectangles of named widgets (for scripted tests driving the real input path).
  const std::map<std::string, ImVec4>& widget_rects() const { return rects_; }
  // The window rectangle each widget is drawn in, and whether that window scrolls.
  ImVec4 widget_clip(const std::string& name, bool* scrolls) const {
    const auto it = clips_.find(name);
    *scrolls = it != clips_.end() && it->second.scrolls;
    return it != clips_.end() ? it->second.rect : ImVec4(0, 0, 0, 0);
  }
  // Rectangles (window pixels x0 y0 x1 y1) the app fills with kScopeBackground before drawing
  // the UI: the plot areas, filled by a scissored clear instead of blended triangles.
  const std::vector<ImVec4>& plot_backgrounds() const;
  const std::vector<ParamView>& params() const;
  // The width each tab's label needs (pixels), by its widget name: a tab drawn narrower is cut.
  const std::map<std::string, float>& tab_need() const { return tab_need_; }
  const std::vector<ScopeLayout>& scope_layouts() const;
  const std::vector<ScopeConfig>& scopes() const;                    // scope_layouts' order
  double scope_window_s() const;                                     // the scopes' time window (s)
  double scope_t_end() const;                                        // its right edge (s)
  const std::string& welcome_text() const { return welcome_text_; }  // as last drawn
  std::string lesson_caption() const;      // of the lesson shown ("" for none)
  bool gain_offer_resets_weights() const;  // the gain offer shows "reset the weights" ticked
  const std::vector<std::string>& help_rows() const { return help_->rows(); }  // F1, as drawn
  // The run bar's "cannot keep up": paced, running, measured under 99 % of the asked factor.
  static bool CannotKeepUp(const Snapshot& snap);
  const RunHistory& run_history() const;
  // The Runs tab as drawn: its rows' run ids (top to bottom), whether they are held under the
  // pointer, and the reference table (metric, now, ref, now/ref).
  const std::vector<int>& runs_shown() const;
  bool runs_held() const;
  const std::string& run_bar_text() const { return run_bar_text_; }
  const std::vector<std::array<std::string, 4>>& runs_table() const;
  size_t live_samples() const;  // of this run
  // The lesson whose caption is on screen (its title), empty when none.
  std::string lesson_shown() const;
  std::string link_state() const;
  const LinkView& link_view() const;  // what the Robot link tab draws
  // The robot link's loop (app/loops/link_loop.h); none: the link tab says it is not built.
  void SetLinkChannel(LinkChannel* channel);
  // The background gain tuning (app/loops/tune_worker.h); none: the Tune section says so.
  void SetTuneChannel(TuneChannel* channel) { tune_->SetChannel(channel); }
  const TuneView& tune_view() const { return tune_->view(); }  // as the Tune section last drew it
  // The background frequency response (app/loops/freq_worker.h); none: the Frequency section
  // says so and the Lessons menu has no bandwidth lesson.
  void SetFreqChannel(FreqChannel* channel) { freq_->SetChannel(channel); }
  const FreqView& freq_view() const { return freq_->view(); }  // as the window last drew it
  bool freq_plot_shown() const { return freq_->plot_shown(); }
  // The Controller tab's note on the last gain set (applied, ramped, held, applied at the reset).
  const std::string& gains_note() const;
  // The gain-set combo as drawn: "default", "paper", or the file whose gains were applied.
  const std::string& gain_set_shown() const;

 private:
  void Remember(const char* name);
  void DrawMenu(const Snapshot& snap, const FrameInfo& frame);
  void DrawControls(const Snapshot& snap);
  void DrawRunBar(const Snapshot& snap);
  void DrawController(const Snapshot& snap);
  void DrawMetrics(const Snapshot& snap);
  void DrawPlots(const Snapshot& snap);  // the Plots window (its contents: plots_)
  void DrawOverlay(const Snapshot& snap, const FrameInfo& frame);
  void DrawNotices();  // the first start's pointer, the settings' messages
  void HandleKeys(const Snapshot& snap);
  void UpdateViewRect();                   // and hands it to the 3D view
  void PanelRect(const char* name);        // the current window's rectangle into panel_rects_
  void UpdateScene(const Snapshot& snap);  // the 3D view at the snapshot and the measured joints
  void DrawLink(const Snapshot& snap);
  void Post(CommandType t, int index = 0, double value = 0.0, const std::string& path = "");
  void Changed() {
    ++settings_.version;
    settings_dirty_ = true;
  }
  void StartLesson(size_t index);

  HotKeys keys_;
  std::string config_dir_, scenario_dir_;
  Settings settings_;
  bool settings_dirty_ = true;
  std::vector<Command> commands_;
  std::vector<int> key_queue_;
  AppRequests requests_;
  std::map<std::string, ImVec4> rects_;
  std::map<std::string, ImVec4> panel_rects_;
  struct Clip {
    ImVec4 rect;           // the window the widget is drawn in
    bool scrolls = false;  // it scrolls vertically (a widget may be scrolled out of it)
  };
  std::map<std::string, Clip> clips_;

  SceneInfo scene_info_;
  bool have_scene_ = false;
  // The Controller tab's gain table, gain sets and the gains saved per controller
  // (ui/panel_gains.h); it holds a reference to scene_info_.
  std::unique_ptr<GainsPanel> gains_;
  std::string welcome_text_;
  std::string WelcomeText(bool short_form) const;

  // The scopes and the live history (ui/panel_plots.h), the Runs tab and the run history
  // (ui/panel_runs.h), the timeline (ui/panel_timeline.h); each holds references to the ones
  // declared before it (destroyed after it).
  std::unique_ptr<Plots> plots_;
  std::unique_ptr<RunsPanel> runs_;
  std::unique_ptr<TimelinePanel> timeline_;

  int lesson_shown_ = -1;  // the lesson whose caption is on screen
  // The plot window before the lesson (it zooms to its own), put back when the lesson closes.
  struct ViewBeforeLesson {
    bool saved = false;
    double window_s = 0.0, t_end = 0.0;
    bool freeze = false;
  } before_lesson_;
  bool lesson_parked_ = false;  // Snapshot::lesson_parked of the last frame
  void CloseLesson();
  std::string run_bar_text_;

  // 3D view: what it draws, the camera, the mouse on it; the layout below places it.
  std::unique_ptr<ViewPanel> view3d_;
  float left_w_ = 0.f, plots_h_ = 380.f, menu_h_ = 20.f;  // left_w_ 0: 26 font heights
  float plots_share_ =
      0.5f;  // of the window below the menu bar (3 x 2 scopes of 120 px plots at 1280x800)
  float view_x0_ = 0.f, view_y0_ = 0.f, view_x1_ = 1.f, view_y1_ = 1.f;
  bool compact_ = false;  // a short window: the metrics in a tab, pacing in the menu bar
  int active_tab_ = 0;    // Controller, Disturbances, Scenario, Runs, Robot link, Metrics
  std::map<std::string, float> tab_need_;
  bool panels_hidden_ = false;
  float ui_scale_ = 1.f, scale_edit_ = 1.f;
  bool scale_editing_ = false;
  int win_x_ = 0, win_y_ = 0, win_w_ = 0, win_h_ = 0;
  bool win_pos_known_ = false;

  // Settings file and notices.
  std::vector<std::string> config_messages_;
  bool notices_dismissed_ = false;
  bool config_writable_ = true;
  bool keep_broken_config_ = false;  // a broken gui.json could not be moved aside
  bool welcome_seen_ = false;        // the first start's pointer to Lessons and Help
  bool welcome_closed_ = false;      // "got it" this session
  std::string shot_message_;         // "screenshot: /abs/path.png", or why it failed
  double shot_time_ = -1e9;          // ImGui time it was set

  // Misc state.
  bool vsync_ = true;
  int fps_cap_ = 70;  // >= 60 fps with margin, and a core left to the loop thread
  std::string last_scenario_;
  std::unique_ptr<LinkPanel> link_;
  std::unique_ptr<DisturbancesPanel> disturbances_;  // the Disturbances tab
  std::unique_ptr<ScenarioPanel> scenario_;          // the Scenario tab
  std::unique_ptr<HelpWindow> help_;                 // the keys and mouse window (F1)
  std::unique_ptr<TunePanel> tune_;                  // the Controller tab's Tune section
  std::unique_ptr<FrequencyPanel> freq_;  // its Frequency section, the Bode window, the lesson
};

}  // namespace armlab::ui
