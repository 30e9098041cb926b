// The Controller tab's Frequency section and the Lessons menu's bandwidth lesson (issue 20 item
// 3) in the real window under Xvfb, driven by xdotool: a measurement started with a click runs
// on the frequency worker while the simulation loop keeps its pace, the state dump carries the
// view, the Bode window overlays the curves (their pixels counted in the screenshot), and the
// lesson overlays observer on against off with the crossover, leaving the session as it was.
#include "window_fixture.h"

namespace {

// A suite of this file's own: GuiWindow is defined once per test file (window_fixture.h's
// unnamed namespace), and gtest wants one fixture class per suite name.
class GuiWindowFrequency : public GuiWindow {};

// The Bode window's background and its curves' colours, oldest first (ui/panel_frequency.cpp
// kPlotBg, kPalette).
const std::array<int, 3> kBodeBg = {20, 22, 27};
const std::array<std::array<int, 3>, 4> kCurve = {
    {{80, 140, 245}, {245, 150, 60}, {90, 200, 90}, {225, 90, 210}}};

// Maps written while the frequency worker runs its run `run` (polled; maps of an earlier run
// are skipped), until it stops; the last one in *last.
std::vector<json> WhileMeasuring(const std::string& map, int run, json* last, double timeout_s) {
  std::vector<json> seen;
  const auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    const json j = ReadJson(map);
    if (j.is_object() && j.contains("display") &&
        j["display"]["frequency"]["run"].get<int>() >= run) {
      if (!j["display"]["frequency"]["running"].get<bool>()) {
        *last = j;
        return seen;
      }
      if (seen.empty() || j["frames"] != seen.back()["frames"]) seen.push_back(j);
    }
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
      *last = j;
      return seen;
    }
    Sleep(0.05);
  }
}

// Simulated seconds and wall seconds over the maps (the spiral loops: a new run restarts t).
void LoopPace(const std::vector<json>& seen, double* sim_s, double* wall_s) {
  *sim_s = 0;
  for (size_t i = 1; i < seen.size(); ++i) {
    const json& d = seen[i]["display"];
    const json& p = seen[i - 1]["display"];
    *sim_s += d["run_id"] == p["run_id"] ? d["t"].get<double>() - p["t"].get<double>()
                                         : d["t"].get<double>();
  }
  *wall_s = seen.size() < 2 ? 0.0
                            : seen.back()["display"]["frequency"]["elapsed_s"].get<double>() -
                                  seen.front()["display"]["frequency"]["elapsed_s"].get<double>();
}

