// The run's figures: the running metrics (Eq. 54 MSE, RMS, max, torques, chattering, the
// observer's error), accumulated from the tick record one tick at a time (MetricsAccumulator),
// the one list of their names (metrics.json, the expect blocks, the GUI's state dump), the
// metrics.json writer and the expect checks.
#pragma once

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "app/lab/record.h"
#include "app/lab/scenario.h"

namespace armlab::sim {

// Running figures since the last Reset(). Eq. 54: mse_a = sum_k e_a(k)^2 / n, e = p_d - p.
struct Metrics {
  long ticks = 0;
  double sim_time_s = 0.0;
  Eigen::Vector3d mse_m2 = Eigen::Vector3d::Zero();     // mse_x, mse_y, mse_z (m^2)
  Eigen::Vector3d rms_m = Eigen::Vector3d::Zero();      // rms_x, rms_y, rms_z (m)
  Eigen::Vector3d max_abs_m = Eigen::Vector3d::Zero();  // max |e| per axis (m)
  double max_error_m = 0.0;                             // max ||e|| (m)
  double rms_rotation_rad = 0.0;                        // RMS of ||log(R_d R^T)||
  Eigen::VectorXd joint_rms_rad;                        // per joint, e = q_d - q
  Eigen::VectorXd peak_torque_Nm;                       // per joint, max |tau|
  double peak_torque_max_Nm = 0.0;
  // Chattering index: mean over ticks of (1/n) sum_j |tau_j(k) - tau_j(k-1)| (N m per tick).
  double chatter_Nm = 0.0;
  double wall_time_s = 0.0;           // time spent in Step()
  double real_time_factor = 0.0;      // sim_time_s / wall_time_s
  double cpu_time_s = 0.0;            // thread CPU time spent in Step() (robust on a busy machine)
  double real_time_factor_cpu = 0.0;  // sim_time_s / cpu_time_s
  // The observer against the lumped disturbance it estimates (rho_lumped, see LogLayout), per
  // joint, over the ticks after the first kNdoSettle_s: RMS of rho_hat - rho_lumped and of
  // rho_lumped itself (N m). rho_hat is 0 when the controller's observer is off.
  static constexpr double kNdoSettle_s = 0.5;
  Eigen::VectorXd ndo_error_rms_Nm, rho_lumped_rms_Nm;
  bool diverged = false;
  std::string message;  // "diverged at t = ... (reason)" or empty
  // Every scalar figure under its metrics.json name (mse_x, rms_x, max_error, ...).
  std::vector<std::pair<std::string, double>> Named() const;
  // Units of those figures (per-axis ones once, without the axis: "mse", "rms", "max_abs").
  static std::vector<std::pair<std::string, std::string>> Units();
};

// The names of Metrics::Named(), in order (for validating expect blocks without a run).
const std::vector<std::string>& MetricNames();

// The running sums behind Metrics, fed one tick record at a time (Session::Score).
class MetricsAccumulator {
 public:
  // Zeroes the sums and `out` for an arm of n joints.
  void Reset(int n, Metrics* out);
  // Adds tick `tick` (time t, control period dt) of the record.
  void Add(const Sample& x, long tick, double t, double dt, Metrics* out);
  // Every running sum by reference, in a fixed order (the state file, session_state.cpp).
  template <typename F>
  void ForEachSum(F&& f) {
    f(sum_e2_), f(sum_joint_e2_), f(tau_prev_), f(sum_rot2_), f(sum_chatter_);
    f(chatter_count_), f(sum_ndo_err2_), f(sum_lumped2_), f(ndo_count_);
  }

 private:
  Eigen::Vector3d sum_e2_ = Eigen::Vector3d::Zero();
  Eigen::VectorXd sum_joint_e2_, tau_prev_;
  double sum_rot2_ = 0.0, sum_chatter_ = 0.0;
  long chatter_count_ = 0;
  Eigen::VectorXd sum_ndo_err2_, sum_lumped2_;  // after Metrics::kNdoSettle_s
  long ndo_count_ = 0;
};

class Session;
// metrics.json text for one run (metrics + scenario name + controller).
std::string MetricsJson(const Session& session);
// Checks the scenario's expect block; returns the violated ones ("mse_x = 6e-5 > 5.01e-5").
std::vector<std::string> CheckExpectations(const Scenario& scenario, const Metrics& metrics);

}  // namespace armlab::sim
