#include "app/lab/lessons.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <tuple>

#include "app/lab/output_dir.h"
#include "app/lab/report.h"
#include "app/lab/svg_plot.h"

namespace armlab::sim {

namespace {

LessonPlot TipErrors(double t0 = 0.0, double t1 = -1.0) {
  LessonPlot p;
  p.file = "errors";
  p.title = "Tip error e = p_d - p";
  p.y_label = "error (mm)";
  p.scale = 1e3;
  p.t0_s = t0;
  p.t1_s = t1;
  for (const char* a : {"x", "y", "z"}) {
    p.panels.push_back({std::string("e_") + a, {{"e_p", static_cast<int>(a[0] - 'x')}}});
  }
  return p;
}

// rho_lumped (what the observer estimates) and rho_hat, joints first..last.
LessonPlot Observer(int first, int last, double t0 = 0.0, double t1 = -1.0) {
  LessonPlot p;
  p.file = "observer";
  p.title = "Observer: rho_hat on rho_lumped, the disturbance it estimates";
  p.y_label = "N m";
  p.t0_s = t0;
  p.t1_s = t1;
  for (int j = first; j <= last; ++j) {
    const std::string js = std::to_string(j);
    p.panels.push_back({"joint " + js, {{"rho_lumped", j - 1}, {"rho_hat", j - 1}}});
  }
  return p;
}

LessonPlot Torques(const std::vector<int>& joints, double t0, double t1) {
  LessonPlot p;
  p.file = "torques";
  p.title = "Joint torque commands";
  p.y_label = "tau (N m)";
  p.t0_s = t0;
  p.t1_s = t1;
  for (int j : joints) {
    const std::string js = std::to_string(j);
    p.panels.push_back({"joint " + js, {{"tau", j - 1}}});
  }
  return p;
}

std::vector<Lesson> MakeLessons() {
  std::vector<Lesson> L;
  const std::string paper = "scenarios/paper_spiral.json";
  {
    Lesson l;
    l.name = "ndo";
    l.title = "(a) The disturbance observer on and off";
    l.caption =
        "A: the paper's rbf_ndo with its disturbance observer; B: the same with ndo_on = 0.\n"
        "Watch the tip error grow about twice without it (the networks learn part of what the "
        "observer takes), and A's rho_hat lie on rho_lumped, the disturbance it estimates.";
    l.scenario = paper;
    l.a = {"observer on", {"gains.ndo_on=1"}};
    l.b = {"observer off", {"gains.ndo_on=0"}};
    l.plots = {TipErrors(), Observer(1, 4)};
    L.push_back(l);
  }
  {
    Lesson l;
    l.name = "networks";
    l.title = "(b) The RBF networks learning, model-free";
    l.caption =
        "rbf_ndo with prior = 0 (no model in f_hat) and the observer off: A learns (Eq. 36), B "
        "has its learning rates at 0.\nWatch A's f_hat climb onto f, the true f(x) with the "
        "plant's friction (the f_hat scope, joint 2); B's f_hat stays 0.";
    l.scenario = paper;
    l.sets = {"gains.prior=0", "gains.ndo_on=0"};
    l.a = {"learning", {}};
    l.b = {"frozen (F = 0)", {"gains.F_M=0", "gains.F_C=0", "gains.F_G=0", "gains.F_F=0"}};
    LessonPlot w;
    w.file = "weights";
    w.title = "Weight norms ||W|| of the four networks";
    w.y_label = "||W||";
    w.panels = {{"M network", {{"w_norm", 0}}},
                {"C network", {{"w_norm", 1}}},
                {"G network", {{"w_norm", 2}}},
                {"F network", {{"w_norm", 3}}}};
    LessonPlot f;
    f.file = "f_hat";
    f.title = "f_hat against the true f(x)";
    f.y_label = "N m";
    for (int j = 1; j <= 4; ++j) {
      const std::string js = std::to_string(j);
      f.panels.push_back({"joint " + js, {{"f", j - 1}, {"f_hat", j - 1}}});
    }
    l.plots = {f, w, TipErrors()};
    L.push_back(l);
  }
  {
    Lesson l;
    l.name = "chattering";
    l.title = "(c) Chattering: sign(r) against the boundary layer";
    l.caption =
        "A: the robust term (eps_N + b_d) sign(r); B: sat(r / phi) with the boundary layer phi "
        "= 0.02 rad/s.\nWatch the torque: A switches sign every tick, B is smooth, for nearly "
        "the same tip error.";
    l.scenario = paper;
    l.sets = {"duration_s=4"};
    l.a = {"sign(r)", {"gains.phi=0"}};
    l.b = {"boundary layer", {"gains.phi=0.02"}};
    l.plots = {Torques({1, 2, 5, 6}, 2.2, 2.25), TipErrors()};
    L.push_back(l);
  }
  {
    Lesson l;
    l.name = "step";
    l.title = "(d) Rejecting the 10 N step";
    l.caption =
        "A 10 N payload lands on the tip at t = 2 s. A: observer gain c = 150; B: c = 10 (Fig. "
        "10's smallest).\n"
        "Watch rho_hat rise onto the step in rho_lumped (the observer scope, 1.9 to 2.6 s): the "
        "slower observer lags it and leaves more tip error after the step.";
    l.scenario = paper;
    l.sets = {"duration_s=4"};
    l.a = {"c = 150", {"gains.ndo_c=150"}};
    l.b = {"c = 10", {"gains.ndo_c=10"}};
    l.plots = {TipErrors(1.9, 2.6), Observer(2, 4, 1.9, 2.6)};
    l.window_t0_s = 2.0;  // the step and its rejection
    l.window_t1_s = 2.6;
    L.push_back(l);
  }
  {
    Lesson l;
    l.name = "paper_gains";
    l.title = "(e) The paper's literal gains diverge in 3 ms";
    l.caption =
        "A: the paper's gains as printed (F = 100, sign(r), no inertia scaling); B: the "
        "project's.\nWatch A's torques run away within 3 ms until the run stops (diverged); B "
        "stays on the path. The time axis is in milliseconds.";
    l.scenario = paper;
    l.sets = {"duration_s=0.02"};
    l.a = {"paper gains", {"controller.gain_set=\"paper\""}};
    l.b = {"default gains", {"controller.gain_set=\"default\""}};
    l.plots = {Torques({1, 2, 3, 4, 5, 6}, 0.0, 0.01)};
    L.push_back(l);
  }
  {
    Lesson l;
    l.name = "model_error";
    l.title = "(f) Model error from 0 to +100 %";
    l.caption =
        "The nominal model's inertia exact (A) and doubled (B): rho_lumped now carries "
        "(M_n - M) q_dd, which the torque itself drives.\nWatch B's torque chatter and rho_hat "
        "miss rho_lumped: the observer loop loses its margin past ~+70 %, and the tip error "
        "grows from hundredths of a mm to millimetres.";
    l.scenario = paper;
    l.a = {"model exact", {"model_uncertainty=0"}};
    l.b = {"model +100 %", {"model_uncertainty=1"}};
    l.plots = {Observer(1, 4), TipErrors(), Torques({1, 2, 5, 6}, 2.2, 2.25)};
    L.push_back(l);
  }
  return L;
}

void AppendAll(std::vector<std::string>* to, const std::vector<std::string>& from) {
  to->insert(to->end(), from.begin(), from.end());
}

}  // namespace

const std::vector<Lesson>& Lessons() {
  static const std::vector<Lesson> lessons = MakeLessons();
  return lessons;
}

const Lesson* FindLesson(const std::string& name) {
  for (const Lesson& l : Lessons()) {
    if (l.name == name) return &l;
  }
  return nullptr;
}

Scenario LessonScenario(const Lesson& lesson, const std::string& scenario_path, bool arm_b,
                        const std::vector<std::string>& extra) {
  std::vector<std::string> sets = lesson.sets;
  AppendAll(&sets, arm_b ? lesson.b.sets : lesson.a.sets);
  AppendAll(&sets, extra);
  return LoadScenario(scenario_path, sets);
}

LessonResult RunLesson(const Lesson& lesson, const std::string& scenario_path,
                       const std::vector<std::string>& extra, const std::atomic<bool>* stop) {
  LessonResult r;
  SessionOptions options;
  options.stop = stop;
  const Scenario a = LessonScenario(lesson, scenario_path, false, extra);
  const Scenario b = LessonScenario(lesson, scenario_path, true, extra);  // both checked first
  try {
    r.a = std::make_unique<Session>(a, options);
    r.a->RunToEnd(stop);
    if (stop && stop->load()) return r;
    r.b = std::make_unique<Session>(b, options);
    r.b->RunToEnd(stop);
  } catch (const Interrupted&) {  // during an arm's reference: that arm is left null
  }
  return r;
}

std::vector<std::string> LessonOutputNames() {
  // A/B lessons' and the bandwidth lesson's (on/, off/, the Bode overlay): one folder used
  // for another lesson keeps no file of the earlier one.
  std::vector<std::string> names = {"A",         "B",  "table.md", "table.csv",
                                    "README.md", "on", "off",      "bode_overlay.svg"};
  for (const Lesson& l : Lessons()) {
    for (const LessonPlot& p : l.plots) names.push_back("overlay_" + p.file + ".svg");
  }
  return names;
}

std::vector<std::string> WriteInterruptedLesson(const Lesson& lesson, const LessonResult& r,
                                                const std::string& dir, const std::string& note) {
  std::vector<std::string> files;
  std::string md = "# " + lesson.title + " (" + note + ")\n\n" + lesson.caption + "\n\n";
  for (const auto& [session, name, arm] :
       {std::tuple{r.a.get(), "A", &lesson.a}, std::tuple{r.b.get(), "B", &lesson.b}}) {
    if (!session) {
      md += "- " + std::string(name) + ", " + arm->label + ": not run\n";
      continue;
    }
    const bool cut = session->status() == Session::Status::kRunning;
    char at[96];
    std::snprintf(at, sizeof at, "interrupted at t = %.4f s", session->time());
    WriteRunOutputs(*session, dir + "/" + name, true, true, cut ? "interrupted" : "",
                    cut ? at : "");
    md += "- " + std::string(name) + ", " + arm->label + ": " +
          (cut ? std::string(at) : std::string("finished")) + " (" + name + "/)\n";
  }
  md += "\nNo table and no overlays: the lesson compares two complete runs.\n";
  WriteTextFile(dir + "/README.md", md);
  files.push_back(dir + "/README.md");
  return files;
}

std::vector<MetricPair> CompareMetrics(const Metrics& a, const Metrics& b) {
  const auto na = a.Named(), nb = b.Named();
  std::vector<MetricPair> out;
  auto add = [&](const std::string& name, double va, double vb) {
    const double ratio = va != 0.0 && std::isfinite(va) && std::isfinite(vb)
                             ? vb / va
                             : std::numeric_limits<double>::quiet_NaN();
    out.push_back({name, va, vb, ratio});
  };
  add("ticks", static_cast<double>(a.ticks), static_cast<double>(b.ticks));
  for (size_t i = 0; i < na.size() && i < nb.size(); ++i) {
    const std::string& name = na[i].first;
    if (name == "wall_time" || name == "real_time_factor" || name == "cpu_time" ||
        name == "real_time_factor_cpu") {
      continue;
    }
    add(name, na[i].second, nb[i].second);
  }
  // Measured over the ticks after the first Metrics::kNdoSettle_s: not measured (NaN, "n/a"
  // in the tables, an empty CSV cell) for a run that ended before.
  auto max_of = [](const Metrics& m, const Eigen::VectorXd& v) {
    return v.size() && m.sim_time_s > Metrics::kNdoSettle_s
               ? v.maxCoeff()
               : std::numeric_limits<double>::quiet_NaN();
  };
  add("ndo_error_rms_max", max_of(a, a.ndo_error_rms_Nm), max_of(b, b.ndo_error_rms_Nm));
  add("rho_lumped_rms_max", max_of(a, a.rho_lumped_rms_Nm), max_of(b, b.rho_lumped_rms_Nm));
  return out;
}

namespace {

// RMS of one channel over [t0, t1] s (NaN when the window holds no sample).
double WindowRms(const Session& s, const ChannelRef& channel, double t0, double t1) {
  const std::vector<double> t = LoggedTimes(s);
  const std::vector<double> y = ChannelSeries(s, channel);
  double sum = 0.0;
  long count = 0;
  for (size_t i = 0; i < t.size() && i < y.size(); ++i) {
    if (t[i] < t0 || t[i] > t1) continue;
    sum += y[i] * y[i];
    ++count;
  }
  return count ? std::sqrt(sum / count) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

std::vector<MetricPair> LessonTable(const Lesson& lesson, const LessonResult& r) {
  std::vector<MetricPair> rows = CompareMetrics(r.a->metrics(), r.b->metrics());
  if (lesson.window_t1_s > lesson.window_t0_s) {
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      const char* axis = axes[k];
      const double a = WindowRms(*r.a, {"e_p", k}, lesson.window_t0_s, lesson.window_t1_s);
      const double b = WindowRms(*r.b, {"e_p", k}, lesson.window_t0_s, lesson.window_t1_s);
      const double ratio = a != 0.0 ? b / a : std::numeric_limits<double>::quiet_NaN();
      rows.push_back({std::string("window_rms_") + axis, a, b, ratio});
    }
  }
  return rows;
}

namespace {

std::string Status(const Session& s) {
  return s.status() == Session::Status::kDiverged ? s.message() : "finished";
}

std::string RatioText(double r) { return std::isfinite(r) ? Fmt(r) : "-"; }

PlotSeries Windowed(const Session& s, const ChannelRef& channel, const LessonPlot& plot,
                    const std::string& label, bool dashed) {
  const std::vector<double> t = LoggedTimes(s);
  const std::vector<double> y = ChannelSeries(s, channel);
  PlotSeries out;
  out.label = label;
  out.dashed = dashed;
  const double tscale = plot.milliseconds() ? 1e3 : 1.0;
  for (size_t i = 0; i < t.size() && i < y.size(); ++i) {
    if (t[i] < plot.t0_s || (plot.t1_s >= 0 && t[i] > plot.t1_s)) continue;
    out.x.push_back(t[i] * tscale);
    out.y.push_back(y[i] * plot.scale);
  }
  return out;
}

}  // namespace

std::vector<std::string> WriteLessonOutputs(const Lesson& lesson, const LessonResult& r,
                                            const std::string& dir) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  WriteRunOutputs(*r.a, dir + "/A");
  WriteRunOutputs(*r.b, dir + "/B");
  std::vector<std::string> files;
  const auto rows = LessonTable(lesson, r);
  std::string md = "| metric | A: " + lesson.a.label + " | B: " + lesson.b.label + " | B / A |\n";
  md += "| --- | ---: | ---: | ---: |\n";
  md += "| status | " + Status(*r.a) + " | " + Status(*r.b) + " | |\n";
  bool not_measured = false;
  for (const auto& m : rows) {
    md += "| " + m.name + " | " + Fmt(m.a) + " | " + Fmt(m.b) + " | " + RatioText(m.ratio) + " |\n";
    not_measured = not_measured || std::isnan(m.a) || std::isnan(m.b);
  }
  if (not_measured) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "\nn/a: not measured (the observer's figures are taken after the first %g s, "
                  "and this run is shorter); table.csv leaves those cells empty, and B / A "
                  "where A is 0.\n",
                  Metrics::kNdoSettle_s);
    md += buf;
  }
  {
    std::ofstream f(dir + "/table.md");
    f << md;
    if (!f) throw std::runtime_error("cannot write " + dir + "/table.md");
    files.push_back(dir + "/table.md");
  }
  {
    std::ofstream f(dir + "/table.csv");
    f.precision(10);
    f << "metric,A,B,B_over_A\n";
    // Not measured (n/a) and no ratio (A = 0): empty cells, never "nan".
    for (const auto& m : rows) {
      f << m.name << "," << CsvNumber(m.a) << "," << CsvNumber(m.b) << "," << CsvNumber(m.ratio)
        << "\n";
    }
    if (!f) throw std::runtime_error("cannot write " + dir + "/table.csv");
    files.push_back(dir + "/table.csv");
  }
  for (const LessonPlot& plot : lesson.plots) {
    std::vector<PlotPanel> panels;
    for (const LessonPanel& lp : plot.panels) {
      PlotPanel p;
      p.title = lp.title;
      p.x_label = plot.milliseconds() ? "time (ms)" : "time (s)";
      p.y_label = plot.y_label;
      for (const ChannelRef& c : lp.channels) {
        const int column = FindChannel(r.a->layout().channels, c);
        const std::string name = column >= 0 ? r.a->layout().names[column] : c.key;
        p.series.push_back(Windowed(*r.a, c, plot, "A: " + name, false));
        p.series.push_back(Windowed(*r.b, c, plot, "B: " + name, true));
      }
      panels.push_back(std::move(p));
    }
    const std::string path = dir + "/overlay_" + plot.file + ".svg";
    WriteSvg(path, plot.title + " - A solid: " + lesson.a.label + ", B dashed: " + lesson.b.label,
             panels, 960, 200);
    files.push_back(path);
  }
  {
    std::ofstream f(dir + "/README.md");
    f << "# " << lesson.title << "\n\n" << lesson.caption << "\n\n";
    f << "Scenario: `" << r.a->scenario().path << "`";
    if (!lesson.sets.empty()) {
      f << " with";
      for (const auto& s : lesson.sets) f << " `" << s << "`";
    }
    f << ".\n\n- A, " << lesson.a.label << ":";
    for (const auto& s : lesson.a.sets) f << " `" << s << "`";
    f << " (A/)\n- B, " << lesson.b.label << ":";
    for (const auto& s : lesson.b.sets) f << " `" << s << "`";
    f << " (B/)\n\n" << md;
    if (lesson.window_t1_s > lesson.window_t0_s) {
      f << "\nwindow_rms_*: the tip error's RMS over t = " << Fmt(lesson.window_t0_s) << " to "
        << Fmt(lesson.window_t1_s) << " s.\n";
    }
    f << "\nOverlays:";
    for (const LessonPlot& plot : lesson.plots) f << " overlay_" << plot.file << ".svg";
    f << "\n";
    if (!f) throw std::runtime_error("cannot write " + dir + "/README.md");
    files.push_back(dir + "/README.md");
  }
  return files;
}

}  // namespace armlab::sim
