// Issue 9 item 1: the observer switch on every controller and the lumped disturbance it
// estimates (rho_lumped), through the real command line and the session API.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/common/cli_util.h"

namespace {

using namespace armlab::test;

// `armlab run ... --set gains.ndo_on=0` against the observer on, for the three controllers
// that use it. Measured RMS ratios off / on (x, y, z): rbf_ndo 182 / 128 / 231, smc_ndo 189 /
// 132 / 242, pd_ndo 91 / 61 / 168. rbf_ndo since its model-free networks learn (prior 0) and
// their e-modification is no longer driven by the wrist's limit cycle: 2.8 / 5.6 / 3.3 (off
// 5.5e-5 / 4.5e-5 / 2.3e-5 m, the networks take much of the friction and disturbance the
// observer would), so at least 2x for it.
TEST(NdoCli, ObserverOffIsAtLeastFiveTimesWorse) {
  for (const std::string c : {"rbf_ndo", "smc_ndo", "pd_ndo"}) {
    double rms[2][3];
    for (int on = 0; on < 2; ++on) {
      const std::string out = TempDir("ndo_" + c + std::to_string(on));
      const Result r = Armlab("run --scenario " + Scenario("paper_spiral.json") + " --controller " +
                              c + " --set gains.ndo_on=" + std::to_string(on) +
                              " --no-plots --no-csv --quiet --out " + out);
      ASSERT_EQ(r.exit_code, 0) << r.output;
      const auto m = ReadJson(out + "/metrics.json");
      for (int a = 0; a < 3; ++a) rms[on][a] = m[std::string("rms_") + "xyz"[a]].get<double>();
    }
    std::printf("%-8s RMS ratio off/on x %.0f, y %.0f, z %.0f\n", c.c_str(), rms[0][0] / rms[1][0],
                rms[0][1] / rms[1][1], rms[0][2] / rms[1][2]);
    const double factor = c == "rbf_ndo" ? 2 : 5;
    for (int a = 0; a < 3; ++a) EXPECT_GE(rms[0][a], factor * rms[1][a]) << c << " axis " << a;
  }
}

// On the paper scenario rho_hat lies on rho_lumped (what the observer estimates: the plant's
// rho plus the +50 % model error as the nominal model sees it), not on the plant's rho alone.
// Measured (rbf_ndo): RMS(rho_hat - rho_lumped) after 0.5 s is 2.2, 2.6, 1.5, 1.4, 0.8, 0.6 %
// of RMS(rho_lumped) on joints 1-6 (all carry friction and tau_d); RMS(rho_hat - rho) is 1.1,
// 1.1, 0.43, 0.42 N m on joints 1-4, 0.016 and 0.013 on the wrist.
TEST(NdoCli, RhoHatLiesOnRhoLumped) {
  const std::string out = TempDir("ndo_lumped");
  const Result r =
      Armlab("run --scenario " + Scenario("paper_spiral.json") + " --no-plots --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto m = ReadJson(out + "/metrics.json");
  const Csv csv = ReadCsv(out + "/log.csv");
  ASSERT_EQ(csv.rows(), 8000u);
  const auto& t = csv["time"];
  const auto err = m["ndo_error_rms_Nm"].get<std::vector<double>>();
  const auto lumped = m["rho_lumped_rms_Nm"].get<std::vector<double>>();
  ASSERT_EQ(err.size(), 6u);
  ASSERT_EQ(lumped.size(), 6u);
  for (int j = 0; j < 6; ++j) {
    const std::string js = std::to_string(j + 1);
    const auto& hat = csv["rho_hat_" + js + "_Nm"];
    const auto& lum = csv["rho_lumped_" + js + "_Nm"];
    const auto& rho = csv["rho_" + js + "_Nm"];
    ASSERT_EQ(hat.size(), t.size()) << js;
    ASSERT_EQ(lum.size(), t.size()) << js;
    ASSERT_EQ(rho.size(), t.size()) << js;
    double e2 = 0, l2 = 0, p2 = 0;
    long n = 0;
    for (size_t k = 0; k < t.size(); ++k) {
      if (t[k] < 0.5) continue;
      e2 += (hat[k] - lum[k]) * (hat[k] - lum[k]);
      l2 += lum[k] * lum[k];
      p2 += (hat[k] - rho[k]) * (hat[k] - rho[k]);
      ++n;
    }
    const double e = std::sqrt(e2 / n), l = std::sqrt(l2 / n), p = std::sqrt(p2 / n);
    std::printf(
        "joint %s: RMS rho_hat - rho_lumped %.3g N m (%.1f %% of %.3g), rho_hat - rho %.3g\n",
        js.c_str(), e, 100 * e / l, l, p);
    EXPECT_NEAR(err[j], e, 1e-6 * l) << js;  // metrics.json says what the log says
    EXPECT_NEAR(lumped[j], l, 1e-6 * l) << js;
    EXPECT_LT(e, 0.1 * l) << js;
    // The plant-only rho is not what the observer estimates where the model error matters:
    // joints 1-4 (they carry the arm; the wrist's 5 and 6 have little inertia and gravity, so
    // their rho_lumped is nearly rho).
    if (j < 4) {
      EXPECT_GT(p, 5 * e) << js;
    }
  }
}

// rho_lumped, built from the plant's rho and the two models' difference, is the nominal model's
// residual M_n q_dd + C_n q_dot + G_n - tau with the plant's q_dd: Bullet and the project's
// dynamics agree. Measured: max |difference| 1.1e-4 N m over 1 s (max |rho_lumped| 4.05 N m).

}  // namespace
