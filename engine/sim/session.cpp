#include "engine/sim/session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "engine/model/dynamics.h"
#include "engine/model/r7_mapping.h"
#include "engine/plant/bullet_plant.h"

namespace armlab::sim {

// ---------------------------------------------------------------------------------------- Log

void Log::Configure(int columns, size_t capacity, bool ring) {
  columns_ = columns;
  capacity_ = capacity;
  ring_ = ring;
  data_.assign(static_cast<size_t>(columns) * capacity, 0.0);
  Clear();
}

void Log::Clear() { count_ = head_ = 0; }

double* Log::NewRow() {
  if (capacity_ == 0) return nullptr;
  size_t slot;
  if (count_ < capacity_) {
    slot = (head_ + count_) % capacity_;
    ++count_;
  } else {
    if (!ring_) return nullptr;
    slot = head_;
    head_ = (head_ + 1) % capacity_;
  }
  return data_.data() + slot * static_cast<size_t>(columns_);
}

const double* Log::Row(size_t i) const {
  return data_.data() + ((head_ + i) % capacity_) * static_cast<size_t>(columns_);
}

void Log::WriteCsv(const std::string& path, const std::vector<std::string>& names) const {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  for (size_t c = 0; c < names.size(); ++c) std::fprintf(f, c ? ",%s" : "%s", names[c].c_str());
  std::fputc('\n', f);
  for (size_t i = 0; i < count_; ++i) {
    const double* row = Row(i);
    for (int c = 0; c < columns_; ++c) std::fprintf(f, c ? ",%.10g" : "%.10g", row[c]);
    std::fputc('\n', f);
  }
  if (std::fclose(f) != 0) throw std::runtime_error("cannot write " + path);
}

int LogLayout::Column(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

// ------------------------------------------------------------------------------------ Metrics

std::vector<std::pair<std::string, double>> Metrics::Named() const {
  return {{"mse_x", mse_m2.x()},
          {"mse_y", mse_m2.y()},
          {"mse_z", mse_m2.z()},
          {"rms_x", rms_m.x()},
          {"rms_y", rms_m.y()},
          {"rms_z", rms_m.z()},
          {"max_abs_x", max_abs_m.x()},
          {"max_abs_y", max_abs_m.y()},
          {"max_abs_z", max_abs_m.z()},
          {"max_error", max_error_m},
          {"rms_rotation", rms_rotation_rad},
          {"joint_rms_max", joint_rms_rad.size() ? joint_rms_rad.maxCoeff() : 0.0},
          {"peak_torque", peak_torque_max_Nm},
          {"chatter", chatter_Nm},
          {"wall_time", wall_time_s},
          {"real_time_factor", real_time_factor},
          {"cpu_time", cpu_time_s},
          {"real_time_factor_cpu", real_time_factor_cpu},
          {"sim_time", sim_time_s}};
}

// -------------------------------------------------------------------------------------- Impl

struct Session::Impl {
  std::unique_ptr<BulletPlant> plant;
  Eigen::VectorXd friction_set_c, friction_set_v;  // what the plant has (set on change only)
  std::unique_ptr<ArmData> data;                   // true model workspace (FK of q, true f)
  control::Measured x;
  control::JointReference ref;
  Eigen::VectorXd q_now, qd_now, tau_applied, tau_ext, tau_prev, e, e_dot, xi1, xi2, f_true,
      friction;
  Eigen::VectorXd zero;
  const double* lambda = nullptr;  // the controller's Lambda (for the true f), if it has one
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  // Accumulators.
  Eigen::Vector3d sum_e2 = Eigen::Vector3d::Zero();
  Eigen::VectorXd sum_joint_e2;
  double sum_rot2 = 0.0, sum_chatter = 0.0;
  long chatter_count = 0;
  // One-shot injections.
  double step_until = -1.0;
  Eigen::Vector3d step_force = Eigen::Vector3d::Zero();
  long impulse_tick = -1;
  Eigen::Vector3d impulse_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_dir = Eigen::Vector3d::Zero();
  double dt = 0.001;
};

namespace {

Eigen::VectorXd Resized(const Eigen::VectorXd& v, int n, double fill) {
  if (v.size() == n) return v;
  if (v.size() == 1) return Eigen::VectorXd::Constant(n, v[0]);
  return Eigen::VectorXd::Constant(n, fill);
}

LogLayout MakeLayout(int n) {
  LogLayout L;
  auto& c = L.names;
  c.push_back("time_s");
  auto block = [&](int& first, const char* prefix, const char* unit) {
    first = static_cast<int>(c.size());
    for (int j = 1; j <= n; ++j) c.push_back(std::string(prefix) + std::to_string(j) + unit);
  };
  auto list = [&](int& first, std::initializer_list<const char*> names) {
    first = static_cast<int>(c.size());
    for (const char* s : names) c.push_back(s);
  };
  block(L.q_d, "q_d_", "_rad");
  block(L.q, "q_", "_rad");
  block(L.qd_d, "qd_d_", "_rad_s");
  block(L.qd, "qd_", "_rad_s");
  block(L.e, "e_", "_rad");
  list(L.p_d, {"x_d_m", "y_d_m", "z_d_m"});
  list(L.p, {"x_m", "y_m", "z_m"});
  list(L.quat_d, {"qw_d", "qx_d", "qy_d", "qz_d"});
  list(L.quat, {"qw", "qx", "qy", "qz"});
  list(L.e_p, {"e_x_m", "e_y_m", "e_z_m"});
  list(L.e_rot, {"e_rot_rad"});
  block(L.tau, "tau_", "_Nm");
  block(L.rho_hat, "rho_hat_", "_Nm");
  block(L.rho, "rho_", "_Nm");
  block(L.f_hat, "f_hat_", "_Nm");
  block(L.f, "f_", "_Nm");
  block(L.r, "r_", "_rad_s");
  list(L.w_norm, {"w_norm_M", "w_norm_C", "w_norm_G", "w_norm_F"});
  list(L.f_ext, {"f_ext_x_N", "f_ext_y_N", "f_ext_z_N"});
  c[0] = "time";  // first column `time` (seconds), as PlotJuggler and pandas expect
  return L;
}

void Put(double* row, int first, const Eigen::VectorXd& v, int n) {
  for (int j = 0; j < n; ++j) row[first + j] = j < v.size() ? v[j] : 0.0;
}

}  // namespace

Session::Session(const Scenario& scenario, const SessionOptions& options)
    : scenario_(scenario), options_(options), impl_(std::make_unique<Impl>()) {
  ArmModel model = LoadScenarioModel(scenario_);
  true_model_ = std::make_unique<ArmModel>(std::move(model));
  const int n = true_model_->dof();
  reference_ = BuildReference(scenario_, *true_model_);
  if (reference_.size() == 0)
    throw ScenarioError(scenario_.path + ": duration_s shorter than one tick");

  Disturbances& d = disturbances_ = scenario_.disturbances;
  d.coulomb_Nm = Resized(d.coulomb_Nm, n, 0.0);
  d.viscous_Nms = Resized(d.viscous_Nms, n, 0.0);
  d.tau_amp_Nm = Resized(d.tau_amp_Nm, n, 0.0);
  d.tau_freq_rad_s = Resized(d.tau_freq_rad_s, n, 1.0);
  d.tau_phase_rad = Resized(d.tau_phase_rad, n, 0.0);

  Impl& m = *impl_;
  m.dt = reference_.dt;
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
  m.friction_set_c = d.coulomb_Nm;
  m.friction_set_v = d.viscous_Nms;
  m.plant->SetFriction(d.coulomb_Nm, d.viscous_Nms);
  m.data = std::make_unique<ArmData>(*true_model_);
  m.x.q = m.x.qd = Eigen::VectorXd::Zero(n);
  m.ref.q = m.ref.qd = m.ref.qdd = Eigen::VectorXd::Zero(n);
  m.q_now = m.qd_now = m.tau_applied = m.tau_ext = m.tau_prev = m.e = m.e_dot = m.xi1 = m.xi2 =
      m.f_true = m.friction = m.zero = Eigen::VectorXd::Zero(n);
  m.sum_joint_e2 = Eigen::VectorXd::Zero(n);

  sample_.q_d = sample_.qd_d = sample_.q = sample_.qd = sample_.tau = Eigen::VectorXd::Zero(n);
  metrics_.joint_rms_rad = metrics_.peak_torque_Nm = Eigen::VectorXd::Zero(n);

  layout_ = MakeLayout(n);
  const size_t capacity = options_.log_capacity ? options_.log_capacity : reference_.size();
  log_.Configure(static_cast<int>(layout_.names.size()), capacity, options_.log_ring);

  uncertainty_ = scenario_.model_uncertainty;
  nominal_model_ = std::make_unique<ArmModel>(ScaleInertia(*true_model_, 1.0 + uncertainty_));
  BuildController(scenario_.controller.name, scenario_.controller.gain_set, nullptr);
  // Every scenario override must name a gain of the scenario's controller.
  for (const auto& [name, value] : scenario_.controller.gains) {
    bool found = false;
    std::string known;
    for (const auto& p : controller_->Params()) {
      found = found || p.name == name;
      known += (known.empty() ? "" : ", ") + p.name;
    }
    if (!found) {
      throw ScenarioError(scenario_.path + ": field 'controller.gains." + name +
                          "': not a gain of controller " + controller_name_ +
                          " (its gains: " + known + ")");
    }
    try {
      SetParam(name, value);
    } catch (const ScenarioError& e) {
      throw ScenarioError(scenario_.path + ": field 'controller.gains." + name + "': " + e.what());
    }
  }
  Reset();
}

Session::~Session() = default;

int Session::dof() const { return true_model_->dof(); }

void Session::SetParam(const std::string& name, double value) {
  for (auto& p : controller_->Params()) {
    if (p.name != name) continue;
    if (!(value >= p.min && value <= p.max)) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "value %g out of range [%g, %g]", value, p.min, p.max);
      throw ScenarioError(buf);
    }
    *p.value = value;
    if (p.needs_reset) controller_->Reset(impl_->x.q, impl_->x.qd);
    return;
  }
  throw ScenarioError("controller " + controller_name_ + " has no gain '" + name + "'");
}

