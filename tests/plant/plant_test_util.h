// Shared helpers of the plant tests: the arm asset, a small URDF that exercises frames the asset
// does not (rpy origins, tilted axes, off-diagonal inertias, a prismatic joint), and a reference
// RK4 integration of the analytic model (engine/model/dynamics.h).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "engine/model/r7_mapping.h"

namespace armlab::test {

inline ArmModel AssetModel() {
  ArmModel model = LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf");
  model.gravity = R7Mapping::Fitted().Gravity();
  return model;
}

inline const char* kSmallUrdf = R"(<?xml version="1.0"?>
<robot name="skew">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0.02 -0.01 0.10" rpy="0.3 -0.2 0.5"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="20" velocity="5"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.05 0.02 0.12" rpy="0.4 0.1 -0.3"/>
      <mass value="1.3"/>
      <inertia ixx="0.012" ixy="0.002" ixz="-0.0015" iyy="0.009" iyz="0.001" izz="0.006"/>
    </inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.10 0.03 0.20" rpy="-0.7 0.2 0.1"/>
    <axis xyz="1 1 0"/>
    <limit lower="-0.1" upper="0.1" effort="50" velocity="1"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="-0.03 0.06 0.04" rpy="0 0.5 0.2"/>
      <mass value="0.8"/>
      <inertia ixx="0.004" ixy="-0.001" ixz="0.0008" iyy="0.005" iyz="-0.0012" izz="0.003"/>
    </inertial>
  </link>
  <joint name="j3" type="continuous">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.0 0.15 0.05" rpy="1.1 0 -0.4"/>
    <axis xyz="1 0 1"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.08 -0.02 0.03" rpy="0.2 0.3 0.4"/>
      <mass value="0.5"/>
      <inertia ixx="0.0011" ixy="0.0003" ixz="0.0002" iyy="0.0016" iyz="-0.0001" izz="0.0009"/>
    </inertial>
  </link>
  <joint name="tool" type="fixed">
    <parent link="l3"/><child link="tip"/>
    <origin xyz="0.12 0.01 -0.02" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
)";

inline ArmModel SmallModel() {
  ArmModel model = LoadUrdfString(kSmallUrdf, "small.urdf");
  model.gravity = Eigen::Vector3d(0.5, -1.0, -9.7);
  return model;
}

// Reference trajectory: classic RK4 on the analytic forward dynamics with constant tau, viscous
// friction Fv qd and external torque tau_d (both smooth), sampled every `sample_every` steps.
inline std::vector<Eigen::VectorXd> ReferenceRk4(const ArmModel& model, Eigen::VectorXd q,
                                                 Eigen::VectorXd qd, const Eigen::VectorXd& tau,
                                                 double h, int steps, int sample_every,
                                                 const Eigen::VectorXd* viscous = nullptr) {
  ArmData data(model);
  auto f = [&](const Eigen::VectorXd& qq, const Eigen::VectorXd& vv) {
    Eigen::VectorXd t = tau;
    if (viscous) t -= viscous->cwiseProduct(vv);
    return ForwardDynamics(model, data, qq, vv, t);
  };
  std::vector<Eigen::VectorXd> out{q};
  for (int k = 1; k <= steps; ++k) {
    const Eigen::VectorXd a1 = f(q, qd);
    const Eigen::VectorXd q2 = q + 0.5 * h * qd, v2 = qd + 0.5 * h * a1;
    const Eigen::VectorXd a2 = f(q2, v2);
    const Eigen::VectorXd q3 = q + 0.5 * h * v2, v3 = qd + 0.5 * h * a2;
    const Eigen::VectorXd a3 = f(q3, v3);
    const Eigen::VectorXd q4 = q + h * v3, v4 = qd + h * a3;
    const Eigen::VectorXd a4 = f(q4, v4);
    q += (h / 6.0) * (qd + 2.0 * v2 + 2.0 * v3 + v4);
    qd += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    if (k % sample_every == 0) out.push_back(q);
  }
  return out;
}

}  // namespace armlab::test
