// BulletPlant as a RobotInterface: the lifecycle and read/write seam over Step() and state().
#include "engine/plant/bullet_plant.h"

namespace armlab {

bool BulletPlant::Configure(std::string* why) {
  if (!diverged()) return true;
  if (why) *why = std::string("diverged: ") + state().divergence_reason + " (Reset() first)";
  return false;
}

bool BulletPlant::Activate(std::string* why) {
  if (!Configure(why)) return false;
  active_ = true;
  return true;
}

bool BulletPlant::Read(JointState* out) {
  const PlantState& s = state();
  out->t = s.t;
  out->q = s.q;
  out->qd = s.qd;
  out->valid = true;
  return true;
}

bool BulletPlant::Write(const Eigen::VectorXd& tau) {
  // A bad command is refused, not a divergence of the plant (Step() would flag one).
  if (!active_ || tau.size() != dof() || !tau.allFinite()) return false;
  return Step(tau);
}

RobotLifecycle BulletPlant::lifecycle() const {
  if (diverged()) return RobotLifecycle::kFault;
  return active_ ? RobotLifecycle::kActive : RobotLifecycle::kInactive;
}

std::string BulletPlant::StatusText() const {
  if (diverged()) return std::string("diverged: ") + state().divergence_reason;
  return std::string(ToString(lifecycle())) + ", t = " + std::to_string(state().t) + " s";
}

}  // namespace armlab
