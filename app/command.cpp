#include "app/command.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <ostream>
#include <sstream>
#include <vector>

namespace armlab::app {
namespace {
std::vector<AddCommand>& Registry() {
  static std::vector<AddCommand> registry;
  return registry;
}
int g_exit_code = 0;
int g_argc = 0;
char** g_argv = nullptr;
}  // namespace

void SetArguments(int argc, char** argv) {
  g_argc = argc;
  g_argv = argv;
}

std::string SelfExe() {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the armlab executable (/proc/self/exe)");
  return p.string();
}

void ExecSibling(const std::string& name) {
  const std::string path = std::filesystem::path(SelfExe()).parent_path() / name;
  std::vector<char*> args{const_cast<char*>(path.c_str())};
  for (int i = 1; i < g_argc; ++i) args.push_back(g_argv[i]);
  args.push_back(nullptr);
  std::fflush(nullptr);
  execv(path.c_str(), args.data());
  throw RunFailure("cannot start " + path + " (" + std::strerror(errno) +
                   "): build it with scripts/build.sh, it is the GUI's executable");
}

Registrar::Registrar(AddCommand add) { Registry().push_back(std::move(add)); }
void SetExitCode(int code) { g_exit_code = code; }
int ExitCode() { return g_exit_code; }
std::string AssetPath(const std::string& relative) {
  return std::string(ARMLAB_SOURCE_DIR) + "/assets/" + relative;
}

void CheckWritten(std::ostream& out, const std::string& path) {
  errno = 0;
  out.flush();
  if (!out) {
    const int err = errno;
    throw RunFailure(path + ": write failed" +
                     (err ? std::string(" (") + std::strerror(err) + ")" : std::string()));
  }
}

void AddChainOptions(CLI::App* sub, std::string* urdf, std::string* base, std::string* tip) {
  sub->add_option("--urdf", *urdf, "URDF file")->default_val(AssetPath("r7f_arm.urdf"));
  sub->add_option("--base", *base, "base link (default: the URDF's root)");
  sub->add_option("--tip", *tip, "tip link (default: the leaf over the most movable joints)");
}

CLI::Validator FiniteIn(double lo, double hi, bool lo_open) {
  char range[96];
  std::snprintf(range, sizeof(range), "%s%g, %g]", lo_open ? "(" : "[", lo, hi);
  const std::string want = range;
  return CLI::Validator(
      [lo, hi, lo_open, want](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        const std::string shown = text.size() > 40 ? text.substr(0, 40) + "..." : text;
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
          return "`" + shown + "` is not a finite number (allowed: " + want + ")";
        if (v < lo || v > hi || (lo_open && v == lo)) return "`" + shown + "` is outside " + want;
        return std::string();
      },
      want);
}

CLI::Validator WholeNumber(std::uint64_t lo, std::uint64_t hi) {
  const std::string want =
      "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, want](std::string& text) -> std::string {
        const std::string shown = text.size() > 40 ? text.substr(0, 40) + "..." : text;
        if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
          return "`" + shown + "` is not " + want;
        errno = 0;
        const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
        if (errno == ERANGE || v < lo || v > hi) return "`" + shown + "` is not " + want;
        return std::string();
      },
      want);
}

void AddMaxWorkOption(CLI::App* sub, std::vector<std::string>* sets) {
  sub->add_option_function<std::string>(
         "--max-work", [sets](const std::string& v) { sets->push_back("max_work=" + v); },
         "work bound of a run in joint-steps (duration x control rate x substeps x joints; "
         "default 1e8, about 200 s of CPU); a run beyond it is refused before it starts")
      ->check(FiniteIn(1.0, 1e15, false));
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
