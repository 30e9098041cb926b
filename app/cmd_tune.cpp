// `armlab tune`: automatic gain tuning with NLopt. The objective of a gain vector is the summed
// Eq. 54 MSE, J = mse_x + mse_y + mse_z (m^2), plus --chatter-weight times the chattering index;
// with --robust N, the 90th percentile of J over N sampled disturbances (the same N draws for
// every evaluation). Each evaluation runs the scenario as child `armlab run` processes (the
// draws in parallel). The optimiser works on the unit box: each gain mapped linearly, or in
// log10 where its range spans decades, from its controller's [min, max]. Writes DIR/gains.json
// (a gain-set file: the GUI's "Load gains" and `--gains FILE` read it), history.csv,
// convergence.svg and tune.md; prints the default gains' objective beside the tuned one.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <nlopt.hpp>
#include <sstream>

#include "app/command.h"
#include "app/study_runner.h"
#include "engine/sim/report.h"
#include "engine/sim/scenario.h"
#include "engine/sim/study.h"
#include "engine/sim/svg_plot.h"

namespace armlab::app {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kFailedJ = 1.0;  // m^2: objective of a diverged or failed run (~1 m RMS)

struct TuneOptions {
  std::string scenario, out, gains_file, params = "lambda,kv,ndo_c", algo = "bobyqa";
  std::vector<std::string> sets, samples;
  long robust = 0;
  uint64_t seed = 1;
  int budget = 60, jobs = 0;
  double chatter_weight = 0.0;
};

struct Dim {
  sim::GainRange gain;
  bool log = false;
  double lo = 0, hi = 1;  // in the transformed coordinate
  double ToUnit(double v) const { return ((log ? std::log10(v) : v) - lo) / (hi - lo); }
  double FromUnit(double u) const {
    const double t = lo + std::clamp(u, 0.0, 1.0) * (hi - lo);
    return std::clamp(log ? std::pow(10.0, t) : t, gain.min, gain.max);
  }
};

struct Eval {
  std::vector<double> gains;
  double objective = NAN;
  double mse_sum = NAN, chatter = NAN;  // p90 over draws when robust
  size_t failed = 0;
};

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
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
    if (!fs::is_regular_file(o.scenario)) {
      throw InputError(o.scenario + ": cannot open the scenario file");
    }
    scenario_ = fs::absolute(o.scenario).string();
    if (!o.gains_file.empty())
      base_sets_ = sim::GainSetOverrides(sim::LoadGainSetFile(o.gains_file));
    base_sets_.insert(base_sets_.end(), o.sets.begin(), o.sets.end());
    const sim::Scenario sc = sim::LoadScenario(scenario_, base_sets_);
    controller_ = sc.controller.name;
    all_gains_ = sim::ScenarioGains(sc);
    std::stringstream ss(o.params);
    for (std::string name; std::getline(ss, name, ',');) {
      if (name.empty()) continue;
      auto it = std::find_if(all_gains_.begin(), all_gains_.end(),
                             [&](const sim::GainRange& g) { return g.name == name; });
      if (it == all_gains_.end()) {
        std::string list;
        for (const auto& g : all_gains_) list += (list.empty() ? "" : ", ") + g.name;
        throw InputError("--params: controller " + controller_ + " has no gain '" + name +
                         "' (its gains: " + list + ")");
      }
      for (const Dim& d : dims_) {
        if (d.gain.name == name) throw InputError("--params: " + name + " is given twice");
      }
      if (it->kind != control::ParamKind::kReal) {
        throw InputError("--params: " + name + " is a " + control::ToString(it->kind) +
                         " setting, not a real-valued gain; tune real gains only");
      }
      Dim d;
      d.gain = *it;
      if (!(d.gain.max > d.gain.min)) throw InputError("--params: " + name + " has no range");
      d.log = d.gain.min > 0 && (d.gain.log_scale || d.gain.max / d.gain.min >= 100);
      d.lo = d.log ? std::log10(d.gain.min) : d.gain.min;
      d.hi = d.log ? std::log10(d.gain.max) : d.gain.max;
      dims_.push_back(d);
    }
    if (dims_.empty()) throw InputError("--params: expected a comma-separated list of gains");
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
    fs::create_directories(out_ + "/evals");
    const auto start = std::chrono::steady_clock::now();
    std::vector<double> u0;
    for (const Dim& d : dims_) u0.push_back(std::clamp(d.ToUnit(d.gain.value), 0.0, 1.0));
    std::vector<double> x0;
    for (const Dim& d : dims_) x0.push_back(d.gain.value);
    progress_ = std::make_unique<Progress>("tune", static_cast<size_t>(o_.budget) + 1);
    const Eval def = Evaluate(x0, "default gains");
    u0_ = u0;
    default_ = def;

