// The real `armlab gui` binary in a real window under Xvfb, driven through the X input path
// with xdotool (mouse clicks, a slider drag, keys), checked in the state it writes at exit
// (--dump-state), in its statistics (--stats) and in its screenshots (pixel statistics).
#include "window_fixture.h"

namespace {

// `--speed max` starts as fast as possible: the loop runs faster than real time and --stats
// reports the factor it measured (the comparison with the headless run's factor is a benchmark,
// scripts/bench_fast_forward.sh); a bad --speed is refused (exit 2) naming the flag.
TEST_F(GuiWindow, SpeedMaxRunsFasterThanRealTimeAndStatsReportTheFactor) {
  const pid_t bad = Launch({"--scenario", kSpiral, "--speed", "fast", "--quit-after", "5"});
  ASSERT_GT(bad, 0);
  EXPECT_EQ(Wait(bad, 30), 2);
  EXPECT_NE(ReadFile(P("app.log")).find("--speed 'fast'"), std::string::npos)
      << ReadFile(P("app.log"));
  const pid_t low = Launch({"--scenario", kSpiral, "--speed", "0.01", "--quit-after", "5"});
  ASSERT_GT(low, 0);
  EXPECT_EQ(Wait(low, 30), 2);

  const pid_t pid = Launch(
      {"--scenario", kSpiral, "--speed", "max", "--quit-after", "6", "--stats", P("s.json")});
  ASSERT_GT(pid, 0);
  ASSERT_EQ(Wait(pid, 90), 0);
  const json st = ReadJson(P("s.json"));
  ASSERT_TRUE(st.is_object());
  std::cout << "stats: " << st.dump() << "\n";
  EXPECT_EQ(st["rtf_desired"].get<double>(), 0.0);  // as fast as possible
  EXPECT_GT(st["rtf_measured"].get<double>(), 1.0);
  EXPECT_EQ(st["rtf_measured"].get<double>(), st["rtf_measured_fast"].get<double>());
  EXPECT_GT(st["sim_time_fast_s"].get<double>(), 1.0);
  EXPECT_GE(st["plot_ticks_per_bucket_max"].get<int>(), 1);
}

// The scripted run of the issue: the arm tracks the spiral, the plots are live, the stats and
// the screenshot are written. Thresholds on speed are checked only when ARMLAB_UI_PERF=1 (the
// CI machine is shared); the figures are printed either way.
TEST_F(GuiWindow, SpiralScreenshotAndStats) {
  const pid_t pid = Launch({"--scenario", kSpiral, "--quit-after", "8", "--stats", P("s.json"),
                            "--screenshot", P("s.png"), "--dump-state", P("d.json")});
  ASSERT_GT(pid, 0);
  ASSERT_EQ(Wait(pid, 90), 0);
  const json st = ReadJson(P("s.json"));
  ASSERT_TRUE(st.is_object());
  std::cout << "stats: " << st.dump() << "\n";
  EXPECT_GT(st["frames"].get<int>(), 30);
  EXPECT_GT(st["ticks"].get<int>(), 1000);
  EXPECT_GT(st["rtf_measured"].get<double>(), 0.0);
  if (const char* perf = std::getenv("ARMLAB_UI_PERF"); perf && std::string(perf) == "1") {
    EXPECT_GE(st["fps"].get<double>(), 60.0);
    EXPECT_GE(st["rtf_measured"].get<double>(), 0.99);
    EXPECT_LE(st["tick_lateness_p99_ms"].get<double>(), 1.0);
  }
  const json d = ReadJson(P("d.json"));
  ASSERT_TRUE(d.is_object());
  EXPECT_FALSE(d["diverged"].get<bool>()) << d.dump();
  EXPECT_EQ(d["scenario"].get<std::string>(), kSpiral);
  // The spiral is tracked: sub-centimetre RMS error since the last (loop) reset.
  EXPECT_LT(d["metrics"]["rms_x"].get<double>(), 0.01);
  EXPECT_LT(d["metrics"]["rms_y"].get<double>(), 0.01);
  EXPECT_LT(d["metrics"]["rms_z"].get<double>(), 0.01);

  Image img;
  ASSERT_TRUE(img.Load(P("s.png")));
  EXPECT_EQ(img.w, 1280);
  EXPECT_EQ(img.h, 800);
  double sd = 0;
  int colourful = 0;
  img.Stats(0, 0, img.w, img.h, &sd, &colourful);
  EXPECT_GT(sd, 10.0) << "the screenshot looks blank";
  // The 3D view (right of the controls, above the plots): the arm is drawn (its shaded links
  // vary in brightness), and the plots (bottom right) carry coloured traces.
  double sd_view = 0, sd_plots = 0;
  int col_view = 0, col_plots = 0;
  img.Stats(420, 60, 1260, 420, &sd_view, &col_view);
  img.Stats(420, 470, 1270, 790, &sd_plots, &col_plots);
  EXPECT_GT(sd_view, 8.0) << "3D view looks empty";
  EXPECT_GT(col_plots, 800) << "no coloured plot traces";
}

// Gains by kind through real input: the observer switch is a checkbox; one click turns it off
// and the loop applies exactly 0 (the map's params are the values the loop acknowledged).
TEST_F(GuiWindow, NdoCheckboxAppliesTheSwitch) {
  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "10", "--ui-map",
                                 P("map.json"), "--dump-state", P("d.json")},
                                &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["tab:controller"]);
  Sleep(0.6);
  m = ReadJson(P("map.json"));
  ASSERT_TRUE(m["widgets"].contains("param:ndo_on")) << m.dump();
  ASSERT_TRUE(m["widgets"].contains("group:observer")) << m.dump();
  ASSERT_EQ(m["params"]["ndo_on"][0].get<double>(), 1.0) << m.dump();
  Click(m["widgets"]["param:ndo_on"]);
  json after;
  for (int i = 0; i < 30; ++i) {
    Sleep(0.1);
    after = ReadJson(P("map.json"));
    if (after.is_object() && after["params"]["ndo_on"][0].get<double>() == 0.0) break;
  }
  EXPECT_EQ(after["params"]["ndo_on"][0].get<double>(), 0.0) << after.dump();
  ASSERT_EQ(Wait(pid, 40), 0);
  const json d = ReadJson(P("d.json"));
  ASSERT_TRUE(d.is_object());
  EXPECT_EQ(d["gains"]["ndo_on"].get<double>(), 0.0) << d.dump();
  EXPECT_EQ(d["gain_set"].get<std::string>(), "default");
}

// Mouse and keyboard through X: step force button, a gain slider drag, Space (pause), Right
// (single steps), F12 (screenshot); the effects are read back from the state dump.
TEST_F(GuiWindow, InputDrivesTheSimulation) {
  const pid_t pid = Launch({"--scenario", kSpiral, "--quit-after", "16", "--ui-map", P("map.json"),
                            "--dump-state", P("d.json")});
  ASSERT_GT(pid, 0);
  json m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  const std::string win = Win();
  ASSERT_FALSE(win.empty());
  x_->Sh("xdotool windowfocus " + win + " 2>/dev/null");

  // 0. The Scenario tab: start recording the CSV log (written into the app's working folder).
  ASSERT_TRUE(m["widgets"].contains("tab:scenario"));
  Click(m["widgets"]["tab:scenario"]);
  Sleep(0.6);
  m = ReadJson(P("map.json"));
  ASSERT_TRUE(m["widgets"].contains("record")) << m.dump();
  Click(m["widgets"]["record"]);
  Sleep(0.4);

  // 1. The Disturbances tab, then its step-force button.
  ASSERT_TRUE(m["widgets"].contains("tab:disturbances"));
  Click(m["widgets"]["tab:disturbances"]);
  Sleep(0.6);
  m = ReadJson(P("map.json"));
  ASSERT_TRUE(m["widgets"].contains("force_step")) << m.dump();
  Click(m["widgets"]["force_step"]);

  // 2. Back to the Controller tab: drag the lambda slider from its left end to 80 % of its
  //    width.
  Click(m["widgets"]["tab:controller"]);
  Sleep(0.6);
  m = ReadJson(P("map.json"));
  const auto& params = m["params"];
  const std::string gain = params.contains("lambda") ? "lambda" : params.begin().key();
  const double g0 = params[gain][0], gmin = params[gain][1], gmax = params[gain][2];
  ASSERT_TRUE(m["widgets"].contains("param:" + gain)) << m.dump();
  const json r = m["widgets"]["param:" + gain];
  const int y = static_cast<int>((r[1].get<double>() + r[3].get<double>()) / 2);
  const int xa = static_cast<int>(r[0].get<double>()) + 3;
  const int xb =
      static_cast<int>(r[0].get<double>() + 0.8 * (r[2].get<double>() - r[0].get<double>()));
  x_->Sh("xdotool mousemove " + std::to_string(xa) + " " + std::to_string(y));
  Sleep(0.15);
  x_->Sh("xdotool mousedown 1");
  Sleep(0.15);
  for (int k = 1; k <= 5; ++k) {
    x_->Sh("xdotool mousemove " + std::to_string(xa + (xb - xa) * k / 5) + " " + std::to_string(y));
    Sleep(0.08);
  }
  x_->Sh("xdotool mouseup 1");
  Sleep(0.3);
  // A jump past 2x while running asks first (issue 21): "apply now" ramps it in.
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("gains_apply_now"); });
  ASSERT_TRUE(m["widgets"].contains("gains_apply_now")) << "no choice offered: " << m.dump();
  Click(m["widgets"]["gains_apply_now"]);

  // 3. Space pauses (the pointer rests over the 3D view so no widget takes the key).
  x_->Sh("xdotool mousemove 800 200");
  Sleep(0.1);
  ASSERT_EQ(x_->Sh("xdotool key space"), 0);
  Sleep(0.8);
  const json paused = ReadJson(P("map.json"));
  ASSERT_TRUE(paused["paused"].get<bool>()) << paused.dump();
  const int64_t tick_paused = paused["tick"].get<int64_t>();
  // 4. Three single steps.
  for (int k = 0; k < 3; ++k) {
    x_->Sh("xdotool key Right");
    Sleep(0.25);
  }
  // 5. F12 writes a screenshot into the working directory of the app.
  x_->Sh("xdotool key F12");
  Sleep(0.8);
  const int code = Wait(pid, 40);
  ASSERT_EQ(code, 0);
  const json d = ReadJson(P("d.json"));
  ASSERT_TRUE(d.is_object());
  std::cout << "state: " << d.dump() << "\n";
  EXPECT_EQ(d["force_steps"].get<int>(), 1);
  EXPECT_GT(d["max_force_N"].get<double>(), 1.0);
  EXPECT_TRUE(d["paused"].get<bool>());
  EXPECT_EQ(d["tick"].get<int64_t>(), tick_paused + 3);
  const double g1 = d["gains"][gain].get<double>();
  EXPECT_GT(std::fabs(g1 - g0), 0.05 * (gmax - gmin))
      << gain << " did not move: " << g0 << " -> " << g1;

  // The recording: the headless log's columns (armlab run writes the same header), rows at
  // the control rate, and the step force in the f_ext columns.
  std::string csv, png;
  for (const auto& e : fs::directory_iterator(dir_)) {
    if (e.path().extension() == ".csv") csv = e.path().string();
    if (e.path().extension() == ".png") png = e.path().string();
  }
  ASSERT_FALSE(csv.empty()) << "no CSV recorded";
  const pid_t run =
      Spawn({ARMLAB_EXE, "run", "--scenario", kSpiral, "--out", P("run"), "--no-plots", "--quiet"},
            {}, P("run.log"));
  ASSERT_EQ(Wait(run, 120), 0) << ReadFile(P("run.log"));
  std::ifstream a(csv), b(P("run") + "/log.csv");
  std::string ha, hb, line;
  std::getline(a, ha);
  std::getline(b, hb);
  EXPECT_EQ(ha, hb);
  EXPECT_EQ(ha.rfind("time", 0), 0u);
  int rows = 0;
  double fmax = 0, t_prev = -1, t_first = -1;
  bool monotonic = true;
  std::vector<std::string> names;
  {
    std::stringstream hs(ha);
    for (std::string n; std::getline(hs, n, ',');) names.push_back(n);
  }
  const size_t fx =
      static_cast<size_t>(std::find(names.begin(), names.end(), "f_ext_x_N") - names.begin());
  while (std::getline(a, line)) {
    std::stringstream ls(line);
    std::vector<double> v;
    for (std::string c; std::getline(ls, c, ',');) v.push_back(std::atof(c.c_str()));
    if (v.size() != names.size()) continue;
    ++rows;
    if (t_first < 0) t_first = v[0];
    if (t_prev >= 0 && v[0] < t_prev && v[0] > 0.01) monotonic = false;  // loop resets go to 0
    t_prev = v[0];
    if (fx + 2 < v.size())
      fmax =
          std::max(fmax, std::sqrt(v[fx] * v[fx] + v[fx + 1] * v[fx + 1] + v[fx + 2] * v[fx + 2]));
  }
  EXPECT_GT(rows, 1000);
  EXPECT_TRUE(monotonic);
  EXPECT_LT(fx, names.size()) << "no f_ext_x_N column";
  EXPECT_GT(fmax, 1.0);

  // Gains persist: the new lambda is in gui.json for the next run.
  const json cfg = ReadJson(P("config") + "/gui.json");
  ASSERT_TRUE(cfg.is_object());
  EXPECT_DOUBLE_EQ(cfg["gains"][d["controller"].get<std::string>()][gain].get<double>(), g1);
  EXPECT_TRUE(fs::exists(P("config") + "/imgui.ini"));

  // The F12 screenshot.
  ASSERT_FALSE(png.empty()) << "F12 wrote no screenshot";
  Image shot;
  ASSERT_TRUE(shot.Load(png));
  double sd = 0;
  int colourful = 0;
  shot.Stats(0, 0, shot.w, shot.h, &sd, &colourful);
  EXPECT_GT(sd, 10.0);
}

