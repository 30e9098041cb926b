// The session's gains: the active controller's parameter table by name (strict for the
// command line, clamping for the GUI), needs-reset gains held until a reset, the controller
// switch and the model uncertainty.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "app/lab/session.h"
#include "app/lab/session_impl.h"
#include "engine/plant/bullet_plant.h"

namespace armlab::sim {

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

ParamResult Session::ApplyParam(const char* name, double value, bool at_reset) {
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
  if (p.needs_reset || at_reset) {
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
  const ArmModel& model = control::UsesExactModel(name) ? *true_model_ : *nominal_model_;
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
    // The joint states the task visits (every 10th tick, sparser past 6000 samples so that a
    // long run's region does not grow with it: every 10th up to 60 s at 1 kHz), for designs
    // that depend on them.
    constexpr size_t kMaxRegionSamples = 6000;
    const size_t N = reference_->size();
    const size_t stride = std::max<size_t>(10, (N + kMaxRegionSamples - 1) / kMaxRegionSamples);
    const size_t count = (N + stride - 1) / stride;
    Eigen::MatrixXd q(dof(), count), qd(dof(), count);
    for (size_t s = 0; s < count; ++s) {
      q.col(static_cast<Eigen::Index>(s)) = reference_->q[reference_->Sample(s * stride)];
      qd.col(static_cast<Eigen::Index>(s)) = reference_->qd[reference_->Sample(s * stride)];
    }
    if (count > 0) c->SetOperatingRegion(q, qd);
  }
  std::vector<control::ParamInfo> params = c->Params();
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
  impl_->lambda = controller_->SurfaceSlope();
  controller_->Reset(impl_->x.q, impl_->x.qd);
}

void Session::SetController(const std::string& name, const std::string& gain_set) {
  // Its gain set's values plus the scenario's overrides that name one of its gains.
  std::vector<std::pair<std::string, double>> overrides = scenario_.controller.gains;
  for (const auto& [k, text] : scenario_.controller.gain_texts) {
    // Text overrides (true, euler) by the new controller's kinds; others are skipped.
    auto c = control::MakeController(name, *nominal_model_, gain_set);
    std::vector<control::ParamInfo> table = c->Params();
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

}  // namespace armlab::sim
