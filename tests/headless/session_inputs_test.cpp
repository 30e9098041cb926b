// Input hygiene of scenarios, gain sets, reference files and studies, in process: NUL bytes,
// --set numbers JSON does not read, the work bound, gain files checked like scenarios,
// checksummed references without NaN, overflowing sampled draws, non-regular result files.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "app/lab/session.h"
#include "app/lab/study.h"
#include "engine/model/input_file.h"

namespace {

namespace fs = std::filesystem;
using armlab::sim::ScenarioError;

const std::string kPaper = std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json";

std::string Tmp(const std::string& name) {
  fs::create_directories(std::string(HEADLESS_TEST_TMP) + "/inputs");
  return std::string(HEADLESS_TEST_TMP) + "/inputs/" + name;
}

std::string Put(const std::string& name, const std::string& bytes) {
  const std::string path = Tmp(name);
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  return path;
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

bool Has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// The message of what `f` throws (ModelError and its kinds), or "no error".
template <typename F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const armlab::ModelError& e) {
    return e.what();
  }
  return "no error";
}

std::string ScenarioErrorOf(const std::vector<std::string>& sets) {
  return ErrorOf([&] { armlab::sim::LoadScenario(kPaper, sets); });
}

TEST(ScenarioText, BytesAfterANulAreNotIgnored) {
  // Before: nlohmann stopped at the NUL and the scenario ran with what came before it.
  std::string text = "{\"duration_s\": 0.1}";
  text += '\0';
  text += "{\"duration_s\": -1}";
  const std::string path = Put("nul.json", text);
  const std::string e = ErrorOf([&] { armlab::sim::LoadScenario(path); });
  EXPECT_TRUE(Has(e, path + ": not valid JSON: a NUL byte at offset 19")) << e;
}

TEST(ScenarioSet, NumbersJsonDoesNotReadSayHowToWriteThem) {
  // Before: every one said "number out of the range of a double".
  const std::vector<std::pair<std::string, std::string>> cases = {{"1.", "write 1"},
                                                                  {"01", "write 1"},
                                                                  {".5", "write 0.5"},
                                                                  {"+1", "write 1"},
                                                                  {"0x10", "write 16"}};
  for (const auto& [text, hint] : cases) {
    const std::string e = ScenarioErrorOf({"duration_s=" + text});
    EXPECT_TRUE(Has(e, "--set 'duration_s=" + text + "': field 'duration_s': '" + text +
                           "' is not a JSON number"))
        << e;
    EXPECT_TRUE(Has(e, hint)) << e;
  }
  EXPECT_TRUE(Has(ScenarioErrorOf({"duration_s=1e309"}), "number out of the range of a double"));
  EXPECT_TRUE(Has(ScenarioErrorOf({"duration_s=nan"}), "not a finite number"));
  EXPECT_EQ(armlab::sim::LoadScenario(kPaper, {"duration_s=1.5"}).duration_s, 1.5);
}

TEST(WorkBound, HugeRateIsRefusedBeforeRunningNamingTheFields) {
  // Before: duration_s 3600 at 100 kHz ended in bad_alloc (exit 1, no field named).
  std::string e = ScenarioErrorOf({"duration_s=3600", "rates.control_hz=100000"});
  EXPECT_TRUE(Has(e, kPaper + ": fields 'duration_s', 'rates.control_hz', 'rates.substeps'")) << e;
  EXPECT_TRUE(Has(e,
                  "2.16e+09 joint-steps (duration_s 3600 s x rates.control_hz 1e+05 x "
                  "rates.substeps 1 x 6 joints)"))
      << e;
  EXPECT_TRUE(Has(e, "max_work = 1e+08")) << e;
  // 100 kHz x 1000 substeps over 0.2 s (ran past 60 s): 1.2e8 joint-steps.
  e = ScenarioErrorOf({"duration_s=0.2", "rates.control_hz=100000", "rates.substeps=1000"});
  EXPECT_TRUE(Has(e, "1.2e+08 joint-steps")) << e;
  // The bound is the scenario's max_work (the commands' --max-work).
  const auto s = armlab::sim::LoadScenario(
      kPaper, {"duration_s=0.2", "rates.control_hz=100000", "rates.substeps=1000", "max_work=2e8"});
  EXPECT_EQ(s.max_work, 2e8);
  EXPECT_TRUE(Has(ScenarioErrorOf({"duration_s=0.1", "max_work=10"}), "max_work = 10")) << e;
}

