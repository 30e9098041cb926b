#include "control/trajectory.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace armlab::control {

Eigen::Matrix3d EulerZYX(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

SpiralPath::SpiralPath(const SpiralParams& p) : p_(p), R_(EulerZYX(p.roll, p.pitch, p.yaw)) {
  if (!(p.duration > 0)) throw std::invalid_argument("spiral duration must be > 0");
}

void SpiralPath::Evaluate(double t, CartesianState* out) const {
  t = std::clamp(t, 0.0, p_.duration);
  const double c = std::cos(p_.omega * t), s = std::sin(p_.omega * t);
  const double R = p_.radius, w = p_.omega;
  out->pose.linear() = R_;
  out->pose.translation() << p_.cx + R * c, p_.cy + R * s, p_.z0 + p_.vz * t;
  out->velocity << -R * w * s, R * w * c, p_.vz, 0, 0, 0;
  out->acceleration << -R * w * w * c, -R * w * w * s, 0, 0, 0, 0;
}

MinJerk MinimumJerk(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  const double t2 = tau * tau, t3 = t2 * tau;
  return {t3 * (10 - 15 * tau + 6 * t2), 30 * t2 * (1 - 2 * tau + t2),
          60 * tau * (1 - 3 * tau + 2 * t2)};
}

namespace {
void CheckDurations(size_t waypoints, const std::vector<double>& durations, const char* what) {
  if (waypoints < 2) throw std::invalid_argument(std::string(what) + ": need >= 2 waypoints");
  if (durations.size() != waypoints - 1)
    throw std::invalid_argument(std::string(what) + ": need one duration per segment");
  for (double d : durations)
    if (!(d > 0)) throw std::invalid_argument(std::string(what) + ": durations must be > 0");
}

// Segment index and local time for t in [0, total].
size_t Segment(const std::vector<double>& start, const std::vector<double>& dur, double t,
               double* local) {
  size_t i = static_cast<size_t>(std::upper_bound(start.begin(), start.end(), t) - start.begin());
  i = i == 0 ? 0 : i - 1;
  i = std::min(i, dur.size() - 1);
  *local = std::clamp(t - start[i], 0.0, dur[i]);
  return i;
}
}  // namespace

CartesianWaypointPath::CartesianWaypointPath(std::vector<Eigen::Isometry3d> waypoints,
                                             std::vector<double> durations)
    : wp_(std::move(waypoints)), dur_(std::move(durations)) {
  CheckDurations(wp_.size(), dur_, "Cartesian waypoint path");
  for (size_t i = 0; i + 1 < wp_.size(); ++i) {
    start_.push_back(total_);
    total_ += dur_[i];
    axis_angle_.push_back(LogSO3(wp_[i + 1].linear() * wp_[i].linear().transpose()));
  }
}

void CartesianWaypointPath::Evaluate(double t, CartesianState* out) const {
  double local = 0;
  const size_t i = Segment(start_, dur_, std::clamp(t, 0.0, total_), &local);
  const double T = dur_[i];
  const MinJerk m = MinimumJerk(local / T);
  const Eigen::Vector3d dp = wp_[i + 1].translation() - wp_[i].translation();
  const Eigen::Vector3d& w = axis_angle_[i];
  const double angle = w.norm();
  Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
  if (angle > 0) dR = Eigen::AngleAxisd(m.s * angle, w / angle).toRotationMatrix();
  out->pose.linear() = dR * wp_[i].linear();
  out->pose.translation() = wp_[i].translation() + m.s * dp;
  out->velocity << (m.ds / T) * dp, (m.ds / T) * w;
  out->acceleration << (m.dds / (T * T)) * dp, (m.dds / (T * T)) * w;
}

JointWaypointPath::JointWaypointPath(std::vector<Eigen::VectorXd> waypoints,
                                     std::vector<double> durations)
    : wp_(std::move(waypoints)), dur_(std::move(durations)) {
  CheckDurations(wp_.size(), dur_, "joint waypoint path");
  for (size_t i = 0; i + 1 < wp_.size(); ++i) {
    if (wp_[i + 1].size() != wp_[0].size())
      throw std::invalid_argument("joint waypoint path: waypoints differ in size");
    start_.push_back(total_);
    total_ += dur_[i];
  }
}

void JointWaypointPath::Evaluate(double t, JointReference* out) const {
  double local = 0;
  const size_t i = Segment(start_, dur_, std::clamp(t, 0.0, total_), &local);
  const double T = dur_[i];
  const MinJerk m = MinimumJerk(local / T);
  const auto dq = wp_[i + 1] - wp_[i];
  out->q = wp_[i] + m.s * dq;
  out->qd = (m.ds / T) * dq;
  out->qdd = (m.dds / (T * T)) * dq;
}

IkReference::IkReference(const ArmModel& model, const IkOptions& options, double dt)
    : model_(model),
      options_(options),
      solver_(model),
      data_(model),
      solve_options_(options),
      dt_(dt),
      q_prev_(Eigen::VectorXd::Zero(model.dof())),
      pjz_(model.dof()),
      J_(6, model.dof()),
      pinv_(model.dof()) {
  const int n = model.dof();
  ref_.q.setZero(n);
  ref_.qd.setZero(n);
  ref_.qdd.setZero(n);
  qdd_prev_.setZero(n);
  z_.setZero(n);
  nz_.setZero(n);
  nz_prev_.setZero(n);
  Reset(q_prev_);
}

void IkReference::Reset(const Eigen::VectorXd& q_seed) {
  q_prev_ = q_seed;
  solve_options_ = options_;
  solve_options_.null_space = NullSpaceTask::kNone;
  null_ = dt_ > 0 && options_.null_space != NullSpaceTask::kNone &&
          options_.null_space_weight != 0.0 && model_.dof() > 6;
  have_prev_ = false;
  have_ref_ = false;
  have_qdd_prev_ = false;
}

void IkReference::NullVelocity(const Eigen::VectorXd& q) {
  solver_.NullSpaceGradient(q, options_, &z_);
  const Vector6d Jz = J_ * z_;
  pinv_.Solve(Jz, &pjz_);
  nz_ = z_ - pjz_;
}

const JointReference& IkReference::Update(const CartesianState& x) {
  // Damped normal equations: exact (to 1e-12 relative) away from singularities, bounded near.
  constexpr double kDamping = 1e-12;
  if (null_) {         // seed moved along the self-motion of the arm
    if (!have_ref_) {  // else J_ and pinv_ are still those of the last sample's q_d = q_prev_
      J_ = FrameJacobian(model_, data_, q_prev_);
      pinv_.Factor(J_, kDamping);
    }
    NullVelocity(q_prev_);
    q_prev_ += dt_ * nz_;
  } else if (have_ref_ && dt_ > 0) {
    // Seed predicted from the last samples: q + qd dt + qdd dt^2 / 2, plus qddd dt^3 / 6 with
    // qddd the difference quotient of the last two qdd once there are two. The seed is then
    // within O(dt^4) of the answer (~1e-12 rad at 1 kHz on the paper's spiral), inside the
    // tolerance at most samples, so the solver's first evaluation usually ends it: one
    // kinematics pass a sample instead of two.
    q_prev_ += dt_ * ref_.qd + (0.5 * dt_ * dt_) * ref_.qdd;
    if (have_qdd_prev_) q_prev_ += (dt_ * dt_ / 6.0) * (ref_.qdd - qdd_prev_);
    qdd_prev_ = ref_.qdd;
    have_qdd_prev_ = true;
  }
  have_ref_ = true;
  const IkResult& res = solver_.Solve(x.pose, q_prev_, solve_options_);
  q_prev_ = res.q;
  ref_.q = res.q;
  // J and Jdot qd at q_d from one kinematics pass: the solver's last one, which is at q_d
  // whenever its last evaluated step was the result (the warm path), else our own.
  const ArmData* kin = solver_.KinematicsAt(ref_.q);
  if (!kin) {
    FrameForwardKinematics(model_, data_, ref_.q);
    kin = &data_;
  }
  tip_ = kin->oMtip;
  FrameJacobianFromKinematics(model_, *kin, -1, &J_);
  pinv_.Factor(J_, kDamping);
  pinv_.Solve(x.velocity, &ref_.qd);
  if (null_) {
    NullVelocity(ref_.q);
    ref_.qd += nz_;
  }
  const Vector6d a = x.acceleration - FrameJdotQdFromKinematics(model_, *kin, ref_.qd);
  pinv_.Solve(a, &ref_.qdd);
  if (null_) {
    if (have_prev_) ref_.qdd += (nz_ - nz_prev_) / dt_;
    nz_prev_ = nz_;
    have_prev_ = true;
  }
  return ref_;
}

void JointTrajectory::At(double time, JointReference* out) const {
  if (t.empty()) return;
  if (time <= t.front()) {
    out->q = q.front();
    out->qd = qd.front();
    out->qdd = qdd.front();
    return;
  }
  if (time >= t.back()) {
    out->q = q.back();
    out->qd = qd.back();
    out->qdd = qdd.back();
    return;
  }
  const size_t i = std::min(static_cast<size_t>((time - t.front()) / dt), t.size() - 2);
  const double a = std::clamp((time - t[i]) / dt, 0.0, 1.0);
  out->q = (1 - a) * q[i] + a * q[i + 1];
  out->qd = (1 - a) * qd[i] + a * qd[i + 1];
  out->qdd = (1 - a) * qdd[i] + a * qdd[i + 1];
}

JointTrajectory SampleIk(const ArmModel& model, const CartesianPath& path, double dt,
                         const Eigen::VectorXd& q_seed, const IkOptions& options,
                         const std::function<bool(const IkResult&)>& stop_after) {
  if (!(dt > 0)) throw std::invalid_argument("SampleIk: dt must be > 0");
  IkReference gen(model, options, dt);
  gen.Reset(q_seed);
  JointTrajectory out;
  out.dt = dt;
  const long n = static_cast<long>(std::floor(path.Duration() / dt + 1e-9)) + 1;
  const size_t un = static_cast<size_t>(n);
  out.t.reserve(un);
  out.q.reserve(un);
  out.qd.reserve(un);
  out.qdd.reserve(un);
  out.ik.reserve(un);
  out.tip.reserve(un);
  CartesianState x;
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    path.Evaluate(t, &x);
    const JointReference& r = gen.Update(x);
    out.t.push_back(t);
    out.q.push_back(r.q);
    out.qd.push_back(r.qd);
    out.qdd.push_back(r.qdd);
    out.ik.push_back(gen.ik_result());
    out.tip.push_back(gen.tip());
    if (stop_after && stop_after(out.ik.back())) break;
  }
  return out;
}

}  // namespace armlab::control
