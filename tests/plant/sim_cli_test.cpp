// `armlab sim` as a user runs it: the real executable, its exit codes, messages and CSV.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Result {
  int code;
  std::string output;  // stdout + stderr
};

Result RunArmlab(const std::string& args) {
  const std::string cmd = std::string(ARMLAB_EXE) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t got;
  while ((got = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, got);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("armlab_sim_test_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  return dir.string();
}

std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

int Column(const std::vector<std::string>& header, const std::string& name) {
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == name) return static_cast<int>(i);
  }
  return -1;
}

TEST(SimCommand, FreeFallWritesCsvWithUnitsAndConservesEnergy) {
  const std::string out = TempDir("fall");
  const Result r = RunArmlab("sim --duration 0.5 --out " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rows = ReadCsv(out + "/sim.csv");
  ASSERT_EQ(rows.size(), 502u);  // header + t = 0 + 500 steps
  const auto& h = rows[0];
  EXPECT_EQ(h[0], "time");
  for (const char* col : {"q_1_rad", "qd_6_rad_s", "tau_3_Nm", "friction_2_Nm", "rho_6_Nm",
                          "tau_ext_1_Nm", "tip_z_m", "energy_J"}) {
    EXPECT_GE(Column(h, col), 0) << col;
  }
  EXPECT_DOUBLE_EQ(std::stod(rows.back()[0]), 0.5);
  const int e = Column(h, "energy_J");
  double lo = 1e300, hi = -1e300;
  for (size_t k = 1; k < rows.size(); ++k) {
    lo = std::min(lo, std::stod(rows[k][e]));
    hi = std::max(hi, std::stod(rows[k][e]));
  }
  EXPECT_LT(hi - lo, 1e-6);  // RK4 free fall (measured 2.5e-8 J over 1 s)
  EXPECT_TRUE(std::filesystem::exists(out + "/sim.json"));
  std::filesystem::remove_all(out);
}

TEST(SimCommand, PaperDisturbancesAppearInTheLog) {
  const std::string out = TempDir("paper");
  const Result r = RunArmlab(
      "sim --duration 0.3 --torque-profile gravity --coulomb 2 --viscous 0.8 --tau-d sin:0.8:1 "
      "--tip-force 0,0,-10 --tip-force-at 0.1 --q0 0.5,2.5,-1.5,-1.5,0,0 --out " +
      out);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rows = ReadCsv(out + "/sim.csv");
  const auto& h = rows[0];
  const int tau_d = Column(h, "tau_d_1_Nm"), ext = Column(h, "tau_ext_2_Nm");
  const int rho = Column(h, "rho_2_Nm"), fr = Column(h, "friction_2_Nm");
  const int td2 = Column(h, "tau_d_2_Nm");
  // Row k holds the step that ended at t = k ms; tau_d of that step is 0.8 sin(t_start).
  EXPECT_NEAR(std::stod(rows[201][tau_d]), 0.8 * std::sin(0.2 - 0.001), 1e-9);
  EXPECT_EQ(std::stod(rows[50][ext]), 0.0);  // before the force step
  EXPECT_NE(std::stod(rows[150][ext]), 0.0);
  for (size_t k = 1; k < rows.size(); ++k) {
    const double lhs = std::stod(rows[k][rho]);
    const double rhs = std::stod(rows[k][td2]) + std::stod(rows[k][ext]) - std::stod(rows[k][fr]);
    ASSERT_NEAR(lhs, rhs, 1e-9) << "row " << k;
  }
  std::filesystem::remove_all(out);
}

TEST(SimCommand, TorqueProfileFile) {
  const std::string out = TempDir("file");
  std::filesystem::create_directories(out);
  {
    std::ofstream f(out + "/tau.csv");
    f << "time,tau_1_Nm,tau_2_Nm,tau_3_Nm,tau_4_Nm,tau_5_Nm,tau_6_Nm\n0,0,0,0,0,0,0\n"
         "0.05,0.1,0,0,0,0,0\n";
  }
  const Result r = RunArmlab("sim --duration 0.1 --gravity 0,0,0 --torque-profile file:" + out +
                             "/tau.csv --out " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rows = ReadCsv(out + "/sim.csv");
  const int tau1 = Column(rows[0], "tau_1_Nm");
  // rows[k + 1] is the step that started at t = k ms (zero-order hold of the file).
  EXPECT_EQ(std::stod(rows[50][tau1]), 0.0);
  EXPECT_EQ(std::stod(rows[51][tau1]), 0.0);
  EXPECT_EQ(std::stod(rows[52][tau1]), 0.1);
  std::filesystem::remove_all(out);
}

TEST(SimCommand, BadInputExitsTwoAndNamesTheProblem) {
  const std::string out = TempDir("bad");
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {"sim --urdf /nonexistent/arm.urdf --out " + out, "/nonexistent/arm.urdf"},
      {"sim --torque-profile wobble:1 --out " + out, "--torque-profile"},
      {"sim --q0 1,2 --out " + out, "--q0"},
      {"sim --tau-d gravity --out " + out, "--tau-d"},
      {"sim --integrator verlet --out " + out, "--integrator"},
      {"sim --torque-profile file:/nonexistent.csv --out " + out, "/nonexistent.csv"},
      {"sim --urdf " + std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf --tip nolink --out " +
           out,
       "nolink"},
      {"sim", "--out"},
  };
  for (const Case& c : cases) {
    const Result r = RunArmlab(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.args << "\n" << r.output;
  }
  std::filesystem::remove_all(out);
}

TEST(SimCommand, DivergenceExitsOneWithReason) {
  const std::string out = TempDir("div");
  const Result r = RunArmlab("sim --torque-profile const:1e5 --duration 0.1 --out " + out);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("diverged"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("max_speed"), std::string::npos) << r.output;
  std::filesystem::remove_all(out);
}

}  // namespace
