// Response metrics per disturbance event (app/lab/events.h) through the real command line:
// metrics.json's `events` of the paper scenario against the same figures the test computes
// from log.csv, `expect` on events, `armlab tune --objective events.NAME`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tests/common/cli_util.h"

namespace {

using namespace armlab::test;

// What events.h defines, recomputed from log.csv's rows: the first tick whose tip force
// differs from the tick before, its baseline (mean tip error over the `baseline` rows before),
// the deviation || e_p - baseline || over `window` rows, band, settling, IAE, ITAE, torques.
struct Expected {
  double t = NAN, peak = 0, t_peak = 0, band = 0, settling = NAN, iae = 0, itae = 0;
  double peak_torque = 0, torque_rms = 0;
  bool settled = false;
};

Expected FromLog(const Csv& csv, double band_fraction, double band_floor, size_t window,
                 size_t baseline, double dt) {
  Expected x;
  const auto &fx = csv["f_ext_x_N"], &fy = csv["f_ext_y_N"], &fz = csv["f_ext_z_N"];
  const auto &ex = csv["e_x_m"], &ey = csv["e_y_m"], &ez = csv["e_z_m"];
  size_t k0 = 0;
  for (size_t k = 1; k < csv.rows(); ++k) {
    if (std::hypot(fx[k] - fx[k - 1], fy[k] - fy[k - 1], fz[k] - fz[k - 1]) > 1e-9) {
      k0 = k;
      break;
    }
  }
  if (k0 == 0) return x;
  x.t = csv["time"][k0];
  double bx = 0, by = 0, bz = 0;
  for (size_t k = k0 - baseline; k < k0; ++k) bx += ex[k], by += ey[k], bz += ez[k];
  bx /= baseline, by /= baseline, bz /= baseline;
  const size_t n = std::min(window, csv.rows() - k0);
  std::vector<double> dev(n);
  size_t k_peak = 0;
  for (size_t i = 0; i < n; ++i) {
    const size_t k = k0 + i;
    dev[i] = std::hypot(ex[k] - bx, ey[k] - by, ez[k] - bz);
    if (dev[i] > dev[k_peak]) k_peak = i;
  }
  x.peak = dev[k_peak];
  x.t_peak = k_peak * dt;
  x.band = std::max(band_fraction * x.peak, band_floor);
  size_t settle = 0;
  for (size_t i = 0; i < n; ++i) {
    if (dev[i] > x.band) settle = i + 1;
  }
  x.settled = settle < n;
  if (x.settled) x.settling = settle * dt;
  const size_t rec = x.settled ? std::max(settle, k_peak + 1) : n;
  for (size_t i = 0; i < rec; ++i) {
    x.iae += dev[i] * dt;
    x.itae += i * dt * dev[i] * dt;
  }
  double sq = 0;
  int joints = 0;
  while (csv.Column("tau_" + std::to_string(joints + 1) + "_Nm") >= 0) ++joints;
  for (size_t i = 0; i < n; ++i) {
    for (int j = 1; j <= joints; ++j) {
      const double tau = csv["tau_" + std::to_string(j) + "_Nm"][k0 + i];
      x.peak_torque = std::max(x.peak_torque, std::abs(tau));
      sq += tau * tau;
    }
  }
  x.torque_rms = std::sqrt(sq / (static_cast<double>(n) * joints));
  return x;
}

// log.csv has 10 significant digits: the figures agree to that, not to the last bit.
void ExpectClose(const nlohmann::json& ev, const char* key, double want) {
  ASSERT_TRUE(ev.contains(key)) << key;
  const double got = ev[key].get<double>();
  EXPECT_NEAR(got, want, 1e-6 * std::abs(want) + 1e-15) << key;
}

void CheckForceStep(const std::string& out, double band_floor) {
  const auto m = ReadJson(out + "/metrics.json");
  ASSERT_TRUE(m.contains("events")) << m.dump();
  ASSERT_EQ(m["events"].size(), 1u) << m["events"].dump();
  const auto& ev = m["events"][0];
  const Csv csv = ReadCsv(out + "/log.csv");
  ASSERT_EQ(csv.rows(), 8000u);
  const Expected x = FromLog(csv, 0.02, band_floor, 1000, 10, 0.001);
  EXPECT_EQ(ev["kind"], "force_step_on");
  EXPECT_NEAR(ev["t_s"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(x.t, 2.0, 1e-12);
  // The 10 N along gravity: the force change is that vector.
  const auto& df = ev["force_change_N"];
  EXPECT_NEAR(std::hypot(df[0].get<double>(), df[1].get<double>(), df[2].get<double>()), 10.0,
              1e-9);
  ExpectClose(ev, "peak_deviation_m", x.peak);
  EXPECT_NEAR(ev["time_to_peak_s"].get<double>(), x.t_peak, 1e-12);
  ExpectClose(ev, "band_m", x.band);
  EXPECT_EQ(ev["settled"].get<bool>(), x.settled);
  if (x.settled) {
    EXPECT_NEAR(ev["settling_time_s"].get<double>(), x.settling, 1e-12);
  } else {
    EXPECT_TRUE(ev["settling_time_s"].is_null());
  }
  ExpectClose(ev, "iae_m_s", x.iae);
  ExpectClose(ev, "itae_m_s2", x.itae);
  ExpectClose(ev, "peak_torque_Nm", x.peak_torque);
  ExpectClose(ev, "torque_rms_Nm", x.torque_rms);
  EXPECT_NEAR(ev["observed_s"].get<double>(), 1.0, 1e-12);
}

// The default band (2 % of the peak or 0.1 mm): the step's ~33 um peak never leaves it.
TEST(EventsCli, PaperForceStepEventMatchesLogCsvDefaultBand) {
  const std::string out = TempDir("events_paper");
  const Result r = Armlab("run --scenario " + Scenario("paper_spiral.json") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  CheckForceStep(out, 1e-4);
  const auto ev = ReadJson(out + "/metrics.json")["events"][0];
  EXPECT_GT(ev["peak_deviation_m"].get<double>(), 1e-6);
  EXPECT_LT(ev["peak_deviation_m"].get<double>(), 1e-4);
  EXPECT_EQ(ev["settling_time_s"].get<double>(), 0.0);
}

// A band of 8 um (the scenario's events.band_floor_m): the step leaves it, recovers into it.
TEST(EventsCli, PaperForceStepEventMatchesLogCsvNarrowBand) {
  const std::string out = TempDir("events_paper_narrow");
  const Result r = Armlab("run --scenario " + Scenario("paper_spiral.json") +
                          " --set events.band_floor_m=8e-6 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  CheckForceStep(out, 8e-6);
  const auto ev = ReadJson(out + "/metrics.json")["events"][0];
  ASSERT_TRUE(ev["settled"].get<bool>());
  EXPECT_GT(ev["settling_time_s"].get<double>(), ev["time_to_peak_s"].get<double>());
  EXPECT_GT(ev["itae_m_s2"].get<double>(), 0.0);
}

// expect accepts events.NAME_max / _min, checked on every event; an unknown one is exit 2.
TEST(EventsCli, ExpectOnEventFigures) {
  const std::string dir = TempDir("events_expect");
  auto scenario = [&](const std::string& name, const std::string& expect) {
    return Write(dir, name,
                 R"({"urdf": ")" + Asset("r7f_arm.urdf") +
                     R"(", "duration_s": 3.0, "model_uncertainty": 0.5,
  "disturbances": {"ee_force_step": {"magnitude_N": 10.0, "start_s": 1.0}},
  "events": {"band_floor_m": 8e-6, "window_s": 1.5},
  "expect": )" + expect +
                     "}");
  };
  const Result ok = Armlab("run --no-csv --no-plots --scenario " +
                           scenario("ok.json", R"({"events.settling_time_s_max": 1.5,
                             "events.peak_deviation_m_min": 1e-6})") +
                           " --out " + dir + "/ok");
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("all 2 expectations hold"), std::string::npos) << ok.output;
  const Result bad = Armlab("run --no-csv --no-plots --scenario " +
                            scenario("bad.json", R"({"events.peak_deviation_m_max": 1e-7})") +
                            " --out " + dir + "/bad");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("events.peak_deviation_m = "), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("force_step_on at t = 1 s"), std::string::npos) << bad.output;
  const Result unknown = Armlab("run --no-csv --no-plots --scenario " +
                                scenario("unknown.json", R"({"events.overshoot_max": 1})") +
                                " --out " + dir + "/unknown");
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("expect.events.overshoot_max"), std::string::npos)
      << unknown.output;
  EXPECT_NE(unknown.output.find("events.settling_time_s"), std::string::npos) << unknown.output;
}