    const nlopt::algorithm alg = o_.algo == "crs2"     ? nlopt::GN_CRS2_LM
                                 : o_.algo == "cobyla" ? nlopt::LN_COBYLA
                                 : dims_.size() < 2    ? nlopt::LN_COBYLA
                                                       : nlopt::LN_BOBYQA;
    nlopt::opt opt(alg, static_cast<unsigned>(dims_.size()));
    opt.set_lower_bounds(std::vector<double>(dims_.size(), 0.0));
    opt.set_upper_bounds(std::vector<double>(dims_.size(), 1.0));
    opt.set_min_objective(
        [](unsigned n, const double* u, double*, void* self) {
          auto* t = static_cast<Tuner*>(self);
          try {
            return t->Objective(n, u);
          } catch (const std::exception& e) {  // e.g. interrupted: stop, report, then rethrow
            t->error_ = e.what();
            throw nlopt::forced_stop();
          }
        },
        this);
    opt.set_maxeval(o_.budget);
    opt.set_xtol_abs(1e-5);
    opt.set_initial_step(0.1);
    if (alg == nlopt::GN_CRS2_LM) opt.set_population(std::max<unsigned>(10, 4 * dims_.size()));
    opt.set_stopval(-1e300);
    std::vector<double> u = u0;
    double f = 0;
    std::string stop;
    try {
      const auto r = opt.optimize(u, f);
      stop = r == nlopt::MAXEVAL_REACHED ? "budget reached"
             : r == nlopt::XTOL_REACHED  ? "converged (step below 1e-5 of the range)"
             : r == nlopt::SUCCESS       ? "converged (trust region shrunk to its end radius)"
             : r == nlopt::FTOL_REACHED  ? "converged (objective change below tolerance)"
                                         : "stopped (nlopt code " + std::to_string(r) + ")";
    } catch (const nlopt::roundoff_limited&) {
      stop = "stopped: roundoff limited";
    } catch (const nlopt::forced_stop&) {
      stop = "stopped";
    } catch (const std::runtime_error& e) {
      stop = std::string("stopped: ") + e.what();
    }
    progress_->Finish();
    fs::remove_all(out_ + "/evals");
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!error_.empty()) stop = "stopped: " + error_;
    const int code = Report(stop, wall, alg);
    if (!error_.empty()) throw RunFailure(error_ + " (the best gains so far are in gains.json)");
    return code;
  }

 private:
  double Objective(unsigned n, const double* u) {
    // BOBYQA starts at x0: the default gains, measured already.
    bool at_start = true;
    for (unsigned i = 0; i < n; ++i) at_start = at_start && u[i] == u0_[i];
    if (at_start && !history_.empty()) {
      ++optimizer_evals_;
      progress_->Done("eval " + std::to_string(optimizer_evals_) + " = the default gains", true);
      return std::log10(default_.objective);
    }
    std::vector<double> x;
    for (unsigned i = 0; i < n; ++i) x.push_back(dims_[i].FromUnit(u[i]));
    ++optimizer_evals_;
    const Eval e = Evaluate(x, "eval " + std::to_string(optimizer_evals_));
    return std::log10(e.objective);
  }

  Eval Evaluate(const std::vector<double>& x, const std::string& label) {
    const size_t k = history_.size();
    std::vector<Job> jobs;
    std::vector<std::string> dirs;
    for (size_t d = 0; d < draws_.size(); ++d) {
      sim::StudyPoint p = draws_[d];
      char name[48];
      std::snprintf(name, sizeof name, "e%04zu_d%03zu", k, d);
      p.dir = name;
      for (size_t i = 0; i < x.size(); ++i)
        p.sets.push_back("gains." + dims_[i].gain.name + "=" + Exact(x[i]));
      jobs.push_back({PointCommand(exe_, scenario_, out_ + "/evals", p, false, false),
                      out_ + "/evals/" + p.dir + ".log"});
      dirs.push_back(out_ + "/evals/" + p.dir);
    }
    RunJobs(jobs, o_.jobs > 0 ? o_.jobs : DefaultParallel(), [](size_t, int) {});
    Eval e;
    e.gains = x;
    std::vector<double> js, mses, chats;
    for (const auto& dir : dirs) {
      const auto r = sim::ReadPointResult(dir + "/metrics.json");
      if (r.state != sim::PointResult::State::kDone || r.status != "finished") {
        ++e.failed;
        js.push_back(kFailedJ);
        continue;
      }
      const double mse = r.metrics.at("mse_sum"), chat = r.metrics.at("chatter");
      js.push_back(mse + o_.chatter_weight * chat);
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
    history_.push_back(e);
    if (best_ < 0 || e.objective < history_[static_cast<size_t>(best_)].objective) {
      best_ = static_cast<long>(k);
    }
    std::string note = "J = " + sim::Fmt(e.objective) + " (best " +
                       sim::Fmt(history_[static_cast<size_t>(best_)].objective) + ")";
    for (size_t i = 0; i < x.size(); ++i) note += ", " + dims_[i].gain.name + " " + sim::Fmt(x[i]);
    if (e.failed) note += ", " + std::to_string(e.failed) + " run(s) failed";
    progress_->Done(label, e.failed == 0, note);
    return e;
  }

  int Report(const std::string& stop, double wall, nlopt::algorithm alg) {
    const Eval& best = history_[static_cast<size_t>(best_)];
    // gains.json: every gain of the controller, the tuned ones replaced.
    sim::GainSet gs;
    gs.controller = controller_;
    for (const auto& g : all_gains_) {
      double v = g.value;
      for (size_t i = 0; i < dims_.size(); ++i) {
        if (dims_[i].gain.name == g.name) v = best.gains[i];
      }
      gs.gains.emplace_back(g.name, v);
    }
    json info = {{"scenario", scenario_},
                 {"sets", base_sets_},
                 {"params", o_.params},
                 {"objective", best.objective},
                 {"default_objective", default_.objective},
                 {"objective_definition", Definition()},
                 {"evaluations", history_.size()},
                 {"algorithm", nlopt::algorithm_name(alg)}};
    sim::WriteGainSetFile(out_ + "/gains.json", gs, {{"tuned", info}});
    // history.csv
    {
      std::ofstream f(out_ + "/history.csv");
      f << "eval";
      for (const Dim& d : dims_) f << "," << d.gain.name;
      f << ",objective,best_so_far,mse_sum,chatter,failed_runs\n";
      double b = INFINITY;
      for (size_t k = 0; k < history_.size(); ++k) {
        const Eval& e = history_[k];
        b = std::min(b, e.objective);
        f << k;
        for (double v : e.gains) f << "," << Exact(v);
        f << "," << Exact(e.objective) << "," << Exact(b) << "," << Exact(e.mse_sum) << ","
          << Exact(e.chatter) << "," << e.failed << "\n";
      }
      if (!f) throw std::runtime_error("cannot write " + out_ + "/history.csv");
    }
    // convergence.svg
    sim::PlotPanel p;
    p.title = "Objective per evaluation (eval 0: the default gains)";
    p.x_label = "evaluation";
    p.y_label = "objective";
    p.log_y = true;
    sim::PlotSeries each{"objective", {}, {}, true}, run_best{"best so far", {}, {}, false};
    double b = INFINITY;
    size_t failed = 0;
    for (size_t k = 0; k < history_.size(); ++k) {
      b = std::min(b, history_[k].objective);
      if (history_[k].failed == 0) {  // a failed run's penalty would flatten the curve
        each.x.push_back(static_cast<double>(k));
        each.y.push_back(history_[k].objective);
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
    sim::WriteSvg(out_ + "/convergence.svg",
                  "armlab tune: " + std::string(nlopt::algorithm_name(alg)), {p});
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
    std::snprintf(line, sizeof line, "| %-14s | %-14.4g | %-14.4g |\n", "objective",
                  default_.objective, best.objective);
    t << line;
    std::snprintf(line, sizeof line, "| %-14s | %-14.4g | %-14.4g |\n", "mse_sum (m^2)",
                  default_.mse_sum, best.mse_sum);
    t << line;
    std::snprintf(line, sizeof line, "| %-14s | %-14.4g | %-14.4g |\n", "chatter", default_.chatter,
                  best.chatter);
    t << line;
    std::ostringstream md;
    md << "# armlab tune: " << fs::path(scenario_).filename().string() << "\n\n"
       << "- controller: " << controller_ << "; gains tuned: " << o_.params << "\n"
       << "- objective: " << Definition() << "\n"
       << "- optimiser: NLopt " << nlopt::algorithm_name(alg) << ", budget " << o_.budget
       << " evaluations (" << history_.size() << " run, eval 0 = the default gains), " << stop
       << ", " << sim::Fmt(wall) << " s\n";
    for (const Dim& d : dims_) {
      md << "- " << d.gain.name << " in [" << d.gain.min << ", " << d.gain.max << "]"
         << (d.log ? " (log scale)" : "") << "\n";
    }
    md << "\n" << t.str();
    const double ratio = best.objective / default_.objective;
    md << "\nTuned objective = " << sim::Fmt(ratio) << " x the default gains'.\n"
       << "\nFiles: gains.json (load with `--gains` or the GUI's Load gains), history.csv, "
          "convergence.svg.\n";
    {
      std::ofstream f(out_ + "/tune.md");
      f << md.str();
    }
    std::cout << "tune: " << history_.size() << " evaluations with " << nlopt::algorithm_name(alg)
              << " in " << sim::Fmt(wall) << " s; " << stop << "\nobjective: " << Definition()
              << "\n"
              << t.str() << "tuned / default objective = " << sim::Fmt(ratio) << "\nwrote " << out_
              << "/gains.json, history.csv, convergence.svg, tune.md\n";
    return 0;
  }

  std::string Definition() const {
    std::string j = "J = mse_x + mse_y + mse_z (Eq. 54, m^2)";
    if (o_.chatter_weight > 0) j += " + " + Exact(o_.chatter_weight) + " * chatter (N m/tick)";
    if (draws_.size() > 1) {
      std::string s;
      for (const auto& x : sample_text_) s += (s.empty() ? "" : ", ") + x;
      j = "p90 over " + std::to_string(draws_.size()) + " draws (" + s + "; seed " +
          std::to_string(o_.seed) + ") of " + j;
    }
    return j + "; a diverged run counts as J = 1 m^2";
  }

  const TuneOptions& o_;
  std::string error_;  // an exception inside the optimiser's callback
  std::string scenario_, out_, exe_, controller_;
  std::vector<std::string> base_sets_, sample_text_;
  std::vector<sim::GainRange> all_gains_;
  std::vector<Dim> dims_;
  std::vector<sim::StudyPoint> draws_;
  std::vector<Eval> history_;
  std::vector<double> u0_;
  Eval default_;
  long best_ = -1;
  int optimizer_evals_ = 0;
  std::unique_ptr<Progress> progress_;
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
  sub->add_option("--robust", o->robust,
                  "N: objective = 90th percentile over N sampled disturbances (0: the scenario "
                  "as it is)")
      ->check(CLI::Range(0L, 10000L));
  sub->add_option("--sample", o->samples,
                  "NAME=DIST of the --robust draws, as in `sweep --sample` (default "
                  "model_uncertainty=uniform:0:1 and force=uniform:0:20)")
      ->take_all();
  sub->add_option("--seed", o->seed, "seed of the --robust draws (default 1)");
  sub->add_option("--budget", o->budget, "objective evaluations (default 60)")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--algo", o->algo,
                  "bobyqa (default; local, box bounds), cobyla (local) or crs2 (global)")
      ->check(CLI::IsMember({"bobyqa", "cobyla", "crs2"}));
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