// A diverging run pauses and says why; Reset recovers. The force magnitude is typed with
// Ctrl+click into its slider, the force is held with the mouse until the torque bound trips.
TEST_F(GuiWindow, DivergencePausesAndResetRecovers) {
  // The paper's spiral without its own force step and with a 15 N m torque bound; the
  // controller's clamp at the URDF's 10 N m effort off, or no command could ever pass 15.
  json sc = json::parse(ReadFile(kSpiral));
  sc["urdf"] = std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf";
  sc["disturbances"].erase("ee_force_step");
  sc["divergence"]["max_torque_Nm"] = 15.0;
  sc["controller"]["gains"]["effort_limit"] = 0;
  sc.erase("expect");
  {
    std::ofstream f(P("bounded.json"));
    f << sc.dump(2);
  }
  const pid_t pid = Launch({"--scenario", P("bounded.json"), "--quit-after", "14", "--ui-map",
                            P("map.json"), "--dump-state", P("d.json")});
  ASSERT_GT(pid, 0);
  json m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  const std::string win = Win();
  x_->Sh("xdotool windowfocus " + win + " 2>/dev/null");
  Click(m["widgets"]["tab:disturbances"]);
  Sleep(0.6);
  m = ReadJson(P("map.json"));
  ASSERT_TRUE(m["widgets"].contains("force_magnitude")) << m.dump();
  // Ctrl+click the magnitude slider, type 200 N, Enter.
  TypeInto(m["widgets"]["force_magnitude"], "200");
  // Hold the force button down until the run diverges (or 3 s).
  const json h = m["widgets"]["force_hold"];
  x_->Sh("xdotool mousemove " +
         std::to_string(static_cast<int>((h[0].get<double>() + h[2].get<double>()) / 2)) + " " +
         std::to_string(static_cast<int>((h[1].get<double>() + h[3].get<double>()) / 2)));
  Sleep(0.15);
  x_->Sh("xdotool mousedown 1");
  json after;
  for (int i = 0; i < 30; ++i) {
    Sleep(0.1);
    after = ReadJson(P("map.json"));
    if (after.is_object() && after["diverged"].get<bool>()) break;
  }
  x_->Sh("xdotool mouseup 1");
  ASSERT_TRUE(after["diverged"].get<bool>()) << after.dump();
  EXPECT_TRUE(after["paused"].get<bool>());
  EXPECT_NE(after["status"].get<std::string>(), "");
  std::cout << "divergence message: " << after["status"].get<std::string>() << "\n";
  // Backspace: reset; the run goes on without the force.
  x_->Sh("xdotool mousemove 800 200");
  Sleep(0.1);
  x_->Sh("xdotool key BackSpace");
  Sleep(1.5);
  const json again = ReadJson(P("map.json"));
  EXPECT_FALSE(again["diverged"].get<bool>()) << again.dump();
  EXPECT_FALSE(again["paused"].get<bool>());
  EXPECT_GT(again["t"].get<double>(), 0.3);
  // The robot link tab: connect to the emulated robot (device "emu" by default).
  Click(m["widgets"]["tab:link"]);
  Sleep(0.6);
  m = ReadJson(P("map.json"));
  ASSERT_TRUE(m["widgets"].contains("link_connect")) << m.dump();
  Click(m["widgets"]["link_connect"]);
  json linked;
  for (int i = 0; i < 40; ++i) {
    Sleep(0.1);
    linked = ReadJson(P("map.json"));
    if (linked.is_object() && linked["link_state"].get<std::string>() != "disconnected") break;
  }
  EXPECT_EQ(linked["link_state"].get<std::string>(), "connected") << linked.dump();
  ASSERT_EQ(Wait(pid, 40), 0);
  const json d = ReadJson(P("d.json"));
  EXPECT_FALSE(d["diverged"].get<bool>()) << d.dump();
}

// Issue 9 item 5 through real keys: Space pauses (the measured RTF then stays as it was),
// Backspace while paused shows the initial state at once: t = 0, the arm on the path (tip error
// of the spiral's start, 0), empty scopes, and the run before is kept in the history.
TEST_F(GuiWindow, ResetWhilePausedShowsTheInitialState) {
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "30", "--ui-map",
                                 P("map.json"), "--dump-state", P("d.json")})));
  const pid_t pid = app_;
  json m = WaitFor(20, [](const json& j) { return j["display"]["t"].get<double>() > 1.5; });
  ASSERT_GT(m["display"]["t"].get<double>(), 1.5) << m.dump();
  Key("space");
  m = WaitFor(5, [](const json& j) { return j["display"]["paused"].get<bool>(); });
  ASSERT_TRUE(m["display"]["paused"].get<bool>()) << m.dump();
  Sleep(0.6);  // a map written after the pause took effect
  const json paused = ReadJson(P("map.json"));
  const double t_paused = paused["display"]["t"].get<double>();
  const double rtf_paused = paused["display"]["rtf_measured"].get<double>();
  EXPECT_GT(t_paused, 1.5);
  EXPECT_GT(paused["display"]["scope_samples"].get<int>(), 1000) << paused.dump();
  EXPECT_GT(rtf_paused, 0.0);
  Sleep(1.2);
  const json later = ReadJson(P("map.json"));
  EXPECT_EQ(later["display"]["t"].get<double>(), t_paused);
  EXPECT_EQ(later["display"]["rtf_measured"].get<double>(), rtf_paused) << "RTF moves while paused";

  Key("BackSpace");
  m = WaitFor(3, [](const json& j) { return j["display"]["t"].get<double>() == 0.0; });
  const json& d0 = m["display"];
  std::cout << "after the reset: " << d0.dump() << "\n";
  EXPECT_EQ(d0["t"].get<double>(), 0.0) << m.dump();
  EXPECT_EQ(d0["tick"].get<int>(), 0);
  EXPECT_TRUE(d0["paused"].get<bool>());
  EXPECT_EQ(d0["scope_samples"].get<int>(), 0);
  EXPECT_LT(d0["tip_error_mm"].get<double>(), 0.01);  // drawn at q0 on the path, not at q = 0
  ASSERT_EQ(d0["runs"].size(), 1u);
  EXPECT_NEAR(d0["runs"][0]["duration_s"].get<double>(), t_paused, 0.05);
  EXPECT_GT(d0["runs"][0]["samples"].get<int>(), 1000);

  json d;
  ASSERT_NO_FATAL_FAILURE(Quit(pid, &d));
  EXPECT_EQ(d["time_s"].get<double>(), 0.0);
  EXPECT_EQ(d["tick"].get<int>(), 0);
  EXPECT_TRUE(d["paused"].get<bool>());
  EXPECT_EQ(d["display"]["t"].get<double>(), 0.0) << d.dump();
  EXPECT_EQ(d["display"]["scope_samples"].get<int>(), 0);
  EXPECT_EQ(d["display"]["runs"].size(), 1u);
}

// Issue 9 item 2: a reset keeps the run in the Runs tab; pinning it (a click on its "pin")
// draws its traces as pale ghosts under the live ones. Two screenshots: F12 before the pin,
// the exit screenshot after the pin and one more reset (the live run short, the ghost longer).
TEST_F(GuiWindow, RunHistoryKeepsARunAndPinDrawsGhosts) {
  ASSERT_NO_FATAL_FAILURE(
      (Open({"--scenario", kSpiral, "--quit-after", "45", "--ui-map", P("map.json"), "--screenshot",
             P("s.png"), "--dump-state", P("d.json")})));
  const pid_t pid = app_;
  json m = WaitFor(20, [](const json& j) { return j["display"]["t"].get<double>() > 3.0; });
  ASSERT_GT(m["display"]["t"].get<double>(), 3.0) << m.dump();
  Key("BackSpace");  // while running: a new run, the old one kept
  m = WaitFor(5, [](const json& j) { return j["display"]["runs"].size() == 1; });
  ASSERT_EQ(m["display"]["runs"].size(), 1u) << m.dump();
  EXPECT_GT(m["display"]["runs"][0]["duration_s"].get<double>(), 3.0);
  EXPECT_FALSE(m["display"]["paused"].get<bool>());
  Click(m["widgets"]["tab:runs"]);
  m = WaitFor(5, [](const json& j) {
    return j["widgets"].contains("pin:1") && j["display"]["t"].get<double>() > 2.0;
  });
  ASSERT_TRUE(m["widgets"].contains("pin:1")) << m.dump();
  Key("F12");  // the scopes before the pin
  Sleep(1.0);
  Click(m["widgets"]["pin:1"]);
  // The pin is applied in one frame, its Unpin button drawn (and mapped) from the next.
  m = WaitFor(5, [](const json& j) {
    return j["display"]["pinned"].get<int>() == 1 && j["widgets"].contains("unpin");
  });
  ASSERT_EQ(m["display"]["pinned"].get<int>(), 1) << m.dump();
  EXPECT_TRUE(m["widgets"].contains("unpin"));
  // A new run: the live traces start again at t = 0, run 1's ghosts show past them.
  Key("BackSpace");
  m = WaitFor(5, [](const json& j) {
    return j["display"]["runs"].size() == 2 && j["display"]["t"].get<double>() > 1.0;
  });
  ASSERT_EQ(m["display"]["runs"].size(), 2u) << m.dump();
  EXPECT_EQ(m["display"]["pinned"].get<int>(), 1) << "the pin stays across a reset";
  json d;
  ASSERT_NO_FATAL_FAILURE(Quit(pid, &d));
  EXPECT_EQ(d["display"]["pinned"].get<int>(), 1) << d.dump();

  std::string before;
  for (const auto& e : fs::directory_iterator(dir_)) {
    if (e.path().extension() == ".png" && e.path().filename() != "s.png") before = e.path();
  }
  ASSERT_FALSE(before.empty()) << "F12 wrote no screenshot";
  Image a, b;
  ASSERT_TRUE(a.Load(before));
  ASSERT_TRUE(b.Load(P("s.png")));
  int live_a = 0, ghost_a = 0, live_b = 0, ghost_b = 0;
  CartesianTraces(a, m, &live_a, &ghost_a);
  CartesianTraces(b, m, &live_b, &ghost_b);
  std::cout << "Cartesian error scope pixels: before the pin live " << live_a << " ghost "
            << ghost_a << "; pinned live " << live_b << " ghost " << ghost_b << "\n";
  EXPECT_GT(live_a, 150);
  EXPECT_GT(live_b, 150);
  EXPECT_LT(ghost_a, 40) << "ghost-coloured pixels before any pin";
  EXPECT_GT(ghost_b, 120) << "the pinned run's ghosts are not drawn";
}

