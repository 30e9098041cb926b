// The ghost arm of the measured joints (the robot link's) in the 3D view stands above the floor
// grid and shows where (issue 21: "stands through the floor grid"). On paper_spiral the link
// clamps q_d to the real joint limits (r_shoulder_p by up to 2.84 rad), so the real arm, and its
// ghost, hangs at its side from the shoulder, the D-H base frame, 0.3 m down and towards the
// camera: translucent over the grid, with nothing to say how high it is, it looked stuck in the
// floor; and some poses within those limits hang 0.57 m down, below the grid's fixed 0.55 m.
// Now the grid is under the lowest point the arm reaches within its limits (ui/viewport.h
// FloorBelow; tests/ui/floor_test.cpp) and both arms cast a shadow on it, the ghost's in a dim
// orange.
#include "window_fixture.h"

namespace {

class GuiWindowGhost : public GuiWindow {
 protected:
  // Connect to the emulated robot, Execute mode, servo on, Execute q_d(t): the map once it runs.
  json Execute(json m) {
    Click(m["widgets"]["tab:link"]);
    m = WaitFor(5, [](const json& j) { return j["widgets"].contains("link_connect"); });
    Click(m["widgets"]["link_connect"]);
    m = WaitFor(20, [](const json& j) {
      return j["link_state"] == "connected" && j["widgets"].contains("link_mode:execute");
    });
    Click(m["widgets"]["link_mode:execute"]);
    Click(m["widgets"]["link_servo"]);
    m = WaitFor(20, [](const json& j) {
      return j["link_state"] == "enabled" && j["widgets"].contains("link_execute");
    });
    Click(m["widgets"]["link_execute"]);
    return WaitFor(20, [](const json& j) {
      return j["display"]["link"]["execute_phase"] == "running" && !j["ghost_lowest_z"].empty();
    });
  }
};

// Every body of both arms, the live one and the measured ghost, has its lowest point above the
// grid's plane, while the execution runs and once it is done (the ghost hangs more than 0.2 m
// under the base: the real arm's pose, clamped at its limits); looked at from above (a left-drag
// orbits the camera), the ghost casts its shadow on the floor.
TEST_F(GuiWindowGhost, MeasuredGhostAndArmStandAboveTheFloorGrid) {
  json m;
  ASSERT_NO_FATAL_FAILURE(Open({"--scenario", kSpiral, "--quit-after", "120", "--ui-map",
                                P("map.json"), "--dump-state", P("d.json")},
                               &m));
  m = Execute(m);
  ASSERT_TRUE(m.is_object() && m["display"]["link"]["execute_phase"] == "running")
      << (m.is_object() ? m["display"]["link"].dump() : "no widget map");
  EXPECT_EQ(m["display"]["link"]["ghost_label"]["text"], "measured");
  auto check = [](const json& map, const char* when) {
    const double floor = map["floor_z"].get<double>();
    double ghost_lowest = 1e9;
    ASSERT_EQ(map["ghost_lowest_z"].size(), 6u) << when << ": " << map["ghost_lowest_z"].dump();
    for (size_t i = 0; i < map["ghost_lowest_z"].size(); ++i) {
      const double z = map["ghost_lowest_z"][i].get<double>();
      EXPECT_GT(z, floor) << when << ": ghost body " << i << " through the floor grid";
      ghost_lowest = std::min(ghost_lowest, z);
    }
    ASSERT_EQ(map["arm_lowest_z"].size(), 6u) << when;
    for (size_t i = 0; i < map["arm_lowest_z"].size(); ++i)
      EXPECT_GT(map["arm_lowest_z"][i].get<double>(), floor) << when << ": arm body " << i;
    EXPECT_LT(ghost_lowest, -0.2) << when << ": the clamped real pose hangs at the arm's side";
    std::cout << when << ": floor grid at z = " << floor << " m, the ghost's lowest point "
              << ghost_lowest << " m; ghost " << map["ghost_lowest_z"].dump() << ", arm "
              << map["arm_lowest_z"].dump() << "\n";
  };
  Sleep(1.0);
  m = ReadJson(P("map.json"));
  check(m, "running");
  const std::string scenario_view = Screenshot();  // the scenario's camera, for the eye
  // Left-drag down over the 3D view: the camera looks down on the floor under the arms (the
  // scenario's camera, 20 degrees down, frames the arm and the floor behind it).
  const double elevation = m["camera"][4].get<double>();
  x_->Sh("xdotool mousemove 800 160");
  Sleep(0.3);
  x_->Sh("xdotool mousedown 1");
  Sleep(0.2);
  for (int y = 170; y <= 250; y += 10) {
    x_->Sh("xdotool mousemove 800 " + std::to_string(y));
    Sleep(0.12);
  }
  x_->Sh("xdotool mouseup 1");
  m = WaitFor(5, [&](const json& j) { return j["camera"][4].get<double>() > elevation + 0.5; });
  ASSERT_GT(m["camera"][4].get<double>(), elevation + 0.5) << "the drag did not orbit";
  const std::string running = Screenshot();
  EXPECT_FALSE(running.empty()) << "F12 wrote no screenshot";
  // The ghost's shadow on the floor: pixels of its dim orange (ui/viewport.h ghost_shadow_rgba,
  // opaque and unlit) in the 3D view.
  auto shadow_px = [&m](const std::string& png) {
    Image img;
    if (png.empty() || !img.Load(png)) return -1;
    const json& v = m["view"];
    int n = 0;
    for (int y = std::max(0, v[1].get<int>()); y < std::min(img.h, v[3].get<int>()); ++y) {
      for (int x = std::max(0, v[0].get<int>()); x < std::min(img.w, v[2].get<int>()); ++x) {
        const unsigned char* p = &img.rgb[(static_cast<size_t>(y) * img.w + x) * 3];
        n += std::abs(p[0] - 66) <= 6 && std::abs(p[1] - 41) <= 6 && std::abs(p[2] - 15) <= 6;
      }
    }
    return n;
  };
  const int shadow_running = shadow_px(running);
  m = WaitFor(40, [](const json& j) { return j["display"]["link"]["execute_phase"] == "done"; });
  ASSERT_EQ(m["display"]["link"]["execute_phase"], "done") << m["display"]["link"].dump();
  Sleep(0.5);
  m = ReadJson(P("map.json"));
  check(m, "done");
  const std::string done = Screenshot();
  EXPECT_FALSE(done.empty()) << "F12 wrote no screenshot";
  const int shadow_done = shadow_px(done);
  std::cout << "the ghost's shadow: " << shadow_running << " pixels while running, " << shadow_done
            << " once done\n";
  EXPECT_GT(shadow_running, 200) << "the ghost casts no shadow on the floor";
  EXPECT_GT(shadow_done, 200) << "the ghost casts no shadow on the floor";
  std::cout << "screenshots (ARMLAB_UI_KEEP=1 keeps them): " << scenario_view << " " << running
            << " " << done << "\n";
  x_->Sh("xdotool mousemove 800 200");
  Sleep(0.3);
  json dump;
  Quit(app_, &dump);
}

}  // namespace
