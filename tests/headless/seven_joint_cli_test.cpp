// The joint-count-generic data path through the real command line: `armlab run` on a
// generated 7-joint chain writes every joint's columns in log.csv.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/common/seven_joint.h"

namespace {

namespace fs = std::filesystem;
using armlab::testing::kJoints;
using armlab::testing::SevenJointScenario;

std::string TempDir(const std::string& name) {
  const std::string dir = std::string(HEADLESS_TEST_TMP) + "/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

int Armlab(const std::string& args, std::string* out) {
  const std::string cmd = std::string("'") + ARMLAB_EXE + "' " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, p)) out->append(buf, n);
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(SevenJointCli, RunWritesEveryJointInTheCsv) {
  const std::string dir = TempDir("seven_cli");
  const std::string scenario = SevenJointScenario(dir);
  std::string out;
  ASSERT_EQ(Armlab("run --scenario '" + scenario + "' --out '" + dir +
                       "/out' --set gains.ndo_method=exact",
                   &out),
            0)
      << out;
  std::ifstream f(dir + "/out/log.csv");
  ASSERT_TRUE(f) << out;
  std::string header, row, last;
  std::getline(f, header);
  size_t rows = 0;
  while (std::getline(f, row)) {
    if (!row.empty()) last = row, ++rows;
  }
  EXPECT_EQ(rows, 500u);
  for (const char* prefix :
       {"q_d_", "q_", "e_", "tau_", "rho_hat_", "rho_", "f_hat_", "f_", "r_"}) {
    for (int j = 1; j <= kJoints; ++j) {
      EXPECT_NE(header.find(std::string(",") + prefix + std::to_string(j) + "_"), std::string::npos)
          << prefix << j;
    }
  }
  EXPECT_EQ(std::count(header.begin(), header.end(), ','),
            std::count(last.begin(), last.end(), ','));
  // A kind mismatch on the command line: exit 2 naming the field.
  out.clear();
  EXPECT_EQ(
      Armlab("run --scenario '" + scenario + "' --out '" + dir + "/bad' --set gains.ndo_on=0.5",
             &out),
      2)
      << out;
  EXPECT_NE(out.find("controller.gains.ndo_on"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(
      Armlab("run --scenario '" + scenario + "' --out '" + dir + "/bad' --set gains.ndo_method=rk9",
             &out),
      2)
      << out;
  EXPECT_NE(out.find("exact, euler"), std::string::npos) << out;
}

}  // namespace
