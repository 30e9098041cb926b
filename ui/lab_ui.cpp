#include "ui/lab_ui.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ui/link_panel.h"

namespace armlab::ui {
namespace {

namespace fs = std::filesystem;

// Channels of the plot history (one PlotSample per tick).
constexpr int kChE = 0, kChCart = 6, kChTau = 9, kChRhoHat = 15, kChRho = 21, kChFHat = 27,
              kChF = 33, kChR = 39, kChannels = 45;
constexpr int kScopeNdo = 3, kScopeRbf = 4;

const ImU32 kJointColors[6] = {IM_COL32(86, 180, 233, 255), IM_COL32(230, 159, 0, 255),
                               IM_COL32(0, 200, 140, 255),  IM_COL32(240, 228, 66, 255),
                               IM_COL32(213, 94, 0, 255),   IM_COL32(204, 121, 167, 255)};
const ImU32 kAxisColors[3] = {IM_COL32(235, 80, 70, 255), IM_COL32(90, 200, 90, 255),
                              IM_COL32(80, 140, 245, 255)};

ScopeConfig JointScope(const char* title, const char* unit, const char* prefix, int first,
                       float scale) {
  ScopeConfig c;
  c.title = title;
  c.unit = unit;
  c.scale = scale;
  for (int j = 0; j < 6; ++j) {
    c.series.push_back(
        {std::string(prefix) + std::to_string(j + 1), first + j, kJointColors[j], true});
  }
  return c;
}

void HelpMarker(const std::string& text) {
  if (text.empty()) return;
  ImGui::SameLine();
  ImGui::TextDisabled("(?)");
  if (ImGui::IsItemHovered()) {
    ImGui::BeginTooltip();
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 30.f);
    ImGui::TextUnformatted(text.c_str());
    ImGui::PopTextWrapPos();
    ImGui::EndTooltip();
  }
}

bool SliderD(const char* label, double* v, double lo, double hi, const char* fmt,
             bool log_scale = false) {
  return ImGui::SliderScalar(
      label, ImGuiDataType_Double, v, &lo, &hi, fmt,
      ImGuiSliderFlags_AlwaysClamp | (log_scale ? ImGuiSliderFlags_Logarithmic : 0));
}

std::string Timestamp() {
  char buf[32];
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

bool InputString(const char* label, std::string* s) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, "%s", s->c_str());
  if (ImGui::InputText(label, buf, sizeof buf)) {
    *s = buf;
    return true;
  }
  return false;
}

void SetNdoRbfSeries(std::vector<ScopeConfig>& scopes, int j) {
  const std::string n = std::to_string(j + 1);
  auto keep = [](const ScopeConfig& c, size_t i) {
    return i < c.series.size() ? c.series[i].visible : true;
  };
  ScopeConfig& ndo = scopes[kScopeNdo];
  ndo.series = {{"rho_hat" + n, kChRhoHat + j, IM_COL32(255, 170, 60, 255), keep(ndo, 0)},
                {"rho" + n, kChRho + j, IM_COL32(120, 200, 255, 255), keep(ndo, 1)}};
  ScopeConfig& rbf = scopes[kScopeRbf];
  rbf.series = {{"f_hat" + n, kChFHat + j, IM_COL32(255, 170, 60, 255), keep(rbf, 0)},
                {"f" + n, kChF + j, IM_COL32(120, 200, 255, 255), keep(rbf, 1)}};
}

}  // namespace

LabUi::LabUi(const HotKeys& keys, const std::string& config_dir, const std::string& scenario_dir)
    : keys_(keys), config_dir_(config_dir), scenario_dir_(scenario_dir), history_(kChannels) {
  scopes_.push_back(JointScope("joint error q_d - q", "mrad", "e", kChE, 1000.f));
  ScopeConfig cart;
  cart.title = "Cartesian error p_d - p";
  cart.unit = "mm";
  cart.scale = 1000.f;
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) cart.series.push_back({axes[a], kChCart + a, kAxisColors[a], true});
  scopes_.push_back(cart);
  scopes_.push_back(JointScope("joint torque tau", "N m", "tau", kChTau, 1.f));
  ScopeConfig ndo, rbf;
  ndo.title = "NDO: rho_hat vs true rho";
  ndo.unit = "N m";
  rbf.title = "RBF: f_hat vs true f";
  rbf.unit = "N m";
  scopes_.push_back(ndo);
  scopes_.push_back(rbf);
  scopes_.push_back(JointScope("sliding variable r", "rad/s", "r", kChR, 1.f));
  SetNdoRbfSeries(scopes_, scope_joint_);
  trace_.assign(3000, Eigen::Vector3d::Zero());
  scene_.body_poses = &poses_;
  scene_.path_d = &scene_info_.path_d;
  scene_.trace = &trace_ordered_;
  link_ = std::make_unique<LinkPanel>();
  link_->SetItemCallback([this](const char* name) { Remember(name); });
  record_path_ = "armlab-" + Timestamp() + ".csv";
  screenshot_path_ = "armlab-" + Timestamp() + ".png";
  gains_path_ = config_dir_.empty() ? "gains.json" : config_dir_ + "/gains.json";
  if (!scenario_dir_.empty() && fs::is_directory(scenario_dir_)) {
    for (const auto& e : fs::directory_iterator(scenario_dir_)) {
      if (e.path().extension() == ".json") scenario_files_.push_back(e.path().string());
    }
    std::sort(scenario_files_.begin(), scenario_files_.end());
  }
}

LabUi::~LabUi() = default;

std::string LabUi::link_state() const { return link_->state(); }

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
}

