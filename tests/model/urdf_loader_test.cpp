// The URDF loader on good and bad input, and the real robot's description.
#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "engine/model/dynamics.h"
#include "engine/model/r7_fit.h"
#include "engine/model/r7_mapping.h"
#include "test_urdfs.h"

namespace armlab {
namespace {

std::string ErrorOf(const std::string& xml, const LoadOptions& opt = {}) {
  try {
    LoadUrdfString(xml, "test.urdf", opt);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "no error";
}

const char* kTwoLinks = R"(<robot name="r">
  <link name="a"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <link name="b"><inertial><mass value="MASS"/>
    <inertia ixx="IXX" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
</robot>)";

std::string TwoLinks(const std::string& mass, const std::string& ixx) {
  std::string s = kTwoLinks;
  s.replace(s.find("MASS"), 4, mass);
  s.replace(s.find("IXX"), 3, ixx);
  return s;
}

TEST(Loader, MissingFileNamesIt) {
  try {
    LoadUrdf("/nonexistent/arm.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_STREQ(e.what(),
                 "/nonexistent/arm.urdf: cannot open the URDF file (No such file or directory)");
  }
}

TEST(Loader, XmlErrorHasLineAndColumn) {
  EXPECT_EQ(ErrorOf("<robot name=\"x\">\n<link name=\"a\">\n</robot>").rfind("test.urdf:3:", 0),
            0u);
}

TEST(Loader, InvalidUrdfSaysWhy) {
  const std::string e = ErrorOf("<robot name=\"x\"><joint name=\"j\" type=\"revolute\"/></robot>");
  EXPECT_NE(e.find("test.urdf: not a valid URDF"), std::string::npos) << e;
}

TEST(Loader, UnknownLinksAreNamed) {
  const std::string xml = TwoLinks("1", "1");
  EXPECT_NE(ErrorOf(xml, {"", "zzz"}).find("unknown tip link 'zzz' (links: a, b)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(xml, {"q", ""}).find("unknown base link 'q'"), std::string::npos);
}

TEST(Loader, NoChainBetweenLinks) {
  EXPECT_NE(
      ErrorOf(TwoLinks("1", "1"), {"b", "a"}).find("no chain from base link 'b' to tip link 'a'"),
      std::string::npos);
}

TEST(Loader, NonPositiveMassAndInertia) {
  EXPECT_NE(ErrorOf(TwoLinks("0", "1")).find("link 'b': <inertial><mass"), std::string::npos);
  EXPECT_NE(ErrorOf(TwoLinks("-2", "1")).find("is not positive"), std::string::npos);
  EXPECT_NE(ErrorOf(TwoLinks("1", "-1"))
                .find("link 'b': <inertial><inertia> is not positive "
                      "definite"),
            std::string::npos);
}

TEST(Loader, MimicJointInChainIsRefused) {
  const std::string xml = R"(<robot name="r"><link name="a"/><link name="b"/><link name="c"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="j1"/></joint></robot>)";
  EXPECT_NE(ErrorOf(xml).find("joint 'j2' inside the chain a -> c is a <mimic> joint of 'j1'"),
            std::string::npos);
  // Off the chain (tip b), the same mimic joint is ignored with a note.
  const ArmModel m = LoadUrdfString(xml, "test.urdf", {"a", "b"});
  EXPECT_EQ(m.dof(), 1);
  ASSERT_EQ(m.notes.size(), 1u);
  EXPECT_NE(m.notes[0].find("outside the chain a -> b ignored: j2"), std::string::npos);
}

TEST(Loader, FixedJointsMergeAndDefaultsComeFromTheFile) {
  const ArmModel m = LoadUrdfString(testing::RandomChainUrdf(9), "r9");
  EXPECT_EQ(m.base_link, "base");
  EXPECT_EQ(m.tip_link, "tool");
  EXPECT_EQ(m.dof(), 7);
  EXPECT_EQ(m.joints[2].type, JointType::kPrismatic);
  EXPECT_EQ(m.joints[4].type, JointType::kContinuous);
  EXPECT_FALSE(m.joints[4].limits.has_position);
  EXPECT_NEAR(m.joints[0].axis.norm(), 1.0, 1e-15);
  // l3_extra is merged into the body of l3; frames keep both.
  EXPECT_GE(m.FrameIndex("l3_extra"), 0);
  EXPECT_EQ(m.frames[static_cast<size_t>(m.FrameIndex("l3_extra"))].body, 3);
  EXPECT_EQ(m.tip().name, "tool");
}

TEST(Loader, AssetCarriesTheDerivedGravity) {
  const ArmModel m = LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf");
  EXPECT_LT((m.gravity - R7Mapping::Fitted().Gravity()).norm(), 1e-12);
  EXPECT_NEAR(m.gravity.norm(), 9.81, 1e-12);
}

// The shipped real arm (scripts/gen_r7f_right_arm.py), without ../shared.
TEST(Loader, RealArmAsset) {
  const ArmModel m = LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_right_arm.urdf");
  ASSERT_EQ(m.dof(), 7);
  EXPECT_EQ(m.joints.front().name, "r_shoulder_p_joint");
  EXPECT_EQ(m.joints.back().name, "r_wrist_r_joint");
  EXPECT_EQ(m.base_link, "body_link");
  EXPECT_EQ(m.tip_link, "r_eef_grasp_link");
  for (const Joint& j : m.joints) {
    EXPECT_EQ(j.type, JointType::kRevolute);
    EXPECT_TRUE(j.limits.has_position);
    EXPECT_DOUBLE_EQ(j.limits.effort, 10.0);
  }
  EXPECT_NEAR(m.gravity.z(), -9.81, 1e-12);
}

class RealRobot : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = std::string(ARMLAB_SHARED_DIR) + "/seed_r7/noid.urdf";
    if (!std::ifstream(path_)) GTEST_SKIP() << path_ << " absent";
  }
  std::string path_;
};

TEST_F(RealRobot, RightArmChains) {
  const ArmModel grasp = LoadUrdf(path_, {"body_link", "r_eef_grasp_link"});
  ASSERT_EQ(grasp.dof(), 7);
  EXPECT_EQ(grasp.joints.front().name, "r_shoulder_p_joint");
  EXPECT_EQ(grasp.joints.back().name, "r_wrist_r_joint");
  const char* names[6] = {"r_shoulder_p_joint", "r_shoulder_r_joint", "r_shoulder_y_joint",
                          "r_elbow_joint",      "r_wrist_y_joint",    "r_wrist_p_joint"};
  const ArmModel wrist = LoadUrdf(path_, {"body_link", "r_wrist_center"});
  ASSERT_EQ(wrist.dof(), 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(wrist.joints[static_cast<size_t>(i)].name, names[i]);
    EXPECT_EQ(R7Mapping::RealJointNames()[static_cast<size_t>(i)], std::string(names[i]));
  }
  EXPECT_NEAR(grasp.joints[0].limits.lower, -1.535, 1e-12);
  EXPECT_NEAR(grasp.joints[0].limits.velocity, 0.4, 1e-12);
}

// The asset is noid.urdf's right arm: same joints, limits, masses, inertias and FK.
TEST_F(RealRobot, AssetAgreesWithNoid) {
  const ArmModel noid = LoadUrdf(path_, {"body_link", "r_eef_grasp_link"});
  const ArmModel asset = LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_right_arm.urdf");
  ASSERT_EQ(asset.dof(), noid.dof());
  for (size_t i = 0; i < noid.joints.size(); ++i) {
    EXPECT_EQ(asset.joints[i].name, noid.joints[i].name);
    EXPECT_EQ(asset.joints[i].limits.lower, noid.joints[i].limits.lower);
    EXPECT_EQ(asset.joints[i].limits.upper, noid.joints[i].limits.upper);
    EXPECT_EQ(asset.joints[i].limits.velocity, noid.joints[i].limits.velocity);
    EXPECT_EQ(asset.joints[i].limits.effort, noid.joints[i].limits.effort);
    EXPECT_NEAR(asset.bodies[i].mass, noid.bodies[i].mass, 1e-12);
    EXPECT_LT((asset.bodies[i].com - noid.bodies[i].com).norm(), 1e-12);
    EXPECT_LT((asset.bodies[i].inertia - noid.bodies[i].inertia).norm(), 1e-12);
  }
  // noid.urdf's other mimic joints (legs, left hand) are outside this chain: one note.
  ASSERT_EQ(noid.notes.size(), 1u);
  EXPECT_NE(noid.notes[0].find("ankle_joint_mimic"), std::string::npos);
  ArmData da(noid), db(asset);
  std::mt19937 rng(11);
  const Eigen::VectorXd lo = noid.LowerLimits(), hi = noid.UpperLimits();
  for (int k = 0; k < 200; ++k) {
    Eigen::VectorXd q(7);
    for (int j = 0; j < 7; ++j) {
      q[j] = std::uniform_real_distribution<double>(lo[j] - 0.5, hi[j] + 0.5)(rng);
    }
    const Eigen::Isometry3d a = TipPose(noid, da, q);
    const Eigen::Isometry3d b = TipPose(asset, db, q);
    EXPECT_LT((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), 1e-9) << "q " << q.transpose();
    EXPECT_LT((MassMatrix(noid, da, q) - MassMatrix(asset, db, q)).norm(), 1e-9);
  }
}

TEST_F(RealRobot, FittedMappingHoldsItsResidual) {
  const ArmModel dh = LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf");
  const ArmModel real = LoadUrdf(path_, {"body_link", "r_wrist_center"});
  const R7Mapping& m = R7Mapping::Fitted();
  double rms_m = 0, rms_rad = 0;
  R7MappingResidual(m, dh, real, 500, 99, &rms_m, &rms_rad);
  // Measured on these 500 poses: 2.06 mm and 0.7 deg (the shoulder-pitch axis tilt that the
  // D-H ignores).
  EXPECT_LT(rms_m, 2.2e-3);
  EXPECT_LT(rms_rad, 0.75 * M_PI / 180.0);
  // A real pose maps back and forth exactly.
  Eigen::Matrix<double, 6, 1> q;
  q << -0.3, -0.4, 0.2, -1.0, 0.1, 0.05;
  EXPECT_LT((m.ToReal(m.ToDh(q)) - q).norm(), 1e-15);
  // The asset's joint limits are the real ones carried over.
  for (int j = 0; j < 6; ++j) {
    const JointLimits& l = dh.joints[static_cast<size_t>(j)].limits;
    const JointLimits& r = real.joints[static_cast<size_t>(j)].limits;
    const double a = m.sign[static_cast<size_t>(j)] * l.lower + m.offset[static_cast<size_t>(j)];
    const double b = m.sign[static_cast<size_t>(j)] * l.upper + m.offset[static_cast<size_t>(j)];
    EXPECT_NEAR(std::min(a, b), r.lower, 1e-9);
    EXPECT_NEAR(std::max(a, b), r.upper, 1e-9);
  }
}

}  // namespace
}  // namespace armlab
