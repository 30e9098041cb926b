#include "app/loops/tune_worker.h"

#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>

#include "app/lab/report.h"
#include "app/lab/scenario.h"
#include "app/lab/session.h"
#include "app/lab/study.h"
#include "app/lab/tune.h"

namespace armlab::gui {
namespace {

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

TuneWorker::TuneWorker() = default;

TuneWorker::~TuneWorker() { Stop(); }

void TuneWorker::Start() {
  thread_.Start("armlab-tune", [this](const ui::TuneCommand& c) { Tune(c); });
}

void TuneWorker::Stop() { thread_.Stop(); }

void TuneWorker::Post(const ui::TuneCommand& command) {
  {
    std::lock_guard<std::mutex> lock(thread_.mutex());
    if (command.type == ui::TuneCommandType::kCancel) {
      if (view_.running) {
        thread_.cancel() = true;
        view_.message = "cancelling ...";
      }
      return;
    }
    if (view_.running) {
      view_.message = "a tuning run is under way: cancel it first";
      return;
    }
    thread_.PushLocked(command);
    const uint64_t run = view_.run + 1;
    view_ = ui::TuneView();
    view_.running = true;
    view_.run = run;
    view_.controller = command.controller;
    view_.names = command.tune;
    view_.budget = command.budget;
    view_.message = "starting";
  }
  thread_.Wake();
}

void TuneWorker::CopyView(ui::TuneView* out) {
  std::lock_guard<std::mutex> lock(thread_.mutex());
  *out = view_;
  if (view_.running) out->elapsed_s = thread_.ElapsedLocked();
}

void TuneWorker::Tune(const ui::TuneCommand& c) {
  std::string message, file;
  try {
    // The copy: the live session's file, its controller and every gain as it runs them.
    sim::GainSet start;
    start.controller = c.controller;
    start.gains = c.gains;
    std::vector<std::string> sets = sim::GainSetOverrides(start);
    if (c.duration_s > 0) sets.push_back("duration_s=" + Exact(c.duration_s));
    const sim::Scenario scenario = sim::LoadScenario(c.scenario, sets);
    const std::vector<sim::GainRange> gains = sim::ScenarioGains(scenario);
    sim::TuneSpec spec;
    spec.dims = sim::TuneDims(gains, c.tune, c.controller, "tune");
    spec.budget = c.budget;
    Update([](ui::TuneView& v) { v.message = "evaluating the starting gains"; });
    const auto reference = sim::BuildSharedReference(scenario);
    const sim::TuneResult r = sim::Tune(
        spec,
        [&](const std::vector<double>& x, size_t) {
          return sim::EvaluateGains(scenario, reference, spec.dims, x, 0.0, &thread_.cancel());
        },
        [this](const sim::TuneProgress& p) {
          Update([&p](ui::TuneView& v) {
            v.evaluations = p.evaluations;
            v.objective = p.objective;
            v.best_objective = p.best_objective;
            v.default_objective = p.default_objective;
            v.best_gains = p.best_gains;
            v.message = p.label + ": J = " + sim::Fmt(p.objective);
          });
        },
        &thread_.cancel());
    if (thread_.quitting()) {
      message = "stopped: the window closed";
    } else if (r.history.empty()) {
      message = "cancelled before the starting gains were scored; nothing written";
    } else {
      std::string names;
      for (const auto& n : c.tune) names += (names.empty() ? "" : ",") + n;
      const nlohmann::json info = {{"scenario", c.scenario},
                                   {"sets", sets},
                                   {"params", names},
                                   {"objective", r.Best().objective},
                                   {"default_objective", r.Default().objective},
                                   {"objective_definition", sim::TuneDefinition(0.0)},
                                   {"evaluations", r.history.size()},
                                   {"algorithm", r.algorithm},
                                   {"stop", r.stop},
                                   {"source", "armlab gui"}};
      sim::WriteGainSetFile(c.out, sim::TunedGainSet(c.controller, gains, spec.dims, r.Best()),
                            {{"tuned", info}});
      file = c.out;
      message = (r.cancelled ? std::string("cancelled") : "done: " + r.stop) +
                "; best J = " + sim::Fmt(r.Best().objective) + " (starting gains " +
                sim::Fmt(r.Default().objective) + ") in " + sim::Fmt(r.wall_s) + " s";
    }
  } catch (const std::exception& e) {
    message = std::string("tune: ") + e.what();
  }
  Update([&](ui::TuneView& v) {
    v.running = false;
    v.done = !file.empty();
    v.gains_file = file;
    v.message = message;
    v.elapsed_s = thread_.ElapsedLocked();
  });
}

}  // namespace armlab::gui