void LabUi::OnScene(const SceneInfo& scene) {
  const bool new_scenario = !have_scene_ || scene.scenario_path != scene_info_.scenario_path;
  const std::vector<Eigen::Vector3d> old_path = scene_info_.path_d;
  scene_info_ = scene;
  if (!scene.model) {  // a failed load without any session
    scene_info_.path_d = old_path;
    return;
  }
  have_scene_ = true;
  params_ = scene.params;
  if (scene.model != model_) {
    model_ = scene.model;
    data_ = std::make_unique<ArmData>(*model_);
    const int capsules = MakeMeshStandIns(*model_).links;
    model_note_ = capsules > 0 ? "no meshes: " + std::to_string(capsules) +
                                     " links drawn as capsules (sized from mass and inertia)"
                               : "";
    W_ = WorldFromBase(model_->gravity);
    scene_.model = model_.get();
  }
  if (new_scenario && !scene.scenario_path.empty()) {
    const Settings keep = settings_;
    settings_ = scene.initial;
    settings_.rtf = keep.rtf;
    settings_.as_fast_as_possible = keep.as_fast_as_possible;
    settings_.loop_trajectory = keep.loop_trajectory || scene.initial.loop_trajectory;
    settings_.version = keep.version;
    Changed();
    last_scenario_ = scene.scenario_path;
    scenario_input_ = scene.scenario_path;
    history_.Clear();
    trace_head_ = 0;
    trace_ordered_.clear();
    last_t_ = -1.0;
    scenario_gains_.clear();
    if (!scene.path_d.empty()) {  // aim the camera at the middle of the desired path
      Eigen::Vector3d lo = scene.path_d[0], hi = lo;
      for (const auto& p : scene.path_d) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      // Between the base and the path's centre, so that both the arm and the path are framed.
      camera_.target = W_ * (0.6 * (lo + hi) / 2).cast<float>();
      camera_.distance = 0.95f;
    }
  }
}

void LabUi::ApplySavedGains(const std::string& controller) {
  auto it = saved_gains_.find(controller);
  if (it == saved_gains_.end()) return;
  int n = 0;
  for (size_t i = 0; i < params_.size(); ++i) {
    auto g = it->second.find(params_[i].name);
    if (g == it->second.end() || g->second == params_[i].value) continue;
    params_[i].value = std::clamp(g->second, params_[i].min, params_[i].max);
    Post(CommandType::kSetParam, static_cast<int>(i), params_[i].value);
    ++n;
  }
  if (n) restored_note_ = std::to_string(n) + " gains of " + controller + " restored from gui.json";
}

void LabUi::PushSample(const PlotSample& s) {
  if (history_.end() > history_.begin() && s.t < history_.Time(history_.end() - 1)) {
    history_.Clear();  // reset: time went back
    trace_head_ = 0;
    trace_ordered_.clear();
  }
  float v[kChannels];
  for (int j = 0; j < 6; ++j) {
    const size_t u = static_cast<size_t>(j);
    v[kChE + j] = s.e[u];
    v[kChTau + j] = s.tau[u];
    v[kChRhoHat + j] = s.rho_hat[u];
    v[kChRho + j] = s.rho_true[u];
    v[kChFHat + j] = s.f_hat[u];
    v[kChF + j] = s.f_true[u];
    v[kChR + j] = s.r[u];
  }
  for (int a = 0; a < 3; ++a) v[kChCart + a] = s.e_cart[static_cast<size_t>(a)];
  history_.Push(s.t, v);
}

void LabUi::ViewRegion(int fb_w, int fb_h, int* x, int* y, int* w, int* h) const {
  const ImGuiIO& io = ImGui::GetIO();
  const float sx = io.DisplaySize.x > 0 ? fb_w / io.DisplaySize.x : 1.f;
  const float sy = io.DisplaySize.y > 0 ? fb_h / io.DisplaySize.y : 1.f;
  const float top = menu_h_, bottom = io.DisplaySize.y - plots_h_;
  *x = static_cast<int>(left_w_ * sx);
  *w = std::max(1, fb_w - *x);
  *y = static_cast<int>((io.DisplaySize.y - bottom) * sy);
  *h = std::max(1, static_cast<int>((bottom - top) * sy));
}

void LabUi::UpdateScene(const Snapshot& snap) {
  if (!model_) return;
  Eigen::VectorXd q = snap.q;
  ForwardKinematics(*model_, *data_, q);
  poses_ = data_->oMb;
  scene_.ee = data_->oMtip;
  scene_.target.linear() = snap.R_d;
  scene_.target.translation() = snap.p_d;
  scene_.show_trace = show_trace_;
  scene_.show_path = show_path_;
  scene_.show_body_frames = show_frames_;
  scene_.arrows.clear();
  if (snap.f_ext.norm() > 1e-9) {
    Arrow a;
    a.vector = snap.f_ext;
    a.origin = snap.p - snap.f_ext * scene_.force_scale;
    scene_.arrows.push_back(a);
  }
  // EE trace: a ring sampled once per frame while the time advances.
  if (snap.t != last_t_ && snap.tick > 0) {
    trace_[trace_head_ % trace_.size()] = snap.p;
    ++trace_head_;
    last_t_ = snap.t;
  }
  trace_ordered_.clear();
  const size_t n = std::min(trace_head_, trace_.size());
  for (size_t i = trace_head_ - n; i < trace_head_; ++i)
    trace_ordered_.push_back(trace_[i % trace_.size()]);
  Vec6 qg;
  if (link_->Ghost(&qg)) {
    Eigen::VectorXd qv = qg;
    ForwardKinematics(*model_, *data_, qv);
    ghost_ = data_->oMb;
    scene_.ghost_poses = &ghost_;
  } else {
    scene_.ghost_poses = nullptr;
  }
}

