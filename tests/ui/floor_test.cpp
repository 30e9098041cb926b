// The 3D view's floor grid under the arm (ui/viewport.h FloorBelow, LowestPoint): no pose within
// the joint limits reaches below it. The paper's arm has its base at the shoulder (the D-H frame
// 0), and some of its poses within the real arm's limits hang further down than the 0.55 m the
// grid used to be drawn at under every arm (issue 21: the measured ghost "stands through the
// floor grid").
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "ui/viewport.h"

namespace {

using armlab::ArmData;
using armlab::ArmModel;
using armlab::Geometry;

// The lowest point (world z) of the arm drawn at q: every body's visuals and stand-ins.
double LowestAt(const ArmModel& model, const armlab::ui::MeshStandIns& stand_ins,
                const Eigen::Matrix3f& W, ArmData& data, const Eigen::VectorXd& q) {
  armlab::ForwardKinematics(model, data, q);
  Eigen::Isometry3d world = Eigen::Isometry3d::Identity();
  world.linear() = W.cast<double>();
  double z = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < model.bodies.size(); ++i) {
    const Eigen::Isometry3d body = world * data.oMb[i];
    for (const Geometry& g : model.bodies[i].visuals)
      z = std::min(z, armlab::ui::LowestPoint(g, body));
    for (const Geometry& g : stand_ins.bodies[i]) z = std::min(z, armlab::ui::LowestPoint(g, body));
  }
  return z;
}

// Lowest over 20000 poses drawn uniformly within the joint limits, and the corners of the box.
double LowestWithinLimits(const ArmModel& model) {
  const auto stand_ins = armlab::ui::MakeMeshStandIns(model);
  const Eigen::Matrix3f W = armlab::ui::WorldFromBase(model.gravity);
  ArmData data(model);
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double lowest = std::numeric_limits<double>::infinity();
  Eigen::VectorXd q(model.dof());
  for (int k = 0; k < 20000; ++k) {
    for (int j = 0; j < model.dof(); ++j) q[j] = lo[j] + u(rng) * (hi[j] - lo[j]);
    lowest = std::min(lowest, LowestAt(model, stand_ins, W, data, q));
  }
  for (int c = 0; c < (1 << model.dof()); ++c) {
    for (int j = 0; j < model.dof(); ++j) q[j] = (c >> j) & 1 ? hi[j] : lo[j];
    lowest = std::min(lowest, LowestAt(model, stand_ins, W, data, q));
  }
  return lowest;
}

TEST(FloorGrid, NoPoseOfThePaperArmWithinItsLimitsReachesBelowTheGrid) {
  const ArmModel model = armlab::LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf");
  const float floor = armlab::ui::FloorBelow(model, armlab::ui::WorldFromBase(model.gravity));
  const double lowest = LowestWithinLimits(model);
  std::cout << "paper arm: floor grid at " << floor << " m, the lowest point within the limits "
            << lowest << " m\n";
  EXPECT_GT(lowest, floor);
  // Some of those poses hang below the height the grid had for every arm.
  EXPECT_LT(lowest, -0.55);
  EXPECT_LT(floor, lowest - 0.04);  // 5 cm under what FloorBelow found (its own 3064 poses)
  EXPECT_GT(floor, lowest - 0.25);  // not far below: the grid stays in the camera's frame
}

TEST(FloorGrid, TheRealRightArmOnItsTorsoStaysAboveTheGrid) {
  const ArmModel model =
      armlab::LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_right_arm.urdf");
  const float floor = armlab::ui::FloorBelow(model, armlab::ui::WorldFromBase(model.gravity));
  const double lowest = LowestWithinLimits(model);
  std::cout << "real right arm: floor grid at " << floor << " m, the lowest point " << lowest
            << " m\n";
  EXPECT_GT(lowest, floor);
  EXPECT_LE(floor, -0.55f);
}

TEST(FloorGrid, LowestPointOfEachGeometryKind) {
  Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
  at.translation() << 0.0, 0.0, 1.0;
  Geometry box;
  box.kind = Geometry::Kind::kBox;
  box.size << 0.2, 0.4, 0.6;
  EXPECT_NEAR(armlab::ui::LowestPoint(box, at), 0.7, 1e-12);
  Geometry cyl;
  cyl.kind = Geometry::Kind::kCylinder;
  cyl.size << 0.1, 0.5, 0.0;  // radius, length along z
  EXPECT_NEAR(armlab::ui::LowestPoint(cyl, at), 0.75, 1e-12);
  Eigen::Isometry3d lying = at;  // its axis horizontal: the radius is what hangs down
  lying.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_NEAR(armlab::ui::LowestPoint(cyl, lying), 0.9, 1e-12);
  Geometry cap = cyl;
  cap.kind = Geometry::Kind::kCapsule;
  EXPECT_NEAR(armlab::ui::LowestPoint(cap, at), 0.65, 1e-12);
  Geometry ball;
  ball.kind = Geometry::Kind::kSphere;
  ball.size << 0.3, 0.0, 0.0;
  EXPECT_NEAR(armlab::ui::LowestPoint(ball, at), 0.7, 1e-12);
  Geometry mesh;
  mesh.kind = Geometry::Kind::kMesh;
  EXPECT_EQ(armlab::ui::LowestPoint(mesh, at), std::numeric_limits<double>::infinity());
}

}  // namespace
