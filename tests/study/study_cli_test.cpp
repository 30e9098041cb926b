// Studies through the real command line: `armlab sweep` grids and Monte Carlo draws, resume
// after a kill, bad input refused before anything runs, `armlab tune` and its gain-set file.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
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

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}

// points.csv as rows of column -> text.
std::vector<std::map<std::string, std::string>> ReadPoints(const std::string& path) {
  const auto lines = Lines(Read(path));
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.empty()) return rows;
  const auto head = Split(lines[0]);
  for (size_t i = 1; i < lines.size(); ++i) {
    const auto f = Split(lines[i]);
    std::map<std::string, std::string> row;
    for (size_t k = 0; k < head.size() && k < f.size(); ++k) row[head[k]] = f[k];
    rows.push_back(row);
  }
  return rows;
}

// A 2 x 2 grid: 4 points, points.csv with the metrics of each point's metrics.json (exact),
// summary.md with percentiles and the best point, and a heat map of 4 cells.
TEST(StudyCli, GridWritesPointsSummaryAndHeatMap) {
  const std::string out = TempDir("grid");
  const Result r = Armlab("sweep --scenario " + Spiral() +
                          " --param gains.lambda=50,200 --param gains.kv=100,400 --set "
                          "duration_s=0.3 --out " +
                          out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto rows = ReadPoints(out + "/points.csv");
  ASSERT_EQ(rows.size(), 4u);
  const char* lambda[4] = {"50", "50", "200", "200"};
  const char* kv[4] = {"100", "400", "100", "400"};
  double best = INFINITY;
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(rows[i].at("gains.lambda"), lambda[i]);
    EXPECT_EQ(rows[i].at("gains.kv"), kv[i]);
    EXPECT_EQ(rows[i].at("status"), "finished");
    char dir[32];
    std::snprintf(dir, sizeof dir, "/point_%04zu", i);
    const auto m = ReadJson(out + dir + "/metrics.json");
    for (const char* k : {"mse_x", "mse_y", "mse_z", "max_error", "chatter", "peak_torque"}) {
      EXPECT_EQ(std::stod(rows[i].at(k)), m[k].get<double>()) << k << " of point " << i;
    }
    const double sum =
        m["mse_x"].get<double>() + m["mse_y"].get<double>() + m["mse_z"].get<double>();
    EXPECT_EQ(std::stod(rows[i].at("mse_sum")), sum);
    best = std::min(best, sum);
  }
  const std::string md = Read(out + "/summary.md");
  EXPECT_NE(md.find("**4 points; 0 failed (0.0 %)**"), std::string::npos) << md;
  EXPECT_NE(md.find("| mse_x | "), std::string::npos) << md;
  EXPECT_NE(md.find("## Best point"), std::string::npos) << md;
  const std::string svg = Read(out + "/heatmap.svg");
  size_t cells = 0;
  for (size_t p = svg.find("stroke=\"white\"/>"); p != std::string::npos;
       p = svg.find("stroke=\"white\"/>", p + 1)) {
    ++cells;
  }
  EXPECT_EQ(cells, 4u) << svg;
  EXPECT_NE(svg.find("gains.kv"), std::string::npos);
  // jobs.txt: one `armlab run` per point, for any scheduler.
  const std::string jobs = Read(out + "/jobs.txt");
  EXPECT_EQ(std::count(jobs.begin(), jobs.end(), '\n'), 4);
  EXPECT_NE(jobs.find("'gains.kv=400'"), std::string::npos) << jobs;
  // A point is deterministic: its own `armlab run` gives the same figures.
  const Result again = Armlab("run --scenario " + Spiral() +
                              " --set duration_s=0.3 --set gains.lambda=200 --set gains.kv=100 "
                              "--no-csv --no-plots --quiet --out " +
                              out + "/again");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(ReadJson(out + "/again/metrics.json")["mse_x"].get<double>(),
            std::stod(rows[2].at("mse_x")));
}

