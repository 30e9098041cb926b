// The session's tick: Step() and its named steps (ARCHITECTURE.md, "One control tick"), divergence,
// RunToEnd and the passes of a task.
#include "app/lab/session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>

#include "app/lab/session_impl.h"
#include "engine/model/dynamics.h"
#include "engine/model/r7_mapping.h"
#include "engine/plant/bullet_plant.h"

namespace armlab::sim {

void Session::Diverge(const char* reason, int joint) {
  char buf[200];
  if (joint >= 0) {
    std::snprintf(buf, sizeof buf, "diverged at t = %.4f s (%s at joint %d)", t_, reason,
                  joint + 1);
  } else {
    std::snprintf(buf, sizeof buf, "diverged at t = %.4f s (%s)", t_, reason);
  }
  metrics_.message = buf;
  metrics_.diverged = true;
  status_ = Status::kDiverged;
}

// ------------------------------------------------------------------------------- one tick

// The controller's model is the true arm with every mass and inertia times one s (checked once
// when the controller is built, InertiaScaleOf): its M, C, G and inverse dynamics are s times
// the plant's.
bool Session::ControllerModelIsScaledTruth() const { return impl_->controller_scale > 0.0; }

// ... and it measures the true q (no noise): the controller, Truth and the plant's Step share
// the plant's one FK pass of this tick (BulletPlant::Kinematics()).
bool Session::SharesPlantKinematics() const {
  return ControllerModelIsScaledTruth() && disturbances_.q_noise_rad <= 0.0;
}

// The array index of this tick's reference sample (a path that ended holds its last one).
size_t Session::ReferenceIndex() const {
  return reference_->Sample(scenario_.trajectory.loop
                                ? static_cast<size_t>(tick_) % reference_->size()
                                : static_cast<size_t>(tick_));
}

// Reference at tick k and the measured state (true state + noise on q) the controller sees.
void Session::Measure(size_t k) {
  Impl& m = *impl_;
  const int n = dof();
  m.ref.q = reference_->q[k];
  m.ref.qd = reference_->qd[k];
  m.ref.qdd = reference_->qdd[k];
  sample_.t = t_;
  sample_.q = m.plant->state().q;  // copies: the plant state moves on in Actuate()
  sample_.qd = m.plant->state().qd;
  sample_.q_d = m.ref.q;
  sample_.qd_d = m.ref.qd;
  m.x.t = t_;
  m.x.q = sample_.q;
  m.x.qd = sample_.qd;
  const double sd = disturbances_.q_noise_rad;
  if (sd > 0.0) {
    for (int j = 0; j < n; ++j) m.x.q[j] += sd * m.normal(m.rng);
  }
  // The controller measures the true q on the same arm: it shares the plant's FK of this tick.
  m.x.kinematics = SharesPlantKinematics() ? &m.plant->Kinematics() : nullptr;
}

// Controller Update; false (diverged) on a non-finite or runaway command.
bool Session::Control() {
  Impl& m = *impl_;
  const Eigen::VectorXd& tau = controller_->Update(m.x, m.ref, m.dt);
  for (int j = 0; j < dof(); ++j) {
    if (!std::isfinite(tau[j])) {
      Diverge("torque command not finite", j);
      return false;
    }
    if (std::abs(tau[j]) > scenario_.max_torque_Nm) {
      Diverge("runaway torque command", j);
      return false;
    }
  }
  const control::Diagnostics& diag = controller_->diagnostics();
  sample_.tau = tau;
  sample_.r = diag.r;
  sample_.rho_hat = diag.rho_hat;
  sample_.f_hat = diag.f_hat;
  sample_.f_nominal = diag.f_true_nominal;
  sample_.w_norm_M = diag.w_norm_M;
  sample_.w_norm_C = diag.w_norm_C;
  sample_.w_norm_G = diag.w_norm_G;
  sample_.w_norm_F = diag.w_norm_F;
  sample_.saturated = diag.saturated;
  return true;
}

// Errors and the true f(x) = M xi1 + C xi2 + G (true model); Actuate() adds the friction the
// plant applied over the tick (it sticks: not Fc sign(qd)).
void Session::Truth(size_t k, bool after_control) {
  Impl& m = *impl_;
  const Eigen::VectorXd& q = sample_.q;
  const Eigen::VectorXd& qd = sample_.qd;
  sample_.e = m.ref.q - q;
  m.e_dot = m.ref.qd - qd;
  const double lambda = m.lambda ? *m.lambda : 0.0;
  m.xi1 = m.ref.qdd + lambda * m.e_dot;
  m.xi2 = m.ref.qd + lambda * sample_.e;
  // f = M xi1 + C xi2 + G of the true model. The controller has just computed the same
  // product on its model at the same state (no q noise: it measured the true q): when that
  // model is the true one scaled by s, f is its value / s and only the tip pose is left.
  const control::Diagnostics& diag = controller_->diagnostics();
  const bool reuse = after_control && SharesPlantKinematics() && m.lambda &&
                     diag.f_true_nominal.size() == q.size();
  // The tip pose from the plant's kinematics at q (the record's q is the plant's state), which
  // its Step() then reuses: one FK of the true model per tick on either path.
  const ArmData& kin = m.plant->Kinematics();
  if (reuse) {
    sample_.f = diag.f_true_nominal / m.controller_scale;
  } else {
    // f = M xi1 + C xi2 + G in O(n) (MCGProduct) on that same kinematics pass.
    AdoptKinematics(*m.data, kin);
    TermsFromKinematics(*true_model_, *m.data, /*mass=*/false);
    sample_.f = MCGProduct(*true_model_, *m.data, qd, m.xi2, m.xi1);
  }
  const Eigen::Isometry3d& T = kin.oMtip;
  sample_.p_d = reference_->p[k];
  sample_.p = T.translation();
  sample_.e_p = sample_.p_d - sample_.p;
  sample_.R_d = reference_->R[k];
  sample_.R = Eigen::Quaterniond(T.linear());
  sample_.e_rot = LogSO3(reference_->R[k].toRotationMatrix() * T.linear().transpose()).norm();
}

// Tip force this tick: scheduled step, held force, injected step, injected impulse.
Eigen::Vector3d Session::TipWrench() const {
  const Impl& m = *impl_;
  const Disturbances& d = disturbances_;
  Eigen::Vector3d f_tip = d.held_force_N;
  const ForceStep& fs = d.force_step;
  if (fs.magnitude_N > 0.0 && t_ >= fs.start_s && t_ < fs.start_s + fs.duration_s) {
    f_tip += fs.magnitude_N * (fs.along_gravity ? m.gravity_dir : fs.direction);
  }
  if (t_ < m.step_until) f_tip += m.step_force;
  if (d.impulse.time_s >= 0.0 && tick_ == std::lround(d.impulse.time_s / m.dt)) {
    f_tip += d.impulse.impulse_Ns / m.dt;
  }
  if (tick_ == m.impulse_tick) f_tip += m.impulse_force;
  f_tip += m.inject_force;
  return f_tip;
}

// The tip force and the grab spring into the plant. One wrench per body: on the tip's body the
// spring joins the tip force as one wrench at the tip (its moment (p - p_tip) x f added).
void Session::ApplyWrenches(const Eigen::Vector3d& f_tip) {
  Impl& m = *impl_;
  BulletPlant& plant = *m.plant;
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  if (m.grab_wrench_body >= 0) plant.SetExternalWrench(m.grab_wrench_body, zero, zero, zero);
  m.grab_wrench_body = -1;
  sample_.f_ext_N = f_tip;
  sample_.f_link_N.setZero();
  sample_.p_link_m.setZero();
  sample_.link_body = -1.0;
  const int tip_body = true_model_->tip_frame >= 0 ? true_model_->tip().body : -2;
  if (grab_.body >= 0) {
    // The spring on this tick's state (the plant's kinematics of q, computed by Truth()).
    const ArmData& kin = plant.Kinematics();
    const Eigen::Vector3d p = kin.oMb[static_cast<size_t>(grab_.body)] * grab_.point;
    const Eigen::Vector3d on_ray = grab_.origin + grab_.dir * grab_.dir.dot(p - grab_.origin);
    const Eigen::Vector3d f = grab_.stiffness_N_m * (on_ray - p);
    sample_.f_link_N = f;
    sample_.p_link_m = p;
    sample_.link_body = grab_.body;
    if (grab_.body == tip_body) {
      const Eigen::Vector3d p_tip = kin.oMtip.translation();
      plant.SetExternalWrench(tip_body, f_tip + f, sample_.m_ext_Nm + (p - p_tip).cross(f),
                              true_model_->tip().placement.translation());
      return;
    }
    plant.SetExternalWrench(grab_.body, f, zero, grab_.point);
    m.grab_wrench_body = grab_.body;
  }
  plant.SetFrameWrench(-1, f_tip, sample_.m_ext_Nm);
}

// The plant over one control period: torque (+ noise), friction, tau_d, tip wrench, grab.
bool Session::Actuate(const Eigen::Vector3d& f_tip) {
  Impl& m = *impl_;
  const Disturbances& d = disturbances_;
  const int n = dof();
  m.tau_applied = sample_.tau;
  if (d.torque_noise_Nm > 0.0) {
    for (int j = 0; j < n; ++j) m.tau_applied[j] += d.torque_noise_Nm * m.normal(m.rng);
  }
  // tau_d is held over the control period at its midpoint value (second-order accurate).
  const double t_mid = t_ + 0.5 * m.dt;
  for (int j = 0; j < n; ++j) {
    m.tau_ext[j] = d.tau_amp_Nm[j] * std::sin(d.tau_freq_rad_s[j] * t_mid + d.tau_phase_rad[j]);
  }
  if (m.inject_tau.size() == n) m.tau_ext += m.inject_tau;
  m.plant->SetJointDisturbance(m.tau_ext);
  ApplyWrenches(f_tip);
  const bool stepped = m.plant->Step(m.tau_applied);
  // What the plant did over the tick: its friction completes the true f; the lumped
  // disturbance the observer sees is rho_lumped = ID_n - tau over the tick (Eq. 45 on the
  // controller's model along the true motion).
  const PlantState& ps = m.plant->state();
  sample_.rho = ps.rho;
  sample_.f += ps.friction;
  const control::Diagnostics& diag = controller_->diagnostics();
  learning_.Add(sample_.t, diag.f_hat, sample_.f, diag, controller_.get());
  if (ControllerModelIsScaledTruth()) {
    // The controller's model is the true one scaled by s, so ID_n = s ID, and along the true
    // motion ID = tau + rho + tau_limit holds at every instant (the plant equation): the tick's
    // mean is the plant's reported means, with no model pass.
    sample_.rho_lumped = m.controller_scale * (ps.tau + ps.rho + ps.tau_limit) - sample_.tau;
  } else {
    // Any other model: ID_n - ID at the tick's midpoint state and mean q_dd (second-order
    // accurate for the tick's mean).
    const Eigen::VectorXd& q = sample_.q;
    const Eigen::VectorXd& qd = sample_.qd;
    m.qdd = (ps.qd - qd) / m.dt;
    m.q_mid = 0.5 * (q + ps.q);
    m.qd_mid = 0.5 * (qd + ps.qd);
    sample_.rho_lumped = ps.rho + ps.tau - sample_.tau + ps.tau_limit;
    sample_.rho_lumped -= InverseDynamics(*true_model_, *m.data, m.q_mid, m.qd_mid, m.qdd);
    sample_.rho_lumped +=
        InverseDynamics(*m.controller_model, *m.controller_data, m.q_mid, m.qd_mid, m.qdd);
  }
  return stepped;
}

// Running metrics from the record (scored at t_k on the true state, before this tick's action).
void Session::Score() {
  impl_->scores.Add(sample_, tick_, t_, impl_->dt, &metrics_);
  events_.Add(sample_, disturbances_.held_force_N);
}

// One log row from the record.
void Session::Record() {
  if (double* row = log_.NewRow()) {
    FillRow(layout_.channels, sample_, row);
    if (options_.log_observer) options_.log_observer->OnRow(row);
  }
}

// The state the plant reached: a NaN or a runaway speed stops the run here.
bool Session::CheckState(bool stepped) {
  if (!stepped) {
    const char* why = impl_->plant->state().divergence_reason;
    Diverge(why && *why ? why : "the plant refused the step", -1);
    return false;
  }
  const Eigen::VectorXd& q1 = impl_->plant->state().q;
  const Eigen::VectorXd& qd1 = impl_->plant->state().qd;
  for (int j = 0; j < dof(); ++j) {
    if (!std::isfinite(q1[j]) || !std::isfinite(qd1[j])) {
      Diverge("joint state not finite", j);
      return false;
    }
    if (std::abs(qd1[j]) > scenario_.max_speed_rad_s) {
      Diverge("runaway joint speed", j);
      return false;
    }
  }
  return true;
}

bool Session::Step() {
  if (status_ != Status::kRunning) return false;
  const bool loop = scenario_.trajectory.loop;
  if (!loop && static_cast<size_t>(tick_) >= reference_->size()) {
    status_ = Status::kFinished;
    return false;
  }
  const size_t k = ReferenceIndex();
  t_ = static_cast<double>(tick_) * impl_->dt;
  sample_.diverged = false;
  Measure(k);
  if (!Control()) return false;
  Truth(k, true);
  const bool stepped = Actuate(TipWrench());
  Score();
  ++tick_;
  t_ = static_cast<double>(tick_) * impl_->dt;
  sample_.diverged = !CheckState(stepped);
  Record();
  if (sample_.diverged) return false;
  if (!loop && static_cast<size_t>(tick_) >= reference_->size()) status_ = Status::kFinished;
  return true;
}

namespace {
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

Session::Status Session::RunToEnd(const std::atomic<bool>* stop,
                                  const std::function<void(const Sample&)>& each_tick,
                                  long max_ticks) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuSeconds();
  const long end = max_ticks < 0 ? -1 : tick_ + max_ticks;
  // Headless: duration_s, also when the trajectory loops (the GUI's Step() loop wraps it).
  while (static_cast<size_t>(tick_) < reference_->size() && !(stop && stop->load()) &&
         tick_ != end && Step()) {
    if (each_tick) each_tick(sample_);
  }
  if (status_ == Status::kRunning && static_cast<size_t>(tick_) >= reference_->size())
    status_ = Status::kFinished;
  metrics_.cpu_time_s += ThreadCpuSeconds() - cpu0;
  metrics_.real_time_factor_cpu =
      metrics_.cpu_time_s > 0.0 ? metrics_.sim_time_s / metrics_.cpu_time_s : 0.0;
  metrics_.wall_time_s +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  metrics_.real_time_factor =
      metrics_.wall_time_s > 0.0 ? metrics_.sim_time_s / metrics_.wall_time_s : 0.0;
  return status_;
}

void Session::StartNextPass() {
  passes_.push_back({metrics_, learning_.result()});
  controller_->KeepLearningAtReset();
  Reset();
}

}  // namespace armlab::sim
