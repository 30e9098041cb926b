// Several controllers on one scenario, measured in the same run (armlab compare, reproduce).
#pragma once

#include <string>
#include <vector>

#include "app/lab/session.h"

namespace armlab::sim {

struct CompareRow {
  std::string label;  // "rbf_ndo" or "rbf_ndo:paper"
  std::string controller, gain_set;
  Metrics metrics;
  std::string status;                    // "finished" or "diverged at t = ... (reason)"
  std::vector<double> t, e_x, e_y, e_z;  // Cartesian error series (m), for the overlays
};

// Items "name" or "name:gain_set". Empty list: every controller plus "rbf_ndo:paper".
std::vector<std::string> DefaultCompareList();

// Runs every item on the scenario (its --set overrides applied to each); writes each run's
// metrics.json under DIR/<label>/, its plots when plots, its log.csv when csv. Throws
// ScenarioError on a bad item.
std::vector<CompareRow> RunCompare(const std::string& scenario_path,
                                   const std::vector<std::string>& sets,
                                   const std::vector<std::string>& items, const std::string& dir,
                                   bool csv, bool plots = true);

// DIR/table.md, DIR/table.csv and DIR/errors_overlay.svg (e_x, e_y, e_z of every row).
void WriteCompareOutputs(const std::vector<CompareRow>& rows, const std::string& title,
                         const std::string& dir);
std::string CompareMarkdown(const std::vector<CompareRow>& rows);

}  // namespace armlab::sim
