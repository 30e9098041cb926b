// The GUI's background frequency response (app/loops/freq_worker.h) without a window, driven as
// the Frequency section drives it: a FreqCommand in, the FreqView polled as once a frame. Also
// runs under ThreadSanitizer (the worker thread against the polling one).
#include "app/loops/freq_worker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "app/lab/freqresp.h"
#include "app/lab/lessons.h"
#include "app/lab/scenario.h"
#include "app/lab/session.h"
#include "app/lab/study.h"

namespace armlab::gui {
namespace {

using Clock = std::chrono::steady_clock;
const std::string kSpiral = std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json";

// A measurement as the panel builds it: the scenario, its controller and every gain.
ui::FreqCommand MeasureCommand(double f_lo_Hz, double f_hi_Hz) {
  const sim::Scenario sc = sim::LoadScenario(kSpiral);
  ui::FreqCommand c;
  c.scenario = kSpiral;
  c.controller = sc.controller.name;
  for (const auto& g : sim::ScenarioGains(sc)) c.gains.emplace_back(g.name, g.value);
  c.joint = 2;
  c.f_lo_Hz = f_lo_Hz;
  c.f_hi_Hz = f_hi_Hz;
  return c;
}

bool WaitView(FreqWorker& w, ui::FreqView* v, const std::function<bool(const ui::FreqView&)>& pred,
              double timeout_s, std::vector<double>* progress = nullptr) {
  const auto end = Clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1000));
  for (;;) {
    w.CopyView(v);
    if (progress && (progress->empty() || progress->back() != v->progress))
      progress->push_back(v->progress);
    if (pred(*v)) return true;
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// The curve's lines equal, to the bit, those of a headless measurement.
void ExpectSameLines(const ui::FreqCurve& c, const sim::FreqRespResult& r) {
  ASSERT_EQ(c.f_Hz.size(), r.lines.size());
  ASSERT_GT(r.lines.size(), 10u);
  for (size_t k = 0; k < r.lines.size(); ++k) {
    EXPECT_EQ(c.f_Hz[k], r.lines[k].f_Hz) << k;
    EXPECT_EQ(c.gain[k], r.lines[k].gain) << k;
    EXPECT_EQ(c.phase_deg[k], r.lines[k].phase_deg) << k;
    EXPECT_EQ(c.coherence[k], r.lines[k].coherence) << k;
  }
  EXPECT_EQ(c.amplitude, r.amplitude);
  EXPECT_EQ(c.status, r.status);
}

// One measurement on 0.5-100 Hz: the progress grows through the run, and the curve's lines
// (gain, phase, coherence) are a headless MeasureFrequencyResponse's on the same spec, bit for
// bit. A second start while it runs is refused, not queued.
TEST(FreqWorker, MeasuresInTheBackgroundLikeTheHeadlessMeasurement) {
  FreqWorker w;
  w.Start();
  const ui::FreqCommand c = MeasureCommand(0.5, 100.0);
  w.Post(c);
  w.Post(c);  // refused: one runs
  ui::FreqView v;
  std::vector<double> progress;
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::FreqView& x) { return !x.running; }, 120, &progress))
      << v.message;
  EXPECT_EQ(v.run, 1u) << "the second start was taken";
  ASSERT_EQ(v.curves.size(), 1u) << v.message;
  EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end()));
  int between = 0;
  for (double p : progress) between += p > 0.0 && p < 1.0;
  EXPECT_GE(between, 2) << "progress reported while it ran";
  EXPECT_EQ(v.progress, 1.0);
  EXPECT_EQ(v.message.rfind("done", 0), 0u) << v.message;
  EXPECT_EQ(v.curves[0].label, "rbf_ndo, observer on, joint 2");
  EXPECT_FALSE(v.compared);

  sim::GainSet live;
  live.controller = c.controller;
  live.gains = c.gains;
  const sim::Scenario sc = sim::LoadScenario(kSpiral, sim::GainSetOverrides(live));
  sim::FreqRespSpec spec;
  spec.joint = 2;
  spec.f_lo_Hz = 0.5;
  spec.f_hi_Hz = 100.0;
  spec.linearity = false;
  const sim::FreqRespResult r = sim::MeasureFrequencyResponse(sc, spec);
  ExpectSameLines(v.curves[0], r);
  std::cout << "one window measurement, 0.5-100 Hz, " << r.lines.size()
            << " lines: " << v.curves[0].cpu_s << " s CPU (headless: " << r.cpu_s << " s)\n";
  w.Stop();
}

// Cancel ends a long measurement (0.05-100 Hz: 20 s windows, 200 s simulated) within a short
// time, adds no curve, and the worker takes the next one.
TEST(FreqWorker, CancelStopsTheMeasurementWithinAShortTime) {
  FreqWorker w;
  w.Start();
  w.Post(MeasureCommand(0.05, 100.0));
  ui::FreqView v;
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::FreqView& x) { return x.progress > 0.0; }, 120))
      << v.message;
  ui::FreqCommand cancel;
  cancel.type = ui::FreqCommandType::kCancel;
  const auto t0 = Clock::now();
  w.Post(cancel);
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::FreqView& x) { return !x.running; }, 30))
      << v.message;
  const double took = std::chrono::duration<double>(Clock::now() - t0).count();
  std::cout << "cancelled at " << 100 * v.progress << " %, stopped " << 1e3 * took
            << " ms after Cancel\n";
  EXPECT_LT(took, 0.5);
  EXPECT_LT(v.progress, 1.0);
  EXPECT_EQ(v.message, "cancelled");
  EXPECT_TRUE(v.curves.empty());
  w.Post(MeasureCommand(2.0, 100.0));
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::FreqView& x) { return !x.running; }, 120))
      << v.message;
  EXPECT_EQ(v.run, 2u);
  EXPECT_EQ(v.curves.size(), 1u) << v.message;
}

