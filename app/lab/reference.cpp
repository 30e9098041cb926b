// The desired joint trajectory of a scenario, computed once before running with control/'s
// trajectories and IK: Cartesian paths (the spiral, Cartesian waypoints with minimum-jerk timing)
// through control::SampleIk (DLS warm-started from the previous sample, qd_d and qdd_d from the
// Jacobian, see control/trajectory.h); joint waypoints through control::JointWaypointPath.
// With ik.respect_limits (the default, except on the paper's D-H arm, r7f_arm, which ran without
// limits) the path IK keeps to the joint limits, redundant arms use the null-space task, and the
// reference is checked before running: joint limits, velocity limits, reachability; the error
// says where (time, joint). Otherwise metrics.json only reports how far it leaves the limits.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "app/lab/session.h"
#include "control/ik.h"
#include "control/trajectory.h"
#include "engine/model/dynamics.h"

namespace armlab::sim {
namespace {

Eigen::Matrix3d FromRpyDeg(const Eigen::Vector3d& rpy_deg) {
  const Eigen::Vector3d a = rpy_deg * (M_PI / 180.0);
  return control::EulerZYX(a.x(), a.y(), a.z());
}

void ApplyIkSpec(const IkSpec& spec, control::IkOptions* o) {
  o->respect_limits = spec.respect_limits;
  o->null_space = control::ParseNullSpaceTask(spec.null_space);
  o->null_space_weight = spec.null_space_weight;
  o->rest_q = spec.rest_q_rad;
}

// Joint and velocity limits along the reference (only when they are to be respected).
void CheckFeasible(const Scenario& scenario, const ArmModel& model, const Reference& ref) {
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  const Eigen::VectorXd vmax = model.VelocityLimits();
  constexpr double kTol = 1e-9;
  for (size_t k = 0; k < ref.stored(); ++k) {
    for (int j = 0; j < model.dof(); ++j) {
      const std::string& name = model.joints[static_cast<size_t>(j)].name;
      char buf[400];
      const double q = ref.q[k][j], qd = ref.qd[k][j];
      if (q < lo[j] - kTol || q > hi[j] + kTol) {
        std::snprintf(buf, sizeof buf,
                      ": infeasible trajectory: at t = %.3f s joint %d (%s) needs q = %.4f rad, "
                      "outside its limits [%.4f, %.4f] rad",
                      ref.t[k], j + 1, name.c_str(), q, lo[j], hi[j]);
        throw ScenarioError(scenario.path + buf);
      }
      if (std::abs(qd) > vmax[j] * (1 + 1e-9)) {
        std::snprintf(buf, sizeof buf,
                      ": infeasible trajectory: at t = %.3f s joint %d (%s) needs %.4f rad/s, "
                      "above its velocity limit %.4g rad/s (slow the path down: duration, "
                      "omega_rad_s, waypoint times)",
                      ref.t[k], j + 1, name.c_str(), std::abs(qd), vmax[j]);
        throw ScenarioError(scenario.path + buf);
      }
    }
  }
}

// A stop request (a signal) seen while building: Interrupted, saying where.
bool Stopped(const std::atomic<bool>* stop) {
  return stop && stop->load(std::memory_order_relaxed);
}
Interrupted InterruptedAt(double t, double of) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "while building the reference (at t = %.3f of %.3f s)", t, of);
  return Interrupted(buf);
}

// Joint waypoints: q_d, qd_d, qdd_d from the path, the tip pose by FK. The path holds its last
// waypoint from its end on (Evaluate clamps the time), so the samples stop at the first tick at
// or after the end: the later ticks are that sample (Reference::Sample).
void SampleJointPath(const TrajectorySpec& tr, const ArmModel& model, Reference* ref,
                     const std::atomic<bool>* stop) {
  const int n = model.dof();
  const size_t N = ref->ticks;
  std::vector<Eigen::VectorXd> wp;
  std::vector<double> durations;
  for (size_t i = 0; i < tr.waypoints.size(); ++i) {
    wp.push_back(tr.waypoints[i].q_rad);
    if (i > 0) durations.push_back(tr.waypoints[i].time_s - tr.waypoints[i - 1].time_s);
  }
  const control::JointWaypointPath path(wp, durations);
  size_t S = 0;
  while (S < N && static_cast<double>(S) * ref->dt < path.Duration()) ++S;
  S = std::min(N, S + 1);  // the first tick at or after the end, the held one
  ref->t.resize(S);
  for (size_t k = 0; k < S; ++k) ref->t[k] = static_cast<double>(k) * ref->dt;
  ref->p.resize(S);
  ref->R.resize(S);
  ref->q.assign(S, Eigen::VectorXd::Zero(n));
  ref->qd = ref->qdd = ref->q;
  control::JointReference r;
  r.q = r.qd = r.qdd = Eigen::VectorXd::Zero(n);
  ArmData data(model);
  for (size_t k = 0; k < S; ++k) {
    if (k % 1024 == 0 && Stopped(stop)) throw InterruptedAt(ref->t[k], ref->dt * N);
    path.Evaluate(ref->t[k], &r);
    ref->q[k] = r.q;
    ref->qd[k] = r.qd;
    ref->qdd[k] = r.qdd;
    FrameForwardKinematics(model, data, ref->q[k]);  // the bodies and the tip only
    ref->p[k] = data.oMtip.translation();
    ref->R[k] = Eigen::Quaterniond(data.oMtip.linear());
  }
}

