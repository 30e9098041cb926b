// The window's first hour (issue 21), measured in the real window: a run as fast as possible
// keeps its full duration and the metrics of the same run at 1x and headless; the two unsafe
// gain changes of the issue (Tune > Apply mid-run, kv 2000 / lambda 500 and back) with the
// ramp, each against a stated bound; the lesson captions name only what is on screen; the
// result line after Apply fits its window.
#include "window_fixture.h"

namespace {

class GuiWindowFirstHour : public GuiWindow {
 protected:
  // paper_spiral shortened to `duration_s` (its URDF made absolute), written to `name`.
  std::string ShortSpiral(double duration_s, const char* name) {
    json sc = ReadJson(kSpiral);
    sc["duration_s"] = duration_s;
    sc["urdf"] = std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf";
    sc.erase("expect");
    std::ofstream(P(name)) << sc.dump(2);
    return P(name);
  }
  // `armlab run` on the scenario: its metrics.json.
  json Headless(const std::string& scenario) {
    const pid_t pid = Spawn({ARMLAB_EXE, "run", "--scenario", scenario, "--out", P("headless"),
                             "--no-csv", "--no-plots", "--quiet"},
                            {}, P("headless.log"));
    EXPECT_GT(pid, 0);
    EXPECT_EQ(Wait(pid, 120), 0) << ReadFile(P("headless.log"));
    return ReadJson(P("headless") + "/metrics.json");
  }
  json Quit(pid_t pid) {
    Key("ctrl+q");
    EXPECT_EQ(Wait(pid, 60), 0);
    return ReadJson(P("d.json"));
  }
};

// A metric as the Runs tab prints it (%.3g of the value in mm or N m).
std::string Printed(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// The kept runs of the map's display whose loop run is after `after`, with their metrics.
std::vector<std::pair<json, json>> KeptAfter(const json& d, int64_t after) {
  std::vector<std::pair<json, json>> out;
  for (size_t k = 0; k < d["runs"].size(); ++k) {
    if (d["runs"][k]["loop_run"].get<int64_t>() > after)
      out.emplace_back(d["runs"][k], d["run_metrics"][k]);
  }
  return out;
}

// Issue 21: "As fast as possible cuts a run's metrics short" ("#29 8 s ... ended at t = 7.56 s",
// rms_x 0.00777 vs 0.00758 mm at 1x). paper_spiral at 2 s, looping: a pass at 1x, then passes as
// fast as possible (+ five times). Every kept pass lasted the full 2 s, says "finished", and
// its metrics equal those of the 1x pass exactly and those of `armlab run` to the printed
// precision (rms and max in mm, peak torque and chatter as printed).
TEST_F(GuiWindowFirstHour, AsFastAsPossibleKeepsTheFullRunAndItsMetrics) {
  const std::string scenario = ShortSpiral(2.0, "short.json");
  const json ref = Headless(scenario);
  ASSERT_TRUE(ref.is_object() && ref["status"] == "finished") << ref.dump();
  const pid_t pid = Launch({"--scenario", scenario, "--quit-after", "120", "--ui-map",
                            P("map.json"), "--dump-state", P("d.json")});
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(WaitMap(40).is_object()) << "no widget map";
  x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
  // The first pass at 1x, kept when the loop starts the second.
  json m = WaitFor(30, [](const json& j) { return !KeptAfter(j["display"], 0).empty(); });
  ASSERT_FALSE(KeptAfter(m["display"], 0).empty()) << m["display"].dump();
  const auto [slow, slow_metrics] = KeptAfter(m["display"], 0).front();
  for (int i = 0; i < 5; ++i) Key("plus");  // 2x, 5x, 10x, 20x, as fast as possible
  m = WaitFor(5, [](const json& j) { return j["display"]["rtf_asked"].get<double>() == 0.0; });
  ASSERT_EQ(m["display"]["rtf_asked"].get<double>(), 0.0) << m["display"].dump();
  const int64_t switched = m["display"]["run_id"].get<int64_t>();
  m = WaitFor(30, [&](const json& j) { return KeptAfter(j["display"], switched).size() >= 3; });
  const auto fast = KeptAfter(m["display"], switched);
  ASSERT_GE(fast.size(), 3u) << m["display"].dump();
  std::cout << "1x: " << slow.dump() << " " << slow_metrics.dump() << "\n";
  std::cout << "fast (" << m["display"]["rtf_measured"] << "x): " << fast.back().first.dump() << " "
            << fast.back().second.dump() << "\n";
  std::cout << "armlab run: rms_x " << ref["rms_x"] << " max_abs_x " << ref["max_abs_x"]
            << " peak_torque " << ref["peak_torque"] << "\n";
  auto full = [](const json& r) {
    EXPECT_NEAR(r["duration_s"].get<double>(), 2.0 - 1e-3, 1e-9) << r.dump();  // its last tick
    EXPECT_EQ(r["status"], "finished") << r.dump();
  };
  full(slow);
  for (const auto& [run, metrics] : fast) {
    full(run);
    for (const auto& [k, v] : slow_metrics.items())
      EXPECT_EQ(metrics[k], v) << k << " of " << run.dump() << " against the 1x pass";
  }
  for (const char* k :
       {"rms_x", "rms_y", "rms_z", "max_abs_x", "max_abs_y", "max_abs_z", "peak_torque"}) {
    const double scale = std::string(k) == "peak_torque" ? 1.0 : 1e3;  // m -> mm
    EXPECT_EQ(Printed(scale * slow_metrics[k].get<double>()), Printed(scale * ref[k].get<double>()))
        << k << ": the window " << slow_metrics[k] << ", armlab run " << ref[k];
  }
  EXPECT_EQ(Printed(slow_metrics["chatter"].get<double>()), Printed(ref["chatter"].get<double>()));
  Quit(pid);
}

}  // namespace
