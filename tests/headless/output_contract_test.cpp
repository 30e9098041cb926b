// The output contract of every command that writes (issue 25), through the real command line
// (ARMLAB_EXE): names checked before any work, a busy folder refused, stale outputs of an
// earlier run replaced, SIGINT / SIGTERM at any phase (the reference's IK included) writing
// what exists marked interrupted, no nan in shipped tables, the link's small items.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/common/cli_util.h"

namespace {

namespace fs = std::filesystem;
using armlab::test::Asset;
using armlab::test::Exe;
using armlab::test::Read;
using armlab::test::Result;
using armlab::test::Write;

constexpr int kBound = 120;  // `timeout` of every command (exit 124 on a hang)
Result Shell(const std::string& cmd) { return armlab::test::Shell(cmd, kBound); }
Result Armlab(const std::string& args) { return armlab::test::Armlab(args, kBound); }
std::string TempDir(const std::string& name) { return armlab::test::TempDir("contract_" + name); }
bool Has(const Result& r, const std::string& s) { return r.output.find(s) != std::string::npos; }
std::string Spiral() { return Asset("scenarios/paper_spiral.json"); }

// `args` in the background, `sig` after `after_s`; prints "rc=N ms=M" (M: signal to exit).
Result Interrupt(const std::string& args, const char* sig, double after_s) {
  char sleep[32];
  std::snprintf(sleep, sizeof sleep, "%.2f", after_s);
  return Shell("sh -c '" + Exe() + " " + args + " & pid=$!; sleep " + sleep +
               "; t0=$(date +%s%N); kill -" + sig +
               " $pid; wait $pid; rc=$?; t1=$(date +%s%N); echo rc=$rc ms=$(( (t1 - t0) / "
               "1000000 ))'");
}
long Millis(const Result& r) {
  const auto at = r.output.rfind("ms=");
  return at == std::string::npos ? -1 : std::stol(r.output.substr(at + 3));
}

// The names in a folder, without the hidden ones (the lock).
std::vector<std::string> Names(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (n[0] != '.') names.push_back(n);
  }
  std::sort(names.begin(), names.end());
  return names;
}

// Every line of a CSV has the header's number of fields (no truncated row); returns the rows.
long WholeRows(const std::string& path, const std::string& skip_prefix = "#") {
  std::ifstream in(path);
  std::string header, line;
  std::getline(in, header);
  const auto fields = std::count(header.begin(), header.end(), ',');
  long rows = 0;
  while (std::getline(in, line)) {
    if (line.rfind(skip_prefix, 0) == 0) continue;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), fields) << path << " row " << rows + 1;
    ++rows;
  }
  return rows;
}

TEST(OutputContract, NonUtf8NameIsRefusedBeforeAnyWork) {
  const std::string dir = TempDir("utf8");
  for (const std::string cmd : {"run", "compare"}) {
    const Result r = Armlab(cmd + " --scenario " + Spiral() +
                            " --set duration_s=0.05 --set 'name=\xff' --out " + dir + "/" + cmd);
    EXPECT_EQ(r.exit_code, 2) << r.output;
    EXPECT_TRUE(Has(r, "field 'name': not UTF-8 text (byte 0xFF at offset 0)")) << r.output;
    EXPECT_FALSE(fs::exists(dir + "/" + cmd)) << cmd << ": a folder before the check";
  }
  // A scenario without `name` whose file name is not UTF-8: the run is written, its name
  // with U+FFFD in metrics.json.
  std::string text = Read(Spiral());
  const std::string name_field = "\"name\": \"paper_spiral\",";
  const auto name = text.find(name_field);
  ASSERT_NE(name, std::string::npos);
  text.erase(name, name_field.size());
  const auto urdf = text.find("../r7f_arm.urdf");
  ASSERT_NE(urdf, std::string::npos);
  text.replace(urdf, 15, Asset("r7f_arm.urdf"));
  const std::string file = Write(dir, "bad\xff.json", text);
  const Result r = Armlab("run --scenario '" + file +
                          "' --set duration_s=0.05 --set expect={} --quiet --out " + dir + "/ff");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = nlohmann::json::parse(Read(dir + "/ff/metrics.json"));
  EXPECT_EQ(m["scenario"], "bad\xEF\xBF\xBD");
  EXPECT_EQ(m["status"], "finished");
}