void LabUi::HandleKeys(const Snapshot& snap) {
  ImGuiIO& io = ImGui::GetIO();
  std::vector<int> keys;
  keys.swap(key_queue_);
  if (io.WantTextInput) return;
  auto pressed = [&keys](int key) {
    return key >= 0 && std::find(keys.begin(), keys.end(), key) != keys.end();
  };
  bool paused = snap.paused;
  for (int k : keys) {  // in order: Space twice in one frame pauses and runs again
    if (k == keys_.space) {
      Post(paused ? CommandType::kRun : CommandType::kPause);
      paused = !paused;
    }
    if (k == keys_.right) Post(CommandType::kStep);
  }
  if (pressed(keys_.backspace)) Post(CommandType::kReset);
  if (pressed(keys_.f12)) {
    requests_.screenshot = true;
    requests_.screenshot_path = "armlab-" + Timestamp() + ".png";
  }
  if (pressed(keys_.f1)) show_help_ = !show_help_;
  int rtf_dir = 0;
  if (pressed(keys_.kp_add)) rtf_dir = 1;
  if (pressed(keys_.kp_sub)) rtf_dir = -1;
  for (ImWchar ch : io.InputQueueCharacters) {
    if (ch == '+' || ch == '=') rtf_dir = 1;
    if (ch == '-' || ch == '_') rtf_dir = -1;
    if (ch == '?' || ch == 'h') show_help_ = !show_help_;
  }
  if (rtf_dir != 0) {
    static const double kSteps[] = {0.1, 0.2, 0.25, 0.5, 1.0};
    int k = 0;
    while (k < 4 && kSteps[k] < settings_.rtf - 1e-9) ++k;
    if (settings_.as_fast_as_possible && rtf_dir < 0) {
      settings_.as_fast_as_possible = false;
    } else if (rtf_dir > 0 && k == 4 && settings_.rtf >= 1.0 - 1e-9) {
      settings_.as_fast_as_possible = true;
    } else {
      k = std::clamp(k + rtf_dir, 0, 4);
      settings_.rtf = kSteps[k];
    }
    Changed();
  }
}

void LabUi::HandleMouse() {
  ImGuiIO& io = ImGui::GetIO();
  static bool dragging[3] = {false, false, false};
  int rx, ry, rw, rh;
  ViewRegion(static_cast<int>(io.DisplaySize.x), static_cast<int>(io.DisplaySize.y), &rx, &ry, &rw,
             &rh);
  const bool in_view = io.MousePos.x >= left_w_ && io.MousePos.y >= menu_h_ &&
                       io.MousePos.y <= io.DisplaySize.y - plots_h_;
  for (int b = 0; b < 3; ++b) {
    if (ImGui::IsMouseClicked(b) && !io.WantCaptureMouse && in_view) dragging[b] = true;
    if (!io.MouseDown[b]) dragging[b] = false;
  }
  const ImVec2 d = io.MouseDelta;
  if (dragging[0] && !io.KeyShift) camera_.Orbit(d.x, d.y);
  if (dragging[1] || dragging[2] || (dragging[0] && io.KeyShift)) {
    camera_.Pan(d.x, d.y, static_cast<float>(rh));
  }
  if (!io.WantCaptureMouse && in_view && io.MouseWheel != 0.f) camera_.Zoom(io.MouseWheel);
}

void LabUi::Draw(const Snapshot& snap, const FrameInfo& frame) {
  commands_.clear();
  requests_.screenshot = false;
  rects_.clear();
  plot_bgs_.clear();
  link_->Update(snap);
  if (!snap.diverged && !scene_params_restored_ && have_scene_ && !params_.empty()) {
    // First scene: restore the gains saved by the previous run for this controller.
    scene_params_restored_ = true;
    if (restore_gains_ && snap.controller >= 0 &&
        snap.controller < static_cast<int>(scene_info_.controller_names.size())) {
      ApplySavedGains(scene_info_.controller_names[static_cast<size_t>(snap.controller)]);
    }
  }
  controller_ = snap.controller;
  if (!pending_gains_.empty() && scene_info_.version != pending_scene_version_ &&
      controller_ >= 0 && controller_ < static_cast<int>(scene_info_.controller_names.size()) &&
      scene_info_.controller_names[static_cast<size_t>(controller_)] == pending_gains_) {
    ApplySavedGains(pending_gains_);
    pending_gains_.clear();
  }
  if (have_scene_ && controller_ >= 0 &&
      controller_ < static_cast<int>(scene_info_.controller_names.size())) {
    auto& sg = scenario_gains_[scene_info_.controller_names[static_cast<size_t>(controller_)]];
    if (sg.empty()) {
      for (const auto& p : scene_info_.params) sg[p.name] = p.value;
    }
  }
  HandleKeys(snap);
  HandleMouse();
  DrawMenu(snap, frame);
  DrawControls(snap);
  DrawPlots(snap);
  DrawOverlay(snap, frame);
  if (show_help_) DrawHelp();
  UpdateScene(snap);
}

