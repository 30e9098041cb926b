#include "app/command.h"

#include <filesystem>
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

void AddChainOptions(CLI::App* sub, std::string* urdf, std::string* base, std::string* tip) {
  sub->add_option("--urdf", *urdf, "URDF file")->default_val(AssetPath("r7f_arm.urdf"));
  sub->add_option("--base", *base, "base link (default: the URDF's root)");
  sub->add_option("--tip", *tip, "tip link (default: the leaf over the most movable joints)");
}

void AddScenarioChainOptions(CLI::App* sub, std::vector<std::string>* sets) {
  sub->add_option_function<std::string>(
      "--urdf",
      [sets](const std::string& v) {
        sets->push_back("urdf=" + std::filesystem::absolute(v).lexically_normal().string());
      },
      "URDF file (overrides the scenario's urdf)");
  sub->add_option_function<std::string>(
      "--base", [sets](const std::string& v) { sets->push_back("base=" + v); },
      "base link (overrides the scenario's base)");
  sub->add_option_function<std::string>(
      "--tip", [sets](const std::string& v) { sets->push_back("tip=" + v); },
      "tip link (overrides the scenario's tip)");
}

void AddAllCommands(CLI::App& root) {
  for (auto& add : Registry()) add(root);
}

}  // namespace armlab::app