// armlab tune --objective events.iae_m_s: the objective is the worst event's IAE, the one
// `armlab run` of the tuned gains reports.
TEST(EventsCli, TuneMinimisesAnEventFigure) {
  const std::string dir = TempDir("events_tune");
  const std::string sc = Write(dir, "step.json",
                               R"({"urdf": ")" + Asset("r7f_arm.urdf") +
                                   R"(", "duration_s": 1.5, "model_uncertainty": 0.5,
  "disturbances": {"ee_force_step": {"magnitude_N": 10.0, "start_s": 0.5}},
  "events": {"band_floor_m": 8e-6}})");
  const Result r =
      Armlab("tune --scenario " + sc + " --params kv --budget 3 --objective events.iae_m_s --out " +
             dir + "/tune");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("J = events.iae_m_s of the worst disturbance event"), std::string::npos)
      << r.output;
  const auto g = ReadJson(dir + "/tune/gains.json");
  const double j = g["tuned"]["objective"].get<double>();
  const double kv = g["gains"]["kv"].get<double>();
  char kv_text[40];
  std::snprintf(kv_text, sizeof kv_text, "%.17g", kv);
  const Result run = Armlab("run --no-csv --no-plots --scenario " + sc +
                            " --set gains.kv=" + kv_text + " --out " + dir + "/check");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const auto ev = ReadJson(dir + "/check/metrics.json")["events"];
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_NEAR(ev[0]["iae_m_s"].get<double>(), j, 1e-6 * j);
  EXPECT_LE(j, g["tuned"]["default_objective"].get<double>());
  const Result bad = Armlab("tune --scenario " + sc + " --params kv --objective events.bogus " +
                            "--out " + dir + "/bad");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--objective 'events.bogus'"), std::string::npos) << bad.output;
}

}  // namespace