void LabUi::DrawMenu(const Snapshot& snap, const FrameInfo& frame) {
  if (!ImGui::BeginMainMenuBar()) return;
  menu_h_ = ImGui::GetWindowSize().y;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Screenshot", "F12")) {
      requests_.screenshot = true;
      requests_.screenshot_path = screenshot_path_;
    }
    if (ImGui::MenuItem(snap.recording ? "Stop recording" : "Record CSV")) {
      if (snap.recording) {
        Post(CommandType::kStopRecording);
      } else {
        Post(CommandType::kStartRecording, 0, 0, record_path_);
      }
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Save gains", nullptr, false, !params_.empty())) {
      SaveGainSet(gains_path_, &gains_message_);
    }
    if (ImGui::MenuItem("Load gains")) LoadGainSet(gains_path_, &gains_message_);
    ImGui::MenuItem("Restore last gains at start", nullptr, &restore_gains_);
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) requests_.quit = true;
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    ImGui::MenuItem("Desired path", nullptr, &show_path_);
    ImGui::MenuItem("End-effector trace", nullptr, &show_trace_);
    ImGui::MenuItem("Target frame", nullptr, &scene_.show_target);
    ImGui::MenuItem("End-effector frame", nullptr, &scene_.show_ee);
    ImGui::MenuItem("Base frame", nullptr, &scene_.show_base);
    ImGui::MenuItem("Body frames", nullptr, &show_frames_);
    ImGui::MenuItem("Floor grid", nullptr, &scene_.show_grid);
    if (ImGui::MenuItem("Reset camera")) {
      const Eigen::Vector3f t = camera_.target;
      camera_ = OrbitCamera{};
      camera_.target = t;
    }
    ImGui::Separator();
    ImGui::MenuItem("Vsync", nullptr, &vsync_);
    ImGui::SetNextItemWidth(ImGui::GetFontSize() * 7);
    ImGui::SliderInt("frame cap", &fps_cap_, 30, 240, fps_cap_ >= 240 ? "off" : "%d fps");
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Help")) {
    ImGui::MenuItem("Keys and mouse", "F1", &show_help_);
    ImGui::EndMenu();
  }
  // Right side: pacing at a glance.
  char buf[256];
  if (snap.rtf_desired > 0) {
    std::snprintf(buf, sizeof buf,
                  "t %7.3f s | RTF %.2fx / %.3fx | late %lld | p99 %.2f ms | %4.0f fps", snap.t,
                  snap.rtf_desired, snap.rtf_measured, static_cast<long long>(snap.late_ticks),
                  snap.lateness_p99_ms, frame.fps);
  } else {
    std::snprintf(buf, sizeof buf, "t %7.3f s | RTF max / %.2fx | %4.0f fps", snap.t,
                  snap.rtf_measured, frame.fps);
  }
  const float w = ImGui::CalcTextSize(buf).x;
  ImGui::SetCursorPosX(ImGui::GetWindowWidth() - w - ImGui::GetStyle().ItemSpacing.x * 2);
  ImGui::TextUnformatted(buf);
  ImGui::EndMainMenuBar();
}

void LabUi::DrawControls(const Snapshot& snap) {
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(0, menu_h_), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(left_w_, io.DisplaySize.y - menu_h_), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSizeConstraints(ImVec2(260, io.DisplaySize.y - menu_h_),
                                      ImVec2(900, io.DisplaySize.y - menu_h_));
  ImGui::Begin("Controls", nullptr,
               ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoTitleBar |
                   ImGuiWindowFlags_NoScrollbar);
  left_w_ = ImGui::GetWindowSize().x;
  ImGui::PushItemWidth(-ImGui::GetFontSize() * 7.5f);
  DrawRunBar(snap);
  // Metrics stay visible under the tabs; the tabs' contents scroll.
  const float metrics_h = ImGui::GetTextLineHeightWithSpacing() * 8.6f;
  const float tabs_h = ImGui::GetContentRegionAvail().y - metrics_h;
  if (ImGui::BeginTabBar("panels")) {
    auto tab = [&](const char* name, const char* key, auto body) {
      const bool open = ImGui::BeginTabItem(name);
      Remember(key);
      if (open) {
        ImGui::BeginChild(key, ImVec2(0, tabs_h - ImGui::GetFrameHeightWithSpacing()), false);
        body();
        ImGui::EndChild();
        ImGui::EndTabItem();
      }
    };
    tab("Controller", "tab:controller", [&] { DrawController(snap); });
    tab("Disturbances", "tab:disturbances", [&] { DrawDisturbances(snap); });
    tab("Scenario", "tab:scenario", [&] { DrawSimulation(snap); });
    tab("Robot link", "tab:link", [&] { link_->Draw(snap, scene_info_); });
    ImGui::EndTabBar();
  }
  ImGui::SetCursorPosY(ImGui::GetWindowHeight() - metrics_h);
  ImGui::Separator();
  ImGui::TextDisabled("METRICS SINCE RESET");
  DrawMetrics(snap);
  ImGui::PopItemWidth();
  ImGui::End();
}

void LabUi::DrawRunBar(const Snapshot& snap) {
  const float bw = ImGui::GetFontSize() * 4.6f;
  if (ImGui::Button(snap.paused ? "Run" : "Pause", ImVec2(bw, 0))) {
    Post(snap.paused ? CommandType::kRun : CommandType::kPause);
  }
  Remember(snap.paused ? "run" : "pause");
  ImGui::SameLine();
  if (ImGui::Button("Step", ImVec2(bw, 0))) Post(CommandType::kStep);
  Remember("step");
  ImGui::SameLine();
  if (ImGui::Button("Reset", ImVec2(bw, 0))) Post(CommandType::kReset);
  Remember("reset");
  ImGui::SameLine();
  ImGui::TextColored(snap.paused ? ImVec4(1, 0.8f, 0.3f, 1) : ImVec4(0.4f, 0.85f, 0.5f, 1), "%s",
                     snap.loading  ? "loading"
                     : snap.paused ? "paused"
                                   : "running");
  const float frac = snap.duration > 0
                         ? static_cast<float>(std::fmod(snap.t, snap.duration) / snap.duration)
                         : 0.f;
  char buf[160];
  std::snprintf(buf, sizeof buf, "t = %.3f / %.1f s  (tick %llu)", snap.t, snap.duration,
                static_cast<unsigned long long>(snap.tick));
  ImGui::ProgressBar(frac, ImVec2(-1, 0), buf);
  if (SliderD("real-time factor", &settings_.rtf, 0.1, 1.0, "%.2fx")) Changed();
  Remember("rtf");
  if (ImGui::Checkbox("as fast as possible", &settings_.as_fast_as_possible)) Changed();
  ImGui::SameLine();
  if (ImGui::Checkbox("loop", &settings_.loop_trajectory)) Changed();
  HelpMarker("At the end of the trajectory: reset and run again (metrics restart).");
  if (snap.rtf_desired > 0) {
    ImGui::Text("RTF %.2fx desired, %.3fx measured", snap.rtf_desired, snap.rtf_measured);
  } else {
    ImGui::Text("RTF as fast as possible: %.2fx measured", snap.rtf_measured);
  }
  ImGui::Text("late ticks %lld  p99 lateness %.3f ms", static_cast<long long>(snap.late_ticks),
              snap.lateness_p99_ms);
  HelpMarker(
      "The loop thread steps at the scenario's control rate, paced to wall clock x RTF. "
      "A tick is late when it starts more than one period after its schedule; lateness is "
      "its start minus its schedule. Tick compute is the mean time of one Step().");
  ImGui::TextDisabled("tick compute %.3f ms", snap.tick_compute_ms);
  if (snap.diverged) {
    ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1, 0.4f, 0.35f, 1));
    ImGui::TextWrapped("DIVERGED: %s", snap.status.data());
    ImGui::PopStyleColor();
  }
  ImGui::Spacing();
}