// Issue 9 item 3: Lessons > (a) runs the observer-on arm, then the observer-off arm; A is
// pinned when B starts, so the Cartesian error scope shows A's ghosts and B's live traces, and
// the caption names the lesson.
TEST_F(GuiWindow, LessonOverlaysBothArmsWithItsCaption) {
  json m;
  ASSERT_NO_FATAL_FAILURE(
      (Open({"--scenario", kSpiral, "--quit-after", "80", "--ui-map", P("map.json"), "--screenshot",
             P("s.png"), "--dump-state", P("d.json")},
            &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["menu:lessons"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("lesson:ndo"); });
  ASSERT_TRUE(m["widgets"].contains("lesson:ndo")) << m.dump();
  Click(m["widgets"]["lesson:ndo"]);
  m = WaitFor(5, [](const json& j) { return j["display"]["lesson_running"].get<int>() == 0; });
  ASSERT_EQ(m["display"]["lesson_running"].get<int>(), 0) << m.dump();
  EXPECT_EQ(m["display"]["caption"].get<std::string>(), "(a) The disturbance observer on and off");
  EXPECT_TRUE(m["widgets"].contains("caption"));
  // B half way (A takes the scenario's 8 s; the loop may run slower than real time here).
  m = WaitFor(60, [](const json& j) {
    return j["display"]["lesson_arm"].get<int>() == 1 && j["display"]["t"].get<double>() > 5.0;
  });
  const json& disp = m["display"];
  ASSERT_EQ(disp["lesson_arm"].get<int>(), 1) << m.dump();
  ASSERT_GE(disp["runs"].size(), 2u);
  const json& a = disp["runs"][disp["runs"].size() - 1];
  EXPECT_EQ(a["label"].get<std::string>(), "lesson ndo A: observer on");
  EXPECT_NEAR(a["duration_s"].get<double>(), 8.0, 0.01);
  EXPECT_EQ(disp["pinned"].get<int>(), a["id"].get<int>());
  x_->Sh("xdotool mousemove 800 200");
  Sleep(0.3);
  json d;
  ASSERT_NO_FATAL_FAILURE(Quit(pid, &d));
  EXPECT_EQ(d["gains"]["ndo_on"].get<double>(), 0.0) << "B runs without the observer";
  EXPECT_EQ(d["display"]["caption"].get<std::string>(), "(a) The disturbance observer on and off");

  Image img;
  ASSERT_TRUE(img.Load(P("s.png")));
  int live = 0, ghost = 0;
  CartesianTraces(img, m, &live, &ghost);
  std::cout << "Cartesian error scope pixels: B live " << live << ", A ghost " << ghost << "\n";
  EXPECT_GT(live, 150) << "B's traces are not drawn";
  // A's error is small against the scope's range (the start transient, 0.6 mm): 244 ghost
  // pixels measured while rbf_ndo's e-modification leaked on the wrist's |r|, 88-91 since (A
  // tracks to 2.0e-5 m RMS x, and B, 5.5e-5 m, now draws over more of A near the zero line).
  EXPECT_GT(ghost, 50) << "A's ghosts are not drawn";
  // The caption box: bright text on its dark box.
  double sd = 0;
  int colourful = 0;
  const json& c = m["widgets"]["caption"];
  img.Stats(static_cast<int>(c[0].get<double>()), static_cast<int>(c[1].get<double>()),
            static_cast<int>(c[2].get<double>()), static_cast<int>(c[3].get<double>()), &sd,
            &colourful);
  EXPECT_GT(sd, 20.0) << "no caption text";
}

// Issue 11, sim then the robot, in the window: the real arm's spiral runs to its end, the Robot
// link tab connects to the emulated robot, Execute streams the joints that run followed (no D-H
// mapping), and the tab overlays simulated and measured joints and tip and shows the gap.
// A window 1024 px tall: at 800 the tab's messages push the tip scope below its fold, and the
// screenshot's pixel count then measured how much of it was scrolled into sight.
class GuiWindowTall : public GuiWindow {
 protected:
  std::string Screen() const override { return "1280x1024x24"; }
};

TEST_F(GuiWindowTall, RealArmExecuteShowsTheGapSimulatedMeasured) {
  const std::string scenario =
      std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/real_arm_spiral.json";
  const pid_t pid =
      Launch({"--scenario", scenario, "--size", "1280x1024", "--quit-after", "120", "--ui-map",
              P("map.json"), "--screenshot", P("s.png"), "--dump-state", P("d.json")});
  ASSERT_GT(pid, 0);
  json m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Click(m["widgets"]["tab:link"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("link_connect"); });
  ASSERT_TRUE(m["widgets"].contains("link_connect")) << m.dump();
  Click(m["widgets"]["link_connect"]);
  // Connected; a host stall right after the connect trips the watchdog (the link holds,
  // safely): clear the alarm as a user would (at most three times).
  for (int attempt = 0; attempt < 3; ++attempt) {
    m = WaitFor(20, [](const json& j) {
      return (j["link_state"] == "connected" && j["widgets"].contains("link_mode:execute")) ||
             (j["link_state"] == "alarm" && j["widgets"].contains("link_clear_alarm"));
    });
    if (m["link_state"] != "alarm") break;
    std::cout << "alarm after connect (attempt " << attempt << "): " << m["display"]["link"].dump()
              << "\n";
    Click(m["widgets"]["link_clear_alarm"]);
  }
  ASSERT_EQ(m["link_state"], "connected") << m.dump();
  Click(m["widgets"]["link_mode:execute"]);
  Click(m["widgets"]["link_servo"]);
  // The simulated run (8 s at real time) reaches its end: the tab names it as the source. On a
  // loaded host the link's watchdog may stop it safely (no reply within 2 periods): then, as a
  // user would, clear the alarm, servo on and execute again (at most three attempts).
  bool done = false;
  for (int attempt = 0; attempt < 3 && !done; ++attempt) {
    m = WaitFor(60, [](const json& j) {
      return (j["link_state"] == "enabled" && j["display"]["link"]["sim_run"] != "" &&
              j["widgets"].contains("link_execute")) ||
             j["link_state"] == "alarm";
    });
    if (m["link_state"] == "enabled") {
      ASSERT_NE(m["display"]["link"]["sim_run"], "") << m.dump();
      Click(m["widgets"]["link_execute"]);
      m = WaitFor(60, [](const json& j) {
        return j["display"]["link"]["execute_phase"] == "done" || j["link_state"] == "alarm";
      });
      done = m["display"]["link"]["execute_phase"] == "done" && m["link_state"] != "alarm";
    }
    if (done) break;
    std::cout << "attempt " << attempt << ": " << m["display"]["link"].dump() << "\n";
    ASSERT_EQ(m["link_state"], "alarm") << m.dump();
    Click(m["widgets"]["link_clear_alarm"]);
    m = WaitFor(10, [](const json& j) { return j["link_state"] == "connected"; });
    ASSERT_EQ(m["link_state"], "connected") << m.dump();
    Click(m["widgets"]["link_servo"]);
  }
  const json& l = m["display"]["link"];
  ASSERT_EQ(l["execute_phase"], "done") << m.dump();
  std::cout << "link tab: " << l.dump() << "\n";
  EXPECT_TRUE(l["real_arm"].get<bool>());
  EXPECT_NE(l["execute_source"].get<std::string>().find("no D-H mapping"), std::string::npos);
  EXPECT_GT(l["gap_ticks"].get<int>(), 300);
  EXPECT_GT(l["gap_tip_rms_mm"].get<double>(), 0.0);
  EXPECT_LT(l["gap_tip_rms_mm"].get<double>(), 1.0);
  EXPECT_GE(l["gap_tip_max_mm"].get<double>(), l["gap_tip_rms_mm"].get<double>());
  ASSERT_EQ(l["gap_joint_rms_rad"].size(), 7u);
  ASSERT_TRUE(m["widgets"].contains("link_gap")) << m.dump();
  ASSERT_TRUE(m["widgets"].contains("link_scope_joint")) << m.dump();
  ASSERT_TRUE(m["widgets"].contains("link_scope_tip")) << m.dump();
  // Both scopes wholly in sight (inside the tab's clip) for the screenshot's pixel counts.
  for (const char* scope : {"link_scope_joint", "link_scope_tip"}) {
    const json& r = m["widgets"][scope];
    ASSERT_LE(r[3].get<double>(), r[7].get<double>()) << scope << " below the tab's fold";
    ASSERT_GE(r[1].get<double>(), r[5].get<double>()) << scope << " above the tab's top";
  }
  const json shown = m;
  const std::string shot = Screenshot();
  ASSERT_FALSE(shot.empty()) << "F12 wrote no screenshot";
  json d;
  ASSERT_NO_FATAL_FAILURE(Quit(pid, &d));
  EXPECT_EQ(d["display"]["link"]["gap_ticks"], l["gap_ticks"]) << d.dump();
  // The screenshot: both scopes draw the simulated (blue / pale) and measured (orange) traces.
  Image img;
  ASSERT_TRUE(img.Load(shot));
  const std::array<int, 3> measured = {255, 170, 60}, simulated = {90, 180, 255};
  const json& joint_rect = shown["widgets"]["link_scope_joint"];
  EXPECT_GT(img.Trace(joint_rect, kScopeBg, measured), 50);
  EXPECT_GT(img.Trace(joint_rect, kScopeBg, simulated), 20);
  int tip = 0;
  for (const auto& c : kAxis) tip += img.Trace(shown["widgets"]["link_scope_tip"], kScopeBg, c);
  EXPECT_GT(tip, 100);
}

// Issue 9 item 6, through real input: Ctrl + right-drag on the forearm pulls it with a spring
// towards the cursor ray. While held the tip leaves the path, the recorded CSV has the pull in
// its f_ext_link columns on the forearm's body, a magenta arrow is drawn; the release ends it.
TEST_F(GuiWindow, CtrlRightDragPullsTheForearm) {
  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "40", "--ui-map",
                                 P("map.json"), "--dump-state", P("d.json")},
                                &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["tab:scenario"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("record"); });
  Click(m["widgets"]["record"]);
  m = WaitFor(5, [](const json& j) { return j["recording"].get<bool>(); });
  ASSERT_TRUE(m["recording"].get<bool>()) << m.dump();
  Sleep(1.0);  // a second of the undisturbed run in the log
  Key("F12");  // the view before the pull
  Sleep(0.8);
  // The forearm where it is drawn now (the arm moves: a map of the last 250 ms).
  m = ReadJson(P("map.json"));
  int forearm = -1, x = 0, y = 0;
  for (const auto& b : m["bodies"]) {
    if (b["name"] == "link4") {  // r7f_arm.urdf: link4 is the forearm (elbow to wrist)
      forearm = b["index"].get<int>();
      x = static_cast<int>(b["x"].get<double>());
      y = static_cast<int>(b["y"].get<double>());
    }
  }
  ASSERT_GE(forearm, 0) << m.dump();
  x_->Sh("xdotool mousemove " + std::to_string(x) + " " + std::to_string(y) + " sleep 0.05");
  x_->Sh("xdotool keydown ctrl mousedown 3");
  Sleep(0.3);
  for (int k = 1; k <= 8; ++k) {  // 120 px down and to the left, the forearm held
    x_->Sh("xdotool mousemove " + std::to_string(x - 5 * k) + " " + std::to_string(y + 15 * k));
    Sleep(0.08);
  }
  const json held =
      WaitFor(5, [](const json& j) { return j["link_body"].get<int>() >= 0 && j["grabbing"]; });
  x_->Sh("xdotool keyup ctrl");
  Sleep(0.8);
  x_->Sh("xdotool key F12");  // the arrow (the button is still down)
  Sleep(0.8);
  x_->Sh("xdotool mouseup 3");
  const json released = WaitFor(5, [](const json& j) { return j["link_body"].get<int>() < 0; });
  std::cout << "while held: link_body " << held["link_body"] << " force " << held["link_force_N"]
            << " N; after the release: " << released["link_body"] << "\n";
  ASSERT_EQ(held["link_body"].get<int>(), forearm) << held.dump();
  EXPECT_GT(held["link_force_N"].get<double>(), 1.0);
  EXPECT_FALSE(released["grabbing"].get<bool>());
  EXPECT_EQ(released["link_body"].get<int>(), -1);
  Sleep(0.5);
  x_->Sh("xdotool mousemove 800 200 key ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);

  std::string csv;
  std::vector<std::string> pngs;
  for (const auto& e : fs::directory_iterator(dir_)) {
    if (e.path().extension() == ".csv") csv = e.path().string();
    if (e.path().extension() == ".png") pngs.push_back(e.path().string());
  }
  ASSERT_FALSE(csv.empty()) << "no CSV recorded";
  Csv log;
  ASSERT_TRUE(log.Load(csv));
  const int fx = log.Col("f_ext_link_x_N"), body = log.Col("ext_link_body"), ex = log.Col("e_x_m");
  const int rho = log.Col("rho_4_Nm"), lumped = log.Col("rho_lumped_4_Nm");
  ASSERT_GE(fx, 0) << "no f_ext_link columns";
  ASSERT_GE(body, 0);
  ASSERT_GE(ex, 0);
  ASSERT_GE(rho, 0);
  ASSERT_GE(lumped, 0);
  int pulled = 0, first = -1, last = -1;
  double f_max = 0, e_before = 0, e_pull = 0;
  for (size_t i = 0; i < log.rows.size(); ++i) {
    const auto& r = log.rows[i];
    const double f = std::sqrt(r[fx] * r[fx] + r[fx + 1] * r[fx + 1] + r[fx + 2] * r[fx + 2]);
    const double e = std::sqrt(r[ex] * r[ex] + r[ex + 1] * r[ex + 1] + r[ex + 2] * r[ex + 2]);
    if (f > 0) {
      ++pulled;
      if (first < 0) first = static_cast<int>(i);
      last = static_cast<int>(i);
      f_max = std::max(f_max, f);
      e_pull = std::max(e_pull, e);
      EXPECT_EQ(r[body], forearm) << "row " << i;
    } else if (first < 0 && r[0] > 0.5) {
      e_before = std::max(e_before, e);  // after the start transient, before the pull
    }
  }
  std::cout << "pull: " << pulled << " ticks, max " << f_max << " N; tip error max "
            << 1e3 * e_before << " mm before, " << 1e3 * e_pull << " mm while pulled\n";
  EXPECT_GT(pulled, 300) << "the pull is not in the log";
  EXPECT_GT(f_max, 1.0);
  EXPECT_GT(e_pull, 1e-3) << "the tip did not move";
  EXPECT_GT(e_pull, 5 * e_before);
  ASSERT_GT(last + 10, 0);
  ASSERT_LT(static_cast<size_t>(last) + 10, log.rows.size()) << "released before the end";
  EXPECT_EQ(log.rows[static_cast<size_t>(last) + 10][body], -1.0) << "not released";
  EXPECT_EQ(log.rows[static_cast<size_t>(last) + 10][fx], 0.0);

  // The arrow: magenta pixels in the 3D view only while the link is held.
  ASSERT_EQ(pngs.size(), 2u);
  std::sort(pngs.begin(), pngs.end());
  auto magenta = [&](const std::string& path) {
    Image img;
    EXPECT_TRUE(img.Load(path));
    const json& v = held["view"];
    int n = 0;
    for (int yy = static_cast<int>(v[1].get<double>()); yy < static_cast<int>(v[3].get<double>());
         ++yy) {
      for (int xx = static_cast<int>(v[0].get<double>()); xx < img.w; ++xx) {
        const unsigned char* p = &img.rgb[(static_cast<size_t>(yy) * static_cast<size_t>(img.w) +
                                           static_cast<size_t>(xx)) *
                                          3];
        if (p[0] > 110 && p[2] > 100 && p[0] > 1.6 * p[1] && p[2] > 1.5 * p[1]) ++n;
      }
    }
    return n;
  };
  const int before = magenta(pngs[0]), during = magenta(pngs[1]);
  std::cout << "magenta arrow pixels: before " << before << ", while pulled " << during << "\n";
  EXPECT_LT(before, 20);
  EXPECT_GT(during, 60) << "no arrow drawn";
}

// Tab hides the panels (the 3D view fills the window) and shows them again.
TEST_F(GuiWindow, TabHidesAndShowsThePanels) {
  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "30", "--ui-map",
                                 P("map.json"), "--screenshot", P("s.png")},
                                &m)));
  const pid_t pid = app_;
  EXPECT_GT(m["view"][0].get<double>(), 100.0) << "the controls are left of the view";
  Key("Tab");
  m = WaitFor(5, [](const json& j) { return j["panels_hidden"].get<bool>(); });
  ASSERT_TRUE(m["panels_hidden"].get<bool>()) << m.dump();
  EXPECT_EQ(m["view"], json({0.0, 0.0, 1280.0, 800.0}));
  EXPECT_TRUE(m["widgets"].empty()) << m["widgets"].dump();
  EXPECT_FALSE(m.contains("panels")) << m["panels"].dump();
  Key("F12");
  Sleep(0.8);
  Key("Tab");
  m = WaitFor(5, [](const json& j) { return !j["panels_hidden"].get<bool>(); });
  ASSERT_FALSE(m["panels_hidden"].get<bool>());
  EXPECT_TRUE(m["widgets"].contains("tab:controller"));
  EXPECT_GT(m["view"][0].get<double>(), 100.0);
  Sleep(0.5);
  x_->Sh("xdotool key ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
  // Hidden: where the controls were, the 3D view's background (40, 42, 47) and the floor,
  // not the panels' (27, 28, 32); shown again (the exit screenshot): the panels.
  std::string hidden;
  for (const auto& e : fs::directory_iterator(dir_)) {
    if (e.path().extension() == ".png" && e.path().filename() != "s.png") hidden = e.path();
  }
  ASSERT_FALSE(hidden.empty());
  Image a, b;
  ASSERT_TRUE(a.Load(hidden));
  ASSERT_TRUE(b.Load(P("s.png")));
  auto panel_bg = [](const Image& img) {
    int n = 0;
    for (int y = 300; y < 700; ++y) {
      for (int x = 0; x < 250; ++x) {
        const unsigned char* p = &img.rgb[(static_cast<size_t>(y) * static_cast<size_t>(img.w) +
                                           static_cast<size_t>(x)) *
                                          3];
        if (std::abs(p[0] - 27) <= 2 && std::abs(p[1] - 28) <= 2 && std::abs(p[2] - 32) <= 2) ++n;
      }
    }
    return n;
  };
  const int n_hidden = panel_bg(a), n_shown = panel_bg(b);
  std::cout << "panel-background pixels left: hidden " << n_hidden << ", shown " << n_shown << "\n";
  EXPECT_LT(n_hidden, 2000);
  EXPECT_GT(n_shown, 20000);
}