// The spiral or the Cartesian waypoints, `duration` s long for the spiral.
std::unique_ptr<control::CartesianPath> MakeCartesianPath(const TrajectorySpec& tr,
                                                          double duration) {
  if (tr.kind == TrajectorySpec::Kind::kSpiral) {
    control::SpiralParams sp;
    sp.radius = tr.radius_m;
    sp.omega = tr.omega_rad_s;
    sp.cx = tr.center_m.x();
    sp.cy = tr.center_m.y();
    sp.z0 = tr.center_m.z();
    sp.vz = tr.rise_m_s;
    const Eigen::Vector3d a = tr.rpy_deg * (M_PI / 180.0);
    sp.roll = a.x();
    sp.pitch = a.y();
    sp.yaw = a.z();
    sp.duration = duration;
    return std::make_unique<control::SpiralPath>(sp);
  }
  std::vector<Eigen::Isometry3d> wp;
  std::vector<double> durations;
  for (size_t i = 0; i < tr.waypoints.size(); ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = FromRpyDeg(tr.waypoints[i].rpy_deg);
    T.translation() = tr.waypoints[i].position_m;
    wp.push_back(T);
    if (i > 0) durations.push_back(tr.waypoints[i].time_s - tr.waypoints[i - 1].time_s);
  }
  return std::make_unique<control::CartesianWaypointPath>(wp, durations);
}

// The first pose of the path, solved cold.
control::IkResult SolveFirstPose(const Scenario& scenario, const ArmModel& model,
                                 const control::CartesianPath& path,
                                 const std::atomic<bool>* stop) {
  const int n = model.dof();
  // Cold start: q = 0 is singular on this arm; DLS with seeded random restarts.
  control::IkOptions cold;
  ApplyIkSpec(scenario.ik, &cold);
  cold.null_space_weight = std::min(cold.null_space_weight, 0.5);  // per iteration here
  // First pose inside the limits when one exists: required with ik.respect_limits (200 seeded
  // restarts), a preference without it (30, then the unconstrained solve: on the paper's D-H
  // asset no attempt of 200 finds one for its scenarios, and each costs a few ms).
  cold.restarts = scenario.ik.respect_limits ? 200 : 30;
  cold.max_iterations = 200;
  cold.respect_limits = true;
  control::IkSolver solver(model);
  control::CartesianState x0;
  path.Evaluate(0.0, &x0);
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  Eigen::VectorXd seed = Eigen::VectorXd::Zero(n);
  for (int j = 0; j < n; ++j) {
    if (std::isfinite(lo[j]) && std::isfinite(hi[j])) seed[j] = 0.5 * (lo[j] + hi[j]);
  }
  control::IkResult first = solver.Solve(x0.pose, seed, cold);
  if (!first.converged() && !scenario.ik.respect_limits && !Stopped(stop)) {
    cold.respect_limits = false;
    first = solver.Solve(x0.pose, seed, cold);
  }
  if (Stopped(stop)) throw InterruptedAt(0.0, scenario.duration_s);
  return first;
}

// The samples' checks (the first unreachable one is an error naming the time and the joints
// at a limit) and the IK's statistics, for N samples (the path's last repeated if it ended
// early).
void CheckIkSamples(const Scenario& scenario, const ArmModel& model,
                    const control::JointTrajectory& jt, Reference* ref) {
  const int n = model.dof();
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  for (size_t k = 0; k < ref->size(); ++k) {
    const size_t i = std::min(k, jt.q.size() - 1);
    const control::IkResult& r = jt.ik[i];
    if (!r.converged()) {
      char buf[200];
      std::string at_limits;
      for (int j = 0; j < n && scenario.ik.respect_limits; ++j) {
        if (jt.q[i][j] <= lo[j] + 1e-9 || jt.q[i][j] >= hi[j] - 1e-9) {
          at_limits += (at_limits.empty() ? "" : ", ") + std::to_string(j + 1) + " (" +
                       model.joints[static_cast<size_t>(j)].name + ")";
        }
      }
      std::snprintf(buf, sizeof buf,
                    ": the path is not reachable%s at t = %.4f s (IK %s, position error %.3g m, "
                    "rotation error %.3g rad)",
                    scenario.ik.respect_limits ? " within the joint limits" : "", jt.t[i],
                    control::ToString(r.status), r.position_error, r.rotation_error);
      throw ScenarioError(scenario.path + buf +
                          (at_limits.empty() ? "" : "; joints at a limit: " + at_limits));
    }
    ref->ik_iterations += r.iterations;
    ref->ik_max_position_error_m = std::max(ref->ik_max_position_error_m, r.position_error);
    ref->ik_max_rotation_error_rad = std::max(ref->ik_max_rotation_error_rad, r.rotation_error);
  }
}

