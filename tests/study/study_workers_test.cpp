// The study's points in long-lived forked workers (app/study_workers.h), through the real
// command line: a point's metrics.json is the one `armlab run` of that point writes, a point
// whose worker crashes fails alone (the worker is replaced and the other points complete), a
// SIGINT while the points run leaves a study that --resume finishes to the bytes of an
// uninterrupted one, and a signal while the shared references are built stops sweep and tune at
// once with what exists written, marked interrupted.
#include <dirent.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "study_util.h"
#include "tests/common/cli_util.h"

namespace {

namespace fs = std::filesystem;
using namespace armlab::test;
using Clock = std::chrono::steady_clock;

constexpr int kBound = 300;  // `timeout` of every command (exit 124 on a hang)

// metrics.json without the figures that measure the machine rather than the run (wall and CPU
// times, the real-time factors, the reference's IK time): every other line, byte for byte.
std::string WithoutTimes(const std::string& path) {
  std::string out;
  for (const auto& line : Lines(Read(path))) {
    bool timing = false;
    for (const char* k : {"\"wall_time\":", "\"real_time_factor\":", "\"cpu_time\":",
                          "\"real_time_factor_cpu\":", "\"ik_time_s\":"}) {
      timing = timing || line.find(k) != std::string::npos;
    }
    if (!timing) out += line + "\n";
  }
  return out;
}

// A shell-quoted command line of jobs.txt back into words.
std::vector<std::string> Unquote(const std::string& line) {
  std::vector<std::string> words;
  std::string w;
  bool in = false;
  for (char c : line) {
    if (c == '\'') {
      in = !in;
      if (!in) {
        words.push_back(w);
        w.clear();
      }
    } else if (in) {
      w += c;
    }
  }
  return words;
}

// The processes whose parent is `parent` (the study's workers).
std::vector<pid_t> Children(pid_t parent) {
  std::vector<pid_t> out;
  DIR* d = opendir("/proc");
  if (!d) return out;
  while (const dirent* e = readdir(d)) {
    const pid_t pid = static_cast<pid_t>(std::atoi(e->d_name));
    if (pid <= 0) continue;
    std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
    std::string text;
    std::getline(stat, text);
    const auto close = text.rfind(')');
    if (close == std::string::npos) continue;
    std::stringstream rest(text.substr(close + 2));
    char state = 0;
    long ppid = 0;
    rest >> state >> ppid;
    if (ppid == parent) out.push_back(pid);
  }
  closedir(d);
  return out;
}

bool Complete(const std::string& metrics) {
  try {
    const auto j = ReadJson(metrics);
    return j.value("status", "") == "finished" || j.value("status", "") == "diverged";
  } catch (const std::exception&) {
    return false;
  }
}

// `args` in the background, `sig` after `after_s`; prints "rc=N ms=M" (M: signal to exit).
Result Interrupt(const std::string& args, const char* sig, double after_s) {
  char sleep[32];
  std::snprintf(sleep, sizeof sleep, "%.2f", after_s);
  return Shell("sh -c '" + Exe() + " " + args + " & pid=$!; sleep " + sleep +
                   "; t0=$(date +%s%N); kill -" + sig +
                   " $pid; wait $pid; rc=$?; t1=$(date +%s%N); echo rc=$rc ms=$(( (t1 - t0) / "
                   "1000000 ))'",
               kBound);
}
long Millis(const Result& r) {
  const auto at = r.output.rfind("ms=");
  return at == std::string::npos ? -1 : std::stol(r.output.substr(at + 3));
}

// Monte Carlo draws (model uncertainty and each point's own disturbance seed), two workers
// for six points: the later points of a worker run after others in the same process. Each
// point's metrics.json equals, to the byte outside the timing figures, that of its own
// `armlab run` command line (jobs.txt) in a fresh process building its own reference.
TEST(StudyWorkers, PointMetricsAreByteIdenticalToArmlabRunOfThePoint) {
  const std::string out = TempDir("workers_identical");
  const Result r = Armlab("sweep --scenario " + Spiral() +
                              " --sample model_uncertainty=uniform:0:1 --sample force=uniform:0:20"
                              " --samples 6 --set duration_s=2.5 --jobs 2 --out " +
                              out + "/study",
                          kBound);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto jobs = Lines(Read(out + "/study/jobs.txt"));
  ASSERT_EQ(jobs.size(), 6u);
  for (int i : {0, 3, 5}) {
    std::vector<std::string> argv = Unquote(jobs[static_cast<size_t>(i)]);
    std::string cmd;
    for (size_t k = 1; k < argv.size(); ++k) {
      if (argv[k] == "--reference") {  // its own reference, built by its own IK
        ++k;
        continue;
      }
      if (argv[k - 1] == "--out") argv[k] = out + "/own_" + std::to_string(i);
      cmd += " '" + argv[k] + "'";
    }
    const Result own = Armlab(cmd, kBound);
    ASSERT_EQ(own.exit_code, 0) << cmd << "\n" << own.output;
    const std::string a = WithoutTimes(out + "/study/" + PointDir(i) + "/metrics.json");
    const std::string b = WithoutTimes(out + "/own_" + std::to_string(i) + "/metrics.json");
    EXPECT_GT(a.size(), 1000u);
    EXPECT_EQ(a, b) << "point " << i;
    // And the timing figures are there (measured in the worker, not left out).
    EXPECT_GT(ReadJson(out + "/study/" + PointDir(i) + "/metrics.json")["cpu_time"].get<double>(),
              0.0);
  }
}

// One worker (--jobs 1) runs six points; the third point's worker is killed with SIGKILL (as
// the OOM killer or a crash would; SIGKILL because under AddressSanitizer a SIGSEGV is caught
// and turned into exit 1) while it runs: that point fails, reported with the signal in its log and
// in the sweep's message, and the other five complete in a replacement worker. A diverging point of
// another sweep is a result ("diverged"), the points beside it finish.
TEST(StudyWorkers, CrashedOrDivergedPointFailsAloneAndTheOthersComplete) {
  const std::string out = TempDir("workers_crash");
  // Point 2 lasts 40 s of simulated time (a circle: rise 0), the others 0.5 s.
  const pid_t pid = Spawn("sweep --scenario " + Spiral() +
                              " --set trajectory.rise_m_s=0 --param duration_s=0.5,0.5,40,0.5,0.5,"
                              "0.5 --jobs 1 --out " +
                              out + "/crash",
                          out + "/sweep.log");
  ASSERT_GT(pid, 0);
  const std::string victim_log = out + "/crash/logs/" + PointDir(2) + ".log";
  pid_t victim = -1;
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (victim < 0 && Clock::now() < deadline) {
    for (pid_t w : Children(pid)) {
      std::error_code ec;
      const auto fd1 = fs::read_symlink("/proc/" + std::to_string(w) + "/fd/1", ec);
      if (!ec && fd1.filename() == PointDir(2) + ".log") victim = w;  // it runs point 2 now
    }
    if (victim < 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GT(victim, 0) << "no worker ran point 2: " << Read(out + "/sweep.log");
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  const int code = WaitExit(pid);
  const std::string said = Read(out + "/sweep.log");
  EXPECT_EQ(code, 1) << said;
  EXPECT_NE(said.find("1 of 6 point(s) failed without a result (first: point_0002: "),
            std::string::npos)
      << said;
  EXPECT_NE(said.find("signal 9"), std::string::npos) << said;
  EXPECT_NE(Read(victim_log).find("was killed by signal 9"), std::string::npos) << Read(victim_log);
  EXPECT_FALSE(fs::exists(out + "/crash/" + PointDir(2) + "/metrics.json"));
  for (int i : {0, 1, 3, 4, 5}) {
    EXPECT_TRUE(Complete(out + "/crash/" + PointDir(i) + "/metrics.json")) << "point " << i;
    EXPECT_EQ(ReadJson(out + "/crash/" + PointDir(i) + "/metrics.json")["status"], "finished");
  }
  EXPECT_EQ(kill(victim, 0), -1);  // the crashed worker is gone (reaped)

  // smc_ndo with a torque bound of 4 N m diverges at its first tick; 1000 N m does not.
  const Result d = Armlab("sweep --scenario " + Spiral() +
                              " --set duration_s=0.5 --set 'controller.name=\"smc_ndo\"'"
                              " --param divergence.max_torque_Nm=1000,4,1000 --jobs 1 --out " +
                              out + "/diverge",
                          kBound);
  EXPECT_EQ(d.exit_code, 0) << d.output;
  EXPECT_NE(d.output.find("3 points (1 diverged)"), std::string::npos) << d.output;
  EXPECT_NE(d.output.find("point_0001 FAILED"), std::string::npos) << d.output;
  const auto m = ReadJson(out + "/diverge/" + PointDir(1) + "/metrics.json");
  EXPECT_EQ(m["status"], "diverged");
  EXPECT_NE(m["message"].get<std::string>().find("diverged at t = "), std::string::npos);
  for (int i : {0, 2}) {
    EXPECT_EQ(ReadJson(out + "/diverge/" + PointDir(i) + "/metrics.json")["status"], "finished");
  }
}

// SIGINT to the sweep alone (not to its group) while its workers run points: the points under
// way stop (metrics.json "interrupted"), study.json says so, exit 1; --resume keeps every
// finished point (not run again) and ends with the points.csv of an uninterrupted study.
TEST(StudyWorkers, ResumeAfterSigintMatchesAnUninterruptedStudy) {
  const std::string out = TempDir("workers_resume");
  const std::string args = "sweep --scenario " + Spiral() +
                           " --set duration_s=4 --sample model_uncertainty=uniform:0:1"
                           " --samples 12 --jobs 2 --out ";
  const Result whole = Armlab(args + out + "/whole", kBound);
  ASSERT_EQ(whole.exit_code, 0) << whole.output;

  const pid_t pid = Spawn(args + out + "/cut", out + "/cut.log");
  ASSERT_GT(pid, 0);
  const auto deadline = Clock::now() + std::chrono::seconds(120);
  while (!Complete(out + "/cut/" + PointDir(2) + "/metrics.json") && Clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(kill(pid, SIGINT), 0);
  const auto sent = Clock::now();
  const int code = WaitExit(pid);
  const double took = std::chrono::duration<double>(Clock::now() - sent).count();
  const std::string said = Read(out + "/cut.log");
  EXPECT_EQ(code, 1) << said;
  EXPECT_NE(said.find("interrupted by SIGINT"), std::string::npos) << said;
  EXPECT_NE(said.find("rerun with --resume"), std::string::npos) << said;
  EXPECT_LT(took, 3.0) << "within 1 s of the signal; 3 s for a loaded machine";
  const auto study = ReadJson(out + "/cut/study.json");
  EXPECT_EQ(study.value("status", ""), "interrupted");
  EXPECT_EQ(kill(-pid, 0), -1);  // no worker left behind (the sweep's process group is empty)
  std::map<int, fs::file_time_type> done;
  for (int i = 0; i < 12; ++i) {
    const std::string m = out + "/cut/" + PointDir(i) + "/metrics.json";
    if (Complete(m)) done[i] = fs::last_write_time(m);
  }
  ASSERT_GE(done.size(), 3u);
  ASSERT_LT(done.size(), 12u) << "the sweep ended before the signal";

  const Result resumed = Armlab(args + out + "/cut --resume", kBound);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find(std::to_string(done.size()) + " point(s) already complete"),
            std::string::npos)
      << resumed.output;
  for (const auto& [i, t] : done) {
    EXPECT_EQ(fs::last_write_time(out + "/cut/" + PointDir(i) + "/metrics.json"), t)
        << "point " << i << " was run again";
  }
  EXPECT_EQ(Read(out + "/cut/points.csv"), Read(out + "/whole/points.csv"));
  EXPECT_FALSE(ReadJson(out + "/cut/study.json").contains("status"));
  for (int i = 0; i < 12; ++i) {
    EXPECT_EQ(WithoutTimes(out + "/cut/" + PointDir(i) + "/metrics.json"),
              WithoutTimes(out + "/whole/" + PointDir(i) + "/metrics.json"))
        << "point " << i;
  }
}

// A 1200 s circle: building its reference takes seconds. SIGINT 1 s into `sweep` (two points
// share the reference) and SIGTERM into `tune`: out within 1 s of the signal (3 s allowed for a
// loaded machine), exit 1, what exists written and marked interrupted.
TEST(StudyWorkers, SignalWhileBuildingTheSharedReferenceStopsSweepAndTune) {
  const std::string out = TempDir("workers_reference_signal");
  const std::string circle = " --set duration_s=1200 --set trajectory.rise_m_s=0";
  {
    const Result r = Interrupt("sweep --scenario " + Spiral() + circle +
                                   " --param gains.lambda=50,60 --out " + out + "/sweep",
                               "INT", 1.0);
    EXPECT_NE(r.output.find("rc=1 "), std::string::npos) << r.output;
    EXPECT_LT(Millis(r), 3000) << r.output;
    EXPECT_GE(Millis(r), 0) << r.output;
    EXPECT_NE(r.output.find("sweep: interrupted by SIGINT while building the reference (at t = "),
              std::string::npos)
        << r.output;
    const auto study = ReadJson(out + "/sweep/study.json");
    EXPECT_EQ(study["status"], "interrupted");
    EXPECT_NE(study["message"].get<std::string>().find("no point ran"), std::string::npos);
    EXPECT_EQ(study["points"], 2);
    const auto rows = Lines(Read(out + "/sweep/points.csv"));
    ASSERT_EQ(rows.size(), 3u);
    for (size_t i = 1; i < rows.size(); ++i) {
      EXPECT_NE(rows[i].find(",not run,"), std::string::npos) << rows[i];
    }
    EXPECT_FALSE(fs::exists(out + "/sweep/" + PointDir(0)));
  }
  {
    const Result r =
        Interrupt("tune --scenario " + Spiral() + circle + " --out " + out + "/tune", "TERM", 1.0);
    EXPECT_NE(r.output.find("rc=1 "), std::string::npos) << r.output;
    EXPECT_LT(Millis(r), 3000) << r.output;
    EXPECT_GE(Millis(r), 0) << r.output;
    EXPECT_NE(r.output.find("tune: interrupted by SIGTERM while building the reference (at t = "),
              std::string::npos)
        << r.output;
    const std::string md = Read(out + "/tune/tune.md");
    EXPECT_NE(md.find("**Interrupted** (interrupted by SIGTERM while building the reference"),
              std::string::npos)
        << md;
    const auto history = Lines(Read(out + "/tune/history.csv"));
    ASSERT_EQ(history.size(), 1u);  // the header, no evaluation
    EXPECT_EQ(history[0].rfind("eval,lambda,kv,ndo_c,objective", 0), 0u) << history[0];
    EXPECT_FALSE(fs::exists(out + "/tune/gains.json"));
    EXPECT_FALSE(fs::exists(out + "/tune/references"));
  }
}

}  // namespace