// View > UI scale 2.0 (typed into its slider) at 1024x600: the font is rasterised at twice its
// size (28 px), every widget of every tab stays inside the window and its panel, the 3D view
// keeps a share of the window, and the scale is kept in gui.json.
TEST_F(GuiWindow, UiScaleTwoAt1024x600ClipsNoWidget) {
  const pid_t pid = Launch({"--scenario", kSpiral, "--size", "1024x600", "--quit-after", "60",
                            "--ui-map", P("map.json"), "--screenshot", P("s.png")});
  ASSERT_GT(pid, 0);
  json m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  ASSERT_EQ(m["window_size"], json({1024, 600}));
  EXPECT_EQ(m["font_px"].get<double>(), 14.0);
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Click(m["widgets"]["menu:view"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("ui_scale"); });
  ASSERT_TRUE(m["widgets"].contains("ui_scale")) << m.dump();
  TypeInto(m["widgets"]["ui_scale"], "2");
  m = WaitFor(5, [](const json& j) { return j["ui_scale"].get<double>() == 2.0; });
  ASSERT_EQ(m["ui_scale"].get<double>(), 2.0) << m.dump();
  x_->Sh("xdotool keydown Escape sleep 0.15 keyup Escape");
  m = WaitFor(5, [](const json& j) {
    return j["font_px"].get<double>() == 28.0 && !j["widgets"].contains("ui_scale");
  });
  EXPECT_EQ(m["font_px"].get<double>(), 28.0) << "the font is not rasterised at 2x";
  // Every tab, and the parts around them.
  for (const char* tab : {"tab:controller", "tab:disturbances", "tab:scenario", "tab:runs",
                          "tab:link", "tab:metrics"}) {
    ASSERT_TRUE(m["widgets"].contains(tab)) << tab << " " << m.dump();
    Click(m["widgets"][tab]);
    Sleep(0.8);
    m = ReadJson(P("map.json"));
    const std::vector<std::string> bad = ClippedWidgets(m);
    std::string list;
    for (const auto& b : bad) list += "\n  " + b;
    EXPECT_TRUE(bad.empty()) << tab << ": cut off:" << list;
    std::cout << tab << ": " << m["widgets"].size() << " widgets inside their panels\n";
  }
  EXPECT_TRUE(m["widgets"].contains("menu:status"));
  const json& v = m["view"];
  const double view_h = v[3].get<double>() - v[1].get<double>();
  const double view_w = v[2].get<double>() - v[0].get<double>();
  std::cout << "3D view at 2x: " << view_w << " x " << view_h << " px\n";
  EXPECT_GT(view_h, 0.2 * 600);
  EXPECT_GT(view_w, 0.3 * 1024);
  x_->Sh("xdotool mousemove 800 200 key ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
  const json cfg = ReadJson(P("config") + "/gui.json");
  EXPECT_EQ(cfg["ui_scale"].get<double>(), 2.0) << cfg.dump();
  Image img;
  ASSERT_TRUE(img.Load(P("s.png")));
  EXPECT_EQ(img.w, 1024);
  EXPECT_EQ(img.h, 600);
}

// The window's size and position persist: moved and resized in one session (1100x700 at
// 40, 30), the next one opens the same.
TEST_F(GuiWindow, WindowSizeAndPositionPersistAcrossARestart) {
  pid_t pid = Launch({"--scenario", kSpiral, "--size", "1100x700", "--quit-after", "20", "--ui-map",
                      P("map.json")});
  ASSERT_GT(pid, 0);
  json m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  EXPECT_EQ(m["window_size"], json({1100, 700}));
  ASSERT_EQ(x_->Sh("xdotool windowmove " + Win() + " 40 30"), 0);
  m = WaitFor(5, [](const json& j) { return j["window_pos"] == json({40, 30}); });
  EXPECT_EQ(m["window_pos"], json({40, 30})) << m.dump();
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Key("ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
  const json cfg = ReadJson(P("config") + "/gui.json");
  ASSERT_TRUE(cfg.is_object());
  EXPECT_EQ(cfg["window"], json({40, 30, 1100, 700})) << cfg.dump();
  fs::remove(P("map.json"));
  pid = Launch({"--scenario", kSpiral, "--quit-after", "20", "--ui-map", P("map.json")});
  ASSERT_GT(pid, 0);
  m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  std::cout << "restarted: size " << m["window_size"] << " at " << m["window_pos"] << "\n";
  EXPECT_EQ(m["window_size"], json({1100, 700}));
  EXPECT_EQ(m["window_pos"], json({40, 30}));
  EXPECT_EQ(m["display_size"], json({1100.0, 700.0}));
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Key("ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

// Issue 13: `armlab tune` headless on a short run with a tiny budget, then its gains.json loaded
// through the Controller tab (its path typed, Load gains clicked): every gain the controller
// runs (the map's acknowledged values, the state dump's) is the file's value.
TEST_F(GuiWindow, TuneOutputLoadsIntoTheController) {
  const pid_t tune = Spawn({ARMLAB_EXE, "tune", "--scenario", kSpiral, "--set", "duration_s=0.5",
                            "--params", "lambda,kv,ndo_c", "--budget", "4", "--out", P("tune")},
                           {}, P("tune.log"));
  ASSERT_GT(tune, 0);
  ASSERT_EQ(Wait(tune, 120), 0) << ReadFile(P("tune.log"));
  const std::string file = P("tune") + "/gains.json";
  const json tuned = ReadJson(file);
  ASSERT_TRUE(tuned.is_object() && tuned.contains("gains")) << ReadFile(file);

  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "60", "--ui-map",
                                 P("map.json"), "--dump-state", P("d.json")},
                                &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["tab:controller"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("load_gains"); });
  ASSERT_TRUE(m["widgets"].contains("gains_path")) << m.dump();
  // The tuned file differs from what the controller runs before the load (else nothing shows).
  int differ = 0;
  for (const auto& [name, value] : tuned["gains"].items()) {
    ASSERT_TRUE(m["params"].contains(name)) << name;
    differ += m["params"][name][0].get<double>() != value.get<double>();
  }
  ASSERT_GT(differ, 0) << "the tuned gains equal the defaults: " << tuned.dump();
  LoadGains(m, file);
  // Mid-run a gain set asks: apply now (ramped) or at the next reset.
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("gains_apply_now"); });
  Click(m["widgets"]["gains_apply_now"]);
  ExpectControllerRuns(tuned, pid);
  std::cout << "loaded " << tuned["gains"].size() << " gains of " << file << " (lambda "
            << tuned["gains"]["lambda"] << ", kv " << tuned["gains"]["kv"] << ", ndo_c "
            << tuned["gains"]["ndo_c"] << ")\n";
}

