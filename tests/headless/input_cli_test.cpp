// Input hygiene through the real command line (ARMLAB_EXE): non-regular files refused at once
// with exit 2, a deep URDF refused instead of a crash, the work bounds checked before any
// work, whole-number options, gain files named in their errors. Every command is bounded by
// `timeout` (exit 124 on a hang).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/common/cli_util.h"

namespace {

namespace fs = std::filesystem;
using armlab::test::Result;
using armlab::test::Write;

// Bad input must be refused in seconds: 20 s bounds each command (a FIFO blocked for ever).
constexpr int kBound = 20;
Result Armlab(const std::string& args) { return armlab::test::Armlab(args, kBound); }
std::string TempDir(const std::string& name) { return armlab::test::TempDir("inputs_" + name); }
bool Has(const Result& r, const std::string& s) { return r.output.find(s) != std::string::npos; }
const std::string kPaper = armlab::test::Scenario("paper_spiral.json");

std::string Fifo(const std::string& dir, const std::string& name) {
  const std::string path = dir + "/" + name;
  fs::remove(path);
  EXPECT_EQ(mkfifo(path.c_str(), 0600), 0);
  return path;
}

TEST(InputFilesCli, FifosDevicesAndDirectoriesAreRefusedAtOnce) {
  const std::string dir = TempDir("fifo");
  const std::string fifo = Fifo(dir, "pipe");
  const std::string sc = Write(dir, "fifo_urdf.json", "{\"urdf\": \"pipe\"}");
  const std::string out = " --out " + dir + "/out";
  struct Case {
    std::string args, expect;
  };
  const std::vector<Case> cases = {
      {"run --scenario " + fifo + out, fifo + ": the scenario file is a FIFO"},
      {"run --scenario " + sc + out, sc + ": field 'urdf': " + fifo + ": the URDF file is a FIFO"},
      {"run --scenario " + kPaper + " --set duration_s=0.01 --reference " + fifo + out,
       fifo + ": the reference file is a FIFO"},
      {"run --scenario " + kPaper + " --gains " + fifo + out,
       fifo + ": the gain-set file is a FIFO"},
      {"ik --targets " + fifo + " --out " + dir + "/q.csv", fifo + ": the targets file is a FIFO"},
      {"run --scenario /dev/zero" + out, "/dev/zero: the scenario file is a character device"},
      {"info --urdf /dev/urandom", "/dev/urandom: the URDF file is a character device"},
      {"run --scenario " + dir + out, dir + ": the scenario file is a directory"},
  };
  for (const Case& c : cases) {
    const Result r = Armlab(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_TRUE(Has(r, c.expect)) << c.args << "\n" << r.output;
  }
}

TEST(InputFilesCli, ResumeRefusesANonRegularMetricsFile) {
  const std::string dir = TempDir("resume");
  const std::string study = dir + "/study";
  const std::string args = "sweep --scenario " + kPaper +
                           " --set duration_s=0.005 --param gains.kv=100,200 --jobs 1 --out " +
                           study;
  Result r = Armlab(args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string metrics = study + "/point_0000/metrics.json";
  fs::remove(metrics);
  Fifo(study + "/point_0000", "metrics.json");
  r = Armlab(args + " --resume");  // before: blocked for ever on the FIFO
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, metrics + ": the metrics file is a FIFO")) << r.output;
}

TEST(InputFilesCli, DeeplyNestedUrdfIsRefusedNotACrash) {
  // 50,000 nested elements (350 KB) overflowed the stack inside TinyXML: exit 139.
  const std::string dir = TempDir("nest");
  std::string xml = "<robot name=\"d\">";
  for (int i = 0; i < 50000; ++i) xml += "<a>";
  for (int i = 0; i < 50000; ++i) xml += "</a>";
  const std::string urdf = Write(dir, "nest.urdf", xml + "<link name=\"l\"/></robot>");
  Result r = Armlab("info --urdf " + urdf);
  EXPECT_EQ(r.exit_code, 2) << r.output.substr(0, 2000);
  EXPECT_TRUE(Has(r, urdf + ":1: XML error: elements nested deeper than 256")) << r.output;
  const std::string sc = Write(dir, "nest.json", "{\"urdf\": \"nest.urdf\"}");
  r = Armlab("run --scenario " + sc + " --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output.substr(0, 2000);
  EXPECT_TRUE(Has(r, sc + ": field 'urdf'")) << r.output;
}

TEST(WorkBoundCli, HugeRunsAreRefusedBeforeAnyWork) {
  const std::string dir = TempDir("work");
  // Before: bad_alloc, exit 1, no field named.
  Result r = Armlab("run --scenario " + kPaper +
                    " --set duration_s=3600 --set rates.control_hz=100000 --out " + dir + "/a");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "fields 'duration_s', 'rates.control_hz', 'rates.substeps'")) << r.output;
  // --max-work sets the bound (here lower than a 0.1 s run's 600 joint-steps).
  r = Armlab("run --scenario " + kPaper + " --set duration_s=0.1 --max-work 100 --out " + dir +
             "/b");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "600 joint-steps") && Has(r, "max_work = 100")) << r.output;
  r = Armlab("sweep --scenario " + kPaper +
             " --set duration_s=0.1 --param gains.kv=1,2 --max-work 100 --out " + dir + "/c");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "max_work = 100")) << r.output;
}

