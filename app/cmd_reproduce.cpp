// `armlab reproduce --out DIR`: regenerates the paper reproduction report DIR/paper-reproduction.md
// (with its figures under DIR/reproduction/): Table 1 (IK along the spiral: IGDIK, gradient
// normalization, DLS) and Table 4 (Eq. 54 per axis for every controller, both readings of the
// unit) beside the paper's numbers. `armlab reproduce --out docs` rewrites the committed report.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "app/command.h"
#include "app/lab/compare.h"
#include "app/lab/report.h"
#include "app/lab/svg_plot.h"
#include "control/ik.h"
#include "control/trajectory.h"
#include "engine/model/dynamics.h"
#include "engine/model/r7_mapping.h"

namespace armlab::app {
namespace {

namespace fs = std::filesystem;
using sim::Fmt;

struct ReproduceOptions {
  std::string out, scenario;
  int ik_iterations = 2000;
};

struct IkRow {
  std::string solver;
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();
  double rms_rot = 0, max_pos = 0, mean_iter = 0, us_per_sample = 0, converged_pct = 0;
  long samples = 0;
  std::vector<double> t, err;  // per-sample position error norm (m)
};

// Table 1: the spiral sampled at the control rate, every sample seeded with the previous
// solution (the first with a converged DLS solution, the same for every solver).
IkRow IkAlongSpiral(const ArmModel& model, const control::SpiralPath& path, double dt,
                    const Eigen::VectorXd& q0, control::IkSolverType type, int max_iterations) {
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
struct ColdRow {
  std::string solver;
  int solved = 0, total = 0;
  double median_pos = 0;
};
ColdRow IkCold(const ArmModel& model, control::IkSolverType type, int count, unsigned seed) {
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

struct PaperRow {
  const char* controller;
  double x, y, z;
};
const PaperRow kTable4[] = {{"rbf_ndo", 5.01e-5, 4.45e-5, 1.39e-5},
                            {"smc_ndo", 1.71e-4, 2.45e-4, 2.38e-5},
                            {"smc_sign", 2.46e-5, 3.88e-5, 1.93e-4},
                            {"pd_ndo", 2.84e-4, 1.18e-4, 1.71e-4}};

const PaperRow* PaperFor(const std::string& controller) {
  for (const auto& p : kTable4) {
    if (controller == p.controller) return &p;
  }
  return nullptr;
}

// A controller with a gain set, on the asset's nominal model (+50 % inertia, as the scenarios).
std::unique_ptr<control::Controller> GainSource(const std::string& name,
                                                const std::string& gain_set) {
  const ArmModel model = ScaleInertia(LoadUrdf(sim::DefaultUrdf()), 1.5);
  return control::MakeController(name, model, gain_set);
}

std::string GainList(const std::string& name, const std::string& gain_set) {
  auto c = GainSource(name, gain_set);
  std::string out;
  for (const auto& p : c->Params()) {
    out += (out.empty() ? "" : ", ") + p.name + " = " + Fmt(*p.value);
  }
  return out;
}

// The value of one gain of a controller's gain set, by name.
double GainValue(const std::string& name, const std::string& gain_set, const std::string& gain) {
  auto c = GainSource(name, gain_set);
  for (const auto& p : c->Params()) {
    if (p.name == gain) return *p.value;
  }
  throw std::runtime_error(name + " has no gain '" + gain + "'");
}

int Reproduce(const ReproduceOptions& o) {
  const std::string figs = o.out + "/reproduction";
  fs::create_directories(figs);
  const std::string scenario_path =
      o.scenario.empty() ? std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json"
                         : o.scenario;
  const sim::Scenario scenario = sim::LoadScenario(scenario_path);

  // ---- Table 1.
  ArmModel model = LoadUrdf(scenario.urdf);
  model.gravity = R7Mapping::Fitted().Gravity();
  control::SpiralParams sp;
  sp.duration = scenario.duration_s;
  const control::SpiralPath path(sp);
  const sim::Reference ref = sim::BuildReference(scenario, model);
  const double dt = 1.0 / scenario.rates.control_hz;
  std::vector<IkRow> ik;
  for (auto type : {control::IkSolverType::kIgdik, control::IkSolverType::kGradNorm,
                    control::IkSolverType::kDls}) {
    std::cout << "Table 1: " << control::ToString(type) << " along the spiral ..." << std::endl;
    ik.push_back(IkAlongSpiral(model, path, dt, ref.q[0], type, o.ik_iterations));
  }
  std::vector<ColdRow> cold;
  for (auto type : {control::IkSolverType::kIgdik, control::IkSolverType::kDls}) {
    std::cout << "IK cold: " << control::ToString(type) << " on 100 random poses ..." << std::endl;
    cold.push_back(IkCold(model, type, 100, 7));
  }
  {
    sim::PlotPanel p;
    p.title = "IK position error |p_target - FK(q)| along the spiral (warm-started)";
    p.x_label = "time (s)";
    p.y_label = "error (m)";
    p.log_y = true;
    for (const auto& r : ik) {
      sim::PlotSeries s{r.solver, r.t, r.err, false};
      for (double& v : s.y) v = std::max(v, 1e-17);
      p.series.push_back(std::move(s));
    }
    sim::WriteSvg(figs + "/table1_ik_error.svg", "Table 1: IK along the paper's spiral", {p});
  }

  // ---- Table 4.
  std::cout << "Table 4: every controller on " << scenario_path << " ..." << std::endl;
  const auto rows = sim::RunCompare(scenario_path, {}, {}, figs + "/runs", false, false);
  // The two structures of rbf_ndo and its learning switches, each its own run.
  struct Variant {
    const char* label;
    const char* what;
    std::vector<std::string> sets;
  };
  const std::vector<Variant> variants = {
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
  std::vector<sim::CompareRow> vrows;
  for (const Variant& v : variants) {
    std::cout << "Table 4 variant: " << v.label << " ..." << std::endl;
    sim::Session session(sim::LoadScenario(scenario_path, v.sets));
    session.RunToEnd();
    sim::CompareRow r;
    r.label = v.label;
    r.controller = v.what;
    r.metrics = session.metrics();
    r.status = r.metrics.diverged ? r.metrics.message : "finished";
    vrows.push_back(std::move(r));
  }
  // Learning over time and over a second pass, on the default (prior 0, cold).
  sim::Learning pass1, pass2;
  sim::Metrics pass1_m, pass2_m;
  {
    sim::Session session(scenario);
    session.RunToEnd();
    pass1 = session.learning();
    pass1_m = session.metrics();
    const std::string tmp = figs + "/learning_run";
    sim::WriteRunOutputs(session, tmp, false, true);
    fs::rename(tmp + "/learning.svg", figs + "/rbf_ndo_learning.svg");
    fs::remove_all(tmp);
    session.StartNextPass();
    session.RunToEnd();
    pass2 = session.learning();
    pass2_m = session.metrics();
    sim::WriteRunOutputs(session, tmp, false, true);
    fs::rename(tmp + "/learning.svg", figs + "/rbf_ndo_learning_pass2.svg");
    fs::remove_all(tmp);
  }
  sim::WriteCompareOutputs(rows, "Controllers on " + scenario.name, figs);
  {
    // The plots of the proposed controller's run, next to the report (the same deterministic
    // run as its row of the table).
    sim::Session session(scenario);
    session.RunToEnd();
    const std::string tmp = figs + "/rbf_ndo_run";
    sim::WriteRunOutputs(session, tmp, false, true);
    for (const char* f :
         {"tracking.svg", "errors.svg", "disturbance.svg", "torques.svg", "sliding.svg"}) {
      fs::rename(tmp + "/" + f, figs + "/rbf_ndo_" + f);
    }
    fs::remove_all(tmp);
  }

  // ---- The report.
  std::ostringstream md;
  md << "# Reproducing the paper's Tables 1 and 4\n\n"
     << "Generated by `armlab reproduce --out docs` from `"
     << fs::path(scenario_path).filename().string()
     << "` (every number below was measured by that command; rerun it to refresh them). "
     << "The raw per-run data is under `reproduction/runs/`.\n\n"
     << "Setup (the paper's simulation, `assets/scenarios/paper_spiral.json`): the spiral "
     << "x = 0.02 cos(pi t) + 0.1, y = 0.02 sin(pi t) + 0.1, z = 0.05 t + 0.1 m at the fixed "
     << "orientation roll 45, pitch 60, yaw 30 deg (Z-Y-X), " << scenario.duration_s
     << " s, control at " << scenario.rates.control_hz << " Hz, Bullet plant ("
     << (scenario.rates.integrator.empty() ? "default" : scenario.rates.integrator)
     << " integrator, " << scenario.rates.substeps << " substep(s)) on the true model, friction "
     << "2 sign(qd) + 0.8 qd and tau_d = 0.8 sin(t) on every joint, a 10 N end-effector step "
     << "from t = 2 s along gravity (the paper gives no direction: a 1 kg payload), controllers "
     << "on the nominal model with every mass and inertia +50 %, gravity derived from the real "
     << "robot (engine/r7_mapping.h). Like the paper, the run ignores joint limits: the "
     << "IK'd spiral leaves the real robot's limits (carried over to the asset) by up to "
     << Fmt(ref.outside_limits_rad) << " rad; the plant's limits are off.\n\n";

  md << "## Table 1: inverse kinematics along the spiral\n\n"
     << "Every solver walks the " << ik[0].samples << " samples of the spiral at "
     << scenario.rates.control_hz << " Hz, each seeded with its previous solution (the first "
     << "with the same DLS solution), and is scored by the true position error of the q it "
     << "returns (FK). Tolerances 1e-10 m and 1e-9 rad; IGDIK and gradient normalization "
     << "stop after " << o.ik_iterations << " iterations per sample, DLS after 100. Times are "
     << "wall-clock microseconds per sample on this machine (shared, so indicative).\n\n"
     << "| solver | RMS x (m) | RMS y (m) | RMS z (m) | paper x | paper y | paper z | max "
        "error (m) | RMS rotation (rad) | converged | iterations / sample | us / sample |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : ik) {
    std::string px = "-", py = "-", pz = "-";
    if (r.solver == "igdik") px = "5.18e-10", py = "2.54e-10", pz = "3.38e-10";
    if (r.solver == "gradnorm") px = "3.65e-08", py = "1.84e-08", pz = "2.38e-08";
    char conv[32];
    std::snprintf(conv, sizeof conv, "%.1f %%", r.converged_pct);
    md << "| " << r.solver << " | " << Fmt(r.rms.x()) << " | " << Fmt(r.rms.y()) << " | "
       << Fmt(r.rms.z()) << " | " << px << " | " << py << " | " << pz << " | " << Fmt(r.max_pos)
       << " | " << Fmt(r.rms_rot) << " | " << conv << " | " << Fmt(r.mean_iter) << " | "
       << Fmt(r.us_per_sample) << " |\n";
  }
  const IkRow& ig = ik[0];
  const IkRow& gn = ik[1];
  const IkRow& dls = ik[2];
  const bool ig_ok = ig.rms.maxCoeff() <= 5e-10;
  md << "\n![IK error along the spiral](reproduction/table1_ik_error.svg)\n\n"
     << "What this shows: IGDIK " << (ig_ok ? "reaches" : "does not reach")
     << " the paper's Table 1 level (<= 5e-10 m RMS per axis; measured worst axis "
     << Fmt(ig.rms.maxCoeff()) << " m) with " << Fmt(ig.mean_iter)
     << " iterations per sample on average. Gradient normalization ends at "
     << Fmt(gn.rms.maxCoeff()) << " m (worst axis) after " << Fmt(gn.mean_iter)
     << " iterations per sample: its fixed step a = " << Fmt(control::IkOptions().gradnorm_a)
     << " rad bounds how close it gets, "
     << (gn.rms.maxCoeff() > 3.65e-8 ? "worse than" : "comparable to or better than")
     << " the paper's 2-4e-8 m. Damped least squares reaches " << Fmt(dls.rms.maxCoeff())
     << " m in " << Fmt(dls.mean_iter) << " iterations (" << Fmt(dls.us_per_sample)
     << " us) per sample, which is why the runner uses it to build q_d(t).\n\n"
     << "IGDIK is the paper's method *warm, along a path* (each sample seeded with the previous "
        "solution), where it converges on every sample above. Cold, it is not a general "
        "solver: on 100 random reachable poses (FK of uniform joint vectors within the limits, "
        "seed 7; what `armlab ik --random 100 --seed 7 --solver S` runs), each from q = 0 with "
        "30 random restarts, 5000 iterations per attempt (DLS 100), to 1e-9 m / 1e-8 rad,";
  for (const auto& c : cold) {
    md << " " << c.solver << " converges on " << c.solved << " of " << c.total
       << " (median final position error " << Fmt(c.median_pos) << " m);";
  }
  if (cold.size() == 2 && cold[0].solved < cold[1].solved) {
    md << " A plausible reason: IGDIK's step a / sqrt(r) with the Eq. 12 running sum r (which only "
          "grows, so the "
          "step shrinks) suit small corrections from a nearby seed, not a long way from q = 0;";
  }
  md << " `armlab ik --solver igdik` reports this status as it is (no hidden fallback; "
        "`--solver dls` with its restarts is the cold solver).\n\n";

  md << "## Table 4: Eq. 54 per axis, every controller in the same run\n\n"
     << "Eq. 54 defines E = sum(e_i^2) / n, a mean square (m^2), while Table 4 labels its "
     << "numbers in m and the text calls them RMSE. Both readings are reported: the MSE "
     << "(m^2) against the paper's numbers taken as m^2, and the RMS (m) against the same "
     << "numbers taken as m (the strict reading). e = p_d - p is the tip position error with "
     << "p = FK(q) of the simulated (true) joint angles, sampled every control tick.\n\n"
     << "| controller | gains | status | MSE x (m^2) | MSE y (m^2) | MSE z (m^2) | paper x | "
        "paper y | paper z | RMS x (m) | RMS y (m) | RMS z (m) | peak torque (N m) | chatter "
        "(N m/tick) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const sim::Metrics& m = r.metrics;
    const PaperRow* p = r.gain_set == "default" ? PaperFor(r.controller) : nullptr;
    md << "| " << r.controller << " | " << r.gain_set << " | " << r.status << " | "
       << Fmt(m.mse_m2.x()) << " | " << Fmt(m.mse_m2.y()) << " | " << Fmt(m.mse_m2.z()) << " | "
       << (p ? Fmt(p->x) : "-") << " | " << (p ? Fmt(p->y) : "-") << " | " << (p ? Fmt(p->z) : "-")
       << " | " << Fmt(m.rms_m.x()) << " | " << Fmt(m.rms_m.y()) << " | " << Fmt(m.rms_m.z())
       << " | " << Fmt(m.peak_torque_max_Nm) << " | " << Fmt(m.chatter_Nm) << " |\n";
  }
  md << "\n(FA-SMC is plotted in the paper's Figs. 21-22 but not in Table 4; `ctc` is computed "
        "torque on the exact model without any disturbance compensation. The `paper` row is "
        "the proposed controller with the paper's literal gains; metrics of a diverged run "
        "cover the ticks before the divergence.)\n\n"
     << "![Tip errors of every controller](reproduction/errors_overlay.svg)\n\n";

  // Data-driven reading of the table.
  const sim::CompareRow* prop = nullptr;
  const sim::CompareRow* paper_gains = nullptr;
  for (const auto& r : rows) {
    if (r.controller == "rbf_ndo" && r.gain_set == "default") prop = &r;
    if (r.controller == "rbf_ndo" && r.gain_set == "paper") paper_gains = &r;
  }
  md << "### The two structures of rbf_ndo\n\n"
     << "`prior = 0` (the default) is the paper's structure: f_hat comes from the networks "
        "alone (Eqs. 33-36), learning online from zero weights. `prior = 1` is the project's "
        "variant: f_hat = the nominal model's f + networks that learn the residual. `learn = 0` "
        "freezes the weights at their initial values; `init = 1` fits them offline (least "
        "squares over the reference's samples) to the nominal M, C, G before the run. Each row "
        "is its own run of `armlab run --scenario assets/scenarios/paper_spiral.json` with the "
        "`--set` shown.\n\n"
     << "| variant | what | --set | status | MSE x (m^2) | MSE y (m^2) | MSE z (m^2) | RMS x (m) "
        "| RMS y (m) | RMS z (m) | summed MSE (m^2) | chatter (N m/tick) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (size_t i = 0; i < vrows.size(); ++i) {
    const sim::Metrics& m = vrows[i].metrics;
    std::string set;
    for (const auto& x : variants[i].sets) set += (set.empty() ? "" : " ") + x;
    for (char& c : set) {
      if (c == '"') c = '\'';
    }
    md << "| " << vrows[i].label << " | " << vrows[i].controller << " | "
       << (set.empty() ? "-" : "`" + set + "`") << " | " << vrows[i].status << " | "
       << Fmt(m.mse_m2.x()) << " | " << Fmt(m.mse_m2.y()) << " | " << Fmt(m.mse_m2.z()) << " | "
       << Fmt(m.rms_m.x()) << " | " << Fmt(m.rms_m.y()) << " | " << Fmt(m.rms_m.z()) << " | "
       << Fmt(m.mse_m2.sum()) << " | " << Fmt(m.chatter_Nm) << " |\n";
  }
  {
    const sim::Metrics& cold_m = vrows[0].metrics;
    const sim::Metrics& frozen_m = vrows[1].metrics;
    const Eigen::Vector3d paper(5.01e-5, 4.45e-5, 1.39e-5);
    md << "\n- The model-free controller (prior 0, cold) "
       << ((cold_m.rms_m.array() <= paper.array()).all() ? "meets" : "does not meet")
       << " Table 4 in the strict reading (RMS in m), and learning is what does it: with the "
          "weights frozen the summed MSE is "
       << Fmt(frozen_m.mse_m2.sum() / cold_m.mse_m2.sum()) << " times larger.\n"
       << "- The warm start (init = fit) tracks "
       << Fmt(cold_m.mse_m2.sum() / vrows[2].metrics.mse_m2.sum())
       << " times better than the cold start in summed MSE, but its networks hold the model "
          "before the run starts, so it does not show online learning; it is a variant, not the "
          "default.\n"
       << "- The project's variant (prior 1) and SMC + NDO both start from the nominal model; "
          "prior 1 / smc_ndo summed MSE = "
       << Fmt(vrows[4].metrics.mse_m2.sum() / vrows[5].metrics.mse_m2.sum()) << ".\n\n";
  }
  auto learning_row = [&](const char* name, const sim::Learning& l, const sim::Metrics& m) {
    md << "| " << name;
    for (double t : {1.0, 2.0, 4.0, 8.0}) {
      const sim::LearningWindow* w = l.At(t);
      md << " | " << (w ? Fmt(w->f_err_nominal) : "-");
    }
    for (double t : {1.0, 8.0}) {
      const sim::LearningWindow* w = l.At(t);
      md << " | " << (w ? Fmt(w->f_err) : "-");
    }
    md << " |";
    for (double t : {1.0, 2.0, 4.0, 8.0}) {
      const sim::LearningWindow* w = l.At(t);
      md << (t > 1.0 ? " / " : " ")
         << (w && w->path_err_nominal >= 0 ? Fmt(w->path_err_nominal) : "-");
    }
    const sim::LearningWindow* w8 = l.At(8.0);
    md << " | " << (w8 ? Fmt(w8->m_err) + " / " + Fmt(w8->c_err) + " / " + Fmt(w8->g_err) : "-")
       << " | "
       << (w8 ? Fmt(w8->w_M) + " / " + Fmt(w8->w_C) + " / " + Fmt(w8->w_G) + " / " + Fmt(w8->w_F)
              : "-")
       << " | " << Fmt(m.rms_m.x()) << " / " << Fmt(m.rms_m.y()) << " / " << Fmt(m.rms_m.z())
       << " |\n";
  };
  md << "### What the networks learn (prior 0, cold)\n\n"
     << "metrics.json of every rbf_ndo run has a `learning` block: per 1 s window the RMS of "
        "||f_hat - f_nominal|| (f_nominal = M_n xi_1 + C_n xi_2 + G_n of the controller's nominal "
        "model), of ||f_hat - f|| (f of the true model with the plant's friction), of "
        "||M_hat - M_n||_F, ||C_hat - C_n||_F, ||G_hat - G_n||, and the weight norms; "
        "`armlab run --passes 2` runs the task a second time with the learned weights (gain "
        "carry = 1). Below: the window ending at 1, 2, 4 and 8 s. The path-wide column "
        "evaluates the networks as they are at 1, 2, 4 and 8 s on 100 samples of the whole "
        "reference path (`path_f_hat_error_nominal_Nm`): what they hold everywhere, not only "
        "where the arm is.\n\n"
     << "| pass | f_hat - f_nominal, 1 s (N m) | 2 s | 4 s | 8 s | f_hat - f (true), 1 s | 8 s | "
        "path-wide f_hat - f_nominal at 1 / 2 / 4 / 8 s | "
        "M / C / G error at 8 s | ||W|| M / C / G / F at 8 s | RMS x / y / z (m) |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  learning_row("first (cold)", pass1, pass1_m);
  learning_row("second (carried over)", pass2, pass2_m);
  {
    const sim::LearningWindow *a = pass1.At(1.0), *a2 = pass1.At(2.0), *b = pass1.At(4.0),
                              *c = pass1.At(8.0);
    if (a && a2 && b && c) {
      const bool monotone = a2->f_err_nominal < a->f_err_nominal &&
                            b->f_err_nominal < a2->f_err_nominal &&
                            c->f_err_nominal < b->f_err_nominal;
      md << "\nReading: the error of f_hat against the nominal model's f is "
         << Fmt(a->f_err_nominal) << " N m in the first second, " << Fmt(a2->f_err_nominal)
         << " at 2 s, " << Fmt(b->f_err_nominal) << " at 4 s and " << Fmt(c->f_err_nominal)
         << " at 8 s: "
         << (monotone ? "it falls at every checked time"
                      : "it does not fall at every checked time (the window error follows how "
                        "fast f_nominal changes in the window, and in the last second the arm "
                        "stretches out fastest and the shoulder's gravity torque grows fastest; "
                        "control/README.md gives the measurements)")
         << ". The target is the *nominal* model's f because the observer runs on that model: "
            "it takes the difference between the nominal and the true plant and the friction, "
            "so against the true f (with friction) the error stays near the friction's size "
            "("
         << Fmt(a->f_err) << " -> " << Fmt(c->f_err)
         << " N m). M_hat, C_hat and G_hat "
            "separately do not converge to M_n, C_n, G_n (errors at 8 s above): one trajectory "
            "does not excite every entry, so only their combination f_hat is learned (the usual "
            "result of adaptive control without persistent excitation). In the second pass "
            "the weights carry over: RMS x "
         << Fmt(pass1_m.rms_m.x()) << " -> " << Fmt(pass2_m.rms_m.x()) << " m, y "
         << Fmt(pass1_m.rms_m.y()) << " -> " << Fmt(pass2_m.rms_m.y()) << ", z "
         << Fmt(pass1_m.rms_m.z()) << " -> " << Fmt(pass2_m.rms_m.z()) << ".\n\n";
      if (a->path_err_nominal >= 0 && b->path_err_nominal >= 0 && c->path_err_nominal >= 0) {
        md << "Path-wide, the networks' error falls from " << Fmt(a->path_err_nominal)
           << " N m at 1 s to " << Fmt(b->path_err_nominal) << " N m at 4 s and is "
           << Fmt(c->path_err_nominal) << " N m at 8 s, against the " << Fmt(a->f_err_nominal)
           << " .. " << Fmt(b->f_err_nominal)
           << " N m where the arm is. The networks learn a model that follows the arm: accurate "
              "at the state being visited, less so away from it. The centres are spaced evenly "
              "in time along the reference and the widths are 2 spacings, so neighbouring "
              "Gaussians overlap heavily (the 11 phi of the M / G layer sum to 6.3-8.8 along "
              "the path) and an update where the arm is moves the estimate everywhere; the "
              "spiral rises, so no part of the path is visited twice in one pass. Narrower "
              "Gaussians (width_spacing 0.5 to 1) with "
              "20 to 50 nodes (`--set gains.width_spacing=1 --set gains.nodes=30`) made the "
              "path-wide error fall more steadily but tracked worse in x on the first pass (each "
              "node is active for a shorter time); the "
              "default keeps the tracking."
           << (c->path_err_nominal > b->path_err_nominal
                   ? " So the path-wide error does not fall over the whole run: it falls up to "
                     "4 s and rises again by 8 s."
                   : "")
           << "\n\n";
      }
    }
  }
  md << "![learning, first pass](reproduction/rbf_ndo_learning.svg)\n\n"
     << "![learning, second pass](reproduction/rbf_ndo_learning_pass2.svg)\n\n";

  md << "### What the numbers say\n\n";
  if (prop && !prop->metrics.diverged) {
    const sim::Metrics& m = prop->metrics;
    const Eigen::Vector3d paper(5.01e-5, 4.45e-5, 1.39e-5);
    const bool m2 = (m.mse_m2.array() <= paper.array()).all();
    const bool strict = (m.rms_m.array() <= paper.array()).all();
    md << "- The proposed controller (RBF + NDO, project gains) "
       << (m2 ? "meets" : "does not meet") << " the paper's Table 4 read as m^2 on every axis "
       << "(MSE " << Fmt(m.mse_m2.x()) << " / " << Fmt(m.mse_m2.y()) << " / " << Fmt(m.mse_m2.z())
       << " m^2 against 5.01e-5 / 4.45e-5 / 1.39e-5), and "
       << (strict ? "also meets" : "does not meet") << " the strict reading (RMS "
       << Fmt(m.rms_m.x()) << " / " << Fmt(m.rms_m.y()) << " / " << Fmt(m.rms_m.z())
       << " m against the same numbers in m).\n";
    const sim::CompareRow* best = nullptr;
    for (const auto& r : rows) {
      if (&r == prop || r.metrics.diverged || r.gain_set != "default") continue;
      if (!best || r.metrics.mse_m2.sum() < best->metrics.mse_m2.sum()) best = &r;
    }
    for (const auto& r : rows) {
      if (r.controller != "smc_ndo" || r.gain_set != "default" || r.metrics.diverged) continue;
      const double rel = std::abs(m.mse_m2.sum() - r.metrics.mse_m2.sum()) / r.metrics.mse_m2.sum();
      if (rel < 0.01) {
        md << "- RBF + NDO and SMC + NDO (the same sliding surface and observer on the nominal "
           << "model, without the network) differ by " << Fmt(100.0 * rel)
           << " % in summed MSE: on this scenario the observer and the robust term do the work "
           << "and the network's correction is small.\n";
      }
    }
    if (best) {
      const double ratio = m.mse_m2.sum() / best->metrics.mse_m2.sum();
      md << "- The best baseline by the summed MSE is `" << best->controller << "` ("
         << Fmt(best->metrics.mse_m2.sum()) << " m^2 against " << Fmt(m.mse_m2.sum())
         << " m^2 for the proposed controller, ratio " << Fmt(ratio) << "): the proposed "
         << "controller is " << (ratio <= 1.0 ? "at least as accurate as" : "less accurate than")
         << " the best baseline here.\n";
    }
  } else if (prop) {
    md << "- The proposed controller with the project gains " << prop->status << ".\n";
  }
  if (paper_gains) {
    md << "- With the paper's literal gains the proposed controller "
       << (paper_gains->metrics.diverged
               ? paper_gains->status
               : std::string("finishes, MSE ") + Fmt(paper_gains->metrics.mse_m2.x()) + " / " +
                     Fmt(paper_gains->metrics.mse_m2.y()) + " / " +
                     Fmt(paper_gains->metrics.mse_m2.z()) + " m^2")
       << ".\n";
  }
  for (const auto& r : rows) {
    const PaperRow* p = r.gain_set == "default" ? PaperFor(r.controller) : nullptr;
    if (!p || r.metrics.diverged) continue;
    md << "- `" << r.controller << "`: measured / paper MSE = " << Fmt(r.metrics.mse_m2.x() / p->x)
       << " / " << Fmt(r.metrics.mse_m2.y() / p->y) << " / " << Fmt(r.metrics.mse_m2.z() / p->z)
       << " (x / y / z).\n";
  }
  md << "\n### Why our numbers differ from the paper's\n\n"
     << "- The paper's plant is a MATLAB/Simulink model (variable-step, continuous-time gains); "
        "ours is a Bullet btMultiBody at a fixed 1 ms step with controllers updated at 1 kHz. "
     << (paper_gains && paper_gains->metrics.diverged
             ? "The paper's literal gains (F = 100, sign(r) with eps_N + b_d = 2.1 N m on a wrist "
               "of ~1e-4 kg m^2) are not stable at a fixed 1 kHz rate here: see the `paper` row.\n"
             : "The paper's literal gains are reported in the `paper` row as they are.\n")
     << "- Table 3 gives one mass, one scalar inertia and one length per link; the centres of "
        "mass and inertia tensors of assets/r7f_arm.urdf are the project's choice "
        "(scripts/gen_r7f_urdf.py), so the arm we simulate is not the paper's exact arm.\n"
     << "- Gravity in the D-H base frame is derived from the real robot (the naive -z0 "
        "reading would leave joint 1 without gravity); the 10 N step direction (along "
        "gravity), the friction model at qd = 0 (stick-slip) and the controller gains the "
        "paper does not give (K_v, the e-modification, the input scaling) are our choices.\n"
     << "- The paper's own Table 4 has SMC(sign) beating the proposed method on x and y, and "
        "its conclusion quotes 1.71e-5 for 1.71e-4 (paper-notes.md).\n\n";

  // ---- Figs. 8-10: the paper's sweeps, on the proposed controller with the project gains.
  struct Sweep {
    const char* figure;
    const char* what;
    const char* param;
    std::vector<double> values;
    double shift;  // value passed = listed value - shift
  };
  const Sweep sweeps[] = {{"Fig. 8",
                           "robust gain eps_N + b_d (eps_N = value - b_d, b_d = 0.1)",
                           "eps_n",
                           {0.5, 1.5, 2.1, 3.0},
                           0.1},
                          {"Fig. 9", "hidden nodes per network", "nodes", {3, 5, 8, 11, 14}, 0.0},
                          {"Fig. 10", "NDO gain c", "ndo_c", {10, 20, 60, 100, 120}, 0.0}};
  md << "## Figs. 8-10: the paper's sweeps\n\n"
     << "rbf_ndo with its default gains (prior 0: the paper's model-free structure, learning "
        "from zero weights) on the same scenario, one parameter changed at a time (what "
        "`armlab sweep --param gains.NAME=...` runs). With the project's inertia scaling "
        "(inertia_scale = 1) the robust gain is in rad/s^2 per unit of the nominal diagonal "
        "inertia, not in N m as in the paper. The paper's claims: a larger robust gain cuts the "
        "error (and raises chattering), more nodes track better, a larger c observes faster.\n\n";
  for (const Sweep& sw : sweeps) {
    std::cout << sw.figure << ": sweep of " << sw.param << " ..." << std::endl;
    md << "**" << sw.figure << "**, " << sw.what << " (`" << sw.param << "`):\n\n"
       << "| value | status | MSE x (m^2) | MSE y (m^2) | MSE z (m^2) | RMS x (m) | RMS y (m) | "
          "RMS z (m) | peak torque (N m) | chatter (N m/tick) |\n"
       << "|---|---|---|---|---|---|---|---|---|---|\n";
    std::vector<double> sums, chatter;
    for (double v : sw.values) {
      char set[64];
      std::snprintf(set, sizeof set, "gains.%s=%.10g", sw.param, v - sw.shift);
      sim::Session session(sim::LoadScenario(scenario_path, {set}));
      session.RunToEnd();
      const sim::Metrics& m = session.metrics();
      md << "| " << Fmt(v) << " | " << (m.diverged ? m.message : "finished") << " | "
         << Fmt(m.mse_m2.x()) << " | " << Fmt(m.mse_m2.y()) << " | " << Fmt(m.mse_m2.z()) << " | "
         << Fmt(m.rms_m.x()) << " | " << Fmt(m.rms_m.y()) << " | " << Fmt(m.rms_m.z()) << " | "
         << Fmt(m.peak_torque_max_Nm) << " | " << Fmt(m.chatter_Nm) << " |\n";
      sums.push_back(m.diverged ? INFINITY : m.mse_m2.sum());
      chatter.push_back(m.chatter_Nm);
    }
    const auto best = std::min_element(sums.begin(), sums.end()) - sums.begin();
    const auto worst = std::max_element(sums.begin(), sums.end()) - sums.begin();
    bool falling = true, rising = true;
    for (size_t i = 1; i < sums.size(); ++i) {
      falling = falling && sums[i] <= sums[i - 1];
      rising = rising && sums[i] >= sums[i - 1];
    }
    md << "\nMeasured trend: summed MSE "
       << (falling  ? "falls with every step up"
           : rising ? "rises with every step up"
                    : "is not monotone")
       << "; best " << Fmt(sw.values[best]) << " (" << Fmt(sums[best]) << " m^2), worst "
       << Fmt(sw.values[worst]) << " (" << Fmt(sums[worst])
       << " m^2), worst / best = " << Fmt(sums[worst] / sums[best]) << "; chatter "
       << Fmt(chatter.front()) << " -> " << Fmt(chatter.back())
       << " N m/tick from the first value to the last.\n\n";
    if (std::string(sw.param) == "nodes") {
      md << "Why: the centres are k samples of the reference spaced evenly in time and the widths "
            "follow their spacing, so k sets the resolution along the path of what the networks "
            "can hold. Few nodes give wide Gaussians that average f over seconds of the spiral "
            "(the online law then acts mostly like an integral of r); more nodes resolve the "
            "gravity and inertia terms as the arm moves, so f_hat is closer to f at every "
            "instant. "
         << (sums[worst] >= 1.2 * sums[best] ? "The sweep is not flat (worst / best >= 1.2). "
                                             : "The sweep is nearly flat. ")
         << (falling ? "More nodes track better, as the paper's Fig. 9 claims.\n\n"
                     : "The trend is not the paper's monotone one: ");
      if (!falling) {
        md << "the error falls from " << Fmt(sw.values.front()) << " nodes to the best ("
           << Fmt(sw.values[best]) << "), and " << Fmt(sw.values.back()) << " nodes are "
           << Fmt(100.0 * (sums.back() / sums[best] - 1.0))
           << " % worse than the best. The suspected cause: with the width tied to the spacing, "
              "more "
              "nodes are also narrower, so each is active for a shorter part of the path and "
              "learns from fewer ticks in one pass. ";
        // Test that cause: the same node counts with every Gaussian as wide as the default
        // design's (width_spacing scaled by (k - 1) / (k_default - 1), so the absolute width
        // in scaled input units stays that of k_default nodes).
        const double k0 = GainValue("rbf_ndo", "default", "nodes");
        const double ws0 = GainValue("rbf_ndo", "default", "width_spacing");
        std::vector<double> fixed;
        for (double v : sw.values) {
          char set_k[64], set_w[64];
          std::snprintf(set_k, sizeof set_k, "gains.nodes=%.10g", v);
          std::snprintf(set_w, sizeof set_w, "gains.width_spacing=%.10g", ws0 * (v - 1) / (k0 - 1));
          sim::Session session(sim::LoadScenario(scenario_path, {set_k, set_w}));
          session.RunToEnd();
          const sim::Metrics& m = session.metrics();
          fixed.push_back(m.diverged ? INFINITY : m.mse_m2.sum());
        }
        bool fixed_falling = true;
        for (size_t i = 1; i < fixed.size(); ++i) {
          fixed_falling = fixed_falling && fixed[i] <= fixed[i - 1];
        }
        md << "Measured with the width held at that of " << Fmt(k0)
           << " nodes (width_spacing = " << Fmt(ws0) << " (k - 1) / " << Fmt(k0 - 1)
           << "), the summed MSE for";
        for (double v : sw.values) md << " " << Fmt(v);
        md << " nodes is";
        for (double f : fixed) md << " " << Fmt(f);
        md << " m^2: "
           << (fixed_falling ? "it falls with every step up, so at a fixed width more nodes do "
                               "track better, as the paper claims, and the rise at the end of "
                               "the sweep above comes from the narrowing."
                             : "not monotone either, so the narrowing is not the whole cause.")
           << "\n\n";
      }
    } else if (std::string(sw.param) == "ndo_c") {
      md << "Why: L = c M^-1 makes the observer's pole c / M_ii per joint; with the exact "
            "discretization every c is stable, and a larger c observes faster. "
         << (falling ? "The error falls with c, as the paper's Fig. 10 claims.\n\n"
                     : "The error does not fall monotonically with c, unlike Fig. 10's claim.\n\n");
    } else {
      md << "Why: with the boundary layer sat(r / phi) the robust term is a gain (eps_N + b_d) / "
            "phi on r inside the layer: a larger robust gain stiffens the loop. "
         << (falling ? "The error falls with it, as Fig. 8 claims"
                     : "The error does not fall monotonically with it, unlike Fig. 8's claim")
         << (chatter.back() > chatter.front() ? ", and the chatter grows.\n\n"
                                              : ", and the chatter does not grow.\n\n");
    }
  }

  md << "### Gains used\n\n"
     << "- `rbf_ndo` default: " << GainList("rbf_ndo", "default") << "\n"
     << "- `rbf_ndo` paper: " << GainList("rbf_ndo", "paper") << "\n"
     << "- The network design (the paper gives 11 nodes, c = -1:0.2:1 and b = 20 only): each "
        "input scaled to [-1, 1] over the range the reference visits (scaling = 1), node j "
        "centred at the reference's state at t_j = j T / (k - 1) (centres = 1; centres = 0 is "
        "the paper's diagonal c_j 1), width 2x the mean spacing of neighbouring centres "
        "(width_spacing = 2; wider Gaussians overlap more and raise the learning loop's "
        "gain F ||phi||^2), learning rates per network: F_G = 20000 and F_F = 300 "
        "(regressor 1; gravity is the largest term), F_C = 200 (regressor xi_2 ~ q_dot_d), F_M = "
        "20 (regressor xi_1, which carries Lambda e_dot), the M and C "
        "columns weighted by M_n,jj / max M_n,kk, e-modification k_M = 3, k_C = k_G = k_F = "
        "0.001 on |w . r| (r weighted by the same M_n,jj / max M_n,kk, as the gradient sees "
        "it; unweighted, the light wrist's friction limit cycle set every network's "
        "leakage).\n\n"
     << "### Plots of the proposed controller's run\n\n"
     << "![tracking](reproduction/rbf_ndo_tracking.svg)\n\n"
     << "![errors](reproduction/rbf_ndo_errors.svg)\n\n"
     << "![disturbance estimate](reproduction/rbf_ndo_disturbance.svg)\n\n"
     << "![torques](reproduction/rbf_ndo_torques.svg)\n\n"
     << "![sliding variable and weights](reproduction/rbf_ndo_sliding.svg)\n";

  const std::string doc = o.out + "/paper-reproduction.md";
  std::ofstream f(doc);
  f << md.str();
  if (!f) throw std::runtime_error("cannot write " + doc);
  std::cout << "wrote " << doc << " and " << figs << "/*.svg\n";
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<ReproduceOptions>();
  auto* sub = root.add_subcommand(
      "reproduce", "Regenerate the paper reproduction report (Tables 1 and 4) with its plots");
  sub->add_option("--out", o->out, "output directory (docs rewrites docs/paper-reproduction.md)")
      ->required();
  sub->add_option("--scenario", o->scenario,
                  "scenario (default assets/scenarios/paper_spiral.json)");
  sub->add_option("--ik-iterations", o->ik_iterations,
                  "iteration cap per sample of IGDIK and gradient normalization")
      ->default_val(2000)
      ->check(CLI::Range(1, 1000000));
  sub->callback([o] { SetExitCode(Reproduce(*o)); });
});

}  // namespace
}  // namespace armlab::app
