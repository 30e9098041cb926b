#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "engine/link/joint_trajectory.h"
#include "engine/link/real_limits.h"
#include "engine/model/r7_mapping.h"

namespace armlab::link {
namespace {

std::string WriteTemp(const std::string& text) {
  char name[] = "/tmp/armlab_traj_XXXXXX";
  const int fd = ::mkstemp(name);
  EXPECT_GE(fd, 0);
  EXPECT_EQ(::write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  ::close(fd);
  return name;
}

TEST(JointTrajectory, CsvInterpolatesAndEnds) {
  const std::string path = WriteTemp(
      "time_s,q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad\r\n0,0,0,0,0,0,0\r\n"
      "1,1,2,3,4,5,6\r\n2,0,0,0,0,0,0\r\n");
  const JointTrajectory tr = JointTrajectory::LoadCsv(path);
  std::remove(path.c_str());
  EXPECT_DOUBLE_EQ(tr.duration(), 2.0);
  DhJoints q;
  ASSERT_TRUE(tr.Sample(0.25, &q));
  for (int j = 0; j < 6; ++j) EXPECT_DOUBLE_EQ(q[j], 0.25 * (j + 1));
  ASSERT_TRUE(tr.Sample(1.5, &q));
  EXPECT_DOUBLE_EQ(q[5], 3.0);
  ASSERT_TRUE(tr.Sample(2.0, &q));
  EXPECT_DOUBLE_EQ(q[0], 0.0);
  EXPECT_FALSE(tr.Sample(2.01, &q));
  const DesiredTrajectory f = tr.AsFunction();
  ASSERT_TRUE(f(1.0, &q));
  EXPECT_DOUBLE_EQ(q[2], 3.0);
}

TEST(JointTrajectory, CsvErrorsNameFileLineAndField) {
  const struct {
    const char* text;
    const char* expect;
  } cases[] = {
      {"0,0,0,0,0,0,0\n1,0,0,x,0,0,0\n", ":2: column 4 `x`"},
      {"0,0,0,0,0,0,0\n1,0,0,0,0,0\n", ":2: expected 7 columns"},
      {"0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n", ":2: times must increase"},
      {"0.5,0,0,0,0,0,0\n1,0,0,0,0,0,0\n", ":1: the first time must be 0"},
      {"0,0,0,0,0,0,nan\n1,0,0,0,0,0,0\n", ":1: column 7 `nan` is not a finite number"},
      // Before: a trajectory ending at t = 1e9 s was executed without limit.
      {"0,0,0,0,0,0,0\n1e9,0,0,0,0,0,0\n", ":2: time 1e+09 s is beyond the 3600 s"},
  };
  // A NUL inside a number (before: "1\0" "9" read as 1).
  {
    std::string text = "0,0,0,0,0,0,0\n1,0,0,0,0,0,0.5";
    text += '\0';
    text += "9\n";
    const std::string path = WriteTemp(text);
    try {
      JointTrajectory::LoadCsv(path);
      ADD_FAILURE() << "a NUL inside a number was read";
    } catch (const LinkError& e) {
      EXPECT_NE(std::string(e.what()).find(path + ":2: column 7"), std::string::npos) << e.what();
    }
    std::remove(path.c_str());
  }
  for (const auto& c : cases) {
    const std::string path = WriteTemp(c.text);
    try {
      JointTrajectory::LoadCsv(path);
      ADD_FAILURE() << c.text;
    } catch (const LinkError& e) {
      EXPECT_NE(std::string(e.what()).find(path + c.expect), std::string::npos)
          << e.what() << " / " << c.expect;
    }
    std::remove(path.c_str());
  }
}

TEST(JointTrajectory, SpiralStartsAtTheCenterAndRespectsHalfTheVelocityLimits) {
  DhJoints c;
  c << 0.1, -0.2, 0.3, -0.4, 0.5, -0.6;
  const JointTrajectory tr = JointTrajectory::Spiral(c, 4.0);
  DhJoints q0, q1;
  ASSERT_TRUE(tr.Sample(0.0, &q0));
  EXPECT_LT((q0 - c).norm(), 1e-12);
  double worst = 0.0;
  for (double t = 0.0; t + 1e-3 <= 4.0; t += 1e-3) {
    tr.Sample(t, &q0);
    tr.Sample(t + 1e-3, &q1);
    for (int j = 0; j < 6; ++j)
      worst = std::max(worst, std::abs(q1[j] - q0[j]) / 1e-3 / kRealVelocity[j]);
  }
  EXPECT_LT(worst, 0.55);  // 0.5 plus the growth term of the radius
  EXPECT_GT(worst, 0.2);   // it does move
}

TEST(JointTrajectory, SpiralStaysInsideTheRealJointLimits) {
  // Around a real pose near the limits (r_shoulder_r and r_elbow at 0, their upper limits,
  // r_wrist_p 0 inside +-0.087), the spiral shrinks the radius instead of leaving them.
  Eigen::Matrix<double, 6, 1> real;
  real << 0.0, -0.01, 0.0, -0.8, 0.0, 0.0;
  const DhJoints c = R7Mapping::Fitted().ToDh(real);
  const JointTrajectory tr = JointTrajectory::Spiral(c, 6.0);
  EXPECT_EQ(tr.OutsideRealLimits(), 0.0);
  // The vendor-limit-free version of the same path would leave them: check the check.
  const JointTrajectory wide =
      JointTrajectory::FromSamples({0.0, 1.0}, {c, c + DhJoints::Constant(0.2)}, "test");
  int joint = -1;
  double at = -1.0;
  EXPECT_GT(wide.OutsideRealLimits(&joint, &at), 0.0);
  EXPECT_GE(joint, 0);
  EXPECT_DOUBLE_EQ(at, 1.0);
}

}  // namespace
}  // namespace armlab::link
