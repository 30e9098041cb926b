// The controller contract (ros2_control style): Reset() and Update(); Update() allocates
// nothing, throws nothing, locks nothing and does no I/O. Every controller sees only the
// measured state and the reference; its model is the *nominal* ArmModel it was built with
// (Drake's separate controller plant), never the simulated plant.
//
// Owner: control/ (this header is the contract the headless runner and the GUI build on;
// extend it, keep it Eigen-only).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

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

// What a tunable is: a switch (checkbox), a count (int slider), one of named values (combo),
// or a real number (slider; log scale where the range spans decades).
enum class ParamKind : uint8_t { kReal, kBool, kInt, kEnum };
// Where it belongs in the controller's design (the GUI's collapsible headers).
enum class ParamGroup : uint8_t { kOther, kSurface, kRobust, kObserver, kNetworks, kLimits };
const char* ToString(ParamKind kind);    // "real", "bool", "int", "enum"
const char* ToString(ParamGroup group);  // "sliding surface", "robust term", ...

// One tunable: the GUI draws a widget for it, `--set gains.name=value` sets it, gain files
// store it. Fields after `help` have defaults so that {name, &v, min, max, help} keeps working;
// DescribeParams fills kind and group of the known names left at their defaults.
struct ParamInfo {
  std::string name;  // e.g. "lambda", "kv", "eps_n", "ndo_c"
  double* value;
  double min, max;
  std::string help;
  bool log_scale = false;
  bool needs_reset = false;  // e.g. node count: takes effect at the next Reset()
  ParamKind kind = ParamKind::kReal;
  ParamGroup group = ParamGroup::kOther;
  std::vector<std::string> choices = {};  // kEnum: the names of the values 0, 1, ...
};

// Completes a controller's table: kind, group and enum names of the known gains (ndo_on,
// prior: bool; nodes: int; ndo_method: enum exact/euler; ...), log scale where the range spans
// two decades or more. Entries that already say more than the defaults are kept.
void DescribeParams(std::vector<ParamInfo>* params);

// Reads a value for `p` from text: a bool takes 0/1/true/false, an int an integer, an enum a
// name or an index, a real any finite number. Returns false with *why set when it does not fit
// the kind or the range [min, max].
bool ParseParamValue(const ParamInfo& p, const std::string& text, double* value, std::string* why);
// Checks a numeric value against the kind and range (same messages as ParseParamValue).
bool CheckParamValue(const ParamInfo& p, double value, std::string* why);

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string Name() const = 0;
  virtual void Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0) = 0;
  // Returns the joint torque command (size dof), valid until the next call.
  virtual const Eigen::VectorXd& Update(const Measured& x, const JointReference& ref,
                                        double dt) = 0;
  virtual const Diagnostics& diagnostics() const = 0;
  // Every tunable of this controller, pointing into its live gains (edit between Updates).
  virtual std::vector<ParamInfo> Params() = 0;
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
};

// Names: "rbf_ndo" (the paper's), "smc_ndo", "smc_sign", "pd_ndo", "fa_smc", "ctc" (computed
// torque on the exact model). gain_set: "default" (the project's) or "paper" (literal values).
// Throws std::invalid_argument on an unknown name. The controller keeps its own copy of
// `nominal` (a temporary such as ScaleInertia(arm, 1.5) is fine).
std::unique_ptr<Controller> MakeController(const std::string& name, const ArmModel& nominal,
                                           const std::string& gain_set = "default");
std::vector<std::string> ControllerNames();

}  // namespace armlab::control