// A Cartesian path: IK'd sample by sample, checked, then the samples moved in, not copied (a
// path that ended early holds its last sample: Reference::Sample).
void SampleCartesianPath(const Scenario& scenario, const ArmModel& model, Reference* ref,
                         const std::atomic<bool>* stop) {
  const int n = model.dof();
  const size_t N = ref->ticks;
  const std::unique_ptr<control::CartesianPath> path =
      MakeCartesianPath(scenario.trajectory, static_cast<double>(N) * ref->dt);
  const control::IkResult first = SolveFirstPose(scenario, model, *path, stop);
  control::IkOptions warm;
  ApplyIkSpec(scenario.ik, &warm);
  // Ends at a stop request, or at the first sample CheckIkSamples refuses (the rest of a long
  // path would be solved for nothing).
  control::JointTrajectory jt = control::SampleIk(
      model, *path, ref->dt, first.q, warm,
      [stop](const control::IkResult& r) { return !r.converged() || Stopped(stop); });
  if (Stopped(stop)) throw InterruptedAt(jt.t.empty() ? 0.0 : jt.t.back(), ref->dt * N);
  CheckIkSamples(scenario, model, jt, ref);
  // The desired tip pose: FK of q_d, from the kinematics pass the IK ended on.
  const size_t S = std::min(N, std::max<size_t>(1, jt.q.size()));
  ref->t.resize(S);
  for (size_t k = 0; k < S; ++k) ref->t[k] = static_cast<double>(k) * ref->dt;
  ref->p.resize(S);
  ref->R.resize(S);
  for (size_t k = 0; k < S; ++k) {
    const Eigen::Isometry3d& T = jt.tip[std::min(k, jt.tip.size() - 1)];
    ref->p[k] = T.translation();
    ref->R[k] = Eigen::Quaterniond(T.linear());
  }
  ref->q = std::move(jt.q);
  ref->qd = std::move(jt.qd);
  ref->qdd = std::move(jt.qdd);
  for (auto* v : {&ref->q, &ref->qd, &ref->qdd}) {
    const Eigen::VectorXd last = v->empty() ? Eigen::VectorXd::Zero(n) : v->back();
    v->resize(S, last);
  }
}

// How far the reference leaves the joint limits (rad; 0 inside them).
double OutsideLimits(const ArmModel& model, const Reference& ref) {
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  double worst = 0;
  for (size_t k = 0; k < ref.q.size(); ++k) {
    for (int j = 0; j < model.dof(); ++j) {
      const double out = std::max(lo[j] - ref.q[k][j], ref.q[k][j] - hi[j]);
      if (std::isfinite(out)) worst = std::max(worst, out);
    }
  }
  return worst;
}

}  // namespace

size_t Reference::Index(double time, bool loop) const {
  if (t.empty()) return 0;
  long k = std::lround(time / dt);
  const long n = static_cast<long>(size());
  if (loop) return Sample(static_cast<size_t>(((k % n) + n) % n));
  return Sample(static_cast<size_t>(std::clamp(k, 0L, n - 1)));
}

Reference BuildReference(const Scenario& scenario, const ArmModel& model,
                         const std::atomic<bool>* stop) {
  const auto start = std::chrono::steady_clock::now();
  Reference ref;
  ref.dt = 1.0 / scenario.rates.control_hz;
  ref.ticks = static_cast<size_t>(std::llround(scenario.duration_s / ref.dt));
  if (scenario.trajectory.kind == TrajectorySpec::Kind::kJoint) {
    SampleJointPath(scenario.trajectory, model, &ref, stop);
  } else {
    SampleCartesianPath(scenario, model, &ref, stop);
  }
  ref.outside_limits_rad = OutsideLimits(model, ref);
  if (scenario.ik.respect_limits) CheckFeasible(scenario, model, ref);
  ref.ik_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return ref;
}

}  // namespace armlab::sim
