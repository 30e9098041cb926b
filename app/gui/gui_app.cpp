#include "app/gui/gui_app.h"

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <fcntl.h>
#include <imgui.h>
#include <malloc.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "app/command.h"
#include "app/gui/video_recorder.h"
#include "app/lab/scenario.h"
#include "app/loops/freq_worker.h"
#include "app/loops/link_loop.h"
#include "app/loops/sim_loop.h"
#include "app/loops/tune_worker.h"
#include "ui/gl.h"
#include "ui/lab_ui.h"
#include "ui/viewport.h"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

namespace armlab::gui {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr float kPanelBg[3] = {0.105f, 0.11f, 0.125f};

void ClearRect(int fb_h, float sx, float sy, const ImVec4& r, const ImVec4& rgb) {
  const int x0 = static_cast<int>(r.x * sx), x1 = static_cast<int>(r.z * sx);
  const int y0 = static_cast<int>(r.y * sy), y1 = static_cast<int>(r.w * sy);
  if (x1 <= x0 || y1 <= y0) return;
  glScissor(x0, fb_h - y1, x1 - x0, y1 - y0);
  glClearColor(rgb.x, rgb.y, rgb.z, 1.f);
  glClear(GL_COLOR_BUFFER_BIT);
}

std::string g_glfw_error;
ui::LabUi* g_lab = nullptr;

// Chained after ImGui's: hotkeys are queued per event, not polled per frame.
void KeyCallback(GLFWwindow* w, int key, int scancode, int action, int mods) {
  // Tab is the lab's (hide the panels) unless a text field has the keyboard: ImGui would move
  // the focus to the next field. Its release always reaches ImGui (no key left down).
  if (key == GLFW_KEY_TAB && action != GLFW_RELEASE && !ImGui::GetIO().WantTextInput) {
    if (g_lab && action == GLFW_PRESS) g_lab->QueueKey(key);
    return;
  }
  ImGui_ImplGlfw_KeyCallback(w, key, scancode, action, mods);
  // Repeats only for the single step (held Right arrow steps on).
  if (g_lab && (action == GLFW_PRESS ||
                (action == GLFW_REPEAT && (key == GLFW_KEY_RIGHT || key == GLFW_KEY_LEFT)))) {
    g_lab->QueueKey(key);
  }
  // Ctrl+Q per event too: ImGui 1.86 polls keys once a frame and misses a press and release
  // that fall between two frames.
  if (g_lab && action == GLFW_PRESS && key == GLFW_KEY_Q && (mods & GLFW_MOD_CONTROL)) {
    g_lab->requests().quit = true;
  }
}

void GlfwError(int code, const char* text) {
  g_glfw_error = std::string(text) + " (GLFW error " + std::to_string(code) + ")";
}

std::string ConfigDir(const std::string& given) {
  if (!given.empty()) return given;
  if (const char* x = std::getenv("XDG_CONFIG_HOME"); x && *x) return std::string(x) + "/armlab";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.config/armlab";
  return ".armlab";
}

// Writes `data` to `path` whole or says why not (a full disk, /dev/full, a missing folder): a
// regular file through a temporary one renamed over it, a device or FIFO directly (never
// replaced by a file; a FIFO without a reader is refused, not waited on).
bool WriteFileChecked(const std::string& path, const std::string& data, std::string* error) {
  auto fail = [&](const std::string& why) {
    *error = "cannot write " + path + ": " + why;
    return false;
  };
  struct stat st {};
  const bool exists = stat(path.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) return fail("it is a directory");
  const bool special = exists && !S_ISREG(st.st_mode);
  const std::string target = special ? path : path + ".tmp" + std::to_string(getpid());
  const int fd = special ? open(target.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC)
                         : open(target.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return fail(std::strerror(errno));
  if (special) fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? std::strerror(errno) : "nothing written";
      close(fd);
      if (!special) unlink(target.c_str());
      return fail(why);
    }
    done += static_cast<size_t>(n);
  }
  if ((!special && fsync(fd) != 0 && errno != EINVAL) || close(fd) != 0) {
    const std::string why = std::strerror(errno);
    if (!special) unlink(target.c_str());
    return fail(why);
  }
  if (!special && rename(target.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    unlink(target.c_str());
    return fail(why);
  }
  return true;
}

bool WritePng(const std::string& path, int w, int h, std::string* error) {
  std::vector<unsigned char> px(static_cast<size_t>(w) * static_cast<size_t>(h) * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, px.data());
  const size_t stride = static_cast<size_t>(w) * 3;
  std::vector<unsigned char> row(stride);
  for (int y = 0; y < h / 2; ++y) {  // GL's origin is bottom-left
    unsigned char* a = px.data() + static_cast<size_t>(y) * stride;
    unsigned char* b = px.data() + static_cast<size_t>(h - 1 - y) * stride;
    std::copy(a, a + stride, row.data());
    std::copy(b, b + stride, a);
    std::copy(row.data(), row.data() + stride, b);
  }
  std::string png;
  const int ok = stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        static_cast<std::string*>(ctx)->append(static_cast<const char*>(data),
                                               static_cast<size_t>(size));
      },
      &png, w, h, 3, px.data(), static_cast<int>(stride));
  if (!ok || png.empty()) {
    *error = "cannot write " + path + ": PNG encoding failed";
    return false;
  }
  return WriteFileChecked(path, png, error);
}

