// The GUI's background gain tuning without a window (app/gui/tune_worker.h), driven as the Tune
// section drives it: a TuneCommand in, the TuneView polled as once a frame. Also runs under
// ThreadSanitizer (the worker thread against the polling one).
#include "app/gui/tune_worker.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "engine/sim/scenario.h"
#include "engine/sim/session.h"
#include "engine/sim/study.h"

namespace armlab::gui {
namespace {

namespace fs = std::filesystem;

const std::string kSpiral = std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json";
constexpr double kRunLength = 0.3;  // s of each tuning run

// A Start command as the panel builds it: the scenario, its controller and every gain.
ui::TuneCommand StartCommand(const std::string& out, int budget) {
  const sim::Scenario sc = sim::LoadScenario(kSpiral);
  ui::TuneCommand c;
  c.scenario = kSpiral;
  c.controller = sc.controller.name;
  for (const auto& g : sim::ScenarioGains(sc)) c.gains.emplace_back(g.name, g.value);
  c.tune = {"lambda", "kv"};
  c.budget = budget;
  c.duration_s = kRunLength;
  c.out = out;
  return c;
}

bool WaitView(TuneWorker& w, ui::TuneView* v, const std::function<bool(const ui::TuneView&)>& pred,
              double timeout_s, std::vector<int>* seen = nullptr) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  for (;;) {
    w.CopyView(v);
    if (seen && (seen->empty() || seen->back() != v->evaluations)) seen->push_back(v->evaluations);
    if (pred(*v)) return true;
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

std::string Out(const std::string& name) {
  const fs::path dir = fs::path(LOOPS_TEST_TMP) / "tune_worker";
  fs::create_directories(dir);
  fs::remove(dir / name);
  return (dir / name).string();
}

// The run ends within its budget, the progress only grows, and the gain-set file it writes
// holds the best gains: a fresh headless run with that file scores the reported best J exactly.
TEST(TuneWorker, RunsInTheBackgroundAndWritesTheBestGains) {
  TuneWorker w;
  w.Start();
  const std::string out = Out("gains_tuned.json");
  const int budget = 4;
  w.Post(StartCommand(out, budget));
  ui::TuneView v;
  w.CopyView(&v);
  EXPECT_TRUE(v.running);
  // A second start while it runs is refused, not queued.
  w.Post(StartCommand(Out("gains_second.json"), budget));
  std::vector<int> seen;
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::TuneView& x) { return !x.running; }, 300, &seen))
      << v.message;
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_TRUE(v.done) << v.message;
  EXPECT_EQ(v.gains_file, out);
  EXPECT_GE(v.evaluations, 1);
  EXPECT_LE(v.evaluations, budget);
  EXPECT_EQ(v.budget, budget);
  EXPECT_LE(v.best_objective, v.default_objective);
  EXPECT_GT(v.elapsed_s, 0.0);
  EXPECT_EQ(v.message.rfind("done: ", 0), 0u) << v.message;
  EXPECT_FALSE(fs::exists(Out("gains_second.json")));
  ASSERT_EQ(v.names.size(), 2u);
  ASSERT_EQ(v.best_gains.size(), 2u);

  const sim::GainSet gs = sim::LoadGainSetFile(out);
  EXPECT_EQ(gs.controller, v.controller);
  for (size_t i = 0; i < v.names.size(); ++i) {
    bool found = false;
    for (const auto& [name, value] : gs.gains) {
      if (name != v.names[i]) continue;
      found = true;
      EXPECT_EQ(value, v.best_gains[i]) << name;
    }
    EXPECT_TRUE(found) << v.names[i];
  }
  std::vector<std::string> sets = sim::GainSetOverrides(gs);
  sets.push_back("duration_s=0.3");
  sim::Session session(sim::LoadScenario(kSpiral, sets));
  ASSERT_EQ(session.RunToEnd(), sim::Session::Status::kFinished);
  const auto& m = session.metrics();
  EXPECT_EQ(m.mse_m2.x() + m.mse_m2.y() + m.mse_m2.z(), v.best_objective);
  w.Stop();
}

// Cancel stops a long run after the evaluation under way; the best gains so far are written.
TEST(TuneWorker, CancelStopsTheRunAndKeepsTheBestSoFar) {
  TuneWorker w;
  w.Start();
  const std::string out = Out("gains_cancelled.json");
  const int budget = 5000;
  w.Post(StartCommand(out, budget));
  ui::TuneView v;
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::TuneView& x) { return x.evaluations >= 1; }, 300))
      << v.message;
  ui::TuneCommand cancel;
  cancel.type = ui::TuneCommandType::kCancel;
  w.Post(cancel);
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::TuneView& x) { return !x.running; }, 120))
      << v.message;
  EXPECT_EQ(v.message.rfind("cancelled", 0), 0u) << v.message;
  EXPECT_LT(v.evaluations, budget);
  EXPECT_TRUE(v.done);
  EXPECT_TRUE(fs::exists(out));
  // The worker takes the next run.
  const std::string again = Out("gains_again.json");
  w.Post(StartCommand(again, 1));
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::TuneView& x) { return !x.running; }, 300))
      << v.message;
  EXPECT_TRUE(v.done) << v.message;
  EXPECT_EQ(v.run, 2u);
  EXPECT_TRUE(fs::exists(again));
}

// A gain the controller does not have: the view says so, nothing is written.
TEST(TuneWorker, AnUnknownGainIsReported) {
  TuneWorker w;
  w.Start();
  ui::TuneCommand c = StartCommand(Out("gains_bad.json"), 3);
  c.tune = {"zeta"};
  w.Post(c);
  ui::TuneView v;
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::TuneView& x) { return !x.running; }, 60));
  EXPECT_FALSE(v.done);
  EXPECT_NE(v.message.find("zeta"), std::string::npos) << v.message;
  EXPECT_FALSE(fs::exists(c.out));
}

}  // namespace
}  // namespace armlab::gui
