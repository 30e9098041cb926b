// Issue 14's reproducers through the real command line (ARMLAB_EXE): bad input exits 2 naming
// the file and the field, in bounded time; outputs are atomic and locked; write errors exit 1.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "tests/common/cli_util.h"

namespace {

namespace fs = std::filesystem;
using armlab::test::Asset;
using armlab::test::Exe;
using armlab::test::Read;
using armlab::test::Result;
using armlab::test::Write;

// `timeout 120` bounds every reproducer (exit 124 on a hang).
constexpr int kBound = 120;
Result Shell(const std::string& cmd) { return armlab::test::Shell(cmd, kBound); }
Result Armlab(const std::string& args) { return armlab::test::Armlab(args, kBound); }

std::string TempDir(const std::string& name) { return armlab::test::TempDir("robust_" + name); }

bool Has(const Result& r, const std::string& s) { return r.output.find(s) != std::string::npos; }

// A URDF: one revolute joint per (parent, child, axis, origin) entry.
struct J {
  std::string name, parent, child, axis = "0 0 1", xyz = "0 0 0.1";
};
std::string Urdf(const std::vector<std::string>& links, const std::vector<J>& joints) {
  std::string s = "<robot name=\"t\">\n";
  for (const auto& l : links) {
    s += "<link name=\"" + l +
         "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" "
         "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n";
  }
  for (const auto& j : joints) {
    s += "<joint name=\"" + j.name + "\" type=\"revolute\"><parent link=\"" + j.parent +
         "\"/><child link=\"" + j.child + "\"/><origin xyz=\"" + j.xyz + "\"/><axis xyz=\"" +
         j.axis + "\"/><limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>\n";
  }
  return s + "</robot>\n";
}

// D1: a nearly flat series (joint waypoints q = 0 at 0 s and 1 rad at 1e6 s, 1 s run) is
// plotted in bounded time.
TEST(RobustCli, NearlyFlatSeriesStillPlot) {
  const std::string dir = TempDir("d1");
  const std::string sc = Write(dir, "flat.json", R"({"duration_s": 1, "trajectory": {"type":
      "joint", "waypoints": [{"time_s": 0, "q_rad": [0, 0, 0, 0, 0, 0]},
      {"time_s": 1e6, "q_rad": [1, 0, 0, 0, 0, 0]}]}})");
  const Result r = Armlab("run --scenario " + sc + " --no-csv --out " + dir + "/out");
  ASSERT_NE(r.exit_code, 124) << "hung";
  EXPECT_TRUE(r.exit_code == 0 || r.exit_code == 1) << r.output;
  EXPECT_NE(Read(dir + "/out/tracking.svg").find("<polyline"), std::string::npos);
}

// D2: kinematic loops are errors naming the joints; depth does not recurse on the C++ stack.
TEST(RobustCli, KinematicLoopsNameTheJoints) {
  const std::string dir = TempDir("d2");
  const std::string two =
      Write(dir, "two_parents.urdf",
            Urdf({"base", "a", "b"}, {{"j1", "base", "a"}, {"j2", "a", "b"}, {"j3", "b", "a"}}));
  const std::string gp = Write(
      dir, "grandparent.urdf",
      Urdf({"base", "a", "b", "c"}, {{"j1", "base", "c"}, {"j2", "a", "b"}, {"j3", "b", "a"}}));
  Result r = Armlab("info --urdf " + two);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, two) && Has(r, "'j1'") && Has(r, "'j3'")) << r.output;
  r = Armlab("info --urdf " + gp + " --tip a");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "'j2'") && Has(r, "'j3'") && Has(r, "loop")) << r.output;
  const std::string sc = Write(dir, "loop.json", R"({"urdf": "two_parents.urdf"})");
  r = Armlab("run --scenario " + sc + " --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, sc + ": field 'urdf'") && Has(r, "'j3'")) << r.output;
}

TEST(RobustCli, DeepChainDoesNotOverflowTheStack) {
  const std::string dir = TempDir("d2deep");
  // 30,000 links under a 1 MB stack (the recursive loader needed more than 8 MB for 200,000).
  std::ostringstream u;
  u << "<robot name=\"deep\"><link name=\"l0\"/>";
  const int n = 30000;
  for (int i = 1; i < n; ++i) {
    u << "<link name=\"l" << i << "\"/><joint name=\"f" << i << "\" type=\"fixed\"><parent link=\"l"
      << i - 1 << "\"/><child link=\"l" << i << "\"/></joint>";
  }
  u << "<link name=\"tip\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" "
       "izz=\"0.01\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link><joint name=\"j\" "
       "type=\"revolute\"><parent link=\"l"
    << n - 1
    << "\"/><child link=\"tip\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" "
       "effort=\"1\" velocity=\"1\"/></joint></robot>";
  const std::string path = Write(dir, "deep.urdf", u.str());
  const Result r = Shell("sh -c \"ulimit -s 1024; exec " + Exe() + " info --urdf " + path + "\"");
  EXPECT_EQ(r.exit_code, 0) << r.output.substr(0, 2000);
  EXPECT_TRUE(Has(r, "(1 joints)")) << r.output.substr(0, 2000);
}