void Style(float scale) {
  ImGui::StyleColorsDark();
  ImGuiStyle& s = ImGui::GetStyle();
  // Square corners: rounded shapes cost dozens of anti-aliased triangles each on llvmpipe.
  s.WindowRounding = s.ChildRounding = s.FrameRounding = s.GrabRounding = 0.f;
  s.PopupRounding = s.ScrollbarRounding = s.TabRounding = 0.f;
  s.WindowBorderSize = 0.f;
  s.FramePadding = ImVec2(6, 3);
  s.ItemSpacing = ImVec2(6, 4);
  s.WindowPadding = ImVec2(8, 6);
  ImVec4* c = s.Colors;  // (the sizes above are at scale 1; ScaleAllSizes below)
  // The panels' background is the framebuffer's clear colour (kPanelBg), not ImGui triangles:
  // llvmpipe clears memory far faster than it blends a million textured pixels per frame.
  c[ImGuiCol_WindowBg] = ImVec4(0.f, 0.f, 0.f, 0.f);
  c[ImGuiCol_ChildBg] = ImVec4(0.f, 0.f, 0.f, 0.f);
  c[ImGuiCol_PopupBg] = ImVec4(0.09f, 0.095f, 0.11f, 0.98f);
  c[ImGuiCol_MenuBarBg] = ImVec4(0.08f, 0.085f, 0.095f, 1.f);
  c[ImGuiCol_Header] = ImVec4(0.20f, 0.25f, 0.32f, 1.f);
  c[ImGuiCol_HeaderHovered] = ImVec4(0.26f, 0.34f, 0.44f, 1.f);
  c[ImGuiCol_HeaderActive] = ImVec4(0.30f, 0.40f, 0.52f, 1.f);
  c[ImGuiCol_FrameBg] = ImVec4(0.17f, 0.18f, 0.21f, 1.f);
  c[ImGuiCol_FrameBgHovered] = ImVec4(0.22f, 0.24f, 0.28f, 1.f);
  c[ImGuiCol_FrameBgActive] = ImVec4(0.26f, 0.29f, 0.34f, 1.f);
  c[ImGuiCol_SliderGrab] = ImVec4(0.36f, 0.62f, 0.90f, 1.f);
  c[ImGuiCol_SliderGrabActive] = ImVec4(0.50f, 0.74f, 1.00f, 1.f);
  c[ImGuiCol_Button] = ImVec4(0.22f, 0.30f, 0.40f, 1.f);
  c[ImGuiCol_ButtonHovered] = ImVec4(0.28f, 0.40f, 0.55f, 1.f);
  c[ImGuiCol_ButtonActive] = ImVec4(0.34f, 0.50f, 0.70f, 1.f);
  c[ImGuiCol_PlotHistogram] = ImVec4(0.30f, 0.55f, 0.85f, 1.f);
  s.ScaleAllSizes(scale);
}

// The font rasterised at `px` pixels (DejaVu Sans, else ImGui's own) and the style's sizes
// scaled: a new atlas and a new GL texture, never a stretched one. Between frames only.
void SetUiScale(float px_base, float scale, bool rebuild_texture) {
  ImGuiIO& io = ImGui::GetIO();
  io.Fonts->Clear();
  const char* font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  if (fs::exists(font)) {
    io.Fonts->AddFontFromFileTTF(font, std::round(14.f * px_base * scale));
  } else {
    ImFontConfig cfg;
    cfg.SizePixels = std::round(13.f * px_base * scale);
    io.Fonts->AddFontDefault(&cfg);
  }
  io.Fonts->Build();
  if (rebuild_texture) {
    ImGui_ImplOpenGL3_DestroyFontsTexture();
    ImGui_ImplOpenGL3_CreateFontsTexture();
  }
  Style(px_base * scale);
}

void MeanP99(std::vector<double> v, double* mean, double* p99) {
  if (v.empty()) {
    *mean = *p99 = 0;
    return;
  }
  double s = 0;
  for (double x : v) s += x;
  *mean = s / static_cast<double>(v.size());
  std::sort(v.begin(), v.end());
  *p99 = v[std::min(v.size() - 1, static_cast<size_t>(0.99 * static_cast<double>(v.size())))];
}

// The Frequency section as drawn: the worker's view (every curve's lines), whether the Bode
// window is on screen.
nlohmann::json FrequencyJson(const ui::LabUi& lab) {
  const ui::FreqView& v = lab.freq_view();
  auto finite = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  nlohmann::json f = {{"run", v.run},
                      {"running", v.running},
                      {"progress", v.progress},
                      {"elapsed_s", v.elapsed_s},
                      {"message", v.message},
                      {"plot_shown", lab.freq_plot_shown()},
                      {"compared", v.compared},
                      {"cross_minus3db_Hz", finite(v.cross_minus3db_Hz)},
                      {"cross_0db_Hz", finite(v.cross_0db_Hz)},
                      {"lesson_title", v.lesson_title},
                      {"lesson_caption", v.lesson_caption},
                      {"lesson_run", v.lesson_run},
                      {"lesson_done", v.lesson_done},
                      {"lesson_corner_Hz", finite(v.lesson_corner_Hz)}};
  f["curves"] = nlohmann::json::array();
  for (const auto& c : v.curves) {
    f["curves"].push_back({{"label", c.label},
                           {"joint_input", c.joint_input},
                           {"cpu_s", c.cpu_s},
                           {"amplitude", c.amplitude},
                           {"status", c.status},
                           {"f_Hz", c.f_Hz},
                           {"gain", c.gain},
                           {"phase_deg", c.phase_deg},
                           {"coherence", c.coherence}});
  }
  return f;
}

