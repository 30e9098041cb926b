#include "engine/sim/session.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <type_traits>

#include "engine/model/dynamics.h"
#include "engine/model/r7_mapping.h"
#include "engine/plant/bullet_plant.h"
#include "engine/sim/number_format.h"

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
  // 1 MiB buffer: a run's 11 MB log in ~11 write calls instead of ~2,700 of 4 KiB.
  std::vector<char> buffer(size_t{1} << 20);
  std::setvbuf(f, buffer.data(), _IOFBF, buffer.size());
  WriteCsvHeader(f, names);
  for (size_t i = 0; i < count_; ++i) WriteCsvRow(f, Row(i), columns_);
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed) throw std::runtime_error("cannot write " + path);
}

void WriteCsvHeader(std::FILE* f, const std::vector<std::string>& names) {
  for (size_t c = 0; c < names.size(); ++c) std::fprintf(f, c ? ",%s" : "%s", names[c].c_str());
  std::fputc('\n', f);
}

// 10 significant digits per value (number_format.h: the former %.10g precision at a fraction
// of printf's or the shortest round-trip's cost); one fwrite per row into the FILE's buffer.
void WriteCsvRow(std::FILE* f, const double* row, int columns) {
  char buf[32 * 64];
  char* p = buf;
  char* const end = buf + sizeof buf;
  for (int c = 0; c < columns; ++c) {
    if (end - p < 32) {
      std::fwrite(buf, 1, static_cast<size_t>(p - buf), f);
      p = buf;
    }
    if (c) *p++ = ',';
    p = WriteSignificant(p, row[c]);
  }
  *p++ = '\n';
  std::fwrite(buf, 1, static_cast<size_t>(p - buf), f);
}

int LogLayout::Column(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

// ------------------------------------------------------------------------------------ Metrics

namespace {

// The one list of the scalar metrics: name (metrics.json, expect blocks), unit, value.
struct MetricEntry {
  const char* name;
  const char* unit;  // nullptr: listed without a unit entry
  double (*get)(const Metrics&);
};
constexpr MetricEntry kMetrics[] = {
    {"mse_x", "m^2 (Eq. 54: sum e^2 / n per Cartesian axis)",
     [](const Metrics& m) { return m.mse_m2.x(); }},
    {"mse_y", nullptr, [](const Metrics& m) { return m.mse_m2.y(); }},
    {"mse_z", nullptr, [](const Metrics& m) { return m.mse_m2.z(); }},
    {"rms_x", "m", [](const Metrics& m) { return m.rms_m.x(); }},
    {"rms_y", nullptr, [](const Metrics& m) { return m.rms_m.y(); }},
    {"rms_z", nullptr, [](const Metrics& m) { return m.rms_m.z(); }},
    {"max_abs_x", "m", [](const Metrics& m) { return m.max_abs_m.x(); }},
    {"max_abs_y", nullptr, [](const Metrics& m) { return m.max_abs_m.y(); }},
    {"max_abs_z", nullptr, [](const Metrics& m) { return m.max_abs_m.z(); }},
    {"max_error", "m (max Euclidean tip position error)",
     [](const Metrics& m) { return m.max_error_m; }},
    {"rms_rotation", "rad", [](const Metrics& m) { return m.rms_rotation_rad; }},
    {"joint_rms_max", "rad",
     [](const Metrics& m) { return m.joint_rms_rad.size() ? m.joint_rms_rad.maxCoeff() : 0.0; }},
    {"peak_torque", "N m", [](const Metrics& m) { return m.peak_torque_max_Nm; }},
    {"chatter", "N m per tick: mean over ticks of mean_j |tau_j(k) - tau_j(k-1)|",
     [](const Metrics& m) { return m.chatter_Nm; }},
    {"wall_time", "s (stepping only, the reference IK excluded)",
     [](const Metrics& m) { return m.wall_time_s; }},
    {"real_time_factor", "sim time / wall time",
     [](const Metrics& m) { return m.real_time_factor; }},
    {"cpu_time", "s (thread CPU time in Step())", [](const Metrics& m) { return m.cpu_time_s; }},
    {"real_time_factor_cpu", "sim time / CPU time",
     [](const Metrics& m) { return m.real_time_factor_cpu; }},
    {"sim_time", nullptr, [](const Metrics& m) { return m.sim_time_s; }},
};

}  // namespace

std::vector<std::pair<std::string, double>> Metrics::Named() const {
  std::vector<std::pair<std::string, double>> out;
  for (const MetricEntry& e : kMetrics) out.emplace_back(e.name, e.get(*this));
  return out;
}

std::vector<std::pair<std::string, std::string>> Metrics::Units() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const MetricEntry& e : kMetrics) {
    if (!e.unit) continue;
    std::string name = e.name;  // "mse_x" -> "mse" (the unit of the three axes)
    if (name.size() > 2 && name.compare(name.size() - 2, 2, "_x") == 0)
      name.resize(name.size() - 2);
    out.emplace_back(name, e.unit);
  }
  return out;
}

