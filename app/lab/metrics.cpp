#include "app/lab/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace armlab::sim {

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

const std::vector<std::string>& MetricNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const MetricEntry& e : kMetrics) out.emplace_back(e.name);
    return out;
  }();
  return names;
}

void MetricsAccumulator::Reset(int n, Metrics* out) {
  sum_e2_.setZero();
  sum_joint_e2_ = sum_ndo_err2_ = sum_lumped2_ = tau_prev_ = Eigen::VectorXd::Zero(n);
  ndo_count_ = 0;
  sum_rot2_ = sum_chatter_ = 0.0;
  chatter_count_ = 0;
  const Eigen::VectorXd joint_rms = Eigen::VectorXd::Zero(n);
  *out = Metrics();
  out->joint_rms_rad = out->peak_torque_Nm = joint_rms;
  out->ndo_error_rms_Nm = out->rho_lumped_rms_Nm = joint_rms;
}

void MetricsAccumulator::Add(const Sample& x, long tick, double t, double dt, Metrics* out) {
  Metrics& mt = *out;
  mt.ticks = tick + 1;
  const double inv_n = 1.0 / static_cast<double>(mt.ticks);
  sum_e2_ += x.e_p.cwiseAbs2();
  mt.mse_m2 = sum_e2_ * inv_n;  // Eq. 54
  mt.rms_m = mt.mse_m2.cwiseSqrt();
  mt.max_abs_m = mt.max_abs_m.cwiseMax(x.e_p.cwiseAbs());
  mt.max_error_m = std::max(mt.max_error_m, x.e_p.norm());
  sum_rot2_ += x.e_rot * x.e_rot;
  mt.rms_rotation_rad = std::sqrt(sum_rot2_ * inv_n);
  sum_joint_e2_ += x.e.cwiseAbs2();
  mt.joint_rms_rad = (sum_joint_e2_ * inv_n).cwiseSqrt();
  mt.peak_torque_Nm = mt.peak_torque_Nm.cwiseMax(x.tau.cwiseAbs());
  mt.peak_torque_max_Nm = mt.peak_torque_Nm.maxCoeff();
  if (tick > 0) {
    sum_chatter_ += (x.tau - tau_prev_).cwiseAbs().sum() / static_cast<int>(x.tau.size());
    ++chatter_count_;
    mt.chatter_Nm = sum_chatter_ / static_cast<double>(chatter_count_);
  }
  tau_prev_ = x.tau;
  mt.sim_time_s = static_cast<double>(mt.ticks) * dt;
  if (t >= Metrics::kNdoSettle_s) {
    ++ndo_count_;
    const double inv = 1.0 / static_cast<double>(ndo_count_);
    sum_ndo_err2_ += (x.rho_hat - x.rho_lumped).cwiseAbs2();
    sum_lumped2_ += x.rho_lumped.cwiseAbs2();
    mt.ndo_error_rms_Nm = (sum_ndo_err2_ * inv).cwiseSqrt();
    mt.rho_lumped_rms_Nm = (sum_lumped2_ * inv).cwiseSqrt();
  }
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
