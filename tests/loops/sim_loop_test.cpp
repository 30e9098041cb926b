// The GUI's loop thread without a window (app/loops/sim_loop.cpp): on a generated 7-joint chain
// it publishes the record's scope channels and a snapshot for every joint, records every row of
// the run to CSV (the last rows too), acknowledges gains by name (applied, clamped, deferred to
// the reset, rejected across a controller switch) and applies a negative model uncertainty.
#include "app/loops/sim_loop.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/lab/log_sink.h"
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

// The seven-joint loop started paused, set to run as fast as possible without looping; false
// when its scene does not arrive.
bool StartFast(SimLoop& loop, const std::string& dir, ui::SceneInfo* scene) {
  loop.Start(armlab::testing::SevenJointScenario(dir), /*start_paused=*/true, /*realtime=*/false);
  ui::Settings st;
  st.version = 1;
  st.as_fast_as_possible = true;
  st.loop_trajectory = false;
  loop.SetSettings(st);
  uint64_t version = 0;
  return WaitScene(loop, &version, scene);
}

TEST(SimLoop, SevenJointChannelsSnapshotAndEveryRecordedRow) {
  const std::string dir = TempDir("seven");
  auto owner = std::make_unique<SimLoop>();  // rings of a few MB: not on the stack
  SimLoop& loop = *owner;
  ui::SceneInfo scene;
  ASSERT_TRUE(StartFast(loop, dir, &scene));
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
  ui::SceneInfo scene;
  ASSERT_TRUE(StartFast(loop, dir, &scene));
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

// Issue 22 item 3, the window's Record: NAME.h5 and NAME.mat are written by the headless log's
// HDF5 and MATLAB sinks (renamed into place at the stop), read here by the real clients
// (h5py, scipy.io.loadmat, under Debian's /usr/bin/python3): every tick of the 0.5 s run, the time
// column ending at 0.499 s.
TEST(SimLoop, RecordingToH5OrMatUsesTheHeadlessLogFormats) {
  try {
    armlab::sim::MakeLogSink("h5");
  } catch (const std::exception& e) {
    GTEST_SKIP() << "the h5/mat plugin is not built here: " << e.what();
  }
  const std::string dir = TempDir("formats");
  for (const std::string name : {"rec.h5", "rec.mat"}) {
    auto owner = std::make_unique<SimLoop>();
    SimLoop& loop = *owner;
    ui::SceneInfo scene;
    ASSERT_TRUE(StartFast(loop, dir, &scene));
    const std::string path = dir + "/" + name;
    ui::Command rec = Make(ui::CommandType::kStartRecording);
    rec.SetPath(path);
    ASSERT_TRUE(loop.Post(rec));
    ASSERT_TRUE(loop.Post(Make(ui::CommandType::kRun)));
    ui::Snapshot snap;
    ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return s.finished; }));
    ASSERT_TRUE(loop.Post(Make(ui::CommandType::kStopRecording)));
    ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return !s.recording; }));
    loop.Stop();
    ASSERT_TRUE(std::filesystem::exists(path)) << path;
    const std::string py =
        name == "rec.h5"
            ? "import h5py,sys; t=h5py.File(sys.argv[1],'r')['time'][()]; "
              "print(len(t), '%.6f' % t[-1])"
            : "import scipy.io,sys; m=scipy.io.loadmat(sys.argv[1],squeeze_me=True,"
              "struct_as_record=False); t=m['log'].time; print(len(t), '%.6f' % t[-1])";
    std::string out;
    {
      FILE* p = popen(("/usr/bin/python3 -c \"" + py + "\" " + path + " 2>&1").c_str(), "r");
      ASSERT_NE(p, nullptr);
      char buf[512];
      while (fgets(buf, sizeof buf, p)) out += buf;
      pclose(p);
    }
    EXPECT_EQ(out, "500 0.499000\n") << name << ": " << out;
  }
}