// What the window shows (the last snapshot it drew and the UI's own state): for the widget
// map and the state dump, so that tests check the display, not only the simulation.
nlohmann::json DisplayJson(const ui::LabUi& lab, const ui::Snapshot& snap) {
  nlohmann::json d;
  d["t"] = snap.t;
  d["tick"] = snap.tick;
  d["paused"] = snap.paused;
  d["run_id"] = snap.run_id;
  d["tip_error_mm"] = 1e3 * (snap.p_d - snap.p).norm();
  d["rtf_measured"] = snap.rtf_measured;
  d["rtf_desired"] = snap.rtf_desired;
  d["rtf_asked"] = lab.settings().as_fast_as_possible ? 0.0 : lab.settings().rtf;
  d["cannot_keep_up"] = ui::LabUi::CannotKeepUp(snap);
  d["scope_samples"] = lab.live_samples();
  d["lesson_running"] = snap.lesson;
  d["lesson_arm"] = snap.lesson_arm;
  d["lesson_parked"] = snap.lesson_parked;
  d["runaway"] = snap.watch.data();
  d["caption"] = lab.lesson_shown();
  d["caption_text"] = lab.lesson_caption();
  d["notices"] = lab.notices();
  d["welcome"] = lab.welcome_shown();
  d["welcome_text"] = lab.welcome_text();
  d["screenshot_message"] = lab.screenshot_message();
  d["gains_note"] = lab.gains_note();
  d["gain_offer_reset_weights"] = lab.gain_offer_resets_weights();
  d["gain_set_shown"] = lab.gain_set_shown();
  const ui::RunHistory& h = lab.run_history();
  d["pinned"] = h.pinned_id();
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& r : h.runs()) {
    runs.push_back({{"id", r.id},
                    {"label", r.d.label},
                    {"duration_s", r.d.duration_s},
                    {"loop_run", r.d.loop_run},
                    {"status", r.d.status},
                    {"samples", r.trace ? r.trace->end() - r.trace->begin() : 0}});
  }
  d["runs"] = runs;
  d["runs_shown"] = lab.runs_shown();
  d["runs_held"] = lab.runs_held();
  d["runs_table"] = nlohmann::json::array();
  for (const auto& row : lab.runs_table()) d["runs_table"].push_back(row);
  auto finite_or_null = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  for (const auto& r : h.runs()) {
    nlohmann::json m = nlohmann::json::object();
    for (const auto& [k, v] : r.d.metrics) m[k] = finite_or_null(v);
    d["run_metrics"].push_back(m);
    nlohmann::json events = nlohmann::json::array();  // the Runs tab's per-event figures
    for (const auto& e : r.d.events) {
      nlohmann::json j = {{"kind", e.kind}, {"t_s", e.t}};
      for (const auto& [k, v] : e.figures) j[k] = finite_or_null(v);
      events.push_back(j);
    }
    d["run_events"].push_back(events);
  }
  // The timeline under the scopes: the loop's state ring and the moment shown.
  const ui::Timeline& tl = snap.timeline;
  d["timeline"] = {{"count", tl.count},
                   {"t_oldest", tl.t_oldest},
                   {"t_newest", tl.t_newest},
                   {"shown", tl.shown},
                   {"t_shown", tl.t_shown},
                   {"back", tl.back},
                   {"branches", tl.branches},
                   {"branch_t", tl.branch_t},
                   {"branch_error", tl.branch_error.data()}};
  d["run_bar"] = lab.run_bar_text();
  d["lateness_p99_ms"] = snap.lateness_p99_ms;
  d["tick_compute_ms"] = snap.tick_compute_ms;
  // The robot link tab: what a real-arm execute shows (the gap simulated - measured).
  const ui::LinkView& l = lab.link_view();
  nlohmann::json link;
  link["state"] = l.state;
  link["execute_phase"] = l.execute_phase;
  link["execute_source"] = l.execute_source;
  link["sim_run"] = l.sim_run;
  link["real_arm"] = l.real_arm;
  link["message"] = l.message;
  link["device"] = l.device;
  link["replies"] = l.replies;
  link["misses"] = l.misses;
  link["alarm_reason"] = l.alarm_reason;
  link["rtt_p99_ms"] = 1e3 * l.rtt_p99_s;
  link["execute_note"] = l.execute_note;
  const ui::LabUi::GhostLabel& gl = lab.ghost_label();
  link["ghost_label"] = {{"text", gl.text}, {"rect", {gl.x0, gl.y0, gl.x1, gl.y1}}};
  link["gap_ticks"] = l.gap.ticks;
  link["gap_tip_rms_mm"] = 1e3 * l.gap.tip_rms_m;
  link["gap_tip_max_mm"] = 1e3 * l.gap.tip_max_m;
  link["gap_tip_rms_same_tick_mm"] = 1e3 * l.gap.tip_rms_same_tick_m;
  for (int j = 0; j < l.gap.rms.size(); ++j) {
    link["gap_joint_rms_rad"].push_back(l.gap.rms[j]);
    link["gap_joint_max_rad"].push_back(l.gap.max[j]);
  }
  d["link"] = link;
  // The Controller tab's Tune section: the background tuning's progress as drawn.
  const ui::TuneView& tv = lab.tune_view();
  auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  d["tune"] = {{"run", tv.run},
               {"running", tv.running},
               {"done", tv.done},
               {"evaluations", tv.evaluations},
               {"budget", tv.budget},
               {"names", tv.names},
               {"best_objective", finite(tv.best_objective)},
               {"default_objective", finite(tv.default_objective)},
               {"elapsed_s", tv.elapsed_s},
               {"gains_file", tv.gains_file},
               {"message", tv.message}};
  d["frequency"] = FrequencyJson(lab);
  return d;
}

// Why the last session's scenario (from gui.json) cannot be opened, empty when it can: checked
// before anything opens it, so that a FIFO never blocks and a device is never read.
std::string CheckLastScenario(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) return std::string("cannot be opened: ") + std::strerror(errno);
  if (S_ISFIFO(st.st_mode)) return "a FIFO, not a regular file (not opened)";
  if (S_ISDIR(st.st_mode)) return "a directory, not a scenario file";
  if (!S_ISREG(st.st_mode)) return "not a regular file (a device?), not opened";
  if (st.st_size > (16 << 20)) return "over 16 MB, not a scenario file";
  try {
    sim::LoadScenario(path);
  } catch (const std::exception& e) {
    return e.what();
  }
  return {};
}

// The window's video (video_recorder.h): started from the command line or the UI's Record
// video button, fed every drawn frame, its state shown in the Scenario tab.
struct VideoControl {
  app::VideoRecorder rec;
  bool pending = false;  // start at the next frame (the 3D view's region is known then)
  std::string path;
  bool view_only = false;
  int fps = 30;
  int64_t max_frames = 0;       // > 0: the scripted recording's length (--quit-after)
  bool from_run_start = false;  // a lesson's video: from its A run's t = 0
  std::string error;            // the first failure (the exit code says it)
  std::string written;          // what the last finished recording wrote
};

void Region(const VideoControl& v, ui::LabUi& lab, int fbw, int fbh, int* x, int* y, int* w,
            int* h) {
  *x = *y = 0;
  *w = fbw;
  *h = fbh;
  if (v.view_only) lab.ViewRegion(fbw, fbh, x, y, w, h);
}

bool FinishVideo(VideoControl* v) {
  std::string error;
  const bool ok = v->rec.Finish(&error);
  const app::VideoRecorder::Stats st = v->rec.stats();
  if (!ok) {
    std::fprintf(stderr, "armlab: %s\n", error.c_str());
    if (v->error.empty()) v->error = error;
    v->written = error;
    return false;
  }
  char line[512];
  std::snprintf(line, sizeof line,
                "video %s: %lld frames at %d fps (%.2f s of simulated time), %lld repeated",
                v->rec.path().c_str(), static_cast<long long>(st.frames), v->rec.fps(),
                static_cast<double>(st.frames) / v->rec.fps(), static_cast<long long>(st.repeated));
  v->written = line;
  std::printf("armlab: %s\n", line);
  return true;
}

