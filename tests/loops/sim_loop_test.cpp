// The GUI's loop thread without a window (app/loops/sim_loop.cpp): on a generated 7-joint chain
// it publishes the record's scope channels and a snapshot for every joint, records every row of
// the run to CSV (the last rows too), acknowledges gains by name (applied, clamped, deferred to
// the reset, rejected across a controller switch) and applies a negative model uncertainty.
#include "app/loops/sim_loop.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <thread>

#include "tests/common/seven_joint.h"

namespace {

namespace fs = std::filesystem;
using armlab::gui::SimLoop;
using armlab::testing::kJoints;
namespace ui = armlab::ui;

std::string TempDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("armlab_loop_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

// Polls the snapshot until pred holds (or 20 s).
bool WaitFor(SimLoop& loop, ui::Snapshot* snap,
             const std::function<bool(const ui::Snapshot&)>& pred) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
    loop.CopySnapshot(snap);
    if (pred(*snap)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

bool WaitScene(SimLoop& loop, uint64_t* version, ui::SceneInfo* scene) {
  for (int i = 0; i < 4000; ++i) {
    if (loop.CopyScene(version, scene) && scene->model) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

ui::Command Make(ui::CommandType type, int index = 0, double value = 0.0) {
  ui::Command c;
  c.type = type;
  c.index = index;
  c.value = value;
  return c;
}

int ParamIndex(const ui::SceneInfo& scene, const std::string& name) {
  for (size_t i = 0; i < scene.params.size(); ++i) {
    if (scene.params[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

TEST(SimLoop, SevenJointChannelsSnapshotAndEveryRecordedRow) {
  const std::string dir = TempDir("seven");
  auto owner = std::make_unique<SimLoop>();  // rings of a few MB: not on the stack
  SimLoop& loop = *owner;
  loop.Start(armlab::testing::SevenJointScenario(dir), /*start_paused=*/true, /*realtime=*/false);
  ui::Settings st;
  st.version = 1;
  st.as_fast_as_possible = true;
  st.loop_trajectory = false;
  loop.SetSettings(st);
  uint64_t version = 0;
  ui::SceneInfo scene;
  ASSERT_TRUE(WaitScene(loop, &version, &scene));
  ASSERT_EQ(scene.dof, kJoints);
  for (const char* key : {"e", "tau", "rho_hat", "rho", "f_hat", "f", "r"}) {
    std::set<int> joints;
    for (const auto& c : scene.channels) {
      if (c.key == key) joints.insert(c.joint);
    }
    EXPECT_EQ(joints.size(), size_t{kJoints}) << key;
  }
  ASSERT_LE(scene.channels.size(), size_t{ui::kMaxChannels});

  const std::string csv = dir + "/rec.csv";
  ui::Command rec = Make(ui::CommandType::kStartRecording);
  rec.SetPath(csv);
  ASSERT_TRUE(loop.Post(rec));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kRun)));
  ui::Snapshot snap;
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return s.finished; }));
  EXPECT_EQ(snap.dof, kJoints);
  EXPECT_EQ(snap.q.size(), kJoints);
  EXPECT_EQ(snap.metrics.joint_rms.size(), kJoints);
  ui::PlotSample ps;
  size_t samples = 0;
  while (loop.PopSample(&ps)) {
    ++samples;
    ASSERT_EQ(ps.n, static_cast<int>(scene.channels.size()));
  }
  EXPECT_GT(samples, 0u);
  // While it records, the rows go to a temporary file beside the path; the path appears at
  // the stop (renamed whole).
  EXPECT_FALSE(std::filesystem::exists(csv));
  EXPECT_TRUE(std::filesystem::exists(dir + "/.rec.csv.armlab-tmp"));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kStopRecording)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return !s.recording; }));

  // Every tick of the 0.5 s run, the last one included, in the headless log's format.
  std::ifstream f(csv);
  std::string header, line, last;
  std::getline(f, header);
  EXPECT_NE(header.find(",q_7_rad,"), std::string::npos) << header;
  EXPECT_NE(header.find(",tau_7_Nm,"), std::string::npos) << header;
  size_t rows = 0;
  while (std::getline(f, line)) {
    if (!line.empty()) last = line, ++rows;
  }
  EXPECT_EQ(rows, 500u);
  EXPECT_NEAR(std::stod(last.substr(0, last.find(','))), 0.499, 1e-9) << last;
  loop.Stop();
}

