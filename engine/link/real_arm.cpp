#include "engine/link/real_arm.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace armlab::link {

bool IsRealArm(const ArmModel& model) {
  if (model.dof() != kRealJoints) return false;
  for (int j = 0; j < kRealJoints; ++j) {
    if (model.joints[static_cast<size_t>(j)].name != std::string(kRealJointNames[j]) + "_joint")
      return false;
  }
  return true;
}

double RealJointPath::duration() const {
  return q && !q->empty() ? dt * static_cast<double>(q->size() - 1) : 0.0;
}

bool RealJointPath::Sample(double t, RealJoints* out) const {
  if (!q || q->empty() || t > duration() + 1e-12) return false;
  const auto& v = *q;
  const double x = std::max(0.0, t / dt);
  const std::size_t i = std::min(static_cast<std::size_t>(x), v.size() - 1);
  const std::size_t i1 = std::min(i + 1, v.size() - 1);
  const double a = std::clamp(x - static_cast<double>(i), 0.0, 1.0);
  for (int j = 0; j < kRealJoints; ++j) (*out)[j] = (1 - a) * v[i][j] + a * v[i1][j];
  return true;
}

RealTrajectory RealJointPath::AsFunction() const {
  const RealJointPath copy = *this;
  return [copy](double t, RealJoints* out) { return copy.Sample(t, out); };
}

Eigen::Vector3d RealTip(const ArmModel& model, ArmData& data, const RealJoints& q) {
  Eigen::VectorXd v(kRealJoints);
  for (int j = 0; j < kRealJoints; ++j) v[j] = q[j];
  return TipPose(model, data, v).translation();
}

RealGapAccumulator::RealGapAccumulator(std::shared_ptr<const ArmModel> model)
    : model_(std::move(model)), data_(*model_) {}

void RealGapAccumulator::Reset() {
  have_prev_ = false;
  n_ = 0;
  sq_ = max_ = RealJoints{};
  sq_tip_ = max_tip_ = sq_tip0_ = 0.0;
}

Eigen::Vector3d RealGapAccumulator::Tip(const RealJoints& q) { return RealTip(*model_, data_, q); }

void RealGapAccumulator::Add(const LinkSample& s) {
  const bool use = have_prev_ && s.execute_time_s >= 0.0 && prev_.execute_time_s >= 0.0 &&
                   s.measured_valid && s.rtt_s >= 0.0 && prev_.sent_motion;
  const LinkSample& p = prev_;
  // Ticks with a fresh reply to a motion command only (a missed reply leaves a stale pose).
  if (use) {
    ++n_;
    for (int j = 0; j < kRealJoints; ++j) {
      const double e = p.q_desired_real[j] - s.q_measured_real[j];
      sq_[j] += e * e;
      max_[j] = std::max(max_[j], std::abs(e));
    }
    const Eigen::Vector3d pm = Tip(s.q_measured_real);
    const double e_tip = (Tip(p.q_desired_real) - pm).norm();
    const double e_tip0 = (Tip(s.q_desired_real) - pm).norm();
    sq_tip_ += e_tip * e_tip;
    sq_tip0_ += e_tip0 * e_tip0;
    max_tip_ = std::max(max_tip_, e_tip);
  }
  prev_ = s;
  have_prev_ = true;
}

RealGap RealGapAccumulator::gap() const {
  RealGap g;
  g.ticks = n_;
  if (n_ == 0) return g;
  const double n = static_cast<double>(n_);
  for (int j = 0; j < kRealJoints; ++j) g.rms[j] = std::sqrt(sq_[j] / n);
  g.max = max_;
  g.tip_rms_m = std::sqrt(sq_tip_ / n);
  g.tip_max_m = max_tip_;
  g.tip_rms_same_tick_m = std::sqrt(sq_tip0_ / n);
  return g;
}

RealGap ComputeRealGap(std::shared_ptr<const ArmModel> model,
                       const std::vector<LinkSample>& samples) {
  RealGapAccumulator acc(std::move(model));
  for (const LinkSample& s : samples) acc.Add(s);
  return acc.gap();
}

}  // namespace armlab::link
