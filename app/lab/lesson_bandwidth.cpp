// The lesson "observer bandwidth" (lessons.h RunBandwidthLesson): two frequency responses of
// rbf_ndo, the observer on and off, and where the observer stops helping.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "app/lab/freqresp.h"
#include "app/lab/lessons.h"
#include "app/lab/output_dir.h"
#include "app/lab/svg_plot.h"

namespace armlab::sim {

namespace {

// The lesson's scenario: the paper's arm, gains and model error (+50 %), the paper's friction
// kept (the disturbance the observer is for; without it the default rbf_ndo limit-cycles on a
// held pose, see docs/lessons.md), its tau_d and the 10 N step off (they are not periodic in
// the measurement's window and would only lower the coherence).
const std::vector<std::string>& LessonSets() {
  static const std::vector<std::string> sets = {"controller.name=\"rbf_ndo\"",
                                                "disturbances.joint_torque.amplitude_Nm=0",
                                                "disturbances.ee_force_step.magnitude_N=0"};
  return sets;
}

// The first frequency (log-interpolated between two lines) where `db` rises through `level`.
double Crossing(const std::vector<FreqRespLine>& lines, const std::vector<double>& db,
                double level) {
  for (size_t k = 1; k < db.size(); ++k) {
    if (db[k - 1] < level && db[k] >= level) {
      const double a = (level - db[k - 1]) / (db[k] - db[k - 1]);
      return std::pow(10.0, std::log10(lines[k - 1].f_Hz) +
                                a * (std::log10(lines[k].f_Hz) - std::log10(lines[k - 1].f_Hz)));
    }
  }
  return NAN;
}

// 20 log10(|S_on| / |S_off|) per line.
std::vector<double> RatioDb(const std::vector<FreqRespLine>& on,
                            const std::vector<FreqRespLine>& off) {
  std::vector<double> db;
  for (size_t k = 0; k < on.size() && k < off.size(); ++k)
    db.push_back(20.0 * std::log10(on[k].gain / off[k].gain));
  return db;
}

std::string F(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

}  // namespace

FreqRespSpec BandwidthLessonSpec(const std::atomic<bool>* stop) {
  FreqRespSpec spec;
  spec.joint = 2;
  spec.f_lo_Hz = 0.5;
  spec.f_hi_Hz = 100.0;
  spec.amplitude = 1.0;  // N m RMS: well above the friction's stick band, small beside gravity
  spec.periods = 16;
  spec.lines_per_decade = 40;  // a finer read-off of the crossover
  spec.linearity = false;
  spec.stop = stop;
  return spec;
}

Scenario BandwidthLessonScenario(const std::string& scenario_path, bool observer_on,
                                 const std::vector<std::string>& extra) {
  std::vector<std::string> sets = LessonSets();
  sets.push_back(observer_on ? "gains.ndo_on=1" : "gains.ndo_on=0");
  sets.insert(sets.end(), extra.begin(), extra.end());
  return LoadScenario(scenario_path, sets);
}

BandwidthCrossings ReadBandwidthCrossings(const std::vector<FreqRespLine>& on,
                                          const std::vector<FreqRespLine>& off) {
  const std::vector<double> ratio_db = RatioDb(on, off);
  BandwidthCrossings c;
  c.f_minus3db_Hz = Crossing(on, ratio_db, -3.0);
  c.f_crossover_Hz = Crossing(on, ratio_db, 0.0);
  return c;
}

BandwidthLessonResult RunBandwidthLesson(const std::string& scenario_path,
                                         const std::vector<std::string>& extra,
                                         const std::string& dir, const std::atomic<bool>* stop) {
  namespace fs = std::filesystem;
  const FreqRespSpec spec = BandwidthLessonSpec(stop);
  FreqRespResult res[2];
  const char* arm[2] = {"on", "off"};
  BandwidthLessonResult out;
  for (int i = 0; i < 2; ++i) {
    const Scenario sc = BandwidthLessonScenario(scenario_path, i == 0, extra);
    if (i == 0) {
      for (const auto& [k, v] : sc.controller.gains) {
        if (k == "ndo_c") out.ndo_c = v;
      }
      if (!std::isfinite(out.ndo_c)) out.ndo_c = 150.0;  // the default gain set's c
    }
    res[i] = MeasureFrequencyResponse(sc, spec);
    WriteFreqRespOutputs(res[i], spec, dir + "/" + arm[i],
                         std::string("Observer ") + arm[i] + ": rbf_ndo, joint 2, held pose");
  }
  const auto& on = res[0].lines;
  const auto& off = res[1].lines;
  const std::vector<double> ratio_db = RatioDb(on, off);
  const BandwidthCrossings crossings = ReadBandwidthCrossings(on, off);
  out.f_minus3db_Hz = crossings.f_minus3db_Hz;
  out.f_crossover_Hz = crossings.f_crossover_Hz;
  // The table: a few lines across the band, and the two frequencies read off.
  std::ostringstream md, csv;
  md << "| f (Hz) | abs(S) on (rad/(N m)) | abs(S) off (rad/(N m)) | on / off (dB) | coherence on "
        "| coherence off |\n|---|---|---|---|---|---|\n";
  csv << "f_Hz,gain_on_rad_per_Nm,gain_off_rad_per_Nm,on_over_off_db,coherence_on,coherence_off\n";
  const double shown[] = {0.5, 1, 2, 5, 10, 15, 20, 25, 30, 40, 50, 70, 100};
  std::vector<char> in_table(ratio_db.size(), 0);
  for (double f : shown) {  // the line nearest each shown frequency (in log f)
    size_t best = 0;
    for (size_t k = 1; k < ratio_db.size(); ++k) {
      if (std::abs(std::log(on[k].f_Hz / f)) < std::abs(std::log(on[best].f_Hz / f))) best = k;
    }
    if (!ratio_db.empty()) in_table[best] = 1;
  }
  for (size_t k = 0; k < ratio_db.size(); ++k) {
    char line[200];
    std::snprintf(line, sizeof line, "%.10g,%.10g,%.10g,%.6g,%.6g,%.6g\n", on[k].f_Hz, on[k].gain,
                  off[k].gain, ratio_db[k], on[k].coherence, off[k].coherence);
    csv << line;
    if (in_table[k]) {
      md << "| " << F("%.4g", on[k].f_Hz) << " | " << F("%.3g", on[k].gain) << " | "
         << F("%.3g", off[k].gain) << " | " << F("%+.1f", ratio_db[k]) << " | "
         << F("%.2f", on[k].coherence) << " | " << F("%.2f", off[k].coherence) << " |\n";
    }
  }
  auto hz = [](double f) { return std::isfinite(f) ? F("%.3g Hz", f) : std::string("none"); };
  md << "| **-3 dB (observer bandwidth)** | | | " << hz(out.f_minus3db_Hz) << " | | |\n"
     << "| **0 dB (crossover: above it the observer amplifies)** | | | " << hz(out.f_crossover_Hz)
     << " | | |\n"
     << "| observer corner c / 2 pi (c = " << F("%.4g", out.ndo_c) << " rad/s) | | | "
     << F("%.3g Hz", out.ndo_c / (2.0 * 3.141592653589793)) << " | | |\n";
  out.table = md.str();
  fs::create_directories(dir);
  WriteTextFile(dir + "/table.md", out.table);
  WriteTextFile(dir + "/table.csv", csv.str());
  // The overlay: both gains, and their ratio with the -3 dB and 0 dB levels.
  PlotPanel g, r;
  g.title = "|S| = |e_2 / d_2|, rbf_ndo on a held pose (paper friction, +50 % model error)";
  g.x_label = r.x_label = "frequency: log10(f / 1 Hz) (0 = 1 Hz, 1 = 10 Hz, 2 = 100 Hz)";
  g.y_label = "gain (dB re 1 rad/(N m))";
  r.title = "observer on / off (dB): below 0 the observer rejects, above it amplifies";
  r.y_label = "dB";
  PlotSeries son{"observer on", {}, {}, false}, soff{"observer off", {}, {}, true};
  PlotSeries sr{"on / off", {}, {}, false}, s3{"-3 dB", {}, {}, true}, s0{"0 dB", {}, {}, true};
  for (size_t k = 0; k < ratio_db.size(); ++k) {
    const double x = std::log10(on[k].f_Hz);
    son.x.push_back(x);
    son.y.push_back(20.0 * std::log10(on[k].gain));
    soff.x.push_back(x);
    soff.y.push_back(20.0 * std::log10(off[k].gain));
    sr.x.push_back(x);
    sr.y.push_back(ratio_db[k]);
  }
  if (!sr.x.empty()) {
    s3.x = s0.x = {sr.x.front(), sr.x.back()};
    s3.y = {-3.0, -3.0};
    s0.y = {0.0, 0.0};
  }
  g.series = {son, soff};
  r.series = {sr, s3, s0};
  WriteSvg(dir + "/bode_overlay.svg", std::string(kBandwidthLessonTitle), {g, r});
  std::ostringstream readme;
  readme << "# " << kBandwidthLessonTitle << "\n\n"
         << "rbf_ndo on the paper's arm (friction 2 sign(qd) + 0.8 qd, nominal model +50 %), "
            "joint 2 held at q_d(0) of the spiral; a multisine of "
         << F("%.3g", res[0].amplitude) << " N m RMS (" << on.size()
         << " lines, 0.5-100 Hz, window " << F("%.3g", res[0].period_s) << " s, "
         << res[0].settle_periods << " periods to settle, " << res[0].periods
         << " averaged) injected at joint 2; |S| = |e_2 / d_2| by H1.\n\n"
         << "- on: the observer (c = " << F("%.4g", out.ndo_c) << " rad/s); off: ndo_on = 0.\n"
         << "- observer bandwidth (on / off rises through -3 dB): " << hz(out.f_minus3db_Hz)
         << "; crossover (0 dB): " << hz(out.f_crossover_Hz)
         << "; c / 2 pi = " << F("%.3g Hz", out.ndo_c / (2.0 * 3.141592653589793)) << ".\n"
         << "- CPU: " << F("%.3g", res[0].cpu_s + res[1].cpu_s) << " s for both.\n\n"
         << out.table
         << "\nFiles: on/, off/ (freqresp.csv, bode.svg, freqresp.json), bode_overlay.svg, "
            "table.csv.\n";
  WriteTextFile(dir + "/README.md", readme.str());
  return out;
}

}  // namespace armlab::sim