TEST(OutputContract, SignalDuringTheReferenceWritesAnInterruptedRunAtOnce) {
  const std::string dir = TempDir("reference_signal");
  // A spiral that stays in reach for 1200 s: its IK reference takes several seconds to build
  // (1.2 million samples), the signal comes 1 s in, during the build.
  for (const char* sig : {"INT", "TERM"}) {
    const std::string out = dir + "/" + sig;
    const Result r =
        Interrupt("run --scenario " + Spiral() +
                      " --set duration_s=1200 --set trajectory.rise_m_s=0 --out " + out,
                  sig, 1.0);
    EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
    EXPECT_TRUE(Has(r, std::string("interrupted by SIG") + sig + " while building the reference"))
        << r.output;
    // Within 1 s of the signal (the old build ran on to its end); 3 s for a loaded machine.
    EXPECT_LT(Millis(r), 3000) << r.output;
    const auto m = nlohmann::json::parse(Read(out + "/metrics.json"));
    EXPECT_EQ(m["status"], "interrupted");
    EXPECT_EQ(m["ticks"], 0);
    EXPECT_NE(m["message"].get<std::string>().find("while building the reference (at t = "),
              std::string::npos)
        << m.dump();
  }
}

TEST(OutputContract, UnreachablePathStopsAtItsFirstUnreachableSample) {
  // paper_spiral rises out of reach at t = 9.26 s: with duration_s = 600 the error comes from
  // that sample without solving the other 590 s of the path.
  const Result r = Armlab("run --scenario " + Spiral() + " --set duration_s=600 --out " +
                          TempDir("unreachable") + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "the path is not reachable at t = 9.2620 s")) << r.output;
}

