// A generated 7-joint chain and a joint-space scenario on it, for the joint-count-generic tests
// (session, CSV, GUI loop). No reference files needed.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace armlab::testing {

constexpr int kJoints = 7;

// A 7-joint serial arm: alternating z / y axes, 0.12 m links, masses 1.2 .. 0.3 kg.
inline std::string SevenJointUrdf() {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n<robot name=\"seven\">\n<link name=\"base\"/>\n";
  std::string parent = "base";
  for (int i = 0; i < kJoints; ++i) {
    const std::string child = "link" + std::to_string(i + 1);
    const double m = 1.2 - 0.15 * i;
    os << "<joint name=\"j" << i + 1 << "\" type=\"revolute\"><parent link=\"" << parent
       << "\"/><child link=\"" << child << "\"/><origin xyz=\"0 0 " << (i ? 0.12 : 0.05)
       << "\" rpy=\"0 0 0\"/><axis xyz=\"" << (i % 2 ? "0 1 0" : "0 0 1")
       << "\"/><limit lower=\"-2.5\" upper=\"2.5\" effort=\"60\" velocity=\"3\"/></joint>\n"
       << "<link name=\"" << child << "\"><inertial><origin xyz=\"0 0 0.06\"/><mass value=\"" << m
       << "\"/><inertia ixx=\"" << 0.002 * m << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << 0.002 * m
       << "\" iyz=\"0\" izz=\"" << 0.001 * m << "\"/></inertial></link>\n";
    parent = child;
  }
  os << "</robot>\n";
  return os.str();
}

// A joint-space scenario on the chain: 1 s from q = 0 to a pose with every joint moved.
inline std::string SevenJointScenario(const std::string& dir) {
  { std::ofstream(dir + "/seven.urdf") << SevenJointUrdf(); }
  const std::string path = dir + "/seven.json";
  std::ofstream(path) << R"({
  "name": "seven_joint",
  "urdf": "seven.urdf",
  "duration_s": 0.5,
  "trajectory": {"type": "joint", "waypoints": [
    {"time_s": 0.0, "q_rad": [0, 0.2, 0, -0.3, 0, 0.2, 0]},
    {"time_s": 0.5, "q_rad": [0.3, 0.4, -0.2, -0.5, 0.2, 0.4, 0.1]}]},
  "disturbances": {"friction": {"coulomb_Nm": 0.5, "viscous_Nms": 0.2},
                   "joint_torque": {"amplitude_Nm": 0.3, "frequency_rad_s": 2.0}},
  "model_uncertainty": 0.2,
  "controller": {"name": "smc_ndo"}
})";
  return path;
}

}  // namespace armlab::testing
