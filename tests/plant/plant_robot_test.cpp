// The Bullet plant behind the hardware seam (engine/model/robot_interface.h): the same
// lifecycle contract as the robot link (tests/link), effort commands that step it, and a
// divergence reported as a fault.
#include <gtest/gtest.h>

#include "engine/plant/bullet_plant.h"
#include "plant_test_util.h"
#include "tests/common/robot_contract.h"

namespace armlab {
namespace {

using test::AssetModel;

TEST(PlantAsRobot, KeepsTheLifecycleContract) {
  const ArmModel model = AssetModel();
  BulletPlant plant(model);
  plant.Reset(Eigen::VectorXd::Zero(model.dof()));
  RobotInterface& robot = plant;
  EXPECT_EQ(robot.command_kind(), CommandKind::kEffort);
  EXPECT_EQ(robot.lifecycle(), RobotLifecycle::kInactive);
  contract::ExpectLifecycleContract(robot, Eigen::VectorXd::Zero(model.dof()));
  // Exactly one Write() was accepted: one step of dt, the same as Step() gives.
  JointState s;
  ASSERT_TRUE(robot.Read(&s));
  EXPECT_DOUBLE_EQ(s.t, plant.options().dt);
  EXPECT_EQ(plant.state().steps, 1);
  EXPECT_EQ(s.qd.size(), model.dof());
}

TEST(PlantAsRobot, WriteStepsLikeStepAndDivergenceIsAFault) {
  const ArmModel model = AssetModel();
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(model.dof(), 0.1);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(model.dof(), 0.01);
  BulletPlant direct(model), seam(model);
  direct.Reset(q0);
  seam.Reset(q0);
  RobotInterface& robot = seam;
  std::string why;
  ASSERT_TRUE(robot.Activate(&why)) << why;
  JointState s;
  for (int k = 0; k < 200; ++k) {
    ASSERT_TRUE(direct.Step(tau));
    ASSERT_TRUE(robot.Write(tau));
  }
  ASSERT_TRUE(robot.Read(&s));
  EXPECT_EQ((s.q - direct.state().q).cwiseAbs().maxCoeff(), 0.0);  // the same code path
  EXPECT_EQ((s.qd - direct.state().qd).cwiseAbs().maxCoeff(), 0.0);

  EXPECT_FALSE(robot.Write(Eigen::VectorXd::Constant(model.dof(), 1e15)));
  EXPECT_EQ(robot.lifecycle(), RobotLifecycle::kFault);
  EXPECT_NE(robot.StatusText().find("diverged"), std::string::npos) << robot.StatusText();
  EXPECT_FALSE(robot.Write(tau)) << "no step after a divergence";
  EXPECT_FALSE(robot.Configure(&why));
  EXPECT_NE(why.find("diverged"), std::string::npos) << why;
  seam.Reset(q0);
  EXPECT_EQ(robot.lifecycle(), RobotLifecycle::kActive);
  EXPECT_TRUE(robot.Write(tau));
}

}  // namespace
}  // namespace armlab
