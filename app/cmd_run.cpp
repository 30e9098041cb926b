// `armlab run`: one scenario, headless and unpaced. Writes DIR/log.csv, DIR/metrics.json and
// SVG plots; exit 1 when the run diverges or a figure of the scenario's `expect` block fails.
// The outputs land atomically (app/lab/output_dir.h); SIGINT / SIGTERM stop the run and
// write what exists, metrics.json with "status": "interrupted" (exit 1). --log-format h5 | mat
// writes log.h5 / log.mat instead of log.csv (app/lab/log_sink.h). The log is streamed to the
// temporary folder as the run goes (app/lab/log_stream.h: memory independent of the run's
// length; --log-rate and --log-columns for smaller logs); an interrupted run's log holds the
// rows so far, whole, and metrics.json's "log" block says "complete": false.
// --save-state-at T --state-out FILE writes the session's full state at t = T (app/lab/
// session_state.h; without --out the run stops there); --from-state FILE continues a run from
// such a state (with --set: from the same moment with other gains or disturbances, a branch).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/command.h"
#include "app/lab/log_sink.h"
#include "app/lab/log_stream.h"
#include "app/lab/output_dir.h"
#include "app/lab/report.h"
#include "app/lab/session.h"
#include "app/lab/session_state.h"
#include "app/lab/study.h"
#include "app/stop_signal.h"
#include "app/study_runner.h"
#include "engine/model/input_file.h"

namespace armlab::app {
namespace {

struct RunOptions {
  std::string scenario, controller, gain_set, out, gains_file, reference, log_format = "csv";
  std::string log_columns;  // empty: every group
  std::string log_rate;     // Hz; empty: a row per tick
  std::vector<std::string> sets, chain;
  bool no_csv = false, no_plots = false, quiet = false;
  int passes = 1;
  double save_state_at = -1.0;  // s; < 0: none
  std::string state_out, from_state;
};

// --log-rate as a tick stride (1: every tick), checked before any work (exit 2 naming it).
long LogEvery(const RunOptions& o, const sim::Scenario& scenario) {
  if (o.log_rate.empty()) return 1;
  char* end = nullptr;
  const double hz = std::strtod(o.log_rate.c_str(), &end);
  if (end == o.log_rate.c_str() || *end != '\0') {
    throw InputError("--log-rate: '" + o.log_rate + "' is not a number (Hz)");
  }
  return sim::LogRateStride(hz, scenario.rates.control_hz);
}

// metrics.json's "log" block: the file, its rows, rate and column groups, whether complete.
std::string LogBlock(const RunOptions& o, const sim::Session& session, const sim::LogStream& log,
                     bool interrupted) {
  nlohmann::ordered_json j;
  j["file"] = sim::LogFileName(o.log_format);
  j["rows"] = log.rows_written();
  j["every_ticks"] = log.options().every;
  j["rate_hz"] = session.scenario().rates.control_hz / static_cast<double>(log.options().every);
  nlohmann::json groups = nlohmann::json::array();
  const std::vector<int>& kept = log.options().columns;
  for (const auto& g : sim::LogColumnGroups(session.layout())) {
    const int last = sim::ParseLogColumns(session.layout(), g).back();  // g's last column
    if (std::find(kept.begin(), kept.end(), last) != kept.end()) groups.push_back(g);
  }
  j["columns"] = groups;
  j["complete"] = !interrupted;
  return j.dump();
}

// The flags of the state file, checked before any work (exit 2).
void CheckStateOptions(const RunOptions& o) {
  if (!std::isfinite(o.save_state_at)) {
    throw InputError("--save-state-at: expected a time in seconds, found a non-finite number");
  }
  if ((o.save_state_at >= 0) != !o.state_out.empty()) {
    throw InputError("--save-state-at and --state-out go together");
  }
  if (o.out.empty() && !o.from_state.empty()) {
    throw InputError("--from-state needs --out (the continued run's outputs)");
  }
  if (o.out.empty() && o.state_out.empty()) throw InputError("--out is required");
  if (!o.from_state.empty()) CheckInputFile(o.from_state, sim::kStateFile);
}

// The tick of --save-state-at in this scenario (exit 2 when outside the run).
long StateTick(const RunOptions& o, const sim::Scenario& scenario) {
  const double dt = 1.0 / scenario.rates.control_hz;
  const long tick = std::lround(o.save_state_at / dt);
  if (static_cast<double>(tick) * dt > scenario.duration_s + 0.5 * dt) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "--save-state-at %.17g s: after the run's end (duration_s %g s)",
                  o.save_state_at, scenario.duration_s);
    throw InputError(buf);
  }
  return tick;
}

