#include "app/lab/scenario.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "app/lab/metrics.h"
#include "app/lab/strict_json.h"
#include "engine/model/input_file.h"
#include "engine/model/r7_mapping.h"

namespace armlab::sim {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// At most `max` characters of a value echoed in a message (a 100 KB value stays readable).
std::string Cut(const std::string& s, size_t max = 120) {
  if (s.size() <= max) return s;
  return s.substr(0, max) + "... (" + std::to_string(s.size()) + " characters)";
}

// The offset of the first byte of `s` that is not part of well-formed UTF-8 (overlong forms,
// surrogates and code points past U+10FFFF included), npos when it is all UTF-8. Names and
// descriptions go into metrics.json, whose writer takes only UTF-8.
size_t BadUtf8(const std::string& s) {
  const auto* b = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  for (size_t i = 0; i < n;) {
    const unsigned c = b[i];
    size_t len = c < 0x80           ? 1
                 : (c >> 5) == 0x6  ? 2
                 : (c >> 4) == 0xE  ? 3
                 : (c >> 3) == 0x1E ? 4
                                    : 0;
    if (len == 0 || i + len > n) return i;
    unsigned cp = len == 1 ? c : len == 2 ? c & 0x1F : len == 3 ? c & 0x0F : c & 0x07;
    for (size_t k = 1; k < len; ++k) {
      if ((b[i + k] & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (b[i + k] & 0x3F);
    }
    const unsigned min = len == 1 ? 0 : len == 2 ? 0x80 : len == 3 ? 0x800 : 0x10000;
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i;
    i += len;
  }
  return std::string::npos;
}

// `s` with every byte that is not UTF-8 replaced by U+FFFD (a name taken from a file name).
std::string ToUtf8(const std::string& s) {
  std::string out;
  std::string rest = s;
  for (size_t bad; (bad = BadUtf8(rest)) != std::string::npos;) {
    out += rest.substr(0, bad) + "\xEF\xBF\xBD";
    rest = rest.substr(bad + 1);
  }
  return out + rest;
}

// Tracks the field path while nlohmann parses, to reject duplicate keys (the last one would
// silently win) and to name the field of a value the parser itself rejects (1e309).
class PathTracker {
 public:
  struct Level {
    bool array = false;
    size_t index = 0;
    std::string key;
    std::set<std::string> keys;
  };

  // The path of the current value; without_last: of the innermost object or array itself.
  std::string Path(bool without_last = false) const {
    std::string p;
    const size_t n = levels_.size() - (without_last && !levels_.empty() ? 1 : 0);
    for (size_t i = 0; i < n; ++i) {
      const Level& l = levels_[i];
      if (l.array)
        p += "[" + std::to_string(l.index) + "]";
      else if (!l.key.empty())
        p += (p.empty() ? "" : ".") + l.key;
    }
    return p;
  }

  // Returns a message when the document must be rejected.
  std::string Event(json::parse_event_t e, const json& parsed) {
    using E = json::parse_event_t;
    switch (e) {
      case E::object_start:
      case E::array_start:
        levels_.push_back(Level{e == E::array_start, 0, {}, {}});
        break;
      case E::key: {
        Level& top = levels_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second) {
          const std::string where = Path(true);
          return (where.empty() ? "" : "in '" + Cut(where, 200) + "': ") + "duplicate key '" +
                 Cut(top.key) + "'";
        }
        break;
      }
      case E::object_end:
      case E::array_end:
        if (!levels_.empty()) levels_.pop_back();
        Next();
        break;
      case E::value:
        Next();
        break;
    }
    return {};
  }

 private:
  void Next() {
    if (!levels_.empty() && levels_.back().array) ++levels_.back().index;
  }
  std::vector<Level> levels_;
};

// Parses JSON text; errors (syntax, numbers beyond double such as 1e309, duplicate keys) are
// ScenarioError naming `what` (the file or the --set item) and the field.
json ParseJson(const std::string& text, const std::string& what) {
  // nlohmann's parser stops at a NUL as at the end: what follows would be ignored.
  if (const auto nul = text.find('\0'); nul != std::string::npos) {
    throw ScenarioError(what + ": not valid JSON: a NUL byte at offset " + std::to_string(nul) +
                        " (JSON text has none)");
  }
  PathTracker tracker;
  std::string duplicate;
  json doc;
  try {
    doc = json::parse(text, [&](int, json::parse_event_t e, json& parsed) {
      if (duplicate.empty()) duplicate = tracker.Event(e, parsed);
      return true;
    });
  } catch (const json::exception& e) {
    const std::string path = tracker.Path();
    std::string msg = e.what();
    if (e.id == 406) msg = "number out of the range of a double (" + msg + ")";
    throw ScenarioError(what + (path.empty() ? "" : ": field '" + Cut(path, 200) + "'") +
                        ": not valid JSON: " + Cut(msg, 300));
  }
  if (!duplicate.empty()) {
    throw ScenarioError(what + ": " + duplicate + " (each key at most once)");
  }
  return doc;
}

}  // namespace

nlohmann::json ParseStrictJson(const std::string& text, const std::string& what) {
  return ParseJson(text, what);
}

namespace {

// Walks the JSON with the field path of every value, so that each error names file and field.
class Reader {
 public:
  Reader(const std::string& file, int dof) : file_(file), dof_(dof) {}

