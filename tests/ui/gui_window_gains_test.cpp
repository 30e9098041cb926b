// Safe gain changes in the real window (issue 21): a gain set loaded while the run is under way,
// or a slider jump past 2x, asks "apply now" (ramped) or "at the next reset" (held by the loop
// until its reset); small slider moves go at once. Checked in the widget map (the gains the
// controller runs, `gains_applied`, and those held, `gains_pending`) and the state dump. And the
// robot link's Execute read-outs on the paper arm (the real joint limits, "execute: done").
#include "window_fixture.h"

namespace {

class GuiGains : public GuiWindow {
 protected:
  // The spiral started (*pid), its Controller tab open, its gains drawn; the map.
  json OpenController(pid_t* pid) {
    *pid = Launch({"--scenario", kSpiral, "--quit-after", "60", "--ui-map", P("map.json"),
                   "--dump-state", P("d.json")});
    EXPECT_GT(*pid, 0);
    json m = WaitMap(40);
    EXPECT_TRUE(m.is_object()) << "no widget map";
    if (!m.is_object()) return m;
    x_->Sh("xdotool windowfocus " + Win() + " 2>/dev/null");
    Click(m["widgets"]["tab:controller"]);
    return WaitFor(5, [](const json& j) { return j["widgets"].contains("load_gains"); });
  }
  // A gain file of the running controller (rbf_ndo on the spiral): lambda, kv and ndo_c times
  // `k` of what the map shows; its JSON.
  json WriteGains(const json& m, double k, const char* name) {
    json set = {{"controller", "rbf_ndo"}, {"gains", json::object()}};
    for (const char* g : {"lambda", "kv", "ndo_c"}) {
      set["gains"][g] = k * m["gains_applied"][g].get<double>();
    }
    std::ofstream(P(name)) << set.dump(2);
    return set;
  }
  json WaitOffer() {
    return WaitFor(5, [](const json& j) { return j["widgets"].contains("gains_apply_at_reset"); });
  }
  json Quit(pid_t pid) {
    x_->Sh("xdotool mousemove 800 200");
    Sleep(0.3);
    x_->Sh("xdotool key ctrl+q");
    EXPECT_EQ(Wait(pid, 40), 0);
    return ReadJson(P("d.json"));
  }
};

bool Runs(const json& m, const json& set) {
  for (const auto& [name, value] : set["gains"].items()) {
    if (m["gains_applied"][name].get<double>() != value.get<double>()) return false;
  }
  return true;
}

// A gains file loaded mid-run, "at the next reset": the popup asks first; the controller keeps
// its gains while the run goes on (held, shown as pending), and Backspace's reset applies them
// (the note says so); the state dump then has the file's gains.
TEST_F(GuiGains, GainFileAtTheNextResetKeepsTheGainsUntilTheReset) {
  pid_t pid = 0;
  json m = OpenController(&pid);
  ASSERT_TRUE(m["widgets"].contains("gains_path")) << m.dump();
  const json before = m["gains_applied"];
  const json set = WriteGains(m, 1.5, "g.json");
  LoadGains(m, P("g.json"));
  m = WaitOffer();
  ASSERT_TRUE(m["widgets"].contains("gains_apply_now")) << "no choice offered: " << m.dump();
  EXPECT_TRUE(Runs(m, json{{"gains", before}})) << "applied before the choice";
  Click(m["widgets"]["gains_apply_at_reset"]);
  m = WaitFor(5, [&](const json& j) { return j["gains_pending"].size() == set["gains"].size(); });
  ASSERT_EQ(m["gains_pending"].size(), set["gains"].size()) << m.dump();
  EXPECT_FALSE(m["widgets"].contains("gains_apply_now")) << "the popup stays open";
  const double t0 = m["t"].get<double>();
  for (const auto& [name, value] : set["gains"].items()) {
    EXPECT_EQ(m["gains_pending"][name].get<double>(), value.get<double>()) << name;
  }
  // A second of run later: still the old gains, still held.
  m = WaitFor(10, [&](const json& j) { return j["t"].get<double>() > t0 + 1.0; });
  ASSERT_GT(m["t"].get<double>(), t0 + 1.0) << "the run stood still";
  EXPECT_TRUE(Runs(m, json{{"gains", before}})) << m["gains_applied"].dump();
  EXPECT_EQ(m["gains_pending"].size(), set["gains"].size());
  std::cout << "held over t = " << t0 << " .. " << m["t"].get<double>()
            << " s: " << m["display"]["gains_note"].get<std::string>() << "\n";
  Key("BackSpace");
  m = WaitFor(5, [&](const json& j) { return Runs(j, set) && j["gains_pending"].empty(); });
  EXPECT_TRUE(Runs(m, set)) << m["gains_applied"].dump();
  EXPECT_TRUE(m["gains_pending"].empty());
  const std::string note = m["display"]["gains_note"].get<std::string>();
  EXPECT_NE(note.find("applied at the reset"), std::string::npos) << note;
  std::cout << "after Backspace: " << note << "\n";
  const json d = Quit(pid);
  ASSERT_TRUE(d.is_object());
  for (const auto& [name, value] : set["gains"].items()) {
    EXPECT_EQ(d["gains"][name].get<double>(), value.get<double>()) << name;
  }
  EXPECT_FALSE(d.contains("gains_pending_reset")) << d.dump();
}

// Tune's Apply and Load gains go through one path (LoadGainSet): "apply now" ramps them over the
// ramp beside Load gains (0.2 s): after the ramp the controller runs the file's values, the
// note names the ramp, and the state dump has them.
TEST_F(GuiGains, GainFileAppliedNowEndsAtItsValuesAfterTheRamp) {
  pid_t pid = 0;
  json m = OpenController(&pid);
  ASSERT_TRUE(m["widgets"].contains("gains_path")) << m.dump();
  const json set = WriteGains(m, 0.7, "g.json");
  LoadGains(m, P("g.json"));
  m = WaitOffer();
  ASSERT_TRUE(m["widgets"].contains("gains_apply_now")) << "no choice offered: " << m.dump();
  Click(m["widgets"]["gains_apply_now"]);
  const json start =
      WaitFor(5, [](const json& j) { return !j["widgets"].contains("gains_offer"); });
  const double t0 = start["t"].get<double>();
  m = WaitFor(10, [&](const json& j) { return j["t"].get<double>() > t0 + 0.4 && Runs(j, set); });
  EXPECT_TRUE(Runs(m, set)) << m["gains_applied"].dump();
  EXPECT_TRUE(m["gains_pending"].empty());
  const std::string note = m["display"]["gains_note"].get<std::string>();
  EXPECT_NE(note.find("ramped over 0.2 s"), std::string::npos) << note;
  // Issue 21: the note names the file (not "restored from gui.json") and the gain-set combo
  // shows it (not "default").
  EXPECT_NE(note.find("from g.json"), std::string::npos) << note;
  EXPECT_EQ(m["display"]["gain_set_shown"], "g.json") << m["display"].dump();
  std::cout << note << "\n";
  const json d = Quit(pid);
  ASSERT_TRUE(d.is_object());
  for (const auto& [name, value] : set["gains"].items()) {
    EXPECT_EQ(d["gains"][name].get<double>(), value.get<double>()) << name;
  }
}

// A typed value 1.2x the gain goes at once; one 3x asks first (the controller keeps its kv
// while the popup is open), and "apply now" then ramps it there.
TEST_F(GuiGains, SliderJumpPastTwiceAsksFirst) {
  pid_t pid = 0;
  json m = OpenController(&pid);
  ASSERT_TRUE(m["widgets"].contains("param:kv")) << m.dump();
  const double kv = m["gains_applied"]["kv"].get<double>();
  char small[32], big[32];
  std::snprintf(small, sizeof small, "%.6g", 1.2 * kv);
  std::snprintf(big, sizeof big, "%.6g", 3.6 * kv);  // 3x the small one
  TypeInto(m["widgets"]["param:kv"], small);
  m = WaitFor(5, [&](const json& j) {
    return std::abs(j["gains_applied"]["kv"].get<double>() - std::stod(small)) < 1e-9;
  });
  EXPECT_NEAR(m["gains_applied"]["kv"].get<double>(), std::stod(small), 1e-9) << "not at once";
  EXPECT_FALSE(m["widgets"].contains("gains_offer")) << "a 1.2x move asked";
  TypeInto(m["widgets"]["param:kv"], big);
  m = WaitOffer();
  ASSERT_TRUE(m["widgets"].contains("gains_offer")) << "a 3x jump did not ask: " << m.dump();
  Sleep(0.5);
  m = ReadJson(P("map.json"));
  EXPECT_NEAR(m["gains_applied"]["kv"].get<double>(), std::stod(small), 1e-9)
      << "the jump went through before the choice";
  Click(m["widgets"]["gains_apply_now"]);
  m = WaitFor(5, [&](const json& j) {
    return std::abs(j["gains_applied"]["kv"].get<double>() - std::stod(big)) < 1e-9;
  });
  EXPECT_NEAR(m["gains_applied"]["kv"].get<double>(), std::stod(big), 1e-9);
  std::cout << "kv " << kv << " -> " << small << " at once, -> " << big
            << " asked: " << m["display"]["gains_note"].get<std::string>() << "\n";
  const json d = Quit(pid);
  ASSERT_TRUE(d.is_object());
  EXPECT_NEAR(d["gains"]["kv"].get<double>(), std::stod(big), 1e-9);
}

// The robot link on the paper arm (its D-H q_d through the mapping), Execute: the panel says what
// `armlab link --scenario` says of the same q_d (how far it leaves the real joint limits, the
// link clamps), and "execute: done" only once the execution has finished, never while it runs.
TEST_F(GuiGains, PaperArmExecuteSaysTheLimitsAndDoneOnlyAtTheEnd) {
  const pid_t cli =
      Spawn({ARMLAB_EXE, "link", "--device", "emu", "--scenario", kSpiral, "--mode", "execute"}, {},
            P("link.log"));
  ASSERT_GT(cli, 0);
  ASSERT_EQ(Wait(cli, 120), 0) << ReadFile(P("link.log"));
  const std::string log = ReadFile(P("link.log"));
  const std::string tag = "link: note: ";
  const size_t at = log.find(tag);
  ASSERT_NE(at, std::string::npos) << log;
  const std::string headless = log.substr(at + tag.size(), log.find('\n', at) - at - tag.size());

  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kSpiral, "--quit-after", "120", "--ui-map",
                                 P("map.json"), "--dump-state", P("d.json")},
                                &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["tab:link"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("link_connect"); });
  Click(m["widgets"]["link_connect"]);
  // Up to three tries through a watchdog alarm on a loaded host (the link holds, safely).
  json seen_running;
  std::vector<std::string> phases;  // as the maps showed them, in order
  bool done = false;
  for (int attempt = 0; attempt < 3 && !done; ++attempt) {
    m = WaitFor(20, [](const json& j) {
      return (j["link_state"] == "connected" && j["widgets"].contains("link_mode:execute")) ||
             j["link_state"] == "alarm";
    });
    if (m["link_state"] == "alarm") {
      Click(m["widgets"]["link_clear_alarm"]);
      continue;
    }
    Click(m["widgets"]["link_mode:execute"]);
    Click(m["widgets"]["link_servo"]);
    m = WaitFor(20, [](const json& j) {
      return (j["link_state"] == "enabled" && j["widgets"].contains("link_execute")) ||
             j["link_state"] == "alarm";
    });
    if (m["link_state"] != "enabled") continue;
    Click(m["widgets"]["link_execute"]);
    // Until the end: every map while it approaches or runs says it has not finished.
    const auto t0 = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(40)) {
      m = ReadJson(P("map.json"));
      if (!m.is_object() || !m.contains("display")) continue;
      const json& l = m["display"]["link"];
      if (phases.empty() || phases.back() != l["execute_phase"].get<std::string>())
        phases.push_back(l["execute_phase"].get<std::string>());
      if (l["execute_phase"] == "approach" || l["execute_phase"] == "running") {
        EXPECT_NE(l["message"], "execute: done") << "while " << l["execute_phase"];
        if (l["execute_phase"] == "running") seen_running = m;
      }
      if (l["execute_phase"] == "done" || m["link_state"] == "alarm") break;
      Sleep(0.1);
    }
    done = m["display"]["link"]["execute_phase"] == "done" && m["link_state"] != "alarm";
    if (!done) std::cout << "attempt " << attempt << ": " << m["display"]["link"].dump() << "\n";
    if (!done && m["link_state"] == "alarm" && m["widgets"].contains("link_clear_alarm")) {
      Click(m["widgets"]["link_clear_alarm"]);
      seen_running = json();
    }
  }
  ASSERT_TRUE(done) << "phases:" << [&] {
    std::string p;
    for (const auto& x : phases) p += " " + x;
    return p;
  }() << "\n" << m["display"]["link"].dump();
  std::string shown;
  for (const auto& p : phases) shown += " " + p;
  ASSERT_TRUE(seen_running.is_object()) << "no map while it ran; phases:" << shown;
  const json& run = seen_running["display"]["link"];
  EXPECT_EQ(run["execute_note"].get<std::string>(), headless);
  EXPECT_TRUE(seen_running["widgets"].contains("link_limits_note")) << "not drawn in the panel";
  // The ghost arm of the measured joints is labelled, inside the 3D view.
  const json& label = run["ghost_label"];
  EXPECT_EQ(label["text"], "measured") << label.dump();
  const json& view = seen_running["view"];
  EXPECT_GE(label["rect"][0].get<double>(), view[0].get<double>()) << label.dump();
  EXPECT_LE(label["rect"][3].get<double>(), view[3].get<double>() + 20) << label.dump();
  // A screenshot while it runs, looked at: the orange ghost and its label against the grid.
  x_->Sh("xdotool mousemove 800 200 sleep 0.1 key F12");
  m = WaitFor(5, [](const json& j) { return j["display"]["link"]["message"] == "execute: done"; });
  EXPECT_EQ(m["display"]["link"]["message"], "execute: done") << m["display"]["link"].dump();
  std::cout << "while running: \"" << run["message"].get<std::string>() << "\"; the panel: \""
            << run["execute_note"].get<std::string>() << "\"; at the end: \""
            << m["display"]["link"]["message"].get<std::string>() << "\"\n";
  Quit(pid);
}

}  // namespace