// Issue 21 item 3: a gain applied with ramp_s moves linearly from its value to the new one,
// one step a tick: lambda 100 -> 200 over 0.01 s (10 ticks at 1 kHz) is 110 after one tick,
// 150 after five, 200 from the tenth on.
TEST(SimLoop, RampedGainMovesOneStepATick) {
  const std::string dir = TempDir("ramp");
  auto owner = std::make_unique<SimLoop>();
  SimLoop& loop = *owner;
  loop.Start(armlab::testing::SevenJointScenario(dir), /*start_paused=*/true, /*realtime=*/false);
  uint64_t version = 0;
  ui::SceneInfo scene;
  ASSERT_TRUE(WaitScene(loop, &version, &scene));
  const int lambda = ParamIndex(scene, "lambda");
  ASSERT_GE(lambda, 0);
  const size_t li = static_cast<size_t>(lambda);
  auto set = [&](double v, double ramp_s) {
    ui::Command c = Make(ui::CommandType::kSetParam, 0, v);
    c.SetName("lambda");
    c.params_version = scene.params_version;
    c.ramp_s = ramp_s;
    EXPECT_TRUE(loop.Post(c));
  };
  ui::Snapshot s;
  set(100.0, 0.0);
  ASSERT_TRUE(WaitFor(loop, &s, [&](const ui::Snapshot& x) { return x.param_value[li] == 100.0; }));
  set(200.0, 0.01);
  ASSERT_TRUE(WaitFor(loop, &s, [](const ui::Snapshot& x) {
    return std::string(x.ack.status.data()) == "ramping";
  }));
  EXPECT_EQ(s.param_value[li], 100.0);  // nothing before a tick
  const long t0 = static_cast<long>(s.tick);
  auto step_to = [&](long n) {
    ASSERT_TRUE(loop.Post(Make(ui::CommandType::kStep)));
    ASSERT_TRUE(WaitFor(
        loop, &s, [&](const ui::Snapshot& x) { return static_cast<long>(x.tick) == t0 + n; }));
  };
  step_to(1);
  EXPECT_DOUBLE_EQ(s.param_value[li], 110.0);
  for (long n = 2; n <= 5; ++n) step_to(n);
  EXPECT_DOUBLE_EQ(s.param_value[li], 150.0);
  for (long n = 6; n <= 12; ++n) step_to(n);
  EXPECT_EQ(s.param_value[li], 200.0);
  loop.Stop();
}

// Issue 21 item 3, "apply at the next reset": gains posted with at_reset are held as pending
// (the live controller keeps its gains while the run goes on) and the loop's Reset applies them;
// the run after that reset is bit-for-bit the run of a loop that set them at t = 0 (the same
// recorded rows, every digit).
TEST(SimLoop, GainsAtTheNextResetWaitForItAndEqualGainsSetAtTheStart) {
  const std::vector<std::pair<std::string, double>> gains = {{"lambda", 37.0}, {"kv", 61.0}};
  // Runs one loop to the end, recording; with at_reset it first steps 30 ticks with
  // the scenario's gains, posts the gains at the next reset, steps 10 more and resets.
  auto run = [&](const std::string& name, bool at_reset) {
    const std::string dir = TempDir(name);
    auto owner = std::make_unique<SimLoop>();
    SimLoop& loop = *owner;
    ui::SceneInfo scene;
    EXPECT_TRUE(StartFast(loop, dir, &scene));
    ui::Snapshot s;
    std::vector<double> start(gains.size());
    for (size_t g = 0; g < gains.size(); ++g) {
      const int i = ParamIndex(scene, gains[g].first);
      EXPECT_GE(i, 0) << gains[g].first;
      start[g] = scene.params[static_cast<size_t>(i)].value;
      EXPECT_NE(start[g], gains[g].second) << "the test's gain equals the scenario's";
    }
    auto post_gains = [&] {
      for (const auto& [n, v] : gains) {
        ui::Command c = Make(ui::CommandType::kSetParam, 0, v);
        c.SetName(n);
        c.params_version = scene.params_version;
        c.at_reset = at_reset;
        EXPECT_TRUE(loop.Post(c));
      }
    };
    auto step_to = [&](uint64_t tick) {
      while (s.tick < tick) {
        EXPECT_TRUE(loop.Post(Make(ui::CommandType::kStep)));
        const uint64_t want = s.tick + 1;
        EXPECT_TRUE(WaitFor(loop, &s, [&](const ui::Snapshot& x) { return x.tick >= want; }));
      }
    };
    auto value = [&](size_t g) {
      return s.param_value[static_cast<size_t>(ParamIndex(scene, gains[g].first))];
    };
    auto pending = [&](size_t g) {
      return s.param_is_pending[static_cast<size_t>(ParamIndex(scene, gains[g].first))];
    };
    if (at_reset) {
      step_to(30);
      post_gains();
      EXPECT_TRUE(WaitFor(loop, &s, [&](const ui::Snapshot& x) {
        return std::string(x.ack.status.data()) == "at the next reset";
      })) << s.ack.status.data();
      step_to(40);
      for (size_t g = 0; g < gains.size(); ++g) {
        EXPECT_EQ(value(g), start[g]) << gains[g].first << " applied before the reset";
        EXPECT_TRUE(pending(g)) << gains[g].first;
      }
      EXPECT_TRUE(loop.Post(Make(ui::CommandType::kReset)));
      EXPECT_TRUE(WaitFor(loop, &s, [&](const ui::Snapshot& x) { return x.tick == 0; }));
    } else {
      post_gains();
    }
    EXPECT_TRUE(WaitFor(loop, &s, [&](const ui::Snapshot& x) {
      for (size_t g = 0; g < gains.size(); ++g) {
        if (x.param_value[static_cast<size_t>(ParamIndex(scene, gains[g].first))] !=
            gains[g].second)
          return false;
      }
      return true;
    }));
    for (size_t g = 0; g < gains.size(); ++g) EXPECT_FALSE(pending(g)) << gains[g].first;
    const std::string csv = dir + "/rec.csv";
    ui::Command rec = Make(ui::CommandType::kStartRecording);
    rec.SetPath(csv);
    EXPECT_TRUE(loop.Post(rec));
    EXPECT_TRUE(loop.Post(Make(ui::CommandType::kRun)));
    EXPECT_TRUE(WaitFor(loop, &s, [](const ui::Snapshot& x) { return x.finished; }));
    EXPECT_TRUE(loop.Post(Make(ui::CommandType::kStopRecording)));
    EXPECT_TRUE(WaitFor(loop, &s, [](const ui::Snapshot& x) { return !x.recording; }));
    loop.Stop();
    std::ifstream f(csv);
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  };
  const std::string deferred = run("at_reset", true);
  const std::string at_start = run("at_start", false);
  ASSERT_GT(std::count(at_start.begin(), at_start.end(), '\n'), 400) << "a 0.5 s run at 1 kHz";
  EXPECT_TRUE(deferred == at_start) << "the run after the reset differs from gains set at t = 0";
}

