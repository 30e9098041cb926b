// `armlab tune`: automatic gain tuning with NLopt. The objective of a gain vector is the summed
// Eq. 54 MSE, J = mse_x + mse_y + mse_z (m^2), plus --chatter-weight times the chattering index;
// with --robust N, the 90th percentile of J over N sampled disturbances (the same N draws for
// every evaluation). Each evaluation runs the scenario as `armlab run` command lines in
// long-lived forked workers (app/study_workers.h; the draws in parallel). The optimiser works on
// the unit box: each gain mapped linearly, or in log10 where its range spans decades, from its
// controller's [min, max]. Writes DIR/gains.json (a gain-set file: the GUI's "Load gains" and
// `--gains FILE` read it), history.csv, convergence.svg and tune.md; prints the default gains'
// objective beside the tuned one. The optimiser itself is app/lab/tune.h (shared with the GUI's
// Tune section).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/command.h"
#include "app/lab/output_dir.h"
#include "app/lab/reference.h"
#include "app/lab/report.h"
#include "app/lab/scenario.h"
#include "app/lab/study.h"
#include "app/lab/svg_plot.h"
#include "app/lab/tune.h"
#include "app/stop_signal.h"
#include "app/study_runner.h"
#include "engine/model/input_file.h"

namespace armlab::app {
namespace {

// The optimiser minimises log10 J: a figure of 0 (a 1-tick run, an event that never left its
// band) is floored here, and counts as 0 in the report.
constexpr double kObjectiveFloor = 1e-30;

namespace fs = std::filesystem;
using json = nlohmann::json;

struct TuneOptions {
  std::string scenario, out, gains_file, params = "lambda,kv,ndo_c", algo = "bobyqa";
  std::string objective = "mse_sum";  // or a metric of metrics.json, or events.NAME
  std::vector<std::string> sets, samples;
  long robust = 0;
  uint64_t seed = 1;
  int budget = 60, jobs = 0;
  double chatter_weight = 0.0;
};

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// A CSV cell: the number, or empty where there is none (no finished run to measure).
std::string Cell(double v) { return std::isfinite(v) ? Exact(v) : std::string(); }

// The last non-empty line of a run's log (why it failed), cut to 300 characters.
std::string LastLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  }
  return last.size() > 300 ? last.substr(0, 300) + "..." : last;
}

class Tuner {
 public:
  Tuner(const TuneOptions& o) : o_(o) {
    if (o.budget < 1 || o.budget > 100000) throw InputError("--budget: expected 1..100000");
    if (!(o.chatter_weight >= 0 && std::isfinite(o.chatter_weight))) {
      throw InputError("--chatter-weight: expected a finite number >= 0");
    }
    if (o.algo != "bobyqa" && o.algo != "cobyla" && o.algo != "crs2") {
      throw InputError("--algo: expected bobyqa, cobyla or crs2");
    }
    {
      bool known = o.objective == "mse_sum";
      std::string list = "mse_sum";
      for (const auto& m : sim::MetricNames()) {
        known = known || m == o.objective;
        list += ", " + m;
      }
      for (const auto& m : sim::EventMetricNames()) {
        known = known || "events." + m == o.objective;
        list += ", events." + m;
      }
      if (!known) throw InputError("--objective '" + o.objective + "': expected one of " + list);
    }
    CheckInputFile(o.scenario, kScenarioFile);  // a regular file (not a FIFO: no wait on it)
    scenario_ = fs::absolute(o.scenario).string();
    if (!o.gains_file.empty())
      base_sets_ = sim::GainSetOverrides(sim::LoadGainSetFile(o.gains_file));
    base_sets_.insert(base_sets_.end(), o.sets.begin(), o.sets.end());
    const sim::Scenario sc = sim::LoadScenario(scenario_, base_sets_);
    controller_ = sc.controller.name;
    all_gains_ = sim::ScenarioGains(sc);
    std::vector<std::string> names;
    std::stringstream ss(o.params);
    for (std::string name; std::getline(ss, name, ',');) names.push_back(name);
    dims_ = sim::TuneDims(all_gains_, names, controller_);  // exit 2 naming a bad gain
    // The disturbance draws (--robust N): fixed for the whole run.
    if (o.robust > 0) {
      sim::StudySpec spec;
      spec.scenario = scenario_;
      spec.sets = base_sets_;
      spec.seed = o.seed;
      spec.n_samples = o.robust;
      std::vector<std::string> items = o.samples;
      if (items.empty()) items = {"model_uncertainty=uniform:0:1", "force=uniform:0:20"};
      for (const auto& item : items) {
        const auto eq = item.find('=');
        if (eq == std::string::npos || eq == 0)
          throw InputError("--sample '" + item + "': NAME=DIST");
        spec.samples.push_back(
            {item.substr(0, eq), sim::ParseDistribution(item.substr(eq + 1), "--sample " + item)});
      }
      draws_ = sim::MakePoints(spec);
      sim::ValidatePoints(spec, draws_);
      sample_text_ = items;
    } else {
      if (!o.samples.empty()) throw InputError("--sample needs --robust N");
      sim::StudyPoint p;
      p.sets = base_sets_;
      p.dir = "point_0000";
      draws_.push_back(p);
    }
    out_ = fs::absolute(o.out).string();
    exe_ = SelfExe();
  }