// -------------------------------------------------------------------------------------- Impl

struct Session::Impl {
  std::unique_ptr<BulletPlant> plant;
  std::unique_ptr<ArmData> data;               // true model workspace (FK of q, true f)
  const ArmModel* controller_model = nullptr;  // the model the controller was built on
  std::unique_ptr<ArmData> controller_data;    // its workspace (for rho_lumped)
  // s > 0 when controller_model is the true model with every mass and inertia times s
  // (ScaleInertia): then its M, C, G and inverse dynamics are s times the true ones, and
  // rho_lumped and the true f need no second model pass. 0: any other model.
  double controller_scale = 0.0;
  control::Measured x;
  control::JointReference ref;
  Eigen::VectorXd tau_applied, tau_ext, tau_prev, e_dot, xi1, xi2, qdd, q_mid, qd_mid;
  Eigen::VectorXd zero;
  const double* lambda = nullptr;  // the controller's Lambda (for the true f), if it has one
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  // Accumulators.
  Eigen::Vector3d sum_e2 = Eigen::Vector3d::Zero();
  Eigen::VectorXd sum_joint_e2;
  double sum_rot2 = 0.0, sum_chatter = 0.0;
  long chatter_count = 0;
  Eigen::VectorXd sum_ndo_err2, sum_lumped2;  // after Metrics::kNdoSettle_s
  long ndo_count = 0;
  // One-shot injections.
  double step_until = -1.0;
  Eigen::Vector3d step_force = Eigen::Vector3d::Zero();
  long impulse_tick = -1;
  Eigen::Vector3d impulse_force = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_dir = Eigen::Vector3d::Zero();
  int grab_wrench_body = -1;  // the body the grab spring's wrench was set on last (not the tip's)
  double dt = 0.001;
};

namespace {

// s when `scaled` is `base` with every body's mass and inertia times s > 0 (ScaleInertia) and
// nothing else changed; 0 otherwise (or for a massless arm).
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

}  // namespace

LogLayout MakeLayout(int n) {
  LogLayout L;
  L.channels = RecordChannels(n);
  for (const Channel& c : L.channels) L.names.push_back(c.name);
  auto first = [&](const char* key) {
    for (size_t i = 0; i < L.channels.size(); ++i) {
      if (L.channels[i].key == key) return static_cast<int>(i);
    }
    return -1;
  };
  L.time = first("t");
  L.q_d = first("q_d"), L.q = first("q"), L.qd_d = first("qd_d"), L.qd = first("qd");
  L.e = first("e"), L.p_d = first("p_d"), L.p = first("p"), L.quat_d = first("R_d");
  L.quat = first("R"), L.e_p = first("e_p"), L.e_rot = first("e_rot"), L.tau = first("tau");
  L.rho_hat = first("rho_hat"), L.rho_lumped = first("rho_lumped"), L.rho = first("rho"),
  L.f_hat = first("f_hat");
  L.f = first("f"), L.r = first("r"), L.w_norm = first("w_norm"), L.f_ext = first("f_ext");
  return L;
}

