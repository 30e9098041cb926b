// Gain design and measurement tool for control/ (not a test): the paper scenario on the
// pure-Eigen plant of arm_sim.h, every controller, both gain sets; and Table 1 (IK along the
// spiral). Usage: control_design [table1|table4|all] [controller] [key=value ...]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "control/controller.h"
#include "control/ik.h"
#include "control/trajectory.h"
#include "engine/model/r7_mapping.h"
#include "engine/plant/bullet_plant.h"
#include "tests/common/arm_sim.h"

using namespace armlab;
using namespace armlab::control;

static ArmModel Truth() {
  ArmModel m = LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf");
  m.gravity = R7Mapping::Fitted().Gravity();
  return m;
}

static void Table1(const ArmModel& m) {
  SpiralPath path;
  for (auto [name, type] :
       {std::pair{"dls", IkSolverType::kDls}, std::pair{"igdik", IkSolverType::kIgdik},
        std::pair{"gradnorm", IkSolverType::kGradNorm}}) {
    IkOptions o;
    o.solver = type;
    o.respect_limits = false;  // the spiral lies outside the asset's (real robot's) limits
    o.max_iterations = type == IkSolverType::kDls ? 100 : 20000;
    IkSolver cold(m);
    CartesianState x;
    path.Evaluate(0, &x);
    IkOptions oc;
    oc.restarts = 30;
    oc.respect_limits = false;
    Eigen::VectorXd seed = cold.Solve(x.pose, (m.LowerLimits() + m.UpperLimits()) / 2, oc).q;
    IkSolver s(m);
    Eigen::Vector3d sq = Eigen::Vector3d::Zero();
    double rot = 0, iters = 0;
    const int N = 8001;
    const auto t0 = std::chrono::steady_clock::now();
    ArmData d(m);
    int fails = 0;
    for (int k = 0; k < N; ++k) {
      path.Evaluate(k * 1e-3, &x);
      const IkResult& r = s.Solve(x.pose, seed, o);
      seed = r.q;
      const Eigen::Vector3d e = x.pose.translation() - TipPose(m, d, r.q).translation();
      sq += e.cwiseAbs2();
      rot += r.rotation_error * r.rotation_error;
      iters += r.iterations;
      fails += !r.converged();
    }
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count() /
        N;
    sq = (sq / N).cwiseSqrt();
    std::printf(
        "%-9s rms x %.3e y %.3e z %.3e m, rot rms %.2e rad, iters %.1f, %.1f us/sample, "
        "%d not converged\n",
        name, sq.x(), sq.y(), sq.z(), std::sqrt(rot / N), iters / N, us, fails);
  }
}

static void Table4(const ArmModel& truth, const std::vector<std::string>& ctrls,
                   const std::string& gain_set, const std::vector<std::string>& sets) {
  SpiralPath path;
  CartesianState x0;
  path.Evaluate(0, &x0);
  IkSolver cold(truth);
  IkOptions oc;
  oc.restarts = 30;
  oc.respect_limits = false;
  const Eigen::VectorXd seed =
      cold.Solve(x0.pose, (truth.LowerLimits() + truth.UpperLimits()) / 2, oc).q;
  const JointTrajectory traj = SampleIk(truth, path, 1e-3, seed, oc);
  const ArmModel nominal = ScaleInertia(truth, 1.5);
  const ArmModel* model = &nominal;
  testing::SimOptions so;
  so.duration = path.Duration();
  for (const auto& name : ctrls) {
    auto c = MakeController(name, name == "ctc" ? truth : *model, gain_set);
    for (const auto& kv : sets) {
      const auto eq = kv.find('=');
      for (auto& p : c->Params())
        if (p.name == kv.substr(0, eq)) *p.value = std::atof(kv.c_str() + eq + 1);
    }
    testing::ArmSim sim(truth, so);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = sim.Run(*c, [&](double t, JointReference* ref) { traj.At(t, ref); });
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf(
        "%-9s %-7s %s mse %.3e %.3e %.3e m^2 | rms %.3e %.3e %.3e m | max %.2e | "
        "peak tau %.2f | joint rms %.1e..%.1e | %.1fs\n",
        name.c_str(), gain_set.c_str(), r.diverged ? "DIVERGED" : "ok      ", r.mse.x(), r.mse.y(),
        r.mse.z(), r.rms.x(), r.rms.y(), r.rms.z(), r.max.maxCoeff(), r.peak_tau,
        r.joint_rms.minCoeff(), r.joint_rms.maxCoeff(), wall);
    std::printf("          joint rms");
    for (int i = 0; i < r.joint_rms.size(); ++i) std::printf(" %.1e", r.joint_rms[i]);
    std::printf(" | max");
    for (int i = 0; i < r.joint_max.size(); ++i) std::printf(" %.1e", r.joint_max[i]);
    std::printf(" rad\n");
    if (r.diverged) std::printf("          diverged at t = %.3f s\n", r.t_end);
  }
}