  int Run() {
    CatchStopSignals();  // from the start: a signal while building the references is one too
    fs::create_directories(out_ + "/evals");
    const auto start = std::chrono::steady_clock::now();
    // Every evaluation runs the same draws: their references built once, in memory in the
    // workers (forked after this) and on disk for `armlab run --reference`.
    try {
      refs_ = PrepareSharedReferences(scenario_, draws_, out_, 1, StopFlag());
    } catch (const sim::Interrupted& e) {
      throw ReportInterrupted(e.what());
    }
    pool_ = std::make_unique<WorkerPool>(o_.jobs);  // the workers live for every evaluation
    progress_ = std::make_unique<Progress>("tune", static_cast<size_t>(o_.budget) + 1);
    sim::TuneSpec spec;
    spec.dims = dims_;
    spec.budget = o_.budget;
    spec.algo = o_.algo;
    sim::TuneResult r;
    try {
      r = sim::Tune(
          spec, [this](const std::vector<double>& x, size_t k) { return Evaluate(x, k); },
          [this](const sim::TuneProgress& p) { progress_->Done(p.label, p.ok, p.note); });
    } catch (const RunFailure& e) {  // the default gains' evaluation (before the optimiser)
      if (!StopRequested()) throw;
      progress_->Finish();
      throw ReportInterrupted("while evaluating the default gains");
    }
    pool_.reset();
    progress_->Finish();
    fs::remove_all(out_ + "/evals");
    fs::remove_all(out_ + "/references");
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // Gains are tuned against measured runs: when no evaluation had one finished run there is
    // nothing to choose from (no gains.json, exit 1, the first failure's reason).
    bool measured = false;
    for (const sim::TuneEval& e : r.history) measured = measured || std::isfinite(e.mse_sum);
    if (!measured && !r.history.empty()) {
      ReportAllFailed(r, wall);
      throw RunFailure("tune: every run of all " + std::to_string(r.history.size()) +
                       " evaluation(s) failed, no gains to choose from (no gains.json); first "
                       "failure: " +
                       (first_failure_.empty() ? std::string("unknown") : first_failure_) +
                       "; wrote " + out_ + "/tune.md, history.csv");
    }
    const int code = Report(r, wall);
    if (!r.error.empty()) throw RunFailure(r.error + " (the best gains so far are in gains.json)");
    return code;
  }

 private:
  // One evaluation: the scenario once per draw, as `armlab run` command lines in the workers.
  sim::TuneEval Evaluate(const std::vector<double>& x, size_t k) {
    std::vector<Job> jobs;
    std::vector<std::string> dirs;
    for (size_t d = 0; d < draws_.size(); ++d) {
      sim::StudyPoint p = draws_[d];
      char name[48];
      std::snprintf(name, sizeof name, "e%04zu_d%03zu", k, d);
      p.dir = name;
      for (size_t i = 0; i < x.size(); ++i)
        p.sets.push_back("gains." + dims_[i].gain.name + "=" + Exact(x[i]));
      jobs.push_back({PointCommand(exe_, scenario_, out_ + "/evals", p, false, false, refs_[d]),
                      out_ + "/evals/" + p.dir + ".log"});
      dirs.push_back(out_ + "/evals/" + p.dir);
    }
    pool_->Run(jobs, [](size_t, int) {});
    sim::TuneEval e;
    std::vector<double> js, mses, chats;
    for (const auto& dir : dirs) {
      const auto r = sim::ReadPointResult(dir + "/metrics.json");
      if (r.state != sim::PointResult::State::kDone || r.status != "finished") {
        if (first_failure_.empty()) {
          const std::string why = r.state == sim::PointResult::State::kDone
                                      ? r.status + (r.message.empty() ? "" : ": " + r.message)
                                      : LastLine(dir + ".log");
          first_failure_ = fs::path(dir).filename().string() + ": " + why;
        }
        ++e.failed;
        js.push_back(sim::kTuneFailedJ);
        continue;
      }
      const double mse = r.metrics.at("mse_sum"), chat = r.metrics.at("chatter");
      const auto it = r.metrics.find(o_.objective);
      if (it == r.metrics.end()) {  // events.NAME of a run without an event
        ++e.failed;
        js.push_back(sim::kTuneFailedJ);
        continue;
      }
      // The optimiser minimises log10 J: a figure of 0 (an event that never left its band)
      // is floored.
      js.push_back(
          std::max(kObjectiveFloor, sim::TuneObjective(it->second, chat, o_.chatter_weight)));
      mses.push_back(mse);
      chats.push_back(chat);
    }
    for (const auto& dir : dirs) {
      std::error_code ec;
      fs::remove_all(dir, ec);
    }
    const bool robust = draws_.size() > 1;
    e.objective = robust ? sim::Percentile(js, 90) : js[0];
    e.mse_sum = robust ? sim::Percentile(mses, 90) : (mses.empty() ? NAN : mses[0]);
    e.chatter = robust ? sim::Percentile(chats, 90) : (chats.empty() ? NAN : chats[0]);
    return e;
  }

