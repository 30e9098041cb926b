// The guided experiments (issue 9 item 3): each lesson is a scenario and an A/B pair of
// settings run back to back, the log columns to overlay and a two-line caption saying what to
// look at. One table serves `armlab lesson` (headless: both runs, a comparison table, overlay
// SVGs) and the GUI's Lessons menu (both runs overlaid in the scopes).
#pragma once

#include <atomic>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "app/lab/freqresp.h"
#include "app/lab/session.h"

namespace armlab::sim {

// One panel of an overlay: its columns drawn for run A (solid) and run B (dashed).
struct LessonPanel {
  std::string title;
  std::vector<ChannelRef> channels;  // channels of the tick record (labelled by CSV name)
};

// One overlay file (and GUI scope set), panels stacked.
struct LessonPlot {
  std::string file;            // overlay_<file>.svg
  std::string title, y_label;  // y_label with the unit after `scale`
  std::vector<LessonPanel> panels;
  double scale = 1.0;              // e.g. 1e3: m -> mm
  double t0_s = 0.0, t1_s = -1.0;  // time window; t1_s < 0: the whole run. Under 0.1 s: ms
  bool milliseconds() const { return t1_s >= 0 && t1_s - t0_s < 0.1; }
};

struct LessonArm {
  std::string label;              // "observer on"
  std::vector<std::string> sets;  // scenario overrides, as `armlab run --set`
};

struct Lesson {
  std::string name;               // `armlab lesson NAME`
  std::string title;              // menu entry
  std::string caption;            // two lines (one '\n'): what the pair shows, what to look at
  std::string scenario;           // below assets/, e.g. "scenarios/paper_spiral.json"
  std::vector<std::string> sets;  // overrides both arms share
  LessonArm a, b;
  std::vector<LessonPlot> plots;  // the first one is the one the GUI overlays first
  // When t1 > t0: the table also has the tip error's RMS over [t0, t1] s (rows
  // window_rms_x/y/z), for an effect the whole-run figures dilute (a step late in the run).
  double window_t0_s = 0.0, window_t1_s = -1.0;
};

// Every lesson, in menu order.
const std::vector<Lesson>& Lessons();
// nullptr when there is no lesson of that name.
const Lesson* FindLesson(const std::string& name);

// The scenario of one arm: the lesson's file with its shared overrides, then the arm's, then
// `extra` (the user's --set). Throws ScenarioError as LoadScenario does.
Scenario LessonScenario(const Lesson& lesson, const std::string& scenario_path, bool arm_b,
                        const std::vector<std::string>& extra = {});

// Both arms run to the end (a divergence is a result, not an error: lesson e is one).
// With `stop`: when it becomes true (a signal) the arm under way ends there and the other is
// not run (left null; also an arm stopped while its reference was built).
struct LessonResult {
  std::unique_ptr<Session> a, b;
};
LessonResult RunLesson(const Lesson& lesson, const std::string& scenario_path,
                       const std::vector<std::string>& extra = {},
                       const std::atomic<bool>* stop = nullptr);

// One line of an A/B metrics table: both values and b / a (NaN when a is 0).
struct MetricPair {
  std::string name;
  double a = 0.0, b = 0.0, ratio = 0.0;
};
// The comparable figures of two runs (timing figures left out: they measure the machine).
std::vector<MetricPair> CompareMetrics(const Metrics& a, const Metrics& b);
// The lesson's table: CompareMetrics of both runs, then its window's rows (if it has one).
std::vector<MetricPair> LessonTable(const Lesson& lesson, const LessonResult& result);

// DIR/A and DIR/B (each as `armlab run` writes it: log.csv, metrics.json, plots),
// DIR/table.md and DIR/table.csv (metric, A, B, B/A), DIR/overlay_<plot>.svg, DIR/README.md
// (title, caption, what each arm set, the table). Returns the files written at DIR's top.
std::vector<std::string> WriteLessonOutputs(const Lesson& lesson, const LessonResult& result,
                                            const std::string& dir);
// A lesson stopped by a signal: the arms that ran (A/, B/ as `armlab run` writes them, the
// one cut short with "status": "interrupted") and DIR/README.md saying where it stopped.
std::vector<std::string> WriteInterruptedLesson(const Lesson& lesson, const LessonResult& result,
                                                const std::string& dir, const std::string& note);
// Every name `armlab lesson` may write in DIR (what a later lesson into it replaces).
std::vector<std::string> LessonOutputNames();

// The frequency-domain lesson "bandwidth" (observer bandwidth; app/lab/lesson_bandwidth.cpp):
// rbf_ndo with its observer on and off, |S| = |e_2 / d_2| measured by `armlab freqresp` on a
// held pose over 0.5-100 Hz, and the frequencies where the observer's benefit |S_on| / |S_off|
// rises through -3 dB and through 0 dB (the crossover), read off the measured lines.
constexpr const char* kBandwidthLesson = "bandwidth";
constexpr const char* kBandwidthLessonTitle =
    "(g) Observer bandwidth: |S| with the observer on and off";
// Its two lines, as the Lessons menu's caption shows them (the window's Frequency section).
constexpr const char* kBandwidthLessonCaption =
    "rbf_ndo on a held pose, a 1 N m RMS multisine at joint 2: |S| = |e_2 / d_2| with the "
    "observer on and off.\nBelow the crossover the observer rejects the disturbance (on under "
    "off); above it, it amplifies (the waterbed).";
constexpr const char* kBandwidthLessonScenario = "scenarios/paper_spiral.json";  // below assets/
// The lesson's measurement (one spec for `armlab lesson bandwidth` and the window): joint 2,
// 0.5-100 Hz, 40 lines per decade, 1 N m RMS, 16 periods averaged, no linearity check.
FreqRespSpec BandwidthLessonSpec(const std::atomic<bool>* stop = nullptr);
// The scenario of one measurement: the lesson's overrides (rbf_ndo, tau_d and the step off),
// the observer on or off, then `extra` (the user's --set). Throws ScenarioError.
Scenario BandwidthLessonScenario(const std::string& scenario_path, bool observer_on,
                                 const std::vector<std::string>& extra = {});
// The frequencies where |S_on| / |S_off| rises through -3 dB and through 0 dB (the crossover),
// log-interpolated between two measured lines; NaN where it does not.
struct BandwidthCrossings {
  double f_minus3db_Hz = NAN, f_crossover_Hz = NAN;
};
BandwidthCrossings ReadBandwidthCrossings(const std::vector<FreqRespLine>& on,
                                          const std::vector<FreqRespLine>& off);
struct BandwidthLessonResult {
  double f_minus3db_Hz = NAN, f_crossover_Hz = NAN;  // NaN: the ratio does not cross
  double ndo_c = NAN;                                // the observer's gain c (rad/s)
  std::string table;                                 // markdown
};
// Writes DIR/on, DIR/off (as armlab freqresp writes them), DIR/bode_overlay.svg, DIR/table.md,
// DIR/table.csv, DIR/README.md. `extra`: the user's --set, after the lesson's.
// With `stop`: Interrupted (reference.h) within a tick of it becoming true.
BandwidthLessonResult RunBandwidthLesson(const std::string& scenario_path,
                                         const std::vector<std::string>& extra,
                                         const std::string& dir,
                                         const std::atomic<bool>* stop = nullptr);

}  // namespace armlab::sim
