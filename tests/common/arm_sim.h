// A pure-Eigen reference plant for the controller tests and the gain design: RK4 at the
// control period (torque held), M qdd = tau + d - C qd - G - F + J^T f_ext, with the paper's
// friction F = coulomb sign(qd) + viscous qd, tau_d = amp sin(t) on every joint and a tip force
// step (J^T f, linear rows of the geometric Jacobian; direction -z of the base by default).
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <functional>
#include <limits>

#include "control/controller.h"
#include "engine/model/dynamics.h"
#include "engine/model/model.h"

namespace armlab::control::testing {

struct SimOptions {
  double dt = 1e-3;
  double duration = 8.0;
  double coulomb = 2.0, viscous = 0.8;
  double dist_amp = 0.8;
  Eigen::VectorXd dist_const;  // optional constant joint disturbance (size dof)
  double force = 10.0, force_t = 2.0;
  Eigen::Vector3d force_dir{0, 0, -1};
  // RK4 steps per control period. One RK4 step of 1 ms is unstable on this plant: the viscous
  // friction 0.8 q_dot on the 1e-4 kg m^2 wrist is a pole at -8000 1/s (RK4 needs h < 0.35 ms).
  int substeps = 10;
  double tau_runaway = 1e4;
};

struct SimResult {
  bool diverged = false;
  double t_end = 0;
  Eigen::VectorXd joint_rms, joint_max;  // q_d - q (rad)
  Eigen::Vector3d mse = Eigen::Vector3d::Zero(), rms = Eigen::Vector3d::Zero(),
                  max = Eigen::Vector3d::Zero();  // tip position error (Eq. 54), m^2 / m
  double peak_tau = 0;
  double rho_err_rms = 0;  // |rho_hat - rho_true| RMS over joints and time (when NDO on)
};

using RefFn = std::function<void(double t, JointReference* ref)>;

class ArmSim {
 public:
  ArmSim(const ArmModel& truth, const SimOptions& o) : m_(truth), d_(truth), o_(o) {}

  Eigen::VectorXd Friction(const Eigen::VectorXd& qd) const {
    return o_.coulomb * qd.array().sign().matrix() + o_.viscous * qd;
  }
  Eigen::VectorXd External(double t, const Eigen::VectorXd& q) {
    Eigen::VectorXd d = Eigen::VectorXd::Constant(m_.dof(), o_.dist_amp * std::sin(t));
    if (o_.dist_const.size() == m_.dof()) d += o_.dist_const;
    if (o_.force != 0 && t >= o_.force_t) {
      const Matrix6Xd& J = FrameJacobian(m_, d_, q);
      d += J.topRows<3>().transpose() * (o_.force * o_.force_dir);
    }
    return d;
  }
  // The true lumped disturbance rho = d - F of Eq. 45 (what the plant would report).
  Eigen::VectorXd Rho(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
    return External(t, q) - Friction(qd);
  }
  Eigen::VectorXd Accel(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                        const Eigen::VectorXd& tau) {
    return ForwardDynamics(m_, d_, q, qd, tau + Rho(t, q, qd));
  }
  void Step(double t, double h, const Eigen::VectorXd& tau, Eigen::VectorXd& q,
            Eigen::VectorXd& qd) {
    const Eigen::VectorXd k1q = qd, k1v = Accel(t, q, qd, tau);
    const Eigen::VectorXd q2 = q + 0.5 * h * k1q, v2 = qd + 0.5 * h * k1v;
    const Eigen::VectorXd k2q = v2, k2v = Accel(t + 0.5 * h, q2, v2, tau);
    const Eigen::VectorXd q3 = q + 0.5 * h * k2q, v3 = qd + 0.5 * h * k2v;
    const Eigen::VectorXd k3q = v3, k3v = Accel(t + 0.5 * h, q3, v3, tau);
    const Eigen::VectorXd q4 = q + h * k3q, v4 = qd + h * k3v;
    const Eigen::VectorXd k4q = v4, k4v = Accel(t + h, q4, v4, tau);
    q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
    qd += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }

  // Runs from the reference's initial state. Scores from t = 0.
  SimResult Run(Controller& c, const RefFn& ref_fn) {
    const int n = m_.dof();
    JointReference ref{Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n),
                       Eigen::VectorXd::Zero(n)};
    ref_fn(0.0, &ref);
    Measured x{0.0, ref.q, ref.qd};
    c.Reset(x.q, x.qd);
    SimResult res;
    res.joint_rms.setZero(n);
    res.joint_max.setZero(n);
    const long steps = std::lround(o_.duration / o_.dt);
    long count = 0;
    double rho_sq = 0;
    for (long k = 0; k <= steps; ++k) {
      const double t = k * o_.dt;
      x.t = t;
      ref_fn(t, &ref);
      const Eigen::VectorXd e = ref.q - x.q;
      const Eigen::Vector3d pd = TipPose(m_, d_, ref.q).translation();
      const Eigen::Vector3d p = TipPose(m_, d_, x.q).translation();
      const Eigen::Vector3d ep = pd - p;
      res.joint_rms += e.cwiseAbs2();
      res.joint_max = res.joint_max.cwiseMax(e.cwiseAbs());
      res.mse += ep.cwiseAbs2();
      res.max = res.max.cwiseMax(ep.cwiseAbs());
      ++count;
      const Eigen::VectorXd& tau = c.Update(x, ref, o_.dt);
      if (k > 0) rho_sq += (c.diagnostics().rho_hat - Rho(t - o_.dt, x.q, x.qd)).squaredNorm();
      res.peak_tau = std::max(res.peak_tau, tau.cwiseAbs().maxCoeff());
      if (!tau.allFinite() || tau.cwiseAbs().maxCoeff() > o_.tau_runaway || !x.q.allFinite()) {
        res.diverged = true;
        res.t_end = t;
        break;
      }
      if (k == steps) break;
      const double h = o_.dt / o_.substeps;
      for (int s = 0; s < o_.substeps; ++s) Step(t + s * h, h, tau, x.q, x.qd);
      res.t_end = t + o_.dt;
    }
    res.joint_rms = (res.joint_rms / count).cwiseSqrt();
    res.mse /= count;
    res.rms = res.mse.cwiseSqrt();
    res.rho_err_rms = std::sqrt(rho_sq / std::max(1L, count - 1) / n);
    return res;
  }

 private:
  const ArmModel& m_;
  ArmData d_;
  SimOptions o_;
};

}  // namespace armlab::control::testing
