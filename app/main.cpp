// armlab: a desktop lab for the 6-DOF arm of the Seed Noid R7F. `armlab --help` lists the
// subcommands.
#include <iostream>

#include "app/command.h"
#include "engine/model/model.h"

namespace armlab::app {
void AddAllCommands(CLI::App& root);
}

int main(int argc, char** argv) {
  CLI::App root{"armlab: tracking-control lab for the Seed Noid R7F arm"};
  root.require_subcommand(1);
  armlab::app::AddAllCommands(root);
  try {
    root.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = root.exit(e);
    return code == 0 ? 0 : 2;
  } catch (const armlab::ModelError& e) {
    std::cerr << "armlab: " << e.what() << "\n";
    return 2;
  } catch (const armlab::app::InputError& e) {
    std::cerr << "armlab: " << e.what() << "\n";
    return 2;
  } catch (const armlab::app::RunFailure& e) {
    std::cerr << "armlab: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "armlab: error: " << e.what() << "\n";
    return 1;
  }
  return armlab::app::ExitCode();
}