  [[noreturn]] void Fail(const std::string& path, const std::string& what) const {
    throw ScenarioError(Cut(file_, 300) + ": field '" + Cut(path, 200) + "': " + Cut(what, 600));
  }

  static std::string Join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

  static const char* TypeName(const json& v) {
    if (v.is_number()) return "a number";
    if (v.is_string()) return "a string";
    if (v.is_boolean()) return "a boolean";
    if (v.is_array()) return "an array";
    if (v.is_object()) return "an object";
    return "null";
  }

  void Object(const json& v, const std::string& path, const std::set<std::string>& known) const {
    if (!v.is_object())
      Fail(path.empty() ? "(top level)" : path,
           std::string("expected an object, found ") + TypeName(v));
    for (auto it = v.begin(); it != v.end(); ++it) {
      if (!known.count(it.key())) {
        std::string list;
        for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
        Fail(Join(path, Cut(it.key(), 60)), "unknown field (known here: " + list + ")");
      }
    }
  }

  double Number(const json& v, const std::string& path, double lo, double hi,
                bool lo_open = false) const {
    if (!v.is_number()) Fail(path, std::string("expected a number, found ") + TypeName(v));
    const double x = v.get<double>();
    if (!std::isfinite(x)) Fail(path, "not a finite number");
    if (x < lo || x > hi || (lo_open && x == lo)) {
      std::ostringstream os;
      os << "value " << x << " out of range " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      Fail(path, os.str());
    }
    return x;
  }

  int Integer(const json& v, const std::string& path, int lo, int hi) const {
    const double x = Number(v, path, lo, hi);
    if (x != std::floor(x)) Fail(path, "expected an integer");
    return static_cast<int>(x);
  }

  bool Bool(const json& v, const std::string& path) const {
    if (!v.is_boolean()) Fail(path, std::string("expected true or false, found ") + TypeName(v));
    return v.get<bool>();
  }

  std::string String(const json& v, const std::string& path,
                     const std::vector<std::string>& allowed = {}) const {
    if (!v.is_string()) Fail(path, std::string("expected a string, found ") + TypeName(v));
    std::string s = v.get<std::string>();
    if (!allowed.empty()) {
      bool ok = false;
      std::string list;
      for (const auto& a : allowed) {
        ok = ok || a == s;
        list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
      }
      if (!ok) Fail(path, "\"" + Cut(s, 60) + "\" is not one of " + list);
    }
    return s;
  }

