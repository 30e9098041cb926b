// The headless mode through the real command line: the built `armlab` binary (ARMLAB_EXE).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/common/cli_util.h"

namespace {

namespace fs = std::filesystem;

using namespace armlab::test;

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// The paper's scenario with its expect block (mse_x <= 5.01e-5, ...): exit 0, and the figures
// of metrics.json named as issue 3 asks.
TEST(HeadlessCli, PaperSpiralMeetsItsExpectations) {
  const std::string out = TempDir("paper");
  const Result r = Armlab("run --scenario " + Scenario("paper_spiral.json") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("all 3 expectations hold"), std::string::npos) << r.output;
  const auto m = ReadJson(out + "/metrics.json");
  EXPECT_EQ(m["status"], "finished");
  EXPECT_EQ(m["ticks"], 8000);
  for (const char* k : {"mse_x", "mse_y", "mse_z", "rms_x", "rms_y", "rms_z"}) {
    ASSERT_TRUE(m.contains(k)) << k;
  }
  EXPECT_LE(m["mse_x"].get<double>(), 5.01e-5);
  EXPECT_LE(m["mse_y"].get<double>(), 4.45e-5);
  EXPECT_LE(m["mse_z"].get<double>(), 1.39e-5);
  EXPECT_NEAR(m["rms_x"].get<double>(), std::sqrt(m["mse_x"].get<double>()), 1e-15);
  // The CSV: header with `time` first and SI units, one row per tick, every plot written.
  std::ifstream csv(out + "/log.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("time,q_d_1_rad,", 0), 0u) << header;
  for (const char* col : {"e_x_m", "tau_1_Nm", "rho_hat_1_Nm", "rho_lumped_1_Nm", "rho_1_Nm",
                          "f_hat_1_Nm", "f_1_Nm", "r_1_rad_s", "w_norm_M", "qw_d"}) {
    EXPECT_NE(header.find(col), std::string::npos) << col;
  }
  long rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 8000);
  for (const char* svg : {"tracking.svg", "errors.svg", "torques.svg", "disturbance.svg"}) {
    EXPECT_NE(Read(out + "/" + svg).find("<polyline"), std::string::npos) << svg;
  }
}

// The paper's arm is known by its URDF's robot name, not by where the file is: the shipped
// assets copied to another folder (an installed copy, another checkout) give the same run, byte
// for byte (the copy used to be taken for another arm, kept to its joint limits, and the spiral
// was refused at t = 0 as unreachable).
TEST(HeadlessCli, ACopyOfTheAssetsElsewhereRunsTheSameArm) {
  const std::string dir = TempDir("assets_copy");
  fs::copy(fs::path(ARMLAB_SOURCE_DIR) / "assets", dir + "/assets", fs::copy_options::recursive);
  const std::string set = " --set duration_s=0.3 --out ";
  const Result here = Armlab("run --scenario " + Scenario("paper_spiral.json") + set + dir + "/a");
  ASSERT_EQ(here.exit_code, 0) << here.output;
  const Result copy =
      Armlab("run --scenario " + dir + "/assets/scenarios/paper_spiral.json" + set + dir + "/b");
  ASSERT_EQ(copy.exit_code, 0) << copy.output;
  EXPECT_EQ(Read(dir + "/b/log.csv"), Read(dir + "/a/log.csv"));
  // The spiral leaves the arm's joint limits: reported, the same from either copy.
  const double outside = ReadJson(dir + "/a/metrics.json")["reference_outside_limits_rad"];
  EXPECT_GT(outside, 0.1);
  EXPECT_EQ(ReadJson(dir + "/b/metrics.json")["reference_outside_limits_rad"].get<double>(),
            outside);
  // The same file under another robot name is another arm: kept to its limits, the spiral is
  // refused before running.
  std::string urdf = Read(dir + "/assets/r7f_arm.urdf");
  const std::string name = "<robot name=\"r7f_arm\">";
  ASSERT_NE(urdf.find(name), std::string::npos);
  urdf.replace(urdf.find(name), name.size(), "<robot name=\"my_arm\">");
  std::ofstream(dir + "/assets/r7f_arm.urdf") << urdf;
  const Result other =
      Armlab("run --scenario " + dir + "/assets/scenarios/paper_spiral.json" + set + dir + "/c");
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("not reachable within the joint limits"), std::string::npos)
      << other.output;
}