void Session::BuildController(const std::string& name, const std::string& gain_set,
                              const std::vector<std::pair<std::string, double>>* carry) {
  std::unique_ptr<control::Controller> c;
  try {
    // Computed torque is the ideal baseline: it gets the exact (true) model.
    const ArmModel& model = name == "ctc" ? *true_model_ : *nominal_model_;
    c = control::MakeController(name, model, gain_set);
  } catch (const std::invalid_argument& e) {
    std::string known;
    for (const auto& k : control::ControllerNames()) known += (known.empty() ? "" : ", ") + k;
    throw ScenarioError(scenario_.path + ": field 'controller.name': unknown controller '" + name +
                        "' (known: " + known + ")");
  }
  auto params = c->Params();
  auto apply = [&](const std::vector<std::pair<std::string, double>>& values) {
    for (const auto& [k, v] : values) {
      for (auto& p : params) {
        if (p.name == k && v >= p.min && v <= p.max) *p.value = v;
      }
    }
  };
  if (carry) apply(*carry);
  controller_ = std::move(c);
  controller_name_ = name;
  gain_set_ = gain_set;
  impl_->lambda = nullptr;
  for (const auto& p : controller_->Params()) {
    if (p.name == "lambda") impl_->lambda = p.value;
  }
  controller_->Reset(impl_->x.q, impl_->x.qd);
}