  Eigen::Vector3d Vec3(const json& v, const std::string& path, double lo, double hi) const {
    if (!v.is_array() || v.size() != 3) Fail(path, "expected an array of 3 numbers");
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) out[i] = Number(v[i], path + "[" + std::to_string(i) + "]", lo, hi);
    return out;
  }

  // A number (the same for every joint) or an array with one number per joint.
  Eigen::VectorXd PerJoint(const json& v, const std::string& path, double lo, double hi) const {
    if (v.is_array()) {
      if (static_cast<int>(v.size()) != dof_) {
        Fail(path, "expected " + std::to_string(dof_) + " values (one per joint), found " +
                       std::to_string(v.size()));
      }
      Eigen::VectorXd out(dof_);
      for (int i = 0; i < dof_; ++i) {
        out[i] = Number(v[static_cast<size_t>(i)], path + "[" + std::to_string(i) + "]", lo, hi);
      }
      return out;
    }
    return Eigen::VectorXd::Constant(dof_, Number(v, path, lo, hi));
  }

  int dof() const { return dof_; }

 private:
  std::string file_;
  int dof_;
};

// "a.b.c=value" into the JSON document (objects created as needed; value read as JSON when it
// parses, as a string otherwise).
void ApplyOverride(json& doc, const std::string& file, const std::string& item) {
  const auto eq = item.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ScenarioError(file + ": --set '" + Cut(item) + "': expected key.path=value");
  }
  std::string key = item.substr(0, eq);
  const std::string text = item.substr(eq + 1);
  if (key.rfind("gains.", 0) == 0) key = "controller." + key;
  // A JSON value, or a string when the text is not JSON; numbers beyond a double (1e309) and
  // duplicate keys are errors rather than strings.
  json value;
  if (json::accept(text)) {
    value = ParseJson(text, file + ": --set '" + Cut(item) + "'");
  } else {
    // Text strtod reads whole but JSON does not ("1.", "01", ".5", "+1", "0x10", "nan",
    // "1e309"): a number meant, said how to write it.
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text.c_str(), &end);
    if (!text.empty() && end == text.c_str() + text.size()) {
      const std::string where = file + ": --set '" + Cut(item) + "': field '" + Cut(key) + "': ";
      if (std::isinf(v) && errno == ERANGE)
        throw ScenarioError(where + "number out of the range of a double");
      if (!std::isfinite(v)) throw ScenarioError(where + "not a finite number");
      char exact[40];
      std::snprintf(exact, sizeof exact, "%.17g", v);
      throw ScenarioError(where + "'" + Cut(text) + "' is not a JSON number (JSON has no '+', " +
                          "leading zeros, '.5', '1.' or hex); write " + exact);
    }
    value = text;
  }
  json* node = &doc;
  std::string path;
  size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
    if (part.empty()) throw ScenarioError(file + ": --set '" + Cut(item) + "': empty key");
    path = Reader::Join(path, part);
    if (!node->is_object()) {
      throw ScenarioError(file + ": --set '" + Cut(item) + "': field '" + Cut(path) +
                          "' is inside a value that is not an object");
    }
    if (dot == std::string::npos) {
      (*node)[part] = value;
      break;
    }
    node = &(*node)[part];
    if (node->is_null()) *node = json::object();
    start = dot + 1;
  }
}

Waypoint ReadWaypoint(const Reader& rd, const json& v, const std::string& path, bool joint) {
  Waypoint w;
  if (joint) {
    rd.Object(v, path, {"time_s", "q_rad"});
    if (!v.contains("q_rad")) rd.Fail(path + ".q_rad", "missing (joint waypoints need q_rad)");
    if (!v["q_rad"].is_array()) rd.Fail(path + ".q_rad", "expected an array of joint angles");
    w.q_rad = rd.PerJoint(v["q_rad"], path + ".q_rad", -100.0, 100.0);
  } else {
    rd.Object(v, path, {"time_s", "position_m", "rpy_deg"});
    if (!v.contains("position_m")) rd.Fail(path + ".position_m", "missing");
    w.position_m = rd.Vec3(v["position_m"], path + ".position_m", -10.0, 10.0);
    if (v.contains("rpy_deg")) w.rpy_deg = rd.Vec3(v["rpy_deg"], path + ".rpy_deg", -360, 360);
  }
  if (!v.contains("time_s")) rd.Fail(path + ".time_s", "missing");
  w.time_s = rd.Number(v["time_s"], path + ".time_s", 0.0, 1e6);
  return w;
}