// A measurement from the Frequency section (joint 2, 0.5-100 Hz, held pose: the defaults), then
// the bandwidth lesson from the Lessons menu: both run in the background, the loop keeps
// running at its pace, the gains and controller stay the user's, and the screenshot shows the
// three curves in the Bode window.
TEST_F(GuiWindowFrequency, FrequencySectionAndBandwidthLessonOverlayTheirCurves) {
  json m;
  ASSERT_NO_FATAL_FAILURE(
      (Open({"--scenario", kSpiral, "--quit-after", "150", "--ui-map", P("map.json"),
             "--dump-state", P("d.json"), "--screenshot", P("s.png")},
            &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["tab:controller"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("freq_header"); });
  ASSERT_TRUE(m["widgets"].contains("freq_header")) << m.dump();
  Click(m["widgets"]["freq_header"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("freq_start"); });
  ASSERT_TRUE(m["widgets"].contains("freq_start")) << m.dump();
  EXPECT_TRUE(m["widgets"].contains("freq_joint"));
  EXPECT_TRUE(m["widgets"].contains("freq_lo"));
  const json gains_before = m["params"];
  const std::string controller_before = m["display"]["controller"].dump();

  // 1. Measure (the section's defaults), and the loop while it runs.
  Click(m["widgets"]["freq_start"]);
  json last;
  std::vector<json> seen = WhileMeasuring(P("map.json"), 1, &last, 120);
  const json f1 = last["display"]["frequency"];
  ASSERT_FALSE(f1["running"].get<bool>()) << "the measurement did not end: " << f1.dump();
  ASSERT_EQ(f1["run"].get<int>(), 1) << f1.dump();
  ASSERT_EQ(f1["curves"].size(), 1u) << f1["message"];
  const json c1 = f1["curves"][0];
  EXPECT_EQ(c1["label"], "rbf_ndo, observer on, joint 2");
  EXPECT_EQ(c1["status"], "finished");
  EXPECT_GT(c1["f_Hz"].size(), 30u);
  EXPECT_NEAR(c1["f_Hz"][0].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(c1["f_Hz"].back().get<double>(), 100.0, 1e-9);
  for (const auto& g : c1["gain"]) EXPECT_GT(g.get<double>(), 0.0);
  int coherent = 0;
  for (const auto& g : c1["coherence"]) coherent += g.get<double>() >= 0.9;
  double sim_s = 0, wall_s = 0;
  LoopPace(seen, &sim_s, &wall_s);
  std::cout << "window measurement 0.5-100 Hz: " << c1["f_Hz"].size() << " lines (" << coherent
            << " with coherence >= 0.9), " << c1["cpu_s"].get<double>() << " s CPU; " << seen.size()
            << " maps while it ran over " << wall_s << " s, " << sim_s << " s simulated\n";
  EXPECT_LT(c1["cpu_s"].get<double>(), 60.0);
  // The loop kept its pace: real time (1x) while the worker measured.
  if (seen.size() >= 2 && wall_s > 0.5) {
    EXPECT_GT(sim_s, 0.7 * wall_s) << "the simulation slowed while measuring";
  } else {
    EXPECT_GE(seen.size(), 1u) << "no map while it ran";
  }
  EXPECT_TRUE(f1["plot_shown"].get<bool>());

  // 2. The bandwidth lesson from the Lessons menu.
  m = last;
  Click(m["widgets"]["menu:lessons"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("lesson:bandwidth"); });
  ASSERT_TRUE(m["widgets"].contains("lesson:bandwidth")) << m.dump();
  Click(m["widgets"]["lesson:bandwidth"]);
  seen = WhileMeasuring(P("map.json"), 2, &last, 120);
  // One more frame so that the window has drawn the final view.
  last = WaitFor(5, [](const json& j) { return j["widgets"].contains("freq_crossover"); });
  const json& f2 = last["display"]["frequency"];
  ASSERT_TRUE(f2["lesson_done"].get<bool>()) << f2.dump();
  EXPECT_EQ(f2["lesson_run"], f2["run"]);
  ASSERT_EQ(f2["curves"].size(), 3u);
  EXPECT_EQ(f2["curves"][1]["label"], "lesson: observer off");
  EXPECT_EQ(f2["curves"][2]["label"], "lesson: observer on");
  ASSERT_TRUE(f2["compared"].get<bool>());
  const double x3 = f2["cross_minus3db_Hz"].get<double>(), x0 = f2["cross_0db_Hz"].get<double>();
  std::cout << "lesson: -3 dB at " << x3 << " Hz, 0 dB at " << x0 << " Hz, corner "
            << f2["lesson_corner_Hz"] << " Hz; " << f2["message"] << "\n";
  EXPECT_GT(x3, 0.5);
  EXPECT_LT(x3, 100.0);
  EXPECT_GE(x0, x3);
  EXPECT_TRUE(last["widgets"].contains("freq_lesson_caption")) << last["widgets"].dump();
  LoopPace(seen, &sim_s, &wall_s);
  std::cout << "during the lesson: " << seen.size() << " maps over " << wall_s << " s, " << sim_s
            << " s simulated\n";
  ASSERT_GE(seen.size(), 2u) << "no two maps while the lesson ran";
  EXPECT_GT(sim_s, 0.7 * wall_s) << "the simulation slowed during the lesson";
  // The user's session as it was: the same controller and every gain.
  EXPECT_EQ(last["display"]["controller"].dump(), controller_before);
  EXPECT_EQ(last["params"], gains_before);
  const json rect = last["widgets"]["freq_plot"];
  ASSERT_TRUE(rect.is_array()) << last["widgets"].dump();

  x_->Sh("xdotool mousemove 300 300");
  Sleep(0.3);
  json d;
  ASSERT_NO_FATAL_FAILURE(Quit(pid, &d));
  EXPECT_EQ(d["display"]["frequency"]["curves"].size(), 3u);
  EXPECT_EQ(d["display"]["frequency"]["curves"][0]["gain"], c1["gain"]);
  // The Bode window in the screenshot: each curve's colour inside the plot.
  Image img;
  ASSERT_TRUE(img.Load(P("s.png")));
  for (size_t i = 0; i < 3; ++i) {
    const int n = img.Trace(rect, kBodeBg, kCurve[i]);
    std::cout << "curve " << i << " (" << d["display"]["frequency"]["curves"][i]["label"]
              << "): " << n << " pixels\n";
    EXPECT_GT(n, 150) << "curve " << i << " not drawn";
  }
  if (std::getenv("ARMLAB_UI_KEEP")) std::cout << "screenshot: " << P("s.png") << "\n";
}

// At UI scale 2 in a 1024x600 window (gui.json's scale): the Frequency section opened and a
// measurement's Bode window on screen cut no widget off (every widget inside its window and
// panel), and the Bode window stays inside the 3D view.
TEST_F(GuiWindowFrequency, FrequencySectionAndBodeWindowFitAtScaleTwoIn1024x600) {
  fs::create_directories(P("config"));
  std::ofstream(P("config") + "/gui.json") << "{\"ui_scale\": 2.0}\n";
  const pid_t pid = Launch({"--scenario", kSpiral, "--size", "1024x600", "--quit-after", "120",
                            "--ui-map", P("map.json"), "--screenshot", P("s.png")});
  ASSERT_GT(pid, 0);
  json m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  ASSERT_EQ(m["font_px"].get<double>(), 28.0) << "gui.json's scale not applied";
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  Click(m["widgets"]["tab:controller"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("freq_header"); });
  ASSERT_TRUE(m["widgets"].contains("freq_header")) << m.dump();
  // At 2x the section is below the tab's visible part: the mouse wheel over the tab scrolls
  // it up until the widget is wholly in sight. The tab's visible rectangle is the widget map's
  // clip [4..7] before any scrolling (the map's clip moves with the scroll).
  const double top = m["widgets"]["freq_header"][5].get<double>();
  const double bottom = m["widgets"]["freq_header"][7].get<double>();
  auto in_sight = [&](const json& j, const char* name) {
    if (!j["widgets"].contains(name)) return false;
    const json& r = j["widgets"][name];
    return r[1].get<double>() >= top && r[3].get<double>() <= bottom;
  };
  auto scroll_to = [&](const char* name) {
    for (int i = 0; i < 40 && !in_sight(m, name); ++i) {
      const json& r = m["widgets"][name];
      x_->Sh("xdotool mousemove 230 " + std::to_string(static_cast<int>(0.5 * (top + bottom))));
      Sleep(0.15);  // a frame with the pointer over the tab, then the wheel
      x_->Sh(std::string("xdotool click ") + (r[1].get<double>() > top ? "5" : "4"));
      Sleep(0.25);
      m = ReadJson(P("map.json"));
    }
    return in_sight(m, name);
  };
  ASSERT_TRUE(scroll_to("freq_header")) << m["widgets"]["freq_header"];
  Click(m["widgets"]["freq_header"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("freq_start"); });
  ASSERT_TRUE(m["widgets"].contains("freq_start")) << m.dump();
  ASSERT_TRUE(scroll_to("freq_start")) << m["widgets"]["freq_start"];
  Click(m["widgets"]["freq_start"]);
  json last;
  WhileMeasuring(P("map.json"), 1, &last, 120);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("freq_plot"); });
  ASSERT_TRUE(m["widgets"].contains("freq_plot")) << m["display"]["frequency"]["message"];
  ASSERT_EQ(m["display"]["frequency"]["curves"].size(), 1u);
  Sleep(0.5);
  m = ReadJson(P("map.json"));
  const std::vector<std::string> bad = ClippedWidgets(m);
  std::string list;
  for (const auto& b : bad) list += "\n  " + b;
  EXPECT_TRUE(bad.empty()) << "cut off:" << list;
  const json& w = m["widgets"]["freq_window"];
  const json& v = m["view"];
  EXPECT_GE(w[0].get<double>(), v[0].get<double>() - 0.5);
  EXPECT_GE(w[1].get<double>(), v[1].get<double>() - 0.5);
  EXPECT_LE(w[2].get<double>(), v[2].get<double>() + 0.5);
  EXPECT_LE(w[3].get<double>(), v[3].get<double>() + 0.5);
  const json& p = m["widgets"]["freq_plot"];
  std::cout << "at 2x in 1024x600: " << m["widgets"].size() << " widgets inside their panels; "
            << "the Bode plot " << p[2].get<double>() - p[0].get<double>() << " x "
            << p[3].get<double>() - p[1].get<double>() << " px\n";
  EXPECT_GT(p[3].get<double>() - p[1].get<double>(), 4 * 28.0);
  x_->Sh("xdotool mousemove 300 300 key ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

}  // namespace
