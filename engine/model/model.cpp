#include "engine/model/model.h"

namespace armlab {

int ArmModel::FrameIndex(const std::string& name) const {
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

int ArmModel::JointIndex(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {
template <typename Get>
Eigen::VectorXd Collect(const ArmModel& m, Get get) {
  Eigen::VectorXd out(m.dof());
  for (int i = 0; i < m.dof(); ++i) out[i] = get(m.joints[static_cast<size_t>(i)].limits);
  return out;
}
}  // namespace

Eigen::VectorXd ArmModel::LowerLimits() const {
  return Collect(*this, [](const JointLimits& l) { return l.lower; });
}
Eigen::VectorXd ArmModel::UpperLimits() const {
  return Collect(*this, [](const JointLimits& l) { return l.upper; });
}
Eigen::VectorXd ArmModel::VelocityLimits() const {
  return Collect(*this, [](const JointLimits& l) { return l.velocity; });
}
Eigen::VectorXd ArmModel::EffortLimits() const {
  return Collect(*this, [](const JointLimits& l) { return l.effort; });
}

ArmModel ScaleInertia(const ArmModel& model, double factor) {
  if (!(factor > 0.0)) {
    throw ModelError("ScaleInertia: factor must be > 0, got " + std::to_string(factor));
  }
  ArmModel scaled = model;
  for (Body& b : scaled.bodies) {
    b.mass *= factor;
    b.inertia *= factor;
  }
  return scaled;
}

}  // namespace armlab
