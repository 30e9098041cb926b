#include "ui/gui_settings.h"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace armlab::ui {

namespace {

using json = nlohmann::json;
using L = GuiSettingsLimits;

// A value as the message quotes it: short, never throwing on bad UTF-8.
std::string Quote(const json& v) {
  std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Deepest nesting of [ and { outside strings (nlohmann parses deep input, but nothing of
// gui.json is deeper than 3; a bound keeps the parse and its messages small).
int Depth(const std::string& text) {
  int depth = 0, max_depth = 0;
  bool in_string = false, escape = false;
  for (const char c : text) {
    if (in_string) {
      if (escape) {
        escape = false;
      } else if (c == '\\') {
        escape = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      max_depth = std::max(max_depth, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return max_depth;
}

class Checker {
 public:
  explicit Checker(std::vector<std::string>* out) : out_(out) {}

  void Bad(const std::string& field, const std::string& why) {
    if (out_) out_->push_back("gui.json: " + field + ": " + why + "; the default is used");
  }

  std::optional<bool> Bool(const json& v, const std::string& field) {
    if (v.is_boolean()) return v.get<bool>();
    Bad(field, "expected true or false, found " + Quote(v));
    return std::nullopt;
  }

  std::optional<double> Real(const json& v, const std::string& field, double lo, double hi) {
    if (!v.is_number()) {
      Bad(field, "expected a number, found " + Quote(v));
      return std::nullopt;
    }
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi) {
      Bad(field, Quote(v) + " is outside " + Num(lo) + " .. " + Num(hi));
      return std::nullopt;
    }
    return x;
  }

  std::optional<int> Int(const json& v, const std::string& field, int lo, int hi) {
    const std::optional<double> x =
        v.is_number() ? std::optional<double>(v.get<double>()) : std::nullopt;
    if (!x) {
      Bad(field, "expected a whole number, found " + Quote(v));
      return std::nullopt;
    }
    if (!std::isfinite(*x) || *x != std::floor(*x)) {
      Bad(field, "expected a whole number, found " + Quote(v));
      return std::nullopt;
    }
    if (*x < lo || *x > hi) {
      Bad(field, Quote(v) + " is outside " + std::to_string(lo) + " .. " + std::to_string(hi));
      return std::nullopt;
    }
    return static_cast<int>(*x);
  }

  std::optional<std::string> Text(const json& v, const std::string& field, size_t max_len) {
    if (!v.is_string()) {
      Bad(field, "expected a string, found " + Quote(v));
      return std::nullopt;
    }
    const std::string s = v.get<std::string>();
    if (s.size() > max_len) {
      Bad(field, "longer than " + std::to_string(max_len) + " characters");
      return std::nullopt;
    }
    for (const unsigned char c : s) {
      if (c < 0x20 || c == 0x7f) {
        Bad(field, "contains a control character");
        return std::nullopt;
      }
    }
    return s;
  }

 private:
  std::vector<std::string>* out_;
};

void ParseScope(Checker& c, const json& s, const std::string& field, GuiScopeSettings* out) {
  if (!s.is_object()) {
    c.Bad(field, "expected an object, found " + Quote(s));
    return;
  }
  for (const auto& [key, v] : s.items()) {
    const std::string f = field + "." + key;
    if (key == "autoscale") {
      out->autoscale = c.Bool(v, f);
    } else if (key == "visible") {
      if (!v.is_array() || v.size() > L::kMaxSeries) {
        c.Bad(f, "expected an array of at most " + std::to_string(L::kMaxSeries) +
                     " true/false, found " + Quote(v));
        continue;
      }
      for (size_t k = 0; k < v.size(); ++k)
        out->visible.push_back(c.Bool(v[k], f + "[" + std::to_string(k) + "]"));
    } else if (key != "min" && key != "max") {
      c.Bad(f, "unknown field (ignored)");
    }
  }
  // The fixed range: both ends finite, within +-kMaxRange, min < max by more than float
  // resolution (the scope divides by the span and steps its grid by it).
  const bool has_min = s.contains("min"), has_max = s.contains("max");
  if (!has_min && !has_max) return;
  // (NaN for a missing or refused end: GCC's maybe-uninitialized misreads optionals here.)
  const double nan = std::nan("");
  const double lo =
      has_min ? c.Real(s["min"], field + ".min", -L::kMaxRange, L::kMaxRange).value_or(nan) : nan;
  const double hi =
      has_max ? c.Real(s["max"], field + ".max", -L::kMaxRange, L::kMaxRange).value_or(nan) : nan;
  if (std::isnan(lo) || std::isnan(hi)) {
    if (has_min != has_max) c.Bad(field, "a fixed range needs both min and max");
    if (out->autoscale == false) out->autoscale.reset();  // no range to hold: autoscale
    return;
  }
  const double span = hi - lo, level = std::max(std::fabs(lo), std::fabs(hi));
  if (!(span > 1e-5 * std::max(level, 1e-6))) {
    c.Bad(field, "min " + Num(lo) + " must be below max " + Num(hi) +
                     " (by more than 1e-5 of their size)");
    if (out->autoscale == false) out->autoscale.reset();
    return;
  }
  out->min = static_cast<float>(lo);
  out->max = static_cast<float>(hi);
}

void ParseGains(Checker& c, const json& g, GuiSettings* out) {
  if (!g.is_object()) {
    c.Bad("gains", "expected an object of controllers, found " + Quote(g));
    return;
  }
  if (g.size() > L::kMaxGainSets) {
    c.Bad("gains", "more than " + std::to_string(L::kMaxGainSets) + " controllers");
    return;
  }
  for (const auto& [controller, set] : g.items()) {
    const std::string f = "gains." + controller;
    if (controller.empty() || controller.size() > L::kMaxName) {
      c.Bad("gains", "a controller name is empty or longer than " + std::to_string(L::kMaxName));
      continue;
    }
    if (!set.is_object() || set.size() > L::kMaxGains) {
      c.Bad(f, "expected an object of at most " + std::to_string(L::kMaxGains) + " gains, found " +
                   Quote(set));
      continue;
    }
    auto& gains = out->gains[controller];
    for (const auto& [name, v] : set.items()) {
      if (name.empty() || name.size() > L::kMaxName) {
        c.Bad(f, "a gain name is empty or longer than " + std::to_string(L::kMaxName));
        continue;
      }
      // The controller clamps into its own range; here only a finite number of sane size.
      if (const auto x = c.Real(v, f + "." + name, -1e12, 1e12)) gains[name] = *x;
    }
  }
}

}  // namespace

GuiSettings ParseGuiSettings(const std::string& text, std::vector<std::string>* messages) {
  GuiSettings out;
  Checker c(messages);
  auto whole = [&](const std::string& why) {
    if (messages) messages->push_back("gui.json: " + why + "; every setting is at its default");
  };
  if (text.find('\0') != std::string::npos) {
    whole("contains a NUL byte (not a text file)");
    return out;
  }
  if (Depth(text) > 8) {
    whole("nested deeper than 8 levels (gui.json has 3)");
    return out;
  }
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    std::string what = e.what();
    if (what.size() > 200) what = what.substr(0, 200) + "...";
    whole("not valid JSON (" + what + ")");
    return out;
  } catch (const std::exception& e) {
    whole(std::string("cannot be parsed (") + e.what() + ")");
    return out;
  }
  if (!j.is_object()) {
    whole("expected an object {...}, found " + Quote(j));
    return out;
  }
  for (const auto& [key, v] : j.items()) {
    if (key == "plot_window_s") {
      out.plot_window_s = c.Real(v, key, L::kMinWindowS, L::kMaxWindowS);
    } else if (key == "plot_columns") {
      out.plot_columns = c.Int(v, key, 1, L::kMaxColumns);
    } else if (key == "scope_joint") {
      out.scope_joint = c.Int(v, key, 0, L::kMaxScopeJoint);
    } else if (key == "scopes") {
      if (!v.is_array() || v.size() > L::kMaxScopes) {
        c.Bad(key, "expected an array of at most " + std::to_string(L::kMaxScopes) +
                       " scopes, found " + Quote(v));
        continue;
      }
      out.scopes.resize(v.size());
      for (size_t i = 0; i < v.size(); ++i)
        ParseScope(c, v[i], "scopes[" + std::to_string(i) + "]", &out.scopes[i]);
    } else if (key == "vsync") {
      out.vsync = c.Bool(v, key);
    } else if (key == "fps_cap") {
      out.fps_cap = c.Int(v, key, L::kMinFpsCap, L::kMaxFpsCap);
    } else if (key == "rtf") {
      out.rtf = c.Real(v, key, L::kMinRtf, L::kMaxRtf);
    } else if (key == "loop") {
      out.loop = c.Bool(v, key);
    } else if (key == "restore_gains") {
      out.restore_gains = c.Bool(v, key);
    } else if (key == "show_path") {
      out.show_path = c.Bool(v, key);
    } else if (key == "show_trace") {
      out.show_trace = c.Bool(v, key);
    } else if (key == "show_body_frames") {
      out.show_body_frames = c.Bool(v, key);
    } else if (key == "show_grid") {
      out.show_grid = c.Bool(v, key);
    } else if (key == "welcome_seen") {
      out.welcome_seen = c.Bool(v, key);
    } else if (key == "last_scenario") {
      out.last_scenario = c.Text(v, key, L::kMaxPath);
    } else if (key == "ui_scale") {
      out.ui_scale = c.Real(v, key, L::kMinUiScale, L::kMaxUiScale);
    } else if (key == "plots_share") {
      out.plots_share = c.Real(v, key, L::kMinPlotsShare, L::kMaxPlotsShare);
    } else if (key == "controls_width") {
      out.controls_width = c.Real(v, key, 0.0, L::kMaxControlsWidth);
    } else if (key == "window") {
      if (!v.is_array() || v.size() != 4) {
        c.Bad(key, "expected [x, y, w, h], found " + Quote(v));
        continue;
      }
      const auto x = c.Int(v[0], "window[0] (x)", -L::kMaxWindowPos, L::kMaxWindowPos);
      const auto y = c.Int(v[1], "window[1] (y)", -L::kMaxWindowPos, L::kMaxWindowPos);
      const auto w = c.Int(v[2], "window[2] (w)", L::kMinWindowW, L::kMaxWindowSize);
      const auto h = c.Int(v[3], "window[3] (h)", L::kMinWindowH, L::kMaxWindowSize);
      if (x && y && w && h) out.window = std::array<int, 4>{*x, *y, *w, *h};
    } else if (key == "gains") {
      ParseGains(c, v, &out);
    } else if (key == "camera") {
      if (!v.is_object()) {
        c.Bad(key, "expected an object, found " + Quote(v));
        continue;
      }
      for (const auto& [ck, cv] : v.items()) {
        const std::string f = "camera." + ck;
        if (ck == "azimuth") {
          out.camera_azimuth = c.Real(cv, f, -L::kMaxAzimuth, L::kMaxAzimuth);
        } else if (ck == "elevation") {
          out.camera_elevation = c.Real(cv, f, -L::kMaxElevation, L::kMaxElevation);
        } else if (ck == "distance") {
          out.camera_distance = c.Real(cv, f, L::kMinCameraDistance, L::kMaxCameraDistance);
        } else {
          c.Bad(f, "unknown field (ignored)");
        }
      }
    } else {
      c.Bad(key, "unknown field (ignored)");
    }
  }
  return out;
}

GuiSettings ReadGuiSettings(const std::string& path, std::vector<std::string>* messages,
                            bool* problem) {
  *problem = false;
  auto refuse = [&](const std::string& why) {
    *problem = true;
    if (messages) messages->push_back(path + ": " + why + "; every setting is at its default");
    return GuiSettings{};
  };
  struct stat st {};
  if (lstat(path.c_str(), &st) != 0) return {};  // none yet: a first start
  if (S_ISLNK(st.st_mode) && stat(path.c_str(), &st) != 0)
    return refuse("a symbolic link to nothing");
  if (S_ISFIFO(st.st_mode)) return refuse("a FIFO, not a regular file (not read)");
  if (S_ISDIR(st.st_mode)) return refuse("a directory, not a regular file");
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode))
    return refuse("a device, not a regular file (not read)");
  if (!S_ISREG(st.st_mode)) return refuse("not a regular file (not read)");
  if (static_cast<size_t>(st.st_size) > L::kMaxFileBytes)
    return refuse(std::to_string(st.st_size) + " bytes, over the " +
                  std::to_string(L::kMaxFileBytes) + "-byte limit (not read)");
  std::ifstream f(path, std::ios::binary);
  if (!f) return refuse("cannot be read");
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) return refuse("cannot be read");
  const size_t before = messages ? messages->size() : 0;
  std::vector<std::string> local;
  GuiSettings s = ParseGuiSettings(ss.str(), messages ? messages : &local);
  *problem = (messages ? messages->size() : local.size()) > before;
  return s;
}

}  // namespace armlab::ui
