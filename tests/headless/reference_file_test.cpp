// A reference on disk (app/lab/reference_file.cpp, `armlab run --reference`): the round
// trip is exact, the key follows what the reference depends on (and only that), and a damaged
// file is refused with the file's name, never read past its end.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "app/lab/session.h"

namespace {

namespace fs = std::filesystem;
using armlab::sim::LoadScenario;
using armlab::sim::ReadReferenceFile;
using armlab::sim::Reference;
using armlab::sim::ReferenceKey;
using armlab::sim::Scenario;
using armlab::sim::Session;

Scenario Paper(std::vector<std::string> sets = {}) {
  sets.insert(sets.begin(), "duration_s=0.2");  // the caller's sets after it win
  return LoadScenario(std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json", sets);
}

std::string Tmp(const std::string& name) {
  fs::create_directories(HEADLESS_TEST_TMP);
  return std::string(HEADLESS_TEST_TMP) + "/" + name;
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void Put(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(ReferenceFile, RoundTripIsExactAndRunsTheSame) {
  const Scenario s = Paper();
  const auto built = armlab::sim::BuildSharedReference(s);
  const std::string key = ReferenceKey(s), path = Tmp("round_trip.bin");
  armlab::sim::WriteReferenceFile(path, *built, key);
  const auto read = ReadReferenceFile(path, key);
  ASSERT_TRUE(read);
  ASSERT_EQ(read->size(), built->size());
  EXPECT_EQ(read->dt, built->dt);
  EXPECT_EQ(read->ik_iterations, built->ik_iterations);
  EXPECT_EQ(read->ik_max_position_error_m, built->ik_max_position_error_m);
  for (size_t k = 0; k < built->size(); ++k) {
    ASSERT_EQ(read->t[k], built->t[k]);
    ASSERT_EQ(read->q[k], built->q[k]);
    ASSERT_EQ(read->qd[k], built->qd[k]);
    ASSERT_EQ(read->qdd[k], built->qdd[k]);
    ASSERT_EQ(read->p[k], built->p[k]);
    ASSERT_EQ(read->R[k].coeffs(), built->R[k].coeffs());
  }
  Session own(s), shared(s, read);
  own.RunToEnd();
  shared.RunToEnd();
  EXPECT_EQ(own.metrics().mse_m2, shared.metrics().mse_m2);
  EXPECT_EQ(own.metrics().chatter_Nm, shared.metrics().chatter_Nm);
  // Another key: not used.
  EXPECT_FALSE(ReadReferenceFile(path, ReferenceKey(Paper({"trajectory.radius_m=0.03"}))));
}

TEST(ReferenceFile, KeyFollowsTheTrajectoryTheArmAndTheRateOnly) {
  const std::string k = ReferenceKey(Paper());
  EXPECT_EQ(k, ReferenceKey(Paper({"gains.lambda=20", "disturbances.seed=7"})));
  EXPECT_EQ(k, ReferenceKey(Paper({"model_uncertainty=0.1", "controller.name=\"smc_ndo\""})));
  EXPECT_NE(k, ReferenceKey(Paper({"trajectory.radius_m=0.03"})));
  EXPECT_NE(k, ReferenceKey(Paper({"rates.control_hz=500"})));
  EXPECT_NE(k, ReferenceKey(Paper({"duration_s=0.3"})));
  EXPECT_NE(k, ReferenceKey(Paper({"ik.null_space=\"rest\""})));
  EXPECT_NE(k, ReferenceKey(Paper({"gravity=\"-z0\""})));
  // The same URDF path with other contents is another arm.
  const std::string urdf = Tmp("arm.urdf");
  fs::copy_file(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf", urdf,
                fs::copy_options::overwrite_existing);
  const std::string a = ReferenceKey(Paper({"urdf=\"" + urdf + "\""}));
  std::ofstream(urdf, std::ios::app) << "\n<!-- edited -->\n";
  EXPECT_NE(a, ReferenceKey(Paper({"urdf=\"" + urdf + "\""})));
}

TEST(ReferenceFile, DamagedFilesAreRefusedNamingTheFile) {
  const Scenario s = Paper({"duration_s=0.005"});
  const std::string key = ReferenceKey(s), good = Tmp("good.bin"), bad = Tmp("bad.bin");
  armlab::sim::WriteReferenceFile(good, *armlab::sim::BuildSharedReference(s), key);
  const std::string bytes = Bytes(good);
  ASSERT_GT(bytes.size(), 100u);
  // Every truncation through the header and the key, then every 7th and the last 16 bytes
  // (and one byte more) are refused.
  for (size_t len = 0; len <= bytes.size() + 1; ++len) {
    if (len == bytes.size() || (len > 700 && len % 7 != 0 && len + 16 < bytes.size())) continue;
    Put(bad, len <= bytes.size() ? bytes.substr(0, len) : bytes + "x");
    try {
      ReadReferenceFile(bad, key);
      ADD_FAILURE() << "a file of " << len << " of " << bytes.size() << " bytes was read";
    } catch (const armlab::sim::ScenarioError& e) {
      ASSERT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
  // Random bytes changed: refused, another key, or a reference of the right shape; never a
  // read out of bounds (this test also runs under AddressSanitizer).
  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    std::string b = bytes;
    for (int k = 0; k < 4; ++k) b[rng() % b.size()] = static_cast<char>(rng());
    Put(bad, b);
    try {
      const auto r = ReadReferenceFile(bad, key);
      if (r) {
        ASSERT_EQ(r->q.size(), r->t.size());
        ASSERT_EQ(r->p.size(), r->t.size());
      }
    } catch (const armlab::sim::ScenarioError&) {
    }
  }
}

}  // namespace