void LabUi::DrawSimulation(const Snapshot& snap) {
  if (snap.loading)
    ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "loading scenario (IK of the path)...");
  // Scenario chooser.
  const std::string current = scene_info_.scenario_path.empty()
                                  ? "(none)"
                                  : fs::path(scene_info_.scenario_path).filename().string();
  if (ImGui::BeginCombo("scenario", current.c_str())) {
    for (const auto& f : scenario_files_) {
      const std::string name = fs::path(f).filename().string();
      if (ImGui::Selectable(name.c_str(), f == scene_info_.scenario_path)) {
        Post(CommandType::kLoadScenario, 0, 0, f);
      }
    }
    ImGui::EndCombo();
  }
  InputString("##scnpath", &scenario_input_);
  ImGui::SameLine();
  if (ImGui::Button("Load")) Post(CommandType::kLoadScenario, 0, 0, scenario_input_);
  if (!scene_info_.error.empty())
    ImGui::TextColored(ImVec4(1, 0.4f, 0.35f, 1), "%s", scene_info_.error.c_str());
  // Recording and screenshots.
  InputString("##recpath", &record_path_);
  ImGui::SameLine();
  if (ImGui::Button(snap.recording ? "Stop rec" : "Record")) {
    if (snap.recording) {
      Post(CommandType::kStopRecording);
    } else {
      Post(CommandType::kStartRecording, 0, 0, record_path_);
    }
  }
  Remember("record");
  if (snap.recording) {
    ImGui::TextColored(ImVec4(1, 0.35f, 0.3f, 1), "REC %lld rows",
                       static_cast<long long>(snap.recorded_rows));
  }
  InputString("##shotpath", &screenshot_path_);
  ImGui::SameLine();
  if (ImGui::Button("Screenshot")) {
    requests_.screenshot = true;
    requests_.screenshot_path = screenshot_path_;
  }
}

void LabUi::DrawController(const Snapshot& snap) {
  const auto& names = scene_info_.controller_names;
  const char* cur = snap.controller >= 0 && snap.controller < static_cast<int>(names.size())
                        ? names[static_cast<size_t>(snap.controller)].c_str()
                        : "-";
  static const std::map<std::string, std::string> kPretty = {
      {"rbf_ndo", "RBF + NDO (paper)"}, {"smc_ndo", "SMC + NDO"}, {"smc_sign", "SMC (sign)"},
      {"pd_ndo", "PD + NDO"},           {"fa_smc", "FA-SMC"},     {"ctc", "computed torque"}};
  auto pretty = [&](const std::string& n) {
    auto it = kPretty.find(n);
    return it == kPretty.end() ? n : it->second + "  [" + n + "]";
  };
  if (ImGui::BeginCombo("controller", pretty(cur).c_str())) {
    for (size_t i = 0; i < names.size(); ++i) {
      if (ImGui::Selectable(pretty(names[i]).c_str(), static_cast<int>(i) == snap.controller)) {
        Post(CommandType::kSwitchController, static_cast<int>(i));
      }
    }
    ImGui::EndCombo();
  }
  Remember("controller");
  HelpMarker(
      "Switching while running keeps time, plant state, reference, metrics, log and "
      "disturbances. The new controller starts fresh (RBF weights, observer state) from "
      "the measured state, with its default gains plus the scenario's overrides.");
  for (size_t i = 0; i < params_.size(); ++i) {
    ParamView& p = params_[i];
    ImGui::PushID(static_cast<int>(i));
    const std::string label = p.name + (p.needs_reset ? " *" : "");
    const bool log_scale = p.log_scale && p.min > 0;
    if (SliderD(label.c_str(), &p.value, p.min, p.max, "%.4g", log_scale)) {
      Post(CommandType::kSetParam, static_cast<int>(i), p.value);
    }
    rects_["param:" + p.name] = ImVec4(ImGui::GetItemRectMin().x, ImGui::GetItemRectMin().y,
                                       ImGui::GetItemRectMax().x, ImGui::GetItemRectMax().y);
    if (ImGui::IsItemHovered()) {
      ImGui::SetTooltip("%s\nrange %.4g .. %.4g%s\nCtrl+click to type a value", p.help.c_str(),
                        p.min, p.max, p.needs_reset ? "\n* takes effect at the next reset" : "");
    }
    ImGui::PopID();
  }
  if (ImGui::Button("Reset weights")) Post(CommandType::kResetWeights);
  HelpMarker(
      "Resets the controller's internal state (RBF weights and observer) at the measured state.");
  ImGui::SameLine();
  if (ImGui::Button("Scenario gains")) {
    auto it = scenario_gains_.find(cur);
    if (it != scenario_gains_.end()) {
      for (size_t i = 0; i < params_.size(); ++i) {
        auto g = it->second.find(params_[i].name);
        if (g != it->second.end()) {
          params_[i].value = g->second;
          Post(CommandType::kSetParam, static_cast<int>(i), g->second);
        }
      }
    }
  }
  InputString("##gainpath", &gains_path_);
  if (ImGui::Button("Save gains")) SaveGainSet(gains_path_, &gains_message_);
  ImGui::SameLine();
  if (ImGui::Button("Load gains")) LoadGainSet(gains_path_, &gains_message_);
  if (!gains_message_.empty()) ImGui::TextWrapped("%s", gains_message_.c_str());
  if (!restored_note_.empty()) ImGui::TextDisabled("%s", restored_note_.c_str());
}

