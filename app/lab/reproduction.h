// The paper reproduction (`armlab reproduce`): every table and figure computed into plain
// structs (reproduction.cpp), then written as Markdown (reproduction_report.cpp). The command
// (app/cmd_reproduce.cpp) only parses its options and calls these two steps.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <string>
#include <vector>

#include "app/lab/compare.h"
#include "app/lab/learning.h"
#include "app/lab/metrics.h"
#include "app/lab/scenario.h"

namespace armlab::sim {

struct ReproductionOptions {
  std::string out;  // the report goes to out/paper-reproduction.md, figures to out/reproduction
  std::string scenario;  // path of the scenario (paper_spiral.json)
  int ik_iterations = 2000;
  // Checked at every IK sample and tick (the signal handler's flag): ComputeReproduction
  // throws Interrupted (reference.h) within one of them.
  const std::atomic<bool>* stop = nullptr;
};

// Table 1: one IK solver along the spiral.
struct IkRow {
  std::string solver;
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();
  double rms_rot = 0, max_pos = 0, mean_iter = 0, us_per_sample = 0, converged_pct = 0;
  long samples = 0;
  std::vector<double> t, err;  // per-sample position error norm (m)
};

// IK of random reachable poses solved cold: how many converge.
struct ColdRow {
  std::string solver;
  int solved = 0, total = 0;
  double median_pos = 0;
};

struct Table1 {
  std::vector<IkRow> along;       // igdik, gradnorm, dls
  std::vector<ColdRow> cold;      // igdik, dls
  double outside_limits_rad = 0;  // how far the IK'd spiral leaves the joint limits
};

// One run of rbf_ndo's structures and learning switches (Table 4's variants).
struct Variant {
  const char* label;
  const char* what;
  std::vector<std::string> sets;
};
const std::vector<Variant>& Table4Variants();

// The first and the second pass of the default controller (prior 0, cold).
struct LearningPasses {
  Learning pass1, pass2;
  Metrics pass1_m, pass2_m;
};

// One of Figs. 8-10: a gain swept on the proposed controller.
struct Sweep {
  const char* figure;
  const char* what;
  const char* param;
  std::vector<double> values;
  double shift;  // value passed = listed value - shift
};
struct SweepResult {
  const Sweep* sweep = nullptr;
  std::vector<Metrics> runs;          // one per value
  std::vector<double> sums, chatter;  // summed MSE (inf when diverged), chatter, per value
  size_t best = 0, worst = 0;
  bool falling = true, rising = true;
  // nodes only, when the sweep does not fall: the same counts at the default design's width.
  double k0 = 0, ws0 = 0;
  std::vector<double> fixed_width;
};

struct Reproduction {
  std::string scenario_path;
  Scenario scenario;
  int ik_iterations = 2000;
  Table1 table1;
  std::vector<CompareRow> table4;    // every controller (RunCompare)
  std::vector<CompareRow> variants;  // one per Table4Variants() entry
  LearningPasses learning;
  std::vector<SweepResult> sweeps;  // Figs. 8, 9, 10
};

// The gains of a controller's gain set, "name = value, ...".
std::string GainList(const std::string& name, const std::string& gain_set);

// Runs everything, writing the figures under dir/reproduction as it goes (the command's
// temporary folder: app/lab/output_dir.h). Throws Interrupted when *o.stop becomes true.
Reproduction ComputeReproduction(const ReproductionOptions& o, const std::string& dir);

// The report's Markdown text.
std::string ReproductionMarkdown(const Reproduction& r);

}  // namespace armlab::sim