// D3: a looping trajectory in a headless run lasts duration_s, with no false divergence at
// the wrap.
TEST(RobustCli, LoopingTrajectoryEndsAtDuration) {
  const std::string dir = TempDir("d3");
  const Result r = Armlab("run --scenario " + Asset("scenarios/paper_spiral.json") +
                          " --set trajectory.loop=true --set duration_s=1 --set 'expect={}' "
                          "--no-plots --out " +
                          dir);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(Has(r, "diverged")) << r.output;
  const auto m = nlohmann::json::parse(Read(dir + "/metrics.json"));
  EXPECT_EQ(m["status"], "finished");
  EXPECT_EQ(m["ticks"], 1000);
}

// D4, D5, D16: numbers beyond a double, a duration below one tick, a long urdf path, a
// directory as URDF, duplicate keys: exit 2 naming the file and the field.
TEST(RobustCli, BadScenarioValuesNameFileAndField) {
  const std::string dir = TempDir("d4");
  fs::create_directories(dir + "/adir");
  struct Case {
    std::string name, json, field;
  };
  const Case cases[] = {
      {"big_top.json", R"({"duration_s": 1e309})", "'duration_s'"},
      {"big_nested.json", R"({"disturbances": {"friction": {"coulomb_Nm": [1, 1, -1e309]}}})",
       "'disturbances.friction.coulomb_Nm[2]'"},
      {"short.json", R"({"duration_s": 0.0004})", "'duration_s'"},
      {"long_urdf.json", "{\"urdf\": \"" + std::string(300, 'u') + ".urdf\"}", "'urdf'"},
      {"dir_urdf.json", R"({"urdf": "adir"})", "is a directory"},
      {"duplicate.json", R"({"rates": {"control_hz": 500, "control_hz": 1000}})",
       "duplicate key 'control_hz'"},
  };
  for (const Case& c : cases) {
    const std::string path = Write(dir, c.name, c.json);
    const Result r = Armlab("run --scenario " + path + " --out " + dir + "/out");
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.output;
    EXPECT_TRUE(Has(r, path)) << c.name << ": " << r.output;
    EXPECT_TRUE(Has(r, c.field)) << c.name << ": " << r.output;
  }
  const Result r = Armlab("run --scenario " + Asset("scenarios/paper_spiral.json") +
                          " --set duration_s=1e309 --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "'duration_s'")) << r.output;
}

// Messages cut a 100 KB value.
TEST(RobustCli, LongValuesAreCutInMessages) {
  const std::string dir = TempDir("cut");
  const std::string big(100000, 'x');
  Result r = Armlab("run --scenario " + Asset("scenarios/paper_spiral.json") + " --controller " +
                    big + " --out " + dir);
  EXPECT_EQ(r.exit_code, 2) << r.output.substr(0, 500);
  EXPECT_LT(r.output.size(), 2000u) << r.output.substr(0, 500);
  r = Armlab("run --scenario " + Asset("scenarios/paper_spiral.json") + " --set gravity=" + big +
             " --out " + dir);
  EXPECT_EQ(r.exit_code, 2) << r.output.substr(0, 500);
  EXPECT_LT(r.output.size(), 2000u) << r.output.substr(0, 500);
}

// D6: runs into one --out exclude each other. While the folder's lock is held (here by the
// test, as by a run in progress), three runs started at once all exit 2 naming it. Then four at
// once, unheld: one wins, the other three exit 2 at once, and the log is whole. The racing
// runs do three passes of 9 s (0.7 s of work in Release, seconds under ASan), so that all four
// overlap: a run over before the next one starts (3 s take ~50 ms) would let two win.
TEST(RobustCli, ConcurrentRunsIntoOneFolderAreRefused) {
  const std::string dir = TempDir("d6");
  const std::string out = dir + "/out";
  fs::create_directories(out);
  auto launch = [&](int count, const std::string& tag, const std::string& run_args) {
    std::string cmd = "sh -c '";
    for (int i = 0; i < count; ++i) {
      const std::string id = tag + std::to_string(i);
      // ( run; echo $? ) & : the pair in the background (`run; echo &` ran them in turn).
      cmd += "(" + Exe() + " run --scenario " + Asset("scenarios/paper_spiral.json") + " " +
             run_args + " --set expect={} --no-plots --quiet --out " + out + " > " + dir + "/log" +
             id + " 2>&1; echo $? > " + dir + "/rc" + id + ") & ";
    }
    Shell(cmd + "wait'");
    int ok = 0, busy = 0;
    for (int i = 0; i < count; ++i) {
      const std::string id = tag + std::to_string(i);
      const std::string rc = Read(dir + "/rc" + id);
      const std::string log = Read(dir + "/log" + id);
      if (rc == "0\n") ++ok;
      if (rc == "2\n" && log.find("another armlab run") != std::string::npos) ++busy;
      EXPECT_TRUE(rc == "0\n" || rc == "2\n") << "run " << id << " exit " << rc << log;
    }
    return std::make_pair(ok, busy);
  };
  {
    const int fd = ::open((out + "/.armlab.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    const auto [ok, busy] = launch(3, "held", "--set duration_s=3");
    ::close(fd);
    EXPECT_EQ(ok, 0);
    EXPECT_EQ(busy, 3);
    EXPECT_FALSE(fs::exists(out + "/log.csv"));
  }
  const auto [ok, busy] = launch(4, "race", "--set duration_s=9 --passes 3");
  EXPECT_EQ(ok, 1);
  EXPECT_EQ(busy, 3);
  std::ifstream csv(out + "/log.csv");
  std::string header, line;
  std::getline(csv, header);
  const auto columns = std::count(header.begin(), header.end(), ',');
  long rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    ASSERT_EQ(std::count(line.begin(), line.end(), ','), columns) << "row " << rows;
  }
  EXPECT_EQ(rows, 9000);  // the last pass's
  EXPECT_EQ(nlohmann::json::parse(Read(out + "/metrics.json"))["ticks"], 9000);
  // A second run with fewer outputs leaves none of the first run's files behind.
  const Result r = Armlab("run --scenario " + Asset("scenarios/paper_spiral.json") +
                          " --set duration_s=0.05 --set expect={} --no-csv --no-plots --quiet "
                          "--out " +
                          out);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) {
    const std::string n = e.path().filename().string();
    if (n[0] != '.') names.push_back(n);
  }
  EXPECT_EQ(names, std::vector<std::string>{"metrics.json"});
}

// D7: an unusable --out is found before any work; SIGINT and SIGTERM write what exists.
TEST(RobustCli, UnwritableOutFailsBeforeWork) {
  const std::string dir = TempDir("d7");
  const std::string file = Write(dir, "a_file", "x");
  for (const std::string& out : {file, file + "/sub", std::string("/proc/armlab_out")}) {
    const Result r = Armlab("run --scenario " + Asset("scenarios/paper_spiral.json") +
                            " --set duration_s=3600 --out " + out);
    EXPECT_EQ(r.exit_code, 2) << out << ": " << r.output;
    EXPECT_TRUE(Has(r, out)) << r.output;
  }
}

TEST(RobustCli, SignalsWriteWhatExists) {
  const std::string dir = TempDir("d7sig");
  // 120 s at 20 plant substeps per tick: tens of seconds of work even in Release (at 1 substep
  // the whole run took 1.5 s, under the 2 s before the signal).
  const std::string sc = Write(dir, "long.json", R"({"duration_s": 120, "rates": {"substeps": 20},
      "trajectory": {"type": "joint", "waypoints": [{"time_s": 0, "q_rad": [0, 0, 0, 0, 0, 0]},
      {"time_s": 120, "q_rad": [0.5, 0, 0, 0, 0, 0]}]}})");
  for (const char* sig : {"INT", "TERM"}) {
    const std::string out = dir + "/out_" + sig;
    const Result r =
        Shell("sh -c '" + Exe() + " run --scenario " + sc + " --no-plots --out " + out +
              " & pid=$!; sleep 2; kill -" + sig + " $pid; wait $pid; echo rc=$?'");
    EXPECT_TRUE(Has(r, "rc=1")) << r.output;
    EXPECT_TRUE(Has(r, std::string("interrupted by SIG") + sig)) << r.output;
    const auto m = nlohmann::json::parse(Read(out + "/metrics.json"));
    EXPECT_EQ(m["status"], "interrupted");
    const std::string csv = Read(out + "/log.csv");
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n') - 1, m["ticks"].get<long>());
  }
}

