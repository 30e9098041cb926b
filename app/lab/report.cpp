#include "app/lab/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/lab/log_sink.h"
#include "app/lab/output_dir.h"

namespace armlab::sim {

std::string Fmt(double v) {
  if (std::isnan(v)) return "n/a";  // a figure that was not measured, never "nan"
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string CsvNumber(double v) {
  if (!std::isfinite(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::vector<double> LoggedTimes(const Session& s) { return ChannelSeries(s, {"t"}); }

std::vector<double> ChannelSeries(const Session& s, const ChannelRef& channel) {
  const int c = FindChannel(s.layout().channels, channel);
  std::vector<double> out;
  if (c < 0) return out;
  out.reserve(s.log().rows());
  for (size_t i = 0; i < s.log().rows(); ++i) out.push_back(s.log().Row(i)[c]);
  return out;
}

namespace {

// Where the plots read their series: the session's log table (`t`: its times), or the
// decimated copy of a streamed log (`history`, each column with its own times).
struct PlotSource {
  const Session& s;
  std::vector<double> t;
  const PlotHistory* history = nullptr;
};

PlotSeries Series(const PlotSource& src, const ChannelRef& channel, const std::string& label,
                  bool dashed = false, double scale = 1.0) {
  PlotSeries p;
  p.label = label;
  std::vector<double> y, tx;
  if (src.history) {
    src.history->Series(FindChannel(src.s.layout().channels, channel), &tx, &y);
  } else {
    y = ChannelSeries(src.s, channel);
  }
  for (double& v : y) v *= scale;
  // Only the points the plot draws (a whole 1 kHz column copied per series, and the panels
  // copied again, was most of the plots' cost: page faults of ~17 MB of short-lived vectors).
  DecimateForPlot(src.history ? tx : src.t, y, p.x, p.y);
  p.dashed = dashed;
  return p;
}

// metrics.json, with the run's status when it has one.
std::string WriteMetricsJsonFile(const Session& s, const std::string& dir,
                                 const std::string& status, const std::string& message,
                                 const std::string& log_json = "") {
  std::string text = MetricsJson(s);
  if (!status.empty()) {
    auto j = nlohmann::ordered_json::parse(text);
    j["status"] = status;
    if (!message.empty()) j["message"] = message;
    text = j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
  }
  if (!log_json.empty()) {
    // The "log" block appended as text, as dump(2) would place it: a long run's metrics.json
    // (an hour: 1.2 MB of learning windows) is not parsed again for it.
    std::string block = nlohmann::ordered_json::parse(log_json).dump(2);
    for (size_t i = 0; (i = block.find('\n', i)) != std::string::npos; i += 3) {
      block.insert(i + 1, "  ");
    }
    const size_t end = text.rfind('}') - 1;  // the newline before the last brace
    const std::string tail = text.substr(end);
    text.resize(end);
    text += ",\n  \"log\": ";
    text += block;
    text += tail;
  }
  WriteTextFile(dir + "/metrics.json", text);
  return dir + "/metrics.json";
}

// tracking.svg: the tip per axis and the joints, desired and actual.
std::string WriteTrackingPlot(const PlotSource& src, const std::string& dir,
                              const std::string& title) {
  const int n = src.s.dof();
  const char* axes[3] = {"x", "y", "z"};
  std::vector<PlotPanel> panels;
  for (int a = 0; a < 3; ++a) {
    PlotPanel p;
    p.title = std::string("Tip ") + axes[a] + ": desired and actual";
    p.x_label = "time (s)";
    p.y_label = std::string(axes[a]) + " (m)";
    p.series.push_back(Series(src, {"p_d", a}, "desired", true));
    p.series.push_back(Series(src, {"p", a}, "actual"));
    panels.push_back(std::move(p));
  }
  PlotPanel pj;
  pj.title = "Joints: desired (dashed) and actual";
  pj.x_label = "time (s)";
  pj.y_label = "q (rad)";
  for (int j = 1; j <= n; ++j) {
    pj.series.push_back(Series(src, {"q", j - 1}, "q" + std::to_string(j)));
  }
  panels.push_back(std::move(pj));
  WriteSvg(dir + "/tracking.svg", "Tracking: " + title, panels);
  return dir + "/tracking.svg";
}

// errors.svg: the Cartesian and the joint errors.
std::string WriteErrorsPlot(const PlotSource& src, const std::string& dir,
                            const std::string& title) {
  const int n = src.s.dof();
  const char* axes[3] = {"x", "y", "z"};
  PlotPanel pc;
  pc.title = "Cartesian tip error e = p_d - p";
  pc.x_label = "time (s)";
  pc.y_label = "error (mm)";
  for (int a = 0; a < 3; ++a) {
    pc.series.push_back(Series(src, {"e_p", a}, std::string("e_") + axes[a], false, 1e3));
  }
  PlotPanel pj;
  pj.title = "Joint error e = q_d - q";
  pj.x_label = "time (s)";
  pj.y_label = "error (mrad)";
  for (int j = 1; j <= n; ++j) {
    pj.series.push_back(Series(src, {"e", j - 1}, "e" + std::to_string(j), false, 1e3));
  }
  WriteSvg(dir + "/errors.svg", "Errors: " + title, {pc, pj});
  return dir + "/errors.svg";
}

// torques.svg: the joint torque commands.
std::string WriteTorquesPlot(const PlotSource& src, const std::string& dir,
                             const std::string& title) {
  const int n = src.s.dof();
  PlotPanel p;
  p.title = "Joint torque commands";
  p.x_label = "time (s)";
  p.y_label = "tau (N m)";
  for (int j = 1; j <= n; ++j) {
    p.series.push_back(Series(src, {"tau", j - 1}, "tau" + std::to_string(j)));
  }
  WriteSvg(dir + "/torques.svg", "Torques: " + title, {p});
  return dir + "/torques.svg";
}

// disturbance.svg: per joint the NDO estimate against the disturbance it estimates.
std::string WriteDisturbancePlot(const PlotSource& src, const std::string& dir,
                                 const std::string& title) {
  const int n = src.s.dof();
  std::vector<PlotPanel> panels;
  for (int j = 1; j <= n; ++j) {
    PlotPanel p;
    const std::string js = std::to_string(j);
    p.title = "Joint " + js +
              ": NDO estimate rho_hat on the lumped disturbance it estimates; f(x) and f_hat";
    p.x_label = "time (s)";
    p.y_label = "N m";
    p.series.push_back(Series(src, {"rho_lumped", j - 1}, "rho_lumped (true)"));
    p.series.push_back(Series(src, {"rho_hat", j - 1}, "rho_hat", true));
    p.series.push_back(Series(src, {"rho", j - 1}, "rho (plant only)"));
    p.series.push_back(Series(src, {"f", j - 1}, "f (true)"));
    p.series.push_back(Series(src, {"f_hat", j - 1}, "f_hat", true));
    panels.push_back(std::move(p));
  }
  WriteSvg(dir + "/disturbance.svg", "Disturbance estimate vs truth: " + title, panels, 960, 200);
  return dir + "/disturbance.svg";
}

// sliding.svg: the sliding variable and the RBF weight norms.
std::string WriteSlidingPlot(const PlotSource& src, const std::string& dir,
                             const std::string& title) {
  const int n = src.s.dof();
  PlotPanel pr;
  pr.title = "Sliding variable r = e_dot + Lambda e";
  pr.x_label = "time (s)";
  pr.y_label = "r (rad/s)";
  for (int j = 1; j <= n; ++j) {
    pr.series.push_back(Series(src, {"r", j - 1}, "r" + std::to_string(j)));
  }
  PlotPanel pw;
  pw.title = "RBF weight norms";
  pw.x_label = "time (s)";
  pw.y_label = "||W||";
  const char* nets[4] = {"M", "C", "G", "F"};
  for (int w = 0; w < 4; ++w) {
    pw.series.push_back(Series(src, {"w_norm", w}, std::string("W_") + nets[w]));
  }
  WriteSvg(dir + "/sliding.svg", "Sliding variable and weights: " + title, {pr, pw});
  return dir + "/sliding.svg";
}

// learning.svg: what the RBF networks learn (rbf_ndo only).
std::string WriteLearningPlot(const Session& s, const std::string& dir, const std::string& title) {
  const Learning& l = s.learning();
  auto series = [](const std::vector<double>& x, const std::vector<double>& y,
                   const std::string& label, bool dashed = false) {
    PlotSeries p{label, x, y, dashed};
    for (double& v : p.y) v = std::max(v, 1e-12);
    return p;
  };
  PlotPanel pf;
  pf.title = "Approximation error of f_hat (instantaneous; metrics.json: RMS per second)";
  pf.x_label = "time (s)";
  pf.y_label = "N m";
  pf.log_y = true;
  pf.series.push_back(series(l.t, l.f_err_nominal, "|f_hat - f_nominal|"));
  pf.series.push_back(series(l.t, l.f_err, "|f_hat - f| (true, with friction)", true));
  PlotPanel pm;
  pm.title = "Networks against the nominal model";
  pm.x_label = "time (s)";
  pm.y_label = "norm";
  pm.log_y = true;
  pm.series.push_back(series(l.t, l.m_err, "|M_hat - M_n|_F"));
  pm.series.push_back(series(l.t, l.c_err, "|C_hat - C_n|_F"));
  pm.series.push_back(series(l.t, l.g_err, "|G_hat - G_n|"));
  PlotPanel pw;
  pw.title = "Weight norms";
  pw.x_label = "time (s)";
  pw.y_label = "||W||";
  pw.series.push_back(series(l.t, l.w_M, "W_M"));
  pw.series.push_back(series(l.t, l.w_C, "W_C"));
  pw.series.push_back(series(l.t, l.w_G, "W_G"));
  pw.series.push_back(series(l.t, l.w_F, "W_F"));
  WriteSvg(dir + "/learning.svg", "What the RBF networks learn: " + title, {pf, pm, pw});
  return dir + "/learning.svg";
}

}  // namespace

const std::vector<std::string>& RunOutputNames() {
  static const std::vector<std::string> names = {"log.csv",     "metrics.json", "tracking.svg",
                                                 "errors.svg",  "torques.svg",  "disturbance.svg",
                                                 "sliding.svg", "log.h5",       "log.mat"};
  return names;
}

namespace {

std::vector<std::string> WritePlots(const PlotSource& src, const std::string& dir) {
  const Session& s = src.s;
  std::vector<std::string> files;
  const std::string title = s.scenario().name + " - " + s.controller_name();
  files.push_back(WriteTrackingPlot(src, dir, title));
  files.push_back(WriteErrorsPlot(src, dir, title));
  files.push_back(WriteTorquesPlot(src, dir, title));
  files.push_back(WriteDisturbancePlot(src, dir, title));
  files.push_back(WriteSlidingPlot(src, dir, title));
  if (!s.learning().t.empty() && s.controller_name() == "rbf_ndo") {
    files.push_back(WriteLearningPlot(s, dir, title));
  }
  return files;
}

}  // namespace

std::vector<std::string> WriteRunOutputs(const Session& s, const std::string& dir, bool csv,
                                         bool plots, const std::string& status,
                                         const std::string& message) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  std::vector<std::string> files;
  if (csv) {
    WriteLog(s, dir + "/log.csv", "csv");  // the CSV sink: Session::WriteCsv's bytes
    files.push_back(dir + "/log.csv");
  }
  files.push_back(WriteMetricsJsonFile(s, dir, status, message));
  if (!plots) return files;
  for (auto& f : WritePlots(PlotSource{s, LoggedTimes(s), nullptr}, dir)) files.push_back(f);
  return files;
}

std::vector<std::string> WriteRunOutputs(const Session& s, const std::string& dir, bool plots,
                                         const std::string& status, const std::string& message,
                                         const StreamedLog& log) {
  std::filesystem::create_directories(dir);
  std::vector<std::string> files;
  files.push_back(WriteMetricsJsonFile(s, dir, status, message, log.log_json));
  if (!plots) return files;
  for (auto& f : WritePlots(PlotSource{s, {}, log.history}, dir)) files.push_back(f);
  return files;
}

std::string InterruptedMetricsJson(const Scenario& scenario, const std::string& message) {
  nlohmann::ordered_json j;
  j["scenario"] = scenario.name;
  j["controller"] = scenario.controller.name;
  j["status"] = "interrupted";
  j["message"] = message;
  j["ticks"] = 0;
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

std::string Summary(const Session& s) {
  const Metrics& m = s.metrics();
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s / %s: %s after %.3f s; Eq. 54 MSE x/y/z = %.3g / %.3g / %.3g m^2, RMS = %.3g / "
                "%.3g / %.3g m, max error %.3g m, peak torque %.3g N m, chatter %.3g N m/tick, "
                "real-time factor %.0f (wall), %.0f (CPU)",
                s.scenario().name.c_str(), s.controller_name().c_str(),
                m.diverged                                ? "diverged"
                : s.status() == Session::Status::kRunning ? "stopped"
                                                          : "finished",
                m.sim_time_s, m.mse_m2.x(), m.mse_m2.y(), m.mse_m2.z(), m.rms_m.x(), m.rms_m.y(),
                m.rms_m.z(), m.max_error_m, m.peak_torque_max_Nm, m.chatter_Nm, m.real_time_factor,
                m.real_time_factor_cpu);
  return buf;
}

}  // namespace armlab::sim