// The session's state into the state file, when it reached the tick (RunFailure otherwise).
void SaveStateFile(sim::Session& session, long tick, sim::OutputFile& file, bool quiet) {
  if (session.tick() != tick) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "the run stopped at t = %.4f s, before --save-state-at: no state",
                  session.time());
    throw RunFailure(session.scenario().path + ": " + buf);
  }
  sim::SessionState state;
  session.SaveState(&state, /*with_history=*/true);
  sim::WriteTextFile(file.staging(), sim::StateFileBytes(sim::IdentityOf(session, state), state));
  file.Commit();
  if (!quiet) std::cout << "wrote " << file.path() << " (t = " << session.time() << " s)\n";
}

// --state-out without --out: the run up to the state, nothing else written.
int RunToState(const RunOptions& o, const sim::Scenario& scenario, long tick,
               sim::OutputFile& file) {
  sim::SessionOptions options;
  options.stop = StopFlag();
  options.log_capacity = 1;  // no log is written
  std::unique_ptr<sim::Session> session;
  try {
    session = std::make_unique<sim::Session>(scenario, nullptr, options);
  } catch (const sim::Interrupted& e) {
    throw RunFailure(scenario.path + ": interrupted by " + StopSignalName() + " " + e.what());
  }
  session->RunToEnd(StopFlag(), {}, tick);
  if (StopFlag()->load()) {
    throw RunFailure(scenario.path + ": interrupted by " + StopSignalName() + "; no state written");
  }
  SaveStateFile(*session, tick, file, o.quiet);
  return 0;
}

// --from-state: read and checked against the scenario before the reference is built (null
// without it).
std::unique_ptr<sim::SessionState> ReadFromState(const RunOptions& o, const sim::Scenario& scenario,
                                                 long state_tick) {
  if (o.from_state.empty()) return nullptr;
  sim::StateIdentity id;
  auto from = std::make_unique<sim::SessionState>();
  sim::ReadStateFile(o.from_state, &id, from.get());
  sim::CheckStateIdentity(o.from_state, id, scenario);
  if (state_tick >= 0 && state_tick < id.tick) {
    throw InputError("--save-state-at is before the state of --from-state");
  }
  return from;
}

// The state steps of a run: the session restored from --from-state, then stepped up to
// --save-state-at and saved.
void StateSteps(const RunOptions& o, const sim::SessionState* from, long state_tick,
                sim::OutputFile* state_file, sim::Session* session) {
  if (from) {
    std::string why;
    if (!session->RestoreState(*from, &why)) throw InputError(o.from_state + ": " + why);
    if (!o.quiet) std::cout << "from " << o.from_state << " at t = " << session->time() << " s\n";
  }
  if (state_tick >= 0) {
    session->RunToEnd(StopFlag(), {}, state_tick - session->tick());
    SaveStateFile(*session, state_tick, *state_file, o.quiet);
  }
}

