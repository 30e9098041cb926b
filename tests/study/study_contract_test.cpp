// Studies held to the output contract (issue 25): `tune` fails when every run failed, a sweep
// refuses bad values before running and advises --resume only where it helps, study files are
// data (sbatch fields, --run-slice's program), folders where files belong are named.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/common/cli_util.h"

namespace {

namespace fs = std::filesystem;
using armlab::test::ReadJson;
using armlab::test::Result;
using armlab::test::Scenario;
using armlab::test::TempDir;
using armlab::test::Write;

Result Armlab(const std::string& args) { return armlab::test::Armlab(args, 300); }
std::string Read(const std::string& path) { return armlab::test::Read(path); }
std::string Spiral() { return Scenario("paper_spiral.json"); }
bool Has(const Result& r, const std::string& s) { return r.output.find(s) != std::string::npos; }

TEST(StudyContract, TuneWithEveryRunFailingExitsOneWithoutGains) {
  const std::string out = TempDir("tune_all_failed");
  // An earlier tune's gains.json in the folder: not this run's, removed.
  Write(out, "gains.json", "{\"controller\": \"rbf_ndo\", \"gains\": {}}");
  const Result r = Armlab("tune --scenario " + Spiral() +
                          " --set duration_s=0.2 --set 'trajectory.center_m=[1,1,1]' --budget 3 "
                          "--out " +
                          out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(Has(r, "every run of all 3 evaluation(s) failed")) << r.output;
  EXPECT_TRUE(Has(r, "the path is not reachable")) << r.output;  // the first failure's reason
  EXPECT_FALSE(Has(r, "--resume")) << r.output;                  // tune has no such option
  EXPECT_FALSE(fs::exists(out + "/gains.json"));
  const std::string md = Read(out + "/tune.md"), csv = Read(out + "/history.csv");
  EXPECT_NE(md.find("No gains: every run"), std::string::npos) << md;
  EXPECT_EQ(md.find("nan"), std::string::npos) << md;
  EXPECT_EQ(csv.find("nan"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n0,100,200,150,1,1,,,1\n"), std::string::npos) << csv;
}

TEST(StudyContract, TuneOfAOneTickRunWritesNoNan) {
  const std::string out = TempDir("tune_one_tick");
  const Result r =
      Armlab("tune --scenario " + Spiral() + " --set duration_s=0.001 --budget 2 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(Has(r, "nan")) << r.output;
  const std::string md = Read(out + "/tune.md");
  EXPECT_EQ(md.find("nan"), std::string::npos) << md;
  EXPECT_NE(md.find("Tuned objective = n/a (the default gains' objective is 0"), std::string::npos)
      << md;
}

TEST(StudyContract, SweepRefusesBadGainValuesBeforeRunning) {
  const std::string out = TempDir("sweep_bad_values");
  const struct {
    std::string param, named;
  } cases[] = {{"gains.lambda=a,b", "gains.lambda=a): "},
               {"gains.ndo_method=bogus", "'bogus' is none of exact, euler"},
               {"gains.ndo_on=maybe", "gains.ndo_on=maybe"}};
  int i = 0;
  for (const auto& c : cases) {
    const std::string dir = out + "/" + std::to_string(i++);
    const Result r = Armlab("sweep --scenario " + Spiral() + " --set duration_s=0.05 --param " +
                            c.param + " --out " + dir);
    EXPECT_EQ(r.exit_code, 2) << c.param << ": " << r.output;
    EXPECT_TRUE(Has(r, c.named)) << c.param << ": " << r.output;
    EXPECT_TRUE(Has(r, "field 'controller.gains.")) << r.output;
    EXPECT_FALSE(Has(r, "--resume")) << r.output;
    EXPECT_FALSE(fs::exists(dir)) << c.param << ": the sweep started";
  }
}

TEST(StudyContract, SweepAdvisesResumeOnlyWhereItHelps) {
  const std::string out = TempDir("sweep_failed_point");
  // A radius of 5 m is out of reach: that point's run fails on its own, every time.
  const Result r = Armlab("sweep --scenario " + Spiral() +
                          " --set duration_s=0.05 --param trajectory.radius_m=0.05,5 --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(Has(r, "1 of 2 point(s) failed without a result (first: point_0001: ")) << r.output;
  EXPECT_TRUE(Has(r, "the path is not reachable")) << r.output;
  EXPECT_FALSE(Has(r, "--resume")) << r.output;
  EXPECT_EQ(ReadJson(out + "/point_0000/metrics.json")["status"], "finished");
}

TEST(StudyContract, SbatchFieldsRefuseControlCharacters) {
  const std::string out = TempDir("sbatch_fields");
  for (const std::string opt : {"--partition", "--time", "--sbatch-arg"}) {
    const Result r =
        Armlab("sweep --scenario " + Spiral() + " --param gains.lambda=1,2 --backend slurm '" +
               opt + "=a\nb' --out " + out + "/s");
    EXPECT_EQ(r.exit_code, 2) << opt << ": " << r.output;
    EXPECT_TRUE(Has(r, opt + ": control character 0x0A")) << r.output;
    EXPECT_FALSE(fs::exists(out + "/s/sweep.sbatch"));
  }
}

TEST(StudyContract, RunSliceRunsOnlyItsOwnBinary) {
  const std::string out = TempDir("run_slice_exe");
  Result r = Armlab("sweep --scenario " + Spiral() +
                    " --set duration_s=0.05 --param gains.lambda=50,100 --dry-run --out " + out +
                    "/study");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // study.json names another program: --run-slice must not execute it.
  const std::string marker = out + "/executed";
  const std::string evil = Write(out, "evil.sh", "#!/bin/sh\ntouch " + marker + "\n");
  fs::permissions(evil, fs::perms::owner_all);
  auto j = ReadJson(out + "/study/study.json");
  j["exe"] = evil;
  Write(out + "/study", "study.json", j.dump(2));
  r = Armlab("sweep --run-slice " + out + "/study --slice 0");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(marker)) << "ran study.json's exe";
  EXPECT_TRUE(fs::exists(out + "/study/point_0000/metrics.json")) << r.output;
}

TEST(StudyContract, StudyFilesThatAreFoldersAreNamed) {
  const std::string out = TempDir("folders");
  fs::create_directories(out + "/a/study.json");
  Result r = Armlab("sweep --collect " + out + "/a");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_TRUE(Has(r, out + "/a/study.json: ")) << r.output;
  EXPECT_TRUE(Has(r, "is a directory")) << r.output;
  EXPECT_FALSE(Has(r, "basic_filebuf")) << r.output;
  r = Armlab("sweep --scenario " + Spiral() +
             " --set duration_s=0.05 --param gains.lambda=50,100 --out " + out + "/b");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  fs::remove(out + "/b/point_0001/metrics.json");
  fs::create_directories(out + "/b/point_0001/metrics.json");
  r = Armlab("sweep --collect " + out + "/b");
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_TRUE(Has(r, out + "/b/point_0001/metrics.json")) << r.output;
  EXPECT_TRUE(Has(r, "is a directory")) << r.output;
  EXPECT_FALSE(Has(r, "basic_filebuf")) << r.output;
}

}  // namespace
