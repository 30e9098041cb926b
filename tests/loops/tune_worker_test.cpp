// The optimiser core (app/lab/tune.h) on a known objective, and the GUI's background gain
// tuning without a window (app/loops/tune_worker.h), driven as the Tune section drives it: a
// TuneCommand in, the TuneView polled as once a frame. Also runs under ThreadSanitizer (the
// worker thread against the polling one).
#include "app/loops/tune_worker.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "app/lab/scenario.h"
#include "app/lab/session.h"
#include "app/lab/study.h"
#include "app/lab/tune.h"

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

// The optimiser core (app/lab/tune.h) on a known bowl: J = (log10 a - 0.5)^2 + (b - 0.3)^2
// + 1e-4, a on a log scale over [0.1, 10], b linear over [-1, 1].
sim::TuneSpec Bowl(int budget) {
  sim::GainRange a{"a", 1.0, 0.1, 10.0, true, "", control::ParamKind::kReal};
  sim::GainRange b{"b", 0.0, -1.0, 1.0, false, "", control::ParamKind::kReal};
  sim::TuneSpec spec;
  spec.dims = sim::TuneDims({a, b}, {"a", "b"}, "bowl");
  spec.budget = budget;
  return spec;
}
sim::TuneEval BowlEval(const std::vector<double>& x) {
  sim::TuneEval e;
  e.objective = std::pow(std::log10(x[0]) - 0.5, 2) + std::pow(x[1] - 0.3, 2) + 1e-4;
  return e;
}

TEST(Tune, FindsTheBottomOfABowlAndReportsEachEvaluation) {
  const sim::TuneSpec spec = Bowl(60);
  EXPECT_TRUE(spec.dims[0].log);
  EXPECT_FALSE(spec.dims[1].log);
  int reports = 0;
  const sim::TuneResult r = sim::Tune(
      spec, [](const std::vector<double>& x, size_t) { return BowlEval(x); },
      [&](const sim::TuneProgress& p) {
        ++reports;
        EXPECT_LE(p.best_objective, p.default_objective);
        EXPECT_EQ(p.budget, 60);
      });
  ASSERT_FALSE(r.history.empty());
  EXPECT_FALSE(r.cancelled);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.Default().gains, (std::vector<double>{1.0, 0.0}));
  EXPECT_GE(reports, static_cast<int>(r.history.size()));
  // From J = 0.25 + 0.09 at (1, 0) to within 1e-6 of the floor.
  EXPECT_LT(r.Best().objective, 1e-4 + 1e-6) << r.stop;
  EXPECT_NEAR(std::log10(r.Best().gains[0]), 0.5, 1e-3);
  EXPECT_NEAR(r.Best().gains[1], 0.3, 1e-3);
  const sim::GainSet gs =
      sim::TunedGainSet("bowl", {spec.dims[0].gain, spec.dims[1].gain}, spec.dims, r.Best());
  ASSERT_EQ(gs.gains.size(), 2u);
  EXPECT_EQ(gs.gains[0].second, r.Best().gains[0]);
}

TEST(Tune, CancelStopsBeforeTheNextEvaluation) {
  std::atomic<bool> cancel{false};
  size_t calls = 0, after_cancel = 0;
  const sim::TuneResult r = sim::Tune(
      Bowl(60),
      [&](const std::vector<double>& x, size_t) {
        ++calls;
        after_cancel += cancel ? 1 : 0;
        return BowlEval(x);
      },
      [&](const sim::TuneProgress& p) {
        if (p.evaluations >= 3) cancel = true;
      },
      &cancel);
  EXPECT_TRUE(r.cancelled);
  EXPECT_EQ(r.stop, "cancelled");
  EXPECT_EQ(after_cancel, 0u);
  EXPECT_LE(calls, 4u);
  EXPECT_EQ(r.history.size(), calls);
}

TEST(Tune, AnEvaluatorErrorStopsTheRunAndIsReported) {
  const sim::TuneResult r = sim::Tune(Bowl(60), [](const std::vector<double>& x, size_t k) {
    if (k == 2) throw std::runtime_error("interrupted");
    return BowlEval(x);
  });
  EXPECT_EQ(r.error, "interrupted");
  EXPECT_EQ(r.stop, "stopped: interrupted");
  EXPECT_EQ(r.history.size(), 2u);
}

TEST(Tune, BadGainListsAreRefusedByName) {
  sim::GainRange on{"on", 1.0, 0.0, 1.0, false, "", control::ParamKind::kBool};
  sim::GainRange a{"a", 1.0, 0.1, 10.0, true, "", control::ParamKind::kReal};
  auto message = [&](const std::vector<std::string>& names) {
    try {
      sim::TuneDims({on, a}, names, "c");
    } catch (const sim::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message({"zeta"}).find("has no gain 'zeta' (its gains: on, a)"), std::string::npos);
  EXPECT_NE(message({"a", "a"}).find("a is given twice"), std::string::npos);
  EXPECT_NE(message({"on"}).find("not a real-valued gain"), std::string::npos);
  EXPECT_NE(message({}).find("expected a comma-separated list"), std::string::npos);
}

// The run ends within its budget, the progress only grows, and the gain-set file it writes
// holds the best gains: a fresh headless run with that file scores the reported best J exactly.
TEST(TuneWorker, RunsInTheBackgroundAndWritesTheBestGains) {
  TuneWorker w;
  w.Start();
  const std::string out = Out("gains_tuned.json");
  const int budget = 4;
  const ui::TuneCommand second = StartCommand(Out("gains_second.json"), budget);
  w.Post(StartCommand(out, budget));
  ui::TuneView v;
  w.CopyView(&v);
  EXPECT_TRUE(v.running);
  // A second start while it runs is refused, not queued.
  w.Post(second);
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
  EXPECT_EQ(v.run, 1u) << "the second start was taken";
  EXPECT_FALSE(fs::exists(second.out));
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
