// `armlab reproduce --out DIR`: regenerates the paper reproduction report DIR/paper-reproduction.md
// (with its figures under DIR/reproduction/): Table 1 (IK along the spiral: IGDIK, gradient
// normalization, DLS) and Table 4 (Eq. 54 per axis for every controller, both readings of the
// unit) beside the paper's numbers. `armlab reproduce --out docs` rewrites the committed report.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "app/command.h"
#include "control/ik.h"
#include "control/trajectory.h"
#include "engine/model/dynamics.h"
#include "engine/model/r7_mapping.h"
#include "engine/sim/compare.h"
#include "engine/sim/report.h"
#include "engine/sim/svg_plot.h"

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

std::string GainList(const std::string& name, const std::string& gain_set) {
  const ArmModel model = ScaleInertia(LoadUrdf(sim::DefaultUrdf()), 1.5);
  auto c = control::MakeController(name, model, gain_set);
  std::string out;
  for (const auto& p : c->Params()) {
    out += (out.empty() ? "" : ", ") + p.name + " = " + Fmt(*p.value);
  }
  return out;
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
     << " us) per sample, which is why the runner uses it to build q_d(t).\n\n";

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
                          {"Fig. 9", "hidden nodes per network", "nodes", {5, 8, 11, 14}, 0.0},
                          {"Fig. 10", "NDO gain c", "ndo_c", {10, 20, 60, 100, 120}, 0.0}};
  md << "## Figs. 8-10: the paper's sweeps\n\n"
     << "The proposed controller with the project gains on the same scenario, one parameter "
        "changed at a time (what `armlab sweep --param gains.NAME=...` runs). With the "
        "project's inertia scaling (inertia_scale = 1) the robust gain is in rad/s^2 per unit "
        "of the nominal diagonal inertia, not in N m as in the paper.\n\n";
  for (const Sweep& sw : sweeps) {
    std::cout << sw.figure << ": sweep of " << sw.param << " ..." << std::endl;
    md << "**" << sw.figure << "**, " << sw.what << " (`" << sw.param << "`):\n\n"
       << "| value | status | MSE x (m^2) | MSE y (m^2) | MSE z (m^2) | RMS x (m) | RMS y (m) | "
          "RMS z (m) | peak torque (N m) | chatter (N m/tick) |\n"
       << "|---|---|---|---|---|---|---|---|---|---|\n";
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
    }
    md << "\n";
  }

  md << "### Gains used\n\n"
     << "- `rbf_ndo` default: " << GainList("rbf_ndo", "default") << "\n"
     << "- `rbf_ndo` paper: " << GainList("rbf_ndo", "paper") << "\n\n"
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
      ->default_val(2000);
  sub->callback([o] { SetExitCode(Reproduce(*o)); });
});

}  // namespace
}  // namespace armlab::app