// The paper scenario on the Bullet plant (engine/plant defaults: RK4 x 1 at 1 ms, stick-slip
// Coulomb), the 10 N tip force along -z of the base from t = 2 s.
static void Bullet(const ArmModel& truth, const std::vector<std::string>& ctrls,
                   const std::string& gain_set, const std::vector<std::string>& sets) {
  SpiralPath path;
  IkOptions oc;
  oc.restarts = 30;
  oc.respect_limits = false;
  CartesianState x0;
  path.Evaluate(0, &x0);
  IkSolver cold(truth);
  const Eigen::VectorXd seed =
      cold.Solve(x0.pose, (truth.LowerLimits() + truth.UpperLimits()) / 2, oc).q;
  const JointTrajectory traj = SampleIk(truth, path, 1e-3, seed, oc);
  const ArmModel nominal = ScaleInertia(truth, 1.5);
  const int n = truth.dof();
  for (const auto& name : ctrls) {
    auto c = MakeController(name, name == "ctc" ? truth : nominal, gain_set);
    for (const auto& kv : sets) {
      const auto eq = kv.find('=');
      for (auto& p : c->Params())
        if (p.name == kv.substr(0, eq)) *p.value = std::atof(kv.c_str() + eq + 1);
    }
    BulletPlant plant(truth);
    plant.SetFriction(Eigen::VectorXd::Constant(n, 2.0), Eigen::VectorXd::Constant(n, 0.8));
    plant.Reset(traj.q[0], traj.qd[0]);
    c->Reset(traj.q[0], traj.qd[0]);
    ArmData d(truth);
    JointReference ref{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n)};
    Eigen::Vector3d sq = Eigen::Vector3d::Zero();
    long count = 0;
    bool diverged = false;
    double t_end = 0;
    for (size_t k = 0; k < traj.t.size(); ++k) {
      const double t = traj.t[k];
      const PlantState& s = plant.state();
      traj.At(t, &ref);
      const Eigen::Vector3d p_d = TipPose(truth, d, ref.q).translation();
      const Eigen::Vector3d p = TipPose(truth, d, s.q).translation();
      sq += (p_d - p).cwiseAbs2();
      ++count;
      Measured m{t, s.q, s.qd};
      const Eigen::VectorXd& tau = c->Update(m, ref, 1e-3);
      plant.SetJointDisturbance(Eigen::VectorXd::Constant(n, 0.8 * std::sin(t)));
      if (t >= 2.0) plant.SetFrameWrench(-1, Eigen::Vector3d(0, 0, -10));
      if (!plant.Step(tau)) {
        diverged = true;
        t_end = t;
        break;
      }
    }
    const Eigen::Vector3d mse = sq / count;
    std::printf("bullet %-9s %-7s %s mse %.3e %.3e %.3e m^2 | rms %.3e %.3e %.3e m\n", name.c_str(),
                gain_set.c_str(), diverged ? "DIVERGED" : "ok      ", mse.x(), mse.y(), mse.z(),
                std::sqrt(mse.x()), std::sqrt(mse.y()), std::sqrt(mse.z()));
    if (diverged) std::printf("          diverged at t = %.3f s\n", t_end);
  }
}

int main(int argc, char** argv) {
  const ArmModel truth = Truth();
  const std::string what = argc > 1 ? argv[1] : "all";
  std::vector<std::string> ctrls = ControllerNames();
  std::string gain_set = "default";
  std::vector<std::string> sets;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.find('=') != std::string::npos) {
      if (a.rfind("set=", 0) == 0)
        gain_set = a.substr(4);
      else
        sets.push_back(a);
    } else {
      ctrls = {a};
    }
  }
  if (what == "table1" || what == "all") Table1(truth);
  if (what == "table4" || what == "all") Table4(truth, ctrls, gain_set, sets);
  if (what == "bullet" || what == "all") Bullet(truth, ctrls, gain_set, sets);
  return 0;
}
