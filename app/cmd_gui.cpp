// `armlab gui [--scenario FILE] [--screenshot PNG] [--quit-after S] [--stats JSON] ...`
#include <memory>

#include "app/command.h"
#ifdef ARMLAB_GUI_APP
#include "app/gui/gui_app.h"
#endif

namespace armlab::app {
namespace {

struct GuiArgs {
  std::string scenario, screenshot, stats, dump_state, ui_map, config_dir;
  double quit_after = -1;
  bool paused = false, no_realtime = false;
  int width = 1280, height = 800;
};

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
  c->add_option("--size", args->width, "Window width (height follows 16:10)")
      ->check(CLI::Range(640, 7680));
  c->add_flag("--paused", args->paused, "Start paused");
  c->add_flag("--no-realtime", args->no_realtime, "Do not ask for SCHED_FIFO for the loop thread");
  c->callback([args] {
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
    o.realtime = !args->no_realtime;
    o.width = args->width;
    o.height = args->width * 10 / 16;
    SetExitCode(gui::RunGui(o));
#else
    throw InputError(
        "this armlab was built without the GUI (needs GLFW, OpenGL, Dear ImGui and the "
        "simulation library); run headless instead: armlab run --scenario FILE");
#endif
  });
});

}  // namespace
}  // namespace armlab::app
