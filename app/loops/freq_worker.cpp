#include "app/loops/freq_worker.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

#include "app/lab/freqresp.h"
#include "app/lab/lessons.h"
#include "app/lab/reference.h"
#include "app/lab/scenario.h"
#include "app/lab/study.h"

namespace armlab::gui {
namespace {

constexpr double kPi = 3.141592653589793;

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// The measurement a command asks for, on the command's copy of the live session.
sim::FreqRespSpec SpecOf(const ui::FreqCommand& c) {
  sim::FreqRespSpec spec;
  spec.input = c.input == ui::FreqInput::kEeForce ? sim::FreqRespSpec::Input::kEeForce
                                                  : sim::FreqRespSpec::Input::kJointTorque;
  spec.joint = c.joint;
  spec.axis = c.axis;
  spec.f_lo_Hz = c.f_lo_Hz;
  spec.f_hi_Hz = c.f_hi_Hz;
  spec.hold = c.hold;
  spec.linearity = false;  // the window shows one measurement per curve
  return spec;
}

ui::FreqCurve CurveOf(const sim::FreqRespResult& r, const sim::FreqRespSpec& spec,
                      std::string label) {
  ui::FreqCurve c;
  c.label = std::move(label);
  c.joint_input = spec.input == sim::FreqRespSpec::Input::kJointTorque;
  for (const auto& l : r.lines) {
    c.f_Hz.push_back(l.f_Hz);
    c.gain.push_back(l.gain);
    c.phase_deg.push_back(l.phase_deg);
    c.coherence.push_back(l.coherence);
  }
  c.cpu_s = r.cpu_s;
  c.amplitude = r.amplitude;
  c.status = r.status;
  return c;
}

std::vector<sim::FreqRespLine> LinesOf(const ui::FreqCurve& c) {
  std::vector<sim::FreqRespLine> lines(c.f_Hz.size());
  for (size_t k = 0; k < lines.size(); ++k) {
    lines[k].f_Hz = c.f_Hz[k];
    lines[k].gain = c.gain[k];
  }
  return lines;
}

double GainOf(const sim::Scenario& sc, const char* name) {
  for (const auto& g : sim::ScenarioGains(sc)) {
    if (g.name == name) return g.value;
  }
  return NAN;
}

}  // namespace

FreqWorker::FreqWorker() {
  view_.lesson_title = sim::kBandwidthLessonTitle;
  view_.lesson_caption = sim::kBandwidthLessonCaption;
  view_.lesson_scenario = sim::kBandwidthLessonScenario;
}

FreqWorker::~FreqWorker() { Stop(); }

void FreqWorker::Start() {
  thread_.Start("armlab-freq", [this](const ui::FreqCommand& c) { Run(c); });
}

void FreqWorker::Stop() { thread_.Stop(); }

void FreqWorker::Post(const ui::FreqCommand& command) {
  {
    std::lock_guard<std::mutex> lock(thread_.mutex());
    if (command.type == ui::FreqCommandType::kCancel) {
      if (view_.running) {
        thread_.cancel() = true;
        view_.message = "cancelling ...";
      }
      return;
    }
    if (view_.running) {
      view_.message = "a measurement is under way: cancel it first";
      return;
    }
    if (command.type == ui::FreqCommandType::kClear) {
      view_.curves.clear();
      view_.compared = false;
      view_.message.clear();
      return;
    }
    thread_.PushLocked(command);
    view_.running = true;
    ++view_.run;
    view_.progress = 0.0;
    view_.elapsed_s = 0.0;
    if (command.type == ui::FreqCommandType::kLesson) {
      view_.lesson_run = view_.run;
      view_.lesson_done = false;
    }
    view_.message = "starting";
  }
  thread_.Wake();
}

void FreqWorker::CopyView(ui::FreqView* out) {
  std::lock_guard<std::mutex> lock(thread_.mutex());
  *out = view_;
  if (view_.running) out->elapsed_s = thread_.ElapsedLocked();
}

void FreqWorker::Run(const ui::FreqCommand& c) {
  std::string message;
  try {
    if (c.type == ui::FreqCommandType::kLesson) {
      Lesson(c);
    } else {
      Measure(c);
    }
  } catch (const sim::Interrupted&) {
    message = thread_.quitting() ? "stopped: the window closed" : "cancelled";
  } catch (const std::exception& e) {
    message = std::string("frequency response: ") + e.what();
  }
  Update([&](ui::FreqView& v) {
    v.running = false;
    if (!message.empty()) v.message = message;
    v.elapsed_s = thread_.ElapsedLocked();
  });
}

void FreqWorker::AddCurve(ui::FreqCurve curve) {
  // Caller holds the lock (through Update).
  view_.curves.push_back(std::move(curve));
  while (view_.curves.size() > static_cast<size_t>(ui::FreqView::kMaxCurves))
    view_.curves.erase(view_.curves.begin());
  const size_t n = view_.curves.size();
  view_.compared = n >= 2 && view_.curves[n - 1].f_Hz == view_.curves[n - 2].f_Hz &&
                   view_.curves[n - 1].joint_input == view_.curves[n - 2].joint_input;
  view_.cross_minus3db_Hz = view_.cross_0db_Hz = NAN;
  if (view_.compared) {
    const sim::BandwidthCrossings x =
        sim::ReadBandwidthCrossings(LinesOf(view_.curves[n - 1]), LinesOf(view_.curves[n - 2]));
    view_.cross_minus3db_Hz = x.f_minus3db_Hz;
    view_.cross_0db_Hz = x.f_crossover_Hz;
  }
}

void FreqWorker::Measure(const ui::FreqCommand& c) {
  // The copy: the live session's file, its controller and every gain as it runs them.
  sim::GainSet live;
  live.controller = c.controller;
  live.gains = c.gains;
  const sim::Scenario scenario = sim::LoadScenario(c.scenario, sim::GainSetOverrides(live));
  sim::FreqRespSpec spec = SpecOf(c);
  spec.stop = &thread_.cancel();
  spec.progress = [this](double f) { Update([f](ui::FreqView& v) { v.progress = f; }); };
  std::string label = c.label;
  if (label.empty()) {
    label = c.controller;
    const double ndo = GainOf(scenario, "ndo_on");
    if (std::isfinite(ndo)) label += ndo != 0.0 ? ", observer on" : ", observer off";
    label += c.input == ui::FreqInput::kEeForce
                 ? std::string(", tip force ") + "xyz"[std::clamp(c.axis, 0, 2)]
                 : ", joint " + std::to_string(c.joint);
  }
  Update([&label](ui::FreqView& v) { v.message = "measuring: " + label; });
  const sim::FreqRespResult r = sim::MeasureFrequencyResponse(scenario, spec);
  Update([&](ui::FreqView& v) {
    AddCurve(CurveOf(r, spec, label));
    v.progress = 1.0;
    v.message = (r.status == "finished" ? std::string("done") : r.status) + ": " +
                std::to_string(r.lines.size()) + " lines, " + Fmt("%.2f", r.cpu_s) + " s CPU";
  });
}

void FreqWorker::Lesson(const ui::FreqCommand& c) {
  const char* arm[2] = {"lesson: observer on", "lesson: observer off"};
  double cpu = 0.0;
  ui::FreqCurve on;  // held until off is measured too
  for (int i = 0; i < 2; ++i) {
    const sim::Scenario scenario = sim::BandwidthLessonScenario(c.scenario, i == 0);
    sim::FreqRespSpec spec = sim::BandwidthLessonSpec(&thread_.cancel());
    spec.progress = [this, i](double f) {
      Update([f, i](ui::FreqView& v) { v.progress = 0.5 * (i + f); });
    };
    const std::string label = arm[i];
    Update([&](ui::FreqView& v) {
      v.message = "measuring " + label;
      if (i == 0) v.lesson_corner_Hz = GainOf(scenario, "ndo_c") / (2.0 * kPi);
    });
    const sim::FreqRespResult r = sim::MeasureFrequencyResponse(scenario, spec);
    cpu += r.cpu_s;
    // The view compares its newest curve over the one before; the lesson's table states
    // on / off, so off goes in first, then on, once both are measured.
    Update([&](ui::FreqView& v) {
      if (i == 0) {
        v.message = "lesson: observer on measured (" + Fmt("%.2f", r.cpu_s) + " s CPU)";
        on = CurveOf(r, spec, label);
      } else {
        AddCurve(CurveOf(r, spec, label));
        AddCurve(std::move(on));
        v.lesson_done = r.status == "finished" && v.curves.size() >= 2;
        v.progress = 1.0;
        v.message = "lesson done: " + Fmt("%.2f", cpu) + " s CPU for both";
      }
    });
  }
}

}  // namespace armlab::gui