// Monte Carlo: draws inside their distribution, reproducible from the seed, a CDF and the p95.
TEST(StudyCli, SamplesAreSeededAndGiveCdfAndP95) {
  const std::string a = TempDir("mc_a"), b = TempDir("mc_b"), c = TempDir("mc_c");
  const std::string study = "sweep --scenario " + Spiral() +
                            " --set duration_s=0.3 --sample model_uncertainty=uniform:0:1 "
                            "--sample force=normal:10:2 --samples 6 ";
  const Result ra = Armlab(study + "--seed 3 --out " + a);
  ASSERT_EQ(ra.exit_code, 0) << ra.output;
  const auto rows = ReadPoints(a + "/points.csv");
  ASSERT_EQ(rows.size(), 6u);
  std::vector<std::string> seeds;
  for (const auto& row : rows) {
    const double u = std::stod(row.at("model_uncertainty"));
    EXPECT_GE(u, 0.0);
    EXPECT_LE(u, 1.0);
    EXPECT_EQ(row.at("status"), "finished");
    seeds.push_back(row.at("seed"));
  }
  std::sort(seeds.begin(), seeds.end());
  EXPECT_EQ(std::unique(seeds.begin(), seeds.end()), seeds.end()) << "every draw its own seed";
  const std::string md = Read(a + "/summary.md");
  EXPECT_NE(md.find("**p95 = "), std::string::npos) << md;
  EXPECT_NE(Read(a + "/cdf.svg").find("p95 = "), std::string::npos);
  // The same seed: the same bytes; another seed: other draws.
  ASSERT_EQ(Armlab(study + "--seed 3 --out " + b).exit_code, 0);
  EXPECT_EQ(Read(a + "/points.csv"), Read(b + "/points.csv"));
  ASSERT_EQ(Armlab(study + "--seed 4 --out " + c).exit_code, 0);
  EXPECT_NE(ReadPoints(c + "/points.csv")[0].at("model_uncertainty"),
            rows[0].at("model_uncertainty"));
}

