// Subcommand registry of the `armlab` executable. Each app/cmd_*.cpp adds its subcommand with
// a static Registrar; main() builds the CLI from every registrar.
//
// Exit codes: 0 success, 1 a run or a check failed, 2 bad usage or bad input. Throw InputError
// (or armlab::ModelError) for bad input, RunFailure for a failed run; messages go to stderr.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace armlab::app {

class InputError : public std::runtime_error {  // exit code 2
 public:
  using std::runtime_error::runtime_error;
};

class RunFailure : public std::runtime_error {  // exit code 1
 public:
  using std::runtime_error::runtime_error;
};

using AddCommand = std::function<void(CLI::App& root)>;

struct Registrar {
  explicit Registrar(AddCommand add);
};

// Parses and runs one command line (argv[0]: the program) as `armlab` does (main.cpp): the exit
// code, the errors on stderr. The study workers (study_workers.h) run their points through it.
int RunCommandLine(int argc, char** argv);

// Subcommand callbacks set the process exit code through this (default 0).
void SetExitCode(int code);
int ExitCode();

// The --urdf, --base and --tip options that pick a chain (defaults: the paper's arm, the URDF's
// root, the leaf over the most movable joints), shared by every subcommand that loads a model.
void AddChainOptions(CLI::App* sub, std::string* urdf, std::string* base, std::string* tip);

// Throws RunFailure (exit 1) naming `path` and the system error when the stream failed
// (a full disk, an I/O error): call after the last write, before reporting success.
void CheckWritten(std::ostream& out, const std::string& path);
// A CLI11 check for a finite number in [lo, hi] ((lo, hi] when lo_open): rejects nan, inf and
// absurd values (CLI11's Range lets nan and inf through) with a message CLI11 prefixes with the
// option's name (exit 2). The range shows in --help.
CLI::Validator FiniteIn(double lo, double hi, bool lo_open);
// A CLI11 check for a whole number in [lo, hi] written as decimal digits only: "-1" (which
// CLI11 reads as 2^64 - 1 into an unsigned), "18446744073709551616" (beyond 64 bits), "1e3",
// "+1" and "0x10" are refused, naming the range (exit 2).
CLI::Validator WholeNumber(std::uint64_t lo, std::uint64_t hi);
// --max-work N for subcommands that load a scenario: the work bound of each run (scenario.h
// CheckWorkBound), pushed as --set max_work=N.
void AddMaxWorkOption(CLI::App* sub, std::vector<std::string>* sets);
// The same three options for subcommands that load a scenario: each given one overrides the
// scenario's urdf / base / tip field (as --set urdf=... would; the path made absolute first).
void AddScenarioChainOptions(CLI::App* sub, std::vector<std::string>* sets);

// The path of the running executable (/proc/self/exe; throws when it cannot be read).
std::string SelfExe();
// main() keeps its arguments here; ExecSibling replaces the process by the executable `name`
// in SelfExe()'s directory with the same arguments (argv[0] its path). It returns only by
// throwing (RunFailure, exit 1) naming the file and the system's reason.
void SetArguments(int argc, char** argv);
[[noreturn]] void ExecSibling(const std::string& name);

// Absolute path of a file in the source tree's assets/ (for defaults such as the arm URDF).
std::string AssetPath(const std::string& relative);

}  // namespace armlab::app
