#include "app/lab/tune.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <nlopt.hpp>
#include <stdexcept>

#include "app/lab/report.h"
#include "app/lab/session.h"

namespace armlab::sim {

double TuneDim::ToUnit(double v) const { return ((log ? std::log10(v) : v) - lo) / (hi - lo); }

double TuneDim::FromUnit(double u) const {
  const double t = lo + std::clamp(u, 0.0, 1.0) * (hi - lo);
  return std::clamp(log ? std::pow(10.0, t) : t, gain.min, gain.max);
}

std::vector<TuneDim> TuneDims(const std::vector<GainRange>& gains,
                              const std::vector<std::string>& names, const std::string& controller,
                              const std::string& what) {
  std::vector<TuneDim> dims;
  for (const std::string& name : names) {
    if (name.empty()) continue;
    auto it = std::find_if(gains.begin(), gains.end(),
                           [&](const GainRange& g) { return g.name == name; });
    if (it == gains.end()) {
      std::string list;
      for (const auto& g : gains) list += (list.empty() ? "" : ", ") + g.name;
      throw ScenarioError(what + ": controller " + controller + " has no gain '" + name +
                          "' (its gains: " + list + ")");
    }
    for (const TuneDim& d : dims) {
      if (d.gain.name == name) throw ScenarioError(what + ": " + name + " is given twice");
    }
    if (it->kind != control::ParamKind::kReal) {
      throw ScenarioError(what + ": " + name + " is a " + control::ToString(it->kind) +
                          " setting, not a real-valued gain; tune real gains only");
    }
    TuneDim d;
    d.gain = *it;
    if (!(d.gain.max > d.gain.min)) throw ScenarioError(what + ": " + name + " has no range");
    d.log = d.gain.min > 0 && (d.gain.log_scale || d.gain.max / d.gain.min >= 100);
    d.lo = d.log ? std::log10(d.gain.min) : d.gain.min;
    d.hi = d.log ? std::log10(d.gain.max) : d.gain.max;
    dims.push_back(d);
  }
  if (dims.empty()) throw ScenarioError(what + ": expected a comma-separated list of gains");
  return dims;
}

std::string TuneDefinition(double chatter_weight, const std::string& over) {
  std::string j = "J = mse_x + mse_y + mse_z (Eq. 54, m^2)";
  if (chatter_weight > 0) {
    char w[40];
    std::snprintf(w, sizeof w, "%.17g", chatter_weight);
    j += " + " + std::string(w) + " * chatter (N m/tick)";
  }
  return over + j + "; a diverged run counts as J = 1 m^2";
}

namespace {

using Clock = std::chrono::steady_clock;

struct Cancelled {};  // thrown through NLopt as forced_stop

class Run {
 public:
  Run(const TuneSpec& spec, const TuneEvaluate& evaluate, const TuneCallback& on_eval,
      const std::atomic<bool>* cancel)
      : spec_(spec), evaluate_(evaluate), on_eval_(on_eval), cancel_(cancel) {}

  TuneResult Go() {
    const auto& dims = spec_.dims;
    for (const TuneDim& d : dims) u0_.push_back(std::clamp(d.ToUnit(d.gain.value), 0.0, 1.0));
    std::vector<double> x0;
    for (const TuneDim& d : dims) x0.push_back(d.gain.value);
    const nlopt::algorithm alg = spec_.algo == "crs2"     ? nlopt::GN_CRS2_LM
                                 : spec_.algo == "cobyla" ? nlopt::LN_COBYLA
                                 : dims.size() < 2        ? nlopt::LN_COBYLA
                                                          : nlopt::LN_BOBYQA;
    r_.algorithm = nlopt::algorithm_name(alg);
    if (Cancel() || !Evaluate(x0, "default gains")) return CancelledResult();

    nlopt::opt opt(alg, static_cast<unsigned>(dims.size()));
    opt.set_lower_bounds(std::vector<double>(dims.size(), 0.0));
    opt.set_upper_bounds(std::vector<double>(dims.size(), 1.0));
    opt.set_min_objective(
        [](unsigned n, const double* u, double*, void* self) {
          auto* t = static_cast<Run*>(self);
          try {
            return t->Objective(n, u);
          } catch (const Cancelled&) {
            t->r_.cancelled = true;
            throw nlopt::forced_stop();
          } catch (const std::exception& e) {  // e.g. interrupted: stop, report
            t->r_.error = e.what();
            throw nlopt::forced_stop();
          }
        },
        this);
    opt.set_maxeval(spec_.budget);
    opt.set_xtol_abs(1e-5);
    opt.set_initial_step(0.1);
    if (alg == nlopt::GN_CRS2_LM) opt.set_population(std::max<unsigned>(10, 4 * dims.size()));
    opt.set_stopval(-1e300);
    std::vector<double> u = u0_;
    double f = 0;
    try {
      const auto res = opt.optimize(u, f);
      r_.stop = res == nlopt::MAXEVAL_REACHED ? "budget reached"
                : res == nlopt::XTOL_REACHED  ? "converged (step below 1e-5 of the range)"
                : res == nlopt::SUCCESS       ? "converged (trust region shrunk to its end radius)"
                : res == nlopt::FTOL_REACHED  ? "converged (objective change below tolerance)"
                                              : "stopped (nlopt code " + std::to_string(res) + ")";
    } catch (const nlopt::roundoff_limited&) {
      r_.stop = "stopped: roundoff limited";
    } catch (const nlopt::forced_stop&) {
      r_.stop = "stopped";
    } catch (const std::runtime_error& e) {
      r_.stop = std::string("stopped: ") + e.what();
    }
    if (r_.cancelled) r_.stop = "cancelled";
    if (!r_.error.empty()) r_.stop = "stopped: " + r_.error;
    r_.wall_s = Elapsed();
    return r_;
  }