void Session::SetController(const std::string& name, const std::string& gain_set) {
  // Its gain set's values plus the scenario's overrides that name one of its gains.
  std::vector<std::pair<std::string, double>> overrides = scenario_.controller.gains;
  BuildController(name, gain_set, &overrides);
}

void Session::SetUncertainty(double uncertainty) {
  if (!(uncertainty > -1.0)) throw ScenarioError("model uncertainty must be > -1");
  std::vector<std::pair<std::string, double>> gains;
  for (const auto& p : controller_->Params()) gains.emplace_back(p.name, *p.value);
  auto nominal = std::make_unique<ArmModel>(ScaleInertia(*true_model_, 1.0 + uncertainty));
  std::unique_ptr<control::Controller> old = std::move(controller_);
  std::swap(nominal, nominal_model_);  // the old model outlives the old controller
  BuildController(controller_name_, gain_set_, &gains);
  old.reset();
  uncertainty_ = uncertainty;
}

void Session::InjectImpulse(const Eigen::Vector3d& impulse_Ns) {
  impl_->impulse_tick = tick_;
  impl_->impulse_force = impulse_Ns / impl_->dt;
}

void Session::InjectForceStep(const Eigen::Vector3d& force_N, double duration_s) {
  impl_->step_force = force_N;
  impl_->step_until = t_ + duration_s;
}