// Killed halfway (SIGKILL to the whole process group, as a dead node or a closed terminal),
// then --resume: the complete points are not run again, a half-written one is redone.
TEST(StudyCli, ResumeAfterKillKeepsFinishedPoints) {
  const std::string out = TempDir("resume");
  const std::string args_text = "sweep --scenario " + Spiral() +
                                " --set duration_s=0.4 --param gains.lambda=40,60,80,100,120,140,"
                                "160,180 --jobs 1 --out " +
                                out;
  const pid_t pid = Spawn(args_text, "/dev/null");
  ASSERT_GT(pid, 0);
  auto metrics = [&](int i) { return out + "/" + PointDir(i) + "/metrics.json"; };
  auto complete = [&](int i) {
    try {
      return ReadJson(metrics(i)).contains("status");
    } catch (const std::exception&) {
      return false;
    }
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!complete(2) && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(-pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(complete(2)) << "the sweep did not get to its third point";
  ASSERT_FALSE(complete(7)) << "the sweep finished before it was killed";
  // Which points are complete now, and when they were written.
  std::map<int, fs::file_time_type> done;
  for (int i = 0; i < 8; ++i) {
    if (complete(i)) done[i] = fs::last_write_time(metrics(i));
  }
  // Point 1 is made half-written (as if the node died while writing it): it must be redone.
  const std::string half = metrics(1);
  const std::string text = Read(half);
  std::ofstream(half) << text.substr(0, text.size() / 2);
  done.erase(1);
  // Without --resume the folder is refused; --resume with another study too.
  EXPECT_EQ(Armlab(args_text).exit_code, 2);
  EXPECT_EQ(Armlab(args_text + " --seed 9 --resume").exit_code, 2);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const Result r = Armlab(args_text + " --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find(std::to_string(done.size()) + " point(s) already complete, " +
                          std::to_string(8 - done.size()) + " to run"),
            std::string::npos)
      << r.output;
  for (const auto& [i, t] : done) {
    EXPECT_EQ(fs::last_write_time(metrics(i)), t) << "point " << i << " was run again";
  }
  EXPECT_TRUE(complete(1));
  const auto rows = ReadPoints(out + "/points.csv");
  ASSERT_EQ(rows.size(), 8u);
  for (const auto& row : rows) EXPECT_EQ(row.at("status"), "finished");
}

// Issue 14 D10: bad gains and oversized grids are refused (exit 2) before any point runs;
// --collect names a malformed metrics.json.
TEST(StudyCli, BadStudiesExitTwoBeforeAnythingRuns) {
  const std::string out = TempDir("bad");
  Result r = Armlab("sweep --scenario " + Spiral() + " --param gains.no_such_gain=1,2 --out " +
                    out + "/a");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("no_such_gain"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/a"));
  r = Armlab("sweep --scenario " + Spiral() + " --param gains.lambda=50,1e6 --out " + out + "/b");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("out of range"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/b"));
  std::string many = "1";
  for (int i = 2; i <= 80; ++i) many += "," + std::to_string(i);
  r = Armlab("sweep --scenario " + Spiral() + " --param gains.lambda=" + many +
             " --param gains.kv=" + many + " --out " + out + "/c");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("6400 points"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--yes"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/c"));
  r = Armlab("sweep --scenario " + Spiral() +
             " --sample model_uncertainty=uniform:0:1 --samples 20 --max-points 10 --out " + out +
             "/d");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = Armlab("sweep --scenario " + Spiral() +
             " --sample model_uncertainty=gauss:0:1 --samples 2 "
             "--out " +
             out + "/e");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown distribution"), std::string::npos) << r.output;
  // A sampled value outside the field's range names the point and the field.
  r = Armlab("sweep --scenario " + Spiral() + " --sample q_noise=normal:0:1 --samples 8 --out " +
             out + "/f");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("disturbances.q_noise_rad"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/f"));
  // --collect on a study with a malformed metrics.json: exit 1, the file named.
  r = Armlab("sweep --scenario " + Spiral() +
             " --param gains.ndo_c=50,100 --set duration_s=0.1 "
             "--out " +
             out + "/g");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ofstream(out + "/g/point_0001/metrics.json") << "{\"status\": \"finished\", \"mse_x\": [";
  r = Armlab("sweep --collect " + out + "/g");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(out + "/g/point_0001/metrics.json"), std::string::npos) << r.output;
  r = Armlab("sweep --collect " + out + "/nowhere");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  // A gain-set file that is not one.
  std::ofstream(out + "/gains.json")
      << "{\"controller\": \"rbf_ndo\", \"gains\": {\"lambda\": \"x\"}}";
  r = Armlab("run --scenario " + Spiral() + " --gains " + out + "/gains.json --out " + out + "/h");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(out + "/gains.json: field 'gains.lambda'"), std::string::npos)
      << r.output;
}

// Issue 12: points that share a trajectory share one reference, built once by the sweep and
// read by each point's run; a point's metrics are those of the same run building its own.
TEST(StudyCli, PointsThatShareATrajectoryShareOneReference) {
  const std::string out = TempDir("shared_reference");
  const Result r = Armlab("sweep --scenario " + Spiral() +
                          " --param gains.lambda=50,200 --param trajectory.radius_m=0.02,0.03"
                          " --set duration_s=0.3 --out " +
                          out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Two trajectories, each shared by two points: two files, each named by two points.
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(out + "/references")) files.push_back(e.path());
  EXPECT_EQ(files.size(), 2u);
  const auto study = nlohmann::json::parse(Read(out + "/study.json"));
  const auto refs = study.at("references").get<std::vector<std::string>>();
  ASSERT_EQ(refs.size(), 4u);
  // Points 0..3: (50, 0.02), (50, 0.03), (200, 0.02), (200, 0.03).
  EXPECT_EQ(refs[0], refs[2]);
  EXPECT_EQ(refs[1], refs[3]);
  EXPECT_NE(refs[0], refs[1]);
  for (const auto& f : refs) EXPECT_TRUE(fs::exists(f)) << f;
  // Point 3's own command line without --reference: the same metrics, to the last bit.
  const auto jobs = Lines(Read(out + "/jobs.txt"));
  ASSERT_EQ(jobs.size(), 4u);
  std::string line = jobs[3];
  const std::string flag = "'--reference' '" + refs[3] + "'";
  ASSERT_NE(line.find(flag), std::string::npos) << line;
  line.erase(line.find(flag), flag.size());
  const std::string point_dir = "'" + out + "/point_0003'";
  ASSERT_NE(line.find(point_dir), std::string::npos) << line;
  line.replace(line.find(point_dir), point_dir.size(), "'" + out + "/own'");
  const Result own = Shell(line);
  ASSERT_EQ(own.exit_code, 0) << own.output;
  const auto a = nlohmann::json::parse(Read(out + "/point_0003/metrics.json"));
  const auto b = nlohmann::json::parse(Read(out + "/own/metrics.json"));
  for (const char* k : {"mse_x", "mse_y", "mse_z", "max_error", "peak_torque", "chatter",
                        "rms_rotation", "ik_max_position_error_m"}) {
    EXPECT_EQ(a.at(k).get<double>(), b.at(k).get<double>()) << k;
  }
  // A reference of another trajectory is not used (the run says so and builds its own); a
  // file that is not a reference is bad input naming the file.
  Result other = Armlab("run --scenario " + Spiral() +
                        " --set duration_s=0.3 --set trajectory.radius_m=0.025 --reference " +
                        refs[0] + " --out " + out + "/other");
  EXPECT_EQ(other.exit_code, 0) << other.output;
  EXPECT_NE(other.output.find("builds its own reference"), std::string::npos) << other.output;
  const std::string junk = Write(out, "junk.bin", "not a reference");
  Result bad = Armlab("run --scenario " + Spiral() + " --set duration_s=0.3 --reference " + junk +
                      " --out " + out + "/bad");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find(junk + ": not a reference file"), std::string::npos) << bad.output;
}