  // history.csv: one row per evaluation; cells without a measured run are empty.
  void WriteHistory(const std::vector<sim::TuneEval>& hist) const {
    std::ostringstream f;
    f << "eval";
    for (const sim::TuneDim& d : dims_) f << "," << d.gain.name;
    f << ",objective,best_so_far,mse_sum,chatter,failed_runs\n";
    double b = INFINITY;
    for (size_t k = 0; k < hist.size(); ++k) {
      const sim::TuneEval& e = hist[k];
      b = std::min(b, e.objective);
      f << k;
      for (double v : e.gains) f << "," << Exact(v);
      f << "," << Cell(e.objective) << "," << Cell(b) << "," << Cell(e.mse_sum) << ","
        << Cell(e.chatter) << "," << e.failed << "\n";
    }
    sim::WriteTextFile(out_ + "/history.csv", f.str());
  }

  // Every evaluation failed: tune.md says so and why, history.csv lists them; the gains.json
  // and convergence.svg of an earlier tune in this folder are removed (they are not this run's).
  void ReportAllFailed(const sim::TuneResult& r, double wall) const {
    std::error_code ec;
    fs::remove(out_ + "/gains.json", ec);
    fs::remove(out_ + "/convergence.svg", ec);
    WriteHistory(r.history);
    std::ostringstream md;
    md << "# armlab tune: " << fs::path(scenario_).filename().string() << "\n\n"
       << "**No gains: every run of all " << r.history.size()
       << " evaluation(s) failed**, so there is no measured objective to minimise and no "
          "gains.json was written.\n\n"
       << "- first failure: " << (first_failure_.empty() ? "unknown" : first_failure_) << "\n"
       << "- controller: " << controller_ << "; gains tuned: " << o_.params << "\n"
       << "- objective: " << Definition() << "\n"
       << "- optimiser: NLopt " << r.algorithm << ", " << r.stop << ", " << sim::Fmt(wall)
       << " s\n\n"
       << "Check the scenario with `armlab run` first (a path the arm cannot reach, gains that "
          "diverge at once); history.csv lists the evaluations.\n";
    sim::WriteTextFile(out_ + "/tune.md", md.str());
  }

  // A signal before any evaluation was measured: tune.md says so, history.csv has no row, and
  // the gains.json and convergence.svg of an earlier tune in this folder are removed.
  RunFailure ReportInterrupted(const std::string& where) {
    pool_.reset();
    std::error_code ec;
    fs::remove_all(out_ + "/evals", ec);
    fs::remove_all(out_ + "/references", ec);
    fs::remove(out_ + "/gains.json", ec);
    fs::remove(out_ + "/convergence.svg", ec);
    WriteHistory({});
    const std::string what = "interrupted by " + StopSignalName() + " " + where;
    std::ostringstream md;
    md << "# armlab tune: " << fs::path(scenario_).filename().string() << "\n\n"
       << "**Interrupted** (" << what << "): no evaluation was measured, so no gains.json was "
       << "written.\n\n"
       << "- controller: " << controller_ << "; gains tuned: " << o_.params << "\n"
       << "- objective: " << Definition() << "\n";
    sim::WriteTextFile(out_ + "/tune.md", md.str());
    return RunFailure("tune: " + what + "; no evaluation was measured (no gains.json); wrote " +
                      out_ + "/tune.md, history.csv");
  }