void Session::Reset() {
  Impl& m = *impl_;
  const int n = dof();
  t_ = 0.0;
  tick_ = 0;
  status_ = Status::kRunning;
  const Eigen::VectorXd q0 = reference_.q[0] + Resized(scenario_.initial_offset_rad, n, 0.0);
  m.plant->Reset(q0, reference_.qd[0]);
  m.x.q = q0;
  m.x.qd = reference_.qd[0];
  controller_->Reset(m.x.q, m.x.qd);
  m.rng.seed(disturbances_.seed);
  m.normal.reset();
  m.sum_e2.setZero();
  m.sum_joint_e2.setZero();
  m.sum_rot2 = m.sum_chatter = 0.0;
  m.chatter_count = 0;
  m.step_until = -1.0;
  m.impulse_tick = -1;
  m.tau_prev.setZero();
  log_.Clear();
  const Eigen::VectorXd joint_rms = Eigen::VectorXd::Zero(n);
  metrics_ = Metrics();
  metrics_.joint_rms_rad = metrics_.peak_torque_Nm = joint_rms;
}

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

bool Session::Step() {
  if (status_ != Status::kRunning) return false;
  Impl& m = *impl_;
  const int n = dof();
  const bool loop = scenario_.trajectory.loop;
  if (!loop && static_cast<size_t>(tick_) >= reference_.size()) {
    status_ = Status::kFinished;
    return false;
  }
  const size_t k =
      loop ? static_cast<size_t>(tick_) % reference_.size() : static_cast<size_t>(tick_);
  t_ = static_cast<double>(tick_) * m.dt;
  const Disturbances& d = disturbances_;

  // Reference and measurement.
  m.ref.q = reference_.q[k];
  m.ref.qd = reference_.qd[k];
  m.ref.qdd = reference_.qdd[k];
  m.q_now = m.plant->state().q;  // copies: the plant state moves on in Step()
  m.qd_now = m.plant->state().qd;
  const Eigen::VectorXd& q = m.q_now;
  const Eigen::VectorXd& qd = m.qd_now;
  m.x.t = t_;
  m.x.q = q;
  m.x.qd = qd;
  if (d.q_noise_rad > 0.0) {
    for (int j = 0; j < n; ++j) m.x.q[j] += d.q_noise_rad * m.normal(m.rng);
  }

  // Control.
  const Eigen::VectorXd& tau = controller_->Update(m.x, m.ref, m.dt);
  for (int j = 0; j < n; ++j) {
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

  // Errors and the true f(x) = M xi1 + C xi2 + G + F (true model), for the logs.
  m.e = m.ref.q - q;
  m.e_dot = m.ref.qd - qd;
  const double lambda = m.lambda ? *m.lambda : 0.0;
  m.xi1 = m.ref.qdd + lambda * m.e_dot;
  m.xi2 = m.ref.qd + lambda * m.e;
  for (int j = 0; j < n; ++j) {
    const double s = qd[j] > 0.0 ? 1.0 : (qd[j] < 0.0 ? -1.0 : 0.0);
    m.friction[j] = d.coulomb_Nm[j] * s + d.viscous_Nms[j] * qd[j];
  }
  const Eigen::MatrixXd& M = MassMatrix(*true_model_, *m.data, q);
  m.f_true.noalias() = M * m.xi1;
  const Eigen::MatrixXd& C = CoriolisMatrix(*true_model_, *m.data, q, qd);
  m.f_true.noalias() += C * m.xi2;
  m.f_true += GravityTorques(*true_model_, *m.data, q);
  m.f_true += m.friction;
  const Eigen::Isometry3d& T = TipPose(*true_model_, *m.data, q);

  // Tip force this tick: scheduled step, held force, injected step, injected impulse.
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

  // Plant.
  m.tau_applied = tau;
  if (d.torque_noise_Nm > 0.0) {
    for (int j = 0; j < n; ++j) m.tau_applied[j] += d.torque_noise_Nm * m.normal(m.rng);
  }
  if (d.coulomb_Nm != m.friction_set_c || d.viscous_Nms != m.friction_set_v) {
    m.friction_set_c = d.coulomb_Nm;  // same size: no allocation
    m.friction_set_v = d.viscous_Nms;
    m.plant->SetFriction(d.coulomb_Nm, d.viscous_Nms);
  }
  // tau_d is held over the control period at its midpoint value (second-order accurate).
  const double t_mid = t_ + 0.5 * m.dt;
  for (int j = 0; j < n; ++j) {
    m.tau_ext[j] = d.tau_amp_Nm[j] * std::sin(d.tau_freq_rad_s[j] * t_mid + d.tau_phase_rad[j]);
  }
  m.plant->SetJointDisturbance(m.tau_ext);
  m.plant->SetFrameWrench(-1, f_tip);
  const bool stepped = m.plant->Step(m.tau_applied);

  // Metrics (scored at t_k on the true state, before this tick's action).
  const Eigen::Vector3d e_p = reference_.p[k] - T.translation();
  const Eigen::Quaterniond R_act(T.linear());
  const double e_rot = LogSO3(reference_.R[k].toRotationMatrix() * T.linear().transpose()).norm();
  Metrics& mt = metrics_;
  mt.ticks = tick_ + 1;
  const double inv_n = 1.0 / static_cast<double>(mt.ticks);
  m.sum_e2 += e_p.cwiseAbs2();
  mt.mse_m2 = m.sum_e2 * inv_n;  // Eq. 54
  mt.rms_m = mt.mse_m2.cwiseSqrt();
  mt.max_abs_m = mt.max_abs_m.cwiseMax(e_p.cwiseAbs());
  mt.max_error_m = std::max(mt.max_error_m, e_p.norm());
  m.sum_rot2 += e_rot * e_rot;
  mt.rms_rotation_rad = std::sqrt(m.sum_rot2 * inv_n);
  m.sum_joint_e2 += m.e.cwiseAbs2();
  mt.joint_rms_rad = (m.sum_joint_e2 * inv_n).cwiseSqrt();
  mt.peak_torque_Nm = mt.peak_torque_Nm.cwiseMax(tau.cwiseAbs());
  mt.peak_torque_max_Nm = mt.peak_torque_Nm.maxCoeff();
  if (tick_ > 0) {
    m.sum_chatter += (tau - m.tau_prev).cwiseAbs().sum() / n;
    ++m.chatter_count;
    mt.chatter_Nm = m.sum_chatter / static_cast<double>(m.chatter_count);
  }
  m.tau_prev = tau;
  mt.sim_time_s = static_cast<double>(mt.ticks) * m.dt;

  // Sample and log row.
  sample_.t = t_;
  sample_.q_d = m.ref.q;
  sample_.qd_d = m.ref.qd;
  sample_.q = q;
  sample_.qd = qd;
  sample_.tau = tau;
  sample_.p_d = reference_.p[k];
  sample_.p = T.translation();
  sample_.R_d = reference_.R[k];
  sample_.R = R_act;
  sample_.f_ext_N = f_tip;
  if (double* row = log_.NewRow()) {
    const LogLayout& L = layout_;
    row[L.time] = t_;
    Put(row, L.q_d, m.ref.q, n);
    Put(row, L.q, q, n);
    Put(row, L.qd_d, m.ref.qd, n);
    Put(row, L.qd, qd, n);
    Put(row, L.e, m.e, n);
    for (int i = 0; i < 3; ++i) {
      row[L.p_d + i] = reference_.p[k][i];
      row[L.p + i] = T.translation()[i];
      row[L.e_p + i] = e_p[i];
      row[L.f_ext + i] = f_tip[i];
    }
    const Eigen::Quaterniond& Rd = reference_.R[k];
    row[L.quat_d] = Rd.w(), row[L.quat_d + 1] = Rd.x(), row[L.quat_d + 2] = Rd.y(),
    row[L.quat_d + 3] = Rd.z();
    row[L.quat] = R_act.w(), row[L.quat + 1] = R_act.x(), row[L.quat + 2] = R_act.y(),
    row[L.quat + 3] = R_act.z();
    row[L.e_rot] = e_rot;
    Put(row, L.tau, tau, n);
    Put(row, L.rho_hat, diag.rho_hat, n);
    Put(row, L.rho, m.plant->state().rho, n);
    Put(row, L.f_hat, diag.f_hat, n);
    Put(row, L.f, m.f_true, n);
    Put(row, L.r, diag.r, n);
    row[L.w_norm] = diag.w_norm_M;
    row[L.w_norm + 1] = diag.w_norm_C;
    row[L.w_norm + 2] = diag.w_norm_G;
    row[L.w_norm + 3] = diag.w_norm_F;
  }
  ++tick_;
  t_ = static_cast<double>(tick_) * m.dt;

  // The state the plant reached: a NaN or a runaway speed stops the run here.
  if (!stepped) {
    const char* why = m.plant->state().divergence_reason;
    Diverge(why && *why ? why : "the plant refused the step", -1);
    return false;
  }
  const Eigen::VectorXd& q1 = m.plant->state().q;
  const Eigen::VectorXd& qd1 = m.plant->state().qd;
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(q1[j]) || !std::isfinite(qd1[j])) {
      Diverge("joint state not finite", j);
      return false;
    }
    if (std::abs(qd1[j]) > scenario_.max_speed_rad_s) {
      Diverge("runaway joint speed", j);
      return false;
    }
  }
  if (!loop && static_cast<size_t>(tick_) >= reference_.size()) status_ = Status::kFinished;
  return true;
}