void LabUi::DrawDisturbances(const Snapshot& snap) {
  bool c = false;
  c |= SliderD("Coulomb Fc", &settings_.coulomb, 0.0, 10.0, "%.2f N m");
  HelpMarker("Friction on every joint: F = Fc sign(qd) + Fv qd (plant side).");
  c |= SliderD("viscous Fv", &settings_.viscous, 0.0, 5.0, "%.2f N m s");
  c |= SliderD("sine amplitude", &settings_.sine_amplitude, 0.0, 10.0, "%.2f N m");
  HelpMarker("External torque on every joint: tau_d = A sin(w t).");
  c |= SliderD("sine frequency", &settings_.sine_frequency, 0.1, 50.0, "%.2f rad/s", true);
  c |= SliderD("torque noise", &settings_.torque_noise, 0.0, 2.0, "%.3f N m");
  c |= SliderD("q noise", &settings_.q_noise, 0.0, 0.01, "%.5f rad");
  HelpMarker("Standard deviation of Gaussian noise on the measured joint angles.");
  c |= SliderD("model uncertainty", &settings_.uncertainty, -0.5, 2.0, "%+.2f");
  HelpMarker(
      "The controller's nominal model is the true one with every mass and inertia scaled "
      "by (1 + this); 0.5 is the paper's M + 0.5 M. Rebuilds the controller (its state resets).");
  ImGui::Separator();
  ImGui::TextUnformatted("End-effector force");
  c |= SliderD("magnitude", &settings_.force_magnitude, 0.0, 200.0, "%.1f N");
  Remember("force_magnitude");
  c |= ImGui::Checkbox("along gravity", &settings_.force_along_gravity);
  if (!settings_.force_along_gravity) {
    float d[3] = {static_cast<float>(settings_.force_direction.x()),
                  static_cast<float>(settings_.force_direction.y()),
                  static_cast<float>(settings_.force_direction.z())};
    if (ImGui::SliderFloat3("direction", d, -1.f, 1.f, "%.2f")) {
      settings_.force_direction = Eigen::Vector3d(d[0], d[1], d[2]);
      c = true;
    }
  }
  c |= SliderD("step duration", &settings_.force_duration, 0.01, 5.0, "%.2f s", true);
  if (ImGui::Button("Step force")) Post(CommandType::kForceStep);
  Remember("force_step");
  ImGui::SameLine();
  ImGui::Button("Hold force");
  Remember("force_hold");
  const bool held = ImGui::IsItemActive();
  if (held != settings_.force_held) {
    settings_.force_held = held;
    c = true;
  }
  ImGui::SameLine();
  if (ImGui::Button("Impulse")) Post(CommandType::kImpulse);
  Remember("impulse");
  c |= SliderD("impulse", &settings_.impulse, 0.0, 5.0, "%.2f N s");
  if (snap.f_ext.norm() > 0)
    ImGui::TextColored(ImVec4(1, 0.55f, 0.2f, 1), "applied %.1f N", snap.f_ext.norm());
  if (c) Changed();
}

void LabUi::DrawMetrics(const Snapshot& snap) {
  const Metrics& m = snap.metrics;
  if (ImGui::BeginTable("metrics", 4,
                        ImGuiTableFlags_BordersInnerH | ImGuiTableFlags_SizingStretchSame)) {
    ImGui::TableSetupColumn("");
    ImGui::TableSetupColumn("x");
    ImGui::TableSetupColumn("y");
    ImGui::TableSetupColumn("z");
    ImGui::TableHeadersRow();
    auto row = [](const char* name, const std::array<double, 3>& v, double k, const char* fmt) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(name);
      for (int a = 0; a < 3; ++a) {
        ImGui::TableNextColumn();
        ImGui::Text(fmt, v[static_cast<size_t>(a)] * k);
      }
    };
    row("RMS mm", m.rms, 1e3, "%.4f");
    row("max mm", m.max, 1e3, "%.4f");
    row("MSE m^2", m.mse, 1.0, "%.3e");
    ImGui::EndTable();
  }
  HelpMarker("MSE is Eq. 54: sum(e^2)/n per Cartesian axis (m^2); RMS is its square root.");
  ImGui::Text("joint RMS mrad: %.2f %.2f %.2f %.2f %.2f %.2f", m.joint_rms[0] * 1e3,
              m.joint_rms[1] * 1e3, m.joint_rms[2] * 1e3, m.joint_rms[3] * 1e3,
              m.joint_rms[4] * 1e3, m.joint_rms[5] * 1e3);
  ImGui::Text("peak torque %.2f N m   chattering %.4f N m", m.peak_torque, m.chattering);
  HelpMarker("Chattering index: mean over ticks of (1/n) sum_j |tau_j(k) - tau_j(k-1)|.");
  ImGui::TextDisabled("%lld ticks", static_cast<long long>(m.samples));
}

