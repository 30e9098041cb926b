// `armlab compare`: several controllers on one scenario in the same run; a Table-4-style
// table (markdown and CSV) and overlaid Cartesian error plots (the paper's Figs. 21-22).
// The outputs land atomically in a locked folder (app/lab/output_dir.h); SIGINT / SIGTERM
// stop the run under way and write what exists, its title and rows marked interrupted (exit 1).
#include <iostream>
#include <memory>
#include <sstream>

#include "app/command.h"
#include "app/lab/compare.h"
#include "app/lab/output_dir.h"
#include "app/stop_signal.h"

namespace armlab::app {
namespace {

struct CompareOptions {
  std::string scenario, controllers, out;
  std::vector<std::string> sets, chain;
  bool csv = false;
  bool controllers_given = false;
};

int Compare(CompareOptions o) {
  CatchStopSignals();
  o.sets.insert(o.sets.end(), o.chain.begin(), o.chain.end());
  std::vector<std::string> items;
  std::stringstream ss(o.controllers);
  for (std::string item; std::getline(ss, item, ',');) {
    if (!item.empty()) items.push_back(item);
  }
  if (o.controllers_given && items.empty()) {
    throw InputError("--controllers: empty list (leave the option out for every controller)");
  }
  // Everything checked, then the folder locked, then the work (the output contract of
  // app/lab/output_dir.h: files land at the end, an earlier compare's folders replaced).
  sim::PreparedCompare prepared = sim::PrepareCompare(o.scenario, o.sets, items);
  const sim::Scenario scenario = sim::LoadScenario(o.scenario, o.sets);
  sim::OutputDir out(o.out);
  bool interrupted = false;
  const auto rows = sim::RunPreparedCompare(std::move(prepared), out.staging(), o.csv, true,
                                            StopFlag(), &interrupted);
  std::string title = "Controllers on " + scenario.name;
  const std::string note =
      "interrupted by " + StopSignalName() + " after " + std::to_string(rows.size()) + " of " +
      std::to_string(items.empty() ? sim::DefaultCompareList().size() : items.size()) +
      " controller run(s)";
  if (interrupted) title += " (" + note + ")";
  sim::WriteCompareOutputs(rows, title, out.staging());
  out.Commit(sim::CompareOutputNames(), "table.md");
  if (interrupted) throw RunFailure("compare: " + note + "; wrote what exists in " + o.out);
  std::cout << "\n"
            << sim::CompareMarkdown(rows) << "\nwrote " << o.out << "/table.md, " << o.out
            << "/table.csv, " << o.out << "/errors_overlay.svg\n";
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<CompareOptions>();
  auto* sub = root.add_subcommand(
      "compare", "Run several controllers on one scenario: Table-4-style table and error plots");
  sub->add_option("--scenario", o->scenario, "scenario JSON file")->required();
  auto* controllers =
      sub->add_option("--controllers", o->controllers,
                      "comma-separated list of name or name:gain_set (default: rbf_ndo, smc_ndo, "
                      "smc_sign, pd_ndo, fa_smc, ctc and rbf_ndo:paper)");
  sub->add_option("--set", o->sets, "override a scenario field, key.path=value")->take_all();
  AddMaxWorkOption(sub, &o->sets);
  AddScenarioChainOptions(sub, &o->chain);
  sub->add_option("--out", o->out, "output directory")->required();
  sub->add_flag("--csv", o->csv, "also write each controller's log.csv");
  sub->callback([o, controllers] {
    o->controllers_given = controllers->count() > 0;
    SetExitCode(Compare(*o));
  });
});

}  // namespace
}  // namespace armlab::app
