#include "app/lab/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "app/lab/report.h"
#include "app/lab/svg_plot.h"

namespace armlab::sim {

std::vector<std::string> DefaultCompareList() {
  std::vector<std::string> items = control::ControllerNames();
  items.push_back("rbf_ndo:paper");
  return items;
}

std::vector<std::string> CompareOutputNames() {
  std::vector<std::string> names = {"table.md", "table.csv", "errors_overlay.svg"};
  for (const auto& c : control::ControllerNames()) {
    for (const char* suffix : {"", "_default", "_paper"}) names.push_back(c + suffix);
  }
  return names;
}

std::vector<CompareRow> RunCompare(const std::string& scenario_path,
                                   const std::vector<std::string>& sets,
                                   const std::vector<std::string>& items, const std::string& dir,
                                   bool csv, bool plots) {
  return RunPreparedCompare(PrepareCompare(scenario_path, sets, items), dir, csv, plots);
}

PreparedCompare PrepareCompare(const std::string& scenario_path,
                               const std::vector<std::string>& sets,
                               const std::vector<std::string>& items_in) {
  const std::vector<std::string> items = items_in.empty() ? DefaultCompareList() : items_in;
  // Every item checked before anything runs (no partial output folders).
  const auto names = control::ControllerNames();
  std::vector<Scenario> scenarios;
  std::vector<CompareRow> rows;
  for (const std::string& item : items) {
    CompareRow row;
    row.label = item;
    const auto colon = item.find(':');
    row.controller = item.substr(0, colon);
    row.gain_set = colon == std::string::npos ? "default" : item.substr(colon + 1);
    if (std::find(names.begin(), names.end(), row.controller) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      throw ScenarioError("--controllers: item '" + item + "': unknown controller (known: " + list +
                          ")");
    }
    if (row.gain_set != "default" && row.gain_set != "paper") {
      throw ScenarioError("--controllers: item '" + item + "': gain set must be default or paper");
    }
    for (const auto& r : rows) {
      if (r.label == item) throw ScenarioError("--controllers: item '" + item + "' given twice");
    }
    std::vector<std::string> s = sets;
    s.push_back("controller.name=\"" + row.controller + "\"");
    s.push_back("controller.gain_set=\"" + row.gain_set + "\"");
    scenarios.push_back(LoadScenario(scenario_path, s));
    rows.push_back(std::move(row));
  }
  return {std::move(rows), std::move(scenarios)};
}

std::vector<CompareRow> RunPreparedCompare(PreparedCompare prepared, const std::string& dir,
                                           bool csv, bool plots, const std::atomic<bool>* stop,
                                           bool* interrupted) {
  std::vector<CompareRow>& rows = prepared.rows;
  const std::vector<Scenario>& scenarios = prepared.scenarios;
  const auto stopped = [stop] { return stop && stop->load(); };
  if (interrupted) *interrupted = false;
  // One reference IK for all controllers: the items differ only in controller and gains.
  std::shared_ptr<const Reference> reference;
  try {
    reference = scenarios.empty() ? nullptr : BuildSharedReference(scenarios[0], stop);
  } catch (const Interrupted&) {
    if (interrupted) *interrupted = true;
    return {};
  }
  for (size_t i = 0; i < rows.size(); ++i) {
    if (stopped()) {  // the items not started are left out
      rows.resize(i);
      break;
    }
    CompareRow& row = rows[i];
    const std::string& item = row.label;
    Session session(scenarios[i], reference);
    session.RunToEnd(stop);
    std::string sub = item;
    for (char& c : sub) {
      if (c == ':') c = '_';
    }
    const bool cut = session.status() == Session::Status::kRunning;  // stopped half way
    char note[96] = "";
    if (cut) std::snprintf(note, sizeof note, "interrupted at t = %.4f s", session.time());
    WriteRunOutputs(session, dir + "/" + sub, csv, plots, cut ? "interrupted" : "", note);
    row.metrics = session.metrics();
    row.status = cut ? note : row.metrics.diverged ? row.metrics.message : "finished";
    row.t = LoggedTimes(session);
    row.e_x = ChannelSeries(session, {"e_p", 0});
    row.e_y = ChannelSeries(session, {"e_p", 1});
    row.e_z = ChannelSeries(session, {"e_p", 2});
    std::cout << Summary(session) << "\n";
  }
  if (interrupted) *interrupted = stopped();
  return rows;
}

std::string CompareMarkdown(const std::vector<CompareRow>& rows) {
  std::string md =
      "| controller | gains | status | MSE x (m^2) | MSE y (m^2) | MSE z (m^2) | RMS x (m) | "
      "RMS y (m) | RMS z (m) | max error (m) | peak torque (N m) | chatter (N m/tick) |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const Metrics& m = r.metrics;
    md += "| " + r.controller + " | " + r.gain_set + " | " + r.status + " | " + Fmt(m.mse_m2.x()) +
          " | " + Fmt(m.mse_m2.y()) + " | " + Fmt(m.mse_m2.z()) + " | " + Fmt(m.rms_m.x()) + " | " +
          Fmt(m.rms_m.y()) + " | " + Fmt(m.rms_m.z()) + " | " + Fmt(m.max_error_m) + " | " +
          Fmt(m.peak_torque_max_Nm) + " | " + Fmt(m.chatter_Nm) + " |\n";
  }
  return md;
}

