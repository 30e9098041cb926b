// Building a session: the arm, the reference (built or shared), the plant, the disturbances,
// the controller with the scenario's gains; and Reset() back to t = 0.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <random>
#include <type_traits>

#include "app/lab/session.h"
#include "app/lab/session_impl.h"
#include "engine/model/dynamics.h"
#include "engine/model/r7_mapping.h"
#include "engine/plant/bullet_plant.h"

namespace armlab::sim {

double InertiaScaleOf(const ArmModel& scaled, const ArmModel& base) {
  if (scaled.bodies.size() != base.bodies.size() || scaled.dof() != base.dof()) return 0.0;
  // The same arm: joints, frames and gravity equal (so that kinematics are shared and f, G and
  // the inverse dynamics scale by s).
  if (scaled.gravity != base.gravity || scaled.tip_frame != base.tip_frame ||
      scaled.frames.size() != base.frames.size()) {
    return 0.0;
  }
  for (size_t i = 0; i < base.joints.size(); ++i) {
    const Joint &a = scaled.joints[i], &b = base.joints[i];
    if (a.type != b.type || a.axis != b.axis || !a.origin.isApprox(b.origin, 0.0)) return 0.0;
  }
  for (size_t i = 0; i < base.frames.size(); ++i) {
    const Frame &a = scaled.frames[i], &b = base.frames[i];
    if (a.body != b.body || !a.placement.isApprox(b.placement, 0.0)) return 0.0;
  }
  double s = 0.0;
  for (size_t i = 0; i < base.bodies.size() && s == 0.0; ++i) {
    if (base.bodies[i].mass > 0.0) s = scaled.bodies[i].mass / base.bodies[i].mass;
  }
  if (!(s > 0.0)) return 0.0;
  // The products ScaleInertia(base, s) forms, compared exactly.
  for (size_t i = 0; i < base.bodies.size(); ++i) {
    const Body &a = scaled.bodies[i], &b = base.bodies[i];
    if (a.mass != b.mass * s || a.inertia != b.inertia * s || a.com != b.com) return 0.0;
  }
  return s;
}

Eigen::VectorXd Resized(const Eigen::VectorXd& v, int n, double fill) {
  if (v.size() == n) return v;
  if (v.size() == 1) return Eigen::VectorXd::Constant(n, v[0]);
  return Eigen::VectorXd::Constant(n, fill);
}

std::shared_ptr<const Reference> BuildSharedReference(const Scenario& scenario,
                                                      const std::atomic<bool>* stop) {
  const ArmModel model = LoadScenarioModel(scenario);
  return std::make_shared<const Reference>(BuildReference(scenario, model, stop));
}

Session::Session(const Scenario& scenario, const SessionOptions& options)
    : Session(scenario, nullptr, options) {}

Session::Session(const Scenario& scenario, std::shared_ptr<const Reference> reference,
                 const SessionOptions& options)
    : scenario_(scenario), options_(options), impl_(std::make_unique<Impl>()) {
  ArmModel model = LoadScenarioModel(scenario_);
  true_model_ = std::make_unique<ArmModel>(std::move(model));
  const int n = true_model_->dof();
  if (reference) {
    // A shared reference must be the one this scenario would build (same arm, rate, length).
    const double dt = 1.0 / scenario_.rates.control_hz;
    if (reference->size() == 0 || reference->q[0].size() != n ||
        std::abs(reference->dt - dt) > 1e-12 * dt ||
        reference->size() != static_cast<size_t>(std::llround(scenario_.duration_s / dt))) {
      throw ScenarioError(scenario_.path +
                          ": the shared reference was built for another arm, rate or duration");
    }
    reference_ = std::move(reference);
  } else {
    reference_ =
        std::make_shared<const Reference>(BuildReference(scenario_, *true_model_, options.stop));
  }
  if (reference_->size() == 0)
    throw ScenarioError(scenario_.path + ": duration_s shorter than one tick");

  Disturbances& d = disturbances_ = scenario_.disturbances;
  d.coulomb_Nm = Resized(d.coulomb_Nm, n, 0.0);
  d.viscous_Nms = Resized(d.viscous_Nms, n, 0.0);
  d.tau_amp_Nm = Resized(d.tau_amp_Nm, n, 0.0);
  d.tau_freq_rad_s = Resized(d.tau_freq_rad_s, n, 1.0);
  d.tau_phase_rad = Resized(d.tau_phase_rad, n, 0.0);

  Impl& m = *impl_;
  m.dt = reference_->dt;
  m.gravity_dir = true_model_->gravity.normalized();
  PlantOptions po;
  po.dt = m.dt;
  po.substeps = scenario_.rates.substeps;
  po.max_speed = scenario_.max_speed_rad_s;
  if (!scenario_.rates.integrator.empty() &&
      !ParseIntegrator(scenario_.rates.integrator, &po.integrator)) {
    throw ScenarioError(scenario_.path + ": field 'rates.integrator': unknown integrator '" +
                        scenario_.rates.integrator + "' (known: rk4, euler)");
  }
  m.plant = std::make_unique<BulletPlant>(*true_model_, po);
  m.plant->SetFriction(d.coulomb_Nm, d.viscous_Nms);
  // The interactive force starts as the scenario's step force.
  if (d.force_step.magnitude_N > 0) tip_force_.magnitude_N = d.force_step.magnitude_N;
  tip_force_.along_gravity = d.force_step.along_gravity;
  if (d.force_step.direction.norm() > 1e-9) tip_force_.direction = d.force_step.direction;
  if (std::isfinite(d.force_step.duration_s) && d.force_step.duration_s > 0) {
    tip_force_.duration_s = d.force_step.duration_s;
  }
  UpdateTipForce();
  m.data = std::make_unique<ArmData>(*true_model_);
  m.x.q = m.x.qd = Eigen::VectorXd::Zero(n);
  m.ref.q = m.ref.qd = m.ref.qdd = Eigen::VectorXd::Zero(n);
  m.tau_applied = m.tau_ext = m.e_dot = m.xi1 = m.xi2 = m.qdd = m.q_mid = m.qd_mid = m.zero =
      Eigen::VectorXd::Zero(n);

  sample_.Resize(n);
  metrics_.joint_rms_rad = metrics_.peak_torque_Nm = Eigen::VectorXd::Zero(n);
  metrics_.ndo_error_rms_Nm = metrics_.rho_lumped_rms_Nm = Eigen::VectorXd::Zero(n);

  layout_ = MakeLayout(n);
  events_.Configure(scenario_.events, m.dt);
  const size_t capacity = options_.log_capacity ? options_.log_capacity : reference_->size();
  log_.Configure(static_cast<int>(layout_.names.size()), capacity, options_.log_ring);

  uncertainty_ = scenario_.model_uncertainty;
  nominal_model_ = std::make_unique<ArmModel>(ScaleInertia(*true_model_, 1.0 + uncertainty_));
  BuildController(scenario_.controller.name, scenario_.controller.gain_set, nullptr);
  ++params_version_;
  // Every scenario override must name a gain of the scenario's controller, of its kind.
  auto apply = [&](const std::string& name, auto value) {
    if (FindParam(name.c_str()) < 0) {
      std::string known;
      for (const auto& p : params_) known += (known.empty() ? "" : ", ") + p.name;
      throw ScenarioError(scenario_.path + ": field 'controller.gains." + name +
                          "': not a gain of controller " + controller_name_ +
                          " (its gains: " + known + ")");
    }
    try {
      if constexpr (std::is_same_v<decltype(value), double>) {
        SetParam(name, value);
      } else {
        SetParamText(name, value);
      }
    } catch (const ScenarioError& e) {
      throw ScenarioError(scenario_.path + ": field 'controller.gains." + name + "': " + e.what());
    }
  };
  for (const auto& [name, value] : scenario_.controller.gains) apply(name, value);
  for (const auto& [name, text] : scenario_.controller.gain_texts) apply(name, text);
  Reset();
}

Session::~Session() = default;

int Session::dof() const { return true_model_->dof(); }

LearningPath Session::LearningPathOf(int count) const {
  const Impl& m = *impl_;
  LearningPath p;
  const size_t N = reference_->size();
  if (N == 0 || count <= 0 || !m.controller_model) return p;
  const Disturbances& d = disturbances_;
  const int n = dof();
  ArmData nominal(*m.controller_model), truth(*true_model_);
  for (int i = 0; i < count; ++i) {
    const size_t k = count > 1
                         ? static_cast<size_t>(std::lround(
                               static_cast<double>(i) * static_cast<double>(N - 1) / (count - 1)))
                         : N / 2;
    const Eigen::VectorXd& q = reference_->q[reference_->Sample(k)];
    const Eigen::VectorXd& qd = reference_->qd[reference_->Sample(k)];
    const Eigen::VectorXd& qdd = reference_->qdd[reference_->Sample(k)];
    ComputeKinematicTerms(*m.controller_model, nominal, q, false);
    Eigen::VectorXd fn = MCGProduct(*m.controller_model, nominal, qd, qd, qdd);
    ComputeKinematicTerms(*true_model_, truth, q, false);
    Eigen::VectorXd f = MCGProduct(*true_model_, truth, qd, qd, qdd);
    for (int j = 0; j < n; ++j) {
      const double c = j < d.coulomb_Nm.size() ? d.coulomb_Nm[j] : 0.0;
      const double v = j < d.viscous_Nms.size() ? d.viscous_Nms[j] : 0.0;
      f[j] += c * (qd[j] > 0 ? 1.0 : qd[j] < 0 ? -1.0 : 0.0) + v * qd[j];
    }
    p.q.push_back(q);
    p.qd.push_back(qd);
    p.xi1.push_back(qdd);
    p.xi2.push_back(qd);
    p.f_nominal.push_back(std::move(fn));
    p.f.push_back(std::move(f));
  }
  return p;
}

void Session::Reset() {
  Impl& m = *impl_;
  const int n = dof();
  t_ = 0.0;
  tick_ = 0;
  status_ = Status::kRunning;
  const Eigen::VectorXd q0 = reference_->q[0] + Resized(scenario_.initial_offset_rad, n, 0.0);
  m.plant->Reset(q0, reference_->qd[0]);
  m.x.q = q0;
  m.x.qd = reference_->qd[0];
  ApplyPendingParams();
  controller_->Reset(m.x.q, m.x.qd);
  // learning.svg's series: every 10th tick, sparser past 6000 points (a long run's plot
  // series do not grow with it; the per-window figures of metrics.json are unchanged).
  const size_t ticks = reference_->size();
  const int learning_stride = static_cast<int>(std::max<size_t>(10, (ticks + 5999) / 6000));
  // metrics.json's learning windows: 1 s each up to 600 s of run; a longer run widens them to
  // a whole number of seconds, at most 600 windows (its metrics.json does not grow with it).
  const double window_s = std::max(1.0, std::ceil(static_cast<double>(ticks) * m.dt / 600.0));
  learning_.Reset(m.dt, window_s, ticks, learning_stride, LearningPathOf(kLearningPathSamples));
  // The record shows the initial state at once (t = 0, the arm at q0 on the path, nothing
  // applied yet), before any Step(): a paused GUI draws it. Before the seed: the run's noise
  // sequence is the same as without it.
  sample_.Resize(n);
  sample_.w_norm_M = sample_.w_norm_C = sample_.w_norm_G = sample_.w_norm_F = 0.0;
  sample_.f_ext_N.setZero();
  sample_.f_link_N.setZero();
  sample_.p_link_m.setZero();
  sample_.link_body = -1.0;
  sample_.diverged = sample_.saturated = false;
  Measure(0);
  Truth(0, false);
  m.rng.seed(disturbances_.seed);
  m.normal.reset();
  m.step_until = -1.0;
  m.impulse_tick = -1;
  events_.Reset();
  log_.Clear();
  if (options_.log_observer) options_.log_observer->OnReset();
  m.scores.Reset(n, &metrics_);
}

}  // namespace armlab::sim
