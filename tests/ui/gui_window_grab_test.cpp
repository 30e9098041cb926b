// Ctrl + right-drag in the real window (issue 21, "Interaction"): the pick forgives a cursor just
// beside a thin link, a Ctrl + right-click that finds no link never pans the camera, paused the
// overlay says the force the spring will apply, and at the default stiffness the pulled forearm
// visibly follows the cursor. Checked in the widget map (the drawn bodies' pixels, the grab,
// the camera) the app writes every 250 ms.
#include "window_fixture.h"

namespace {

class GuiGrab : public GuiWindow {
 protected:
  // The window started paused at t = 0 (the arm stands still where it is drawn); its map.
  json StartPaused(pid_t* pid) {
    *pid = Launch({"--scenario", kSpiral, "--paused", "--quit-after", "40", "--ui-map",
                   P("map.json"), "--dump-state", P("d.json")});
    EXPECT_GT(*pid, 0);
    json m = WaitFor(40, [](const json& j) { return j.contains("bodies") && j["frames"] > 5; });
    x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
    return m;
  }
  // A body's drawn pixel (the centre of its largest visual), by URDF name.
  static std::array<double, 2> Body(const json& m, const char* name) {
    for (const auto& b : m["bodies"]) {
      if (b["name"] == name) return {b["x"].get<double>(), b["y"].get<double>()};
    }
    return {-1, -1};
  }
  void Move(double x, double y) {
    x_->Sh("xdotool mousemove " + std::to_string(static_cast<int>(std::lround(x))) + " " +
           std::to_string(static_cast<int>(std::lround(y))));
  }
  void Quit(pid_t pid) {
    x_->Sh("xdotool mouseup 3 keyup ctrl mousemove 800 200 sleep 0.3 key ctrl+q");
    EXPECT_EQ(Wait(pid, 40), 0);
  }
};

// Paused, the overlay said "0.0 N" while pulling (no tick had applied the spring); it now says
// the spring's force at the drawn pose. Then Space: at the default stiffness the pulled arm
// visibly leaves its path (the tip over 5 mm off it after 1.5 s). At 200 N/m it stayed 0.007 mm
// off (the controller holds the arm against 8 N), at 1000 N/m 0.03 mm (39 N), at 5000 N/m 31 mm.
TEST_F(GuiGrab, PausedPullSaysItsForceAndTheForearmFollowsWhenRun) {
  const double kVisibleMm = 5.0;  // ~3 px at the default view; 200 N/m gave 0.007 mm
  pid_t pid = 0;
  json m = StartPaused(&pid);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  ASSERT_TRUE(m["paused"].get<bool>());
  const auto [x, y] = Body(m, "link4");  // r7f_arm.urdf: link4 is the forearm
  ASSERT_GE(x, 0) << m.dump();
  Move(x, y);
  Sleep(0.2);
  x_->Sh("xdotool keydown ctrl mousedown 3");
  Sleep(0.2);
  for (int k = 1; k <= 6; ++k) {  // 60 px to the left, the forearm held
    Move(x - 10 * k, y);
    Sleep(0.08);
  }
  x_->Sh("xdotool keyup ctrl");
  m = WaitFor(5, [](const json& j) { return j["grab_force_shown_N"].get<double>() > 1.0; });
  const double shown = m["grab_force_shown_N"].get<double>();
  std::cout << "paused, pulling body " << m["grab_body"] << ": the overlay says " << shown
            << " N; the loop's last tick " << m["link_force_N"] << " N\n";
  EXPECT_TRUE(m["grabbing"].get<bool>());
  EXPECT_GT(shown, 1.0) << "paused, the pull shows no force";
  EXPECT_EQ(m["link_body"].get<int>(), -1) << "no tick ran: the loop applied nothing yet";
  EXPECT_TRUE(m["paused"].get<bool>());
  const double t_run = m["t"].get<double>();
  x_->Sh("xdotool key space");  // run, the button still down
  m = WaitFor(10, [&](const json& j) { return j["t"].get<double>() > t_run + 1.5; });
  const double e_mm = m["display"]["tip_error_mm"].get<double>();
  std::cout << "after 1.5 s of run pulled: tip " << e_mm << " mm off its path; force "
            << m["link_force_N"] << " N\n";
  EXPECT_EQ(m["link_body"].get<int>(), m["grab_body"].get<int>());
  EXPECT_GT(e_mm, kVisibleMm) << "the pulled arm does not visibly move";
  Quit(pid);
}

// A Ctrl + right-drag on empty space leaves the camera where it was (it panned before) and the
// overlay says no link is there; one a few pixels beside the thin (4 cm) forearm, where the
// cursor's own ray misses it, grabs it by a ray within the tolerance.
TEST_F(GuiGrab, CtrlRightClickBesideTheForearmGrabsItAndNeverPans) {
  pid_t pid = 0;
  json m = StartPaused(&pid);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  const json cam = m["camera"];
  const json& v = m["view"];
  // Empty: near the view's right edge, a third of the way down (the arm stands in the middle).
  const double ex = v[2].get<double>() - 40,
               ey = v[1].get<double>() + (v[3].get<double>() - v[1].get<double>()) / 3;
  Move(ex, ey);
  Sleep(0.2);
  x_->Sh("xdotool keydown ctrl mousedown 3");
  for (int k = 1; k <= 5; ++k) {
    Move(ex - 10 * k, ey + 8 * k);
    Sleep(0.08);
  }
  m = WaitFor(3, [](const json& j) { return j["grab_missed"].get<bool>(); });
  EXPECT_TRUE(m["grab_missed"].get<bool>()) << "something grabbed at an empty spot";
  EXPECT_FALSE(m["grabbing"].get<bool>());
  x_->Sh("xdotool mouseup 3 keyup ctrl");
  Sleep(0.5);
  m = ReadJson(P("map.json"));
  EXPECT_EQ(m["camera"], cam) << "a missed Ctrl + right-drag moved the camera";
  // Beside the forearm: from its middle (link4's drawn centre) off its axis (towards the wrist,
  // link5) by its radius in pixels and 7 more.
  const auto [fx, fy] = Body(m, "link4");
  const auto [wx, wy] = Body(m, "link5");
  ASSERT_GE(fx, 0);
  ASSERT_GE(wx, 0);
  const double len = std::hypot(wx - fx, wy - fy);  // half the forearm, 0.134 m, foreshortened
  ASSERT_GT(len, 10.0);
  const double nx = -(wy - fy) / len, ny = (wx - fx) / len;
  const double off = 0.02 * len / 0.134 + 7.0;
  Move(fx + off * nx, fy + off * ny);
  Sleep(0.2);
  x_->Sh("xdotool keydown ctrl mousedown 3");
  m = WaitFor(3, [](const json& j) { return j["grabbing"].get<bool>(); });
  std::cout << "beside the forearm by " << off << " px: grabbing " << m["grabbing"] << " body "
            << m["grab_body"] << " by a ray " << m["grab_pick_px"] << " px from the cursor\n";
  EXPECT_TRUE(m["grabbing"].get<bool>()) << "a click beside the forearm missed it";
  EXPECT_EQ(m["grab_body"].get<int>(), 3) << "link4 is body 3";
  EXPECT_GT(m["grab_pick_px"].get<double>(), 0.0) << "the cursor's own ray hit: not beside it";
  Quit(pid);
}

}  // namespace
