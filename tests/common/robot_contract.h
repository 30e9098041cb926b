// The lifecycle every RobotInterface keeps (engine/model/robot_interface.h), checked the same
// way on the Bullet plant (tests/plant) and on the robot link over a pty (tests/link): no
// command before Activate(), commands while active, bad commands refused, none after
// Deactivate().
#pragma once

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "engine/model/robot_interface.h"

namespace armlab::contract {

// `command`: a valid command of robot.command_kind(). Leaves the robot kInactive.
inline void ExpectLifecycleContract(RobotInterface& robot, const Eigen::VectorXd& command) {
  std::string why;
  ASSERT_TRUE(robot.Configure(&why)) << why;
  EXPECT_EQ(robot.lifecycle(), RobotLifecycle::kInactive) << robot.StatusText();
  JointState s;
  ASSERT_TRUE(robot.Read(&s));
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.q.size(), robot.dof());
  EXPECT_TRUE(s.qd.size() == 0 || s.qd.size() == robot.dof());
  EXPECT_FALSE(robot.Write(command)) << "a command before Activate()";

  ASSERT_TRUE(robot.Activate(&why)) << why;
  EXPECT_EQ(robot.lifecycle(), RobotLifecycle::kActive) << robot.StatusText();
  Eigen::VectorXd nan = command;
  nan[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(robot.Write(nan)) << "a non-finite command";
  EXPECT_FALSE(robot.Write(Eigen::VectorXd::Zero(robot.dof() + 1))) << "a wrong-sized command";
  EXPECT_TRUE(robot.Write(command)) << robot.StatusText();

  robot.Deactivate();
  EXPECT_EQ(robot.lifecycle(), RobotLifecycle::kInactive) << robot.StatusText();
  EXPECT_FALSE(robot.Write(command)) << "a command after Deactivate()";
  ASSERT_TRUE(robot.Read(&s));
  EXPECT_EQ(s.q.size(), robot.dof());
}

}  // namespace armlab::contract
