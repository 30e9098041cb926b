// The kinds and groups of the controllers' gains (control/controller.h: DescribeParams).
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

struct Known {
  const char* name;
  ParamKind kind;
  ParamGroup group;
};

// Prefixes end in '*'.
constexpr Known kKnown[] = {
    {"lambda", ParamKind::kReal, ParamGroup::kSurface},
    {"kv", ParamKind::kReal, ParamGroup::kSurface},
    {"inertia_scale", ParamKind::kBool, ParamGroup::kSurface},
    {"eps_n", ParamKind::kReal, ParamGroup::kRobust},
    {"b_d", ParamKind::kReal, ParamGroup::kRobust},
    {"phi", ParamKind::kReal, ParamGroup::kRobust},
    {"ndo_on", ParamKind::kBool, ParamGroup::kObserver},
    {"ndo_c", ParamKind::kReal, ParamGroup::kObserver},
    {"ndo_method", ParamKind::kEnum, ParamGroup::kObserver},
    {"ndo_*", ParamKind::kReal, ParamGroup::kObserver},
    {"tau_limit", ParamKind::kReal, ParamGroup::kLimits},
    {"nodes", ParamKind::kInt, ParamGroup::kNetworks},
    {"prior", ParamKind::kBool, ParamGroup::kNetworks},
    {"c_min", ParamKind::kReal, ParamGroup::kNetworks},
    {"c_max", ParamKind::kReal, ParamGroup::kNetworks},
    {"width", ParamKind::kReal, ParamGroup::kNetworks},
    {"in_scale", ParamKind::kReal, ParamGroup::kNetworks},
    {"F_*", ParamKind::kReal, ParamGroup::kNetworks},
    {"k_*", ParamKind::kReal, ParamGroup::kNetworks},
    {"fz_*", ParamKind::kReal, ParamGroup::kNetworks},
    {"rbf_*", ParamKind::kReal, ParamGroup::kNetworks},
};

bool Matches(const char* pattern, const std::string& name) {
  const size_t n = std::strlen(pattern);
  if (n > 0 && pattern[n - 1] == '*') return name.compare(0, n - 1, pattern, n - 1) == 0;
  return name == pattern;
}

std::string Format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

}  // namespace

void DescribeParams(std::vector<ParamInfo>* params) {
  for (ParamInfo& p : *params) {
    for (const Known& k : kKnown) {
      if (!Matches(k.name, p.name)) continue;
      if (p.kind == ParamKind::kReal) p.kind = k.kind;
      if (p.group == ParamGroup::kOther) p.group = k.group;
      break;
    }
    if (p.name == "ndo_method" && p.choices.empty()) p.choices = {"exact", "euler"};
    if (p.kind == ParamKind::kEnum && p.choices.empty()) p.kind = ParamKind::kInt;
    if (p.kind == ParamKind::kReal && !p.log_scale) {
      // Two decades or more: a log slider (ImGui's handles a zero minimum).
      p.log_scale = p.min > 0 ? p.max / p.min >= 100.0 : (p.min == 0 && p.max >= 100.0);
    }
    if (p.kind != ParamKind::kReal) p.log_scale = false;
  }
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