TEST(OutputContract, CompareLessonSimAndIkRefuseABusyOutput) {
  const std::string dir = TempDir("busy");
  fs::create_directories(dir + "/out");
  const int fd = ::open((dir + "/out/.armlab.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  for (const std::string& args :
       {"compare --scenario " + Spiral() + " --set duration_s=0.05 --controllers ctc --out " + dir +
            "/out",
        "lesson ndo --set duration_s=0.05 --out " + dir + "/out",
        "sim --duration 0.1 --out " + dir + "/out"}) {
    const Result r = Armlab(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_TRUE(Has(r, "another armlab run is writing into this folder")) << r.output;
  }
  ::close(fd);
  EXPECT_EQ(Names(dir + "/out"), std::vector<std::string>{});
  // ik --out FILE: the file's temporary twin is its lock.
  const std::string q = Write(dir, "q.csv", "old\n");
  const int qfd = ::open((dir + "/.q.csv.armlab-tmp").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(qfd, 0);
  ASSERT_EQ(::flock(qfd, LOCK_EX | LOCK_NB), 0);
  const Result r = Armlab("ik --random 3 --out " + q);
  ::close(qfd);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "another armlab command is writing this file")) << r.output;
  EXPECT_EQ(Read(q), "old\n");
  // Unlocked: the file is replaced whole, and no temporary file is left.
  const Result ok = Armlab("ik --random 3 --out " + q);
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_EQ(WholeRows(q), 3);
  EXPECT_FALSE(fs::exists(dir + "/.q.csv.armlab-tmp"));
}

TEST(OutputContract, CompareAndLessonReplaceAnEarlierRunsOutputs) {
  const std::string dir = TempDir("stale");
  const std::string out = dir + "/out";
  Result r = Armlab("lesson model_error --set duration_s=0.3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(fs::exists(out + "/overlay_torques.svg"));
  r = Armlab("lesson ndo --set duration_s=0.3 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Names(out),
            (std::vector<std::string>{"A", "B", "README.md", "overlay_errors.svg",
                                      "overlay_observer.svg", "table.csv", "table.md"}));
  EXPECT_NE(Read(out + "/README.md").find("observer on and off"), std::string::npos);
  const std::string c = dir + "/compare";
  r = Armlab("compare --scenario " + Spiral() +
             " --set duration_s=0.05 --controllers rbf_ndo,ctc,smc_ndo:paper --out " + c);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Names(c).size(), 6u);
  r = Armlab("compare --scenario " + Spiral() + " --set duration_s=0.05 --controllers ctc --out " +
             c);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(Names(c),
            (std::vector<std::string>{"ctc", "errors_overlay.svg", "table.csv", "table.md"}));
}

TEST(OutputContract, SignalsWriteWhatExistsForCompareLessonIkAndSim) {
  const std::string dir = TempDir("signals");
  // 120 s of a joint path at 20 plant substeps per tick: its reference is quick to build,
  // its stepping tens of seconds (the signal comes while a run steps).
  const std::string sc = Write(dir, "long.json", R"({"duration_s": 120, "rates": {"substeps": 20},
      "trajectory": {"type": "joint", "waypoints": [{"time_s": 0, "q_rad": [0, 0, 0, 0, 0, 0]},
      {"time_s": 120, "q_rad": [0.5, 0, 0, 0, 0, 0]}]}})");
  {  // compare: the finished controllers, the one under way cut and marked
    // The signal must come while ctc steps: a slow build (the sanitizers) can still be building
    // its reference after 2 s, so a signal that came before the first tick is sent again later.
    Result r;
    for (double after_s = 2.0; after_s <= 16.0; after_s *= 2) {
      fs::remove_all(dir + "/compare");
      r = Interrupt(
          "compare --scenario " + sc + " --controllers ctc,smc_ndo --out " + dir + "/compare",
          "INT", after_s);
      const std::string metrics = dir + "/compare/ctc/metrics.json";
      if (!fs::exists(metrics) || nlohmann::json::parse(Read(metrics))["ticks"].get<long>() > 0)
        break;
    }
    EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
    EXPECT_TRUE(Has(r, "compare: interrupted by SIGINT")) << r.output;
    const std::string table = Read(dir + "/compare/table.md");
    EXPECT_NE(table.find("(interrupted by SIGINT"), std::string::npos) << table;
    EXPECT_NE(table.find("| interrupted at t = "), std::string::npos) << table;
    const auto m = nlohmann::json::parse(Read(dir + "/compare/ctc/metrics.json"));
    EXPECT_EQ(m["status"], "interrupted");
    EXPECT_GT(m["ticks"].get<long>(), 0);
    EXPECT_FALSE(fs::exists(dir + "/compare/smc_ndo"));  // not started
  }
  {  // lesson: arm A cut and marked, B not run, README.md says so
    const Result r =
        Interrupt("lesson ndo --scenario " + sc + " --out " + dir + "/lesson", "TERM", 2.0);
    EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
    const auto m = nlohmann::json::parse(Read(dir + "/lesson/A/metrics.json"));
    EXPECT_EQ(m["status"], "interrupted");
    EXPECT_EQ(WholeRows(dir + "/lesson/A/log.csv"), m["ticks"].get<long>());
    const std::string readme = Read(dir + "/lesson/README.md");
    EXPECT_NE(readme.find("interrupted by SIGTERM"), std::string::npos) << readme;
    EXPECT_NE(readme.find("B, observer off: not run"), std::string::npos) << readme;
  }
  {  // ik: whole rows, then the marker line
    const Result r =
        Interrupt("ik --random 100000 --max-work 1e12 --out " + dir + "/q.csv", "TERM", 2.0);
    EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
    const std::string q = Read(dir + "/q.csv");
    const auto marker = q.rfind("# interrupted by SIGTERM after ");
    ASSERT_NE(marker, std::string::npos) << q.substr(0, 200);
    EXPECT_EQ(q.back(), '\n');
    const long rows = WholeRows(dir + "/q.csv");
    EXPECT_GT(rows, 0);
    EXPECT_NE(q.find("after " + std::to_string(rows) + " of 100000 targets", marker),
              std::string::npos);
  }
  {  // sim: every row whole, sim.json says where it stopped
    const Result r =
        Interrupt("sim --duration 5000 --substeps 5 --out " + dir + "/sim", "INT", 2.0);
    EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
    const auto m = nlohmann::json::parse(Read(dir + "/sim/sim.json"));
    EXPECT_EQ(m["status"], "interrupted");
    EXPECT_EQ(WholeRows(dir + "/sim/sim.csv"), m["steps"].get<long>() + 1);  // + the t = 0 row
  }
}

