#include "app/command.h"

#include <vector>

namespace armlab::app {
namespace {
std::vector<AddCommand>& Registry() {
  static std::vector<AddCommand> registry;
  return registry;
}
int g_exit_code = 0;
}  // namespace

Registrar::Registrar(AddCommand add) { Registry().push_back(std::move(add)); }
void SetExitCode(int code) { g_exit_code = code; }
int ExitCode() { return g_exit_code; }
std::string AssetPath(const std::string& relative) {
  return std::string(ARMLAB_SOURCE_DIR) + "/assets/" + relative;
}

void AddAllCommands(CLI::App& root) {
  for (auto& add : Registry()) add(root);
}

}  // namespace armlab::app
