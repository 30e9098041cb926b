// URDF texts made by the tests: a seeded random chain with everything the loader must handle.
#pragma once

#include <random>
#include <sstream>
#include <string>

namespace armlab::testing {

// n movable joints (one prismatic, one continuous, the rest revolute) with random origins
// (xyz, rpy), random non-unit axes, full inertia tensors with off-diagonal terms, a fixed
// joint with a massive link in the middle of the chain and a fixed tool frame at the end.
inline std::string RandomChainUrdf(unsigned seed, int n = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::ostringstream os;
  os.precision(17);
  auto inertial = [&](std::ostringstream& o) {
    const double m = 0.5 + 0.5 * (u(rng) + 1.0);
    // Random positive definite tensor A A^T + 0.01 I, scaled.
    double A[3][3];
    for (auto& r : A)
      for (double& x : r) x = 0.1 * u(rng);
    double I[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        I[i][j] = (i == j ? 0.002 : 0.0);
        for (int k = 0; k < 3; ++k) I[i][j] += A[i][k] * A[j][k];
      }
    o << "<inertial><origin xyz=\"" << 0.1 * u(rng) << " " << 0.1 * u(rng) << " " << 0.1 * u(rng)
      << "\" rpy=\"" << u(rng) << " " << u(rng) << " " << u(rng) << "\"/><mass value=\"" << m
      << "\"/><inertia ixx=\"" << I[0][0] << "\" ixy=\"" << I[0][1] << "\" ixz=\"" << I[0][2]
      << "\" iyy=\"" << I[1][1] << "\" iyz=\"" << I[1][2] << "\" izz=\"" << I[2][2]
      << "\"/></inertial>";
  };
  auto origin = [&](std::ostringstream& o) {
    o << "<origin xyz=\"" << 0.2 * u(rng) << " " << 0.2 * u(rng) << " " << 0.2 * u(rng)
      << "\" rpy=\"" << 2 * u(rng) << " " << 1.2 * u(rng) << " " << 2 * u(rng) << "\"/>";
  };
  os << "<?xml version=\"1.0\"?>\n<robot name=\"random\">\n<link name=\"base\"/>\n";
  std::string parent = "base";
  for (int i = 0; i < n; ++i) {
    const std::string child = "l" + std::to_string(i);
    const char* type = i == 2 ? "prismatic" : (i == 4 ? "continuous" : "revolute");
    os << "<joint name=\"j" << i << "\" type=\"" << type << "\"><parent link=\"" << parent
       << "\"/><child link=\"" << child << "\"/>";
    origin(os);
    os << "<axis xyz=\"" << u(rng) << " " << u(rng) << " " << 0.5 + u(rng) << "\"/>";
    if (std::string(type) != "continuous") {
      os << "<limit lower=\"-2\" upper=\"2\" effort=\"50\" velocity=\"3\"/>";
    }
    os << "</joint>\n<link name=\"" << child << "\">";
    inertial(os);
    os << "<visual><geometry><box size=\"0.1 0.05 0.05\"/></geometry></visual></link>\n";
    parent = child;
    if (i == 3) {  // a fixed, massive link inside the chain
      os << "<joint name=\"fixed_mid\" type=\"fixed\"><parent link=\"l3\"/><child "
            "link=\"l3_extra\"/>";
      origin(os);
      os << "</joint>\n<link name=\"l3_extra\">";
      inertial(os);
      os << "</link>\n";
      parent = "l3_extra";
    }
  }
  os << "<joint name=\"tool_joint\" type=\"fixed\"><parent link=\"" << parent
     << "\"/><child link=\"tool\"/>";
  origin(os);
  os << "</joint>\n<link name=\"tool\"/>\n</robot>\n";
  return os.str();
}

}  // namespace armlab::testing