void ReadTrajectory(const Reader& rd, const json& v, TrajectorySpec& tr) {
  const std::string path = "trajectory";
  rd.Object(
      v, path,
      {"type", "center_m", "radius_m", "omega_rad_s", "rise_m_s", "rpy_deg", "waypoints", "loop"});
  std::string type = "spiral";
  if (v.contains("type"))
    type = rd.String(v["type"], path + ".type", {"spiral", "cartesian", "joint"});
  tr.kind = type == "spiral"      ? TrajectorySpec::Kind::kSpiral
            : type == "cartesian" ? TrajectorySpec::Kind::kCartesian
                                  : TrajectorySpec::Kind::kJoint;
  if (v.contains("center_m")) tr.center_m = rd.Vec3(v["center_m"], path + ".center_m", -10, 10);
  if (v.contains("radius_m")) tr.radius_m = rd.Number(v["radius_m"], path + ".radius_m", 0, 10);
  if (v.contains("omega_rad_s")) {
    tr.omega_rad_s = rd.Number(v["omega_rad_s"], path + ".omega_rad_s", -1000, 1000);
  }
  if (v.contains("rise_m_s")) tr.rise_m_s = rd.Number(v["rise_m_s"], path + ".rise_m_s", -10, 10);
  if (v.contains("rpy_deg")) tr.rpy_deg = rd.Vec3(v["rpy_deg"], path + ".rpy_deg", -360, 360);
  if (v.contains("loop")) tr.loop = rd.Bool(v["loop"], path + ".loop");
  const bool waypoints = tr.kind != TrajectorySpec::Kind::kSpiral;
  if (v.contains("waypoints")) {
    if (!waypoints) rd.Fail(path + ".waypoints", "only for type \"cartesian\" or \"joint\"");
    if (!v["waypoints"].is_array()) rd.Fail(path + ".waypoints", "expected an array");
    for (size_t i = 0; i < v["waypoints"].size(); ++i) {
      const std::string wp = path + ".waypoints[" + std::to_string(i) + "]";
      tr.waypoints.push_back(
          ReadWaypoint(rd, v["waypoints"][i], wp, tr.kind == TrajectorySpec::Kind::kJoint));
      if (i == 0 && tr.waypoints[0].time_s != 0.0)
        rd.Fail(wp + ".time_s", "the first waypoint is at 0");
      if (i > 0 && tr.waypoints[i].time_s <= tr.waypoints[i - 1].time_s) {
        rd.Fail(wp + ".time_s", "waypoint times must increase strictly");
      }
    }
  }
  if (waypoints && tr.waypoints.size() < 2)
    rd.Fail(path + ".waypoints", "at least 2 waypoints needed");
}

