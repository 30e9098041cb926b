// `armlab freqresp`: the measured disturbance-to-error frequency response of the closed loop
// (app/lab/freqresp.h): a periodic multisine injected as a joint torque (or a tip force) on
// a held pose or the scenario's reference, H1 over the averaged periods with coherence.
// Writes DIR/freqresp.csv, DIR/bode.svg, DIR/freqresp.json. Exit 1 when the loop diverges.
// The output contract of every command (app/lab/output_dir.h): DIR locked before the work,
// the files written into a temporary folder and renamed at the end (freqresp.json last);
// SIGINT/SIGTERM stop it within a tick: DIR/freqresp.json says "interrupted" (a part of the
// averaged periods is no estimate: no CSV, no plot), exit 1.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/command.h"
#include "app/lab/freqresp.h"
#include "app/lab/output_dir.h"
#include "app/lab/reference.h"
#include "app/lab/report.h"
#include "app/lab/scenario.h"
#include "app/stop_signal.h"

namespace armlab::app {
namespace {

struct FreqOptions {
  std::string scenario, controller, band = "0.5:100", input = "joint_torque", axis = "z";
  std::string pose = "held", hold_q, out;
  std::vector<std::string> sets, chain;
  int joint = 1, settle = 2, periods = 8, per_decade = 20;
  double amplitude = 0.0;
  bool no_linearity = false;
};

double ParseNumber(const std::string& text, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || !end || *end != '\0' || !std::isfinite(v))
    throw InputError(what + ": '" + text + "' is not a number");
  return v;
}

int Run(const FreqOptions& o) {
  CatchStopSignals();
  std::vector<std::string> sets = o.sets;
  sets.insert(sets.end(), o.chain.begin(), o.chain.end());
  if (!o.controller.empty()) sets.push_back("controller.name=\"" + o.controller + "\"");
  const sim::Scenario scenario = sim::LoadScenario(o.scenario, sets);
  sim::FreqRespSpec spec;
  const auto colon = o.band.find(':');
  if (colon == std::string::npos) throw InputError("--band '" + o.band + "': expected F1:F2 (Hz)");
  spec.f_lo_Hz = ParseNumber(o.band.substr(0, colon), "--band");
  spec.f_hi_Hz = ParseNumber(o.band.substr(colon + 1), "--band");
  spec.input = o.input == "ee_force" ? sim::FreqRespSpec::Input::kEeForce
                                     : sim::FreqRespSpec::Input::kJointTorque;
  spec.joint = o.joint;
  spec.axis = o.axis == "x" ? 0 : o.axis == "y" ? 1 : 2;
  spec.amplitude = o.amplitude;
  spec.settle_periods = o.settle;
  spec.periods = o.periods;
  spec.lines_per_decade = o.per_decade;
  spec.hold = o.pose == "held";
  spec.linearity = !o.no_linearity;
  if (!o.hold_q.empty()) {
    if (!spec.hold) throw InputError("--hold-q needs --pose held");
    std::vector<double> q;
    std::stringstream ss(o.hold_q);
    for (std::string item; std::getline(ss, item, ',');) q.push_back(ParseNumber(item, "--hold-q"));
    spec.hold_q = Eigen::Map<Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size()));
  }
  spec.stop = StopFlag();
  const std::vector<std::string> known = {"freqresp.csv", "bode.svg", "freqresp.json"};
  sim::OutputDir out(o.out);
  sim::FreqRespResult r;
  try {
    r = sim::MeasureFrequencyResponse(scenario, spec);
  } catch (const sim::Interrupted& e) {
    const std::string note = "interrupted by " + StopSignalName() + " (" + e.what() + ")";
    sim::WriteTextFile(out.staging() + "/freqresp.json",
                       "{\n  \"status\": \"interrupted\",\n  \"message\": " +
                           nlohmann::json(note).dump() + "\n}\n");
    out.Commit(known, "freqresp.json");
    throw RunFailure("freqresp: " + note + "; wrote " + o.out + "/freqresp.json");
  }
  const std::string title = "armlab freqresp: " + scenario.name + " - " + r.controller + ", " +
                            (spec.hold ? "held pose" : "on the reference");
  sim::WriteFreqRespOutputs(r, spec, out.staging(), title);
  const auto files = out.Commit(known, "freqresp.json");
  const bool joint = spec.input == sim::FreqRespSpec::Input::kJointTorque;
  std::printf(
      "freqresp: %s, %s %s, %zu lines %g..%g Hz, window %g s, settle %d + %d averaged, "
      "multisine %.3g %s RMS (peak %.3g, %.3g per line)\n",
      r.controller.c_str(), joint ? "joint torque at joint" : "tip force along",
      joint ? std::to_string(spec.joint).c_str() : o.axis.c_str(), r.lines.size(),
      r.lines.empty() ? 0.0 : r.lines.front().f_Hz, r.lines.empty() ? 0.0 : r.lines.back().f_Hz,
      r.period_s, r.settle_periods, r.periods, r.amplitude, joint ? "N m" : "N", r.peak,
      r.line_amplitude);
  size_t coherent = 0;
  for (const auto& L : r.lines) coherent += L.coherence > 0.9;
  std::printf("coherence > 0.9 on %zu of %zu lines; ", coherent, r.lines.size());
  if (std::isfinite(r.linearity_db)) {
    std::printf("at half the amplitude the gain differs by at most %.3g dB; ", r.linearity_db);
  }
  std::printf("CPU %.3g s\n", r.cpu_s);
  std::cout << "wrote";
  for (const auto& f : files) std::cout << " " << f;
  std::cout << "\n";
  if (r.status != "finished") throw RunFailure(scenario.path + ": " + r.status);
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<FreqOptions>();
  auto* sub = root.add_subcommand(
      "freqresp",
      "Measure the closed loop's disturbance-to-error frequency response (multisine, H1, "
      "coherence): freqresp.csv, bode.svg, freqresp.json");
  sub->add_option("--scenario", o->scenario, "scenario JSON file")->required();
  sub->add_option("--controller", o->controller, "controller; default: the scenario's");
  sub->add_option("--set", o->sets, "override a scenario field, key.path=value")->take_all();
  AddScenarioChainOptions(sub, &o->chain);
  sub->add_option("--joint", o->joint, "joint (1-based) the torque is injected at and measured")
      ->check(CLI::Range(1, 64));
  sub->add_option("--band", o->band, "F1:F2 in Hz (default 0.5:100); the window is 1/F1");
  sub->add_option("--input", o->input, "joint_torque (default) or ee_force (a tip force)")
      ->check(CLI::IsMember({"joint_torque", "ee_force"}));
  sub->add_option("--axis", o->axis, "ee_force: x, y or z (base frame; default z)")
      ->check(CLI::IsMember({"x", "y", "z"}));
  sub->add_option("--amplitude", o->amplitude,
                  "RMS of the multisine (N m, or N for ee_force); default 0.2 N m, 1 N");
  sub->add_option("--pose", o->pose, "held (default: q_d(0) held) or reference (the scenario's)")
      ->check(CLI::IsMember({"held", "reference"}));
  sub->add_option("--hold-q", o->hold_q, "the held pose, q1,...,qn (rad)");
  sub->add_option("--settle", o->settle, "periods before averaging (default 2)")
      ->check(CLI::Range(0, 100));
  sub->add_option("--periods", o->periods, "periods averaged (default 8)")
      ->check(CLI::Range(1, 1000));
  sub->add_option("--lines-per-decade", o->per_decade, "frequency lines per decade (default 20)")
      ->check(CLI::Range(1, 1000));
  sub->add_flag("--no-linearity", o->no_linearity,
                "skip the second measurement at half the amplitude");
  sub->add_option("--out", o->out, "output directory")->required();
  sub->callback([o] { SetExitCode(Run(*o)); });
});

}  // namespace
}  // namespace armlab::app
