// `armlab freqresp` (app/lab/freqresp.h) through the real command line: ctc on the exact
// model, friction off, a held pose, against the closed loop the test derives itself from the
// ctc law and `armlab info`'s M; the CSV's columns; bad input.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <cstdio>
#include <sstream>
#include <string>

#include "tests/common/cli_util.h"

namespace {

using namespace armlab::test;

const char* kQuiet =
    " --set disturbances.friction.coulomb_Nm=0 --set disturbances.friction.viscous_Nms=0"
    " --set disturbances.joint_torque.amplitude_Nm=0"
    " --set disturbances.ee_force_step.magnitude_N=0";

// M(0) as `armlab info` prints it.
Eigen::MatrixXd InfoMassMatrix() {
  const Result r = Armlab("info --urdf " + Asset("r7f_arm.urdf"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::stringstream ss(r.output);
  std::string line;
  while (std::getline(ss, line) && line.rfind("M(0)", 0) != 0) {
  }
  Eigen::MatrixXd M(6, 6);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) ss >> M(i, j);
  EXPECT_TRUE(ss) << r.output;
  return M;
}

// The ctc law tau = M (qdd_d + (L + kv) e_dot + kv L e) + C qd + G on M qdd + C qd + G = tau + d,
// q_d constant: e_ddot = -(L + kv) e_dot - kv L e - w, w = [M^-1 d]. The law and d are held over
// each control period T, e sampled at the period's start: the exact discretisation of the
// double integrator, x = (e, e_dot), x+ = A x + B w; H(z) = C (zI - A)^-1 B.
std::complex<double> Sampled(double f, double L, double kv, double minv, double T) {
  const double kd = L + kv, kp = kv * L;
  Eigen::Matrix2cd A;
  A << 1 - T * T / 2 * kp, T - T * T / 2 * kd, -T * kp, 1 - T * kd;
  Eigen::Vector2cd B(-T * T / 2, -T);
  const std::complex<double> z = std::exp(std::complex<double>(0, 2 * M_PI * f * T));
  const Eigen::Vector2cd x = (z * Eigen::Matrix2cd::Identity() - A).inverse() * B;
  return minv * x[0];
}
std::complex<double> Continuous(double f, double L, double kv, double minv) {
  const std::complex<double> s(0, 2 * M_PI * f);
  return -minv / (s * s + (L + kv) * s + kv * L);
}

TEST(FreqrespCli, CtcHeldPoseMatchesTheClosedLoopWithin1dB) {
  const Eigen::MatrixXd M = InfoMassMatrix();
  const double minv22 = M.inverse()(1, 1);
  const double lambda = 80, kv = 150;  // not the defaults: the theory follows the gains
  const std::string out = TempDir("freqresp_ctc");
  const Result r =
      Armlab("freqresp --scenario " + Scenario("paper_spiral.json") + " --controller ctc" + kQuiet +
             " --set gains.lambda=80 --set gains.kv=150" +
             " --joint 2 --band 0.5:100 --hold-q 0,0,0,0,0,0 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::string header;
  std::getline(std::stringstream(Read(out + "/freqresp.csv")), header);
  EXPECT_EQ(header, "f_Hz,gain_rad_per_Nm,phase_deg,coherence");
  const Csv csv = ReadCsv(out + "/freqresp.csv");
  ASSERT_GT(csv.rows(), 30u);
  EXPECT_DOUBLE_EQ(csv["f_Hz"].front(), 0.5);
  EXPECT_DOUBLE_EQ(csv["f_Hz"].back(), 100.0);
  size_t coherent = 0;
  double worst_sampled = 0, continuous_at_low = NAN, continuous_at_100 = 0;
  for (size_t i = 0; i < csv.rows(); ++i) {
    const double f = csv["f_Hz"][i], g = csv["gain_rad_per_Nm"][i];
    const double ph = csv["phase_deg"][i], coh = csv["coherence"][i];
    if (coh <= 0.9) continue;
    ++coherent;
    const auto hs = Sampled(f, lambda, kv, minv22, 0.001);
    const auto hc = Continuous(f, lambda, kv, minv22);
    const double db_s = 20 * std::log10(g / std::abs(hs));
    const double db_c = 20 * std::log10(g / std::abs(hc));
    EXPECT_LT(std::abs(db_s), 1.0) << f << " Hz";
    worst_sampled = std::max(worst_sampled, std::abs(db_s));
    if (i == 0) continuous_at_low = db_c;
    if (f == 100) continuous_at_100 = db_c;
    // The phase, modulo 360.
    const double dph = std::remainder(ph - std::arg(hs) * 180 / M_PI, 360.0);
    EXPECT_LT(std::abs(dph), 1.0) << f << " Hz";
  }
  EXPECT_EQ(coherent, csv.rows());  // a linear, noise-free loop: every line coherent
  EXPECT_LT(worst_sampled, 0.05);   // measured: ~0.001 dB
  // The continuous formula holds at low frequency and departs towards the Nyquist rate (the
  // sample-and-hold's delay): at 100 Hz the measured gain is above it.
  EXPECT_LT(std::abs(continuous_at_low), 0.05);
  EXPECT_GT(continuous_at_100, 0.5);
  const auto j = ReadJson(out + "/freqresp.json");
  EXPECT_DOUBLE_EQ(j["gains"]["lambda"].get<double>(), lambda);
  EXPECT_DOUBLE_EQ(j["gains"]["kv"].get<double>(), kv);
  EXPECT_NEAR(j["minv_jj"].get<double>(), minv22, 1e-5 * minv22);  // info prints 7 digits
  EXPECT_GT(j["amplitude_rms"].get<double>(), 0.0);
  EXPECT_LT(j["linearity"]["max_gain_difference_db"].get<double>(), 0.05);
  EXPECT_NE(Read(out + "/bode.svg").find("<polyline"), std::string::npos);
}

// A tip force along x: the Cartesian view, gain in m/N.
TEST(FreqrespCli, TipForceInputWritesMetresPerNewton) {
  const std::string out = TempDir("freqresp_ee");
  const Result r =
      Armlab("freqresp --scenario " + Scenario("paper_spiral.json") + " --controller ctc" + kQuiet +
             " --input ee_force --axis x --band 1:50 --periods 3 --no-linearity"
             " --out " +
             out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Csv csv = ReadCsv(out + "/freqresp.csv");
  ASSERT_GT(csv.rows(), 10u);
  ASSERT_EQ(csv.names.size(), 4u);
  EXPECT_EQ(csv.names[1], "gain_m_per_N");
  for (size_t i = 0; i < csv.rows(); ++i) {
    EXPECT_GT(csv["coherence"][i], 0.99) << csv["f_Hz"][i];
    EXPECT_GT(csv["gain_m_per_N"][i], 0.0);
  }
  // ctc's loop rolls off above its poles (100 and 200 rad/s at the default gains).
  EXPECT_GT(csv["gain_m_per_N"].front(), 3 * csv["gain_m_per_N"].back());
}

TEST(FreqrespCli, BadBandJointOrPoseExitsTwo) {
  const std::string out = TempDir("freqresp_bad");
  const std::string base = "freqresp --scenario " + Scenario("paper_spiral.json") + " --out " + out;
  for (const char* args : {" --band 0:100", " --band 10:600", " --band 10", " --band 5:1",
                           " --joint 7", " --hold-q 0,0,0", " --hold-q 0,a,0,0,0,0"}) {
    const Result r = Armlab(base + args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.output;
  }
  const Result r = Armlab(base + " --band 10:600");
  EXPECT_NE(r.output.find("half the control rate"), std::string::npos) << r.output;
}

}  // namespace

namespace {

// The first frequency where 20 log10(on / off) rises through `level`, log-interpolated.
double Crossing(const Csv& on, const Csv& off, double level) {
  const auto& f = on["f_Hz"];
  double prev = NAN;
  for (size_t k = 0; k < on.rows(); ++k) {
    const double db = 20 * std::log10(on["gain_rad_per_Nm"][k] / off["gain_rad_per_Nm"][k]);
    if (k > 0 && prev < level && db >= level) {
      const double a = (level - prev) / (db - prev);
      return std::pow(10, std::log10(f[k - 1]) + a * (std::log10(f[k]) - std::log10(f[k - 1])));
    }
    prev = db;
  }
  return NAN;
}

// `armlab lesson bandwidth`: both responses, and the table states the crossover the two CSVs
// give; the observer rejects at low frequency.
TEST(FreqrespCli, BandwidthLessonStatesTheCrossoverOfItsTwoResponses) {
  const std::string out = TempDir("lesson_bandwidth");
  const Result r = armlab::test::Armlab("lesson bandwidth --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const Csv on = ReadCsv(out + "/on/freqresp.csv"), off = ReadCsv(out + "/off/freqresp.csv");
  ASSERT_GT(on.rows(), 50u);
  ASSERT_EQ(on.rows(), off.rows());
  const double f0 = Crossing(on, off, 0.0), f3 = Crossing(on, off, -3.0);
  ASSERT_TRUE(std::isfinite(f0)) << r.output;
  ASSERT_TRUE(std::isfinite(f3)) << r.output;
  const std::string table = Read(out + "/table.md");
  char want[64];
  std::snprintf(want, sizeof want, "| %.3g Hz |", f0);
  EXPECT_NE(table.find(want), std::string::npos) << want << "\n" << table;
  std::snprintf(want, sizeof want, "| %.3g Hz |", f3);
  EXPECT_NE(table.find(want), std::string::npos) << want << "\n" << table;
  // Below 5 Hz the observer takes the injected torque away: abs(S) at least 3x (10 dB) lower
  // (measured 15 - 30 dB; near 0.5 Hz "on" is at its noise floor, coherence ~0.03).
  for (size_t k = 0; k < on.rows() && on["f_Hz"][k] <= 5; ++k)
    EXPECT_LT(on["gain_rad_per_Nm"][k], off["gain_rad_per_Nm"][k] / 3.0) << on["f_Hz"][k];
  EXPECT_NE(Read(out + "/bode_overlay.svg").find("<polyline"), std::string::npos);
  EXPECT_NE(Read(out + "/README.md").find("crossover (0 dB)"), std::string::npos);
}

}  // namespace