void LabUi::DrawPlots(const Snapshot& snap) {
  const ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(left_w_, io.DisplaySize.y - plots_h_), ImGuiCond_Always);
  ImGui::SetNextWindowSize(ImVec2(io.DisplaySize.x - left_w_, plots_h_), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSizeConstraints(
      ImVec2(io.DisplaySize.x - left_w_, 150),
      ImVec2(io.DisplaySize.x - left_w_, io.DisplaySize.y - menu_h_ - 100));
  ImGui::Begin("Plots", nullptr,
               ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoTitleBar);
  plots_h_ = ImGui::GetWindowSize().y;
  const float fh = ImGui::GetFontSize();
  ImGui::SetNextItemWidth(fh * 9);
  if (SliderD("window", &window_s_, 1.0, 60.0, "%.0f s", true)) window_s_ = std::round(window_s_);
  ImGui::SameLine();
  ImGui::Checkbox("freeze", &freeze_);
  Remember("freeze");
  ImGui::SameLine();
  ImGui::SetNextItemWidth(fh * 7);
  int joint1 = scope_joint_ + 1;  // shown 1-based like the series names
  if (ImGui::SliderInt("NDO/RBF joint", &joint1, 1, 6, "joint %d")) scope_joint_ = joint1 - 1;
  if (ImGui::IsItemEdited()) SetNdoRbfSeries(scopes_, scope_joint_);
  ImGui::SameLine();
  if (ImGui::Button("autoscale all")) {
    for (auto& s : scopes_) s.autoscale = true;
  }
  ImGui::SameLine();
  ImGui::SetNextItemWidth(fh * 5);
  ImGui::SliderInt("columns", &plot_columns_, 1, 6);
  ImGui::SameLine();
  ImGui::TextDisabled("right-click: range | legend: toggle");
  if (!freeze_ && history_.end() > history_.begin())
    view_.t_end = history_.Time(history_.end() - 1);
  view_.t_end = std::max(view_.t_end, window_s_ * 0.0);
  view_.window = window_s_;
  ScopeView v = view_;
  if (v.t_end < v.window) v.t_end = v.window;  // fill from the left at the start
  const int cols = std::max(1, plot_columns_);
  const int rows = (static_cast<int>(scopes_.size()) + cols - 1) / cols;
  const ImVec2 avail = ImGui::GetContentRegionAvail();
  const float sp = ImGui::GetStyle().ItemSpacing.x;
  const float w = (avail.x - sp * (cols - 1)) / cols;
  const float h = (avail.y - ImGui::GetStyle().ItemSpacing.y * (rows - 1)) / rows;
  for (size_t i = 0; i < scopes_.size(); ++i) {
    if (i % static_cast<size_t>(cols) != 0) ImGui::SameLine();
    char id[32];
    std::snprintf(id, sizeof id, "scope%zu", i);
    ImVec4 bg;
    DrawScope(id, scopes_[i], history_, v, ImVec2(w, h), &bg);
    plot_bgs_.push_back(bg);
    Remember(id);
  }
  (void)snap;
  ImGui::End();
}

