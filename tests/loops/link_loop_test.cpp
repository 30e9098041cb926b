// The GUI's loop threads without a window (app/gui): the robot link's loop (LinkLoop) against
// the emulator on a pty, driven the way the panel drives it (commands in, a view out), fed by
// the simulation loop (SimLoop) as in the GUI. These tests also run under ThreadSanitizer.
#include "app/loops/link_loop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "app/loops/sim_loop.h"
#include "engine/link/emulator.h"
#include "engine/model/r7_mapping.h"

namespace armlab::gui {
namespace {

ui::LinkJoints HomeDh(double shoulder_y_offset) {
  const link::RealJoints home = link::EmulatorConfig{}.initial_pose;
  Eigen::Matrix<double, 6, 1> r;
  for (int j = 0; j < 6; ++j) r[j] = home[j];
  r[link::kShoulderY] += shoulder_y_offset;
  return R7Mapping::Fitted().ToDh(r);
}

// Polls the view like the panel does once a frame, until pred holds or timeout_s passes.
bool WaitView(LinkLoop& loop, ui::LinkView* view,
              const std::function<bool(const ui::LinkView&)>& pred, double timeout_s,
              std::vector<std::string>* events = nullptr) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  for (;;) {
    loop.CopyView(view);
    if (events) events->insert(events->end(), view->events.begin(), view->events.end());
    if (pred(*view)) return true;
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

ui::LinkCommand Cmd(ui::LinkCommandType type) {
  ui::LinkCommand c;
  c.type = type;
  return c;
}

// Connect to the emulator, choose `mode`, servo on: posted in that order, as the panel does.
void PostConnectModeServoOn(LinkLoop& link, ui::LinkModeChoice mode) {
  ui::LinkCommand connect = Cmd(ui::LinkCommandType::kConnect);
  connect.device = "emu";
  link.Post(connect);
  ui::LinkCommand set_mode = Cmd(ui::LinkCommandType::kSetMode);
  set_mode.mode = mode;
  link.Post(set_mode);
  link.Post(Cmd(ui::LinkCommandType::kServoOn));
}

TEST(LinkLoop, PanelCommandsDriveTheEmulatedRobotAndMirrorFollowsTheSource) {
  const ui::LinkJoints target = HomeDh(0.04);
  std::mutex mu;
  int mirror_reads = 0;
  LinkLoop loop([&](ui::LinkJoints* q) {
    std::lock_guard<std::mutex> lock(mu);
    ++mirror_reads;
    *q = target;
    return true;
  });
  loop.Start();
  ui::LinkView view;
  std::vector<std::string> events;
  ui::LinkCommand connect = Cmd(ui::LinkCommandType::kConnect);
  connect.device = "emu";
  connect.rate_hz = 50.0;
  loop.Post(connect);
  ASSERT_TRUE(WaitView(
      loop, &view, [](const ui::LinkView& v) { return v.state == "connected" && !v.busy; }, 10.0,
      &events))
      << view.state << " " << view.message;
  EXPECT_EQ(view.message, "connect: done");
  // The window's emulated robot is on a socket pair (no pty kernel worker; engine/link/README).
  EXPECT_EQ(view.device, "emu (socket pair)");
  EXPECT_TRUE(view.measured_valid);

  ui::LinkCommand mirror = Cmd(ui::LinkCommandType::kSetMode);
  mirror.mode = ui::LinkModeChoice::kMirror;
  loop.Post(mirror);
  loop.Post(Cmd(ui::LinkCommandType::kServoOn));
  ASSERT_TRUE(WaitView(
      loop, &view, [](const ui::LinkView& v) { return v.servo_on && !v.busy; }, 10.0, &events))
      << view.state << " " << view.message;
  EXPECT_EQ(view.mode, "mirror");
  // The loop writes the source's joints to the link; the emulated arm gets there.
  size_t samples = 0;
  ASSERT_TRUE(WaitView(
      loop, &view,
      [&](const ui::LinkView& v) {
        samples += v.samples.size();
        return v.measured_valid && (v.q_measured - target).cwiseAbs().maxCoeff() < 2e-3;
      },
      10.0, &events))
      << view.state << " " << view.alarm_reason;
  EXPECT_GT(samples, 0u);
  {
    std::lock_guard<std::mutex> lock(mu);
    EXPECT_GT(mirror_reads, 0);
  }

  loop.Post(Cmd(ui::LinkCommandType::kDisconnect));
  ASSERT_TRUE(WaitView(
      loop, &view, [](const ui::LinkView& v) { return v.state == "disconnected" && !v.busy; }, 10.0,
      &events));
  loop.Stop();
  bool servo_on_event = false;
  for (const auto& e : events) servo_on_event |= e.find("servo on") != std::string::npos;
  EXPECT_TRUE(servo_on_event);
}

TEST(LinkLoop, ABadDeviceIsReportedAndNothingConnects) {
  LinkLoop loop(nullptr);
  loop.Start();
  ui::LinkCommand connect = Cmd(ui::LinkCommandType::kConnect);
  connect.device = "/dev/armlab_no_such_port";
  loop.Post(connect);
  ui::LinkView view;
  ASSERT_TRUE(WaitView(
      loop, &view, [](const ui::LinkView& v) { return !v.busy && !v.message.empty(); }, 10.0));
  EXPECT_NE(view.message.find("/dev/armlab_no_such_port"), std::string::npos) << view.message;
  EXPECT_EQ(view.state, "disconnected");
  loop.Post(Cmd(ui::LinkCommandType::kServoOn));
  ASSERT_TRUE(WaitView(
      loop, &view, [](const ui::LinkView& v) { return !v.busy; }, 10.0));
  EXPECT_NE(view.message.find("servo on: "), std::string::npos) << view.message;
  EXPECT_FALSE(view.servo_on);
}

// As in the GUI: the link mirrors the simulation loop's arm, each in its own thread.
// One attempt of the test below; false when a host stall tripped the link's watchdog (the
// safety rule working on a loaded machine, e.g. under ASan beside other tests): retried then.
bool MirrorAttempt(const std::string& path) {
  SimLoop sim;
  // Paced at the real-time factor 1, as the GUI's loop, without SCHED_FIFO (`realtime`): a
  // FIFO loop thread under TSan starved the emulator on 2 cores and tripped the watchdog.
  sim.Start(path, /*start_paused=*/false, /*realtime=*/false);
  LinkLoop link([&sim, snap = std::make_shared<ui::Snapshot>()](ui::LinkJoints* q) {
    sim.CopySnapshot(snap.get());
    if (snap->q.size() != 6) return false;
    *q = snap->q;
    return snap->tick > 0;
  });
  link.Start();
  PostConnectModeServoOn(link, ui::LinkModeChoice::kMirror);
  ui::LinkView view;
  const bool on = WaitView(
      link, &view, [](const ui::LinkView& v) { return (v.servo_on && !v.busy) || v.alarm; }, 20.0);
  EXPECT_TRUE(on) << view.state << " " << view.message;
  // Mirror streams: the link's desired joints are the simulated arm's.
  // Each view holds the samples since the last copy: compare with the first one seen.
  size_t moving = 0;
  std::optional<ui::LinkJoints> first;
  const bool streamed = on && !view.alarm &&
                        WaitView(
                            link, &view,
                            [&](const ui::LinkView& v) {
                              for (const auto& s : v.samples) {
                                if (!first) first = s.q_desired;
                                moving += s.q_desired != *first;
                              }
                              return moving > 5 || v.alarm;
                            },
                            20.0);
  EXPECT_TRUE(streamed || view.alarm) << view.state;
  if (view.alarm && view.alarm_reason.find("watchdog") != std::string::npos) {
    std::printf("note: host stall tripped the watchdog (%s); retrying\n",
                view.alarm_reason.c_str());
    link.Stop();
    sim.Stop();
    return false;
  }
  EXPECT_FALSE(view.alarm) << view.alarm_reason;
  ui::Snapshot snap;
  sim.CopySnapshot(&snap);
  EXPECT_GT(snap.tick, 0u);
  link.Stop();
  sim.Stop();
  return true;
}

TEST(Loops, LinkMirrorsTheSimulationLoop) {
  const std::string path = std::string(LOOPS_TEST_TMP) + "/short_spiral.json";
  {
    std::ofstream f(path);
    f << R"({"name": "short_spiral", "urdf": ")" << ARMLAB_SOURCE_DIR
      << R"(/assets/r7f_arm.urdf", "duration_s": 8.0, "trajectory": {"type": "spiral"}})";
  }
  bool done = false;
  for (int attempt = 1; attempt <= 3 && !done; ++attempt) done = MirrorAttempt(path);
  EXPECT_TRUE(done) << "the watchdog tripped on all 3 attempts";
}

