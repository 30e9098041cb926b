// The tick record: everything one control tick produces, built once per tick by
// Session::Step. The log row (CSV), the metrics and the GUI's scope channels are all made from
// it; the channel table (RecordChannels) names every scalar of it with its unit and joint, for
// any number of joints.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace armlab::sim {

struct Sample {
  double t = 0.0;  // time of the tick (s); the state below is measured at t, before its action
  // Joint space (size dof): reference, true state, error q_d - q, commanded torque.
  Eigen::VectorXd q_d, qd_d, q, qd, e, tau;
  Eigen::VectorXd r;        // sliding variable e_dot + Lambda e
  Eigen::VectorXd rho;      // the plant's lumped disturbance (friction + tau_d + wrench)
  Eigen::VectorXd rho_hat;  // the observer's estimate
  // What the observer estimates: from M q_dd + C q_dot + G = tau + rho (plant) and
  // M_n q_dd + C_n q_dot + G_n = tau_cmd + d (the controller's model),
  // d = rho + (tau - tau_cmd) + tau_stop + (M_n - M) q_dd + (C_n - C) q_dot + G_n - G, with the
  // plant's mean q_dd over the tick and the model terms at its midpoint state.
  Eigen::VectorXd rho_lumped;
  Eigen::VectorXd f_hat;  // the networks' (or nominal) estimate of f(x)
  Eigen::VectorXd f;      // f(x) of the true model with the plant's friction
  // f(x) = M_n xi1 + C_n xi2 + G_n of the controller's nominal model: what the networks learn
  // while the observer (on that model) carries the rest (f - f_nominal).
  Eigen::VectorXd f_nominal;
  // Tip (base frame).
  Eigen::Vector3d p_d = Eigen::Vector3d::Zero(), p = Eigen::Vector3d::Zero();
  Eigen::Vector3d e_p = Eigen::Vector3d::Zero();  // p_d - p
  Eigen::Quaterniond R_d = Eigen::Quaterniond::Identity(), R = Eigen::Quaterniond::Identity();
  double e_rot = 0.0;  // ||log(R_d R^T)|| (rad)
  // Weight norms of the networks M, C, G, F (0 when the controller has none).
  double w_norm_M = 0.0, w_norm_C = 0.0, w_norm_G = 0.0, w_norm_F = 0.0;
  // External wrench applied at the tip this tick (base frame).
  Eigen::Vector3d f_ext_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_ext_Nm = Eigen::Vector3d::Zero();
  // The mouse perturbation (Session::SetGrab): the spring force on a point of a link, that
  // point (base frame) and the link's body index (-1: none). Part of the plant's rho.
  Eigen::Vector3d f_link_N = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_link_m = Eigen::Vector3d::Zero();
  double link_body = -1.0;
  // Flags.
  bool saturated = false;  // the controller clamped its torque (tau_limit)
  bool diverged = false;   // this tick ended the run

  void Resize(int n);  // every joint vector to n zeros
  int dof() const { return static_cast<int>(q.size()); }
};

// One scalar of the record: a CSV column and (when `scope`) a scope channel.
struct Channel {
  std::string name;   // CSV column, SI unit in the name: "q_d_1_rad", "x_m", "qw_d", "time"
  std::string key;    // the record field: "q_d", "p", "R_d", "w_norm", "f_ext", ...
  std::string unit;   // "rad", "m", "N m", "" (quaternions, flags)
  int joint = -1;     // 0-based joint for joint blocks, -1 otherwise
  int axis = -1;      // 0..2 for x, y, z (0..3 w, x, y, z for quaternions), -1 otherwise
  bool scope = true;  // offered to the GUI's scopes
  double Value(const Sample& s) const;

  // Where the value lives (one of these is set).
  const Eigen::VectorXd Sample::*joints = nullptr;
  const Eigen::Vector3d Sample::*vec3 = nullptr;
  const Eigen::Quaterniond Sample::*quat = nullptr;
  const double Sample::*scalar = nullptr;
  const bool Sample::*flag = nullptr;
};

// Every scalar of a record of n joints, in CSV order ("time" first).
std::vector<Channel> RecordChannels(int n);

// A channel by what it is, not by its CSV name: the record field's key and, for a joint or axis
// block, the 0-based joint or axis (-1 for a scalar such as "t"). {"e_p", 0} is the tip error
// along x (column e_x_m), {"tau", 2} the third joint's torque.
struct ChannelRef {
  std::string key;
  int index = -1;
};
// The position of `ref` in `channels`, -1 when there is no such channel.
int FindChannel(const std::vector<Channel>& channels, const ChannelRef& ref);

// Fills out[c] = channels[c].Value(s) (no allocation).
void FillRow(const std::vector<Channel>& channels, const Sample& s, double* out);

}  // namespace armlab::sim