// Issue 14 D10 (compare): the controller list is checked before anything runs.
TEST(StudyCli, CompareChecksItsListFirst) {
  const std::string out = TempDir("compare_bad");
  Result r = Armlab("compare --scenario " + Spiral() +
                    " --set duration_s=0.1 --controllers "
                    "rbf_ndo,nonsense --out " +
                    out + "/a");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("nonsense"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out + "/a"));
  r = Armlab("compare --scenario " + Spiral() + " --controllers rbf_ndo:fast --out " + out + "/b");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(out + "/b"));
  r = Armlab("compare --scenario " + Spiral() + " --controllers '' --out " + out + "/c");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_FALSE(fs::exists(out + "/c"));
}

// tune: the tuned objective is no worse than the default gains' (both measured in the run),
// and `run --gains` on the written gain-set file reproduces the tuned objective exactly.
TEST(StudyCli, TuneBeatsDefaultAndItsGainSetLoads) {
  const std::string out = TempDir("tune");
  const Result r = Armlab("tune --scenario " + Spiral() +
                          " --set duration_s=0.5 --params lambda,kv,ndo_c --budget 6 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("| objective"), std::string::npos) << r.output;
  const auto g = ReadJson(out + "/gains.json");
  ASSERT_EQ(g["controller"], "rbf_ndo");
  const double tuned = g["tuned"]["objective"].get<double>();
  const double def = g["tuned"]["default_objective"].get<double>();
  EXPECT_LE(tuned, def);
  EXPECT_GT(tuned, 0.0);
  const auto hist = Lines(Read(out + "/history.csv"));
  EXPECT_EQ(hist.size(), g["tuned"]["evaluations"].get<size_t>() + 1);
  EXPECT_NE(Read(out + "/convergence.svg").find("<polyline"), std::string::npos);
  const Result run = Armlab("run --scenario " + Spiral() + " --set duration_s=0.5 --gains " + out +
                            "/gains.json --no-csv --no-plots --quiet --out " + out + "/check");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto m = ReadJson(out + "/check/metrics.json");
  EXPECT_EQ(m["mse_x"].get<double>() + m["mse_y"].get<double>() + m["mse_z"].get<double>(), tuned);
  // The same file drives a sweep (its controller and gains for every point).
  const Result sw = Armlab("sweep --scenario " + Spiral() + " --set duration_s=0.5 --gains " + out +
                           "/gains.json --param model_uncertainty=0.5 --out " + out + "/sweep");
  ASSERT_EQ(sw.exit_code, 0) << sw.output;
  EXPECT_EQ(std::stod(ReadPoints(out + "/sweep/points.csv")[0].at("mse_sum")), tuned);
  // Unknown gain to tune: exit 2 naming it.
  const Result bad =
      Armlab("tune --scenario " + Spiral() + " --params lambda,zeta --out " + out + "/bad");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("zeta"), std::string::npos) << bad.output;
}

}  // namespace
