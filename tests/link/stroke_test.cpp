#include "engine/link/stroke.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "engine/link/link_error.h"

namespace armlab::link {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A temporary directory with synthetic, deliberately nonlinear tables (1-degree steps, CRLF
// line ends in two of them, spaces around the values as in the vendor's files).
class SyntheticTables : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/armlab_stroke_XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    Write(
        "shoulder_p.csv", -20, 89, [](double a) { return -0.5 * a - 0.001 * a * a / 2; }, false);
    Write(
        "shoulder_r.csv", 0, 90, [](double a) { return 0.55 * a - 0.0005 * a * a; }, true);
    Write(
        "elbow_p.csv", 0, 180, [](double a) { return -0.1 * a - 0.0007 * a * a; }, true);
    Write(
        "wrist_p.csv", -20, 20, [](double a) { return 0.37 * a + 0.002 * a * std::abs(a); }, false);
    Write(
        "wrist_r.csv", -30, 90, [](double a) { return -0.13 * a - 0.0002 * a * a; }, false);
  }
  void TearDown() override {
    for (const char* f : {"shoulder_p.csv", "shoulder_r.csv", "elbow_p.csv", "wrist_p.csv",
                          "wrist_r.csv", "bad.csv"})
      std::remove((dir_ + "/" + f).c_str());
    ::rmdir(dir_.c_str());
  }
  template <class F>
  void Write(const std::string& name, int lo, int hi, F stroke, bool crlf) {
    std::ofstream out(dir_ + "/" + name, std::ios::binary);
    for (int a = lo; a <= hi; ++a) {
      char line[64];
      std::snprintf(line, sizeof(line), "%d.000 ,%.3f %s", a, stroke(a), crlf ? "\r\n" : "\n");
      out << line;
    }
  }
  std::string dir_;
};

TEST_F(SyntheticTables, LoadsAndInterpolates) {
  const StrokeTable t = StrokeTable::Load(dir_ + "/elbow_p.csv");
  EXPECT_EQ(t.size(), 181u);
  EXPECT_DOUBLE_EQ(t.min_deg(), 0.0);
  EXPECT_DOUBLE_EQ(t.max_deg(), 180.0);
  const double s10 = -0.1 * 10 - 0.0007 * 100, s11 = -0.1 * 11 - 0.0007 * 121;
  EXPECT_NEAR(t.Stroke(10.5), 0.5 * (s10 + s11), 1e-3);
  EXPECT_NEAR(t.Angle(t.Stroke(42.3)), 42.3, 1e-9);
  // Clamped at both ends.
  EXPECT_DOUBLE_EQ(t.Stroke(-5.0), t.Stroke(0.0));
  EXPECT_DOUBLE_EQ(t.Stroke(200.0), t.Stroke(180.0));
  EXPECT_DOUBLE_EQ(t.Angle(1e6), 0.0);  // decreasing table: huge stroke -> lowest angle
}

TEST_F(SyntheticTables, SlotRoundTripOverTheJointRanges) {
  const StrokeModel m = StrokeModel::FromDirectory(dir_);
  std::mt19937 rng(7);
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k) {
    RealJoints q;
    for (int j = 0; j < kRealJoints; ++j)
      q[j] = std::uniform_real_distribution<double>(kRealLower[j], kRealUpper[j])(rng);
    SlotValues s;
    s.fill(kSlotKeep);
    m.ToSlots(q, &s);
    EXPECT_EQ(s[0], kSlotKeep);  // other slots untouched
    const RealJoints back = m.FromSlots(s);
    for (int j = 0; j < kRealJoints; ++j) worst = std::max(worst, std::abs(back[j] - q[j]));
  }
  // The wire LSB is 0.01 mm (0.01 deg for the yaw joints); in angle that is below 2e-3 rad
  // where these tables are flattest.
  EXPECT_LT(worst, 2e-3);
}