  int Report(const sim::TuneResult& r, double wall) {
    const sim::TuneEval& best = r.Best();
    const sim::TuneEval& def = r.Default();
    const std::vector<sim::TuneEval>& hist = r.history;
    const std::string& stop = r.stop;
    const char* alg = r.algorithm.c_str();
    // gains.json: every gain of the controller, the tuned ones replaced.
    const sim::GainSet gs = sim::TunedGainSet(controller_, all_gains_, dims_, best);
    json info = {{"scenario", scenario_},
                 {"sets", base_sets_},
                 {"params", o_.params},
                 {"objective", best.objective},
                 {"default_objective", def.objective},
                 {"objective_definition", Definition()},
                 {"evaluations", hist.size()},
                 {"algorithm", alg}};
    sim::WriteGainSetFile(out_ + "/gains.json", gs, {{"tuned", info}});
    WriteHistory(hist);
    // convergence.svg
    sim::PlotPanel p;
    p.title = "Objective per evaluation (eval 0: the default gains)";
    p.x_label = "evaluation";
    p.y_label = "objective";
    p.log_y = true;
    sim::PlotSeries each{"objective", {}, {}, true}, run_best{"best so far", {}, {}, false};
    double b = INFINITY;
    size_t failed = 0;
    for (size_t k = 0; k < hist.size(); ++k) {
      b = std::min(b, hist[k].objective);
      if (hist[k].failed == 0) {  // a failed run's penalty would flatten the curve
        each.x.push_back(static_cast<double>(k));
        each.y.push_back(hist[k].objective);
      } else {
        ++failed;
      }
      run_best.x.push_back(static_cast<double>(k));
      run_best.y.push_back(b);
    }
    p.series = {each, run_best};
    if (failed > 0) {
      p.title += "; " + std::to_string(failed) + " evaluation(s) with a failed run left out";
    }
    sim::WriteSvg(out_ + "/convergence.svg", "armlab tune: " + std::string(alg), {p});
    // tune.md and the side-by-side table on stdout.
    std::ostringstream t;
    char line[256];
    std::snprintf(line, sizeof line, "| %-14s | %-14s | %-14s |\n", "", "default", "tuned");
    t << line << "|---|---|---|\n";
    for (size_t i = 0; i < dims_.size(); ++i) {
      std::snprintf(line, sizeof line, "| %-14s | %-14.6g | %-14.6g |\n",
                    dims_[i].gain.name.c_str(), dims_[i].gain.value, best.gains[i]);
      t << line;
    }
    std::snprintf(line, sizeof line, "| %-14s | %-14.4g | %-14.4g |\n", "objective", def.objective,
                  best.objective);
    t << line;
    // A figure without a finished run (the default gains failed) is "n/a", never nan.
    const auto cell = [](double v) {
      char buf[32];
      if (std::isfinite(v)) {
        std::snprintf(buf, sizeof buf, "%.4g", v);
      } else {
        std::snprintf(buf, sizeof buf, "n/a (failed)");
      }
      return std::string(buf);
    };
    std::snprintf(line, sizeof line, "| %-14s | %-14s | %-14s |\n", "mse_sum (m^2)",
                  cell(def.mse_sum).c_str(), cell(best.mse_sum).c_str());
    t << line;
    std::snprintf(line, sizeof line, "| %-14s | %-14s | %-14s |\n", "chatter",
                  cell(def.chatter).c_str(), cell(best.chatter).c_str());
    t << line;
    std::ostringstream md;
    md << "# armlab tune: " << fs::path(scenario_).filename().string() << "\n\n"
       << "- controller: " << controller_ << "; gains tuned: " << o_.params << "\n"
       << "- objective: " << Definition() << "\n"
       << "- optimiser: NLopt " << alg << ", budget " << o_.budget << " evaluations ("
       << hist.size() << " run, eval 0 = the default gains), " << stop << ", " << sim::Fmt(wall)
       << " s\n";
    for (const sim::TuneDim& d : dims_) {
      md << "- " << d.gain.name << " in [" << d.gain.min << ", " << d.gain.max << "]"
         << (d.log ? " (log scale)" : "") << "\n";
    }
    md << "\n" << t.str();
    // The ratio only where the default objective is a positive number (a 1-tick run scores
    // J = 0 for every gain: nothing to divide by, nothing to improve).
    const bool has_ratio = def.objective > kObjectiveFloor && std::isfinite(def.objective);
    const double ratio = has_ratio ? best.objective / def.objective : NAN;
    const std::string ratio_text =
        has_ratio ? sim::Fmt(ratio)
                  : "n/a (the default gains' objective is " +
                        sim::Fmt(def.objective > kObjectiveFloor ? def.objective : 0.0) +
                        ": nothing to divide by)";
    md << "\nTuned objective = " << ratio_text << (has_ratio ? " x the default gains'" : "")
       << ".\n"
       << "\nFiles: gains.json (load with `--gains` or the GUI's Load gains), history.csv, "
          "convergence.svg.\n";
    sim::WriteTextFile(out_ + "/tune.md", md.str());
    std::cout << "tune: " << hist.size() << " evaluations with " << alg << " in " << sim::Fmt(wall)
              << " s; " << stop << "\nobjective: " << Definition() << "\n"
              << t.str() << "tuned / default objective = " << ratio_text << "\nwrote " << out_
              << "/gains.json, history.csv, convergence.svg, tune.md\n";
    return 0;
  }