// After the frame is drawn: the UI's start/stop, a pending start, this frame's image.
void VideoFrame(VideoControl* v, ui::LabUi& lab, const ui::Snapshot& snap, int fbw, int fbh) {
  if (lab.requests().video_toggle) {
    if (v->rec.running()) {
      FinishVideo(v);
    } else {
      v->pending = true;
      v->path = lab.requests().video_path;
      v->view_only = lab.requests().video_view_only;
      v->max_frames = 0;
    }
  }
  int x, y, w, h;
  Region(*v, lab, fbw, fbh, &x, &y, &w, &h);
  if (v->pending) {
    v->pending = false;
    std::string error;
    if (!v->rec.Start(v->path, w, h, v->fps, v->from_run_start, &error)) {
      std::fprintf(stderr, "armlab: %s\n", error.c_str());
      if (v->error.empty()) v->error = error;
      v->written = error;
    }
  }
  if (v->rec.running())
    v->rec.OnFrame({snap.t, snap.run_id, snap.ended[0].run_id, snap.ended[0].t}, x, y, w, h,
                   v->max_frames);
  ui::VideoStatus status;
  status.recording = v->rec.running();
  const app::VideoRecorder::Stats st = v->rec.stats();
  status.frames = st.frames;
  status.repeated = st.repeated;
  status.backlog = v->rec.running() ? v->rec.backlog() : 0;
  status.seconds = st.recorded_s;
  status.message = v->written;
  lab.SetVideoStatus(status);
}

// What --record-video, --quit-after and --lesson ask of the window: the lesson started once
// the scene is there, the video started with it (or at once), and when the window quits.
class Script {
 public:
  explicit Script(const GuiOptions& opt) : opt_(opt) {
    video.fps = opt.video_fps;
    if (opt.record_video.empty()) return;
    video.pending = opt.lesson.empty();  // a lesson's video starts with the lesson's A run
    video.path = opt.record_video;
    video.view_only = opt.video_view_only;
    if (opt.quit_after_s > 0)
      video.max_frames = static_cast<int64_t>(std::llround(opt.quit_after_s * opt.video_fps));
  }
  // After a Draw with the scene known: asks for the lesson (once).
  void StartLesson(ui::LabUi& lab, std::string* output_error) {
    if (opt_.lesson.empty() || lesson_ != kNone) return;
    lesson_ = lab.StartLessonByName(opt_.lesson) ? kAsked : kEnded;
    if (lesson_ == kEnded) *output_error = "no lesson named " + opt_.lesson;
  }
  // Each frame's snapshot: the lesson running (its video starts), then ended.
  void Follow(const ui::Snapshot& snap) {
    if (lesson_ == kAsked && snap.lesson >= 0) {
      lesson_ = kRunning;
      video.pending = !opt_.record_video.empty();
      video.from_run_start = true;
    }
    if (lesson_ == kRunning && snap.lesson < 0) lesson_ = kEnded;
  }
  // A scripted recording ends with its last frame or its lesson (a safety bound in wall time:
  // a paused or finished simulation never gets there); else --quit-after is wall time.
  bool Done(double elapsed) const {
    if (!opt_.lesson.empty() && !opt_.record_video.empty())
      return lesson_ == kEnded || elapsed >= 600;
    if (video.max_frames > 0)
      return video.rec.frames_due() >= video.max_frames || !video.rec.running() ||
             elapsed >= 10 * opt_.quit_after_s + 60;
    return opt_.quit_after_s > 0 && elapsed >= opt_.quit_after_s;
  }
  // At exit: the video finished, a scripted one short of its frames said; the first error.
  void Finish(std::string* output_error) {
    if (video.rec.running()) {
      const int64_t due = video.rec.frames_due();
      FinishVideo(&video);
      if (video.max_frames > 0 && due < video.max_frames && video.error.empty()) {
        video.error = "video " + opt_.record_video + ": the simulation stopped after " +
                      std::to_string(due) + " of " + std::to_string(video.max_frames) + " frames";
        std::fprintf(stderr, "armlab: %s\n", video.error.c_str());
      }
    }
    if (!video.error.empty() && output_error->empty()) *output_error = video.error;
  }

  VideoControl video;

 private:
  enum { kNone, kAsked, kRunning, kEnded } lesson_ = kNone;
  const GuiOptions& opt_;
};

const std::string kHeadlessHint =
    "run headless instead: armlab run --scenario assets/scenarios/paper_spiral.json "
    "(or start a virtual display: xvfb-run -s '-screen 0 1280x800x24' armlab gui ...)";

// The window adapter: GLFW (the display, the window and its GL 3.3 context, the key callback and
// the keys the lab's hotkeys are), Dear ImGui's GLFW and OpenGL backends, the UI scale's font
// atlas, and the framebuffer read back into a PNG. The frame loop below talks to the window only
// through it. Constructed before the lab (a missing display is refused first); Close() at the
// end, after the GL objects of the caller are gone.
class GlfwWindow {
 public:
  GlfwWindow() {
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    if ((!display || !*display) && (!wayland || !*wayland)) {
      throw app::InputError("gui: no display (DISPLAY is not set); " + kHeadlessHint);
    }
    glfwSetErrorCallback(GlfwError);
    if (!glfwInit())
      throw app::InputError("gui: cannot open the display: " + g_glfw_error + "; " + kHeadlessHint);
  }
  ~GlfwWindow() {
    Close();
    glfwTerminate();
  }
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;

  // The lab's hotkeys as GLFW's key codes (what KeyCallback queues).
  static ui::HotKeys Keys() {
    ui::HotKeys keys;
    keys.space = GLFW_KEY_SPACE;
    keys.backspace = GLFW_KEY_BACKSPACE;
    keys.right = GLFW_KEY_RIGHT;
    keys.left = GLFW_KEY_LEFT;
    keys.f12 = GLFW_KEY_F12;
    keys.f1 = GLFW_KEY_F1;
    keys.kp_add = GLFW_KEY_KP_ADD;
    keys.kp_sub = GLFW_KEY_KP_SUBTRACT;
    keys.tab = GLFW_KEY_TAB;
    return keys;
  }

