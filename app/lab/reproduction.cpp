// `armlab reproduce`'s measurements: Table 1 (IK along the spiral, IK cold), Table 4 (every
// controller, rbf_ndo's variants), the learning passes, the run plots and Figs. 8-10, each
// computed into the plain structs of reproduction.h.
#include "app/lab/reproduction.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "app/lab/reference.h"
#include "app/lab/report.h"
#include "app/lab/session.h"
#include "app/lab/svg_plot.h"
#include "control/ik.h"
#include "control/trajectory.h"
#include "engine/model/dynamics.h"
#include "engine/model/r7_mapping.h"

namespace armlab::sim {
namespace {

namespace fs = std::filesystem;

// A signal (the stop flag) ends the reproduction at once: the report is one document made of
// every part, so nothing partial is kept (ComputeReproduction throws Interrupted).
void CheckStop(const std::atomic<bool>* stop, const char* phase) {
  if (stop && stop->load(std::memory_order_relaxed)) {
    throw Interrupted(std::string("interrupted during ") + phase);
  }
}

// One run of the report: its reference and its ticks stop at a signal.
SessionOptions Stoppable(const std::atomic<bool>* stop) {
  SessionOptions o;
  o.stop = stop;
  return o;
}
void RunAll(Session& session, const std::atomic<bool>* stop, const char* phase) {
  session.RunToEnd(stop);
  CheckStop(stop, phase);
}

// Table 1: the spiral sampled at the control rate, every sample seeded with the previous
// solution (the first with a converged DLS solution, the same for every solver).
IkRow IkAlongSpiral(const ArmModel& model, const control::SpiralPath& path, double dt,
                    const Eigen::VectorXd& q0, control::IkSolverType type, int max_iterations,
                    const std::atomic<bool>* stop) {
  control::IkOptions o;
  o.solver = type;
  o.respect_limits = false;
  o.max_iterations = type == control::IkSolverType::kDls ? 100 : max_iterations;
  control::IkSolver solver(model);
  ArmData data(model);
  IkRow row;
  row.solver = control::ToString(type);
  Eigen::VectorXd q = q0;
  const long n = static_cast<long>(std::floor(path.Duration() / dt + 1e-9)) + 1;
  control::CartesianState x;
  Eigen::Vector3d sum2 = Eigen::Vector3d::Zero();
  double sum_rot2 = 0, seconds = 0;
  long iterations = 0, converged = 0;
  for (long k = 0; k < n; ++k) {
    CheckStop(stop, "Table 1");
    const double t = static_cast<double>(k) * dt;
    path.Evaluate(t, &x);
    const auto start = std::chrono::steady_clock::now();
    const control::IkResult& r = solver.Solve(x.pose, q, o);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    q = r.q;
    iterations += r.iterations;
    converged += r.converged() ? 1 : 0;
    // Scored by the true pose error of the returned q.
    const Eigen::Isometry3d& T = TipPose(model, data, q);
    const Eigen::Vector3d e = x.pose.translation() - T.translation();
    const double e_rot = LogSO3(x.pose.linear() * T.linear().transpose()).norm();
    sum2 += e.cwiseAbs2();
    sum_rot2 += e_rot * e_rot;
    row.max_pos = std::max(row.max_pos, e.norm());
    row.t.push_back(t);
    row.err.push_back(e.norm());
  }
  row.samples = n;
  row.rms = (sum2 / static_cast<double>(n)).cwiseSqrt();
  row.rms_rot = std::sqrt(sum_rot2 / static_cast<double>(n));
  row.mean_iter = static_cast<double>(iterations) / static_cast<double>(n);
  row.us_per_sample = 1e6 * seconds / static_cast<double>(n);
  row.converged_pct = 100.0 * static_cast<double>(converged) / static_cast<double>(n);
  return row;
}

// IK of random reachable poses (FK of uniform joint vectors within the limits, [-pi, pi] where
// none; std::mt19937(seed)), each solved cold from q = 0 with 30 random restarts, as
// `armlab ik --random N --seed S --solver X` does: how many converge.
ColdRow IkCold(const ArmModel& model, control::IkSolverType type, int count, unsigned seed,
               const std::atomic<bool>* stop) {
  control::IkOptions o;
  o.solver = type;
  o.restarts = 30;  // what `armlab ik --random N --seed S` does cold
  o.seed = seed;
  o.tol_position = 1e-9;
  o.tol_rotation = 1e-8;
  o.max_iterations = type == control::IkSolverType::kDls ? 100 : 5000;
  control::IkSolver solver(model);
  ArmData data(model);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  const int n = model.dof();
  Eigen::VectorXd q(n);
  ColdRow row;
  row.solver = control::ToString(type);
  row.total = count;
  std::vector<double> pos;
  for (int k = 0; k < count; ++k) {
    CheckStop(stop, "IK cold");
    for (int i = 0; i < n; ++i) {
      const double l = std::isfinite(lo[i]) ? lo[i] : -M_PI;
      const double h = std::isfinite(hi[i]) ? hi[i] : M_PI;
      q[i] = l + (h - l) * u(rng);
    }
    const Eigen::Isometry3d target = TipPose(model, data, q);
    const control::IkResult& r = solver.Solve(target, Eigen::VectorXd::Zero(n), o);
    row.solved += r.converged() ? 1 : 0;
    const Eigen::Isometry3d& T = TipPose(model, data, r.q);
    pos.push_back((target.translation() - T.translation()).norm());
  }
  std::sort(pos.begin(), pos.end());
  row.median_pos = pos.empty() ? 0 : pos[pos.size() / 2];
  return row;
}

// A controller with a gain set, on the asset's nominal model (+50 % inertia, as the scenarios).
std::unique_ptr<control::Controller> GainSource(const std::string& name,
                                                const std::string& gain_set) {
  const ArmModel model = ScaleInertia(LoadUrdf(sim::DefaultUrdf()), 1.5);
  return control::MakeController(name, model, gain_set);
}

// The value of one gain of a controller's gain set, by name.
double GainValue(const std::string& name, const std::string& gain_set, const std::string& gain) {
  auto c = GainSource(name, gain_set);
  for (const auto& p : c->Params()) {
    if (p.name == gain) return *p.value;
  }
  throw std::runtime_error(name + " has no gain '" + gain + "'");
}

// Table 1: the three solvers along the spiral, the two cold, and the figure of the errors.
Table1 ComputeTable1(const Scenario& scenario, int ik_iterations, const std::string& figs,
                     const std::atomic<bool>* stop) {
  ArmModel model = LoadUrdf(scenario.urdf);
  model.gravity = R7Mapping::Fitted().Gravity();
  control::SpiralParams sp;
  sp.duration = scenario.duration_s;
  const control::SpiralPath path(sp);
  const Reference ref = BuildReference(scenario, model, stop);
  const double dt = 1.0 / scenario.rates.control_hz;
  Table1 t;
  t.outside_limits_rad = ref.outside_limits_rad;
  for (auto type : {control::IkSolverType::kIgdik, control::IkSolverType::kGradNorm,
                    control::IkSolverType::kDls}) {
    std::cout << "Table 1: " << control::ToString(type) << " along the spiral ..." << std::endl;
    t.along.push_back(IkAlongSpiral(model, path, dt, ref.q[0], type, ik_iterations, stop));
  }
  for (auto type : {control::IkSolverType::kIgdik, control::IkSolverType::kDls}) {
    std::cout << "IK cold: " << control::ToString(type) << " on 100 random poses ..." << std::endl;
    t.cold.push_back(IkCold(model, type, 100, 7, stop));
  }
  PlotPanel p;
  p.title = "IK position error |p_target - FK(q)| along the spiral (warm-started)";
  p.x_label = "time (s)";
  p.y_label = "error (m)";
  p.log_y = true;
  for (const auto& r : t.along) {
    PlotSeries s{r.solver, r.t, r.err, false};
    for (double& v : s.y) v = std::max(v, 1e-17);
    p.series.push_back(std::move(s));
  }
  WriteSvg(figs + "/table1_ik_error.svg", "Table 1: IK along the paper's spiral", {p});
  return t;
}

// Each of rbf_ndo's variants, its own run.
std::vector<CompareRow> RunVariants(const std::string& scenario_path,
                                    const std::atomic<bool>* stop) {
  std::vector<CompareRow> rows;
  for (const Variant& v : Table4Variants()) {
    std::cout << "Table 4 variant: " << v.label << " ..." << std::endl;
    Session session(LoadScenario(scenario_path, v.sets), Stoppable(stop));
    RunAll(session, stop, "the Table 4 variants");
    CompareRow r;
    r.label = v.label;
    r.controller = v.what;
    r.metrics = session.metrics();
    r.status = r.metrics.diverged ? r.metrics.message : "finished";
    rows.push_back(std::move(r));
  }
  return rows;
}

// Writes the session's plots into a scratch folder and moves `learning.svg` to `target`.
void KeepLearningPlot(const Session& session, const std::string& figs, const std::string& target) {
  const std::string tmp = figs + "/learning_run";
  WriteRunOutputs(session, tmp, false, true);
  fs::rename(tmp + "/learning.svg", figs + "/" + target);
  fs::remove_all(tmp);
}

// Learning over time and over a second pass, on the default (prior 0, cold).
LearningPasses RunLearningPasses(const Scenario& scenario, const std::string& figs,
                                 const std::atomic<bool>* stop) {
  LearningPasses l;
  Session session(scenario, Stoppable(stop));
  RunAll(session, stop, "the learning passes");
  l.pass1 = session.learning();
  l.pass1_m = session.metrics();
  KeepLearningPlot(session, figs, "rbf_ndo_learning.svg");
  session.StartNextPass();
  RunAll(session, stop, "the learning passes");
  l.pass2 = session.learning();
  l.pass2_m = session.metrics();
  KeepLearningPlot(session, figs, "rbf_ndo_learning_pass2.svg");
  return l;
}

// The plots of the proposed controller's run, next to the report (the same deterministic run
// as its row of the table).
void WriteProposedRunPlots(const Scenario& scenario, const std::string& figs,
                           const std::atomic<bool>* stop) {
  Session session(scenario, Stoppable(stop));
  RunAll(session, stop, "the run plots");
  const std::string tmp = figs + "/rbf_ndo_run";
  WriteRunOutputs(session, tmp, false, true);
  for (const char* f :
       {"tracking.svg", "errors.svg", "disturbance.svg", "torques.svg", "sliding.svg"}) {
    fs::rename(tmp + "/" + f, figs + "/rbf_ndo_" + f);
  }
  fs::remove_all(tmp);
}

const Sweep kSweeps[] = {{"Fig. 8",
                          "robust gain eps_N + b_d (eps_N = value - b_d, b_d = 0.1)",
                          "eps_n",
                          {0.5, 1.5, 2.1, 3.0},
                          0.1},
                         {"Fig. 9", "hidden nodes per network", "nodes", {3, 5, 8, 11, 14}, 0.0},
                         {"Fig. 10", "NDO gain c", "ndo_c", {10, 20, 60, 100, 120}, 0.0}};

// The nodes sweep again with every Gaussian as wide as the default design's (width_spacing
// scaled by (k - 1) / (k_default - 1), so the absolute width in scaled input units stays that
// of k_default nodes): tests whether the narrowing is why more nodes stop helping.
void RunFixedWidthNodes(const std::string& scenario_path, SweepResult* r,
                        const std::atomic<bool>* stop) {
  r->k0 = GainValue("rbf_ndo", "default", "nodes");
  r->ws0 = GainValue("rbf_ndo", "default", "width_spacing");
  for (double v : r->sweep->values) {
    char set_k[64], set_w[64];
    std::snprintf(set_k, sizeof set_k, "gains.nodes=%.10g", v);
    std::snprintf(set_w, sizeof set_w, "gains.width_spacing=%.10g", r->ws0 * (v - 1) / (r->k0 - 1));
    Session session(LoadScenario(scenario_path, {set_k, set_w}), Stoppable(stop));
    RunAll(session, stop, "the nodes sweep");
    const Metrics& m = session.metrics();
    r->fixed_width.push_back(m.diverged ? INFINITY : m.mse_m2.sum());
  }
}

SweepResult RunSweep(const std::string& scenario_path, const Sweep& sw,
                     const std::atomic<bool>* stop) {
  std::cout << sw.figure << ": sweep of " << sw.param << " ..." << std::endl;
  SweepResult r;
  r.sweep = &sw;
  for (double v : sw.values) {
    char set[64];
    std::snprintf(set, sizeof set, "gains.%s=%.10g", sw.param, v - sw.shift);
    Session session(LoadScenario(scenario_path, {set}), Stoppable(stop));
    RunAll(session, stop, sw.figure);
    const Metrics& m = session.metrics();
    r.runs.push_back(m);
    r.sums.push_back(m.diverged ? INFINITY : m.mse_m2.sum());
    r.chatter.push_back(m.chatter_Nm);
  }
  r.best = static_cast<size_t>(std::min_element(r.sums.begin(), r.sums.end()) - r.sums.begin());
  r.worst = static_cast<size_t>(std::max_element(r.sums.begin(), r.sums.end()) - r.sums.begin());
  for (size_t i = 1; i < r.sums.size(); ++i) {
    r.falling = r.falling && r.sums[i] <= r.sums[i - 1];
    r.rising = r.rising && r.sums[i] >= r.sums[i - 1];
  }
  if (std::string(sw.param) == "nodes" && !r.falling) RunFixedWidthNodes(scenario_path, &r, stop);
  return r;
}

}  // namespace

std::string GainList(const std::string& name, const std::string& gain_set) {
  auto c = GainSource(name, gain_set);
  std::string out;
  for (const auto& p : c->Params()) {
    out += (out.empty() ? "" : ", ") + p.name + " = " + Fmt(*p.value);
  }
  return out;
}

const std::vector<Variant>& Table4Variants() {
  static const std::vector<Variant> variants = {
      {"prior 0, cold", "the paper's model-free networks, zero initial weights (the default)", {}},
      {"prior 0, frozen",
       "the same with learning switched off (learn = 0: weights stay 0)",
       {"gains.learn=0"}},
      {"prior 0, init = fit",
       "warm start: weights fitted offline to the nominal M, C, G, then learning online",
       {"gains.init=1"}},
      {"prior 0, init = fit, frozen", "the offline fit alone", {"gains.init=1", "gains.learn=0"}},
      {"prior 1",
       "the project's variant: nominal model + networks learning the residual",
       {"gains.prior=1"}},
      {"smc_ndo", "no networks: the nominal model's f", {"controller.name=\"smc_ndo\""}}};
  return variants;
}

Reproduction ComputeReproduction(const ReproductionOptions& o, const std::string& dir) {
  const std::atomic<bool>* stop = o.stop;
  const std::string figs = dir + "/reproduction";
  fs::create_directories(figs);
  Reproduction r;
  r.scenario_path = o.scenario.empty()
                        ? std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json"
                        : o.scenario;
  r.scenario = LoadScenario(r.scenario_path);
  r.ik_iterations = o.ik_iterations;
  r.table1 = ComputeTable1(r.scenario, o.ik_iterations, figs, stop);
  std::cout << "Table 4: every controller on " << r.scenario_path << " ..." << std::endl;
  bool interrupted = false;
  r.table4 = RunPreparedCompare(PrepareCompare(r.scenario_path, {}, {}), figs + "/runs", false,
                                false, stop, &interrupted);
  CheckStop(stop, "Table 4");
  r.variants = RunVariants(r.scenario_path, stop);
  r.learning = RunLearningPasses(r.scenario, figs, stop);
  WriteCompareOutputs(r.table4, "Controllers on " + r.scenario.name, figs);
  WriteProposedRunPlots(r.scenario, figs, stop);
  for (const Sweep& sw : kSweeps) r.sweeps.push_back(RunSweep(r.scenario_path, sw, stop));
  return r;
}

}  // namespace armlab::sim
