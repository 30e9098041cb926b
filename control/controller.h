// The controller contract (ros2_control style): Reset() and Update(); Update() allocates
// nothing, throws nothing, locks nothing and does no I/O. Every controller sees only the
// measured state and the reference; its model is the *nominal* ArmModel it was built with
// (Drake's separate controller plant), never the simulated plant.
//
// Owner: control/ (this header is the contract the headless runner and the GUI build on;
// extend it, keep it Eigen-only).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "control/param.h"
#include "engine/model/model.h"

namespace armlab {
struct ArmData;  // engine/model/dynamics.h
}

namespace armlab::control {

struct Measured {
  double t = 0.0;
  Eigen::VectorXd q, qd;
  // Optional: ForwardKinematics at q of a model with this controller's joints and frames (the
  // session passes the plant's, when the controller's model is the true one with scaled
  // inertias and q is measured without noise); the controller then skips its own FK pass.
  const ArmData* kinematics = nullptr;
};

struct JointReference {
  Eigen::VectorXd q, qd, qdd;
};

// What plots and logs show. Vectors have the arm's dof; unused ones stay zero.
struct Diagnostics {
  Eigen::VectorXd r;               // sliding variable e_dot + Lambda e (e = q_d - q)
  Eigen::VectorXd rho_hat;         // NDO estimate of the lumped disturbance
  Eigen::VectorXd f_hat;           // RBF estimate of f(x)
  Eigen::VectorXd f_true_nominal;  // f(x) from the nominal model, for comparison
  double w_norm_M = 0, w_norm_C = 0, w_norm_G = 0, w_norm_F = 0;
  // The networks' M, C, G (with the prior when there is one) against the nominal model's:
  // ||M_hat - M_n||_F, ||C_hat - C_n||_F, ||G_hat - G_n|| (0 for controllers without networks;
  // rbf_ndo samples them every 10 ticks and holds them between).
  double err_M = 0, err_C = 0, err_G = 0;
  bool saturated = false;  // the torque command was clamped this tick (tau_limit)
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string Name() const = 0;
  virtual void Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0) = 0;
  // Returns the joint torque command (size dof), valid until the next call.
  virtual const Eigen::VectorXd& Update(const Measured& x, const JointReference& ref,
                                        double dt) = 0;
  virtual const Diagnostics& diagnostics() const = 0;
  // Every tunable of this controller, pointing into its live gains (edit between Updates):
  // the one declaration of its gains (control/param.h).
  virtual std::vector<ParamInfo> Params() = 0;
  // What the session needs of a controller, said by the contract, never looked up by name:
  // the slope Lambda of its sliding surface r = e_dot + Lambda e (the session's true f(x) =
  // M xi1 + C xi2 + G is formed with it), nullptr for a controller without one;
  virtual const double* SurfaceSlope() const { return nullptr; }
  // and, for a further pass of the task, that the next Reset() keeps what it has learnt
  // (no-op for controllers that learn nothing).
  virtual void KeepLearningAtReset() {}
  // The joint states the task visits (columns: samples of the reference in time order), given
  // before Reset() by whoever owns the task; controllers whose design depends on the operating
  // region (the RBF centres and input scaling) use it at their next Reset(). Not real-time.
  virtual void SetOperatingRegion(const Eigen::MatrixXd& q, const Eigen::MatrixXd& qd) {
    (void)q;
    (void)qd;
  }
  // The learnt model term f_hat = M_hat xi1 + C_hat xi2 + G_hat + F_hat at any state, with the
  // controller's present weights (with the nominal prior when it has one), into *f (size dof,
  // allocated by the caller). Lets whoever owns the task measure what has been learnt along
  // the whole path, not just at the state being visited. Between Updates only; allocation-free.
  // Returns false for controllers without a learnt model.
  virtual bool LearntModelTerm(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                               const Eigen::VectorXd& xi1, const Eigen::VectorXd& xi2,
                               Eigen::VectorXd* f) {
    (void)q, (void)qd, (void)xi1, (void)xi2, (void)f;
    return false;
  }
  // The controller's internal state as a flat array of doubles: everything its next Update()
  // reads that is not a gain (the observer, the network weights, filters, integrators, the last
  // command, the held diagnostics), so that RestoreState(SaveState()) followed by Update()
  // gives bit-identical commands (app/lab/session_state.h). StateSize() depends on the gains
  // that need a reset (e.g. nodes) and is constant between two Reset()s. SaveState writes
  // StateSize() values; RestoreState returns false (and changes nothing) when `size` differs.
  // Both allocation-free.
  virtual size_t StateSize() const = 0;
  virtual void SaveState(double* out) const = 0;
  virtual bool RestoreState(const double* in, size_t size) = 0;
};

// Names: "rbf_ndo" (the paper's), "smc_ndo", "smc_sign", "pd_ndo", "fa_smc", "ctc" (computed
// torque on the exact model). gain_set: "default" (the project's) or "paper" (literal values).
// Throws std::invalid_argument on an unknown name. The controller keeps its own copy of
// `nominal` (a temporary such as ScaleInertia(arm, 1.5) is fine).
std::unique_ptr<Controller> MakeController(const std::string& name, const ArmModel& nominal,
                                           const std::string& gain_set = "default");
std::vector<std::string> ControllerNames();
// True for the controllers built on the exact model of the arm, whatever the model uncertainty
// ("ctc", computed torque: the baseline of what a perfect model buys).
bool UsesExactModel(const std::string& name);

}  // namespace armlab::control