// Issue 13: the Controller tab's Tune section runs a small tuning in the background: progress
// (evaluations done / budget) advances while the frames and the simulation go on, the best gains
// land in the settings folder as a gain set the chooser lists, and Apply loads them.
TEST_F(GuiWindow, BackgroundTuningKeepsTheLoopRunning) {
  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "150", "--ui-map",
                                 P("map.json"), "--dump-state", P("d.json")},
                                &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["tab:controller"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("tune_header"); });
  ASSERT_TRUE(m["widgets"].contains("tune_header")) << m.dump();
  Click(m["widgets"]["tune_header"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("tune_start"); });
  ASSERT_TRUE(m["widgets"].contains("tune_budget")) << m.dump();
  // The gains to tune: open their list, untick kv (lambda, kv and ndo_c are ticked at first),
  // close it again.
  Click(m["widgets"]["tune_gains"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("tune_gain:kv"); });
  ASSERT_TRUE(m["widgets"].contains("tune_gain:kv")) << m.dump();
  Sleep(0.5);  // a map of a later frame: a table lays its columns out on its first frame
  m = ReadJson(P("map.json"));
  EXPECT_TRUE(m["widgets"].contains("tune_gain:eps_n")) << m.dump();
  EXPECT_FALSE(m["widgets"].contains("tune_gain:ndo_on")) << "a switch is not a tunable gain";
  Click(m["widgets"]["tune_gain:kv"]);
  Click(m["widgets"]["tune_gains"]);
  m = WaitFor(5, [](const json& j) { return !j["widgets"].contains("tune_gain:kv"); });
  // The budget: a few evaluations (typed into the field at its left end).
  const json& b = m["widgets"]["tune_budget"];
  const int budget = 6;
  x_->Sh("xdotool mousemove " + std::to_string(static_cast<int>(b[0].get<double>()) + 12) + " " +
         std::to_string(static_cast<int>((b[1].get<double>() + b[3].get<double>()) / 2)));
  Sleep(0.15);
  x_->Sh("xdotool click 1");  // the number field selects all on a click
  Sleep(0.2);
  x_->Sh("xdotool type " + std::to_string(budget));
  x_->Sh("xdotool key Return");
  Sleep(0.3);
  // For comparison (printed): frames and simulated time over 3 s before the tuning starts.
  const json before0 = ReadJson(P("map.json"));
  const auto tb0 = std::chrono::steady_clock::now();
  Sleep(3.0);
  const json before1 = ReadJson(P("map.json"));
  const double tb = std::chrono::duration<double>(std::chrono::steady_clock::now() - tb0).count();
  if (before0.is_object() && before1.is_object()) {
    const double sim_b = before1["display"]["run_id"] == before0["display"]["run_id"]
                             ? before1["t"].get<double>() - before0["t"].get<double>()
                             : NAN;
    std::cout << "before tuning: "
              << (before1["frames"].get<int>() - before0["frames"].get<int>()) / tb << " fps, "
              << sim_b / tb << " x real time\n";
  }
  Click(m["widgets"]["tune_start"]);
  m = WaitFor(10, [](const json& j) { return j["display"]["tune"]["running"].get<bool>(); });
  ASSERT_TRUE(m["display"]["tune"]["running"].get<bool>()) << m.dump();
  EXPECT_EQ(m["display"]["tune"]["budget"].get<int>(), budget) << m["display"]["tune"].dump();
  EXPECT_EQ(m["display"]["tune"]["names"], json({"lambda", "ndo_c"}));
  const json start_gains = m["params"];  // what the controller runs: the tuning starts there
  // While it runs: the progress, the frames and the simulation time, every map (~4 per second).
  std::vector<json> seen;
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    const json j = ReadJson(P("map.json"));
    if (j.is_object() && j.contains("display")) {
      if (!j["display"]["tune"]["running"].get<bool>()) {
        m = j;
        break;
      }
      if (seen.empty() || j["frames"] != seen.back()["frames"]) seen.push_back(j);
    }
    ASSERT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 120)
        << "the tuning did not end: " << j.dump();
    Sleep(0.1);
  }
  ASSERT_GE(seen.size(), 2u) << "the tuning ended before two maps were written while it ran";
  std::vector<int> evals;
  double sim_s = 0;  // simulated seconds while tuning (the spiral loops: a new run restarts t)
  for (size_t i = 0; i < seen.size(); ++i) {
    const json& d = seen[i]["display"];
    evals.push_back(d["tune"]["evaluations"].get<int>());
    if (i == 0) continue;
    const json& p = seen[i - 1]["display"];
    sim_s += d["run_id"] == p["run_id"] ? d["t"].get<double>() - p["t"].get<double>()
                                        : d["t"].get<double>();
  }
  const double wall = seen.back()["display"]["tune"]["elapsed_s"].get<double>() -
                      seen.front()["display"]["tune"]["elapsed_s"].get<double>();
  const int frames = seen.back()["frames"].get<int>() - seen.front()["frames"].get<int>();
  std::cout << "while tuning: " << seen.size() << " maps over " << wall << " s, " << frames
            << " frames (" << frames / std::max(wall, 1e-9) << " fps), " << sim_s
            << " s simulated (" << sim_s / std::max(wall, 1e-9) << " x real time); evaluations";
  for (int e : evals) std::cout << " " << e;
  std::cout << "\n";
  EXPECT_TRUE(std::is_sorted(evals.begin(), evals.end()));
  EXPECT_LT(evals.front(), evals.back()) << "no progress shown while tuning";
  EXPECT_GT(frames, 0);
  EXPECT_GT(wall, 0.0);
  EXPECT_GT(sim_s, 0.0) << "the simulation stood still while tuning";
  // Done: the gain set in the settings folder, the best gains the panel showed.
  const json& tv = m["display"]["tune"];
  ASSERT_TRUE(tv["done"].get<bool>()) << tv.dump();
  EXPECT_LE(tv["evaluations"].get<int>(), budget);
  EXPECT_LE(tv["best_objective"].get<double>(), tv["default_objective"].get<double>());
  const std::string file = P("config") + "/gains_tuned_rbf_ndo.json";
  EXPECT_EQ(tv["gains_file"].get<std::string>(), file);
  const json tuned = ReadJson(file);
  ASSERT_TRUE(tuned.is_object() && tuned.contains("gains")) << ReadFile(file);
  EXPECT_EQ(tuned["tuned"]["objective"].get<double>(), tv["best_objective"].get<double>());
  EXPECT_EQ(tuned["tuned"]["default_objective"].get<double>(),
            tv["default_objective"].get<double>());
  EXPECT_EQ(tuned["tuned"]["params"], "lambda,ndo_c");
  for (const auto& [name, value] : tuned["gains"].items()) {  // untuned: as they were
    if (name != "lambda" && name != "ndo_c") {
      EXPECT_EQ(value.get<double>(), start_gains[name][0].get<double>()) << name;
    }
  }
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("tune_apply"); });
  ASSERT_TRUE(m["widgets"].contains("tune_apply")) << m.dump();
  // The chooser lists it beside the default and paper sets.
  Click(m["widgets"]["gain_set"]);
  m = WaitFor(5, [](const json& j) {
    return j["widgets"].contains("gain_set_file:gains_tuned_rbf_ndo.json");
  });
  EXPECT_TRUE(m["widgets"].contains("gain_set_file:gains_tuned_rbf_ndo.json")) << m.dump();
  Click(m["widgets"]["gain_set"]);  // closes the list
  m = WaitFor(5, [](const json& j) {
    return !j["widgets"].contains("gain_set_file:gains_tuned_rbf_ndo.json");
  });
  Click(m["widgets"]["tune_apply"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("gains_apply_now"); });
  Click(m["widgets"]["gains_apply_now"]);
  ExpectControllerRuns(tuned, pid);
}

// Short window starts, up to three at a time on the test's display: each job's exit code (-1:
// it hung and was killed).
struct GuiJob {
  std::vector<std::string> args;  // after `armlab gui`
  std::string cwd, log;
  int rc = -2;
};
void RunJobs(const Xvfb& x, std::vector<GuiJob>& jobs, int parallel = 3) {
  size_t next = 0;
  std::vector<std::pair<pid_t, size_t>> running;
  while (next < jobs.size() || !running.empty()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < parallel) {
      std::vector<std::string> a = {ARMLAB_EXE, "gui"};
      a.insert(a.end(), jobs[next].args.begin(), jobs[next].args.end());
      const pid_t pid =
          Spawn(a, {x.env(), "LIBGL_ALWAYS_SOFTWARE=1"}, jobs[next].log, jobs[next].cwd);
      running.emplace_back(pid, next++);
    }
    const auto [pid, i] = running.front();
    running.erase(running.begin());
    jobs[i].rc = pid > 0 ? Wait(pid, 60) : -3;
  }
}

// Issue 25 item 1: the GUI with each broken gui.json (and each gui.json path that is no file,
// and each last_scenario that is no scenario) starts, says on stderr and in the window what it
// reset, keeps a broken file as gui.json.bad, and exits 0 at --quit-after. Before: 0 of 34
// reported, the 1e308 range hung the first frame (unbounded grid lines) until killed.
TEST_F(GuiWindow, EveryBrokenSettingsFileStartsAndSaysWhatItReset) {
  struct Case {
    std::string name, field;
    std::string text;     // gui.json's text (regular-file cases)
    std::string special;  // "fifo", "dir", "devzero": gui.json is that instead
    bool kept_as_bad = true;
  };
  std::vector<Case> cases;
  for (const auto& b : armlab::test::BrokenGuiSettings())
    cases.push_back({b.name, b.field, b.text, "", true});
  const fs::path scen_fifo = dir_ / "scenario.fifo", scen_bad = dir_ / "bad_scenario.json";
  ASSERT_EQ(mkfifo(scen_fifo.c_str(), 0644), 0);
  {
    std::ofstream f(scen_bad);
    f << R"({"duration_s": "long"})";
  }
  // A scenario whose URDF is a FIFO (the start hung in the URDF's read before).
  const fs::path urdf_fifo = dir_ / "arm.fifo", scen_urdf_fifo = dir_ / "urdf_fifo.json";
  ASSERT_EQ(mkfifo(urdf_fifo.c_str(), 0644), 0);
  {
    std::ofstream f(scen_urdf_fifo);
    f << json({{"urdf", urdf_fifo.string()}}).dump();
  }
  auto last = [](const fs::path& p) { return json({{"last_scenario", p.string()}}).dump(); };
  cases.push_back({"gui_json_fifo", "a FIFO", "", "fifo"});
  cases.push_back({"gui_json_directory", "a directory", "", "dir"});
  cases.push_back({"gui_json_dev_zero", "a device", "", "devzero"});
  cases.push_back({"last_scenario_fifo", "last_scenario " + scen_fifo.string() + ": a FIFO",
                   last(scen_fifo), "", false});
  cases.push_back({"last_scenario_dev_zero", "last_scenario /dev/zero: not a regular file",
                   last("/dev/zero"), "", false});
  cases.push_back({"last_scenario_urdf_fifo",
                   "field 'urdf': " + urdf_fifo.string() + ": the URDF file is a FIFO",
                   last(scen_urdf_fifo), "", false});
  cases.push_back({"last_scenario_bad_file", "last_scenario " + scen_bad.string() + ": ",
                   last(scen_bad), "", false});
  cases.push_back({"last_scenario_missing", "last_scenario " + (dir_ / "gone.json").string(),
                   last(dir_ / "gone.json"), "", false});
  std::vector<GuiJob> jobs;
  for (const auto& c : cases) {
    const fs::path d = dir_ / "cases" / c.name, cfg = d / "config";
    fs::create_directories(cfg);
    const fs::path g = cfg / "gui.json";
    if (c.special == "fifo") {
      ASSERT_EQ(mkfifo(g.c_str(), 0644), 0);
    } else if (c.special == "dir") {
      fs::create_directories(g / "sub");
    } else if (c.special == "devzero") {
      fs::create_symlink("/dev/zero", g);
    } else {
      std::ofstream f(g, std::ios::binary);
      f << c.text;
    }
    jobs.push_back({{"--config-dir", cfg.string(), "--paused", "--quit-after", "1.5",
                     "--dump-state", (d / "d.json").string()},
                    d.string(),
                    (d / "app.log").string()});
  }
  const auto t0 = std::chrono::steady_clock::now();
  RunJobs(*x_, jobs);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << cases.size() << " starts with broken settings in " << took << " s\n";
  const std::string paper = "paper_spiral.json";
  int reported = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const fs::path d = dir_ / "cases" / c.name, cfg = d / "config";
    const std::string log = ReadFile(jobs[i].log);
    EXPECT_EQ(jobs[i].rc, 0) << c.name << " (-1: hung)\n" << log;
    EXPECT_NE(log.find(c.field), std::string::npos)
        << c.name << ": stderr does not name '" << c.field << "':\n"
        << log;
    const json dump = ReadJson((d / "d.json").string());
    ASSERT_TRUE(dump.is_object()) << c.name << "\n" << log;
    bool in_window = false;
    for (const auto& n : dump["display"]["notices"]) {
      in_window |= n.get<std::string>().find(c.field) != std::string::npos;
    }
    EXPECT_TRUE(in_window) << c.name
                           << ": the window does not say it: " << dump["display"]["notices"].dump();
    reported += in_window;
    const std::string scenario = dump["scenario"].get<std::string>();
    EXPECT_EQ(scenario.substr(scenario.size() - paper.size()), paper) << c.name;
    if (c.kept_as_bad) {
      EXPECT_TRUE(fs::exists(cfg / "gui.json.bad") || fs::is_symlink(cfg / "gui.json.bad"))
          << c.name << ": the broken file is not kept";
      if (c.special.empty()) {
        EXPECT_EQ(ReadFile((cfg / "gui.json.bad").string()), c.text) << c.name;
      }
    }
    // The settings are saved afresh and read back without a message.
    const json saved = ReadJson((cfg / "gui.json").string());
    EXPECT_TRUE(saved.is_object()) << c.name << ": gui.json not rewritten";
  }
  std::cout << reported << " of " << cases.size() << " reported in the window\n";
}