  // The window as the last session left it (gui.json) unless --size says otherwise, its GL
  // context current, vsync as the lab has it, ImGui on it (imgui.ini in config_dir) with the
  // lab's UI scale, its keys sent to `lab`.
  void Open(const GuiOptions& opt, ui::LabUi& lab, const std::string& config_dir) {
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_SCALE_TO_MONITOR, GLFW_TRUE);  // HiDPI: the window scales with the monitor
    glfwWindowHint(GLFW_ALPHA_BITS,
                   0);  // match the usual depth-24 root visual: no conversion at swap
    int saved_x = 0, saved_y = 0, saved_w = 0, saved_h = 0;
    lab.SavedWindow(&saved_x, &saved_y, &saved_w, &saved_h);
    const bool use_saved = !opt.size_given && saved_w >= 320 && saved_h >= 200;
    win_ = glfwCreateWindow(use_saved ? saved_w : opt.width, use_saved ? saved_h : opt.height,
                            "armlab - R7F arm lab", nullptr, nullptr);
    if (!win_)
      throw app::InputError("gui: cannot create an OpenGL 3.3 core window: " + g_glfw_error);
    if (use_saved) glfwSetWindowPos(win_, saved_x, saved_y);
    glfwMakeContextCurrent(win_);
    vsync_ = lab.vsync();
    glfwSwapInterval(vsync_ ? 1 : 0);

    float xscale = 1.f, yscale = 1.f;
    glfwGetWindowContentScale(win_, &xscale, &yscale);
    content_scale_ = std::max(1.f, std::max(xscale, yscale));

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ini_ = config_dir + "/imgui.ini";
    ImGui::GetIO().IniFilename = ini_.c_str();
    ui_scale_ = lab.ui_scale();
    SetUiScale(content_scale_, ui_scale_,
               false);  // the backend makes the texture at its first frame
    ImGui_ImplGlfw_InitForOpenGL(win_, true);
    g_lab = &lab;
    glfwSetKeyCallback(win_, KeyCallback);
    ImGui_ImplOpenGL3_Init("#version 330 core");
    imgui_ = true;
  }

  // ImGui's backends and context, then the window (GL objects must be gone by then).
  void Close() {
    g_lab = nullptr;
    if (imgui_) {
      ImGui_ImplOpenGL3_Shutdown();
      ImGui_ImplGlfw_Shutdown();
      ImGui::DestroyContext();
      imgui_ = false;
    }
    if (win_) glfwDestroyWindow(win_);
    win_ = nullptr;
  }

  bool ShouldClose() const { return glfwWindowShouldClose(win_); }
  // Events, then what the lab changed since the last frame: View > UI scale (a new font atlas,
  // between frames), vsync.
  void PollEvents(const ui::LabUi& lab) {
    glfwPollEvents();
    if (lab.ui_scale() != ui_scale_) {
      ui_scale_ = lab.ui_scale();
      SetUiScale(content_scale_, ui_scale_, true);
    }
  }
  void SetVsync(bool on) {
    if (on == vsync_) return;
    vsync_ = on;
    glfwSwapInterval(vsync_ ? 1 : 0);
  }
  bool vsync() const { return vsync_; }
  float content_scale() const { return content_scale_; }
  void FramebufferSize(int* w, int* h) const { glfwGetFramebufferSize(win_, w, h); }
  void Position(int* x, int* y) const { glfwGetWindowPos(win_, x, y); }
  void Size(int* w, int* h) const { glfwGetWindowSize(win_, w, h); }
  void NewFrame() {
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
  }
  void RenderImGui() { ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData()); }
  void Swap() { glfwSwapBuffers(win_); }

 private:
  GLFWwindow* win_ = nullptr;
  bool imgui_ = false, vsync_ = false;
  float content_scale_ = 1.f, ui_scale_ = 1.f;
  std::string ini_;  // ImGui keeps the pointer
};

// The scenario the window starts with. A given --scenario is used or refused as `armlab run`
// would (exit 2, the same message); only without one does the window fall back from the last
// session's to the paper's. The last session's comes from gui.json: a path that is not a
// regular scenario file (a FIFO, /dev/zero, a broken or missing file) is refused at once, said
// so, and the window starts.
std::string ChooseScenario(const GuiOptions& opt, ui::LabUi& lab) {
  std::string scenario = opt.scenario;
  const std::string paper = app::AssetPath("scenarios/paper_spiral.json");
  if (scenario.empty()) {
    scenario = lab.last_scenario();
    if (!scenario.empty()) {
      const std::string why = CheckLastScenario(scenario);
      if (!why.empty()) {
        lab.AddNotice("gui.json: last_scenario " + scenario + ": " + why + "; opened " +
                      fs::path(paper).filename().string() + " instead");
        scenario.clear();
      }
    }
    if (scenario.empty()) scenario = paper;
  }
  sim::LoadScenario(scenario);  // bad input: ScenarioError names the file and field (exit 2)
  return scenario;
}

double ProcessCpuSeconds() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

// The window's threads beside the frame loop: the simulation loop, the robot link's loop (its
// own thread at 100 Hz, mirroring the simulated arm's joints; Execute on the real arm streams
// the simulation loop's last completed run) and the background gain tuning (the Controller
// tab's Tune section, on its own copy of the scenario).
struct Workers {
  std::unique_ptr<SimLoop> loop_owner = std::make_unique<SimLoop>();  // rings of a few MB
  SimLoop& loop = *loop_owner;
  LinkLoop link{[this, snap = std::make_shared<ui::Snapshot>()](ui::LinkJoints* q) {
                  loop.CopySnapshot(snap.get());
                  if (snap->q.size() != 6) return false;  // the link drives the paper's six joints
                  *q = snap->q;
                  return true;
                },
                [this] { return loop.LastCompletedRun(); }};
  TuneWorker tune;
  FreqWorker freq;  // the Controller tab's Frequency section and the bandwidth lesson

  void Start(ui::LabUi& lab, const std::string& scenario, const GuiOptions& opt) {
    loop.SetSettings(lab.settings());  // the pacing from the first tick (--speed, gui.json)
    loop.Start(scenario, opt.paused, opt.realtime);
    link.Start();
    lab.SetLinkChannel(&link);
    tune.Start();
    lab.SetTuneChannel(&tune);
    freq.Start();
    lab.SetFreqChannel(&freq);
  }
  void Stop(ui::LabUi& lab) {
    lab.SetLinkChannel(nullptr);
    lab.SetTuneChannel(nullptr);
    lab.SetFreqChannel(nullptr);
    tune.Stop();
    freq.Stop();
    link.Stop();
    loop.Stop();
  }
};