// As fast as possible the loop steps in batches and sends the scopes a min/max decimation:
// for every scope channel, the extremes over the samples are those of the recorded rows (every
// tick), and the loop measured its factor.
TEST(SimLoop, FastForwardScopesShowEveryExtremeOfTheRecordedRows) {
  const std::string dir = TempDir("fast");
  auto owner = std::make_unique<SimLoop>();  // rings of a few MB: not on the stack
  SimLoop& loop = *owner;
  ui::SceneInfo scene;
  ASSERT_TRUE(StartFast(loop, dir, &scene));
  const std::string csv = dir + "/rec.csv";
  ui::Command rec = Make(ui::CommandType::kStartRecording);
  rec.SetPath(csv);
  ASSERT_TRUE(loop.Post(rec));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kRun)));
  const size_t n = scene.channels.size();
  std::vector<float> lo(n, 1e30f), hi(n, -1e30f);
  size_t samples = 0;
  ui::PlotSample ps;
  ui::Snapshot snap;
  const auto drain = [&] {
    while (loop.PopSample(&ps)) {
      if (ps.run != snap.run_id) continue;  // the initial state's run before Run
      ++samples;
      for (size_t i = 0; i < n; ++i)
        lo[i] = std::min(lo[i], ps.v[i]), hi[i] = std::max(hi[i], ps.v[i]);
    }
  };
  ASSERT_TRUE(WaitFor(loop, &snap, [&](const ui::Snapshot& s) {
    drain();
    return s.finished;
  }));
  drain();
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kStopRecording)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return !s.recording; }));
  loop.Stop();
  const armlab::gui::LoopStats stats = loop.Stats();
  EXPECT_GT(stats.rtf_measured_fast, 1.0);
  EXPECT_EQ(stats.rtf_measured, stats.rtf_measured_fast);  // nothing paced ran
  EXPECT_GT(stats.plot_ticks_per_bucket_max, 1);
  EXPECT_EQ(stats.plot_samples_dropped, 0u);

  std::ifstream f(csv);
  std::string header, line;
  std::getline(f, header);
  std::vector<std::string> names;
  for (size_t a = 0, b; a <= header.size(); a = b + 1) {
    b = header.find(',', a);
    if (b == std::string::npos) b = header.size();
    names.push_back(header.substr(a, b - a));
  }
  std::vector<double> row_lo(n, 1e300), row_hi(n, -1e300);
  std::vector<int> column(n, -1);
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < names.size(); ++c)
      if (names[c] == scene.channels[i].name) column[i] = static_cast<int>(c);
  size_t rows = 0;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    ++rows;
    std::vector<double> v;
    for (size_t a = 0, b; a <= line.size(); a = b + 1) {
      b = line.find(',', a);
      if (b == std::string::npos) b = line.size();
      v.push_back(std::stod(line.substr(a, b - a)));
    }
    for (size_t i = 0; i < n; ++i) {
      if (column[i] < 0) continue;
      row_lo[i] = std::min(row_lo[i], v[static_cast<size_t>(column[i])]);
      row_hi[i] = std::max(row_hi[i], v[static_cast<size_t>(column[i])]);
    }
  }
  ASSERT_EQ(rows, 500u);
  EXPECT_LT(samples, rows);  // decimated
  EXPECT_GT(samples, 0u);
  size_t compared = 0;
  for (size_t i = 0; i < n; ++i) {
    if (column[i] < 0) continue;
    ++compared;
    const double tol_lo = 1e-6 * std::abs(row_lo[i]) + 1e-12;
    const double tol_hi = 1e-6 * std::abs(row_hi[i]) + 1e-12;
    EXPECT_NEAR(lo[i], row_lo[i], tol_lo) << scene.channels[i].name;
    EXPECT_NEAR(hi[i], row_hi[i], tol_hi) << scene.channels[i].name;
  }
  EXPECT_EQ(compared, n);
}

}  // namespace