// Sim, then the robot (issue 11), as the GUI does it: the simulation loop runs the real arm's
// spiral to its end, the link loop executes the joints that run followed (no D-H mapping) on
// the emulated robot, and the view reports the gap simulated - measured.
TEST(Loops, ExecuteStreamsTheSimulatedRealArmAndReportsTheGap) {
  SimLoop sim;
  ui::Settings fast;
  fast.version = 1;
  fast.as_fast_as_possible = true;
  fast.loop_trajectory = false;
  sim.SetSettings(fast);
  sim.Start(std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/real_arm_spiral.json",
            /*start_paused=*/false, /*realtime=*/false);
  LinkLoop link(nullptr, [&sim] { return sim.LastCompletedRun(); });
  link.Start();
  ui::SceneInfo scene;
  uint64_t version = 0;
  std::shared_ptr<const CompletedRun> run;
  const auto t0 = std::chrono::steady_clock::now();
  while (!run && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(240)) {
    sim.CopyScene(&version, &scene);
    run = sim.LastCompletedRun();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(run) << "the simulated run did not reach its end";
  sim.CopyScene(&version, &scene);
  ASSERT_TRUE(scene.model);
  EXPECT_TRUE(scene.real_arm);
  EXPECT_EQ(run->dof, 7);
  EXPECT_EQ(run->ticks(), scene.q_d.size());

  PostConnectModeServoOn(link, ui::LinkModeChoice::kExecute);
  ui::LinkView view;
  ASSERT_TRUE(WaitView(
      link, &view, [](const ui::LinkView& v) { return v.servo_on && !v.busy; }, 20.0))
      << view.state << " " << view.message;
  EXPECT_NE(view.sim_run.find("rbf_ndo"), std::string::npos) << view.sim_run;
  ui::LinkCommand execute = Cmd(ui::LinkCommandType::kExecute);
  execute.model = scene.model;
  execute.q_d = std::make_shared<const std::vector<Eigen::VectorXd>>(scene.q_d);
  execute.dt = scene.dt;
  link.Post(execute);
  size_t real_samples = 0;
  double max_sim_step = 0.0;  // the streamed joints move: rad between link ticks
  std::optional<ui::RealLinkJoints> last;
  ASSERT_TRUE(WaitView(
      link, &view,
      [&](const ui::LinkView& v) {
        for (const auto& s : v.samples) {
          if (!s.real) continue;
          ++real_samples;
          if (last) max_sim_step = std::max(max_sim_step, (s.q_sim - *last).cwiseAbs().maxCoeff());
          last = s.q_sim;
        }
        return (v.execute_phase == "done" && !v.busy) || v.alarm;
      },
      60.0))
      << view.state << " " << view.execute_phase << " " << view.message;
  EXPECT_FALSE(view.alarm) << view.alarm_reason;
  EXPECT_EQ(view.message, "execute: done");
  EXPECT_TRUE(view.real_arm);
  EXPECT_NE(view.execute_source.find("no D-H mapping"), std::string::npos) << view.execute_source;
  // 8 s at 50 Hz: about 400 replies while running.
  EXPECT_GT(view.gap.ticks, 300);
  EXPECT_GT(real_samples, static_cast<size_t>(view.gap.ticks));
  EXPECT_GT(max_sim_step, 1e-4);
  EXPECT_LT(view.gap.tip_rms_m, 1e-3);
  EXPECT_LE(view.gap.tip_rms_m, view.gap.tip_max_m);
  EXPECT_LT(view.gap.rms.maxCoeff(), 5e-3);
  std::printf("gap over %d replies: tip RMS %.3f mm, max %.3f mm (same tick %.3f mm)\n",
              view.gap.ticks, 1e3 * view.gap.tip_rms_m, 1e3 * view.gap.tip_max_m,
              1e3 * view.gap.tip_rms_same_tick_m);
  link.Stop();
  sim.Stop();
}

// Without a completed simulated run, Execute on the real arm refuses and says why.
TEST(LinkLoop, ExecuteOnTheRealArmNeedsACompletedSimulatedRun) {
  LinkLoop link(nullptr, [] { return std::shared_ptr<const CompletedRun>(); });
  link.Start();
  PostConnectModeServoOn(link, ui::LinkModeChoice::kExecute);
  ui::LinkView view;
  ASSERT_TRUE(WaitView(
      link, &view, [](const ui::LinkView& v) { return v.servo_on && !v.busy; }, 20.0))
      << view.state << " " << view.message;
  ui::LinkCommand execute = Cmd(ui::LinkCommandType::kExecute);
  execute.model = std::make_shared<const ArmModel>(
      LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_right_arm.urdf"));
  link.Post(execute);
  ASSERT_TRUE(WaitView(
      link, &view, [](const ui::LinkView& v) { return !v.busy; }, 10.0));
  EXPECT_NE(view.message.find("no completed simulated run"), std::string::npos) << view.message;
  EXPECT_EQ(view.execute_phase, "idle");
  EXPECT_FALSE(view.real_arm);
  link.Stop();
}

}  // namespace
}  // namespace armlab::gui
