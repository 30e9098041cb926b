// JSON as armlab's input files are read (scenario.cpp): syntax errors, numbers beyond a double
// (1e309), duplicate keys and NUL bytes are ScenarioError naming `what` (the file) and the
// field. For the files read like scenarios (gain sets).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace armlab::sim {

nlohmann::json ParseStrictJson(const std::string& text, const std::string& what);

}  // namespace armlab::sim
