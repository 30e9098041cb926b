// A controller's tunables, declared once where the controller uses them (its Params()): name,
// kind, group, range, unit, help and, for a choice, the names of its values. The session's
// gain table, `--set gains.NAME=V`, gain-set files, studies, the tuner, the GUI's widgets and
// the Python module all read this declaration; nothing else lists gains.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace armlab::control {

// What a tunable is: a switch (checkbox), a count (int slider), one of named values (combo),
// or a real number (slider; log scale where the range spans decades).
enum class ParamKind : uint8_t { kReal, kBool, kInt, kEnum };
// Where it belongs in the controller's design (the GUI's collapsible headers).
enum class ParamGroup : uint8_t { kOther, kSurface, kRobust, kObserver, kNetworks, kLimits };
const char* ToString(ParamKind kind);    // "real", "bool", "int", "enum"
const char* ToString(ParamGroup group);  // "sliding surface", "robust term", ...

// One tunable: the GUI draws a widget for it, `--set gains.name=value` sets it, gain files
// store it. Made by the declarations below (Real, Switch, Count, Choice).
struct ParamInfo {
  std::string name;  // e.g. "lambda", "kv", "eps_n", "ndo_c"
  double* value;     // into the controller's live gains
  double min, max;
  std::string help;
  bool log_scale = false;    // a real whose range spans two decades or more
  bool needs_reset = false;  // e.g. node count: takes effect at the next Reset()
  ParamKind kind = ParamKind::kReal;
  ParamGroup group = ParamGroup::kOther;
  std::vector<std::string> choices = {};  // kEnum: the names of the values 0, 1, ...
  std::string unit = {};                  // SI unit of a real ("1/s", "N m"), "" for none
};

// The declarations. A real gets a log slider where [min, max] spans two decades or more.
ParamInfo Real(std::string name, double* value, double min, double max, ParamGroup group,
               std::string unit, std::string help, bool needs_reset = false);
ParamInfo Switch(std::string name, double* value, ParamGroup group, std::string help,
                 bool needs_reset = false);
ParamInfo Count(std::string name, double* value, double min, double max, ParamGroup group,
                std::string help, bool needs_reset = false);
ParamInfo Choice(std::string name, double* value, ParamGroup group,
                 std::vector<std::string> choices, std::string help, bool needs_reset = false);

// Reads a value for `p` from text: a bool takes 0/1/true/false, an int an integer, an enum a
// name or an index, a real any finite number. Returns false with *why set when it does not fit
// the kind or the range [min, max].
bool ParseParamValue(const ParamInfo& p, const std::string& text, double* value, std::string* why);
// Checks a numeric value against the kind and range (same messages as ParseParamValue).
bool CheckParamValue(const ParamInfo& p, double value, std::string* why);

}  // namespace armlab::control