TEST(SimLoop, GainsByNameAreAcknowledged) {
  const std::string dir = TempDir("gains");
  auto owner = std::make_unique<SimLoop>();  // rings of a few MB: not on the stack
  SimLoop& loop = *owner;
  loop.Start(armlab::testing::SevenJointScenario(dir), /*start_paused=*/true, /*realtime=*/false);
  uint64_t version = 0;
  ui::SceneInfo scene;
  ASSERT_TRUE(WaitScene(loop, &version, &scene));
  uint64_t seq = 0;
  auto set = [&](const std::string& name, double v, uint64_t table) {
    ui::Command c = Make(ui::CommandType::kSetParam, 0, v);
    c.SetName(name);
    c.params_version = table;
    EXPECT_TRUE(loop.Post(c));
    ui::Snapshot s;
    EXPECT_TRUE(WaitFor(loop, &s, [&](const ui::Snapshot& x) { return x.ack.seq > seq; }));
    seq = s.ack.seq;
    return s;
  };
  const int lambda = ParamIndex(scene, "lambda");
  ASSERT_GE(lambda, 0);
  ui::Snapshot s = set("lambda", 7.5, scene.params_version);
  EXPECT_STREQ(s.ack.status.data(), "applied");
  EXPECT_EQ(s.param_value[static_cast<size_t>(lambda)], 7.5);
  s = set("ndo_on", 0.6, scene.params_version);  // a switch: the nearest of 0 / 1
  EXPECT_STREQ(s.ack.status.data(), "clamped");
  EXPECT_EQ(s.ack.value, 1.0);
  s = set("no_such_gain", 1.0, scene.params_version);
  EXPECT_STREQ(s.ack.status.data(), "rejected: no such gain");

  // Switch to rbf_ndo: a gain in flight for the old table lands nowhere.
  int rbf = -1;
  for (size_t i = 0; i < scene.controller_names.size(); ++i) {
    if (scene.controller_names[i] == "rbf_ndo") rbf = static_cast<int>(i);
  }
  ASSERT_GE(rbf, 0);
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSwitchController, rbf)));
  ASSERT_TRUE(WaitScene(loop, &version, &scene));
  ASSERT_EQ(scene.controller_names[static_cast<size_t>(rbf)], "rbf_ndo");
  const uint64_t old_table = scene.params_version - 1;
  const int lambda2 = ParamIndex(scene, "lambda");
  const double before = scene.params[static_cast<size_t>(lambda2)].value;
  s = set("lambda", 3.0, old_table);
  EXPECT_STREQ(s.ack.status.data(), "rejected: the controller changed");
  EXPECT_EQ(s.param_value[static_cast<size_t>(lambda2)], before);

  // A needs-reset gain waits for Reset (dragging `nodes` keeps the learned weights).
  const int nodes = ParamIndex(scene, "nodes");
  ASSERT_GE(nodes, 0);
  const double n0 = scene.params[static_cast<size_t>(nodes)].value;
  s = set("nodes", n0 + 3, scene.params_version);
  EXPECT_STREQ(s.ack.status.data(), "at the next reset");
  EXPECT_EQ(s.param_value[static_cast<size_t>(nodes)], n0);
  EXPECT_TRUE(s.param_is_pending[static_cast<size_t>(nodes)]);
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kReset)));
  ASSERT_TRUE(WaitFor(loop, &s, [&](const ui::Snapshot& x) {
    return !x.param_is_pending[static_cast<size_t>(nodes)];
  }));
  EXPECT_EQ(s.param_value[static_cast<size_t>(nodes)], n0 + 3);

  // A nominal model lighter than the true one.
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSetUncertainty, 0, -0.3)));
  ASSERT_TRUE(WaitFor(loop, &s, [](const ui::Snapshot& x) {
    return !x.uncertainty_is_pending && x.uncertainty == -0.3;
  }));
  loop.Stop();
  EXPECT_NE(loop.StateJson().find("\"uncertainty\": -0.3"), std::string::npos) << loop.StateJson();
}

// A force step injected in the window is the snapshot's last event (the Metrics panel's line,
// the error scope's marks), with figures, and the state dump lists it.
TEST(SimLoop, InjectedForceStepIsTheSnapshotsLastEvent) {
  const std::string dir = TempDir("event");
  auto owner = std::make_unique<SimLoop>();
  SimLoop& loop = *owner;
  loop.Start(armlab::testing::SevenJointScenario(dir), /*start_paused=*/true, /*realtime=*/false);
  ui::Settings st;
  st.version = 1;
  st.as_fast_as_possible = true;
  st.loop_trajectory = false;
  loop.SetSettings(st);
  uint64_t version = 0;
  ui::SceneInfo scene;
  ASSERT_TRUE(WaitScene(loop, &version, &scene));
  ui::Snapshot snap;
  loop.CopySnapshot(&snap);
  EXPECT_FALSE(snap.last_event.valid);
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kForceStep)));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kRun)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return s.finished; }));
  const ui::EventView& e = snap.last_event;
  ASSERT_TRUE(e.valid);
  EXPECT_GE(e.count, 1);
  EXPECT_STREQ(e.kind.data(), e.count == 1 ? "force_step_on" : "force_step_off");
  EXPECT_GE(e.t, 0.0);
  EXPECT_GT(e.peak_m, 0.0);
  EXPECT_GT(e.iae_m_s, 0.0);
  EXPECT_GE(e.peak_torque_Nm, e.torque_rms_Nm);
  loop.Stop();
  EXPECT_NE(loop.StateJson().find("\"force_step_on\""), std::string::npos) << loop.StateJson();
}

}  // namespace
