// Desired joint trajectories for Execute mode that need no scenario: a CSV file of D-H joint
// angles over time, and a joint-space spiral for trying the link.
#pragma once

#include <string>
#include <vector>

#include "engine/link/link_session.h"

namespace armlab::link {

// A sampled D-H joint trajectory, linearly interpolated, over [0, duration].
class JointTrajectory {
 public:
  // CSV rows `time_s,q1_rad,...,q6_rad` (paper's D-H joints), an optional header row, times
  // strictly increasing from 0, at most 3600 s (a link run's longest). Throws LinkError naming
  // the file, line and field.
  static JointTrajectory LoadCsv(const std::string& path);
  // Joint pairs (1,2), (3,4), (5,6) trace circles around center at 0.5 Hz whose radius grows
  // linearly from 0 to its maximum over `duration` s: at most 0.05 rad, half of each real
  // joint's velocity limit, and inside the real joint limits around center (through
  // R7Mapping::Fitted()). Starts exactly at center (no approach needed from there).
  static JointTrajectory Spiral(const DhJoints& center, double duration_s, double rate_hz = 200);
  // From samples (times strictly increasing from 0, all finite). Throws LinkError naming
  // `what` otherwise.
  static JointTrajectory FromSamples(std::vector<double> t, std::vector<DhJoints> q,
                                     const std::string& what);

  double duration() const { return t_.empty() ? 0.0 : t_.back(); }
  std::size_t size() const { return t_.size(); }
  // q_d(t); false after the end. Allocation free.
  bool Sample(double t, DhJoints* q_d) const;
  DesiredTrajectory AsFunction() const;
  // How far the trajectory leaves the real joint limits (rad, through R7Mapping::Fitted()),
  // the worst joint (0-based real joint index) and the time; 0 when it stays inside.
  double OutsideRealLimits(int* joint = nullptr, double* at_s = nullptr) const;

  // The same for one sample of D-H joints q: its excess over the real limits (rad, 0 inside)
  // and the worst real joint. The window's link loop folds it over the scenario's q_d.
  static double OutsideRealLimits(const DhJoints& q, int* joint);
  // What `armlab link` and the window's link panel say of an excess (out > 0): "q_d leaves the
  // real joint limits by up to X rad (JOINT at t = T s); the link clamps those targets".
  static std::string LimitsNote(double out, int joint, double at_s);

 private:
  std::vector<double> t_;
  std::vector<DhJoints> q_;
};

}  // namespace armlab::link