// --ui-map: the widget rectangles and what the window shows, for scripted tests.
nlohmann::json UiMapJson(const GlfwWindow& win, const ui::LabUi& lab, const ui::Snapshot& snap,
                         int64_t frames) {
  const ImGuiIO& io = ImGui::GetIO();
  nlohmann::json m;
  int wx = 0, wy = 0;
  win.Position(&wx, &wy);
  m["window_pos"] = {wx, wy};
  m["frames"] = frames;
  m["paused"] = snap.paused;
  m["t"] = snap.t;
  m["tick"] = snap.tick;
  m["diverged"] = snap.diverged;
  m["status"] = snap.status.data();
  m["recording"] = snap.recording;
  m["link_state"] = lab.link_state();
  m["display"] = DisplayJson(lab, snap);
  for (const auto& p : lab.params()) m["params"][p.name] = {p.value, p.min, p.max};
  // What the controller runs (the snapshot's values) and the gains held for the next reset.
  m["gains_pending"] = nlohmann::json::object();
  for (size_t i = 0; i < lab.params().size() && i < static_cast<size_t>(snap.n_params); ++i) {
    m["gains_applied"][lab.params()[i].name] = snap.param_value[i];
    if (snap.param_is_pending[i]) m["gains_pending"][lab.params()[i].name] = snap.param_pending[i];
  }
  m["widgets"] = nlohmann::json::object();
  // Each widget: its rectangle, then the window it is drawn in and whether that scrolls.
  for (const auto& [name, r] : lab.widget_rects()) {
    bool scrolls = false;
    const ImVec4 c = lab.widget_clip(name, &scrolls);
    m["widgets"][name] = {r.x, r.y, r.z, r.w, c.x, c.y, c.z, c.w, scrolls};
  }
  for (const auto& [name, r] : lab.panel_rects()) m["panels"][name] = {r.x, r.y, r.z, r.w};
  for (const auto& [name, w] : lab.tab_need()) m["tab_need"][name] = w;
  m["help_rows"] = lab.help_rows();
  m["scopes"] = nlohmann::json::array();
  for (size_t i = 0; i < lab.scope_layouts().size(); ++i) {
    const ui::ScopeLayout& l = lab.scope_layouts()[i];
    auto r4 = [](const ImVec4& r) { return nlohmann::json({r.x, r.y, r.z, r.w}); };
    nlohmann::json o = {{"scope", r4(l.scope)},   {"plot", r4(l.plot)},
                        {"title", r4(l.title)},   {"legend", r4(l.legend)},
                        {"x_unit", r4(l.x_unit)}, {"legend_collapsed", l.legend_collapsed}};
    for (const auto& x : l.x_labels) o["x_labels"].push_back(r4(x));
    if (i < lab.scopes().size()) {  // what it draws: its title and the series shown
      o["name"] = lab.scopes()[i].title;
      o["series"] = nlohmann::json::array();
      for (const auto& s : lab.scopes()[i].series) {
        if (s.visible) o["series"].push_back(s.label);
      }
    }
    m["scopes"].push_back(o);
  }
  const ImVec4 v = lab.view_rect();
  m["view"] = {v.x, v.y, v.z, v.w};
  m["scope_window"] = {lab.scope_t_end() - lab.scope_window_s(), lab.scope_t_end()};
  m["display_size"] = {io.DisplaySize.x, io.DisplaySize.y};
  m["ui_scale"] = lab.ui_scale();
  m["font_px"] = ImGui::GetFontSize();
  m["panels_hidden"] = lab.panels_hidden();
  m["grabbing"] = lab.grabbing();
  m["grab_force_shown_N"] = lab.grab_force_shown_N();
  m["grab_missed"] = lab.grab_missed();
  m["grab_body"] = lab.grab_body();
  m["grab_pick_px"] = lab.grab_pick_px();
  const ui::OrbitCamera& cam = lab.camera();
  m["camera"] = {cam.target.x(), cam.target.y(), cam.target.z(),
                 cam.azimuth,    cam.elevation,  cam.distance};
  // The floor grid's height and the lowest point of each body drawn (world z, m).
  m["floor_z"] = lab.view3d().floor_z();
  m["arm_lowest_z"] = lab.view3d().ArmLowestZ();
  m["ghost_lowest_z"] = lab.view3d().GhostLowestZ();
  for (const auto& b : lab.BodiesOnScreen())
    m["bodies"].push_back({{"name", b.name}, {"index", b.index}, {"x", b.x}, {"y", b.y}});
  m["link_force_N"] = snap.f_link.norm();
  m["link_body"] = snap.link_body;
  m["tip"] = {snap.p.x(), snap.p.y(), snap.p.z()};
  int ww = 0, wh = 0;
  win.Size(&ww, &wh);
  m["window_size"] = {ww, wh};
  return m;
}

void WriteUiMap(const std::string& path, const nlohmann::json& m) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << m.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
}

// The frame loop's clock: the frame times (for --stats), the fps shown, the phases of a frame
// (build UI, draw 3D, draw UI, swap + screenshot + video) and the frame cap's pacing.
struct FrameClock {
  Clock::time_point start = Clock::now(), last = start, next_frame = start, last_map = start;
  std::vector<double> frame_ms;
  int64_t frames = 0;
  double fps = 0, fps_acc = 0;
  int fps_n = 0;
  double phase_ms[4] = {0, 0, 0, 0};

  FrameClock() { frame_ms.reserve(1 << 16); }
  double Elapsed() const { return std::chrono::duration<double>(Clock::now() - start).count(); }
  void AddPhases(const Clock::time_point (&t)[5]) {
    for (int k = 0; k < 4; ++k)
      phase_ms[k] += std::chrono::duration<double, std::milli>(t[k + 1] - t[k]).count();
  }
  // Every 250 ms after the first frames: time for a --ui-map.
  bool MapDue() {
    if (frames <= 5 || Clock::now() - last_map <= std::chrono::milliseconds(250)) return false;
    last_map = Clock::now();
    return true;
  }
  // End of a frame. Frame pacing: a cap leaves the loop thread its core (llvmpipe renders on
  // the CPU).
  void EndFrame(int fps_cap) {
    const Clock::time_point now = Clock::now();
    const double dt_ms = std::chrono::duration<double, std::milli>(now - last).count();
    last = now;
    if (frames > 0) frame_ms.push_back(dt_ms);
    ++frames;
    fps_acc += dt_ms;
    if (++fps_n >= 20) {
      fps = 1000.0 * fps_n / fps_acc;
      fps_acc = 0;
      fps_n = 0;
    }
    if (fps_cap < 240) {
      next_frame +=
          std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / fps_cap));
      if (next_frame < now - std::chrono::milliseconds(50))
        next_frame = now;  // fell behind: resync
      std::this_thread::sleep_until(next_frame);
    }
  }
};

