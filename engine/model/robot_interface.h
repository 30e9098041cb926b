// The hardware seam (ros2_control's hardware interface, in small): one arm that a loop reads
// state from and writes commands to, with a lifecycle. Implemented by the Bullet plant
// (engine/plant, effort commands: a Write steps the simulation by one dt) and by the robot
// link (engine/link's LinkSession, position commands streamed at the link rate). Eigen only:
// no Bullet, no device headers here.
//
// Lifecycle (ros2_control's states): kUnconfigured --Configure--> kInactive --Activate-->
// kActive --Deactivate--> kInactive; a fault (divergence, alarm, port hang-up) is kFault with
// the reason in StatusText(). Write() is refused (false) unless kActive. Read() works in
// kInactive and kActive. Threading: each implementation documents its own; the link's
// methods may be called from any thread, the plant's only from the thread that steps it.
#pragma once

#include <Eigen/Core>
#include <string>

namespace armlab {

enum class RobotLifecycle { kUnconfigured, kInactive, kActive, kFault };
enum class CommandKind {
  kEffort,    // joint torques (N m), held over one step
  kPosition,  // joint positions (rad), rate limited by the device
};

inline const char* ToString(RobotLifecycle s) {
  switch (s) {
    case RobotLifecycle::kUnconfigured:
      return "unconfigured";
    case RobotLifecycle::kInactive:
      return "inactive";
    case RobotLifecycle::kActive:
      return "active";
    case RobotLifecycle::kFault:
      return "fault";
  }
  return "?";
}

struct JointState {
  double t = 0.0;      // s, the device's clock (simulated time, or time since connect)
  Eigen::VectorXd q;   // rad
  Eigen::VectorXd qd;  // rad/s; empty when the device does not measure velocity
  bool valid = false;  // false until a first measurement exists
};

class RobotInterface {
 public:
  virtual ~RobotInterface() = default;

  virtual int dof() const = 0;
  virtual CommandKind command_kind() const = 0;

  // Lifecycle. Each returns false with the reason in *why when the transition fails.
  virtual bool Configure(std::string* why) = 0;
  virtual bool Activate(std::string* why) = 0;
  virtual void Deactivate() = 0;

  // Latest state into *out (sizes dof()); false when there is none.
  virtual bool Read(JointState* out) = 0;
  // One command of command_kind(), dof() values; false when refused (not active, wrong size,
  // not finite, or a fault).
  virtual bool Write(const Eigen::VectorXd& command) = 0;

  virtual RobotLifecycle lifecycle() const = 0;
  // What the device is doing or why it stopped ("diverged: ...", "alarm: ..."), for people.
  virtual std::string StatusText() const = 0;
};

}  // namespace armlab
