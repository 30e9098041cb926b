// `armlab reproduce --out DIR`: regenerates the paper reproduction report DIR/paper-reproduction.md
// (with its figures under DIR/reproduction/): Table 1 (IK along the spiral: IGDIK, gradient
// normalization, DLS) and Table 4 (Eq. 54 per axis for every controller, both readings of the
// unit) beside the paper's numbers. `armlab reproduce --out docs` rewrites the committed report.
// The measurements and the report's text are app/lab/reproduction.h's; this file is the command.
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "app/command.h"
#include "app/lab/reproduction.h"

namespace armlab::app {
namespace {

using ReproduceOptions = sim::ReproductionOptions;

int Reproduce(const ReproduceOptions& o) {
  const sim::Reproduction r = sim::ComputeReproduction(o);
  const std::string figs = o.out + "/reproduction";
  const std::string doc = o.out + "/paper-reproduction.md";
  std::ofstream f(doc);
  f << sim::ReproductionMarkdown(r);
  if (!f) throw std::runtime_error("cannot write " + doc);
  std::cout << "wrote " << doc << " and " << figs << "/*.svg\n";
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
