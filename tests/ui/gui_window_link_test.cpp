// The robot link is never starved by the window (issue 21 item 4): the real `armlab gui` under
// Xvfb executes on the in-process board emulator for 60 s while the user loads a scenario every
// 2 s through the Scenario tab's chooser (real clicks), with both cores kept busy by two
// `yes > /dev/null`. No watchdog alarm (two link periods without a valid reply) that the window
// caused, and the missed replies within the link's own tolerance: a single miss is forgiven (the
// next tick reads instead of moving).
//
// A virtual machine can stop a whole virtual CPU for longer than two link periods (on this one,
// 69-100 ms, seen with `perf sched`: no thread on that CPU ran, not even a 1 ms timer). No
// program inside it can answer through that, and it is not the window's doing: a probe thread
// per CPU, above the link's priority, sleeping 1 ms at a time, records such stops; an alarm
// within one of them is counted as the host's, cleared and resumed as a user would, and any
// other alarm fails the test.
#include "tests/common/cpu_stall_probe.h"
#include "window_fixture.h"

namespace {

using armlab::test::CpuStallProbe;

// Two CPU burners for the length of a test (killed on destruction).
class BusyCores {
 public:
  explicit BusyCores(int n) {
    for (int i = 0; i < n; ++i) pids_.push_back(Spawn({"yes"}, {}, "/dev/null"));
  }
  ~BusyCores() {
    for (pid_t p : pids_) {
      if (p <= 0) continue;
      kill(p, SIGKILL);
      waitpid(p, nullptr, 0);
    }
  }
  bool ok() const {
    return std::all_of(pids_.begin(), pids_.end(), [](pid_t p) { return p > 0; });
  }

