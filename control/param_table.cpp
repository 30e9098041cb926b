// The gain declarations (control/param.h) and the checks of a value against one.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "control/controller.h"

namespace armlab::control {

const char* ToString(ParamKind kind) {
  switch (kind) {
    case ParamKind::kBool:
      return "bool";
    case ParamKind::kInt:
      return "int";
    case ParamKind::kEnum:
      return "enum";
    case ParamKind::kReal:
      break;
  }
  return "real";
}

const char* ToString(ParamGroup group) {
  switch (group) {
    case ParamGroup::kSurface:
      return "sliding surface";
    case ParamGroup::kRobust:
      return "robust term";
    case ParamGroup::kObserver:
      return "observer";
    case ParamGroup::kNetworks:
      return "networks";
    case ParamGroup::kLimits:
      return "limits";
    case ParamGroup::kOther:
      break;
  }
  return "other";
}

namespace {

std::string Format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

}  // namespace

ParamInfo Real(std::string name, double* value, double min, double max, ParamGroup group,
               std::string unit, std::string help, bool needs_reset) {
  ParamInfo p{std::move(name), value, min, max, std::move(help)};
  p.kind = ParamKind::kReal;
  p.group = group;
  p.unit = std::move(unit);
  p.needs_reset = needs_reset;
  // Two decades or more: a log slider (ImGui's handles a zero minimum).
  p.log_scale = min > 0 ? max / min >= 100.0 : (min == 0 && max >= 100.0);
  return p;
}

ParamInfo Switch(std::string name, double* value, ParamGroup group, std::string help,
                 bool needs_reset) {
  ParamInfo p{std::move(name), value, 0.0, 1.0, std::move(help)};
  p.kind = ParamKind::kBool;
  p.group = group;
  p.needs_reset = needs_reset;
  return p;
}

ParamInfo Count(std::string name, double* value, double min, double max, ParamGroup group,
                std::string help, bool needs_reset) {
  ParamInfo p{std::move(name), value, min, max, std::move(help)};
  p.kind = ParamKind::kInt;
  p.group = group;
  p.needs_reset = needs_reset;
  return p;
}

ParamInfo Choice(std::string name, double* value, ParamGroup group,
                 std::vector<std::string> choices, std::string help, bool needs_reset) {
  const double last = choices.empty() ? 0.0 : static_cast<double>(choices.size() - 1);
  ParamInfo p{std::move(name), value, 0.0, last, std::move(help)};
  p.kind = ParamKind::kEnum;
  p.group = group;
  p.choices = std::move(choices);
  p.needs_reset = needs_reset;
  return p;
}

bool CheckParamValue(const ParamInfo& p, double v, std::string* why) {
  if (!std::isfinite(v)) {
    *why = "value is not a finite number";
    return false;
  }
  switch (p.kind) {
    case ParamKind::kBool:
      if (v != 0.0 && v != 1.0) {
        *why = Format("a switch takes 0/1/true/false, not %g", v);
        return false;
      }
      break;
    case ParamKind::kInt:
    case ParamKind::kEnum:
      if (v != std::round(v)) {
        *why = Format(p.kind == ParamKind::kInt ? "an integer is expected, not %g"
                                                : "a name or an index is expected, not %g",
                      v);
        return false;
      }
      break;
    case ParamKind::kReal:
      break;
  }
  if (!(v >= p.min && v <= p.max)) {
    *why = Format("value %g out of range [%g, %g]", v, p.min, p.max);
    return false;
  }
  return true;
}

bool ParseParamValue(const ParamInfo& p, const std::string& text, double* value, std::string* why) {
  if (p.kind == ParamKind::kBool && (text == "true" || text == "false")) {
    *value = text == "true" ? 1.0 : 0.0;
    return true;
  }
  if (p.kind == ParamKind::kEnum) {
    for (size_t i = 0; i < p.choices.size(); ++i) {
      if (p.choices[i] == text) {
        *value = static_cast<double>(i);
        return true;
      }
    }
  }
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size()) {
    if (p.kind == ParamKind::kEnum) {
      std::string names;
      for (const auto& c : p.choices) names += (names.empty() ? "" : ", ") + c;
      *why = "'" + text.substr(0, 60) + "' is none of " + names;
    } else {
      *why = "'" + text.substr(0, 60) + "' is not a " + ToString(p.kind) + " value";
    }
    return false;
  }
  *value = v;
  return CheckParamValue(p, v, why);
}

}  // namespace armlab::control