TEST(OutputContract, LessonTablesSayNotMeasuredInsteadOfNan) {
  const std::string out = TempDir("not_measured") + "/out";
  const Result r = Armlab("lesson paper_gains --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(Has(r, "nan")) << r.output;
  const std::string csv = Read(out + "/table.csv");
  EXPECT_EQ(csv.find("nan"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nndo_error_rms_max,,,\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nrho_lumped_rms_max,,,\n"), std::string::npos) << csv;
  const std::string md = Read(out + "/table.md");
  EXPECT_EQ(md.find("nan"), std::string::npos) << md;
  EXPECT_NE(md.find("| ndo_error_rms_max | n/a | n/a | - |"), std::string::npos) << md;
  EXPECT_NE(md.find("n/a: not measured"), std::string::npos) << md;
}

TEST(OutputContract, LinkReportsStrayBytesAndItsInterruption) {
  const std::string dir = TempDir("link");
  Result r = Armlab(
      "link --device emu --mode monitor --duration 1.5 --faults garbage@0.3+0.5 "
      "--out " +
      dir + "/garbage");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto at = r.output.find(" stray bytes skipped (");
  ASSERT_NE(at, std::string::npos) << r.output;
  const auto start = r.output.rfind(", ", at) + 2;
  EXPECT_GT(std::stol(r.output.substr(start, at - start)), 0) << r.output;
  EXPECT_NE(Read(dir + "/garbage/link_events.csv").find("stray bytes before a reply"),
            std::string::npos);
  r = Interrupt("link --device emu --mode monitor --duration 60 --out " + dir + "/int", "INT", 1.5);
  EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
  EXPECT_NE(Read(dir + "/int/link_events.csv").find("interrupted by SIGINT"), std::string::npos)
      << Read(dir + "/int/link_events.csv");
}

TEST(OutputContract, EmuLogThatCannotBeWrittenFailsFirst) {
  const std::string path = TempDir("emu") + "/no_such_folder/frames.csv";
  // --duration 30: the old check came at exit, after the whole session.
  const Result r = Armlab("emu --duration 30 --log " + path);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, "--log " + path + ": cannot write the frame log")) << r.output;
  EXPECT_FALSE(Has(r, "/dev/pts/")) << "served before the check: " << r.output;
}

TEST(OutputContract, ReproduceFreqrespBandwidthAndLinkRefuseABusyOutput) {
  const std::string dir = TempDir("busy2");
  fs::create_directories(dir + "/out");
  const int fd = ::open((dir + "/out/.armlab.lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  for (const std::string& args :
       {"reproduce --out " + dir + "/out",
        "freqresp --scenario " + Spiral() + " --controller ctc --band 5:50 --out " + dir + "/out",
        "lesson bandwidth --out " + dir + "/out",
        "link --device emu --mode monitor --duration 5 --out " + dir + "/out"}) {
    const Result r = Armlab(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_TRUE(Has(r, "another armlab run is writing into this folder")) << r.output;
    EXPECT_FALSE(Has(r, "connected to")) << args << ": the link started before its folder";
  }
  ::close(fd);
  EXPECT_EQ(Names(dir + "/out"), std::vector<std::string>{});
}

TEST(OutputContract, SignalsStopReproduceFreqrespAndBandwidthAtOnce) {
  const std::string dir = TempDir("signals2");
  {  // reproduce: the report is not rewritten; the finished parts' figures, marked
    const std::string out = dir + "/reproduce";
    fs::create_directories(out);
    Write(out, "paper-reproduction.md", "the committed report\n");
    const Result r = Interrupt("reproduce --out " + out, "INT", 2.0);
    EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
    EXPECT_TRUE(Has(r, "reproduce: interrupted")) << r.output;
    EXPECT_LT(Millis(r), 3000) << r.output;  // within 1 s; 3 s for a loaded machine
    EXPECT_EQ(Names(out),
              (std::vector<std::string>{"paper-reproduction.md", "reproduction-interrupted"}));
    EXPECT_EQ(Read(out + "/paper-reproduction.md"), "the committed report\n");
    EXPECT_NE(Read(out + "/reproduction-interrupted/README.md").find("(SIGINT)"),
              std::string::npos);
    for (const auto& e : fs::directory_iterator(out))
      EXPECT_NE(e.path().filename().string().rfind(".armlab-tmp-", 0), 0u) << e.path();
  }
  {  // freqresp: freqresp.json says interrupted, and no estimate from a part of the periods
    const std::string out = dir + "/freqresp";
    const Result r = Interrupt("freqresp --scenario " + Spiral() +
                                   " --controller ctc --band 0.5:100 --periods 50 --out " + out,
                               "TERM", 2.0);
    EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
    EXPECT_LT(Millis(r), 3000) << r.output;
    EXPECT_EQ(Names(out), std::vector<std::string>{"freqresp.json"});
    const auto m = nlohmann::json::parse(Read(out + "/freqresp.json"));
    EXPECT_EQ(m["status"], "interrupted");
    EXPECT_NE(m["message"].get<std::string>().find("interrupted by SIGTERM"), std::string::npos);
  }
  {  // lesson bandwidth: no table from half of it; README.md says where it stopped
    const std::string out = dir + "/bandwidth";
    const Result r = Interrupt("lesson bandwidth --set rates.substeps=40 --out " + out, "INT", 1.0);
    EXPECT_TRUE(Has(r, "rc=1 ")) << r.output;
    EXPECT_LT(Millis(r), 3000) << r.output;
    EXPECT_TRUE(Has(r, "wrote what exists")) << r.output;
    EXPECT_NE(Read(out + "/README.md").find("interrupted by SIGINT"), std::string::npos);
    EXPECT_FALSE(fs::exists(out + "/table.md"));
  }
}

}  // namespace