TEST(WorkBoundCli, IkRowsWorkIsBoundedBeforeSolving) {
  const std::string dir = TempDir("ik");
  // 100,000 cold rows: up to 1.86e9 joint-iterations (would run for hours if unreachable).
  Result r = Armlab("ik --random 100000 --out " + dir + "/q.csv");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r,
                  "ik: 100000 target rows x 31 attempts (1 + --restarts) x 100 "
                  "--max-iterations x 6 joints = 1.86e+09 joint-iterations"))
      << r.output;
  EXPECT_TRUE(Has(r, "more than --max-work 1e+09")) << r.output;
  r = Armlab("ik --random 10 --max-work 1e6 --out " + dir + "/q.csv");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(WorkBoundCli, LongChainInfoIsQuickAndRunIsRefused) {
  // A 5000-joint chain: `info` printed its 25 M-entry M(0) (38 s); `run` took minutes a tick.
  const std::string dir = TempDir("chain");
  std::ostringstream u;
  u << "<robot name=\"c\"><link name=\"l0\"/>";
  for (int i = 1; i <= 5000; ++i) {
    u << "<link name=\"l" << i
      << "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" "
         "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link><joint name=\"j"
      << i << "\" type=\"revolute\"><parent link=\"l" << i - 1 << "\"/><child link=\"l" << i
      << "\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" "
         "effort=\"10\" velocity=\"1\"/></joint>\n";
  }
  const std::string urdf = Write(dir, "chain.urdf", u.str() + "</robot>\n");
  Result r = Armlab("info --urdf " + urdf);
  EXPECT_EQ(r.exit_code, 0) << r.output.substr(0, 2000);
  EXPECT_TRUE(Has(r, "(5000 joints)") && Has(r, "5000 x 5000, its diagonal")) << r.exit_code;
  r = Armlab("run --scenario " + kPaper + " --urdf " + urdf + " --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output.substr(0, 2000);
  EXPECT_TRUE(Has(r, "has 5000 movable joints; a simulated run takes at most 64")) << r.output;
}

TEST(NumbersCli, SeedsAndCountsMustBeWholeNumbersInRange) {
  const std::string dir = TempDir("seed");
  const std::string sweep =
      "sweep --scenario " + kPaper + " --param gains.kv=1,2 --dry-run --out " + dir + "/s";
  for (const char* bad :
       {" --seed -1", " --seed 18446744073709551616", " --max-points -1", " --seed 1e3"}) {
    const Result r = Armlab(sweep + std::string(bad));
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r.output;
    EXPECT_TRUE(Has(r, "is not a whole number from")) << bad << "\n" << r.output;
  }
  Result r = Armlab("ik --random 2 --seed -1 --out " + dir + "/q.csv");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "`-1` is not a whole number from 0 to 4294967295")) << r.output;
  r = Armlab(sweep + " --seed 18446744073709551615");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(GainFilesCli, ErrorsNameTheGainFile) {
  const std::string dir = TempDir("gains");
  const std::string g =
      Write(dir, "g.json", R"({"controller": "rbf_ndo", "gains": {"lambda": -5}})");
  Result r = Armlab("run --scenario " + kPaper + " --set duration_s=0.01 --gains " + g + " --out " +
                    dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, g + ": field 'gains.lambda': value -5 out of range")) << r.output;
  const std::string d = Write(dir, "d.json", R"({"controller": "rbf_ndo", "gains": {}, "x": 1})");
  r = Armlab("sweep --scenario " + kPaper + " --gains " + d +
             " --param gains.kv=1,2 --dry-run --out " + dir + "/s");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, d + ": field 'x': unknown field")) << r.output;
}

}  // namespace
