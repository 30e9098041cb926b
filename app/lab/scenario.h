// A scenario: everything one headless run (or one GUI session) needs, read from a JSON file
// (assets/scenarios/*.json). Every field has a default (the values below); unknown fields,
// wrong types and out-of-range values are ScenarioError naming the file and the field path.
// docs/headless.md lists the fields.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "engine/model/model.h"

namespace armlab::sim {

// Bad scenario input. Derives from ModelError so that `armlab` exits 2 on it.
class ScenarioError : public ModelError {
 public:
  using ModelError::ModelError;
};

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Waypoint {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // Cartesian waypoints
  Eigen::Vector3d rpy_deg = Eigen::Vector3d::Zero();     // Z-Y-X Euler: roll x, pitch y, yaw z
  Eigen::VectorXd q_rad;                                 // joint waypoints
};

struct TrajectorySpec {
  enum class Kind { kSpiral, kCartesian, kJoint };
  Kind kind = Kind::kSpiral;
  // Spiral (the paper's): p(t) = center + (radius cos(omega t), radius sin(omega t), rise t).
  Eigen::Vector3d center_m{0.1, 0.1, 0.1};
  double radius_m = 0.02;
  double omega_rad_s = 3.141592653589793;
  double rise_m_s = 0.05;
  Eigen::Vector3d rpy_deg{45.0, 60.0, 30.0};  // fixed orientation (spiral)
  // Waypoints, times strictly increasing from 0; minimum-jerk between consecutive ones.
  std::vector<Waypoint> waypoints;
  bool loop = false;  // repeat the trajectory (spiral: restart at t = 0) after duration_s
};

struct Rates {
  double control_hz = 1000.0;
  int substeps = 1;             // physics steps per control period
  std::string integrator = "";  // "" = the plant's default; otherwise passed to the plant
};

struct ForceStep {
  double magnitude_N = 0.0;
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // unit, base frame (set from "gravity")
  bool along_gravity = true;                            // "direction": "gravity"
  double start_s = 2.0;
  double duration_s = kInf;
};

struct Impulse {
  double time_s = -1.0;                                  // < 0: none
  Eigen::Vector3d impulse_Ns = Eigen::Vector3d::Zero();  // at the tip, base frame
};

struct Disturbances {
  Eigen::VectorXd coulomb_Nm;   // Fc per joint: F = Fc sign(qd) + Fv qd (plant side)
  Eigen::VectorXd viscous_Nms;  // Fv per joint
  Eigen::VectorXd tau_amp_Nm;   // tau_d = amp sin(freq t + phase), per joint
  Eigen::VectorXd tau_freq_rad_s;
  Eigen::VectorXd tau_phase_rad;
  ForceStep force_step;
  Impulse impulse;
  Eigen::Vector3d held_force_N = Eigen::Vector3d::Zero();  // constant tip force (GUI button)
  double torque_noise_Nm = 0.0;  // std of Gaussian noise added to the applied torque
  double q_noise_rad = 0.0;      // std of Gaussian noise on the measured q
  unsigned seed = 1;
};

struct ControllerSpec {
  std::string name = "rbf_ndo";
  std::string gain_set = "default";
  std::vector<std::pair<std::string, double>> gains;  // overrides, applied in order
  // Overrides given as text (true/false, an enum's value name): the session reads them by the
  // gain's kind, after `gains`.
  std::vector<std::pair<std::string, std::string>> gain_texts;
};

// Thresholds: "<metric>_max" / "<metric>_min" over the names of Metrics::Named().
struct Expectation {
  std::string metric;
  bool is_max = true;
  double bound = 0.0;
};

// How the reference is made from a Cartesian path, and what is checked before running.
struct IkSpec {
  // Joint limits respected by the path IK, and the reference checked before running (joint
  // limits, velocity limits, reachability; a ScenarioError says where it fails). Default true,
  // except on the paper's D-H asset (assets/r7f_arm.urdf): the paper ran without limits, its
  // reference is only reported (reference_outside_limits_rad).
  bool respect_limits = true;
  std::string null_space = "limits";  // "none", "limits", "rest" (control/ik.h)
  double null_space_weight = 0.5;     // k (1/s along the path)
  Eigen::VectorXd rest_q_rad;         // "rest" posture (empty: the middle of the limits)
};

constexpr double kDefaultMaxWork = 1e8;  // joint-steps (CheckWorkBound)
constexpr int kMaxSessionJoints = 64;

struct Scenario {
  std::string path;  // file it was read from ("" when built in code)
  std::string name;
  std::string description;
  std::string urdf;  // absolute after loading
  std::string base;  // chain base link ("" = the URDF's root)
  std::string tip;   // chain tip link ("" = the leaf over the most movable joints)
  // "urdf" (the file's <gravity>, else (0, 0, -9.81); the D-H asset carries the derived one),
  // "derived" (R7Mapping::Fitted().Gravity(), the D-H arm) or "-z0" (0, 0, -9.81).
  std::string gravity = "urdf";
  double duration_s = 8.0;
  TrajectorySpec trajectory;
  Rates rates;
  Disturbances disturbances;           // vectors sized to the dof by Session (scalars broadcast)
  double model_uncertainty = 0.5;      // nominal model = ScaleInertia(true, 1 + this)
  Eigen::VectorXd initial_offset_rad;  // q(0) = q_d(0) + this (empty: 0)
  ControllerSpec controller;
  IkSpec ik;
  double max_torque_Nm = 1000.0;    // |tau_j| beyond this: diverged
  double max_speed_rad_s = 1000.0;  // |qd_j| beyond this: diverged
  std::vector<Expectation> expect;
  // The work bound (CheckWorkBound): ticks x substeps x joints of the run at most this many
  // joint-steps (`max_work`, the commands' --max-work).
  double max_work = kDefaultMaxWork;
};

// Bounds on what one run may cost, checked by ParseScenario before any work (ScenarioError
// naming the fields; docs/headless.md "Bounds"): the joint-steps duration_s x
// rates.control_hz x rates.substeps x joints at most scenario.max_work (default
// kDefaultMaxWork, about 200 s of CPU at ~2 us a joint-step), at most kMaxSessionJoints movable
// joints (a controller's tick grows with the cube of the joints), and the log and reference of
// every tick within half the memory this process may use.
void CheckWorkBound(const Scenario& scenario, int dof);

// Reads and validates a scenario file. Relative paths inside (urdf) are resolved against the
// file's folder. `overrides` are "key.path=value" strings (the command line's --set) applied to
// the JSON before validation; `gains.NAME=v` is short for `controller.gains.NAME=v`.
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});
// Same from JSON text (name_for_errors stands for the file; base_dir resolves relative paths).
Scenario ParseScenario(const std::string& json_text, const std::string& name_for_errors,
                       const std::string& base_dir, const std::vector<std::string>& overrides = {});

// The default arm (assets/r7f_arm.urdf of the source tree).
std::string DefaultUrdf();
// The scenario's chain: LoadUrdf(urdf, {base, tip}) with the scenario's gravity.
ArmModel LoadScenarioModel(const Scenario& scenario);

}  // namespace armlab::sim