// Issue 25 item 1: --screenshot, --stats and --dump-state that cannot be written (a full disk,
// a missing folder) exit 1 naming the file (before: exit 0); a settings folder that cannot be
// written is said at start and the exit is 1.
TEST_F(GuiWindow, OutputsThatCannotBeWrittenExitOneNamingTheFile) {
  const std::string missing = (dir_ / "no" / "such" / "folder").string();
  std::vector<std::pair<std::string, std::string>> outputs;  // option, path
  for (const char* opt : {"--screenshot", "--stats", "--dump-state"}) {
    outputs.emplace_back(opt, "/dev/full");
    outputs.emplace_back(opt, missing + "/out" + std::string(opt).substr(2));
  }
  std::vector<GuiJob> jobs;
  for (size_t i = 0; i < outputs.size(); ++i) {
    const fs::path d = dir_ / ("out" + std::to_string(i));
    fs::create_directories(d);
    jobs.push_back({{"--config-dir", (d / "config").string(), "--paused", "--quit-after", "1",
                     outputs[i].first, outputs[i].second},
                    d.string(),
                    (d / "app.log").string()});
  }
  {  // a settings folder below a regular file: cannot be created or written, root or not
    const fs::path d = dir_ / "ro";
    fs::create_directories(d);
    std::ofstream(d / "file") << "x";
    jobs.push_back(
        {{"--config-dir", (d / "file" / "armlab").string(), "--paused", "--quit-after", "1"},
         d.string(),
         (d / "app.log").string()});
  }
  RunJobs(*x_, jobs);
  for (size_t i = 0; i < outputs.size(); ++i) {
    const std::string log = ReadFile(jobs[i].log);
    EXPECT_EQ(jobs[i].rc, 1) << outputs[i].first << " " << outputs[i].second << "\n" << log;
    EXPECT_NE(log.find("cannot write " + outputs[i].second), std::string::npos)
        << outputs[i].first << "\n"
        << log;
  }
  const std::string log = ReadFile(jobs.back().log);
  const std::string cfg = (dir_ / "ro" / "file" / "armlab").string();
  EXPECT_EQ(jobs.back().rc, 1) << log;
  EXPECT_NE(log.find("settings folder " + cfg + " is not writable"), std::string::npos) << log;
  EXPECT_NE(log.find("cannot save the settings to " + cfg + "/gui.json"), std::string::npos) << log;
}

// A screen large enough for a 1920x1080 window.
class GuiWindowLarge : public GuiWindow {
 protected:
  std::string Screen() const override { return "1920x1200x24"; }
};

bool Overlap(const json& a, const json& b) {
  return a[0].get<double>() < b[2].get<double>() - 0.5 &&
         b[0].get<double>() < a[2].get<double>() - 0.5 &&
         a[1].get<double>() < b[3].get<double>() - 0.5 &&
         b[1].get<double>() < a[3].get<double>() - 0.5;
}

// Issue 21 (layout): at 1024x600, 1280x800 and 1920x1080, and at UI scale 0.75 .. 2.5, no tab
// label is cut (each tab as wide as its label needs, inside the panel), each scope keeps at
// least 120 px of plot area, its legend is outside the plot area, its title inside its own
// width (titles never overlap), and no time-axis label runs into another or into "t [s]".
// Before: "Disturban..." at 1280x800, plot areas ~30 px under their legends at scale 2.0,
// titles running into the next scope at 1024x600, "t [ms]2200". The screenshots at 1024x600,
// 1920x1080 and scale 2.0 are those of ui/README.md (ARMLAB_UI_KEEP=1 keeps them).
TEST_F(GuiWindowLarge, LayoutsFitAtEverySizeAndScale) {
  const std::vector<std::string> sizes = {"1024x600", "1280x800", "1920x1080"};
  const std::vector<double> scales = {0.75, 1.0, 1.5, 2.0, 2.5};
  std::vector<GuiJob> jobs;
  std::vector<std::string> names;
  for (const auto& size : sizes) {
    for (const double scale : scales) {
      char name[64];
      std::snprintf(name, sizeof name, "%s_%.2f", size.c_str(), scale);
      const fs::path d = dir_ / name;
      fs::create_directories(d / "config");
      std::ofstream(d / "config" / "gui.json") << json({{"ui_scale", scale}}).dump();
      jobs.push_back({{"--config-dir", (d / "config").string(), "--scenario", kSpiral, "--size",
                       size, "--quit-after", "5", "--ui-map", (d / "map.json").string(),
                       "--screenshot", (d / "s.png").string()},
                      d.string(),
                      (d / "app.log").string()});
      names.push_back(name);
    }
  }
  RunJobs(*x_, jobs);
  for (size_t i = 0; i < jobs.size(); ++i) {
    const std::string& name = names[i];
    ASSERT_EQ(jobs[i].rc, 0) << name << "\n" << ReadFile(jobs[i].log);
    const json m = ReadJson((dir_ / name / "map.json").string());
    ASSERT_TRUE(m.is_object() && m.contains("tab_need")) << name;
    const json& ctl = m["panels"]["controls"];
    int tabs = 0;
    for (const auto& [key, need] : m["tab_need"].items()) {
      ASSERT_TRUE(m["widgets"].contains(key)) << name << " " << key;
      const json& r = m["widgets"][key];
      const double w = r[2].get<double>() - r[0].get<double>();
      EXPECT_GE(w, need.get<double>() - 0.5)
          << name << ": tab " << key << " cut (" << w << " px for a label of " << need << ")";
      EXPECT_GE(r[0].get<double>(), ctl[0].get<double>() - 0.5) << name << " " << key;
      EXPECT_LE(r[2].get<double>(), ctl[2].get<double>() + 0.5) << name << " " << key;
      ++tabs;
    }
    EXPECT_GE(tabs, 5) << name;
    const std::vector<std::string> cut = ClippedWidgets(m);
    EXPECT_TRUE(cut.empty()) << name << ": cut off: " << (cut.empty() ? "" : cut[0]);
    const json& sc = m["scopes"];
    ASSERT_EQ(sc.size(), 6u) << name;
    double min_plot = 1e9;
    for (size_t k = 0; k < sc.size(); ++k) {
      const json& s = sc[k];
      const double plot_h = s["plot"][3].get<double>() - s["plot"][1].get<double>();
      min_plot = std::min(min_plot, plot_h);
      EXPECT_GE(plot_h, 119.5) << name << " scope " << k;
      EXPECT_FALSE(Overlap(s["legend"], s["plot"]))
          << name << " scope " << k << ": legend " << s["legend"] << " on plot " << s["plot"];
      EXPECT_LE(s["title"][2].get<double>(), s["scope"][2].get<double>() + 0.5)
          << name << " scope " << k << ": title past its scope";
      EXPECT_FALSE(Overlap(s["title"], s["legend"])) << name << " scope " << k;
      for (size_t o = 0; o < k; ++o) {
        EXPECT_FALSE(Overlap(s["title"], sc[o]["title"])) << name << ": titles " << o << ", " << k;
      }
      std::vector<json> labels = {s["x_unit"]};
      for (const auto& l : s["x_labels"]) labels.push_back(l);
      EXPECT_GE(labels.size(), 2u) << name << " scope " << k << ": no tick label";
      for (size_t a = 0; a < labels.size(); ++a) {
        for (size_t b = 0; b < a; ++b) {
          EXPECT_FALSE(Overlap(labels[a], labels[b]))
              << name << " scope " << k << ": axis labels " << labels[a] << " " << labels[b];
        }
      }
    }
    std::cout << name << ": " << tabs << " tabs, least plot height " << min_plot << " px, font "
              << m["font_px"] << " px\n";
  }
}