TEST(WorkBound, RunsBeyondTheMemoryAreRefusedBeforeAllocating) {
  // 3.6e8 ticks of ~1.1 KB: about 409 GB, refused on any machine with less than 818 GB.
  const double memory = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * sysconf(_SC_PAGE_SIZE);
  if (memory > 800e9) GTEST_SKIP() << "this machine has " << memory / 1e9 << " GB";
  const std::string e =
      ScenarioErrorOf({"duration_s=3600", "rates.control_hz=100000", "max_work=1e15"});
  EXPECT_TRUE(Has(e, "fields 'duration_s', 'rates.control_hz': the run's 3.6e+08 ticks")) << e;
  EXPECT_TRUE(Has(e, "GB for the log and the reference")) << e;
}

TEST(WorkBound, ChainsBeyondTheJointBoundAreRefused) {
  // Before: a 5000-joint chain ran for minutes a tick.
  std::string u = "<robot name=\"c\"><link name=\"l0\"/>";
  for (int i = 1; i <= 65; ++i) {
    const std::string k = std::to_string(i), p = std::to_string(i - 1);
    u += "<link name=\"l" + k +
         "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" "
         "ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link><joint name=\"j" +
         k + "\" type=\"revolute\"><parent link=\"l" + p + "\"/><child link=\"l" + k +
         "\"/><origin xyz=\"0 0 0.01\"/><axis xyz=\"0 1 0\"/><limit lower=\"-1\" upper=\"1\" "
         "effort=\"10\" velocity=\"1\"/></joint>";
  }
  const std::string urdf = Put("chain65.urdf", u + "</robot>");
  const std::string e = ScenarioErrorOf({"urdf=\"" + urdf + "\""});
  EXPECT_TRUE(Has(e, "field 'urdf': the chain of " + urdf + " has 65 movable joints")) << e;
  EXPECT_TRUE(Has(e, "at most 64")) << e;
}

TEST(GainSetFile, DuplicateKeysAndUnknownFieldsAreRefused) {
  // Before: both were accepted (the last "gains" won; "bogus" was ignored).
  std::string path =
      Put("dup.json", R"({"controller": "rbf_ndo", "gains": {"lambda": 5}, "gains": {"kv": 1}})");
  std::string e = ErrorOf([&] { armlab::sim::LoadGainSetFile(path); });
  EXPECT_TRUE(Has(e, path + ": duplicate key 'gains'")) << e;
  path = Put("unknown.json", R"({"controller": "rbf_ndo", "gains": {"lambda": 5}, "bogus": 3})");
  e = ErrorOf([&] { armlab::sim::LoadGainSetFile(path); });
  EXPECT_TRUE(Has(e, path + ": field 'bogus': unknown field")) << e;
  // What armlab tune writes ("tuned") is known.
  path = Put("tuned.json", R"({"controller": "rbf_ndo", "gains": {"lambda": 5}, "tuned": {}})");
  EXPECT_EQ(armlab::sim::LoadGainSetFile(path).gains.at(0).second, 5.0);
}

TEST(GainSetFile, OutOfRangeValuesAreReportedAgainstTheGainFile) {
  // Before: "paper_spiral.json: field 'controller.gains.lambda': value -5 out of range".
  std::string path = Put("range.json", R"({"controller": "rbf_ndo", "gains": {"lambda": -5}})");
  std::string e = ErrorOf([&] { armlab::sim::LoadGainSetFile(path); });
  EXPECT_TRUE(Has(e, path + ": field 'gains.lambda': value -5 out of range [0.1, 500]")) << e;
  path = Put("name.json", R"({"controller": "smc_ndo", "gains": {"lambdaX": 5}})");
  e = ErrorOf([&] { armlab::sim::LoadGainSetFile(path); });
  EXPECT_TRUE(Has(e, path + ": field 'gains.lambdaX': controller smc_ndo has no such gain")) << e;
  path = Put("int.json", R"({"controller": "rbf_ndo", "gains": {"nodes": 2.5}})");
  e = ErrorOf([&] { armlab::sim::LoadGainSetFile(path); });
  EXPECT_TRUE(Has(e, path + ": field 'gains.nodes'")) << e;
}

// A short paper reference on disk, its key and bytes.
struct RefFile {
  armlab::sim::Scenario s;
  std::string key, path, bytes;
  std::shared_ptr<const armlab::sim::Reference> ref;
};
RefFile MakeRef(const std::string& name) {
  RefFile r;
  r.s = armlab::sim::LoadScenario(kPaper, {"duration_s=0.01"});
  r.key = armlab::sim::ReferenceKey(r.s);
  r.path = Tmp(name);
  r.ref = armlab::sim::BuildSharedReference(r.s);
  armlab::sim::WriteReferenceFile(r.path, *r.ref, r.key);
  r.bytes = Bytes(r.path);
  return r;
}