 private:
  TuneResult CancelledResult() {
    r_.cancelled = true;
    r_.stop = "cancelled";
    r_.wall_s = Elapsed();
    return r_;
  }
  bool Cancel() const { return cancel_ && cancel_->load(); }
  double Elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  double Objective(unsigned n, const double* u) {
    if (Cancel()) throw Cancelled{};
    // BOBYQA starts at x0: the default gains, measured already.
    bool at_start = true;
    for (unsigned i = 0; i < n; ++i) at_start = at_start && u[i] == u0_[i];
    if (at_start && !r_.history.empty()) {
      ++evals_;
      Report("eval " + std::to_string(evals_) + " = the default gains", true, "",
             r_.Default().objective);
      return std::log10(r_.Default().objective);
    }
    std::vector<double> x;
    for (unsigned i = 0; i < n; ++i) x.push_back(spec_.dims[i].FromUnit(u[i]));
    ++evals_;
    if (!Evaluate(x, "eval " + std::to_string(evals_))) throw Cancelled{};
    return std::log10(r_.history.back().objective);
  }

  // false when cancelled during the evaluation (it is discarded).
  bool Evaluate(const std::vector<double>& x, const std::string& label) {
    const size_t k = r_.history.size();
    TuneEval e = evaluate_(x, k);
    if (Cancel()) return false;
    e.gains = x;
    r_.history.push_back(e);
    if (e.objective < r_.history[r_.best].objective) r_.best = k;
    std::string note = "J = " + Fmt(e.objective) + " (best " + Fmt(r_.Best().objective) + ")";
    for (size_t i = 0; i < x.size(); ++i) note += ", " + spec_.dims[i].gain.name + " " + Fmt(x[i]);
    if (e.failed) note += ", " + std::to_string(e.failed) + " run(s) failed";
    Report(label, e.failed == 0, note, e.objective);
    return true;
  }

  void Report(const std::string& label, bool ok, const std::string& note, double objective) {
    if (!on_eval_) return;
    TuneProgress p;
    p.evaluations = evals_;
    p.budget = spec_.budget;
    p.label = label;
    p.ok = ok;
    p.note = note;
    p.objective = objective;
    p.best_objective = r_.Best().objective;
    p.default_objective = r_.Default().objective;
    p.best_gains = r_.Best().gains;
    p.elapsed_s = Elapsed();
    on_eval_(p);
  }

  const TuneSpec& spec_;
  const TuneEvaluate& evaluate_;
  const TuneCallback& on_eval_;
  const std::atomic<bool>* cancel_;
  const Clock::time_point start_ = Clock::now();
  std::vector<double> u0_;
  int evals_ = 0;
  TuneResult r_;
};

}  // namespace

TuneResult Tune(const TuneSpec& spec, const TuneEvaluate& evaluate, const TuneCallback& on_eval,
                const std::atomic<bool>* cancel) {
  if (spec.dims.empty()) throw ScenarioError("tune: no gains to tune");
  if (spec.budget < 1) throw ScenarioError("tune: the budget must be at least 1 evaluation");
  Run run(spec, evaluate, on_eval, cancel);
  return run.Go();
}

GainSet TunedGainSet(const std::string& controller, const std::vector<GainRange>& gains,
                     const std::vector<TuneDim>& dims, const TuneEval& best) {
  GainSet gs;
  gs.controller = controller;
  for (const auto& g : gains) {
    double v = g.value;
    for (size_t i = 0; i < dims.size() && i < best.gains.size(); ++i) {
      if (dims[i].gain.name == g.name) v = best.gains[i];
    }
    gs.gains.emplace_back(g.name, v);
  }
  return gs;
}

TuneEval EvaluateGains(const Scenario& scenario, const std::shared_ptr<const Reference>& reference,
                       const std::vector<TuneDim>& dims, const std::vector<double>& x,
                       double chatter_weight, const std::atomic<bool>* stop) {
  TuneEval e;
  e.gains = x;
  Scenario s = scenario;
  for (size_t i = 0; i < dims.size() && i < x.size(); ++i)
    s.controller.gains.emplace_back(dims[i].gain.name, x[i]);
  try {
    Session session(s, reference);
    if (session.RunToEnd(stop) == Session::Status::kFinished) {
      const Metrics& m = session.metrics();
      e.mse_sum = m.mse_m2.x() + m.mse_m2.y() + m.mse_m2.z();
      e.chatter = m.chatter_Nm;
      e.objective = TuneObjective(e.mse_sum, e.chatter, chatter_weight);
      return e;
    }
  } catch (const std::exception&) {  // a run that cannot start counts as failed
  }
  e.failed = 1;
  e.objective = kTuneFailedJ;
  return e;
}

}  // namespace armlab::sim