void LabUi::DrawOverlay(const Snapshot& snap, const FrameInfo& frame) {
  const float pad = 8.f;
  ImGui::SetNextWindowPos(ImVec2(left_w_ + pad, menu_h_ + pad));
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
    ImGui::Text("|e_p| %.3f mm   |tau|max %.1f N m", (snap.p_d - snap.p).norm() * 1e3,
                snap.tau.cwiseAbs().maxCoeff());
    ImGui::TextDisabled("%.0f fps  %.2f ms/frame", frame.fps, frame.frame_ms);
    if (!model_note_.empty()) ImGui::TextDisabled("%s", model_note_.c_str());
  }
  ImGui::End();
  if (snap.diverged || snap.finished || snap.status[0]) {
    const float vx = left_w_ + (ImGui::GetIO().DisplaySize.x - left_w_) * 0.5f;
    const float vy = menu_h_ + (ImGui::GetIO().DisplaySize.y - plots_h_ - menu_h_) * 0.5f;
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

void LabUi::DrawHelp() {
  ImGui::SetNextWindowSize(ImVec2(420, 0), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowPos(
      ImVec2(ImGui::GetIO().DisplaySize.x * 0.5f, ImGui::GetIO().DisplaySize.y * 0.35f),
      ImGuiCond_FirstUseEver, ImVec2(0.5f, 0.5f));
  if (ImGui::Begin("Help", &show_help_)) {
    const char* rows[][2] = {{"Space", "pause / run"},
                             {"Backspace", "reset to t = 0"},
                             {"Right arrow", "one control tick (pauses)"},
                             {"+ / -", "real-time factor up / down (past 1x: as fast as possible)"},
                             {"F12", "screenshot (PNG in the working directory)"},
                             {"F1, ?", "this window"},
                             {"left drag", "orbit the 3D view"},
                             {"right / middle drag, Shift+left", "pan"},
                             {"wheel", "zoom"},
                             {"Ctrl+click a slider", "type a value"},
                             {"plots", "right-click: autoscale / fixed range; legend: toggle"}};
    if (ImGui::BeginTable("keys", 2, ImGuiTableFlags_RowBg)) {
      for (auto& r : rows) {
        ImGui::TableNextRow();
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[0]);
        ImGui::TableNextColumn();
        ImGui::TextUnformatted(r[1]);
      }
      ImGui::EndTable();
    }
    ImGui::TextDisabled("Settings: %s", config_dir_.c_str());
  }
  ImGui::End();
}

bool LabUi::SaveGainSet(const std::string& path, std::string* msg) const {
  const auto& names = scene_info_.controller_names;
  if (controller_ < 0 || controller_ >= static_cast<int>(names.size())) return false;
  nlohmann::json j;
  j["controller"] = names[static_cast<size_t>(controller_)];
  for (const auto& p : params_) j["gains"][p.name] = p.value;
  std::ofstream f(path);
  if (!f) {
    *msg = "cannot write " + path;
    return false;
  }
  f << j.dump(2) << "\n";
  *msg = "saved " + std::to_string(params_.size()) + " gains to " + path;
  return true;
}

bool LabUi::LoadGainSet(const std::string& path, std::string* msg) {
  std::ifstream f(path);
  if (!f) {
    *msg = "cannot read " + path;
    return false;
  }
  try {
    const nlohmann::json j = nlohmann::json::parse(f);
    const auto& names = scene_info_.controller_names;
    const std::string want = j.at("controller").get<std::string>();
    const auto it = std::find(names.begin(), names.end(), want);
    if (it == names.end()) {
      *msg = path + ": unknown controller \"" + want + "\"";
      return false;
    }
    saved_gains_[want] = j.at("gains").get<std::map<std::string, double>>();
    if (static_cast<int>(it - names.begin()) != controller_) {
      Post(CommandType::kSwitchController, static_cast<int>(it - names.begin()));
      pending_gains_ = want;  // applied when the switch is published
      pending_scene_version_ = scene_info_.version;
      *msg = "switching to " + want + ", then loading gains from " + path;
    } else {
      ApplySavedGains(want);
      *msg = "loaded gains from " + path;
    }
    return true;
  } catch (const std::exception& e) {
    *msg = path + ": " + e.what();
    return false;
  }
}

void LabUi::LoadConfig() {
  std::ifstream f(config_dir_ + "/gui.json");
  if (!f) return;
  try {
    const nlohmann::json j = nlohmann::json::parse(f);
    window_s_ = std::clamp(j.value("plot_window_s", window_s_), 1.0, 60.0);
    plot_columns_ = std::clamp(j.value("plot_columns", plot_columns_), 1, 6);
    scope_joint_ = std::clamp(j.value("scope_joint", scope_joint_), 0, 5);
    SetNdoRbfSeries(scopes_, scope_joint_);
    if (j.contains("scopes")) {
      for (size_t i = 0; i < scopes_.size() && i < j["scopes"].size(); ++i) {
        const auto& s = j["scopes"][i];
        scopes_[i].autoscale = s.value("autoscale", true);
        scopes_[i].fixed_min = s.value("min", -1.f);
        scopes_[i].fixed_max = s.value("max", 1.f);
        if (s.contains("visible")) {
          for (size_t k = 0; k < scopes_[i].series.size() && k < s["visible"].size(); ++k) {
            scopes_[i].series[k].visible = s["visible"][k].get<bool>();
          }
        }
      }
    }
    vsync_ = j.value("vsync", vsync_);
    fps_cap_ = std::clamp(j.value("fps_cap", fps_cap_), 30, 240);
    settings_.rtf = std::clamp(j.value("rtf", settings_.rtf), 0.1, 1.0);
    settings_.loop_trajectory = j.value("loop", settings_.loop_trajectory);
    restore_gains_ = j.value("restore_gains", restore_gains_);
    show_path_ = j.value("show_path", show_path_);
    show_trace_ = j.value("show_trace", show_trace_);
    show_frames_ = j.value("show_body_frames", show_frames_);
    scene_.show_grid = j.value("show_grid", scene_.show_grid);
    last_scenario_ = j.value("last_scenario", std::string());
    if (j.contains("gains")) saved_gains_ = j["gains"].get<decltype(saved_gains_)>();
    if (j.contains("camera")) {
      const auto& c = j["camera"];
      camera_.azimuth = c.value("azimuth", camera_.azimuth);
      camera_.elevation = c.value("elevation", camera_.elevation);
      camera_.distance = c.value("distance", camera_.distance);
    }
    Changed();
  } catch (const std::exception&) {
    // A broken gui.json is ignored (and rewritten at exit).
  }
}

void LabUi::SaveConfig() const {
  if (config_dir_.empty()) return;
  nlohmann::json j;
  j["plot_window_s"] = window_s_;
  j["plot_columns"] = plot_columns_;
  j["scope_joint"] = scope_joint_;
  for (const auto& s : scopes_) {
    nlohmann::json o;
    o["autoscale"] = s.autoscale;
    o["min"] = s.fixed_min;
    o["max"] = s.fixed_max;
    for (const auto& se : s.series) o["visible"].push_back(se.visible);
    j["scopes"].push_back(o);
  }
  j["vsync"] = vsync_;
  j["fps_cap"] = fps_cap_;
  j["rtf"] = settings_.rtf;
  j["loop"] = settings_.loop_trajectory;
  j["restore_gains"] = restore_gains_;
  j["show_path"] = show_path_;
  j["show_trace"] = show_trace_;
  j["show_body_frames"] = show_frames_;
  j["show_grid"] = scene_.show_grid;
  j["last_scenario"] = last_scenario_;
  auto gains = saved_gains_;
  const auto& names = scene_info_.controller_names;
  if (controller_ >= 0 && controller_ < static_cast<int>(names.size())) {
    auto& g = gains[names[static_cast<size_t>(controller_)]];
    for (const auto& p : params_) g[p.name] = p.value;
  }
  j["gains"] = gains;
  j["camera"] = {{"azimuth", camera_.azimuth},
                 {"elevation", camera_.elevation},
                 {"distance", camera_.distance}};
  std::error_code ec;
  fs::create_directories(config_dir_, ec);
  std::ofstream f(config_dir_ + "/gui.json");
  if (f) f << j.dump(2) << "\n";
}

}  // namespace armlab::ui
