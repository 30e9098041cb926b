// `armlab gui [--scenario FILE] [--screenshot PNG] [--quit-after S] [--stats JSON] ...`
// Compiled into both executables: in `armlab-gui` (ARMLAB_GUI_APP) it opens the window; in
// `armlab` it checks the options and replaces the process by `armlab-gui` (app/CMakeLists.txt).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "app/command.h"
#include "app/lab/lessons.h"
#include "app/lab/output_dir.h"
#ifdef ARMLAB_GUI_APP
#include "app/gui/gui_app.h"
#endif

namespace armlab::app {
namespace {

struct GuiArgs {
  std::string scenario, screenshot, stats, dump_state, ui_map, config_dir, record_video, lesson;
  int video_fps = 30;
  bool video_view_only = false;
  double quit_after = -1;
  bool paused = false, no_realtime = false;
  std::string size, speed;
};

// "max" (as fast as possible) or a real-time factor 0.1 .. 20 (the panel's slider range).
void ParseSpeed(const std::string& text, double* rtf, bool* max) {
  *max = text == "max";
  if (*max) return;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !(v >= 0.1 && v <= 20.0)) {
    throw InputError("gui: --speed '" + text +
                     "': expected a real-time factor 0.1 to 20 (e.g. 2) or max (as fast as "
                     "possible)");
  }
  *rtf = v;
}

// "W" (the height follows 16:10) or "WxH", 640x400 .. 7680x4320.
void ParseSize(const std::string& text, int* w, int* h) {
  int a = 0, b = 0;
  char x = 0, extra = 0;
  const int n = std::sscanf(text.c_str(), "%d%c%d%c", &a, &x, &b, &extra);
  if (n == 1) b = a * 10 / 16;
  if ((n != 1 && !(n == 3 && (x == 'x' || x == 'X'))) || a < 640 || a > 7680 || b < 400 ||
      b > 4320) {
    throw InputError("gui: --size '" + text +
                     "': expected W or WxH, 640x400 to 7680x4320 (e.g. 1024x600)");
  }
  *w = a;
  *h = b;
}

Registrar reg([](CLI::App& root) {
  auto args = std::make_shared<GuiArgs>();
  CLI::App* c =
      root.add_subcommand("gui", "Open the lab window (simulation, gains, disturbances, plots)");
  c->add_option("--scenario", args->scenario,
                "Scenario JSON (default: the last one used, "
                "else assets/scenarios/paper_spiral.json)");
  c->add_option("--screenshot", args->screenshot,
                "Write a PNG of the last frame (with --quit-after, or on File > Quit / Ctrl+Q)");
  c->add_option("--quit-after", args->quit_after, "Quit after S seconds of wall time")
      ->check(FiniteIn(1e-3, 86400.0, false));
  c->add_option("--stats", args->stats, "Write frame and pacing statistics (JSON) at exit");
  c->add_option("--dump-state", args->dump_state, "Write the simulation state (JSON) at exit");
  c->add_option("--ui-map", args->ui_map, "Write widget rectangles (JSON) for scripted tests");
  c->add_option("--config-dir", args->config_dir,
                "Settings folder (default $XDG_CONFIG_HOME/armlab or ~/.config/armlab)");
  c->add_option("--size", args->size,
                "Window size, W or WxH (default: the last session's, else 1280x800)");
  CLI::Option* speed =
      c->add_option("--speed", args->speed,
                    "Start at this real-time factor, 0.1 to 20, or max (as fast as possible; "
                    "--stats reports the factor measured)");
  c->add_option("--record-video", args->record_video,
                "Record an MP4 (H.264) of the window at a fixed rate in simulated time; with "
                "--quit-after S, quit once it holds S s of simulated time (fps x S frames)");
  c->add_option("--video-fps", args->video_fps, "Frames per simulated second (default 30)")
      ->check(CLI::Range(1, 240));
  c->add_flag("--video-view-only", args->video_view_only,
              "Record the 3D view alone (default: the whole window)");
  c->add_option("--lesson", args->lesson,
                "Run a lesson (A, then B) from the start; with --record-video, quit at its end");
  c->add_flag("--paused", args->paused, "Start paused");
  c->add_flag("--no-realtime", args->no_realtime, "Do not ask for SCHED_FIFO for the loop thread");
  c->callback([args, speed] {
    int width = 1280, height = 800;
    if (!args->size.empty()) ParseSize(args->size, &width, &height);
    double speed_rtf = -1;
    bool speed_max = false;
    if (speed->count() > 0) ParseSpeed(args->speed, &speed_rtf, &speed_max);
    // --record-video before the window: a file its folder takes (output_dir.h's check).
    if (!args->record_video.empty()) sim::OutputFile(args->record_video, "gui: --record-video");
    if (!args->lesson.empty() && !sim::FindLesson(args->lesson))
      throw InputError("gui: --lesson '" + args->lesson +
                       "': no such lesson (armlab lesson --list)");
#ifdef ARMLAB_GUI_APP
    gui::GuiOptions o;
    o.scenario = args->scenario;
    o.screenshot = args->screenshot;
    o.quit_after_s = args->quit_after;
    o.stats = args->stats;
    o.dump_state = args->dump_state;
    o.ui_map = args->ui_map;
    o.config_dir = args->config_dir;
    o.paused = args->paused;
    o.speed_rtf = speed_rtf;
    o.speed_max = speed_max;
    o.realtime = !args->no_realtime;
    o.width = width;
    o.height = height;
    o.size_given = !args->size.empty();
    o.record_video = args->record_video;
    o.video_fps = args->video_fps;
    o.video_view_only = args->video_view_only;
    o.lesson = args->lesson;
    SetExitCode(gui::RunGui(o));
#elif defined(ARMLAB_GUI_EXECUTABLE)
    ExecSibling(ARMLAB_GUI_EXECUTABLE);  // the options are checked here first, then again there
#else
    throw InputError(
        "this armlab was built without the GUI (needs GLFW, OpenGL, Dear ImGui and the "
        "simulation library); run headless instead: armlab run --scenario FILE");
#endif
  });
});

}  // namespace
}  // namespace armlab::app