const char* ToString(ParamStatus status) {
  switch (status) {
    case ParamStatus::kApplied:
      return "applied";
    case ParamStatus::kClamped:
      return "clamped";
    case ParamStatus::kDeferred:
      return "at the next reset";
    case ParamStatus::kRejected:
      break;
  }
  return "rejected";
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
  m.tau_applied = m.tau_ext = m.tau_prev = m.e_dot = m.xi1 = m.xi2 = m.qdd = m.q_mid = m.qd_mid =
      m.zero = Eigen::VectorXd::Zero(n);
  m.sum_joint_e2 = m.sum_ndo_err2 = m.sum_lumped2 = Eigen::VectorXd::Zero(n);

  sample_.Resize(n);
  metrics_.joint_rms_rad = metrics_.peak_torque_Nm = Eigen::VectorXd::Zero(n);
  metrics_.ndo_error_rms_Nm = metrics_.rho_lumped_rms_Nm = Eigen::VectorXd::Zero(n);

  layout_ = MakeLayout(n);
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

int Session::FindParam(const char* name) const {
  for (size_t i = 0; i < params_.size(); ++i) {
    if (params_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

void Session::SetParam(const std::string& name, double value) {
  const int i = FindParam(name.c_str());
  if (i < 0) throw ScenarioError("controller " + controller_name_ + " has no gain '" + name + "'");
  const control::ParamInfo& p = params_[static_cast<size_t>(i)];
  std::string why;
  if (!control::CheckParamValue(p, value, &why)) throw ScenarioError(why);
  *p.value = value;
  pending_[static_cast<size_t>(i)] = 0;
  if (p.needs_reset) controller_->Reset(impl_->x.q, impl_->x.qd);
}

void Session::SetParamText(const std::string& name, const std::string& text) {
  const int i = FindParam(name.c_str());
  if (i < 0) throw ScenarioError("controller " + controller_name_ + " has no gain '" + name + "'");
  double v = 0.0;
  std::string why;
  if (!control::ParseParamValue(params_[static_cast<size_t>(i)], text, &v, &why)) {
    throw ScenarioError(why);
  }
  SetParam(name, v);
}

ParamResult Session::ApplyParam(const char* name, double value) {
  ParamResult res;
  res.index = FindParam(name);
  if (res.index < 0 || !std::isfinite(value)) return res;  // kRejected
  const size_t i = static_cast<size_t>(res.index);
  const control::ParamInfo& p = params_[i];
  double v = std::clamp(value, p.min, p.max);
  if (p.kind != control::ParamKind::kReal) v = std::round(v);
  if (p.kind == control::ParamKind::kBool) v = v != 0.0 ? 1.0 : 0.0;
  v = std::clamp(v, p.min, p.max);
  res.value = v;
  res.status = v == value ? ParamStatus::kApplied : ParamStatus::kClamped;
  if (p.needs_reset) {
    pending_value_[i] = v;
    pending_[i] = *p.value != v;
    if (pending_[i]) res.status = ParamStatus::kDeferred;
    return res;
  }
  *p.value = v;
  return res;
}

bool Session::PendingParam(int index, double* value) const {
  if (index < 0 || index >= static_cast<int>(pending_.size()) ||
      !pending_[static_cast<size_t>(index)]) {
    return false;
  }
  *value = pending_value_[static_cast<size_t>(index)];
  return true;
}

void Session::ApplyPendingParams() {
  for (size_t i = 0; i < params_.size(); ++i) {
    if (pending_[i]) *params_[i].value = pending_value_[i];
    pending_[i] = 0;
  }
}

void Session::ResetController() {
  ApplyPendingParams();
  controller_->Reset(impl_->x.q, impl_->x.qd);
}

void Session::BuildController(const std::string& name, const std::string& gain_set,
                              const std::vector<std::pair<std::string, double>>* carry) {
  std::unique_ptr<control::Controller> c;
  // Computed torque is the ideal baseline: it gets the exact (true) model.
  const ArmModel& model = name == "ctc" ? *true_model_ : *nominal_model_;
  try {
    c = control::MakeController(name, model, gain_set);
  } catch (const std::invalid_argument& e) {
    std::string known;
    for (const auto& k : control::ControllerNames()) known += (known.empty() ? "" : ", ") + k;
    const std::string shown = name.size() > 60 ? name.substr(0, 60) + "..." : name;
    throw ScenarioError(scenario_.path + ": field 'controller.name': unknown controller '" + shown +
                        "' (known: " + known + ")");
  }
  {
    // The joint states the task visits (every 10th tick), for designs that depend on them.
    const size_t stride = 10, count = (reference_->size() + stride - 1) / stride;
    Eigen::MatrixXd q(dof(), count), qd(dof(), count);
    for (size_t s = 0; s < count; ++s) {
      q.col(static_cast<Eigen::Index>(s)) = reference_->q[s * stride];
      qd.col(static_cast<Eigen::Index>(s)) = reference_->qd[s * stride];
    }
    if (count > 0) c->SetOperatingRegion(q, qd);
  }
  std::vector<control::ParamInfo> params = c->Params();
  control::DescribeParams(&params);
  if (carry) {
    std::string why;
    for (const auto& [k, v] : *carry) {
      for (auto& p : params) {
        if (p.name == k && control::CheckParamValue(p, v, &why)) *p.value = v;
      }
    }
  }
  controller_ = std::move(c);
  impl_->controller_data = std::make_unique<ArmData>(model);
  impl_->controller_model = &model;
  impl_->controller_scale = InertiaScaleOf(model, *true_model_);
  controller_name_ = name;
  gain_set_ = gain_set;
  params_ = std::move(params);
  pending_value_.assign(params_.size(), 0.0);
  pending_.assign(params_.size(), 0);
  impl_->lambda = nullptr;
  for (const auto& p : params_) {
    if (p.name == "lambda") impl_->lambda = p.value;
  }
  controller_->Reset(impl_->x.q, impl_->x.qd);
}

void Session::SetController(const std::string& name, const std::string& gain_set) {
  // Its gain set's values plus the scenario's overrides that name one of its gains.
  std::vector<std::pair<std::string, double>> overrides = scenario_.controller.gains;
  for (const auto& [k, text] : scenario_.controller.gain_texts) {
    // Text overrides (true, euler) by the new controller's kinds; others are skipped.
    auto c = control::MakeController(name, *nominal_model_, gain_set);
    std::vector<control::ParamInfo> table = c->Params();
    control::DescribeParams(&table);
    double v = 0.0;
    std::string why;
    for (const auto& p : table) {
      if (p.name == k && control::ParseParamValue(p, text, &v, &why)) overrides.emplace_back(k, v);
    }
  }
  BuildController(name, gain_set, &overrides);
  ++params_version_;  // a new table: gains in flight for the old one are rejected
}

void Session::SetUncertainty(double uncertainty) {
  if (!(uncertainty > -1.0)) throw ScenarioError("model uncertainty must be > -1");
  std::vector<std::pair<std::string, double>> gains;
  for (size_t i = 0; i < params_.size(); ++i) {
    gains.emplace_back(params_[i].name, pending_[i] ? pending_value_[i] : *params_[i].value);
  }
  auto nominal = std::make_unique<ArmModel>(ScaleInertia(*true_model_, 1.0 + uncertainty));
  std::unique_ptr<control::Controller> old = std::move(controller_);
  std::swap(nominal, nominal_model_);  // the old model outlives the old controller
  BuildController(controller_name_, gain_set_, &gains);
  old.reset();
  uncertainty_ = uncertainty;
}

const char* ToString(DisturbanceField f) {
  static const char* const kNames[] = {
      "coulomb_Nm",      "viscous_Nms", "tau_amp_Nm",        "tau_freq_rad_s",
      "torque_noise_Nm", "q_noise_rad", "force_N",           "force_along_gravity",
      "force_dir_x",     "force_dir_y", "force_dir_z",       "force_duration_s",
      "impulse_Ns",      "force_held",  "grab_stiffness_N_m"};
  static_assert(sizeof kNames / sizeof kNames[0] == static_cast<size_t>(DisturbanceField::kCount));
  const size_t i = static_cast<size_t>(f);
  return i < static_cast<size_t>(DisturbanceField::kCount) ? kNames[i] : "?";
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
    const Eigen::VectorXd& q = reference_->q[k];
    const Eigen::VectorXd& qd = reference_->qd[k];
    const Eigen::VectorXd& qdd = reference_->qdd[k];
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
  learning_.Reset(m.dt, 1.0, reference_->size(), 10, LearningPathOf(kLearningPathSamples));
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
  m.sum_e2.setZero();
  m.sum_joint_e2.setZero();
  m.sum_ndo_err2.setZero();
  m.sum_lumped2.setZero();
  m.ndo_count = 0;
  m.sum_rot2 = m.sum_chatter = 0.0;
  m.chatter_count = 0;
  m.step_until = -1.0;
  m.impulse_tick = -1;
  m.tau_prev.setZero();
  log_.Clear();
  const Eigen::VectorXd joint_rms = Eigen::VectorXd::Zero(n);
  metrics_ = Metrics();
  metrics_.joint_rms_rad = metrics_.peak_torque_Nm = joint_rms;
  metrics_.ndo_error_rms_Nm = metrics_.rho_lumped_rms_Nm = joint_rms;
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

// ------------------------------------------------------------------------------- one tick

size_t Session::ReferenceIndex() const {
  return scenario_.trajectory.loop ? static_cast<size_t>(tick_) % reference_->size()
                                   : static_cast<size_t>(tick_);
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
  m.x.kinematics = sd <= 0.0 && m.controller_scale > 0.0 ? &m.plant->Kinematics() : nullptr;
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
  const bool reuse = after_control && m.controller_scale > 0.0 && m.lambda &&
                     disturbances_.q_noise_rad <= 0.0 && diag.f_true_nominal.size() == q.size();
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
  return f_tip;
}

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
  if (m.controller_scale > 0.0) {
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
  Impl& m = *impl_;
  const Sample& x = sample_;
  Metrics& mt = metrics_;
  mt.ticks = tick_ + 1;
  const double inv_n = 1.0 / static_cast<double>(mt.ticks);
  m.sum_e2 += x.e_p.cwiseAbs2();
  mt.mse_m2 = m.sum_e2 * inv_n;  // Eq. 54
  mt.rms_m = mt.mse_m2.cwiseSqrt();
  mt.max_abs_m = mt.max_abs_m.cwiseMax(x.e_p.cwiseAbs());
  mt.max_error_m = std::max(mt.max_error_m, x.e_p.norm());
  m.sum_rot2 += x.e_rot * x.e_rot;
  mt.rms_rotation_rad = std::sqrt(m.sum_rot2 * inv_n);
  m.sum_joint_e2 += x.e.cwiseAbs2();
  mt.joint_rms_rad = (m.sum_joint_e2 * inv_n).cwiseSqrt();
  mt.peak_torque_Nm = mt.peak_torque_Nm.cwiseMax(x.tau.cwiseAbs());
  mt.peak_torque_max_Nm = mt.peak_torque_Nm.maxCoeff();
  if (tick_ > 0) {
    m.sum_chatter += (x.tau - m.tau_prev).cwiseAbs().sum() / dof();
    ++m.chatter_count;
    mt.chatter_Nm = m.sum_chatter / static_cast<double>(m.chatter_count);
  }
  m.tau_prev = x.tau;
  mt.sim_time_s = static_cast<double>(mt.ticks) * m.dt;
  if (t_ >= Metrics::kNdoSettle_s) {
    ++m.ndo_count;
    const double inv = 1.0 / static_cast<double>(m.ndo_count);
    m.sum_ndo_err2 += (x.rho_hat - x.rho_lumped).cwiseAbs2();
    m.sum_lumped2 += x.rho_lumped.cwiseAbs2();
    mt.ndo_error_rms_Nm = (m.sum_ndo_err2 * inv).cwiseSqrt();
    mt.rho_lumped_rms_Nm = (m.sum_lumped2 * inv).cwiseSqrt();
  }
}

// One log row from the record.
void Session::Record() {
  if (double* row = log_.NewRow()) FillRow(layout_.channels, sample_, row);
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

Session::Status Session::RunToEnd(const std::atomic<bool>* stop) {
  const auto start = std::chrono::steady_clock::now();
  const double cpu0 = ThreadCpuSeconds();
  // Headless: duration_s, also when the trajectory loops (the GUI's Step() loop wraps it).
  while (static_cast<size_t>(tick_) < reference_->size() && !(stop && stop->load()) && Step()) {
  }
  if (status_ == Status::kRunning && static_cast<size_t>(tick_) >= reference_->size())
    status_ = Status::kFinished;
  metrics_.cpu_time_s = ThreadCpuSeconds() - cpu0;
  metrics_.real_time_factor_cpu =
      metrics_.cpu_time_s > 0.0 ? metrics_.sim_time_s / metrics_.cpu_time_s : 0.0;
  metrics_.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  metrics_.real_time_factor =
      metrics_.wall_time_s > 0.0 ? metrics_.sim_time_s / metrics_.wall_time_s : 0.0;
  return status_;
}

void Session::StartNextPass() {
  passes_.push_back({metrics_, learning_.result()});
  for (auto& p : controller_->Params()) {
    if (p.name == "carry") *p.value = 1;
  }
  Reset();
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
  j["ndo_error_rms_Nm"] = std::vector<double>(
      m.ndo_error_rms_Nm.data(), m.ndo_error_rms_Nm.data() + m.ndo_error_rms_Nm.size());
  j["rho_lumped_rms_Nm"] = std::vector<double>(
      m.rho_lumped_rms_Nm.data(), m.rho_lumped_rms_Nm.data() + m.rho_lumped_rms_Nm.size());
  j["ik_max_position_error_m"] = s.reference().ik_max_position_error_m;
  j["ik_max_rotation_error_rad"] = s.reference().ik_max_rotation_error_rad;
  j["ik_time_s"] = s.reference().ik_time_s;
  j["reference_outside_limits_rad"] = s.reference().outside_limits_rad;
  if (!s.learning().windows.empty() && s.controller_name() == "rbf_ndo") {
    j["learning"] = nlohmann::ordered_json::parse(LearningJsonText(s.learning()));
  }
  if (!s.passes().empty()) {
    // Earlier passes of the task (armlab run --passes N); the figures above are the last one.
    auto& arr = j["passes"] = nlohmann::ordered_json::array();
    auto add = [&](const Metrics& pm, const Learning& pl) {
      nlohmann::ordered_json p;
      for (const auto& [name, value] : pm.Named()) p[name] = value;
      if (!pl.windows.empty()) p["learning"] = nlohmann::ordered_json::parse(LearningJsonText(pl));
      arr.push_back(p);
    };
    for (const auto& p : s.passes()) add(p.metrics, p.learning);
    add(s.metrics(), s.learning());
  }
  for (const auto& [name, unit] : Metrics::Units()) j["units"][name] = unit;
  // A name or path that is not UTF-8 (a file name's bytes) is written with U+FFFD, never an
  // exception that would lose the run at its last step.
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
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
