// Joint-count-generic data path: the session on a generated 7-joint chain. Its tick record, the
// scope channels enumerated from it and the CSV row (API and `armlab run`) cover all 7 joints;
// gains by name and kind.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "app/lab/session.h"
#include "tests/common/seven_joint.h"

namespace {

namespace fs = std::filesystem;
using armlab::sim::Session;
using armlab::testing::kJoints;
using armlab::testing::SevenJointScenario;

std::string TempDir(const std::string& name) {
  const std::string dir = std::string(HEADLESS_TEST_TMP) + "/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(SessionDof, SevenJointRecordChannelsAndLogRow) {
  const std::string dir = TempDir("seven_api");
  Session s(armlab::sim::LoadScenario(SevenJointScenario(dir)));
  ASSERT_EQ(s.dof(), kJoints);
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(s.Step()) << s.message();
  // The record: every joint vector sized 7 and the state moving.
  const armlab::sim::Sample& x = s.last();
  EXPECT_EQ(x.dof(), kJoints);
  for (const Eigen::VectorXd* v : {&x.q_d, &x.q, &x.e, &x.tau, &x.rho, &x.rho_hat, &x.f, &x.r}) {
    EXPECT_EQ(v->size(), kJoints);
  }
  EXPECT_GT(x.q_d.cwiseAbs().minCoeff(), 0.0);  // every joint's reference has moved
  // Scope channels: each joint field has a channel per joint, named and united.
  const auto& channels = s.layout().channels;
  for (const char* key : {"e", "tau", "rho_hat", "rho", "f_hat", "f", "r"}) {
    std::set<int> joints;
    for (const auto& c : channels) {
      if (c.scope && c.key == key) {
        joints.insert(c.joint);
        EXPECT_FALSE(c.unit.empty()) << c.name;
      }
    }
    EXPECT_EQ(joints.size(), size_t{kJoints}) << key;
    EXPECT_EQ(*joints.rbegin(), kJoints - 1) << key;
  }
  // The log row is the record: column c holds channels[c] of the last tick.
  ASSERT_EQ(s.log().columns(), static_cast<int>(channels.size()));
  const double* row = s.log().Row(s.log().rows() - 1);
  for (size_t c = 0; c < channels.size(); ++c) {
    EXPECT_EQ(row[c], channels[c].Value(x)) << channels[c].name;
  }
  EXPECT_EQ(row[s.layout().Column("tau_7_Nm")], x.tau[6]);
  EXPECT_EQ(row[s.layout().Column("q_7_rad")], x.q[6]);
}

TEST(SessionDof, GainsByNameAndKind) {
  const std::string dir = TempDir("seven_gains");
  Session s(armlab::sim::LoadScenario(SevenJointScenario(dir)));
  const uint64_t v0 = s.params_version();
  // A switch takes 0/1/true/false; an enum a name or an index; out of range is refused.
  s.SetParamText("ndo_on", "false");
  EXPECT_EQ(*s.Params()[static_cast<size_t>(s.FindParam("ndo_on"))].value, 0.0);
  EXPECT_THROW(s.SetParam("ndo_on", 0.5), armlab::sim::ScenarioError);
  s.SetParamText("ndo_method", "euler");
  EXPECT_EQ(*s.Params()[static_cast<size_t>(s.FindParam("ndo_method"))].value, 1.0);
  EXPECT_THROW(s.SetParamText("ndo_method", "rk9"), armlab::sim::ScenarioError);
  EXPECT_THROW(s.SetParamText("lambda", "fast"), armlab::sim::ScenarioError);
  // The GUI's path: clamped, reported, never thrown.
  const auto r = s.ApplyParam("lambda", 1e9);
  EXPECT_EQ(r.status, armlab::sim::ParamStatus::kClamped);
  EXPECT_EQ(r.value, s.Params()[static_cast<size_t>(r.index)].max);
  EXPECT_EQ(s.ApplyParam("no_such_gain", 1.0).status, armlab::sim::ParamStatus::kRejected);
  EXPECT_EQ(s.ApplyParam("ndo_on", 0.7).value, 1.0);
  // A controller switch changes the table version (gains in flight for the old are refused).
  s.SetController("rbf_ndo");
  EXPECT_NE(s.params_version(), v0);
  // A needs-reset gain waits for the reset.
  const int nodes = s.FindParam("nodes");
  ASSERT_GE(nodes, 0);
  const double before = *s.Params()[static_cast<size_t>(nodes)].value;
  EXPECT_EQ(s.ApplyParam("nodes", before + 2.4).status, armlab::sim::ParamStatus::kDeferred);
  EXPECT_EQ(*s.Params()[static_cast<size_t>(nodes)].value, before);
  double pending = 0.0;
  EXPECT_TRUE(s.PendingParam(nodes, &pending));
  EXPECT_EQ(pending, before + 2.0);  // an integer
  s.Reset();
  EXPECT_EQ(*s.Params()[static_cast<size_t>(nodes)].value, before + 2.0);
  EXPECT_FALSE(s.PendingParam(nodes, &pending));
}

}  // namespace
