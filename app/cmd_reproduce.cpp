// `armlab reproduce --out DIR`: regenerates the paper reproduction report DIR/paper-reproduction.md
// (with its figures under DIR/reproduction/): Table 1 (IK along the spiral: IGDIK, gradient
// normalization, DLS) and Table 4 (Eq. 54 per axis for every controller, both readings of the
// unit) beside the paper's numbers. `armlab reproduce --out docs` rewrites the committed report.
// The measurements and the report's text are app/lab/reproduction.h's; this file is the command.
// The output contract of every command (app/lab/output_dir.h): DIR locked first, the report
// and its figures written into a temporary folder and renamed into place at the end (the
// report last), an earlier reproduction's figures replaced. SIGINT/SIGTERM stop it within an
// IK sample or a tick; the report is one document made of every part, so an interrupted
// reproduction does not rewrite it: the finished parts' figures go to
// DIR/reproduction-interrupted/ with a README saying where it stopped, exit 1.
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "app/command.h"
#include "app/lab/output_dir.h"
#include "app/lab/reference.h"
#include "app/lab/reproduction.h"
#include "app/lab/scenario.h"
#include "app/stop_signal.h"

namespace armlab::app {
namespace {

using ReproduceOptions = sim::ReproductionOptions;

int Reproduce(ReproduceOptions o) {
  CatchStopSignals();
  o.stop = StopFlag();
  if (!o.scenario.empty()) sim::LoadScenario(o.scenario);  // bad input before the folder
  sim::OutputDir out(o.out);
  sim::Reproduction r;
  try {
    r = sim::ComputeReproduction(o, out.staging());
  } catch (const sim::Interrupted& e) {
    // What exists, marked: the finished parts' figures under DIR/reproduction-interrupted/
    // with a README saying where it stopped; the report and DIR/reproduction/ are not touched.
    const std::string note = std::string(e.what()) + " (" + StopSignalName() + ")";
    const std::string kept = out.staging() + "/reproduction-interrupted";
    std::error_code ec;
    std::filesystem::rename(out.staging() + "/reproduction", kept, ec);
    std::filesystem::create_directories(kept, ec);
    sim::WriteTextFile(kept + "/README.md",
                       "# armlab reproduce: " + note +
                           "\n\nThe figures here are those of the parts that finished before the "
                           "signal. The report (paper-reproduction.md) and reproduction/ were not "
                           "rewritten.\n");
    out.Commit({"reproduction-interrupted"}, "reproduction-interrupted");
    throw RunFailure("reproduce: " + note + "; the report is left as it was, the finished " +
                     "parts' figures are in " + o.out + "/reproduction-interrupted");
  }
  sim::WriteTextFile(out.staging() + "/paper-reproduction.md", sim::ReproductionMarkdown(r));
  out.Commit({"paper-reproduction.md", "reproduction", "reproduction-interrupted"},
             "paper-reproduction.md");
  std::cout << "wrote " << o.out << "/paper-reproduction.md and " << o.out
            << "/reproduction/*.svg\n";
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<ReproduceOptions>();
  auto* sub = root.add_subcommand(
      "reproduce", "Regenerate the paper reproduction report (Tables 1 and 4) with its plots");
  sub->add_option("--out", o->out, "output directory (docs rewrites docs/paper-reproduction.md)")
      ->required();
  sub->add_option("--scenario", o->scenario,
                  "scenario (default assets/scenarios/paper_spiral.json)");
  sub->add_option("--ik-iterations", o->ik_iterations,
                  "iteration cap per sample of IGDIK and gradient normalization")
      ->default_val(2000)
      ->check(CLI::Range(1, 1000000));
  sub->callback([o] { SetExitCode(Reproduce(*o)); });
});

}  // namespace
}  // namespace armlab::app
