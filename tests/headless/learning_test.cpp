// Issue 10 through the real command line: the model-free RBF networks (prior 0, the paper's
// structure) learn. Full-length (8 s) checks in Release; under the sanitizers (ASan stage) the
// same commands on a 2 s task check only that they run and report.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/common/cli_util.h"

namespace {

namespace fs = std::filesystem;

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

using armlab::test::Armlab;
using armlab::test::ReadJson;
using armlab::test::Result;
using armlab::test::TempDir;

std::string Spiral() {
  return std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json";
}

// A shorter task under the sanitizers.
std::string Duration() { return kSanitized ? " --set duration_s=2" : ""; }

double SummedMse(const nlohmann::json& m) {
  return m["mse_x"].get<double>() + m["mse_y"].get<double>() + m["mse_z"].get<double>();
}

// The acceptance command: Table 4 in the strict reading (RMS in m), at least 3x better in
// summed MSE than the same controller with learning off, and f_hat's approximation error at
// 1, 2, 4, 8 s in metrics.json, falling over time (each checked window below the one before).
TEST(LearningCli, ModelFreeNetworksMeetTable4AndLearningIsWhatDoesIt) {
  const std::string out = TempDir("learning");
  const Result r = Armlab("run --scenario " + Spiral() + " --set gains.prior=0" + Duration() +
                          " --no-csv --out " + out + "/cold");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Result f =
      Armlab("run --scenario " + Spiral() + " --set gains.prior=0 --set gains.learn=0" +
             Duration() + " --no-csv --no-plots --out " + out + "/frozen");
  ASSERT_EQ(f.exit_code, 0) << f.output;
  const auto cold = ReadJson(out + "/cold/metrics.json");
  const auto frozen = ReadJson(out + "/frozen/metrics.json");
  ASSERT_EQ(cold["status"], "finished");
  EXPECT_TRUE(fs::exists(out + "/cold/learning.svg"));
  ASSERT_TRUE(cold.contains("learning")) << cold.dump(1);
  const auto& at = cold["learning"]["at_s"];
  const double e1 = at["1"]["f_hat_error_nominal_Nm"].get<double>();
  const double e2 = at["2"]["f_hat_error_nominal_Nm"].get<double>();
  EXPECT_GT(e1, 0.0);
  EXPECT_LT(e2, e1);
  for (const char* k : {"f_hat_error_Nm", "M_error", "C_error", "G_error_Nm", "w_norm_G"}) {
    EXPECT_TRUE(at["1"].contains(k)) << k;
  }
  // Learning switched off: the weights stay at zero.
  EXPECT_EQ(frozen["learning"]["at_s"]["2"]["w_norm_G"].get<double>(), 0.0);
  if (kSanitized) return;
  const double e4 = at["4"]["f_hat_error_nominal_Nm"].get<double>();
  const double e8 = at["8"]["f_hat_error_nominal_Nm"].get<double>();
  std::printf("f_hat - f_nominal at 1 / 2 / 4 / 8 s: %.3g %.3g %.3g %.3g N m\n", e1, e2, e4, e8);
  // It falls over time: every checked window below the one before.
  EXPECT_LT(e4, e2);
  EXPECT_LT(e8, e4);
  EXPECT_LE(cold["rms_x"].get<double>(), 5.01e-5);
  EXPECT_LE(cold["rms_y"].get<double>(), 4.45e-5);
  EXPECT_LE(cold["rms_z"].get<double>(), 1.39e-5);
  const double ratio = SummedMse(frozen) / SummedMse(cold);
  std::printf("summed MSE frozen / learning = %.3g\n", ratio);
  EXPECT_GE(ratio, 3.0);
}

// The e-modification does not undo the learning: its leakage is driven by the inertia-weighted
// r that drives the gradient. With the unweighted |r|, the wrist's friction limit cycle at its
// slow velocity reversals (r_6 ~ 1 rad/s over 1.3-2.5 and 6.3-7.5 s) made every network leak:
// the window error at 2 / 8 s was 2.2x / 2.25x that of the same run without the
// e-modification (0.184 / 0.306 against 0.084 / 0.136 N m). Now 1.31x at 2 s (the M network's
// leakage k_M 3, which the carried passes need) and 1.04x at 8 s (0.125 against 0.120).
TEST(LearningCli, EModificationDoesNotUndoTheLearning) {
  if (kSanitized) GTEST_SKIP() << "full-length runs: Release only";
  const std::string out = TempDir("emod");
  const Result r =
      Armlab("run --scenario " + Spiral() + " --no-csv --no-plots --out " + out + "/shipped");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Result z = Armlab("run --scenario " + Spiral() +
                          " --set gains.k_M=0 --set gains.k_C=0 --set gains.k_G=0"
                          " --set gains.k_F=0 --no-csv --no-plots --out " +
                          out + "/no_emod");
  ASSERT_EQ(z.exit_code, 0) << z.output;
  const auto shipped = ReadJson(out + "/shipped/metrics.json")["learning"]["at_s"];
  const auto no_emod = ReadJson(out + "/no_emod/metrics.json")["learning"]["at_s"];
  for (const char* t : {"1", "2", "4", "8"}) {
    const double a = shipped[t]["f_hat_error_nominal_Nm"].get<double>();
    const double b = no_emod[t]["f_hat_error_nominal_Nm"].get<double>();
    std::printf("f_hat - f_nominal at %s s: %.3g N m, without the e-modification %.3g\n", t, a, b);
    EXPECT_LT(a, 1.5 * b) << "window ending at " << t << " s";
  }
  // After the cold start every checked window is at most half of the first second's (before
  // the fix the 8 s window was 0.306 against 0.706 at 1 s; 0.125 against 0.471 now).
  const double e1 = shipped["1"]["f_hat_error_nominal_Nm"].get<double>();
  for (const char* t : {"2", "4", "8"}) {
    EXPECT_LT(shipped[t]["f_hat_error_nominal_Nm"].get<double>(), e1 / 2) << t << " s";
  }
}

// A second pass keeps what the networks learned: metrics.json lists both passes, each with
// its learning block, and the second's weights start where the first's ended (non-zero).
TEST(LearningCli, SecondPassCarriesTheWeights) {
  const std::string out = TempDir("passes");
  const Result r = Armlab("run --scenario " + Spiral() + " --set duration_s=1 --passes 2" +
                          " --no-csv --no-plots --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = ReadJson(out + "/metrics.json");
  ASSERT_TRUE(m.contains("passes"));
  ASSERT_EQ(m["passes"].size(), 2u);
  const auto& l2 = m["passes"][1]["learning"];
  const auto& l1 = m["passes"][0]["learning"];
  // Weights at the end of pass 1 vs after pass 2's first second: carried, not restarted.
  EXPECT_GT(l2["at_s"]["1"]["w_norm_G"].get<double>(), 0.0);
  EXPECT_LT(l2["at_s"]["1"]["f_hat_error_nominal_Nm"].get<double>(),
            l1["at_s"]["1"]["f_hat_error_nominal_Nm"].get<double>());
}

// Many passes: the learning settles instead of drifting. With k_M 0.001, ||W_M|| grew pass by
// pass and the third pass diverged (0.064 m RMS x); every pass must now meet Table 4, every
// later pass track better in x than the first, and ||W_M|| settle (the last two passes within
// 2 %). The path-wide approximation errors are in every pass's learning block.
TEST(LearningCli, ManyPassesSettleWithinTable4) {
  if (kSanitized) GTEST_SKIP() << "full-length passes: Release only";
  const std::string out = TempDir("many_passes");
  const Result r =
      Armlab("run --scenario " + Spiral() + " --passes 10 --no-csv --no-plots --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = ReadJson(out + "/metrics.json");
  ASSERT_EQ(m["status"], "finished");
  ASSERT_EQ(m["passes"].size(), 10u);  // a diverged pass ends the run
  const auto& passes = m["passes"];
  const double x1 = passes[0]["rms_x"].get<double>();
  std::vector<double> w_M;
  for (size_t i = 0; i < passes.size(); ++i) {
    const auto& p = passes[i];
    EXPECT_LE(p["rms_x"].get<double>(), 5.01e-5) << "pass " << i + 1;
    EXPECT_LE(p["rms_y"].get<double>(), 4.45e-5) << "pass " << i + 1;
    EXPECT_LE(p["rms_z"].get<double>(), 1.39e-5) << "pass " << i + 1;
    if (i > 0) {
      EXPECT_LT(p["rms_x"].get<double>(), x1) << "pass " << i + 1;
    }
    const auto& l = p["learning"];
    ASSERT_TRUE(l.contains("path_f_hat_error_nominal_Nm")) << l.dump(1);
    w_M.push_back(l["w_norm_M"].back().get<double>());
  }
  std::printf("||W_M|| at the end of each pass:");
  for (double w : w_M) std::printf(" %.3g", w);
  std::printf("\n");
  EXPECT_LT(std::abs(w_M[9] - w_M[8]), 0.02 * w_M[9]);
}

// The Fig. 9 sweep with prior 0 is not flat: best and worst node counts differ by >= 20 % in
// summed MSE. (Its trend: falling from 3 to 8 nodes, rising to 14, whose narrower Gaussians
// learn from fewer ticks each; at a fixed width the MSE falls from 3 to 14 nodes, which
// `armlab reproduce` measures and docs/paper-reproduction.md reports.)
TEST(LearningCli, NodeSweepWithPriorZeroIsNotFlat) {
  const std::string out = TempDir("nodes");
  const Result r =
      Armlab("sweep --scenario " + Spiral() +
             " --param gains.nodes=3,5,8,11,14 --set gains.prior=0" + Duration() + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::vector<double> sums;
  for (int i = 0; i < 5; ++i) {
    char dir[32];
    std::snprintf(dir, sizeof dir, "/point_%04d", i);
    const auto m = ReadJson(out + dir + "/metrics.json");
    ASSERT_EQ(m["status"], "finished") << dir;
    sums.push_back(SummedMse(m));
  }
  if (kSanitized) return;
  const double best = *std::min_element(sums.begin(), sums.end());
  const double worst = *std::max_element(sums.begin(), sums.end());
  std::printf("nodes 3 5 8 11 14: summed MSE %.3g %.3g %.3g %.3g %.3g m^2\n", sums[0], sums[1],
              sums[2], sums[3], sums[4]);
  EXPECT_GE(worst, 1.2 * best);
}

}  // namespace