// D8: write errors exit 1 naming the file.
TEST(RobustCli, FullDiskExitsOne) {
  Result r = Armlab("ik --random 3 --out /dev/full");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(Has(r, "/dev/full")) << r.output;
  r = Armlab("emu --duration 0.2 --log /dev/full");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(Has(r, "/dev/full")) << r.output;
}

// D9: a malformed first data row is an error, not a header; a byte-order mark is skipped.
TEST(RobustCli, MalformedFirstRowIsAnError) {
  const std::string dir = TempDir("d9");
  for (const char* row : {"nan,0.1,0.1,1,0,0,0", "1e309,0.1,0.1,1,0,0,0"}) {
    const std::string path = Write(dir, "t.csv", std::string(row) + "\n0.1,0.1,0.1,1,0,0,0\n");
    const Result r = Armlab("ik --targets " + path);
    EXPECT_EQ(r.exit_code, 2) << row << ": " << r.output;
    EXPECT_TRUE(Has(r, path + ": line 1: column 1 (x)")) << r.output;
  }
  const std::string bom = Write(dir, "bom.csv",
                                "\xEF\xBB\xBF"
                                "0.1,0.1,0.1,1,0,0,0\n");
  const Result r = Armlab("ik --targets " + bom);
  EXPECT_TRUE(Has(r, "1 targets")) << r.output;
}