TEST(ReferenceChecksum, EveryBitFlipIsRefusedNamingTheFile) {
  // Before: 177 of 200 random bit flips were read, and changed the results.
  const RefFile r = MakeRef("flip_good.bin");
  ASSERT_TRUE(armlab::sim::ReadReferenceFile(r.path, r.key));
  const std::string bad = Tmp("flip_bad.bin");
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    std::string b = r.bytes;
    const size_t bit = rng() % (8 * b.size());
    b[bit / 8] = static_cast<char>(b[bit / 8] ^ (1 << (bit % 8)));
    Put("flip_bad.bin", b);
    const std::string e = ErrorOf([&] { armlab::sim::ReadReferenceFile(bad, r.key); });
    ASSERT_TRUE(Has(e, bad + ": ")) << "bit " << bit << " of " << 8 * b.size() << ": " << e;
  }
  // Every exponent of the first q made huge (the issue's exponent flips): refused too.
  std::string b = r.bytes;
  b[b.size() - 5] = static_cast<char>(b[b.size() - 5] ^ 0x40);
  Put("flip_bad.bin", b);
  EXPECT_TRUE(Has(ErrorOf([&] { armlab::sim::ReadReferenceFile(bad, r.key); }),
                  "damaged or truncated (its CRC-32 does not match)"));
}

TEST(ReferenceChecksum, NanInAnArrayIsRefused) {
  // Before: NaN in R or p gave "mse_x": null and nan in log.csv, exit 0.
  RefFile r = MakeRef("nan_good.bin");
  for (int which = 0; which < 3; ++which) {
    armlab::sim::Reference bad = *r.ref;
    const char* what = which == 0 ? "R" : which == 1 ? "p" : "qd";
    if (which == 0) bad.R[3].w() = NAN;
    if (which == 1) bad.p[2].x() = INFINITY;
    if (which == 2) bad.qd[4][1] = NAN;
    armlab::sim::WriteReferenceFile(r.path, bad, r.key);  // a valid checksum over the NaN
    const std::string e = ErrorOf([&] { armlab::sim::ReadReferenceFile(r.path, r.key); });
    EXPECT_TRUE(Has(e, r.path + ": the reference file holds a ")) << e;
    EXPECT_TRUE(Has(e, std::string(" in ") + what + " at sample ")) << e;
  }
}

TEST(ReferenceChecksum, DtMismatchIsBlamedOnTheReferenceFile) {
  // Before: "paper_spiral.json: the shared reference was built for another arm, rate or
  // duration", naming the scenario.
  RefFile r = MakeRef("dt_good.bin");
  armlab::sim::Reference other = *r.ref;
  other.dt *= 2;
  armlab::sim::WriteReferenceFile(r.path, other, r.key);
  const std::string e = ErrorOf([&] { armlab::sim::ReadReferenceFile(r.path, r.key); });
  EXPECT_TRUE(Has(e, r.path + ": the reference file contradicts its own key: dt 0.002 s")) << e;
  EXPECT_FALSE(Has(e, kPaper)) << e;
}

TEST(StudySamples, DrawsThatWouldOverflowAreRefused) {
  // Before: the draws were inf or nan, written as null: "expected a number, found null".
  for (const char* spec : {"uniform:-1e308:1e308", "uniform:-1.7e308:1.7e308", "normal:0:1e308"}) {
    const std::string e =
        ErrorOf([&] { armlab::sim::ParseDistribution(spec, "--sample 'friction=x'"); });
    EXPECT_TRUE(Has(
        e, "--sample 'friction=x': '" + std::string(spec) + "': its draws would overflow a double"))
        << e;
  }
  EXPECT_EQ(armlab::sim::ParseDistribution("normal:0:1e300", "s").b, 1e300);
}

TEST(StudyResults, NonRegularMetricsFileIsBadInputNotAWait) {
  // Before: a FIFO as a point's metrics.json blocked --resume for ever.
  const std::string fifo = Tmp("metrics_fifo.json");
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::string e = ErrorOf([&] { armlab::sim::ReadPointResult(fifo); });
  EXPECT_TRUE(Has(e, fifo + ": the metrics file is a FIFO (named pipe), not a regular file")) << e;
  EXPECT_EQ(armlab::sim::ReadPointResult(Tmp("absent/metrics.json")).state,
            armlab::sim::PointResult::State::kMissing);
  fs::remove(fifo);
}

}  // namespace
