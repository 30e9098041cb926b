// The session's working data, shared by the files that implement Session (session.cpp: the
// tick; session_gains.cpp; session_disturbances.cpp). Internal to app/lab.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <random>

#include "app/lab/metrics.h"
#include "app/lab/session.h"
#include "control/controller.h"
#include "engine/model/dynamics.h"
#include "engine/plant/bullet_plant.h"

namespace armlab::sim {

struct Session::Impl {
  std::unique_ptr<BulletPlant> plant;
  std::unique_ptr<ArmData> data;               // true model workspace (FK of q, true f)
  const ArmModel* controller_model = nullptr;  // the model the controller was built on
  std::unique_ptr<ArmData> controller_data;    // its workspace (for rho_lumped)
  // s > 0 when controller_model is the true model with every mass and inertia times s
  // (ScaleInertia): then its M, C, G and inverse dynamics are s times the true ones, and
  // rho_lumped and the true f need no second model pass. 0: any other model.
  double controller_scale = 0.0;
  control::Measured x;
  control::JointReference ref;
  Eigen::VectorXd tau_applied, tau_ext, e_dot, xi1, xi2, qdd, q_mid, qd_mid;
  Eigen::VectorXd zero;
  Eigen::VectorXd inject_tau;  // SetInjectedTorque (empty: none)
  Eigen::Vector3d inject_force = Eigen::Vector3d::Zero();
  const double* lambda = nullptr;  // the controller's Lambda (for the true f), if it has one
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  MetricsAccumulator scores;  // the sums behind Session::metrics()
  // One-shot injections.
  double step_until = -1.0;
  Eigen::Vector3d step_force = Eigen::Vector3d::Zero();
  long impulse_tick = -1;
  Eigen::Vector3d impulse_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_dir = Eigen::Vector3d::Zero();
  int grab_wrench_body = -1;  // the body the grab spring's wrench was set on last (not the tip's)
  double dt = 0.001;
};

// s when `scaled` is `base` with every body's mass and inertia times s > 0 (ScaleInertia) and
// nothing else changed; 0 otherwise (or for a massless arm).
double InertiaScaleOf(const ArmModel& scaled, const ArmModel& base);
// A timeline id unique within the process and, with a random part, across processes
// (session_state.cpp).
uint64_t NewTimeline();
// v for n joints: v itself, one value for every joint, or `fill`.
Eigen::VectorXd Resized(const Eigen::VectorXd& v, int n, double fill);

}  // namespace armlab::sim