  std::string Definition() const {
    std::string over;
    if (draws_.size() > 1) {
      std::string s;
      for (const auto& x : sample_text_) s += (s.empty() ? "" : ", ") + x;
      over = "p90 over " + std::to_string(draws_.size()) + " draws (" + s + "; seed " +
             std::to_string(o_.seed) + ") of ";
    }
    if (o_.objective == "mse_sum") return sim::TuneDefinition(o_.chatter_weight, over);
    std::string j = "J = " + o_.objective;
    if (o_.objective.rfind("events.", 0) == 0)
      j += " of the worst disturbance event (an unsettled event's settling time: its window)";
    if (o_.chatter_weight > 0) j += " + " + Exact(o_.chatter_weight) + " * chatter (N m/tick)";
    return over + j + "; a diverged run (or one without an event) counts as J = 1";
  }

  const TuneOptions& o_;
  std::string scenario_, out_, exe_, controller_;
  std::vector<std::string> base_sets_, sample_text_;
  std::vector<sim::GainRange> all_gains_;
  std::vector<sim::TuneDim> dims_;
  std::vector<sim::StudyPoint> draws_;
  std::vector<std::string> refs_;  // per draw: its reference file (PrepareSharedReferences)
  std::unique_ptr<Progress> progress_;
  std::unique_ptr<WorkerPool> pool_;  // forked after the references were built
  std::string first_failure_;         // "e0000_d000: <why>", the first run that failed
};

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<TuneOptions>();
  auto* sub = root.add_subcommand(
      "tune",
      "Tune controller gains with NLopt: minimise the summed Eq. 54 MSE (optionally its "
      "90th percentile over sampled disturbances); writes a gain-set file");
  sub->add_option("--scenario", o->scenario, "scenario JSON file")->required();
  sub->add_option("--params", o->params, "comma-separated gains to tune (default lambda,kv,ndo_c)");
  sub->add_option("--gains", o->gains_file,
                  "gain-set file to start from (its controller and gains)");
  sub->add_option("--set", o->sets, "override a scenario field, key.path=value")->take_all();
  AddMaxWorkOption(sub, &o->sets);
  sub->add_option("--robust", o->robust,
                  "N: objective = 90th percentile over N sampled disturbances (0: the scenario "
                  "as it is)")
      ->check(CLI::Range(0L, 10000L));
  sub->add_option("--sample", o->samples,
                  "NAME=DIST of the --robust draws, as in `sweep --sample` (default "
                  "model_uncertainty=uniform:0:1 and force=uniform:0:20)")
      ->take_all();
  sub->add_option("--seed", o->seed, "seed of the --robust draws (default 1)")
      ->check(WholeNumber(0, UINT64_MAX));
  sub->add_option("--budget", o->budget, "objective evaluations (default 60)")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--algo", o->algo,
                  "bobyqa (default; local, box bounds), cobyla (local) or crs2 (global)")
      ->check(CLI::IsMember({"bobyqa", "cobyla", "crs2"}));
  sub->add_option("--objective", o->objective,
                  "what to minimise: mse_sum (default), a metrics.json figure (e.g. max_error) "
                  "or events.NAME, the worst event's figure (e.g. events.settling_time_s, "
                  "events.iae_m_s)");
  sub->add_option("--chatter-weight", o->chatter_weight,
                  "W: add W * chattering index (N m/tick) to the objective (default 0)");
  sub->add_option("--jobs", o->jobs, "runs at once (default: all cores)")
      ->check(CLI::Range(1, 4096));
  sub->add_option("--out", o->out, "output folder")->required();
  sub->callback([o] {
    Tuner t(*o);
    SetExitCode(t.Run());
  });
});

}  // namespace
}  // namespace armlab::app
