// The session's disturbances: friction, joint torque, noise, the interactive tip force and its
// one-shot injections, and the mouse perturbation's spring.
#include <algorithm>
#include <cmath>

#include "app/lab/session.h"
#include "app/lab/session_impl.h"
#include "engine/plant/bullet_plant.h"

namespace armlab::sim {

const char* ToString(DisturbanceField f) {
  const size_t i = static_cast<size_t>(f);
  return i < static_cast<size_t>(DisturbanceField::kCount) ? ui::kDisturbanceInfo[i].name : "?";
}

void Session::SetDisturbances(const Disturbances& src) {
  const int n = dof();
  Disturbances d = src;
  d.coulomb_Nm = Resized(d.coulomb_Nm, n, 0.0);
  d.viscous_Nms = Resized(d.viscous_Nms, n, 0.0);
  d.tau_amp_Nm = Resized(d.tau_amp_Nm, n, 0.0);
  d.tau_freq_rad_s = Resized(d.tau_freq_rad_s, n, 1.0);
  d.tau_phase_rad = Resized(d.tau_phase_rad, n, 0.0);
  disturbances_ = std::move(d);
  impl_->plant->SetFriction(disturbances_.coulomb_Nm, disturbances_.viscous_Nms);
  UpdateTipForce();
}

void Session::SetDisturbance(DisturbanceField f, double v) {
  using F = DisturbanceField;
  if (!std::isfinite(v)) return;
  Disturbances& d = disturbances_;
  TipForce& tf = tip_force_;
  switch (f) {
    case F::kCoulomb:
      d.coulomb_Nm.setConstant(v);
      impl_->plant->SetFriction(d.coulomb_Nm, d.viscous_Nms);
      break;
    case F::kViscous:
      d.viscous_Nms.setConstant(v);
      impl_->plant->SetFriction(d.coulomb_Nm, d.viscous_Nms);
      break;
    case F::kSineAmplitude:
      d.tau_amp_Nm.setConstant(v);
      break;
    case F::kSineFrequency:
      d.tau_freq_rad_s.setConstant(v);
      break;
    case F::kTorqueNoise:
      d.torque_noise_Nm = std::max(0.0, v);
      break;
    case F::kQNoise:
      d.q_noise_rad = std::max(0.0, v);
      break;
    case F::kForceMagnitude:
      tf.magnitude_N = v;
      break;
    case F::kForceAlongGravity:
      tf.along_gravity = v != 0.0;
      break;
    case F::kForceDirX:
    case F::kForceDirY:
    case F::kForceDirZ:
      tf.direction[static_cast<int>(f) - static_cast<int>(F::kForceDirX)] = v;
      break;
    case F::kForceDuration:
      tf.duration_s = std::max(0.0, v);
      break;
    case F::kImpulse:
      tf.impulse_Ns = v;
      break;
    case F::kForceHeld:
      tf.held = v != 0.0;
      break;
    case F::kGrabStiffness:
      grab_.stiffness_N_m = std::max(0.0, v);
      return;
    case F::kCount:
      return;
  }
  UpdateTipForce();
}

double Session::Disturbance(DisturbanceField f) const {
  using F = DisturbanceField;
  const Disturbances& d = disturbances_;
  auto first = [](const Eigen::VectorXd& x) { return x.size() ? x[0] : 0.0; };
  switch (f) {
    case F::kCoulomb:
      return first(d.coulomb_Nm);
    case F::kViscous:
      return first(d.viscous_Nms);
    case F::kSineAmplitude:
      return first(d.tau_amp_Nm);
    case F::kSineFrequency:
      return first(d.tau_freq_rad_s);
    case F::kTorqueNoise:
      return d.torque_noise_Nm;
    case F::kQNoise:
      return d.q_noise_rad;
    case F::kForceMagnitude:
      return tip_force_.magnitude_N;
    case F::kForceAlongGravity:
      return tip_force_.along_gravity ? 1.0 : 0.0;
    case F::kForceDirX:
    case F::kForceDirY:
    case F::kForceDirZ:
      return tip_force_.direction[static_cast<int>(f) - static_cast<int>(F::kForceDirX)];
    case F::kForceDuration:
      return tip_force_.duration_s;
    case F::kImpulse:
      return tip_force_.impulse_Ns;
    case F::kForceHeld:
      return tip_force_.held ? 1.0 : 0.0;
    case F::kGrabStiffness:
      return grab_.stiffness_N_m;
    case F::kCount:
      break;
  }
  return 0.0;
}

// The one place the interactive force's direction is computed.
void Session::UpdateTipForce() {
  const TipForce& tf = tip_force_;
  force_unit_ = tf.along_gravity || tf.direction.norm() < 1e-9
                    ? Eigen::Vector3d(true_model_->gravity.normalized())
                    : Eigen::Vector3d(tf.direction.normalized());
  disturbances_.held_force_N =
      tf.held ? Eigen::Vector3d(tf.magnitude_N * force_unit_) : Eigen::Vector3d::Zero();
}

void Session::SetInjectedTorque(const Eigen::VectorXd& tau_Nm) {
  if (tau_Nm.size() == dof()) {
    impl_->inject_tau = tau_Nm;
  } else {
    impl_->inject_tau.resize(0);
  }
}

void Session::SetInjectedTipForce(const Eigen::Vector3d& f_N) { impl_->inject_force = f_N; }

void Session::InjectImpulse() { InjectImpulse(tip_force_.impulse_Ns * force_unit_); }

void Session::InjectForceStep() {
  InjectForceStep(tip_force_.magnitude_N * force_unit_, tip_force_.duration_s);
}

void Session::InjectImpulse(const Eigen::Vector3d& impulse_Ns) {
  impl_->impulse_tick = tick_;
  impl_->impulse_force = impulse_Ns / impl_->dt;
}

void Session::InjectForceStep(const Eigen::Vector3d& force_N, double duration_s) {
  impl_->step_force = force_N;
  impl_->step_until = t_ + duration_s;
}

// `count` samples of the reference evenly spaced in time, with the targets of the learnt model
// (learning.h). Not real-time (Reset only).
bool Session::SetGrab(int body, const Eigen::Vector3d& point, const Eigen::Vector3d& origin,
                      const Eigen::Vector3d& dir) {
  const double len = dir.norm();
  if (body < 0 || body >= static_cast<int>(true_model_->bodies.size()) || !point.allFinite() ||
      !origin.allFinite() || !dir.allFinite() || !(len > 1e-12)) {
    return false;
  }
  grab_.body = body;
  grab_.point = point;
  grab_.origin = origin;
  grab_.dir = dir / len;
  return true;
}

}  // namespace armlab::sim