namespace {
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

Session::Status Session::RunToEnd() {
  const auto start = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuSeconds();
  while (Step()) {
  }
  metrics_.cpu_time_s = ThreadCpuSeconds() - cpu0;
  metrics_.real_time_factor_cpu =
      metrics_.cpu_time_s > 0.0 ? metrics_.sim_time_s / metrics_.cpu_time_s : 0.0;
  metrics_.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  metrics_.real_time_factor =
      metrics_.wall_time_s > 0.0 ? metrics_.sim_time_s / metrics_.wall_time_s : 0.0;
  return status_;
}

std::string MetricsJson(const Session& s) {
  nlohmann::ordered_json j;
  const Metrics& m = s.metrics();
  j["scenario"] = s.scenario().name;
  j["controller"] = s.controller_name();
  j["status"] = s.status() == Session::Status::kDiverged   ? "diverged"
                : s.status() == Session::Status::kFinished ? "finished"
                                                           : "running";
  if (m.diverged) j["message"] = m.message;
  j["ticks"] = m.ticks;
  for (const auto& [name, value] : m.Named()) j[name] = value;
  j["joint_rms_rad"] =
      std::vector<double>(m.joint_rms_rad.data(), m.joint_rms_rad.data() + m.joint_rms_rad.size());
  j["peak_torque_Nm"] = std::vector<double>(m.peak_torque_Nm.data(),
                                            m.peak_torque_Nm.data() + m.peak_torque_Nm.size());
  j["ik_max_position_error_m"] = s.reference().ik_max_position_error_m;
  j["ik_max_rotation_error_rad"] = s.reference().ik_max_rotation_error_rad;
  j["ik_time_s"] = s.reference().ik_time_s;
  j["reference_outside_limits_rad"] = s.reference().outside_limits_rad;
  j["units"] = {{"mse", "m^2 (Eq. 54: sum e^2 / n per Cartesian axis)"},
                {"rms", "m"},
                {"max_abs", "m"},
                {"max_error", "m (max Euclidean tip position error)"},
                {"rms_rotation", "rad"},
                {"joint_rms_max", "rad"},
                {"peak_torque", "N m"},
                {"chatter", "N m per tick: mean over ticks of mean_j |tau_j(k) - tau_j(k-1)|"},
                {"wall_time", "s (stepping only, the reference IK excluded)"},
                {"real_time_factor", "sim time / wall time"},
                {"cpu_time", "s (thread CPU time in Step())"},
                {"real_time_factor_cpu", "sim time / CPU time"}};
  return j.dump(2) + "\n";
}

std::vector<std::string> CheckExpectations(const Scenario& scenario, const Metrics& metrics) {
  std::vector<std::string> out;
  const auto named = metrics.Named();
  for (const auto& x : scenario.expect) {
    for (const auto& [name, value] : named) {
      if (name != x.metric) continue;
      const bool ok = x.is_max ? value <= x.bound : value >= x.bound;
      if (!ok) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "%s = %.4g %s %.4g (expect.%s_%s)", name.c_str(), value,
                      x.is_max ? ">" : "<", x.bound, name.c_str(), x.is_max ? "max" : "min");
        out.emplace_back(buf);
      }
    }
  }
  return out;
}

}  // namespace armlab::sim