// A violated expectation makes the run exit 1 and names the figure.
TEST(HeadlessCli, ViolatedExpectationExitsOne) {
  const std::string out = TempDir("expect");
  const Result r =
      Armlab("run --scenario " + Scenario("paper_spiral.json") +
             " --set duration_s=0.5 --set expect.rms_x_max=1e-12 --no-plots --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("expect.rms_x_max"), std::string::npos) << r.output;
}

struct BadCase {
  const char* name;
  const char* json;
  const char* field;  // what the message must name
};

// Unknown fields, wrong types and out-of-range values: exit 2, the message names file and field.
TEST(HeadlessCli, BadScenarioFilesNameTheField) {
  const std::string dir = TempDir("bad");
  const BadCase cases[] = {
      {"unknown_top.json", R"({"duration": 8})", "'duration'"},
      {"unknown_nested.json", R"({"disturbances": {"friction": {"coulomb": 2}}})",
       "'disturbances.friction.coulomb'"},
      {"wrong_type.json", R"({"duration_s": "eight"})", "'duration_s'"},
      {"wrong_type_nested.json", R"({"rates": {"control_hz": [1000]}})", "'rates.control_hz'"},
      {"out_of_range.json", R"({"model_uncertainty": -2})", "'model_uncertainty'"},
      {"out_of_range_joint.json",
       R"({"disturbances": {"friction": {"viscous_Nms": [0.8, 0.8, -1, 0.8, 0.8, 0.8]}}})",
       "'disturbances.friction.viscous_Nms[2]'"},
      {"wrong_size.json", R"({"disturbances": {"joint_torque": {"amplitude_Nm": [1, 2]}}})",
       "'disturbances.joint_torque.amplitude_Nm'"},
      {"bad_enum.json", R"({"gravity": "down"})", "'gravity'"},
      {"unknown_gain.json", R"({"controller": {"gains": {"no_such_gain": 1}}})",
       "'controller.gains.no_such_gain'"},
      {"unknown_controller.json", R"({"controller": {"name": "lqr"}})", "'controller.name'"},
      {"unknown_expect.json", R"({"expect": {"mse_w_max": 1}})", "'expect.mse_w_max'"},
      {"not_json.json", R"({"duration_s": 8,})", "not valid JSON"},
  };
  for (const BadCase& c : cases) {
    const std::string path = Write(dir, c.name, c.json);
    const Result r = Armlab("run --scenario " + path + " --out " + dir + "/out");
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(path), std::string::npos) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.field), std::string::npos) << c.name << ": " << r.output;
  }
  // A bad --set value is named the same way.
  const Result r = Armlab("run --scenario " + Scenario("paper_spiral.json") +
                          " --set rates.substeps=0 --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("'rates.substeps'"), std::string::npos) << r.output;
}

// A runaway run stops with "diverged at t = ..." and exit 1; no NaN or Inf in the CSV.
TEST(HeadlessCli, DivergenceStopsWithExitOneAndNoNan) {
  const std::string out = TempDir("diverge");
  // The paper's scenario under smc_ndo with a torque bound below its peak torque (7.4 N m
  // after the 10 N step at t = 2 s, at most 6.1 N m before): the runaway-torque rule fires
  // mid-run. (rbf_ndo's cold-start transient already peaks at 7.9 N m at t = 0.1 s.)
  const Result r = Armlab("run --scenario " + Scenario("paper_spiral.json") +
                          " --controller smc_ndo --set divergence.max_torque_Nm=7 --no-plots"
                          " --out " +
                          out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("diverged at t = "), std::string::npos) << r.output;
  const auto m = ReadJson(out + "/metrics.json");
  EXPECT_EQ(m["status"], "diverged");
  const std::string csv = Read(out + "/log.csv");
  EXPECT_EQ(csv.find("nan"), std::string::npos);
  EXPECT_EQ(csv.find("inf"), std::string::npos);
  // The log stops at the divergence.
  const long rows = std::count(csv.begin(), csv.end(), '\n') - 1;
  EXPECT_EQ(rows, m["ticks"].get<long>()) << "one row per tick before the divergence";
  EXPECT_GT(rows, 1000);
  EXPECT_LT(rows, 8000);
}

// Every sweep point runs (as its own process) and lands in points.csv (tests/study has more).
TEST(HeadlessCli, SweepProducesEveryPoint) {
  const std::string out = TempDir("sweep");
  const Result r = Armlab("sweep --scenario " + Scenario("paper_spiral.json") +
                          " --param gains.ndo_c=10,60,120 --set duration_s=0.3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string csv = Read(out + "/points.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;
  for (int i = 0; i < 3; ++i) {
    char dir[32];
    std::snprintf(dir, sizeof dir, "/point_%04d", i);
    const auto m = ReadJson(out + dir + "/metrics.json");
    EXPECT_EQ(m["status"], "finished") << dir;
  }
  for (const char* v : {"\n0,10,", "\n1,60,", "\n2,120,"}) {
    EXPECT_NE(csv.find(v), std::string::npos) << v;
  }
  // jobs.txt: one `armlab run` per point, for a cluster scheduler.
  const std::string jobs = Read(out + "/jobs.txt");
  EXPECT_EQ(std::count(jobs.begin(), jobs.end(), '\n'), 3);
  EXPECT_NE(jobs.find("'gains.ndo_c=120'"), std::string::npos) << jobs;
  // A point is deterministic: the same command gives the same metrics.
  const Result again = Armlab("run --scenario " + Scenario("paper_spiral.json") +
                              " --set duration_s=0.3 --set gains.ndo_c=60 --no-plots --no-csv "
                              "--quiet --out " +
                              out + "/again");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const auto m1 = ReadJson(out + "/point_0001/metrics.json");
  const auto m2 = ReadJson(out + "/again/metrics.json");
  for (const char* k : {"mse_x", "mse_y", "mse_z", "peak_torque", "chatter"}) {
    EXPECT_EQ(m1[k].get<double>(), m2[k].get<double>()) << k;
  }
}

// The compare table has a row for every controller, and the paper gain set's outcome.
TEST(HeadlessCli, CompareTableHasEveryController) {
  const std::string out = TempDir("compare");
  const Result r = Armlab("compare --scenario " + Scenario("paper_spiral.json") +
                          " --set duration_s=0.3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string md = Read(out + "/table.md");
  const std::string csv = Read(out + "/table.csv");
  for (const char* c : {"rbf_ndo", "smc_ndo", "smc_sign", "pd_ndo", "fa_smc", "ctc"}) {
    EXPECT_NE(md.find(std::string("| ") + c + " | default |"), std::string::npos) << c << "\n"
                                                                                  << md;
    EXPECT_NE(csv.find(std::string("\n") + c + ",default,"), std::string::npos) << c;
  }
  EXPECT_NE(md.find("| rbf_ndo | paper |"), std::string::npos) << md;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 8) << csv;
  EXPECT_NE(Read(out + "/errors_overlay.svg").find("<polyline"), std::string::npos);
}

}  // namespace