// Issue 21: F1's window lists Tab, Ctrl + right-drag, the Lessons menu and Ctrl+Q, nothing in it
// is cut, and it resizes (a drag of its corner). Before: 420 px wide, its right column cut.
TEST_F(GuiWindow, HelpWindowIsCompleteAndResizable) {
  const pid_t pid =
      Launch({"--scenario", kSpiral, "--quit-after", "40", "--ui-map", P("map.json")});
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitMap(40).is_object()) << "no widget map";
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Key("F1");
  json m = WaitFor(
      5, [](const json& j) { return j.contains("panels") && j["panels"].contains("help"); });
  ASSERT_TRUE(m["panels"].contains("help")) << m.dump();
  // ImGui sizes a new window over its first frames: read the map once it has settled (1 s is
  // several frames even on a loaded host at 5 fps).
  std::this_thread::sleep_for(std::chrono::seconds(1));
  m = WaitFor(5,
              [](const json& j) { return j.contains("panels") && j["panels"].contains("help"); });
  ASSERT_TRUE(m["panels"].contains("help")) << m.dump();
  std::string all;
  for (const auto& r : m["help_rows"]) all += r.get<std::string>() + "\n";
  for (const char* want : {"Tab:", "Ctrl + right-drag", "Lessons menu", "Ctrl+Q", "20x", "F12"}) {
    EXPECT_NE(all.find(want), std::string::npos) << want << " missing from the help:\n" << all;
  }
  json only_help = m;
  only_help["widgets"] = json::object();
  for (const auto& [k, v] : m["widgets"].items()) {
    if (k.rfind("help:", 0) == 0) only_help["widgets"][k] = v;
  }
  EXPECT_GE(only_help["widgets"].size(), 14u);
  const auto bad = ClippedWidgets(only_help);
  EXPECT_TRUE(bad.empty()) << "cut: " << (bad.empty() ? "" : bad[0]);
  const json h0 = m["panels"]["help"];
  const int cx = static_cast<int>(h0[2].get<double>()) - 3,
            cy = static_cast<int>(h0[3].get<double>()) - 3;
  x_->Sh("xdotool mousemove " + std::to_string(cx) + " " + std::to_string(cy));
  Sleep(0.3);
  x_->Sh("xdotool mousedown 1");
  Sleep(0.2);
  for (int k = 1; k <= 5; ++k) {
    x_->Sh("xdotool mousemove " + std::to_string(cx - 30 * k) + " " + std::to_string(cy - 20 * k));
    Sleep(0.1);
  }
  x_->Sh("xdotool mouseup 1");
  m = WaitFor(5, [&](const json& j) {
    return j["panels"].contains("help") &&
           j["panels"]["help"][2].get<double>() < h0[2].get<double>() - 60;
  });
  const json h1 = m["panels"]["help"];
  std::cout << "help window " << h0 << " -> " << h1 << "\n";
  EXPECT_LT(h1[2].get<double>() - h1[0].get<double>(),
            h0[2].get<double>() - h0[0].get<double>() - 60);
  EXPECT_LT(h1[3].get<double>() - h1[1].get<double>(),
            h0[3].get<double>() - h0[1].get<double>() - 40);
  x_->Sh("xdotool mousemove 800 200 key ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

// Issue 21: the first start points to the Lessons menu and the help; "got it" closes it, and the
// next start (gui.json saved) does not show it again. Before: nothing on first start.
TEST_F(GuiWindow, FirstStartPointsToLessonsAndHelpOnce) {
  pid_t pid = Launch({"--scenario", kSpiral, "--quit-after", "30", "--ui-map", P("map.json"),
                      "--dump-state", P("d.json")});
  ASSERT_GT(pid, 0);
  json m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  EXPECT_TRUE(m["display"]["welcome"].get<bool>());
  ASSERT_TRUE(m["widgets"].contains("welcome_close")) << m["widgets"].dump();
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Click(m["widgets"]["welcome_close"]);
  m = WaitFor(5, [](const json& j) { return !j["display"]["welcome"].get<bool>(); });
  EXPECT_FALSE(m["display"]["welcome"].get<bool>());
  EXPECT_FALSE(m["widgets"].contains("welcome_close"));
  Key("ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
  EXPECT_EQ(ReadJson(P("config") + "/gui.json")["welcome_seen"], true);
  fs::remove(P("map.json"));
  pid = Launch({"--scenario", kSpiral, "--quit-after", "3", "--dump-state", P("d.json")});
  ASSERT_GT(pid, 0);
  ASSERT_EQ(Wait(pid, 60), 0);
  EXPECT_FALSE(ReadJson(P("d.json"))["display"]["welcome"].get<bool>());
}

// Issue 21: F12 says where it wrote the PNG (an absolute path, in the 3D view's overlay).
TEST_F(GuiWindow, F12SaysWhereItWroteThePng) {
  const pid_t pid =
      Launch({"--scenario", kSpiral, "--quit-after", "30", "--ui-map", P("map.json")});
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitMap(40).is_object()) << "no widget map";
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Key("F12");
  const json m = WaitFor(5, [](const json& j) {
    return !j["display"]["screenshot_message"].get<std::string>().empty() &&
           j["widgets"].contains("screenshot_message");
  });
  const std::string msg = m["display"]["screenshot_message"].get<std::string>();
  const std::string prefix = "screenshot: " + dir_.string() + "/armlab-";
  EXPECT_EQ(msg.substr(0, prefix.size()), prefix) << msg;
  EXPECT_TRUE(fs::exists(msg.substr(12))) << msg;
  EXPECT_TRUE(m["widgets"].contains("screenshot_message"));
  Key("ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

// Issue 21: + steps the real-time factor 1x -> 2x -> 5x -> 10x -> 20x -> as fast as possible;
// at each paced step the bar says "cannot keep up" exactly when the measured factor is under
// 99 % of the asked one. Before: 1x went straight to as fast as possible.
TEST_F(GuiWindow, RealTimeFactorStepsBetweenOneAndAsFastAsPossible) {
  const pid_t pid =
      Launch({"--scenario", kSpiral, "--quit-after", "60", "--ui-map", P("map.json")});
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitMap(40).is_object()) << "no widget map";
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  for (const double want : {2.0, 5.0, 10.0, 20.0, 0.0}) {
    Key("plus");
    json m =
        WaitFor(5, [&](const json& j) { return j["display"]["rtf_asked"].get<double>() == want; });
    ASSERT_EQ(m["display"]["rtf_asked"].get<double>(), want) << m["display"].dump();
    Sleep(1.6);  // the loop's figure is over its last 0.5 s
    m = WaitFor(3,
                [&](const json& j) { return j["display"]["rtf_desired"].get<double>() == want; });
    const json& d = m["display"];
    const double measured = d["rtf_measured"].get<double>();
    std::cout << "asked " << want << "x: measured " << measured << "x, cannot keep up "
              << d["cannot_keep_up"] << "\n";
    if (want > 0) {
      EXPECT_EQ(d["cannot_keep_up"].get<bool>(),
                !d["paused"].get<bool>() && measured > 0 && measured < 0.99 * want)
          << d.dump();
      EXPECT_EQ(m["widgets"].contains("cannot_keep_up"), d["cannot_keep_up"].get<bool>());
    } else {
      EXPECT_FALSE(d["cannot_keep_up"].get<bool>());
      EXPECT_GT(measured, 1.0) << "as fast as possible runs faster than real time";
    }
  }
  Key("minus");
  const json m =
      WaitFor(5, [](const json& j) { return j["display"]["rtf_asked"].get<double>() == 20.0; });
  EXPECT_EQ(m["display"]["rtf_asked"].get<double>(), 20.0) << "- steps back down to 20x";
  Key("ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

// Issue 21: while a 50 ms scenario loops (a new run every 50 ms, the history of 10 full), the
// Runs tab lists the runs oldest first and holds its rows still under the pointer, so "pin"
// pins the row clicked; the reference table reads in mm. Before: newest first, shifting under
// the pointer ("pin" on #7 pinned #8), metres.
TEST_F(GuiWindow, RunsListHoldsStillAndPinPinsTheRowClicked) {
  json scen = ReadJson(kSpiral);
  ASSERT_TRUE(scen.is_object());
  scen["duration_s"] = 0.05;
  scen["name"] = "short_loop";
  scen["urdf"] = std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf";  // was relative
  scen.erase("expect");
  std::ofstream(P("short.json")) << scen.dump();
  const pid_t pid = Launch({"--scenario", P("short.json"), "--quit-after", "60", "--ui-map",
                            P("map.json"), "--dump-state", P("d.json")});
  ASSERT_GT(pid, 0);
  json m = WaitFor(40, [](const json& j) { return j["display"]["runs"].size() >= 10; });
  ASSERT_GE(m["display"]["runs"].size(), 10u) << ReadFile(P("app.log"));
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Click(m["widgets"]["tab:runs"]);
  m = WaitFor(5, [](const json& j) { return j["display"]["runs_shown"].size() >= 10; });
  const json shown = m["display"]["runs_shown"];
  ASSERT_GE(shown.size(), 10u);
  for (size_t k = 1; k < shown.size(); ++k) EXPECT_LT(shown[k - 1], shown[k]) << "oldest first";
  // A row in sight (the tab scrolls), not the first.
  std::string key;
  for (size_t k = 2; k < shown.size() && key.empty(); ++k) {
    const std::string c = "pin:" + std::to_string(shown[k].get<int>());
    if (m["widgets"].contains(c) &&
        m["widgets"][c][1].get<double>() >= m["widgets"][c][5].get<double>() &&
        m["widgets"][c][3].get<double>() <= m["widgets"][c][7].get<double>())
      key = c;
  }
  ASSERT_FALSE(key.empty()) << m["widgets"].dump();
  const json r = m["widgets"][key];
  const int x = static_cast<int>((r[0].get<double>() + r[2].get<double>()) / 2);
  const int y = static_cast<int>((r[1].get<double>() + r[3].get<double>()) / 2);
  x_->Sh("xdotool mousemove " + std::to_string(x) + " " + std::to_string(y));
  Sleep(0.6);
  const json a = WaitFor(3, [](const json& j) { return j["display"]["runs_held"].get<bool>(); });
  ASSERT_TRUE(a["display"]["runs_held"].get<bool>());
  Sleep(0.6);
  const json b = ReadJson(P("map.json"));
  EXPECT_EQ(a["display"]["runs_shown"], b["display"]["runs_shown"]) << "the rows moved";
  EXPECT_GT(b["display"]["run_id"].get<int>(), a["display"]["run_id"].get<int>())
      << "the runs went on looping meanwhile";
  // The row under the pointer, as the window last drew it.
  int under = -1;
  for (const auto& [k, w] : b["widgets"].items()) {
    if (k.rfind("pin:", 0) == 0 && x >= w[0].get<double>() && x <= w[2].get<double>() &&
        y >= w[1].get<double>() && y <= w[3].get<double>())
      under = std::stoi(k.substr(4));
  }
  ASSERT_GT(under, 0) << "no pin under the pointer";
  x_->Sh("xdotool click 1");
  m = WaitFor(5, [&](const json& j) { return j["display"]["pinned"].get<int>() != 0; });
  EXPECT_EQ(m["display"]["pinned"].get<int>(), under) << "pinned another row than the one clicked";
  // The reference table in mm: rms_x [mm] is the pinned run's rms_x (m) x 1000.
  x_->Sh("xdotool mousemove 800 150");
  m = WaitFor(5, [](const json& j) { return !j["display"]["runs_table"].empty(); });
  ASSERT_FALSE(m["display"]["runs_table"].empty());
  const json& row = m["display"]["runs_table"][0];
  EXPECT_EQ(row[0], "rms_x [mm]");
  double ref_m = -1;
  const json& d = m["display"];
  for (size_t k = 0; k < d["runs"].size(); ++k) {
    if (d["runs"][k]["id"] == d["pinned"] && d["run_metrics"][k]["rms_x"].is_number())
      ref_m = d["run_metrics"][k]["rms_x"].get<double>();
  }
  ASSERT_GE(ref_m, 0) << d.dump();
  EXPECT_NEAR(std::stod(row[2].get<std::string>()), ref_m * 1e3, 0.01 * ref_m * 1e3 + 1e-9);
  Key("ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

// Issue 21: Lessons > (e), two 20 ms runs: the bar reads "/ 0.02 s", the measured real-time
// factor, lateness and tick compute are this lesson's (not 0), and both runs keep their metrics
// (the reference column has numbers, no nan). Before: "t = 0.019 / 0.0 s", 0.000x, nan.
TEST_F(GuiWindow, ShortLessonRunsShowTheirOwnFigures) {
  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "60", "--ui-map",
                                 P("map.json"), "--dump-state", P("d.json")},
                                &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["menu:lessons"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("lesson:paper_gains"); });
  ASSERT_TRUE(m["widgets"].contains("lesson:paper_gains")) << m.dump();
  Click(m["widgets"]["lesson:paper_gains"]);
  Click(m["widgets"]["tab:runs"]);  // the reference table
  m = WaitFor(30, [](const json& j) {
    return j["display"]["lesson_running"].get<int>() == -1 && j["display"]["runs"].size() >= 2 &&
           !j["display"]["runs_table"].empty() && j["display"]["paused"].get<bool>() &&
           j["display"]["t"].get<double>() > 0.015;
  });
  const json& d = m["display"];
  ASSERT_EQ(d["lesson_running"].get<int>(), -1) << d.dump();
  std::cout << "run bar: " << d["run_bar"] << ", rtf " << d["rtf_measured"] << ", p99 "
            << d["lateness_p99_ms"] << " ms, compute " << d["tick_compute_ms"] << " ms\n";
  EXPECT_NE(d["run_bar"].get<std::string>().find("/ 0.02 s"), std::string::npos) << d["run_bar"];
  EXPECT_GT(d["rtf_measured"].get<double>(), 0.0);
  EXPECT_GT(d["tick_compute_ms"].get<double>(), 0.0);
  // A (the paper's gains, diverged) is pinned; the table compares B with it.
  EXPECT_NE(d["pinned"].get<int>(), 0);
  ASSERT_FALSE(d["runs_table"].empty()) << d.dump();
  for (const auto& row : d["runs_table"]) {
    for (const auto& cell : row)
      EXPECT_EQ(cell.get<std::string>().find("nan"), std::string::npos) << row;
    EXPECT_NE(row[2].get<std::string>(), "-") << "the reference run has no " << row[0];
  }
  Key("ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

// Issue 22 item 4: --record-video writes an MP4 (H.264) at 30 frames per simulated second;
// with --quit-after S the window quits once it holds S s of simulated time. Read by the real
// client (ffprobe, ffmpeg), not by a reader of the project's own: the frame count, the codec,
// and the arm moves between the first and the last frame (pixel difference in the 3D view).
std::string Capture(const std::string& cmd) {
  std::string out;
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) return out;
  char buf[4096];
  size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  pclose(f);
  return out;
}

TEST_F(GuiWindow, RecordVideoHoldsTheSimulatedSecondsAtItsFrameRate) {
  const pid_t pid = Launch({"--scenario", kSpiral, "--record-video", P("v.mp4"), "--quit-after",
                            "5", "--stats", P("s.json")});
  ASSERT_GT(pid, 0);
  ASSERT_EQ(Wait(pid, 240), 0) << ReadFile(P("app.log"));
  const json probe =
      json::parse(Capture("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                          "stream=codec_name,width,height,nb_read_frames,r_frame_rate -of json " +
                          P("v.mp4")),
                  nullptr, false);
  ASSERT_TRUE(probe.is_object() && !probe["streams"].empty()) << probe.dump();
  const json& s = probe["streams"][0];
  std::cout << "ffprobe: " << s.dump() << "\n";
  EXPECT_EQ(s["codec_name"], "h264");
  EXPECT_EQ(s["r_frame_rate"], "30/1");
  EXPECT_EQ(s["nb_read_frames"], "150");  // 5 s of simulated time at 30 fps
  EXPECT_EQ(s["width"], 1280);
  EXPECT_EQ(s["height"], 800);
  const json st = ReadJson(P("s.json"));
  EXPECT_EQ(st["video"]["frames"], 150) << st.dump();
  EXPECT_TRUE(st["video"]["ok"].get<bool>());
  // The window quit at the frame that completed the video: the simulated time it had seen
  // is at least the video's (149 frame intervals), more by up to one window frame.
  EXPECT_GE(st["video"]["recorded_sim_s"].get<double>(), 149.0 / 30.0) << st.dump();
  EXPECT_FALSE(fs::exists(P(".v.mp4.armlab-tmp")));  // the temporary twin is renamed
  // The first and the last frame, as PNGs, by ffmpeg.
  for (const auto& [n, png] : {std::pair<int, std::string>{0, "f0.png"}, {149, "f149.png"}}) {
    Capture("ffmpeg -v error -y -i " + P("v.mp4") + " -vf 'select=eq(n\\," + std::to_string(n) +
            ")' -vsync 0 -frames:v 1 " + P(png.c_str()));
  }
  Image a, b;
  ASSERT_TRUE(a.Load(P("f0.png")));
  ASSERT_TRUE(b.Load(P("f149.png")));
  ASSERT_EQ(a.w, b.w);
  ASSERT_EQ(a.h, b.h);
  // The 3D view (right of the controls, above the plots): the arm moved along the spiral.
  long changed = 0;
  for (int y = 60; y < 420; ++y) {
    for (int x = 420; x < 1260; ++x) {
      const size_t i = (static_cast<size_t>(y) * static_cast<size_t>(a.w) + x) * 3;
      int d = 0;
      for (int c = 0; c < 3; ++c) d += std::abs(int(a.rgb[i + c]) - int(b.rgb[i + c]));
      changed += d > 60;
    }
  }
  std::cout << "pixels of the 3D view changed between frame 0 and 149: " << changed << "\n";
  EXPECT_GT(changed, 500) << "the arm does not move between the first and the last frame";
  double sd = 0;
  int colourful = 0;
  b.Stats(0, 0, b.w, b.h, &sd, &colourful);
  EXPECT_GT(sd, 10.0) << "the last frame looks blank";
}

TEST_F(GuiWindow, RecordVideoOfThe3dViewAloneAndABadPath) {
  const pid_t pid = Launch({"--scenario", kSpiral, "--record-video", P("view.mp4"),
                            "--video-view-only", "--video-fps", "25", "--quit-after", "1"});
  ASSERT_GT(pid, 0);
  ASSERT_EQ(Wait(pid, 120), 0) << ReadFile(P("app.log"));
  const json probe =
      json::parse(Capture("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                          "stream=codec_name,width,height,nb_read_frames -of json " +
                          P("view.mp4")),
                  nullptr, false);
  ASSERT_TRUE(probe.is_object() && !probe["streams"].empty()) << probe.dump();
  const json& s = probe["streams"][0];
  EXPECT_EQ(s["nb_read_frames"], "25");
  EXPECT_LT(s["width"].get<int>(), 1280);  // the 3D view, not the window
  EXPECT_GT(s["width"].get<int>(), 400);
  EXPECT_EQ(s["width"].get<int>() % 2, 0);
  // A folder that does not exist: exit 2 before any window, naming the flag.
  const pid_t bad = Launch({"--record-video", P("no_such_folder/v.mp4"), "--quit-after", "1"});
  ASSERT_GT(bad, 0);
  EXPECT_EQ(Wait(bad, 60), 2);
  EXPECT_NE(ReadFile(P("app.log")).find("--record-video"), std::string::npos)
      << ReadFile(P("app.log"));
}

// `armlab lesson NAME --video FILE` where there is no display: the window runs the lesson (A
// then B, 8 s each on paper_spiral) under xvfb-run and records both runs.
TEST_F(GuiWindow, LessonVideoRecordsBothRunsWithoutADisplay) {
  const std::string cmd = "cd " + dir_.string() + " && env -u DISPLAY " + ARMLAB_EXE +
                          " lesson ndo --video " + P("lesson.mp4") + " > " + P("lesson.log") +
                          " 2>&1; echo rc=$?";
  const std::string out = Capture(cmd);
  const std::string log = ReadFile(P("lesson.log"));
  ASSERT_NE(out.find("rc=0"), std::string::npos) << out << log;
  const json probe =
      json::parse(Capture("ffprobe -v error -select_streams v:0 -count_frames -show_entries "
                          "stream=codec_name,nb_read_frames -of json " +
                          P("lesson.mp4")),
                  nullptr, false);
  ASSERT_TRUE(probe.is_object() && !probe["streams"].empty()) << probe.dump() << log;
  EXPECT_EQ(probe["streams"][0]["codec_name"], "h264");
  const long frames = std::stol(probe["streams"][0]["nb_read_frames"].get<std::string>());
  // A and B, 8 s each, at 30 fps (A's end after its last drawn frame counted too).
  EXPECT_NEAR(frames, 16 * 30 + 1, 2) << log;
  EXPECT_NE(log.find("frames at 30 fps"), std::string::npos) << log;
}

// Issue 21 item 2: lessons are transactions. The user's session (a scenario of their own:
// smc_ndo with friction, three ticks stepped, paused) is parked whole while each of the six
// lessons runs, and comes back as it was when the lesson is closed (Space at its end): the
// state dump at exit equals that of the same session without lessons, except the run history.
// Before: a lesson left B's settings in force (+100 % model error after (f), the 20 ms
// scenario after (e), whose runs Backspace then looped).
TEST_F(GuiWindow, LessonsLeaveTheUsersSessionAsItWas) {
  {
    std::ofstream f(P("mine.json"));
    f << json({{"name", "mine"},
               {"urdf", std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf"},
               {"controller", {{"name", "smc_ndo"}, {"gains", {{"lambda", 30.0}}}}},
               {"disturbances", {{"friction", {{"coulomb_Nm", 0.3}}}}}})
             .dump();
  }
  fs::create_directories(dir_ / "config");
  {
    std::ofstream f(dir_ / "config" / "gui.json");
    f << R"({"rtf": 20, "welcome_seen": true})";
  }
  auto session = [&](bool lessons, const std::string& dump) {
    fs::remove(P("map.json"));  // not the first window's
    const pid_t pid = Launch({"--scenario", P("mine.json"), "--paused", "--quit-after", "240",
                              "--ui-map", P("map.json"), "--dump-state", dump});
    EXPECT_GT(pid, 0);
    json m = WaitFor(40, [](const json& j) { return j["widgets"].contains("menu:lessons"); });
    EXPECT_TRUE(m.is_object() && m.contains("widgets")) << "no widget map";
    x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
    for (int i = 0; i < 3; ++i) Key("Right");
    m = WaitFor(10, [](const json& j) { return j["tick"].get<long>() == 3; });
    EXPECT_EQ(m["tick"].get<long>(), 3) << m.dump();
    const double t0 = m["t"].get<double>();
    for (const char* name :
         {"ndo", "networks", "chattering", "step", "paper_gains", "model_error"}) {
      if (!lessons) break;
      Click(m["widgets"]["menu:lessons"]);
      const std::string item = std::string("lesson:") + name;
      m = WaitFor(5, [&](const json& j) { return j["widgets"].contains(item); });
      EXPECT_TRUE(m["widgets"].contains(item)) << name;
      Click(m["widgets"][item]);
      m = WaitFor(120, [](const json& j) {  // B ended (finished or diverged), still shown
        return j["display"]["lesson_parked"].get<bool>() &&
               j["display"]["lesson_running"].get<int>() == -1;
      });
      EXPECT_TRUE(m["display"]["lesson_parked"].get<bool>()) << name << ": " << m["status"];
      // At the lesson's end Space goes back to the user's session; sent again only while the
      // lesson is still parked 5 s later (a key lost on a loaded host; a second Space after the
      // return would start the user's run).
      for (int attempt = 0; attempt < 3 && m["display"]["lesson_parked"].get<bool>(); ++attempt) {
        Key("space");
        m = WaitFor(5, [](const json& j) { return !j["display"]["lesson_parked"].get<bool>(); });
      }
      EXPECT_FALSE(m["display"]["lesson_parked"].get<bool>()) << name;
      EXPECT_EQ(m["display"]["caption"].get<std::string>(), "") << name;
      EXPECT_EQ(m["tick"].get<long>(), 3) << name << ": the user's session is not back";
      EXPECT_EQ(m["t"].get<double>(), t0) << name;
      EXPECT_TRUE(m["paused"].get<bool>()) << name;
    }
    Key("ctrl+q");
    EXPECT_EQ(Wait(pid, 60), 0);
  };
  session(false, P("plain.json"));
  session(true, P("lessons.json"));
  json a = ReadJson(P("plain.json")), b = ReadJson(P("lessons.json"));
  ASSERT_TRUE(a.is_object() && b.is_object());
  EXPECT_EQ(b["controller"], "smc_ndo");
  EXPECT_EQ(b["gains"]["lambda"], 30.0);
  EXPECT_EQ(b["disturbances"]["coulomb_Nm"], 0.3) << b["disturbances"].dump();
  for (const char* k : {"display"}) {  // the run history and what the window drew of it
    a.erase(k);
    b.erase(k);
  }
  EXPECT_EQ(a.dump(2), b.dump(2));
}

// Issue 21 item 3, the divergence watch: kv = 2000 and lambda = 500 drive f_hat to 2e5 N m on
// paper_spiral with no other sign (the run does not diverge). The run bar says so in red, and
// with "pause on runaway" ticked the run pauses there.
TEST_F(GuiWindow, RunawayEstimateIsSaidAndPausesTheRun) {
  {
    std::ifstream in(kSpiral);
    json sc = json::parse(in);
    sc["controller"]["gains"]["kv"] = 2000;
    sc["controller"]["gains"]["lambda"] = 500;
    sc["urdf"] =
        std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/" + sc["urdf"].get<std::string>();
    std::ofstream(P("runaway.json")) << sc.dump();
  }
  const pid_t pid = Launch({"--scenario", P("runaway.json"), "--paused", "--quit-after", "60",
                            "--ui-map", P("map.json"), "--screenshot", P("s.png")});
  ASSERT_GT(pid, 0);
  json m = WaitFor(40, [](const json& j) { return j["widgets"].contains("menu:file"); });
  ASSERT_TRUE(m["widgets"].contains("menu:file")) << m.dump();
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Click(m["widgets"]["menu:file"]);  // File > Pause on runaway
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("pause_on_runaway"); });
  ASSERT_TRUE(m["widgets"].contains("pause_on_runaway")) << m.dump();
  Click(m["widgets"]["pause_on_runaway"]);
  Key("space");
  m = WaitFor(30,
              [](const json& j) { return !j["display"]["runaway"].get<std::string>().empty(); });
  const std::string w = m["display"]["runaway"].get<std::string>();
  std::cout << "watch: " << w << "\n";
  ASSERT_NE(w.find("runaway at t = "), std::string::npos) << m.dump();
  EXPECT_NE(w.find("|f_hat_"), std::string::npos) << w;
  m = WaitFor(5, [](const json& j) { return j["paused"].get<bool>(); });
  EXPECT_TRUE(m["paused"].get<bool>()) << "the watch did not pause the run";
  EXPECT_LT(m["t"].get<double>(), 1.0) << "paused late";
  EXPECT_TRUE(m["widgets"].contains("runaway_warning"));  // under the run bar
  Key("ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

}  // namespace
