// `armlab lesson`: every guided experiment through the real command line writes both runs, the
// comparison table and its overlays, exit 0, and shows what its caption promises.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "tests/common/cli_util.h"

namespace {

using namespace armlab::test;

// metric -> {A, B, B/A} from DIR/table.csv.
std::map<std::string, std::vector<double>> Table(const std::string& dir) {
  std::map<std::string, std::vector<double>> t;
  std::stringstream in(Read(dir + "/table.csv"));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    // Every cell, trailing empty ones too (a figure not measured is an empty cell: NaN here).
    std::vector<std::string> cells(1);
    for (char c : line) {
      if (c == ',') {
        cells.emplace_back();
      } else {
        cells.back() += c;
      }
    }
    std::vector<double>& row = t[cells[0]];
    for (size_t i = 1; i < cells.size(); ++i) {
      row.push_back(cells[i].empty() ? std::nan("") : std::strtod(cells[i].c_str(), nullptr));
    }
  }
  return t;
}

TEST(LessonCli, ListNamesEveryLesson) {
  const Result r = Armlab("lesson --list");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* n : {"ndo", "networks", "chattering", "step", "paper_gains", "model_error"}) {
    EXPECT_NE(r.output.find(std::string(n) + "\t"), std::string::npos) << n << "\n" << r.output;
  }
  const Result bad = Armlab("lesson no_such_lesson --out " + TempDir("lesson_bad"));
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("known: ndo"), std::string::npos) << bad.output;
}

// Each lesson: both runs in the headless log format, table.md / table.csv, overlays with curves
// of both runs; then the figure its caption points at (measured: see the comments).
TEST(LessonCli, EveryLessonWritesBothRunsAndATable) {
  std::map<std::string, std::map<std::string, std::vector<double>>> tables;
  for (const char* n : {"ndo", "networks", "chattering", "step", "paper_gains", "model_error"}) {
    const std::string out = TempDir(std::string("lesson_") + n);
    // 2.5 s (the 10 N step at 2 s included) keeps the six pairs quick; paper_gains is 20 ms.
    const Result r = Armlab(std::string("lesson ") + n + " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << n << ": " << r.output;
    for (const char* arm : {"/A", "/B"}) {
      const Csv csv = ReadCsv(out + arm + "/log.csv");
      EXPECT_GT(csv.rows(), 0u) << n << arm;
      EXPECT_GE(csv.Column("rho_lumped_1_Nm"), 0) << n << arm;
      EXPECT_TRUE(ReadJson(out + arm + "/metrics.json").contains("mse_x")) << n << arm;
    }
    const std::string md = Read(out + "/table.md");
    EXPECT_NE(md.find("| rms_x |"), std::string::npos) << n << "\n" << md;
    const std::string readme = Read(out + "/README.md");
    EXPECT_NE(readme.find("Watch"), std::string::npos) << n;  // the caption
    int overlays = 0;
    for (const auto& e : std::filesystem::directory_iterator(out)) {
      const std::string f = e.path().filename().string();
      if (f.rfind("overlay_", 0) != 0) continue;
      ++overlays;
      const std::string svg = Read(e.path().string());
      EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos) << n << " " << f << ": no B";
      EXPECT_GE(std::count(svg.begin(), svg.end(), '\n'), 10) << n << " " << f;
    }
    EXPECT_GE(overlays, 1) << n;
    tables[n] = Table(out);
    if (std::string(n) == "networks") {  // (b) the weights grow in A only
      const Csv a = ReadCsv(out + "/A/log.csv"), b = ReadCsv(out + "/B/log.csv");
      for (const char* w : {"w_norm_M", "w_norm_C", "w_norm_G", "w_norm_F"}) {
        ASSERT_FALSE(a[w].empty()) << w;
        EXPECT_GT(a[w].back(), 0.0) << w;
        EXPECT_EQ(b[w].back(), 0.0) << w;
      }
    }
  }
  for (const auto& [n, t] : tables) {
    std::printf("%-12s B/A: rms_x %.3g chatter %.3g rho_lumped_rms_max %.3g; ticks %g / %g\n",
                n.c_str(), t.at("rms_x")[2], t.at("chatter")[2], t.at("rho_lumped_rms_max")[2],
                t.at("ticks")[0], t.at("ticks")[1]);
  }
  // (a) observer off: the model-free rbf_ndo's RMS x2.8 / x5.6 / x3.3 (measured; x6.2 / x14.7 /
  // x6.5 while the wrist's limit cycle drove every network's e-modification leakage).
  for (const char* k : {"rms_x", "rms_y", "rms_z"}) EXPECT_GT(tables["ndo"][k][2], 2) << k;
  // (c) the boundary layer: chatter 0.448 -> 0.0065 N m/tick (x0.015) at the same error.
  EXPECT_LT(tables["chattering"]["chatter"][2], 0.1);
  EXPECT_LT(tables["chattering"]["rms_x"][2], 1.5);
  // (d) the slower observer (c = 10) lags the step (estimation error x4.01 measured) and leaves
  // more tip error in the 0.6 s after it (x1.25 / x1.59 / x1.20 measured).
  EXPECT_GT(tables["step"]["ndo_error_rms_max"][2], 2);
  for (const char* k : {"window_rms_x", "window_rms_y", "window_rms_z"}) {
    EXPECT_GT(tables["step"][k][2], 1.1) << k;
  }
  // (e) the paper's gains stop the run within 3 ms (3 ticks); the default gains run 20.
  EXPECT_LE(tables["paper_gains"]["ticks"][0], 5);
  EXPECT_EQ(tables["paper_gains"]["ticks"][1], 20);
  // (f) doubled inertia: the observer loop chatters (x1200 measured), rho_lumped larger.
  EXPECT_GT(tables["model_error"]["chatter"][2], 10);
  EXPECT_GT(tables["model_error"]["rho_lumped_rms_max"][2], 1.5);
}

}  // namespace
