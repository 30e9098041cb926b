// What the Controller tab's Frequency section (and the Lessons menu's bandwidth lesson)
// exchanges with the app's frequency-response worker (app/loops/freq_worker.h), like
// TuneCommand / TuneView with the tuning worker: the panel posts a FreqCommand and reads a
// FreqView; the worker owns the thread and runs the measurement (app/lab/freqresp.h) on its
// own copy of the scenario, never on the live session. Plain data.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace armlab::ui {

enum class FreqCommandType : std::uint8_t {
  kMeasure,  // one measurement with the command's copy of the live session
  kLesson,   // the bandwidth lesson: rbf_ndo with the observer on, then off
  kCancel,
  kClear,  // forget the results shown
};

enum class FreqInput : std::uint8_t { kJointTorque, kEeForce };

struct FreqCommand {
  FreqCommandType type = FreqCommandType::kMeasure;
  std::string scenario;    // the live session's scenario file (kLesson: the lesson's)
  std::string controller;  // the live controller
  // Every gain as the live controller runs it (by name): the measurement runs with these.
  std::vector<std::pair<std::string, double>> gains;
  FreqInput input = FreqInput::kJointTorque;
  int joint = 2;  // 1-based: the injected joint and the measured error's (joint torque)
  int axis = 2;   // ee_force: 0, 1, 2 = x, y, z (base frame)
  double f_lo_Hz = 0.5, f_hi_Hz = 100.0;
  bool hold = true;   // a held pose (q_d(0)) instead of the scenario's reference
  std::string label;  // the curve's label ("" : the worker names it)
};

// One measured response: its lines and how it was measured.
struct FreqCurve {
  std::string label;        // "rbf_ndo, observer on, joint 2"
  bool joint_input = true;  // gain in rad/(N m); else m/N (a tip force)
  std::vector<double> f_Hz, gain, phase_deg, coherence;
  double cpu_s = 0.0;      // FreqRespResult::cpu_s
  double amplitude = 0.0;  // RMS of the multisine (N m or N)
  std::string status;      // "finished" or why it stopped
};

struct FreqView {
  bool running = false;
  std::uint64_t run = 0;  // counts the measurements (and lessons) started
  double progress = 0.0;  // 0..1 of the run under way (a lesson: both measurements)
  double elapsed_s = 0.0;
  std::string message;  // "measuring: observer on", "done in 0.4 s CPU", an error
  // The last results, oldest first (at most kMaxCurves): the plot overlays them.
  static constexpr int kMaxCurves = 4;
  std::vector<FreqCurve> curves;
  // The newest curve against the one before it, when both have the same lines: where
  // |S_new| / |S_before| rises through -3 dB and through 0 dB (the crossover), read off as the
  // bandwidth lesson's table does (app/lab/lessons.h ReadBandwidthCrossings); NaN: no crossing.
  bool compared = false;
  double cross_minus3db_Hz = NAN, cross_0db_Hz = NAN;
  // The bandwidth lesson: its title, caption and scenario (below assets/), set by the worker
  // from the lab's (app/lab/lessons.h); `lesson_run`: the run that was the lesson (0: none
  // yet), `lesson_done` when both measurements finished; the observer's corner c / 2 pi.
  std::string lesson_title, lesson_caption, lesson_scenario;
  std::uint64_t lesson_run = 0;
  bool lesson_done = false;
  double lesson_corner_Hz = NAN;
};

// Implemented by the app's frequency-response worker; the panel holds a pointer (null: none).
class FreqChannel {
 public:
  virtual ~FreqChannel() = default;
  virtual void Post(const FreqCommand& command) = 0;  // never blocks on a measurement
  virtual void CopyView(FreqView* out) = 0;
};

}  // namespace armlab::ui
