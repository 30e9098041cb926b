// The relation between the paper's D-H chain (assets/r7f_arm.urdf, Table 2) and the real
// robot's right arm (seed_r7 noid.urdf, r_shoulder_p .. r_wrist_p). Fitted once by
// `armlab fit-r7 --urdf noid.urdf` (see r7_mapping.cpp for the numbers and the residual).
//
//   q_real[j] = sign[j] * q_dh[j] + offset[j]            (j = 0..5; r_wrist_r is held)
// offset[0] = offset[5] = 0 by convention (a base rotation about z0 is indistinguishable from
// an offset of joint 1, a tool rotation about z6 from one of joint 6).
//   T_body_link->r_wrist_center(q_real) ~= base * T_dh(q_dh) * tool
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>

namespace armlab {

struct R7Mapping {
  static constexpr int kJoints = 6;
  // Real joint names in the order of the paper's joints 1..6.
  static const std::array<const char*, kJoints>& RealJointNames();
  std::array<double, kJoints> sign{};                      // +1 or -1
  std::array<double, kJoints> offset{};                    // rad
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();  // D-H frame 0 in body_link
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();  // r_wrist_center in D-H frame 6
  double residual_m = 0.0;                                 // RMS position residual of the fit (m)
  double residual_rad = 0.0;                               // RMS rotation residual of the fit (rad)

  // The fitted mapping (constants in r7_mapping.cpp).
  static const R7Mapping& Fitted();

  Eigen::Matrix<double, kJoints, 1> ToReal(const Eigen::Matrix<double, kJoints, 1>& q_dh) const;
  Eigen::Matrix<double, kJoints, 1> ToDh(const Eigen::Matrix<double, kJoints, 1>& q_real) const;

  // Gravity in the D-H base frame, derived from the fit: base^T * (0, 0, -9.81) (body_link is
  // upright on the real robot). The naive reading is -9.81 z0 (NaiveGravity).
  Eigen::Vector3d Gravity() const;
  static Eigen::Vector3d NaiveGravity() { return Eigen::Vector3d(0.0, 0.0, -9.81); }
};

}  // namespace armlab