// The rows of a recording: the time column's text and each whole row, in order.
std::vector<std::pair<double, std::string>> CsvRows(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);  // the header
  std::vector<std::pair<double, std::string>> rows;
  while (std::getline(f, line)) {
    if (!line.empty()) rows.emplace_back(std::stod(line.substr(0, line.find(','))), line);
  }
  return rows;
}

// Column `name` of a row of the recording `path` (by its header).
double CsvField(const std::string& path, const std::string& row, const std::string& name) {
  std::ifstream f(path);
  std::string header;
  std::getline(f, header);
  std::stringstream hs(header), rs(row);
  std::string h, v;
  while (std::getline(hs, h, ',') && std::getline(rs, v, ',')) {
    if (h == name) return std::stod(v);
  }
  return std::nan("");
}

// Records the loop's ticks to `csv` from now until the (unlooped) run finishes.
void RecordToTheEnd(SimLoop& loop, const std::string& csv, const ui::Command& start) {
  ui::Command rec = Make(ui::CommandType::kStartRecording);
  rec.SetPath(csv);
  ui::Snapshot snap;
  loop.CopySnapshot(&snap);
  // Started (a Run from the start moves the tick, a Branch counts itself), then finished: both
  // marks stay, so a run that starts and ends between two looks is not missed (a loaded host).
  const uint64_t tick0 = snap.tick;
  const auto branches0 = snap.timeline.branches;
  ASSERT_TRUE(loop.Post(rec));
  ASSERT_TRUE(loop.Post(start));
  ASSERT_TRUE(WaitFor(loop, &snap, [&](const ui::Snapshot& s) {
    const bool started =
        start.type == ui::CommandType::kBranch ? s.timeline.branches != branches0 : s.tick != tick0;
    return started && s.finished;
  }));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kStopRecording)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return !s.recording; }));
}