TEST_F(SyntheticTables, SlotMapAndDifferentialWrist) {
  const StrokeModel m = StrokeModel::FromDirectory(dir_);
  RealJoints q{};
  q[kShoulderY] = 0.5;
  q[kWristY] = -0.25;
  q[kWristP] = 0.05;
  q[kWristR] = 0.3;
  q[kElbow] = -1.0;
  SlotValues s{};
  m.ToSlots(q, &s);
  EXPECT_EQ(s[kSlotShoulderY], static_cast<std::int16_t>(std::lround(-100 * 0.5 * 180 / kPi)));
  EXPECT_EQ(s[kSlotWristY], static_cast<std::int16_t>(std::lround(100 * 0.25 * 180 / kPi)));
  const double s1 = m.wrist_r.Stroke(0.3 * 180 / kPi), s2 = m.wrist_p.Stroke(-0.05 * 180 / kPi);
  EXPECT_EQ(s[kSlotWrist1], static_cast<std::int16_t>(std::lround(100 * (s1 - s2))));
  EXPECT_EQ(s[kSlotWrist2], static_cast<std::int16_t>(std::lround(100 * (s1 + s2))));
  EXPECT_EQ(s[kSlotElbow],
            static_cast<std::int16_t>(std::lround(100 * m.elbow_p.Stroke(180 - 180 / kPi))));
}

TEST_F(SyntheticTables, BadFilesNameFileAndLine) {
  {
    std::ofstream out(dir_ + "/bad.csv");
    out << "angle_deg,stroke_mm\n0,0\n1,0.5\n2,oops\n";
  }
  try {
    StrokeTable::Load(dir_ + "/bad.csv");
    FAIL() << "no error";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:4"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(dir_ + "/bad.csv");
    out << "0,0\n1,0.5\n2,0.4\n";  // not monotonic
  }
  EXPECT_THROW(StrokeTable::Load(dir_ + "/bad.csv"), LinkError);
  try {
    StrokeModel::FromDirectory(dir_ + "/nowhere");
    FAIL() << "no error";
  } catch (const LinkError& e) {
    EXPECT_NE(std::string(e.what()).find("nowhere/shoulder_p.csv"), std::string::npos);
  }
}

TEST(StrokeModel, BuiltinLinearRoundTripAndRanges) {
  const StrokeModel m = StrokeModel::BuiltinLinear();
  for (int j = 0; j < kRealJoints; ++j) {
    for (double f : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      RealJoints q{0.0, -0.2, 0.0, -0.8, 0.0, 0.0, 0.0};
      q[j] = kRealLower[j] + f * (kRealUpper[j] - kRealLower[j]);
      SlotValues s{};
      m.ToSlots(q, &s);
      const RealJoints back = m.FromSlots(s);
      for (int i = 0; i < kRealJoints; ++i) EXPECT_NEAR(back[i], q[i], 1.3e-3) << j << " " << f;
    }
  }
}

// Optional: the vendor's tables (reference material outside the repo).
TEST(StrokeModel, VendorTablesIfPresent) {
  const std::string dir = std::string(ARMLAB_SHARED_DIR) + "/seed_r7/csv";
  struct stat st {};
  if (::stat((dir + "/elbow_p.csv").c_str(), &st) != 0) GTEST_SKIP() << dir << " is absent";
  const StrokeModel m = StrokeModel::FromDirectory(dir);
  EXPECT_EQ(m.elbow_p.size(), 181u);
  std::mt19937 rng(11);
  double worst = 0.0;
  for (int k = 0; k < 5000; ++k) {
    RealJoints q;
    for (int j = 0; j < kRealJoints; ++j)
      q[j] = std::uniform_real_distribution<double>(kRealLower[j], kRealUpper[j])(rng);
    SlotValues s{};
    m.ToSlots(q, &s);
    const RealJoints back = m.FromSlots(s);
    for (int j = 0; j < kRealJoints; ++j) worst = std::max(worst, std::abs(back[j] - q[j]));
  }
  EXPECT_LT(worst, 2e-3);
}

}  // namespace
}  // namespace armlab::link