// The framebuffer: the panels' clear colour, the plots' backgrounds, the 3D view, ImGui's draw
// data on top. Returns when the 3D view was drawn (the phase boundary).
Clock::time_point DrawFramebuffer(GlfwWindow& win, ui::LabUi& lab, ui::ViewportRenderer& renderer,
                                  int fbw, int fbh) {
  const ImGuiIO& io = ImGui::GetIO();
  glViewport(0, 0, fbw, fbh);
  glClearColor(kPanelBg[0], kPanelBg[1], kPanelBg[2], 1.f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  {
    const float sx = io.DisplayFramebufferScale.x, sy = io.DisplayFramebufferScale.y;
    const ImVec4 bg = ImGui::ColorConvertU32ToFloat4(ui::kScopeBackground);
    glEnable(GL_SCISSOR_TEST);
    for (const ImVec4& r : lab.plot_backgrounds()) ClearRect(fbh, sx, sy, r, bg);
    glDisable(GL_SCISSOR_TEST);
  }
  int vx, vy, vw, vh;
  lab.ViewRegion(fbw, fbh, &vx, &vy, &vw, &vh);
  renderer.Render(lab.scene(), lab.camera(), vx, vy, vw, vh);
  const Clock::time_point t_3d = Clock::now();
  glViewport(0, 0, fbw, fbh);
  win.RenderImGui();
  return t_3d;
}

// What the frame loop leaves for the exit: the last snapshot drawn, the video, the first output
// file not written, whether --screenshot was.
struct FrameResult {
  ui::Snapshot snap;
  bool screenshot_written = false;
  std::string output_error;  // the first output file (screenshot, stats, state dump) not written
};

// F12 / the screenshot button's PNG (the window says where it went), then at the last frame
// --screenshot's.
void Screenshots(const GuiOptions& opt, ui::LabUi& lab, bool last_frame, int fbw, int fbh,
                 std::string* pending_shot, FrameResult* r) {
  if (lab.requests().screenshot) *pending_shot = lab.requests().screenshot_path;
  if (!pending_shot->empty()) {
    std::string error;
    std::error_code ec;
    const bool ok = WritePng(*pending_shot, fbw, fbh, &error);
    const std::string where = ok ? fs::absolute(*pending_shot, ec).string() : error;
    if (!ok) std::fprintf(stderr, "armlab: %s\n", error.c_str());
    lab.ScreenshotDone(ok, where);
    pending_shot->clear();
  }
  if (last_frame && !opt.screenshot.empty()) {
    r->screenshot_written = WritePng(opt.screenshot, fbw, fbh, &r->output_error);
    if (!r->screenshot_written) std::fprintf(stderr, "armlab: %s\n", r->output_error.c_str());
  }
}

// The frame loop: the loop thread's scene, samples and snapshot into the lab, the UI built, its
// commands posted, the frame drawn, the script followed, the video fed, the screenshots, the
// swap, the --ui-map; until the window closes, the lab quits or the script is done.
void RunFrames(const GuiOptions& opt, GlfwWindow& win, ui::LabUi& lab,
               ui::ViewportRenderer& renderer, SimLoop& loop, Script& script, FrameClock& clock,
               FrameResult* r) {
  ui::SceneInfo scene;
  uint64_t scene_version = 0;
  ui::PlotSample sample;
  std::string pending_shot;
  bool quit = false;
  ui::Snapshot& snap = r->snap;
  while (!quit && !win.ShouldClose()) {
    win.PollEvents(lab);
    if (loop.CopyScene(&scene_version, &scene)) {
      lab.OnScene(scene);
      if (scene.model) renderer.SetWorld(scene.model->gravity, lab.view3d().floor_z());
    }
    while (loop.PopSample(&sample)) lab.PushSample(sample);
    loop.CopySnapshot(&snap);

    int fbw = 0, fbh = 0;
    win.FramebufferSize(&fbw, &fbh);
    ui::FrameInfo fi;
    fi.fps = clock.fps;
    fi.frame_ms = clock.fps > 0 ? 1000.0 / clock.fps : 0.0;
    fi.fb_width = fbw;
    fi.fb_height = fbh;
    fi.content_scale = win.content_scale();

    Clock::time_point t[5];
    t[0] = Clock::now();
    win.NewFrame();
    lab.Draw(snap, fi);
    if (scene_version > 0) script.StartLesson(lab, &r->output_error);  // after Draw: posted
    if (ImGui::GetIO().KeyCtrl && ImGui::IsKeyPressed(GLFW_KEY_Q, false))
      lab.requests().quit = true;
    ImGui::Render();

    if (lab.TakeSettingsChanged()) loop.SetSettings(lab.settings());
    for (const auto& c : lab.commands()) loop.Post(c);
    win.SetVsync(lab.vsync());

    t[1] = Clock::now();
    t[2] = DrawFramebuffer(win, lab, renderer, fbw, fbh);
    t[3] = Clock::now();

    script.Follow(snap);
    VideoFrame(&script.video, lab, snap, fbw, fbh);
    const bool time_up = script.Done(clock.Elapsed());
    Screenshots(opt, lab, time_up || lab.requests().quit, fbw, fbh, &pending_shot, r);
    win.Swap();
    t[4] = Clock::now();
    clock.AddPhases(t);

    if (!opt.ui_map.empty() && clock.MapDue())
      WriteUiMap(opt.ui_map, UiMapJson(win, lab, snap, clock.frames));
    clock.EndFrame(lab.fps_cap());
    if (time_up || lab.requests().quit) quit = true;
  }
}

// --stats: frames and frame times, the loop's pacing and lateness, the CPU per frame, the video.
nlohmann::json StatsJson(const GuiOptions& opt, const GlfwWindow& win, const ui::LabUi& lab,
                         const LoopStats& st, const FrameClock& clock, double wall,
                         double startup_cpu_s, const VideoControl& video) {
  const ImGuiIO& io = ImGui::GetIO();
  const int64_t frames = clock.frames;
  double mean = 0, p99 = 0;
  MeanP99(clock.frame_ms, &mean, &p99);
  nlohmann::json j;
  j["frames"] = frames;
  j["wall_time_s"] = wall;
  j["fps"] = wall > 0 ? static_cast<double>(frames) / wall : 0.0;
  j["frame_time_mean_ms"] = mean;
  j["frame_time_p99_ms"] = p99;
  j["rtf_desired"] = st.rtf_desired;
  j["rtf_measured"] = st.rtf_measured;
  j["rtf_measured_paced"] = st.rtf_measured_paced;
  j["rtf_measured_fast"] = st.rtf_measured_fast;
  j["ticks"] = st.ticks;
  j["late_ticks"] = st.late_ticks;
  j["resyncs"] = st.resyncs;
  j["loop_reset_max_ms"] = st.loop_reset_max_ms;
  j["tick_lateness_p50_ms"] = st.lateness_p50_ms;
  j["tick_lateness_p99_ms"] = st.lateness_p99_ms;
  j["tick_lateness_max_ms"] = st.lateness_max_ms;
  j["tick_compute_mean_ms"] = st.compute_mean_ms;
  j["tick_compute_p99_ms"] = st.compute_p99_ms;
  j["sim_time_paced_s"] = st.sim_time_run_s;
  j["sim_time_fast_s"] = st.sim_time_fast_s;
  j["loop_scheduler"] = st.scheduler;
  j["plot_samples_dropped"] = st.plot_samples_dropped;
  j["plot_ticks_per_bucket_max"] = st.plot_ticks_per_bucket_max;
  const double nf = std::max<double>(1.0, static_cast<double>(frames));
  j["frame_phases_mean_ms"] = {{"build_ui", clock.phase_ms[0] / nf},
                               {"draw_3d", clock.phase_ms[1] / nf},
                               {"draw_ui", clock.phase_ms[2] / nf},
                               {"swap", clock.phase_ms[3] / nf}};
  // CPU per frame, whatever else runs on the machine: the process's CPU time (render
  // thread, llvmpipe's threads, Xlib) less the loop thread's, over the frames drawn.
  const double cpu_all = ProcessCpuSeconds();
  j["cpu_process_s"] = cpu_all;
  j["cpu_loop_thread_s"] = st.cpu_time_s;
  j["render_cpu_ms_per_frame"] = 1000.0 * (cpu_all - st.cpu_time_s - startup_cpu_s) / nf;
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3) j["machine_load_1min"] = load[0];
  j["vsync"] = win.vsync();
  j["frame_cap_fps"] = lab.fps_cap();
  j["gl_renderer"] = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  j["framebuffer"] = {io.DisplaySize.x * io.DisplayFramebufferScale.x,
                      io.DisplaySize.y * io.DisplayFramebufferScale.y};
  j["content_scale"] = win.content_scale();
  if (!opt.record_video.empty()) {
    const app::VideoRecorder::Stats vs = video.rec.stats();
    j["video"] = {{"path", opt.record_video},    {"fps", opt.video_fps},
                  {"frames", vs.frames},         {"repeated", vs.repeated},
                  {"read_backs", vs.read_backs}, {"recorded_sim_s", vs.recorded_s},
                  {"ok", video.error.empty()}};
  }
  return j;
}

