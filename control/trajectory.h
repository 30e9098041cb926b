// Reference trajectories: the paper's spiral, Cartesian and joint-space waypoint paths with
// minimum-jerk timing, and the IK'd joint reference (q_d, qd_d, qdd_d) of a Cartesian path.
//
// Differentiation (choice): Jacobian-based, not finite differences. For a Cartesian sample
// with pose X, twist V = [v; w] and acceleration A = [a; alpha] (base frame, [linear; angular]):
//   q_d   = IK(X)                      warm-started from the previous sample
//   qd_d  = J(q_d)^+ V                 J square (6x6) here: a damped solve near singularities
//   qdd_d = J(q_d)^+ (A - Jdot qd_d)   Jdot qd_d analytic (FrameJdotQdFromKinematics), on the
//                                      kinematics pass that gives J(q_d)
// so qd_d and qdd_d are as smooth as the path itself (no noise from differencing IK output).
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <vector>

#include "control/controller.h"
#include "control/ik.h"
#include "engine/model/dynamics.h"

namespace armlab::control {

// Rotation from Z-Y-X Euler angles (rad): R = Rz(yaw) Ry(pitch) Rx(roll), i.e. rotate about z
// by yaw, then the new y by pitch, then the new x by roll. The paper's spiral orientation is
// EulerZYX(45 deg, 60 deg, 30 deg) (roll, pitch, yaw); see PaperSpiral for why this reading.
Eigen::Matrix3d EulerZYX(double roll, double pitch, double yaw);

struct CartesianState {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  Vector6d velocity = Vector6d::Zero();      // [linear; angular], base frame
  Vector6d acceleration = Vector6d::Zero();  // [linear; angular], base frame
};

class CartesianPath {
 public:
  virtual ~CartesianPath() = default;
  virtual double Duration() const = 0;
  // Allocation-free; t is clamped to [0, Duration()].
  virtual void Evaluate(double t, CartesianState* out) const = 0;
};

// The paper's spiral: x = cx + rad cos(w t), y = cy + rad sin(w t), z = z0 + vz t, fixed
// orientation. Defaults are the paper's (rad 0.02 m, w = pi rad/s, centre (0.1, 0.1), z0 0.1,
// vz 0.05 m/s, roll 45, pitch 60, yaw 30 deg, Z-Y-X) and 8 s (4 turns; reachable to ~9.5 s).
struct SpiralParams {
  double radius = 0.02, omega = M_PI, cx = 0.1, cy = 0.1, z0 = 0.1, vz = 0.05;
  double roll = M_PI / 4, pitch = M_PI / 3, yaw = M_PI / 6;
  double duration = 8.0;
};

class SpiralPath : public CartesianPath {
 public:
  explicit SpiralPath(const SpiralParams& p = {});
  double Duration() const override { return p_.duration; }
  void Evaluate(double t, CartesianState* out) const override;
  const SpiralParams& params() const { return p_; }

 private:
  SpiralParams p_;
  Eigen::Matrix3d R_;
};

// Minimum-jerk blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 and its first two derivatives
// with respect to tau.
struct MinJerk {
  double s, ds, dds;
};
MinJerk MinimumJerk(double tau);

// Straight-line segments between poses (position linear, orientation by the geodesic slerp),
// each timed by the minimum-jerk profile: rest at every waypoint.
// durations[i] is the time from waypoint i to i + 1 (size = waypoints - 1, each > 0).
class CartesianWaypointPath : public CartesianPath {
 public:
  CartesianWaypointPath(std::vector<Eigen::Isometry3d> waypoints, std::vector<double> durations);
  double Duration() const override { return total_; }
  void Evaluate(double t, CartesianState* out) const override;

 private:
  std::vector<Eigen::Isometry3d> wp_;
  std::vector<Eigen::Vector3d> axis_angle_;  // rotation vector of segment i, base frame
  std::vector<double> dur_, start_;
  double total_ = 0;
};

// Joint-space waypoints with minimum-jerk timing per segment (rest at every waypoint).
class JointWaypointPath {
 public:
  JointWaypointPath(std::vector<Eigen::VectorXd> waypoints, std::vector<double> durations);
  double Duration() const { return total_; }
  void Evaluate(double t, JointReference* out) const;  // allocation-free if out is sized

 private:
  std::vector<Eigen::VectorXd> wp_;
  std::vector<double> dur_, start_;
  double total_ = 0;
};

// Online Cartesian -> joint reference: IK warm-started from the previous solution, then the
// Jacobian-based qd_d, qdd_d above. Allocation-free after construction.
// Redundant arms: with options.null_space set and a sample period dt, the seed of each sample
// moves along the null space, q_seed = q_prev + dt (I - J^+ J) z (ik.h), and
// qd_d = J^+ xdot + (I - J^+ J) z, qdd_d adds its difference quotient.
class IkReference {
 public:
  IkReference(const ArmModel& model, const IkOptions& options = {}, double dt = 0.0);
  void Reset(const Eigen::VectorXd& q_seed);
  // Returns the reference for `x`; ik_result() tells how well the IK did.
  const JointReference& Update(const CartesianState& x);
  const IkResult& ik_result() const { return solver_.result(); }
  // The tip pose at the last Update's q_d (from the kinematics pass that gave its Jacobian).
  const Eigen::Isometry3d& tip() const { return tip_; }
  IkOptions& options() { return options_; }

 private:
  const ArmModel& model_;
  IkOptions options_;
  IkSolver solver_;
  ArmData data_;
  void NullVelocity(const Eigen::VectorXd& q);  // nz_ = (I - J^+ J) z at q (after factor)
  IkOptions solve_options_;                     // options_ without the null-space task
  double dt_ = 0.0;
  bool null_ = false, have_prev_ = false, have_ref_ = false, have_qdd_prev_ = false;
  Eigen::VectorXd q_prev_, pjz_, z_, nz_, nz_prev_;  // pjz_: J^+ J z
  Eigen::VectorXd qdd_prev_;                         // the sample before last's qdd_d
  Matrix6Xd J_;
  DampedLeastSquares pinv_;  // J^+ of J_, damped (ik.h)
  JointReference ref_;
  Eigen::Isometry3d tip_ = Eigen::Isometry3d::Identity();
};

// A sampled joint trajectory (for the runner, plots and the IK tables).
struct JointTrajectory {
  double dt = 0;
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q, qd, qdd;
  std::vector<IkResult> ik;            // one per sample
  std::vector<Eigen::Isometry3d> tip;  // the tip pose at q[k] (SampleIk: from the IK's own pass)
  // Linear interpolation between samples (clamped); allocation-free if out is sized.
  void At(double time, JointReference* out) const;
};

// Samples `path` every dt from 0 to Duration() (inclusive) through IkReference. When
// `stop_after` is given and returns true for a sample's IK result, sampling ends after that
// sample (the caller's stop request, or the first sample it would refuse anyway).
JointTrajectory SampleIk(const ArmModel& model, const CartesianPath& path, double dt,
                         const Eigen::VectorXd& q_seed, const IkOptions& options = {},
                         const std::function<bool(const IkResult&)>& stop_after = nullptr);

}  // namespace armlab::control