int Run(const RunOptions& o) {
  CatchStopSignals();  // from the start: a signal while loading is written as one too
  std::vector<std::string> sets;
  if (!o.gains_file.empty()) sets = sim::GainSetOverrides(sim::LoadGainSetFile(o.gains_file));
  sets.insert(sets.end(), o.sets.begin(), o.sets.end());
  sets.insert(sets.end(), o.chain.begin(), o.chain.end());
  if (!o.controller.empty()) sets.push_back("controller.name=\"" + o.controller + "\"");
  if (!o.gain_set.empty()) sets.push_back("controller.gain_set=\"" + o.gain_set + "\"");
  CheckStateOptions(o);
  const sim::Scenario scenario = sim::LoadScenario(o.scenario, sets);
  // Before any work: --log-rate and --log-columns (exit 2 naming the flag), --out writable
  // and not in use by another run (exit 2 otherwise).
  const long log_every = LogEvery(o, scenario);
  if (!o.log_columns.empty()) sim::ParseLogColumns(sim::MakeLayout(1), o.log_columns);
  const long state_tick = o.state_out.empty() ? -1 : StateTick(o, scenario);
  const auto from = ReadFromState(o, scenario, state_tick);
  // --out and --state-out writable and not in use by another run (exit 2).
  std::unique_ptr<sim::OutputDir> out_dir;
  if (!o.out.empty()) out_dir = std::make_unique<sim::OutputDir>(o.out);
  std::unique_ptr<sim::OutputFile> state_file;
  if (!o.state_out.empty()) {
    state_file = std::make_unique<sim::OutputFile>(o.state_out, "--state-out");
  }
  if (!out_dir) return RunToState(o, scenario, state_tick, *state_file);
  sim::OutputDir& out = *out_dir;
  const std::atomic<bool>& stop = *StopFlag();
  // Stopped before the first tick (loading, the reference's IK): metrics.json says where.
  const auto stopped_early = [&](const std::string& where) {
    const std::string note = "interrupted by " + StopSignalName() + " " + where;
    sim::WriteTextFile(out.staging() + "/metrics.json",
                       sim::InterruptedMetricsJson(scenario, note));
    out.Commit(sim::RunOutputNames());
    return RunFailure(scenario.path + ": " + note + "; wrote " + o.out + "/metrics.json");
  };
  if (stop) throw stopped_early("while loading");
  std::shared_ptr<const sim::Reference> reference;
  if (!o.reference.empty()) {
    const std::string key = sim::ReferenceKey(scenario);
    reference = StudyReference(o.reference, key);  // a study's worker: the study's, in memory
    if (!reference) reference = sim::ReadReferenceFile(o.reference, key);
    if (!reference) {
      std::cerr << "armlab: " << o.reference
                << ": built for another arm or trajectory; this run builds its own reference\n";
    }
  }
  sim::SessionOptions options;
  options.stop = &stop;
  sim::LogStream log;  // rows to disk as they come; the session keeps only the last one
  options.log_capacity = 1;
  options.log_ring = true;
  options.log_observer = &log;
  std::unique_ptr<sim::Session> built;
  try {
    built = std::make_unique<sim::Session>(scenario, reference, options);
  } catch (const sim::Interrupted& e) {
    throw stopped_early(e.what());
  }
  sim::Session& session = *built;
  const bool write_log = !o.no_csv;
  sim::LogStream::Options lo;
  if (write_log) lo.path = out.staging() + "/" + sim::LogFileName(o.log_format);
  lo.format = o.log_format;
  if (!o.log_columns.empty()) lo.columns = sim::ParseLogColumns(session.layout(), o.log_columns);
  lo.every = log_every;
  lo.ticks = session.reference().size();
  sim::LogAttributes attributes = sim::RunLogAttributes(session);
  attributes.text.emplace_back("overrides", nlohmann::json(sets).dump());
  log.Open(lo, session.layout(), attributes);
  StateSteps(o, from.get(), state_tick, state_file.get(), &session);
  session.RunToEnd(&stop);
  for (int p = 1;
       p < o.passes && !stop.load() && session.status() != sim::Session::Status::kDiverged; ++p) {
    if (!o.quiet) std::cout << "pass " << p << ": " << sim::Summary(session) << "\n";
    session.StartNextPass();  // the networks keep what they learned
    session.RunToEnd(&stop);
  }
  const bool interrupted = stop.load();
  std::string note;
  if (interrupted) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "interrupted by %s at t = %.4f s (%ld ticks)",
                  StopSignalName().c_str(), session.time(), session.tick());
    note = buf;
  }
  std::vector<std::pair<std::string, std::string>> log_text;
  if (interrupted) log_text = {{"status", "interrupted"}, {"message", note}};
  // The rows so far, whole (a diverged run's last row too, at any --log-rate); a write error:
  // exit 1 naming the file.
  log.Close(log_text, session.status() == sim::Session::Status::kDiverged);
  sim::StreamedLog streamed;
  streamed.history = &log.history();
  if (write_log) streamed.log_json = LogBlock(o, session, log, interrupted);
  sim::WriteRunOutputs(session, out.staging(), !o.no_plots, interrupted ? "interrupted" : "", note,
                       streamed);
  const auto files = out.Commit(sim::RunOutputNames());
  if (interrupted)
    throw RunFailure(scenario.path + ": " + note + "; wrote what exists in " + o.out);
  if (!o.quiet) {
    std::cout << sim::Summary(session) << "\n";
    std::cout << "wrote";
    for (const auto& f : files) std::cout << " " << f;
    std::cout << "\n";
  }
  if (session.status() == sim::Session::Status::kDiverged) {
    throw RunFailure(scenario.path + ": " + session.message());
  }
  auto failed = sim::CheckExpectations(scenario, session.metrics());
  for (auto& f : sim::CheckEventExpectations(scenario, session.events())) failed.push_back(f);
  for (const auto& f : failed) std::cerr << "armlab: expectation failed: " << f << "\n";
  if (!failed.empty()) return 1;
  if (!scenario.expect.empty() && !o.quiet) {
    std::cout << "all " << scenario.expect.size() << " expectations hold\n";
  }
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<RunOptions>();
  auto* sub = root.add_subcommand("run", "Run one scenario headless: CSV log, metrics.json, plots");
  sub->add_option("--scenario", o->scenario, "scenario JSON file")->required();
  sub->add_option("--controller", o->controller,
                  "controller (rbf_ndo, smc_ndo, smc_sign, pd_ndo, fa_smc, ctc); default: the "
                  "scenario's");
  sub->add_option("--gain-set", o->gain_set, "gain set: default or paper")
      ->check(CLI::IsMember({"default", "paper"}));
  sub->add_option("--set", o->sets,
                  "override a scenario field, key.path=value (JSON value), e.g. "
                  "--set gains.lambda=20 --set disturbances.friction.coulomb_Nm=0")
      ->take_all();
  AddScenarioChainOptions(sub, &o->chain);
  AddMaxWorkOption(sub, &o->chain);
  sub->add_option("--gains", o->gains_file,
                  "gain-set file (the GUI's Save gains, armlab tune): its controller and gains");
  sub->add_option("--out", o->out,
                  "output directory (created; locked while the run writes, so a second run "
                  "into it exits 2; files land when the run ends); required unless "
                  "--state-out is given, when the run stops at --save-state-at");
  sub->add_option("--save-state-at", o->save_state_at,
                  "with --state-out: save the session's full state at this time (s, rounded to "
                  "a tick): the plant (q, qd, friction solver), the controller's state "
                  "(observer, network weights, last command), the noise generator and "
                  "injection timers, the metric sums and the event and learning trackers; "
                  "not the gains and disturbance settings (docs/headless.md)")
      ->check(CLI::Range(0.0, 1e9));
  sub->add_option("--state-out", o->state_out,
                  "the state file --save-state-at writes (versioned, CRC-32, for this arm, "
                  "trajectory, rate, scenario and controller)");
  sub->add_option("--from-state", o->from_state,
                  "continue from a state file (--state-out of a run of this scenario and "
                  "controller): log.csv's rows then start at its time and equal the saved "
                  "run's byte for byte; with --set gains.X=V or disturbances the run branches "
                  "from that moment");
  sub->add_option("--reference", o->reference,
                  "a reference file armlab sweep wrote (STUDY/references/*.bin): used when it "
                  "was built for this run's arm and trajectory, else the run builds its own")
      ->check(CLI::ExistingFile);
  sub->add_option("--log-format", o->log_format,
                  "the log's file: csv (log.csv), h5 (log.h5, HDF5: a dataset per column group, "
                  "units and the run as attributes) or mat (log.mat, MATLAB v5: the struct log, "
                  "one field per column)")
      ->check(CLI::IsMember(sim::LogFormats()))
      ->capture_default_str();
  sub->add_option("--log-rate", o->log_rate,
                  "log a row every control_hz/HZ ticks (HZ must divide the control rate): the "
                  "rows are ticks as they happened, sampled, not averaged (the plots still see "
                  "every tick's extremes); default: every tick");
  sub->add_option("--log-columns", o->log_columns,
                  "log only these column groups, comma-separated (time is always logged): " +
                      sim::LogColumnGroupList() + ", or all; default: all");
  sub->add_flag("--no-csv", o->no_csv, "write no log file (in any --log-format)");
  sub->add_flag("--no-plots", o->no_plots, "do not write the SVG plots");
  sub->add_flag("--quiet", o->quiet, "print nothing on success");
  sub->add_option("--passes", o->passes,
                  "run the task N times, the networks keeping what they learned (gain carry = "
                  "1); outputs are the last pass's, metrics.json lists every pass")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  sub->callback([o] { SetExitCode(Run(*o)); });
});

}  // namespace
}  // namespace armlab::app
