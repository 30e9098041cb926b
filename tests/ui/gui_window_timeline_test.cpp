// The timeline under the scopes (issue 20 item 1) through real input under Xvfb: paper_spiral
// (rbf_ndo) runs past its 10 N force step at t = 2 s; a drag of the timeline pauses and shows a
// moment before the step; Left / Right step one snapshot; kv is typed into its slider; Branch
// runs on from that moment; the abandoned continuation is kept in the Runs tab, pinned, and
// drawn as the ghost in the scopes beside the new trace; both runs carry their event metrics.
#include "window_fixture.h"

namespace {

double Num(const json& j, const char* key) { return j["display"]["timeline"][key].get<double>(); }

// The pixels of a drag of the slider `r` from its grab (at fraction `from` of its width) to
// fraction `to`, in steps, with the button held.
void DragSlider(const Xvfb& x, const json& r, double from, double to) {
  const double x0 = r[0].get<double>(), x1 = r[2].get<double>();
  const int y = static_cast<int>((r[1].get<double>() + r[3].get<double>()) / 2);
  auto at = [&](double f) { return std::to_string(static_cast<int>(x0 + f * (x1 - x0))); };
  x.Sh("xdotool mousemove " + at(from) + " " + std::to_string(y));
  Sleep(0.15);
  x.Sh("xdotool mousedown 1");
  Sleep(0.15);
  for (int k = 1; k <= 6; ++k) {
    x.Sh("xdotool mousemove " + at(from + (to - from) * k / 6) + " " + std::to_string(y));
    Sleep(0.1);
  }
  Sleep(0.2);
  x.Sh("xdotool mouseup 1");
  Sleep(0.3);
}

// The fixture under its own name: gtest wants one fixture class per suite name, and each test
// file has its own copy of GuiWindow (window_fixture.h is in an unnamed namespace).
class GuiWindowTimeline : public GuiWindow {};

TEST_F(GuiWindowTimeline, TimelineDragBranchWithANewKvKeepsTheAbandonedRunAsAGhost) {
  // A 3 s plot window (gui.json), so that the branch and the step fill the scopes.
  fs::create_directories(P("config"));
  std::ofstream(P("config") + "/gui.json") << R"({"plot_window_s": 3, "welcome_seen": true})";
  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "120", "--ui-map",
                                 P("map.json"), "--dump-state", P("d.json")},
                                &m)));
  const pid_t pid = app_;
  ASSERT_TRUE(m["widgets"].contains("timeline")) << m.dump();
  ASSERT_TRUE(m["widgets"].contains("branch"));
  // Past the force step at 2 s and its recovery.
  m = WaitFor(30, [](const json& j) { return j["display"]["t"].get<double>() > 2.8; });
  ASSERT_GT(m["display"]["t"].get<double>(), 2.8) << m.dump();
  ASSERT_GT(Num(m, "count"), 250) << "a snapshot every 10 ms";
  EXPECT_LT(Num(m, "t_oldest"), 0.05);

  // Drag the timeline from its grab (the live end) back to about 1.5 s of the span.
  const double lo = Num(m, "t_oldest"), hi = Num(m, "t_newest");
  DragSlider(*x_, m["widgets"]["timeline"], 0.995, (1.5 - lo) / (hi - lo));
  m = WaitFor(5, [](const json& j) { return j["display"]["timeline"]["back"].get<bool>(); });
  ASSERT_TRUE(m["display"]["timeline"]["back"].get<bool>()) << m.dump();
  EXPECT_TRUE(m["paused"].get<bool>());
  const double shown = Num(m, "t_shown");
  EXPECT_GT(shown, 1.0);
  EXPECT_LT(shown, 1.95) << "the moment shown is before the step at 2 s";
  const double live_t = m["display"]["t"].get<double>();
  EXPECT_GT(live_t, 2.8) << "the session stays where it was while a moment is shown";
  const std::string before = Screenshot();  // the scopes with the cursor, before any pin
  ASSERT_FALSE(before.empty()) << "F12 wrote no screenshot";

  // Left twice, Right once: 20 ms back, 10 ms on.
  Key("Left");
  Sleep(0.3);
  Key("Left");
  m = WaitFor(5,
              [&](const json& j) { return std::fabs(Num(j, "t_shown") - (shown - 0.02)) < 1e-6; });
  EXPECT_NEAR(Num(m, "t_shown"), shown - 0.02, 1e-6) << m.dump();
  Key("Right");
  m = WaitFor(5,
              [&](const json& j) { return std::fabs(Num(j, "t_shown") - (shown - 0.01)) < 1e-6; });
  EXPECT_NEAR(Num(m, "t_shown"), shown - 0.01, 1e-6) << m.dump();
  EXPECT_TRUE(m["display"]["timeline"]["back"].get<bool>()) << "Right steps a snapshot, not a tick";
  EXPECT_EQ(m["display"]["t"].get<double>(), live_t);
  const double t_branch = shown - 0.01;

  // kv typed into its slider (Ctrl+click, the value, Enter): 200 -> 40.
  ASSERT_TRUE(m["widgets"].contains("param:kv")) << m.dump();
  const double kv0 = m["params"]["kv"][0].get<double>();
  TypeInto(m["widgets"]["param:kv"], "40");
  m = WaitFor(5, [](const json& j) { return j["params"]["kv"][0].get<double>() == 40.0; });
  ASSERT_EQ(m["params"]["kv"][0].get<double>(), 40.0) << "kv was " << kv0 << ": " << m.dump();
  EXPECT_TRUE(m["display"]["timeline"]["back"].get<bool>()) << "a gain change keeps the moment";

  // Branch: the run goes on from the moment shown.
  Click(m["widgets"]["branch"]);
  m = WaitFor(5,
              [](const json& j) { return j["display"]["timeline"]["branches"].get<int>() == 1; });
  ASSERT_EQ(m["display"]["timeline"]["branches"].get<int>(), 1) << m.dump();
  EXPECT_NEAR(Num(m, "branch_t"), t_branch, 1e-6);
  EXPECT_FALSE(m["paused"].get<bool>());
  EXPECT_GE(m["display"]["t"].get<double>(), t_branch);
  EXPECT_LT(m["display"]["t"].get<double>(), t_branch + 1.0) << "it runs on from the branch";
  const json runs = m["display"]["runs"];
  ASSERT_EQ(runs.size(), 1u) << m.dump();
  EXPECT_NE(runs[0]["label"].get<std::string>().find("abandoned after"), std::string::npos);
  EXPECT_EQ(m["display"]["pinned"].get<int>(), runs[0]["id"].get<int>());
  // The abandoned continuation: from the branch to where the live run was, with the step's event.
  EXPECT_NEAR(runs[0]["duration_s"].get<double>(), live_t, 0.05);
  EXPECT_NEAR(runs[0]["samples"].get<double>(), (live_t - t_branch) * 1000, 60);
  const json ev0 = m["display"]["run_events"][0];
  ASSERT_GE(ev0.size(), 1u) << m.dump();
  EXPECT_EQ(ev0[0]["kind"], "force_step_on");
  EXPECT_NEAR(ev0[0]["t_s"].get<double>(), 2.0, 1e-9);
  EXPECT_GT(ev0[0]["peak_deviation_m"].get<double>(), 0.0);
  EXPECT_GT(ev0[0]["iae_m_s"].get<double>(), 0.0);

  // The new run past the step: the Runs tab compares its event with the pinned one's.
  Click(m["widgets"]["tab:runs"]);
  m = WaitFor(20, [](const json& j) { return j["display"]["t"].get<double>() > 2.9; });
  ASSERT_GT(m["display"]["t"].get<double>(), 2.9) << m.dump();
  Key("space");
  m = WaitFor(5, [](const json& j) { return j["paused"].get<bool>(); });
  ASSERT_TRUE(m["paused"].get<bool>());
  Sleep(0.5);
  m = ReadJson(P("map.json"));
  int event_rows = 0;
  for (const auto& row : m["display"]["runs_table"]) {
    const std::string name = row[0], mark = row[3];
    if (name.rfind("force_step_on 2 s: ", 0) != 0) continue;
    ++event_rows;
    EXPECT_TRUE(mark.find("better") != std::string::npos ||
                mark.find("worse") != std::string::npos || mark.find("same") != std::string::npos)
        << name << ": " << mark;
  }
  EXPECT_EQ(event_rows, 7) << "seven figures of the step against the pinned run: "
                           << m["display"]["runs_table"].dump();
  const std::string after = Screenshot();  // the abandoned continuation's ghost, the new trace
  ASSERT_FALSE(after.empty()) << "F12 wrote no screenshot";

  // Backspace keeps the branched run too: both rows, each with its events.
  Key("BackSpace");
  m = WaitFor(5, [](const json& j) { return j["display"]["runs"].size() == 2; });
  ASSERT_EQ(m["display"]["runs"].size(), 2u) << m.dump();
  EXPECT_NE(m["display"]["runs"][1]["label"].get<std::string>().find("branched at"),
            std::string::npos);
  const json ev1 = m["display"]["run_events"][1];
  ASSERT_GE(ev1.size(), 1u) << m.dump();
  EXPECT_EQ(ev1[0]["kind"], "force_step_on");
  EXPECT_NE(ev1[0]["peak_deviation_m"].get<double>(), ev0[0]["peak_deviation_m"].get<double>())
      << "kv 40 against kv " << kv0 << " responds otherwise to the step";
  json d;
  ASSERT_NO_FATAL_FAILURE(Quit(pid, &d));
  EXPECT_EQ(d["gains"]["kv"].get<double>(), 40.0);

  Image a, b;
  ASSERT_TRUE(a.Load(before));
  ASSERT_TRUE(b.Load(after));
  int live_a = 0, ghost_a = 0, live_b = 0, ghost_b = 0;
  CartesianTraces(a, m, &live_a, &ghost_a);
  CartesianTraces(b, m, &live_b, &ghost_b);
  std::cout << "Cartesian error scope pixels: before the branch live " << live_a << " ghost "
            << ghost_a << "; after it live " << live_b << " ghost " << ghost_b << "\n"
            << "screenshot after the branch: " << after << "\n";
  EXPECT_GT(live_a, 150);
  // Before the branch, the only ghost-coloured pixels are blends where the live x, y and z
  // traces cross (measured 15-40 against 1479-1714 live ones).
  EXPECT_LT(ghost_a, live_a / 20) << "ghost-coloured pixels before the branch";
  EXPECT_GT(live_b, 150) << "the new trace";
  EXPECT_GT(ghost_b, 60) << "the abandoned continuation's ghost";
  EXPECT_GT(ghost_b, 2 * ghost_a) << "the abandoned continuation's ghost";
}

}  // namespace
