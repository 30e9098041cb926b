#include "engine/model/r7_mapping.h"

#include <cmath>

namespace armlab {

const std::array<const char*, R7Mapping::kJoints>& R7Mapping::RealJointNames() {
  static const std::array<const char*, kJoints> names = {"r_shoulder_p_joint", "r_shoulder_r_joint",
                                                         "r_shoulder_y_joint", "r_elbow_joint",
                                                         "r_wrist_y_joint",    "r_wrist_p_joint"};
  return names;
}

const R7Mapping& R7Mapping::Fitted() {
  // Produced by `armlab fit-r7 --urdf seed_r7/noid.urdf --restarts 6 --seed 1` (chain
  // body_link -> r_wrist_center, 64 sign patterns x 6 seeded random starts, Levenberg-Marquardt
  // on tip position + 0.1 m/rad x rotation over 30 random poses). Residual on 200 other poses:
  // 1.795 mm RMS position, 0.6753 deg RMS rotation; it comes from the real shoulder-pitch
  // axis being tilted 10 degrees, which the paper's D-H ignores. tests/model checks these
  // numbers against noid.urdf when ../shared is present.
  static const R7Mapping m = [] {
    R7Mapping r;
    r.sign = {-1, -1, -1, 1, -1, -1};
    r.offset = {
        0, 1.7256486780657865, -1.5721596151086332, 0.0015264948081119556, -3.1367543820871719, 0};
    r.base.linear() = Eigen::Quaterniond(-0.46077182797530059, -0.53641419920689104,
                                         0.53795711833023252, -0.45885865827219802)
                          .normalized()
                          .toRotationMatrix();
    r.base.translation() << -0.019737382749658791, -0.13068604847088036, 0.31428788315868694;
    r.tool.linear() = Eigen::Quaterniond(0.70659040100292025, -0.70761959226182103,
                                         0.0018696973488522308, 0.0010109844559116222)
                          .normalized()
                          .toRotationMatrix();
    r.tool.translation() << 0.00032097449028300107, 0.00013773546710330438, 0.00016145503764489297;
    r.residual_m = 0.001795;
    r.residual_rad = 0.6753 * M_PI / 180.0;
    return r;
  }();
  return m;
}

Eigen::Matrix<double, 6, 1> R7Mapping::ToReal(const Eigen::Matrix<double, 6, 1>& q_dh) const {
  Eigen::Matrix<double, 6, 1> q;
  for (int j = 0; j < kJoints; ++j)
    q[j] = sign[static_cast<size_t>(j)] * q_dh[j] + offset[static_cast<size_t>(j)];
  return q;
}

Eigen::Matrix<double, 6, 1> R7Mapping::ToDh(const Eigen::Matrix<double, 6, 1>& q_real) const {
  Eigen::Matrix<double, 6, 1> q;
  for (int j = 0; j < kJoints; ++j)
    q[j] = (q_real[j] - offset[static_cast<size_t>(j)]) / sign[static_cast<size_t>(j)];
  return q;
}

Eigen::Vector3d R7Mapping::Gravity() const {
  return base.linear().transpose() * Eigen::Vector3d(0.0, 0.0, -9.81);
}

}  // namespace armlab
