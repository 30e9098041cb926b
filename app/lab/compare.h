// Several controllers on one scenario, measured in the same run (armlab compare, reproduce).
#pragma once

#include <atomic>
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

// The same in two steps, so that a command checks everything before it creates its folder:
// PrepareCompare checks every item and loads its scenario (ScenarioError, nothing run);
// RunPreparedCompare runs them. With `stop`: when it becomes true (a signal) the run under
// way ends there, marked "interrupted at t = ..." (its metrics.json "status": "interrupted"),
// the items not started are left out of the returned rows, and *interrupted is set; during
// the shared reference's IK it returns no row.
struct PreparedCompare {
  std::vector<CompareRow> rows;
  std::vector<Scenario> scenarios;
};
PreparedCompare PrepareCompare(const std::string& scenario_path,
                               const std::vector<std::string>& sets,
                               const std::vector<std::string>& items);
std::vector<CompareRow> RunPreparedCompare(PreparedCompare prepared, const std::string& dir,
                                           bool csv, bool plots,
                                           const std::atomic<bool>* stop = nullptr,
                                           bool* interrupted = nullptr);
// The names `armlab compare` may write in DIR (tables, overlay, one folder per item label of
// every controller and gain set): what a later compare into the same folder replaces.
std::vector<std::string> CompareOutputNames();

// DIR/table.md, DIR/table.csv and DIR/errors_overlay.svg (e_x, e_y, e_z of every row).
void WriteCompareOutputs(const std::vector<CompareRow>& rows, const std::string& title,
                         const std::string& dir);
std::string CompareMarkdown(const std::vector<CompareRow>& rows);

}  // namespace armlab::sim