// A live session stepped on this thread while the worker measures runs exactly as one stepped
// alone: the worker works on its own copy and never touches it.
TEST(FreqWorker, TheLiveSessionIsUntouched) {
  sim::Session alone(sim::LoadScenario(kSpiral));
  sim::Session live(sim::LoadScenario(kSpiral));
  FreqWorker w;
  w.Start();
  w.Post(MeasureCommand(1.0, 100.0));
  ui::FreqView v;
  int ticks = 0;
  do {
    const bool more = alone.Step();
    ASSERT_EQ(live.Step(), more) << "tick " << ticks;
    if (!more) {  // the run ended: both start over, as the window's loop does
      alone.Reset();
      live.Reset();
      continue;
    }
    ++ticks;
    ASSERT_EQ(alone.last().q, live.last().q) << "tick " << ticks;
    ASSERT_EQ(alone.last().tau, live.last().tau) << "tick " << ticks;
    w.CopyView(&v);
  } while (v.running && ticks < 1000000);
  EXPECT_EQ(v.curves.size(), 1u) << v.message;
  EXPECT_GT(ticks, 10);
  std::cout << ticks << " live ticks while the worker measured\n";
}

// The Lessons menu's bandwidth lesson: both measurements of the lab's lesson spec (observer on
// and off), overlaid (off, then on: the view compares the newest over the one before), and the
// crossovers the headless table states, to the bit.
TEST(FreqWorker, TheBandwidthLessonMeasuresOnAndOffAndReadsTheCrossover) {
  FreqWorker w;
  w.Start();
  ui::FreqView v;
  w.CopyView(&v);
  EXPECT_EQ(v.lesson_title, sim::kBandwidthLessonTitle);
  EXPECT_EQ(v.lesson_scenario, sim::kBandwidthLessonScenario);
  ui::FreqCommand c;
  c.type = ui::FreqCommandType::kLesson;
  c.scenario = kSpiral;
  w.Post(c);
  std::vector<double> progress;
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::FreqView& x) { return !x.running; }, 120, &progress))
      << v.message;
  EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end()));
  ASSERT_TRUE(v.lesson_done) << v.message;
  EXPECT_EQ(v.lesson_run, v.run);
  ASSERT_EQ(v.curves.size(), 2u);
  EXPECT_EQ(v.curves[0].label, "lesson: observer off");
  EXPECT_EQ(v.curves[1].label, "lesson: observer on");
  ASSERT_TRUE(v.compared);
  sim::FreqRespResult r[2];
  for (int i = 0; i < 2; ++i) {
    r[i] = sim::MeasureFrequencyResponse(sim::BandwidthLessonScenario(kSpiral, i == 0),
                                         sim::BandwidthLessonSpec());
  }
  ExpectSameLines(v.curves[1], r[0]);
  ExpectSameLines(v.curves[0], r[1]);
  const sim::BandwidthCrossings x = sim::ReadBandwidthCrossings(r[0].lines, r[1].lines);
  ASSERT_TRUE(std::isfinite(x.f_minus3db_Hz));
  EXPECT_EQ(v.cross_minus3db_Hz, x.f_minus3db_Hz);
  EXPECT_EQ(v.cross_0db_Hz, x.f_crossover_Hz);
  EXPECT_TRUE(std::isfinite(v.lesson_corner_Hz));
  std::cout << "lesson: -3 dB at " << v.cross_minus3db_Hz << " Hz, 0 dB at " << v.cross_0db_Hz
            << " Hz, corner " << v.lesson_corner_Hz << " Hz; " << v.message << "\n";
}

// The tip-force input on the scenario's reference (not a held pose): labelled by its axis, in
// m/N, the headless measurement's lines to the bit; Clear forgets the curves.
TEST(FreqWorker, TipForceOnTheReferenceAndClear) {
  FreqWorker w;
  w.Start();
  ui::FreqCommand c = MeasureCommand(1.0, 100.0);
  c.input = ui::FreqInput::kEeForce;
  c.axis = 2;
  c.hold = false;
  w.Post(c);
  ui::FreqView v;
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::FreqView& x) { return !x.running; }, 120))
      << v.message;
  ASSERT_EQ(v.curves.size(), 1u) << v.message;
  EXPECT_EQ(v.curves[0].label, "rbf_ndo, observer on, tip force z");
  EXPECT_FALSE(v.curves[0].joint_input);
  sim::GainSet live;
  live.controller = c.controller;
  live.gains = c.gains;
  sim::FreqRespSpec spec;
  spec.input = sim::FreqRespSpec::Input::kEeForce;
  spec.axis = 2;
  spec.f_lo_Hz = 1.0;
  spec.f_hi_Hz = 100.0;
  spec.hold = false;
  spec.linearity = false;
  ExpectSameLines(v.curves[0], sim::MeasureFrequencyResponse(
                                   sim::LoadScenario(kSpiral, sim::GainSetOverrides(live)), spec));
  ui::FreqCommand clear;
  clear.type = ui::FreqCommandType::kClear;
  w.Post(clear);
  w.CopyView(&v);
  EXPECT_TRUE(v.curves.empty());
}

// A band past Nyquist: the view says why, no curve.
TEST(FreqWorker, ABadBandIsReported) {
  FreqWorker w;
  w.Start();
  w.Post(MeasureCommand(1.0, 900.0));
  ui::FreqView v;
  ASSERT_TRUE(WaitView(
      w, &v, [](const ui::FreqView& x) { return !x.running; }, 60));
  EXPECT_TRUE(v.curves.empty());
  EXPECT_NE(v.message.find("half the control rate"), std::string::npos) << v.message;
}

}  // namespace
}  // namespace armlab::gui