void WriteCompareOutputs(const std::vector<CompareRow>& rows, const std::string& title,
                         const std::string& dir) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir + "/table.md");
    f << "# " << title
      << "\n\nEq. 54 per Cartesian axis: MSE = sum e^2 / n (m^2) and its square "
         "root RMS (m); every row measured in the same run.\n\n"
      << CompareMarkdown(rows);
    if (!f) throw std::runtime_error("cannot write " + dir + "/table.md");
  }
  {
    std::ofstream f(dir + "/table.csv");
    f << "controller,gain_set,status,mse_x_m2,mse_y_m2,mse_z_m2,rms_x_m,rms_y_m,rms_z_m,"
         "max_error_m,peak_torque_Nm,chatter_Nm,sim_time_s,real_time_factor\n";
    f.precision(10);
    for (const auto& r : rows) {
      const Metrics& m = r.metrics;
      std::string status = r.status;
      for (char& c : status) {
        if (c == ',') c = ';';
      }
      f << r.controller << "," << r.gain_set << ",\"" << status << "\"," << m.mse_m2.x() << ","
        << m.mse_m2.y() << "," << m.mse_m2.z() << "," << m.rms_m.x() << "," << m.rms_m.y() << ","
        << m.rms_m.z() << "," << m.max_error_m << "," << m.peak_torque_max_Nm << "," << m.chatter_Nm
        << "," << m.sim_time_s << "," << m.real_time_factor << "\n";
    }
    if (!f) throw std::runtime_error("cannot write " + dir + "/table.csv");
  }
  std::vector<PlotPanel> panels;
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    PlotPanel p;
    p.title = std::string("Tip error e_") + axes[a] + " = " + axes[a] + "_d - " + axes[a];
    p.x_label = "time (s)";
    p.y_label = "error (mm)";
    for (const auto& r : rows) {
      if (r.metrics.diverged) continue;  // a diverged run would flatten every other curve
      PlotSeries s;
      s.label = r.label;
      s.x = r.t;
      s.y = a == 0 ? r.e_x : a == 1 ? r.e_y : r.e_z;
      for (double& v : s.y) v *= 1e3;
      p.series.push_back(std::move(s));
    }
    panels.push_back(std::move(p));
  }
  PlotPanel norm;
  norm.title = "Tip error norm |e| (log scale: the accurate controllers apart)";
  norm.x_label = "time (s)";
  norm.y_label = "|e| (m)";
  norm.log_y = true;
  for (const auto& r : rows) {
    if (r.metrics.diverged) continue;
    PlotSeries s;
    s.label = r.label;
    s.x = r.t;
    s.y.resize(r.t.size());
    for (size_t i = 0; i < s.y.size(); ++i) {
      s.y[i] = std::max(std::sqrt(r.e_x[i] * r.e_x[i] + r.e_y[i] * r.e_y[i] + r.e_z[i] * r.e_z[i]),
                        1e-12);
    }
    norm.series.push_back(std::move(s));
  }
  panels.push_back(std::move(norm));
  WriteSvg(dir + "/errors_overlay.svg", title + " (diverged runs left out)", panels);
}

}  // namespace armlab::sim