void ReadDisturbances(const Reader& rd, const json& v, Disturbances& d) {
  const std::string path = "disturbances";
  rd.Object(v, path,
            {"friction", "joint_torque", "ee_force_step", "impulse", "held_force_N",
             "torque_noise_Nm", "q_noise_rad", "seed"});
  if (v.contains("friction")) {
    const json& f = v["friction"];
    const std::string p = path + ".friction";
    rd.Object(f, p, {"coulomb_Nm", "viscous_Nms"});
    if (f.contains("coulomb_Nm"))
      d.coulomb_Nm = rd.PerJoint(f["coulomb_Nm"], p + ".coulomb_Nm", 0, 1e3);
    if (f.contains("viscous_Nms"))
      d.viscous_Nms = rd.PerJoint(f["viscous_Nms"], p + ".viscous_Nms", 0, 1e3);
  }
  if (v.contains("joint_torque")) {
    const json& f = v["joint_torque"];
    const std::string p = path + ".joint_torque";
    rd.Object(f, p, {"amplitude_Nm", "frequency_rad_s", "phase_rad"});
    if (f.contains("amplitude_Nm"))
      d.tau_amp_Nm = rd.PerJoint(f["amplitude_Nm"], p + ".amplitude_Nm", -1e3, 1e3);
    if (f.contains("frequency_rad_s")) {
      d.tau_freq_rad_s = rd.PerJoint(f["frequency_rad_s"], p + ".frequency_rad_s", 0, 1e4);
    }
    if (f.contains("phase_rad"))
      d.tau_phase_rad = rd.PerJoint(f["phase_rad"], p + ".phase_rad", -100, 100);
  }
  if (v.contains("ee_force_step")) {
    const json& f = v["ee_force_step"];
    const std::string p = path + ".ee_force_step";
    rd.Object(f, p, {"magnitude_N", "direction", "start_s", "duration_s"});
    if (f.contains("magnitude_N"))
      d.force_step.magnitude_N = rd.Number(f["magnitude_N"], p + ".magnitude_N", 0, 1e4);
    if (f.contains("direction")) {
      if (f["direction"].is_string()) {
        rd.String(f["direction"], p + ".direction", {"gravity"});
        d.force_step.along_gravity = true;
      } else {
        const Eigen::Vector3d dir = rd.Vec3(f["direction"], p + ".direction", -1e3, 1e3);
        if (dir.norm() < 1e-12) rd.Fail(p + ".direction", "zero vector");
        d.force_step.direction = dir.normalized();
        d.force_step.along_gravity = false;
      }
    }
    if (f.contains("start_s"))
      d.force_step.start_s = rd.Number(f["start_s"], p + ".start_s", 0, 1e6);
    if (f.contains("duration_s")) {
      d.force_step.duration_s =
          f["duration_s"].is_null() ? kInf : rd.Number(f["duration_s"], p + ".duration_s", 0, 1e6);
    }
  }
  if (v.contains("impulse")) {
    const json& f = v["impulse"];
    const std::string p = path + ".impulse";
    rd.Object(f, p, {"time_s", "impulse_Ns"});
    if (f.contains("time_s")) d.impulse.time_s = rd.Number(f["time_s"], p + ".time_s", 0, 1e6);
    if (f.contains("impulse_Ns"))
      d.impulse.impulse_Ns = rd.Vec3(f["impulse_Ns"], p + ".impulse_Ns", -1e3, 1e3);
    if (d.impulse.time_s < 0) rd.Fail(p + ".time_s", "missing (when is the impulse applied?)");
  }
  if (v.contains("held_force_N"))
    d.held_force_N = rd.Vec3(v["held_force_N"], path + ".held_force_N", -1e4, 1e4);
  if (v.contains("torque_noise_Nm"))
    d.torque_noise_Nm = rd.Number(v["torque_noise_Nm"], path + ".torque_noise_Nm", 0, 1e3);
  if (v.contains("q_noise_rad"))
    d.q_noise_rad = rd.Number(v["q_noise_rad"], path + ".q_noise_rad", 0, 10);
  if (v.contains("seed"))
    d.seed = static_cast<unsigned>(rd.Integer(v["seed"], path + ".seed", 0, 2147483647));
}

}  // namespace