 private:
  std::vector<pid_t> pids_;
};

// Its own suite name: the fixture of window_fixture.h is a type of each test file's own.
class GuiWindowLink : public GuiWindow {
 protected:
  // Clicks widget `name` of map `m` until `done` holds for the map, unless it holds already (a
  // click that a slow frame missed is clicked again, as a user would; at most three times); the
  // last map read.
  template <typename F>
  json ClickUntil(json m, const std::string& name, F done) {
    for (int attempt = 0; attempt < 3; ++attempt) {
      if (done(m)) return m;
      if (m["widgets"].contains(name)) Click(m["widgets"][name]);
      m = WaitFor(3, done);
      if (done(m)) return m;
    }
    ADD_FAILURE() << "clicked " << name << " three times: " << m["widgets"].dump();
    return m;
  }
  static auto Shown(const std::string& widget) {
    return [widget](const json& j) { return j["widgets"].contains(widget); };
  }
};

const std::string kScenarios = std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/";

TEST_F(GuiWindowLink, LinkExecutesSixtySecondsWhileTheWindowLoadsScenariosOnBusyCores) {
  // The link's and the emulator's threads, and the probe, need SCHED_FIFO (root, or an rtprio
  // limit in /etc/security/limits.conf): without it the link runs at normal priority, and two
  // busy loops starve it, as the link's own event log says ("normal priority ...").
  CpuStallProbe probe;
  if (!probe.ok())
    GTEST_SKIP() << "needs SCHED_FIFO for the link's threads and the stall probe (root, or an "
                    "rtprio limit): without it two busy cores starve any normal-priority link";
  // Execute streams the loaded scenario's q_d(t) through the D-H mapping (the paper's arm) or
  // the last completed run of the real arm; the chooser alternates between the two arms, so a
  // D-H reference to execute again is loaded every 4 s.
  json m;
  ASSERT_NO_FATAL_FAILURE((Open({"--scenario", kScenarios + "paper_spiral.json", "--quit-after",
                                 "400", "--ui-map", P("map.json"), "--dump-state", P("d.json")},
                                &m)));
  const pid_t pid = app_;
  Click(m["widgets"]["tab:link"]);
  m = WaitFor(5, [](const json& j) { return j["widgets"].contains("link_connect"); });
  ASSERT_TRUE(m["widgets"].contains("link_connect")) << m.dump();
  Click(m["widgets"]["link_connect"]);
  m = WaitFor(20, [](const json& j) {
    return j["link_state"] == "connected" && j["widgets"].contains("link_mode:execute");
  });
  ASSERT_EQ(m["link_state"], "connected") << m["display"]["link"].dump();
  Click(m["widgets"]["link_mode:execute"]);
  Click(m["widgets"]["link_servo"]);
  m = WaitFor(20, [](const json& j) {
    return j["link_state"] == "enabled" && j["widgets"].contains("link_execute");
  });
  ASSERT_EQ(m["link_state"], "enabled") << m["display"]["link"].dump();
  const json start = m["display"]["link"];

  // From here on both cores are busy; the probe watches for host stops.
  BusyCores busy(2);
  ASSERT_TRUE(busy.ok()) << "could not start `yes`";
  const std::vector<std::string> files = {"real_arm_wave.json",       "pick_and_place.json",
                                          "real_arm_spiral.json",     "no_disturbance.json",
                                          "real_arm_pick_place.json", "paper_spiral.json"};
  int loads = 0, executes = 0, host_alarms = 0;
  std::vector<std::string> window_alarms;
  using Clock = CpuStallProbe::Clock;
  const auto t0 = Clock::now();
  auto elapsed = [&t0] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  double next_load = 1.0, next_execute = 0.0, executing_s = 0.0, last = 0.0;
  auto last_enabled = Clock::now();
  while (elapsed() < 60.0) {
    m = WaitFor(2, [](const json& j) { return j.contains("link_state"); });
    ASSERT_TRUE(m.is_object() && m.contains("link_state"));
    const double now = elapsed();
    const json& l = m["display"]["link"];
    const bool running = l["execute_phase"] == "running" || l["execute_phase"] == "approach";
    if (running) executing_s += now - last;
    last = now;
    if (m["link_state"] == "alarm") {
      // Since the last map that showed the link enabled (the map is a frame behind).
      if (!probe.Within(last_enabled - std::chrono::milliseconds(500), Clock::now())) {
        window_alarms.push_back(l.dump());
        break;
      }
      ++host_alarms;
      std::cout << "alarm during a host stop of a CPU at " << now
                << " s: " << l["alarm_reason"].get<std::string>() << "; cleared\n";
      m = ClickUntil(m, "tab:link", Shown("link_clear_alarm"));
      m = ClickUntil(m, "link_clear_alarm",
                     [](const json& j) { return j["link_state"] == "connected"; });
      m = ClickUntil(m, "link_servo", [](const json& j) {
        return j["link_state"] == "enabled" || j["link_state"] == "alarm";  // (another stop)
      });
      m = ClickUntil(m, "tab:scenario", Shown("scenario_chooser"));
      continue;
    }
    ASSERT_EQ(m["link_state"], "enabled") << l.dump();
    last_enabled = Clock::now();
    // The Robot link tab: Execute again once the previous one is done; then back to the
    // Scenario tab (the link's state and counters in the map are fresh on any tab).
    if (!running && now >= next_execute) {
      m = ClickUntil(m, "tab:link", Shown("link_execute"));
      Click(m["widgets"]["link_execute"]);
      next_execute = elapsed() + 1.0;
      const json e = WaitFor(3, [](const json& j) {
        return j["display"]["link"]["execute_phase"] == "running" ||
               j["display"]["link"]["execute_phase"] == "approach";
      });
      const json& phase = e["display"]["link"]["execute_phase"];
      if (phase == "running" || phase == "approach") ++executes;
      m = ClickUntil(m, "tab:scenario", Shown("scenario_chooser"));
      continue;
    }
    if (now < next_load) {
      Sleep(0.1);
      continue;
    }
    // The Scenario tab's chooser: open it, pick the next file.
    next_load += 2.0;
    const std::string item = "scenario_file:" + files[loads % files.size()];
    m = ClickUntil(m, "tab:scenario", Shown("scenario_chooser"));
    m = ClickUntil(m, "scenario_chooser", Shown(item));
    Click(m["widgets"][item]);
    ++loads;
  }
  const double wall = elapsed();
  m = WaitFor(2, [](const json& j) { return j.contains("link_state"); });
  const json& l = m["display"]["link"];
  const double replies = l["replies"].get<double>() - start["replies"].get<double>();
  const double misses = l["misses"].get<double>() - start["misses"].get<double>();
  const std::vector<CpuStallProbe::Stall> stalls = probe.stalls();
  double longest = 0.0;
  for (const auto& st : stalls)
    longest = std::max(longest, std::chrono::duration<double>(st.to - st.from).count());
  std::cout << wall << " s on busy cores: " << loads << " scenario loads, " << executes
            << " executes (" << executing_s << " s executing), " << replies << " replies, "
            << misses << " misses, " << window_alarms.size() << " alarms of the window's, "
            << host_alarms << " in a host stop (" << stalls.size() << " CPU stops over "
            << 1e3 * CpuStallProbe::kStall << " ms, the longest " << 1e3 * longest << " ms); link "
            << l.dump() << "\n";
  EXPECT_TRUE(window_alarms.empty()) << "watchdog alarm with no host stop after " << wall << " s, "
                                     << loads << " loads: " << window_alarms.front();
  EXPECT_GE(wall, 60.0);
  // A load is asked every 2 s; the clicks it takes take 2-5 s on these busy cores.
  EXPECT_GE(loads, 12);
  EXPECT_GE(executes, 3);
  EXPECT_GT(executing_s, 20.0);  // a real-arm scenario loaded waits for its first run to end
  EXPECT_LE(host_alarms, 5) << "the host stopped too often for the test to mean much";
  // 50 Hz: a reply for (nearly) every tick; a single miss now and then is the link's own
  // tolerance (two in a row raise the alarm).
  EXPECT_GT(replies, (0.95 - 0.05 * host_alarms) * 50.0 * wall) << l.dump();
  x_->Sh("xdotool mousemove 800 200");
  Sleep(0.3);
  x_->Sh("xdotool key ctrl+q");
  ASSERT_EQ(Wait(pid, 40), 0);
}

}  // namespace
