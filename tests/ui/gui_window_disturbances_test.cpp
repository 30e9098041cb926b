// The Disturbances tab draws its sliders from the fields' one declaration
// (ui/exchange/disturbance.h): a slider dragged past its right end sets the declared maximum, one
// dragged past its left end the declared minimum, and the session reports them under the
// declared names (the state dump).
#include "ui/exchange/disturbance.h"
#include "window_fixture.h"

namespace {

using armlab::ui::Disturbance;
using armlab::ui::Info;

class GuiWindowDisturbances : public GuiWindow {
 protected:
  // Drags the slider `name` of the widget map from inside its left end to `to_x` (pixels).
  void DragFromLeft(const json& m, const std::string& name, int to_x) {
    ASSERT_TRUE(m["widgets"].contains(name)) << m.dump();
    const json r = m["widgets"][name];
    const int y = static_cast<int>((r[1].get<double>() + r[3].get<double>()) / 2);
    const int xa = static_cast<int>(r[0].get<double>()) + 3;
    x_->Sh("xdotool mousemove " + std::to_string(xa) + " " + std::to_string(y));
    Sleep(0.15);
    x_->Sh("xdotool mousedown 1");
    Sleep(0.15);
    for (int k = 1; k <= 6; ++k) {
      x_->Sh("xdotool mousemove " + std::to_string(xa + (to_x - xa) * k / 6) + " " +
             std::to_string(y));
      Sleep(0.08);
    }
    x_->Sh("xdotool mouseup 1");
    Sleep(0.4);
  }
};

TEST_F(GuiWindowDisturbances, SlidersReachTheDeclaredEndsOfTheirRanges) {
  // Quit by Ctrl+Q after the drags (a --quit-after of 14 s could end the app before them on a
  // loaded host); 90 s only bounds a hang.
  const pid_t pid = Launch({"--scenario", kSpiral, "--quit-after", "90", "--ui-map", P("map.json"),
                            "--dump-state", P("d.json"), "--screenshot", P("dist.png")});
  ASSERT_GT(pid, 0);
  json m = WaitMap(40);
  ASSERT_TRUE(m.is_object()) << "no widget map";
  ASSERT_TRUE(m["widgets"].contains("tab:disturbances"));
  Click(m["widgets"]["tab:disturbances"]);
  Sleep(0.6);
  m = ReadJson(P("map.json"));
  // The tip force's magnitude past its right end (into the 3D view: the drag keeps the slider).
  ASSERT_NO_FATAL_FAILURE(
      DragFromLeft(m, "force_magnitude", static_cast<int>(m["view"][0].get<double>()) + 80));
  // The grab stiffness (a log slider, below the tab's fold: scrolled to) past its left end.
  x_->Sh("xdotool mousemove 150 " +
         std::to_string(static_cast<int>(m["widgets"]["force_magnitude"][1].get<double>())));
  for (int k = 0; k < 10; ++k) {
    x_->Sh("xdotool click 5");
    Sleep(0.05);
  }
  m = WaitFor(5, [](const json& j) {
    const json& g = j["widgets"]["grab_stiffness"];
    return g.is_array() && g[3].get<double>() <= g[7].get<double>();  // inside its clip
  });
  ASSERT_NO_FATAL_FAILURE(DragFromLeft(m, "grab_stiffness", 1));
  json d;
  ASSERT_NO_FATAL_FAILURE(Quit(pid, &d));
  const auto& magnitude = Info(Disturbance::kForceMagnitude);
  const auto& stiffness = Info(Disturbance::kGrabStiffness);
  ASSERT_TRUE(d["disturbances"].contains(magnitude.name)) << d.dump();
  EXPECT_EQ(d["disturbances"][magnitude.name].get<double>(), magnitude.max) << d.dump();
  EXPECT_EQ(d["disturbances"][stiffness.name].get<double>(), stiffness.min) << d.dump();
  // The screenshot shows the tab (not a blank frame).
  Image img;
  ASSERT_TRUE(img.Load(P("dist.png")));
  double sd = 0;
  int colourful = 0;
  img.Stats(0, 0, 340, 600, &sd, &colourful);
  EXPECT_GT(sd, 10.0);
}

}  // namespace