std::string DefaultUrdf() { return std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf"; }

ArmModel LoadScenarioModel(const Scenario& scenario) {
  ArmModel model = LoadUrdf(scenario.urdf, LoadOptions{scenario.base, scenario.tip});
  if (scenario.gravity == "-z0") {
    model.gravity = R7Mapping::NaiveGravity();
  } else if (scenario.gravity == "derived") {
    model.gravity = R7Mapping::Fitted().Gravity();
  }
  return model;
}

namespace {

// name, description, urdf (checked to exist), base, tip; returns the arm's dof, which decides
// the size of the per-joint fields.
constexpr const char* kPaperArmRobot = "r7f_arm";

int ReadArm(const Reader& top, const json& doc, const std::string& file,
            const std::string& base_dir, Scenario& s) {
  // Names and descriptions are checked here, before any work: metrics.json carries them.
  s.name = ToUtf8(fs::path(file).stem().string());  // a file name's bytes, made readable
  for (const char* field : {"name", "description"}) {
    if (!doc.contains(field)) continue;
    const std::string text = top.String(doc[field], field);
    const size_t bad = BadUtf8(text);
    if (bad != std::string::npos) {
      char why[96];
      std::snprintf(why, sizeof why, "not UTF-8 text (byte 0x%02X at offset %zu)",
                    static_cast<unsigned char>(text[bad]), bad);
      top.Fail(field, why);
    }
    (std::string(field) == "name" ? s.name : s.description) = text;
  }
  s.urdf = DefaultUrdf();
  if (doc.contains("urdf")) {
    fs::path u = top.String(doc["urdf"], "urdf");
    if (u.is_relative()) u = fs::path(base_dir) / u;
    s.urdf = u.lexically_normal().string();
  }
  {
    std::error_code ec;
    const auto st = fs::status(s.urdf, ec);
    if (ec && ec != std::errc::no_such_file_or_directory)
      top.Fail("urdf", Cut(s.urdf) + ": " + ec.message());
    if (!fs::exists(st)) top.Fail("urdf", "file not found: " + Cut(s.urdf));
    if (fs::is_directory(st)) top.Fail("urdf", Cut(s.urdf) + " is a directory, not a URDF file");
  }
  if (doc.contains("base")) s.base = top.String(doc["base"], "base");
  if (doc.contains("tip")) s.tip = top.String(doc["tip"], "tip");
  // The dof decides the size of the per-joint fields. URDF errors name the scenario too.
  int dof = 0;
  try {
    const ArmModel arm = LoadUrdf(s.urdf, LoadOptions{s.base, s.tip});
    dof = arm.dof();
    // The paper's D-H arm (assets/r7f_arm.urdf, <robot name="r7f_arm">) ran without joint
    // limits; every other arm keeps to them unless ik.respect_limits says otherwise. Known by
    // the robot's name, not by where its file is: a copy of the asset elsewhere is that arm too.
    s.ik.respect_limits = arm.robot != kPaperArmRobot;
  } catch (const ModelError& e) {
    const char* field = !s.tip.empty() && std::string(e.what()).find("tip") != std::string::npos
                            ? "tip"
                        : !s.base.empty() ? "base"
                                          : "urdf";
    top.Fail(field, e.what());
  }
  return dof;
}

// rates, then the check that duration_s holds at least one control period.
void ReadRates(const Reader& rd, const json& doc, Scenario& s) {
  if (doc.contains("rates")) {
    const json& r = doc["rates"];
    rd.Object(r, "rates", {"control_hz", "substeps", "integrator"});
    if (r.contains("control_hz"))
      s.rates.control_hz = rd.Number(r["control_hz"], "rates.control_hz", 10.0, 100000.0);
    if (r.contains("substeps"))
      s.rates.substeps = rd.Integer(r["substeps"], "rates.substeps", 1, 1000);
    if (r.contains("integrator"))
      s.rates.integrator = rd.String(r["integrator"], "rates.integrator");
  }
  // At least one control period (the run has llround(duration_s * control_hz) ticks).
  if (std::llround(s.duration_s * s.rates.control_hz) < 1) {
    std::ostringstream os;
    os << "value " << s.duration_s << " is shorter than one control period ("
       << 1.0 / s.rates.control_hz << " s at rates.control_hz = " << s.rates.control_hz << ")";
    rd.Fail("duration_s", os.str());
  }
}

void ReadController(const Reader& rd, const json& doc, Scenario& s) {
  if (doc.contains("controller")) {
    const json& c = doc["controller"];
    rd.Object(c, "controller", {"name", "gain_set", "gains"});
    if (c.contains("name")) s.controller.name = rd.String(c["name"], "controller.name");
    if (c.contains("gain_set"))
      s.controller.gain_set = rd.String(c["gain_set"], "controller.gain_set", {"default", "paper"});
    if (c.contains("gains")) {
      const json& g = c["gains"];
      if (!g.is_object()) rd.Fail("controller.gains", "expected an object of name: value");
      for (auto it = g.begin(); it != g.end(); ++it) {
        if (it.value().is_boolean() || it.value().is_string()) {  // checked by the gain's kind
          s.controller.gain_texts.emplace_back(
              it.key(), it.value().is_boolean() ? (it.value().get<bool>() ? "true" : "false")
                                                : it.value().get<std::string>());
          continue;
        }
        s.controller.gains.emplace_back(
            it.key(), rd.Number(it.value(), "controller.gains." + Cut(it.key(), 60), -1e12, 1e12));
      }
    }
  }
}

void ReadIk(const Reader& rd, const json& doc, Scenario& s) {
  if (doc.contains("ik")) {
    const json& c = doc["ik"];
    rd.Object(c, "ik", {"respect_limits", "null_space", "null_space_weight", "rest_q_rad"});
    if (c.contains("respect_limits"))
      s.ik.respect_limits = rd.Bool(c["respect_limits"], "ik.respect_limits");
    if (c.contains("null_space"))
      s.ik.null_space = rd.String(c["null_space"], "ik.null_space", {"none", "limits", "rest"});
    if (c.contains("null_space_weight"))
      s.ik.null_space_weight = rd.Number(c["null_space_weight"], "ik.null_space_weight", 0, 100);
    if (c.contains("rest_q_rad"))
      s.ik.rest_q_rad = rd.PerJoint(c["rest_q_rad"], "ik.rest_q_rad", -100, 100);
  }
}

void ReadDivergence(const Reader& rd, const json& doc, Scenario& s) {
  if (doc.contains("divergence")) {
    const json& c = doc["divergence"];
    rd.Object(c, "divergence", {"max_torque_Nm", "max_speed_rad_s"});
    if (c.contains("max_torque_Nm"))
      s.max_torque_Nm = rd.Number(c["max_torque_Nm"], "divergence.max_torque_Nm", 0, 1e12, true);
    if (c.contains("max_speed_rad_s"))
      s.max_speed_rad_s =
          rd.Number(c["max_speed_rad_s"], "divergence.max_speed_rad_s", 0, 1e12, true);
  }
}

// events: the response metrics' band and windows (app/lab/events.h).
void ReadEvents(const Reader& rd, const json& doc, Scenario& s) {
  if (doc.contains("events")) {
    const json& c = doc["events"];
    rd.Object(c, "events", {"band_fraction", "band_floor_m", "window_s", "baseline_s"});
    EventSettings& ev = s.events;
    if (c.contains("band_fraction"))
      ev.band_fraction = rd.Number(c["band_fraction"], "events.band_fraction", 0.0, 1.0);
    if (c.contains("band_floor_m"))
      ev.band_floor_m = rd.Number(c["band_floor_m"], "events.band_floor_m", 0.0, 10.0);
    if (c.contains("window_s"))
      ev.window_s = rd.Number(c["window_s"], "events.window_s", 0.0, 60.0, true);
    if (c.contains("baseline_s"))
      ev.baseline_s = rd.Number(c["baseline_s"], "events.baseline_s", 0.0, 10.0);
  }
}

// expect: <metric>_max / <metric>_min bounds on the metrics.
void ReadExpect(const Reader& rd, const json& doc, Scenario& s) {
  if (doc.contains("expect")) {
    const json& e = doc["expect"];
    if (!e.is_object()) rd.Fail("expect", "expected an object such as {\"mse_x_max\": 5e-5}");
    for (auto it = e.begin(); it != e.end(); ++it) {
      const std::string key = it.key();
      Expectation x;
      const auto us = key.rfind('_');
      const std::string suffix = us == std::string::npos ? "" : key.substr(us + 1);
      x.metric = us == std::string::npos ? key : key.substr(0, us);
      x.is_max = suffix == "max";
      bool known = suffix == "max" || suffix == "min";
      bool metric_known = false;
      for (const auto& m : MetricNames()) metric_known = metric_known || m == x.metric;
      for (const auto& m : EventMetricNames())
        metric_known = metric_known || "events." + m == x.metric;
      if (!known || !metric_known) {
        std::string list;
        for (const auto& m : MetricNames()) list += (list.empty() ? "" : ", ") + m;
        for (const auto& m : EventMetricNames()) list += ", events." + m;
        rd.Fail("expect." + key,
                "unknown figure: expected <metric>_max or <metric>_min with metric one of " + list);
      }
      x.bound = rd.Number(it.value(), "expect." + key, -1e300, 1e300);
      s.expect.push_back(x);
    }
  }
}

}  // namespace

Scenario ParseScenario(const std::string& json_text, const std::string& file,
                       const std::string& base_dir, const std::vector<std::string>& overrides) {
  json doc = ParseJson(json_text, Cut(file, 300));
  for (const auto& item : overrides) ApplyOverride(doc, file, item);

  Scenario s;
  s.path = file;
  Reader top(file, 0);
  top.Object(doc, "",
             {"name", "description", "urdf", "base", "tip", "gravity", "duration_s", "trajectory",
              "rates", "disturbances", "model_uncertainty", "initial_offset_rad", "controller",
              "ik", "divergence", "expect", "max_work", "events"});
  const int dof = ReadArm(top, doc, file, base_dir, s);
  if (dof > kMaxSessionJoints) CheckWorkBound(s, dof);  // before the per-joint fields
  Reader rd(file, dof);
  if (doc.contains("max_work")) s.max_work = rd.Number(doc["max_work"], "max_work", 1.0, 1e15);

  if (doc.contains("gravity"))
    s.gravity = rd.String(doc["gravity"], "gravity", {"urdf", "derived", "-z0"});
  if (doc.contains("duration_s"))
    s.duration_s = rd.Number(doc["duration_s"], "duration_s", 0.0, 3600.0, true);
  if (doc.contains("trajectory")) ReadTrajectory(rd, doc["trajectory"], s.trajectory);
  ReadRates(rd, doc, s);
  Disturbances& d = s.disturbances;
  d.coulomb_Nm = d.viscous_Nms = d.tau_amp_Nm = d.tau_phase_rad = Eigen::VectorXd::Zero(dof);
  d.tau_freq_rad_s = Eigen::VectorXd::Ones(dof);
  if (doc.contains("disturbances")) ReadDisturbances(rd, doc["disturbances"], d);
  if (doc.contains("model_uncertainty")) {
    s.model_uncertainty = rd.Number(doc["model_uncertainty"], "model_uncertainty", -0.9, 10.0);
  }
  s.initial_offset_rad = Eigen::VectorXd::Zero(dof);
  if (doc.contains("initial_offset_rad")) {
    s.initial_offset_rad = rd.PerJoint(doc["initial_offset_rad"], "initial_offset_rad", -10, 10);
  }
  ReadController(rd, doc, s);
  ReadIk(rd, doc, s);
  ReadDivergence(rd, doc, s);
  ReadEvents(rd, doc, s);
  ReadExpect(rd, doc, s);
  CheckWorkBound(s, dof);
  return s;
}

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  const std::string text = ReadInputFile(path, kScenarioFile);
  const std::string dir = fs::absolute(fs::path(path)).parent_path().string();
  return ParseScenario(text, path, dir, overrides);
}

}  // namespace armlab::sim
