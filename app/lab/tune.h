// Automatic gain tuning with NLopt, shared by `armlab tune` (its evaluations are child `armlab
// run` processes) and the GUI's Tune section (in process, on a worker thread of app/gui). The
// objective of a gain vector is the summed Eq. 54 MSE, J = mse_x + mse_y + mse_z (m^2), plus a
// chattering weight times the chattering index; a failed run counts as kTuneFailedJ. The
// optimiser works on the unit box: each gain mapped linearly, or in log10 where its range spans
// decades, from its controller's [min, max]; it minimises log10 J. Evaluation 0 is the default
// (starting) gains.
#pragma once

#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "app/lab/scenario.h"
#include "app/lab/study.h"

namespace armlab::sim {

struct Reference;

constexpr double kTuneFailedJ = 1.0;  // m^2: objective of a diverged or failed run (~1 m RMS)

// One tuned gain: its range and the transformed coordinate the unit box maps onto.
struct TuneDim {
  GainRange gain;
  bool log = false;
  double lo = 0, hi = 1;  // in the transformed coordinate
  double ToUnit(double v) const;
  double FromUnit(double u) const;  // clamped into [min, max]
};

// The gains `names` of a controller's list (ScenarioGains), in order; ScenarioError starting
// with `what` on an unknown, repeated, non-real or rangeless gain, or on an empty list.
std::vector<TuneDim> TuneDims(const std::vector<GainRange>& gains,
                              const std::vector<std::string>& names, const std::string& controller,
                              const std::string& what = "--params");

// One evaluation: the gains (one per dim) and what they scored.
struct TuneEval {
  std::vector<double> gains;
  double objective = NAN;
  double mse_sum = NAN, chatter = NAN;  // p90 over the draws of a robust objective
  size_t failed = 0;                    // runs that failed (diverged, crashed)
};

// J of one run: mse_sum + chatter_weight * chatter.
inline double TuneObjective(double mse_sum, double chatter, double chatter_weight) {
  return mse_sum + chatter_weight * chatter;
}

// The objective in words, as gains.json and tune.md state it: `over` (e.g. "p90 over 8 draws
// (...) of ") + "J = mse_x + mse_y + mse_z (Eq. 54, m^2)" [+ " + W * chatter (N m/tick)"] +
// "; a diverged run counts as J = 1 m^2".
std::string TuneDefinition(double chatter_weight, const std::string& over = "");

struct TuneSpec {
  std::vector<TuneDim> dims;
  int budget = 60;              // optimiser evaluations, after eval 0 (the default gains)
  std::string algo = "bobyqa";  // bobyqa (cobyla for one gain), cobyla or crs2
};

// After each evaluation (on the tuning thread).
struct TuneProgress {
  int evaluations = 0;  // optimiser evaluations so far (eval 0, the default gains, not counted)
  int budget = 0;
  std::string label;  // "default gains", "eval 3", "eval 4 = the default gains"
  bool ok = true;     // no failed run
  std::string note;   // "J = ... (best ...), lambda ..." ("" for a repeat of the default gains)
  double objective = NAN, best_objective = NAN, default_objective = NAN;
  std::vector<double> best_gains;
  double elapsed_s = 0.0;
};

struct TuneResult {
  std::vector<TuneEval> history;  // [0]: the default gains; empty when cancelled before it
  size_t best = 0;                // index into history
  std::string stop;               // "budget reached", "converged (...)", "cancelled", ...
  std::string error;              // an exception of the evaluator: the run stopped there
  std::string algorithm;          // NLopt's name of the algorithm
  bool cancelled = false;
  double wall_s = 0.0;
  const TuneEval& Best() const { return history[best]; }
  const TuneEval& Default() const { return history[0]; }
};

// Scores the gains x (one per dim); `index` counts the evaluations (0: the default gains).
using TuneEvaluate = std::function<TuneEval(const std::vector<double>& x, size_t index)>;
using TuneCallback = std::function<void(const TuneProgress&)>;

// Runs the optimiser: eval 0 at the dims' current values, then up to `budget` evaluations.
// *cancel (checked before and after each evaluation) stops it: the evaluation under way is
// discarded, the result says "cancelled". An exception of `evaluate` for eval 0 propagates;
// later ones stop the run with TuneResult::error set.
TuneResult Tune(const TuneSpec& spec, const TuneEvaluate& evaluate,
                const TuneCallback& on_eval = nullptr, const std::atomic<bool>* cancel = nullptr);

// Every gain of the controller, the tuned ones at their values in `best`.
GainSet TunedGainSet(const std::string& controller, const std::vector<GainRange>& gains,
                     const std::vector<TuneDim>& dims, const TuneEval& best);

// In-process evaluation: one run of `scenario` with the dims' gains set to x on a session
// sharing `reference` (BuildSharedReference of that scenario); J from its metrics, as `armlab
// run` would score it. *stop ends the run early (the result is then meaningless).
TuneEval EvaluateGains(const Scenario& scenario, const std::shared_ptr<const Reference>& reference,
                       const std::vector<TuneDim>& dims, const std::vector<double>& x,
                       double chatter_weight = 0.0, const std::atomic<bool>* stop = nullptr);

}  // namespace armlab::sim
