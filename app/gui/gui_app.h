// `armlab gui`: the GLFW window, Dear ImGui, the render loop and the loop thread (sim_loop.h).
#pragma once

#include <string>

namespace armlab::gui {

struct GuiOptions {
  std::string scenario;      // empty: the last one used, else assets/scenarios/paper_spiral.json
  std::string screenshot;    // PNG written at exit (with --quit-after) or at the first F12
  double quit_after_s = -1;  // wall seconds; < 0: run until the window closes
  std::string stats;         // JSON written at exit: frames, frame times, RTF, late ticks
  std::string dump_state;    // JSON written at exit: time, paused, controller, gains, ...
  std::string ui_map;        // JSON of widget rectangles (window pixels), for scripted tests
  std::string config_dir;    // empty: $XDG_CONFIG_HOME/armlab or ~/.config/armlab
  bool paused = false;       // start paused
  bool realtime = true;      // try SCHED_FIFO for the loop thread
  int width = 1280, height = 800;
  bool size_given = false;  // --size: else the last session's size (gui.json)
  // --record-video FILE: an MP4 of the window from the first frame (app/gui/video_recorder.h);
  // with quit_after_s, the window quits once the video holds quit_after_s seconds of
  // simulated time (video_fps x quit_after_s frames), not after that much wall time.
  std::string record_video;
  int video_fps = 30;
  bool video_view_only = false;  // the 3D view alone, not the whole window
  // --lesson NAME: run that lesson (A, then B) from the start, as the Lessons menu does; with
  // --record-video the window quits when the lesson ends (armlab lesson NAME --video FILE).
  std::string lesson;
};

// Runs the GUI; returns the process exit code. Throws app::InputError (exit 2) when no display
// is available or the scenario is bad.
int RunGui(const GuiOptions& options);

}  // namespace armlab::gui