// An output file asked for (--stats, --dump-state), or the first such error kept.
void WriteOutput(const std::string& path, const std::string& text, std::string* output_error) {
  std::string error;
  if (!WriteFileChecked(path, text, &error)) {
    std::fprintf(stderr, "armlab: %s\n", error.c_str());
    if (output_error->empty()) *output_error = error;
  }
}

}  // namespace

int RunGui(const GuiOptions& opt) {
  // Keep freed memory in the heap: the GL driver reallocates its large streaming buffers every
  // frame, and returning them to the kernel costs page faults at every frame.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  GlfwWindow win;  // no display: exit 2 before anything else
  const std::string config_dir = ConfigDir(opt.config_dir);
  std::error_code ec;
  fs::create_directories(config_dir, ec);

  ui::LabUi lab(GlfwWindow::Keys(), config_dir, app::AssetPath("scenarios"));
  lab.LoadConfig();
  if (opt.speed_max || opt.speed_rtf > 0)
    lab.SetPacing(opt.speed_rtf > 0 ? opt.speed_rtf : lab.settings().rtf, opt.speed_max);
  const std::string scenario = ChooseScenario(opt, lab);
  for (const std::string& n : lab.notices()) std::fprintf(stderr, "armlab gui: %s\n", n.c_str());

  win.Open(opt, lab, config_dir);
  auto renderer = std::make_unique<ui::ViewportRenderer>();
  if (!renderer->Init())
    throw app::RunFailure(std::string("gui: shader error: ") + renderer->error());
  Workers workers;
  workers.Start(lab, scenario, opt);
  const double startup_cpu_s = ProcessCpuSeconds();  // window, fonts, shaders

  FrameClock clock;
  FrameResult r;
  Script script(opt);
  RunFrames(opt, win, lab, *renderer, workers.loop, script, clock, &r);
  const double wall = clock.Elapsed();
  script.Finish(&r.output_error);
  {
    int wx = 0, wy = 0, ww = 0, wh = 0;
    win.Position(&wx, &wy);
    win.Size(&ww, &wh);
    lab.SetWindow(wx, wy, ww, wh);
  }
  workers.Stop(lab);
  std::string save_error;
  const bool settings_saved = lab.SaveConfig(&save_error);
  if (!settings_saved) std::fprintf(stderr, "armlab gui: %s\n", save_error.c_str());

  if (!opt.stats.empty()) {
    const nlohmann::json j =
        StatsJson(opt, win, lab, workers.loop.Stats(), clock, wall, startup_cpu_s, script.video);
    WriteOutput(opt.stats, j.dump(2) + "\n", &r.output_error);
  }
  if (!opt.dump_state.empty()) {
    nlohmann::json j = nlohmann::json::parse(workers.loop.StateJson(), nullptr, false);
    if (!j.is_object()) j = nlohmann::json::object();
    j["display"] = DisplayJson(lab, r.snap);
    WriteOutput(opt.dump_state,
                j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                &r.output_error);
  }

  renderer.reset();  // GL objects go while the context is current
  win.Close();
  if (!opt.screenshot.empty() && !r.screenshot_written) {
    std::fprintf(stderr, "armlab: no screenshot written to %s\n", opt.screenshot.c_str());
    return 1;
  }
  // Every file asked for was written, or the exit code says it was not (the message named it).
  if (!r.output_error.empty() || !settings_saved) return 1;
  return 0;
}

}  // namespace armlab::gui
