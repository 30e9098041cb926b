// The real right arm of the Seed Noid R7F: joint order, position and velocity limits.
// Values from the robot's URDF (seed_r7_ros_pkg, seed_r7_description/typef/noid.urdf.xacro,
// <limit lower upper velocity> of r_shoulder_p_joint .. r_wrist_r_joint), in rad and rad/s.
// Hard-coded on purpose: the link must not depend on files found at run time.
#pragma once

#include <array>

namespace armlab::link {

constexpr int kRealJoints = 7;  // r_shoulder_p, r_shoulder_r, r_shoulder_y, r_elbow,
                                // r_wrist_y, r_wrist_p, r_wrist_r
using RealJoints = std::array<double, kRealJoints>;

enum RealJoint : int {
  kShoulderP = 0,
  kShoulderR = 1,
  kShoulderY = 2,
  kElbow = 3,
  kWristY = 4,
  kWristP = 5,
  kWristR = 6,  // not one of the paper's six joints: held by the link
};

inline constexpr std::array<const char*, kRealJoints> kRealJointNames = {
    "r_shoulder_p", "r_shoulder_r", "r_shoulder_y", "r_elbow",
    "r_wrist_y",    "r_wrist_p",    "r_wrist_r"};

// noid.urdf <limit lower=... upper=... velocity=...>.
inline constexpr RealJoints kRealLower = {-1.535,  -1.5707, -0.785398, -3.0,
                                          -1.5707, -0.087,  -0.436};
inline constexpr RealJoints kRealUpper = {0.261, 0.0, 1.5707, 0.0, 1.5707, 0.087, 1.484};
inline constexpr RealJoints kRealVelocity = {0.4, 0.6, 1.2, 1.2, 1.3, 0.9, 2.1};

}  // namespace armlab::link