// Issue 20 item 1, the window's timeline: seeking shows a snapshot of the state ring without
// touching the session, the arrow keys' kSeekStep moves one snapshot (10 ms), and Branch
// restores it: with the gains unchanged the ticks after it are the original ones, row for row
// and digit for digit; with another kv they differ.
TEST(SimLoop, BranchFromASeekedSnapshotRepeatsTheTicksOrChangesThemWithTheGains) {
  const std::string dir = TempDir("branch");
  auto owner = std::make_unique<SimLoop>();
  SimLoop& loop = *owner;
  ui::SceneInfo scene;
  ASSERT_TRUE(StartFast(loop, dir, &scene));
  const std::string a = dir + "/a.csv", b = dir + "/b.csv", c = dir + "/c.csv";
  RecordToTheEnd(loop, a, Make(ui::CommandType::kRun));
  ui::Snapshot snap;
  loop.CopySnapshot(&snap);
  const ui::Timeline& tl = snap.timeline;
  EXPECT_EQ(tl.count, 50);  // 0.5 s, one snapshot every 10 ms (the first after the first tick)
  EXPECT_FALSE(tl.back);
  EXPECT_NEAR(tl.t_newest, 0.5, 1e-9);
  const double t_end = snap.t;
  const auto orig = CsvRows(a);
  ASSERT_EQ(orig.size(), 500u);

  // Seek: the snapshot nearest 0.2 s is shown (its record's arm), the session stays at the end.
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSeek, 0, 0.2031)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return s.timeline.back; }));
  EXPECT_NEAR(snap.timeline.t_shown, 0.2, 1e-9);
  EXPECT_EQ(snap.t, t_end) << "seeking does not move the session";
  EXPECT_TRUE(snap.paused);
  // The state at t = 0.2 s is the one after the tick of 0.199 s, whose record the 3D view
  // shows (row 199); the next tick is row 200's.
  size_t row = 0;
  while (row < orig.size() && orig[row].first < 0.2 - 1e-9) ++row;
  ASSERT_EQ(row, 200u);
  EXPECT_NEAR(snap.q[0], CsvField(a, orig[row - 1].second, "q_1_rad"), 1e-9);
  EXPECT_NEAR(snap.q[6], CsvField(a, orig[row - 1].second, "q_7_rad"), 1e-9);
  // One snapshot right, then two left: 0.21 s, 0.19 s.
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSeekStep, 1)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) {
    return std::fabs(s.timeline.t_shown - 0.21) < 1e-9;
  }));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSeekStep, -1)));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSeekStep, -1)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) {
    return std::fabs(s.timeline.t_shown - 0.19) < 1e-9;
  }));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSeekStep, 1)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) {
    return std::fabs(s.timeline.t_shown - 0.2) < 1e-9;
  }));

  // Branch with the gains as they were: every row after 0.2 s is the original one.
  RecordToTheEnd(loop, b, Make(ui::CommandType::kBranch));
  loop.CopySnapshot(&snap);
  EXPECT_EQ(snap.timeline.branches, 1u);
  EXPECT_NEAR(snap.timeline.branch_t, 0.2, 1e-9);
  EXPECT_STREQ(snap.timeline.branch_error.data(), "");
  const auto same = CsvRows(b);
  ASSERT_EQ(same.size(), orig.size() - row) << "the ticks from 0.2 s on";
  for (size_t k = 0; k < same.size(); ++k) {
    ASSERT_EQ(same[k].second, orig[row + k].second) << "row " << k << " after the branch";
  }

  // Branch again from 0.2 s with kv doubled: the ticks after it differ from the original ones.
  const int kv = ParamIndex(scene, "kv");
  ASSERT_GE(kv, 0);
  ui::Command set = Make(ui::CommandType::kSetParam, 0, 2.0 * scene.params[size_t(kv)].value);
  set.SetName("kv");
  set.params_version = scene.params_version;
  ASSERT_TRUE(loop.Post(set));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSeek, 0, 0.2)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) {
    return s.timeline.back && std::fabs(s.timeline.t_shown - 0.2) < 1e-9;
  }));
  RecordToTheEnd(loop, c, Make(ui::CommandType::kBranch));
  const auto changed = CsvRows(c);
  ASSERT_EQ(changed.size(), same.size());
  size_t differ = 0;
  for (size_t k = 0; k < changed.size(); ++k) {
    EXPECT_EQ(changed[k].first, same[k].first);
    differ += changed[k].second != same[k].second;
  }
  EXPECT_GT(differ, changed.size() * 9 / 10) << "kv doubled changes the ticks after the branch";
  loop.Stop();
}

// Branch with another controller chosen since the snapshot: the snapshot restores into its own
// controller, then the session switches to the chosen one and runs on from the moment.
TEST(SimLoop, BranchAfterAControllerSwitchRunsOnWithTheNewController) {
  const std::string dir = TempDir("branch_switch");
  auto owner = std::make_unique<SimLoop>();
  SimLoop& loop = *owner;
  ui::SceneInfo scene;
  ASSERT_TRUE(StartFast(loop, dir, &scene));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kRun)));
  ui::Snapshot snap;
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return s.finished; }));
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSeek, 0, 0.3)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return s.timeline.back; }));
  const auto& names = scene.controller_names;
  const auto it = std::find(names.begin(), names.end(), "pd_ndo");
  ASSERT_NE(it, names.end());
  const int pd = static_cast<int>(it - names.begin());
  ASSERT_NE(pd, snap.controller);
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kSwitchController, pd)));
  ASSERT_TRUE(WaitFor(loop, &snap, [&](const ui::Snapshot& s) { return s.controller == pd; }));
  EXPECT_TRUE(snap.timeline.back) << "a switch keeps the moment shown";
  ASSERT_TRUE(loop.Post(Make(ui::CommandType::kBranch)));
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return s.timeline.branches == 1; }));
  EXPECT_STREQ(snap.timeline.branch_error.data(), "");
  EXPECT_NEAR(snap.timeline.branch_t, 0.3, 1e-9);
  EXPECT_EQ(snap.controller, pd);
  ASSERT_TRUE(WaitFor(loop, &snap, [](const ui::Snapshot& s) { return s.finished; }));
  EXPECT_EQ(snap.controller, pd);
  loop.Stop();
}