// D11 and bounded work: non-finite and absurd durations, steps and counts exit 2 naming the
// option.
TEST(RobustCli, HugeWorkIsRefusedOrBounded) {
  const std::string dir = TempDir("d11");
  const struct {
    std::string args, option;
  } cases[] = {
      {"sim --duration inf --out " + dir, "--duration"},
      {"sim --dt 1e-300 --out " + dir, "--dt"},
      {"sim --duration 86400 --dt 1e-6 --out " + dir, "--duration"},
      {"ik --random -5", "--random"},
      {"ik --random 3 --tol-pos nan", "--tol-pos"},
      {"emu --duration inf", "--duration"},
  };
  for (const auto& c : cases) {
    const Result r = Armlab(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.output;
    EXPECT_TRUE(Has(r, c.option)) << c.args << ": " << r.output;
  }
}

// D14: an overflowing axis and a huge origin are errors; a loaded model is finite.
TEST(RobustCli, NonFiniteModelsAreRefused) {
  const std::string dir = TempDir("d14");
  const std::string axis =
      Write(dir, "axis.urdf", Urdf({"base", "a"}, {{"j1", "base", "a", "1e200 1e200 0"}}));
  const std::string origin =
      Write(dir, "origin.urdf", Urdf({"base", "a"}, {{"j1", "base", "a", "0 0 1", "1e308 0 0"}}));
  for (const std::string& path : {axis, origin}) {
    const Result r = Armlab("info --urdf " + path);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_TRUE(Has(r, path + ": joint 'j1'")) << r.output;
  }
}

// --warm IK recovers from a failed row: a smooth path inside the limits, seeded at q = 0
// (outside joint 2's limits): the first row is solved cold, every row is solved.
TEST(RobustCli, WarmIkRecoversFromAFailedRow) {
  const std::string dir = TempDir("warm");
  const armlab::ArmModel model = armlab::LoadUrdf(Asset("r7f_arm.urdf"));
  armlab::ArmData data(model);
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  std::ostringstream csv;
  csv.precision(17);
  csv << "x,y,z,qw,qx,qy,qz\n";
  for (int k = 0; k < 40; ++k) {
    Eigen::VectorXd q(model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      const double l = std::isfinite(lo[i]) ? lo[i] : -M_PI,
                   h = std::isfinite(hi[i]) ? hi[i] : M_PI;
      q[i] = 0.5 * (l + h) + 0.3 * (h - l) * std::sin(0.05 * k + i);
    }
    const Eigen::Isometry3d T = armlab::TipPose(model, data, q);
    const Eigen::Quaterniond r(T.linear());
    csv << T.translation().x() << ',' << T.translation().y() << ',' << T.translation().z() << ','
        << r.w() << ',' << r.x() << ',' << r.y() << ',' << r.z() << '\n';
  }
  const std::string path = Write(dir, "path.csv", csv.str());
  const Result r = Armlab("ik --warm --targets " + path + " --tol-pos 1e-6 --tol-rot 1e-5");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Has(r, "success    40/40")) << r.output;
}

}  // namespace
