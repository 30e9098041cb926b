#include "app/lab/study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <sstream>

#include "app/lab/metrics.h"
#include "app/lab/report.h"
#include "app/lab/strict_json.h"
#include "app/lab/svg_plot.h"
#include "control/controller.h"
#include "engine/model/input_file.h"
#include "engine/model/model.h"

namespace armlab::sim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

double ParseNumber(const std::string& s, const std::string& what) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || !end || *end != '\0' || !std::isfinite(v)) {
    throw ScenarioError(what + ": '" + s + "' is not a finite number");
  }
  return v;
}

// splitmix64: a well-mixed 64-bit value from any 64-bit input.
uint64_t SplitMix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from a 64-bit stream (portable: no std:: distribution, whose output the
// standard leaves to the library).
struct Stream {
  uint64_t state;
  double Uniform() { return static_cast<double>((state = SplitMix(state)) >> 11) * 0x1p-53; }
  double Normal() {  // Box-Muller
    const double u1 = 1.0 - Uniform(), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
};

std::string JsonNumber(double v) { return json(v).dump(); }

std::string Draw(const Distribution& d, Stream& s) {
  switch (d.kind) {
    case Distribution::Kind::kUniform:
      return JsonNumber(d.a + (d.b - d.a) * s.Uniform());
    case Distribution::Kind::kNormal:
      return JsonNumber(d.a + d.b * s.Normal());
    case Distribution::Kind::kLogUniform:
      return JsonNumber(std::exp(std::log(d.a) + (std::log(d.b) - std::log(d.a)) * s.Uniform()));
    case Distribution::Kind::kSphere: {
      double x, y, z, n;
      do {
        x = s.Normal(), y = s.Normal(), z = s.Normal();
        n = std::sqrt(x * x + y * y + z * z);
      } while (n < 1e-9);
      return json::array({x / n, y / n, z / n}).dump();
    }
  }
  return "0";
}

// The (cartesian) index of cell c along each axis, last axis fastest.
std::vector<size_t> CellIndices(const StudySpec& spec, size_t cell) {
  std::vector<size_t> idx(spec.axes.size());
  for (size_t a = spec.axes.size(); a-- > 0;) {
    idx[a] = cell % spec.axes[a].values.size();
    cell /= spec.axes[a].values.size();
  }
  return idx;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Exact(double v) {  // shortest text that reads back as the same double
  if (std::isnan(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

bool Failed(const PointResult& r) {
  return r.state != PointResult::State::kDone || r.status != "finished";
}

}  // namespace

Distribution ParseDistribution(const std::string& spec, const std::string& what) {
  Distribution d;
  d.text = spec;
  if (spec == "sphere") {
    d.kind = Distribution::Kind::kSphere;
    return d;
  }
  std::vector<std::string> parts;
  std::stringstream ss(spec);
  for (std::string p; std::getline(ss, p, ':');) parts.push_back(p);
  const std::string expect = " (expected uniform:A:B, normal:MU:SIGMA, loguniform:A:B or sphere)";
  if (parts.size() != 3) throw ScenarioError(what + ": '" + spec + "'" + expect);
  d.a = ParseNumber(parts[1], what);
  d.b = ParseNumber(parts[2], what);
  if (parts[0] == "uniform") {
    d.kind = Distribution::Kind::kUniform;
    if (!(d.a <= d.b)) throw ScenarioError(what + ": uniform:A:B needs A <= B");
  } else if (parts[0] == "normal") {
    d.kind = Distribution::Kind::kNormal;
    if (!(d.b >= 0)) throw ScenarioError(what + ": normal:MU:SIGMA needs SIGMA >= 0");
  } else if (parts[0] == "loguniform") {
    d.kind = Distribution::Kind::kLogUniform;
    if (!(d.a > 0 && d.a <= d.b)) throw ScenarioError(what + ": loguniform:A:B needs 0 < A <= B");
  } else {
    throw ScenarioError(what + ": unknown distribution '" + parts[0] + "'" + expect);
  }
  // Every draw a finite double: B - A (uniform) and |MU| + 9 SIGMA (normal; Box-Muller's
  // largest |z| from 53-bit uniforms is 8.6) must not overflow.
  const double reach = d.kind == Distribution::Kind::kUniform  ? std::abs(d.a) + (d.b - d.a)
                       : d.kind == Distribution::Kind::kNormal ? std::abs(d.a) + 9.0 * d.b
                                                               : d.b;
  if (!std::isfinite(reach) ||
      (d.kind == Distribution::Kind::kUniform && !std::isfinite(d.b - d.a))) {
    throw ScenarioError(what + ": '" + spec + "': its draws would overflow a double (" +
                        (d.kind == Distribution::Kind::kUniform ? "B - A" : "|MU| + 9 SIGMA") +
                        " beyond 1.8e308)");
  }
  return d;
}

const std::vector<std::pair<std::string, std::string>>& StudyAliases() {
  static const std::vector<std::pair<std::string, std::string>> aliases = {
      {"model_uncertainty", "model_uncertainty"},
      {"friction", "disturbances.friction.coulomb_Nm"},
      {"viscous", "disturbances.friction.viscous_Nms"},
      {"tau_d", "disturbances.joint_torque.amplitude_Nm"},
      {"tau_d_freq", "disturbances.joint_torque.frequency_rad_s"},
      {"force", "disturbances.ee_force_step.magnitude_N"},
      {"force_direction", "disturbances.ee_force_step.direction"},
      {"force_start", "disturbances.ee_force_step.start_s"},
      {"initial_offset", "initial_offset_rad"},
      {"q_noise", "disturbances.q_noise_rad"},
      {"torque_noise", "disturbances.torque_noise_Nm"},
  };
  return aliases;
}

std::string StudyField(const std::string& name) {
  for (const auto& [alias, field] : StudyAliases()) {
    if (name == alias) return field;
  }
  return name;
}

json StudySpec::ToJson() const {
  json j;
  j["scenario"] = scenario;
  j["sets"] = sets;
  j["axes"] = json::array();
  for (const auto& a : axes) j["axes"].push_back({{"name", a.name}, {"values", a.values}});
  j["samples"] = json::array();
  for (const auto& s : samples) j["samples"].push_back({{"name", s.name}, {"dist", s.dist.text}});
  j["n_samples"] = n_samples;
  j["seed"] = seed;
  return j;
}

StudySpec StudySpec::FromJson(const json& j, const std::string& file) {
  StudySpec s;
  try {
    s.scenario = j.at("scenario").get<std::string>();
    s.sets = j.at("sets").get<std::vector<std::string>>();
    for (const auto& a : j.at("axes")) {
      s.axes.push_back(
          {a.at("name").get<std::string>(), a.at("values").get<std::vector<std::string>>()});
    }
    for (const auto& x : j.at("samples")) {
      const std::string name = x.at("name").get<std::string>();
      s.samples.push_back({name, ParseDistribution(x.at("dist").get<std::string>(), file)});
    }
    s.n_samples = j.at("n_samples").get<long>();
    s.seed = j.at("seed").get<uint64_t>();
  } catch (const json::exception& e) {
    throw ScenarioError(file + ": not a study definition (" + e.what() + ")");
  }
  return s;
}

size_t StudySize(const StudySpec& spec, size_t hard_cap) {
  size_t n = 1;
  auto mul = [&](size_t k) {
    if (k != 0 && n > hard_cap / k) {
      throw ScenarioError("the study has more than " + std::to_string(hard_cap) +
                          " points; split it (fewer values per --param or fewer --samples)");
    }
    n *= k;
  };
  for (const auto& a : spec.axes) mul(a.values.size());
  mul(spec.n_samples > 0 ? static_cast<size_t>(spec.n_samples) : 1);
  if (n > hard_cap) {
    throw ScenarioError("the study has " + std::to_string(n) + " points, more than " +
                        std::to_string(hard_cap));
  }
  return n;
}

uint32_t DeriveSeed(uint64_t study_seed, uint64_t index) {
  return static_cast<uint32_t>(SplitMix(SplitMix(study_seed) ^ SplitMix(~index)) >> 33);
}

std::vector<std::string> StudyColumns(const StudySpec& spec) {
  std::vector<std::string> cols;
  for (const auto& a : spec.axes) cols.push_back(a.name);
  for (const auto& s : spec.samples) cols.push_back(s.name);
  return cols;
}

std::vector<StudyPoint> MakePoints(const StudySpec& spec) {
  size_t cells = 1;
  for (const auto& a : spec.axes) cells *= a.values.size();
  const size_t draws = spec.n_samples > 0 ? static_cast<size_t>(spec.n_samples) : 1;
  // The random values of each draw, shared by every cell.
  std::vector<std::vector<std::string>> drawn(draws);
  for (size_t d = 0; d < draws; ++d) {
    Stream s{SplitMix(spec.seed * 0x100000001b3ULL + d)};
    for (const auto& smp : spec.samples) drawn[d].push_back(Draw(smp.dist, s));
  }
  const int width = std::max<int>(4, static_cast<int>(std::to_string(cells * draws - 1).size()));
  std::vector<StudyPoint> points;
  points.reserve(cells * draws);
  for (size_t c = 0; c < cells; ++c) {
    const auto idx = CellIndices(spec, c);
    for (size_t d = 0; d < draws; ++d) {
      StudyPoint p;
      p.index = points.size();
      p.cell = c;
      p.draw = d;
      p.seed = DeriveSeed(spec.seed, d);
      p.sets = spec.sets;
      p.sets.push_back("disturbances.seed=" + std::to_string(p.seed));
      for (size_t a = 0; a < spec.axes.size(); ++a) {
        p.values.push_back(spec.axes[a].values[idx[a]]);
        p.sets.push_back(StudyField(spec.axes[a].name) + "=" + spec.axes[a].values[idx[a]]);
      }
      for (size_t k = 0; k < spec.samples.size(); ++k) {
        p.values.push_back(drawn[d][k]);
        p.sets.push_back(StudyField(spec.samples[k].name) + "=" + drawn[d][k]);
      }
      char name[48];
      std::snprintf(name, sizeof name, "point_%0*zu", width, p.index);
      p.dir = name;
      points.push_back(std::move(p));
    }
  }
  return points;
}

namespace {

// The gains of a controller before any override (its gain set's values and ranges).
std::vector<GainRange> ControllerGains(const ArmModel& model, const Scenario& scenario,
                                       std::unique_ptr<control::Controller>* keep) {
  try {
    *keep = control::MakeController(scenario.controller.name, model, scenario.controller.gain_set);
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(scenario.path + ": field 'controller': " + e.what());
  }
  std::vector<control::ParamInfo> params = (*keep)->Params();
  std::vector<GainRange> out;
  for (const auto& p : params) {
    out.push_back({p.name, *p.value, p.min, p.max, p.log_scale, p.help, p.kind, p.choices});
  }
  return out;
}

// Applies the scenario's gain overrides to `gains`, the numbers and the texts (a bool's
// true/false, an enum's name: read by the gain's kind, as the session reads them);
// ScenarioError on an unknown name or a value that does not fit the gain's kind or range.
void ApplyGains(const Scenario& scenario, std::vector<GainRange>* gains,
                const std::string& field = "controller.gains.") {
  auto apply = [&](const std::string& name, const double* number, const std::string* text) {
    auto it = std::find_if(gains->begin(), gains->end(),
                           [&](const GainRange& g) { return g.name == name; });
    if (it == gains->end()) {
      std::string list;
      for (const auto& g : *gains) list += (list.empty() ? "" : ", ") + g.name;
      throw ScenarioError(scenario.path + ": field '" + field + name + "': controller " +
                          scenario.controller.name + " has no such gain (its gains: " + list + ")");
    }
    control::ParamInfo info;
    double v = number ? *number : 0.0;
    info.name = it->name;
    info.value = &v;
    info.min = it->min;
    info.max = it->max;
    info.kind = it->kind;
    info.choices = it->choices;
    std::string why;
    const bool ok = number ? control::CheckParamValue(info, *number, &why)
                           : control::ParseParamValue(info, *text, &v, &why);
    if (!ok) throw ScenarioError(scenario.path + ": field '" + field + name + "': " + why);
    it->value = v;
  };
  for (const auto& [name, value] : scenario.controller.gains) apply(name, &value, nullptr);
  for (const auto& [name, text] : scenario.controller.gain_texts) apply(name, nullptr, &text);
}

}  // namespace

std::vector<GainRange> ScenarioGains(const Scenario& scenario) {
  const ArmModel model = LoadUrdf(scenario.urdf);
  std::unique_ptr<control::Controller> c;
  std::vector<GainRange> gains = ControllerGains(model, scenario, &c);
  ApplyGains(scenario, &gains);
  return gains;
}

void ValidatePoints(const StudySpec& spec, const std::vector<StudyPoint>& points) {
  const std::string text = ReadInputFile(spec.scenario, kScenarioFile);
  const std::string dir = fs::path(spec.scenario).parent_path().string();
  // Gain lists per (urdf, controller, gain set): the model is loaded once for each.
  std::map<std::string, std::vector<GainRange>> lists;
  for (const StudyPoint& p : points) {
    try {
      const Scenario s = ParseScenario(text, spec.scenario, dir, p.sets);
      const std::string key = s.urdf + "|" + s.controller.name + "|" + s.controller.gain_set;
      auto it = lists.find(key);
      if (it == lists.end()) {
        const ArmModel model = LoadUrdf(s.urdf);
        std::unique_ptr<control::Controller> c;
        it = lists.emplace(key, ControllerGains(model, s, &c)).first;
      }
      std::vector<GainRange> gains = it->second;
      ApplyGains(s, &gains);
    } catch (const ModelError& e) {
      // The point's own values (which --param value or draw is the bad one).
      const std::vector<std::string> names = StudyColumns(spec);
      std::string values;
      for (size_t i = 0; i < names.size() && i < p.values.size(); ++i)
        values += ", " + names[i] + "=" + p.values[i];
      throw ScenarioError("study point " + std::to_string(p.index) + " (" + p.dir + values +
                          "): " + e.what());
    }
  }
}

GainSet LoadGainSetFile(const std::string& path) {
  // Read like a scenario: a regular file of bounded size, strict JSON (no duplicate key), no
  // unknown field, and every gain checked against its controller's table, naming this file.
  const json j = ParseStrictJson(ReadInputFile(path, kGainSetFile), path);
  GainSet g;
  if (!j.is_object()) {
    throw ScenarioError(path +
                        ": field '(top level)': expected an object "
                        "{\"controller\": ..., \"gains\": {...}}");
  }
  const std::set<std::string> known = {"controller", "gains", "tuned"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!known.count(it.key())) {
      throw ScenarioError(path + ": field '" + it.key().substr(0, 60) +
                          "': unknown field (known here: controller, gains, tuned)");
    }
  }
  if (!j.contains("controller") || !j["controller"].is_string()) {
    throw ScenarioError(path + ": field 'controller': expected the controller's name (a string)");
  }
  g.controller = j["controller"].get<std::string>();
  const auto names = control::ControllerNames();
  if (std::find(names.begin(), names.end(), g.controller) == names.end()) {
    throw ScenarioError(path + ": field 'controller': unknown controller '" + g.controller + "'");
  }
  if (!j.contains("gains") || !j["gains"].is_object()) {
    throw ScenarioError(path + ": field 'gains': expected an object of name: value");
  }
  for (auto it = j["gains"].begin(); it != j["gains"].end(); ++it) {
    if (!it.value().is_number() || !std::isfinite(it.value().get<double>())) {
      throw ScenarioError(path + ": field 'gains." + it.key() + "': expected a finite number");
    }
    g.gains.emplace_back(it.key(), it.value().get<double>());
  }
  // The controller's gains, names and ranges (the same for every arm), on the default arm.
  Scenario s;
  s.path = path;
  s.controller.name = g.controller;
  s.controller.gains = g.gains;
  std::unique_ptr<control::Controller> c;
  std::vector<GainRange> gains = ControllerGains(LoadUrdf(DefaultUrdf()), s, &c);
  ApplyGains(s, &gains, "gains.");
  return g;
}

void WriteGainSetFile(const std::string& path, const GainSet& g, const json& extra) {
  nlohmann::ordered_json j;
  j["controller"] = g.controller;
  j["gains"] = nlohmann::ordered_json::object();
  for (const auto& [k, v] : g.gains) j["gains"][k] = v;
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    // A path that is not UTF-8 (the scenario's, in "tuned") with U+FFFD, never an exception.
    f << j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << "\n";
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, path);
}

std::vector<std::string> GainSetOverrides(const GainSet& g) {
  std::vector<std::string> sets = {"controller.name=" + json(g.controller).dump()};
  for (const auto& [k, v] : g.gains) sets.push_back("gains." + k + "=" + Exact(v));
  return sets;
}

PointResult ReadPointResult(const std::string& path) {
  PointResult r;
  // Missing: not run yet. A FIFO, a device or a directory: bad input (InputFileError).
  const std::optional<std::string> text = ReadInputFileIfExists(path, kMetricsFile);
  if (!text) return r;
  json j;
  try {
    j = json::parse(*text);
  } catch (const json::exception& e) {
    r.state = PointResult::State::kMalformed;
    r.error = e.what();
    return r;
  }
  if (!j.is_object() || !j.contains("status") || !j["status"].is_string()) {
    r.state = PointResult::State::kMalformed;
    r.error = "no \"status\"";
    return r;
  }
  r.status = j["status"].get<std::string>();
  if (r.status == "interrupted") {  // stopped by a signal: not a result, run it again
    r.state = PointResult::State::kMissing;
    r.error = "interrupted";
    return r;
  }
  if (r.status != "finished" && r.status != "diverged") {
    r.state = PointResult::State::kMalformed;
    r.error = "status \"" + r.status + "\"";
    return r;
  }
  if (j.contains("message") && j["message"].is_string()) r.message = j["message"];
  for (const auto& name : MetricNames()) {
    if (!j.contains(name) || !j[name].is_number()) {
      r.state = PointResult::State::kMalformed;
      r.error = "no number \"" + name + "\"";
      return r;
    }
    r.metrics[name] = j[name].get<double>();
  }
  r.metrics["mse_sum"] = r.metrics["mse_x"] + r.metrics["mse_y"] + r.metrics["mse_z"];
  r.metrics["rms_error"] = std::sqrt(r.metrics["mse_sum"]);
  // The worst disturbance event's figures as "events.NAME" (events.h WorstEventValue: an
  // unsettled event's settling time counts as the time it was observed); absent without events.
  if (j.contains("events") && j["events"].is_array()) {
    for (const auto& name : EventMetricNames()) {
      double worst = NAN;
      for (const auto& ev : j["events"]) {
        if (!ev.is_object()) continue;
        double v = NAN;
        if (ev.contains(name) && ev[name].is_number()) {
          v = ev[name].get<double>();
        } else if (name == "settling_time_s" && ev.contains("observed_s") &&
                   ev["observed_s"].is_number()) {
          v = ev["observed_s"].get<double>();
        }
        if (std::isfinite(v) && !(v <= worst)) worst = v;
      }
      if (std::isfinite(worst)) r.metrics["events." + name] = worst;
    }
  }
  r.state = PointResult::State::kDone;
  return r;
}

const std::vector<std::string>& TimingMetrics() {
  static const std::vector<std::string> names = {"wall_time", "real_time_factor", "cpu_time",
                                                 "real_time_factor_cpu"};
  return names;
}

const std::vector<std::string>& StudyMetrics() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = {"mse_sum", "rms_error"};
    for (const auto& m : MetricNames()) {
      const auto& t = TimingMetrics();
      if (std::find(t.begin(), t.end(), m) == t.end()) n.push_back(m);
    }
    return n;
  }();
  return names;
}

double Percentile(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(p, 0.0, 100.0) / 100.0 * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

namespace {

// What the study's output files are computed from: the points, their results and the tallies
// over them (the failed, the not run, the best point by mse_sum).
struct StudyTable {
  const StudySpec& spec;
  const std::vector<StudyPoint>& points;
  const std::vector<PointResult>& results;
  std::vector<std::string> cols = StudyColumns(spec);
  const std::vector<std::string>& metrics = StudyMetrics();
  size_t failed = 0, not_run = 0, cells = 1;
  long best = -1;

  StudyTable(const StudySpec& s, const std::vector<StudyPoint>& p,
             const std::vector<PointResult>& r)
      : spec(s), points(p), results(r) {
    for (const auto& a : spec.axes) cells *= a.values.size();
    for (size_t i = 0; i < results.size(); ++i) {
      if (results[i].state != PointResult::State::kDone) ++not_run;
      if (Failed(results[i])) {
        ++failed;
        continue;
      }
      if (best < 0 || results[i].metrics.at("mse_sum") <
                          results[static_cast<size_t>(best)].metrics.at("mse_sum")) {
        best = static_cast<long>(i);
      }
    }
  }
  // Metric m over the finished points (of grid cell `cell_filter` only, when given).
  std::vector<double> Column(const std::string& m, size_t cell_filter = SIZE_MAX) const {
    std::vector<double> v;
    for (size_t i = 0; i < results.size(); ++i) {
      if (Failed(results[i])) continue;
      if (cell_filter != SIZE_MAX && points[i].cell != cell_filter) continue;
      v.push_back(results[i].metrics.at(m));
    }
    return v;
  }
};

std::string StatusOf(const PointResult& r) {
  switch (r.state) {
    case PointResult::State::kMissing:
      return std::string("not run");
    case PointResult::State::kMalformed:
      return "malformed metrics.json (" + r.error + ")";
    case PointResult::State::kDone:
      break;
  }
  return r.message.empty() ? r.status : r.message;
}

// points.csv: deterministic, exact values (two runs of the study give the same bytes).
std::string PointsCsv(const StudyTable& t) {
  std::ostringstream csv;
  csv << "point";
  for (const auto& c : t.cols) csv << "," << CsvField(c);
  csv << ",seed,status";
  for (const auto& m : t.metrics) csv << "," << m;
  csv << "\n";
  for (size_t i = 0; i < t.points.size(); ++i) {
    const PointResult& r = t.results[i];
    csv << t.points[i].index;
    for (const auto& v : t.points[i].values) csv << "," << CsvField(v);
    csv << "," << t.points[i].seed << "," << CsvField(StatusOf(r));
    for (const auto& m : t.metrics) {
      csv << ",";
      if (r.state == PointResult::State::kDone) csv << Exact(r.metrics.at(m));
    }
    csv << "\n";
  }
  return csv.str();
}

// timing.csv: the timing metrics, kept out of points.csv (they differ from run to run).
std::string TimingCsv(const StudyTable& t) {
  std::ostringstream csv;
  csv << "point";
  for (const auto& m : TimingMetrics()) csv << "," << m;
  csv << "\n";
  for (size_t i = 0; i < t.points.size(); ++i) {
    csv << t.points[i].index;
    for (const auto& m : TimingMetrics()) {
      csv << ",";
      if (t.results[i].state == PointResult::State::kDone) csv << Exact(t.results[i].metrics.at(m));
    }
    csv << "\n";
  }
  return csv.str();
}

// summary.md's best point and failed points.
void SummaryPoints(const StudyTable& t, std::ostream& md) {
  if (t.best >= 0) {
    const StudyPoint& p = t.points[static_cast<size_t>(t.best)];
    const PointResult& r = t.results[static_cast<size_t>(t.best)];
    md << "\n## Best point (least mse_sum)\n\npoint " << p.index << " (`" << p.dir << "`): ";
    for (size_t k = 0; k < t.cols.size(); ++k) {
      md << (k ? ", " : "") << "`" << t.cols[k] << "` = " << p.values[k];
    }
    md << "; mse_sum = " << Fmt(r.metrics.at("mse_sum")) << " m^2 (x/y/z "
       << Fmt(r.metrics.at("mse_x")) << " / " << Fmt(r.metrics.at("mse_y")) << " / "
       << Fmt(r.metrics.at("mse_z")) << "), max error " << Fmt(r.metrics.at("max_error"))
       << " m, peak torque " << Fmt(r.metrics.at("peak_torque")) << " N m, chatter "
       << Fmt(r.metrics.at("chatter")) << " N m/tick.\n";
  }
  if (t.failed > 0) {
    md << "\n## Failed points\n\n";
    size_t shown = 0;
    for (size_t i = 0; i < t.results.size() && shown < 20; ++i) {
      if (!Failed(t.results[i])) continue;
      md << "- point " << t.points[i].index << " (`" << t.points[i].dir
         << "`): " << StatusOf(t.results[i]) << "\n";
      ++shown;
    }
    if (t.failed > shown) md << "- ... (" << t.failed - shown << " more in points.csv)\n";
  }
}

// summary.md's head: what was studied, the failure rate, the figures table, the best point and
// the failed points.
void SummaryHead(const StudyTable& t, std::ostream& md) {
  const StudySpec& spec = t.spec;
  md << "# Study of " << fs::path(spec.scenario).filename().string() << "\n\n";
  md << "- scenario: `" << spec.scenario << "`\n";
  for (const auto& s : spec.sets) md << "- fixed: `" << s << "`\n";
  for (const auto& a : spec.axes) {
    md << "- grid axis `" << a.name << "`";
    if (StudyField(a.name) != a.name) md << " (`" << StudyField(a.name) << "`)";
    md << ": ";
    for (size_t k = 0; k < a.values.size(); ++k) md << (k ? ", " : "") << a.values[k];
    md << "\n";
  }
  for (const auto& s : spec.samples) {
    md << "- sampled `" << s.name << "`";
    if (StudyField(s.name) != s.name) md << " (`" << StudyField(s.name) << "`)";
    md << ": " << s.dist.text << "\n";
  }
  if (spec.n_samples > 0) {
    md << "- " << spec.n_samples << " draws per grid cell, study seed " << spec.seed
       << " (draw d: the same values and run seed in every cell)\n";
  }
  char rate[64];
  std::snprintf(rate, sizeof rate, "%.1f %%",
                t.points.empty() ? 0.0 : 100.0 * static_cast<double>(t.failed) / t.points.size());
  md << "\n**" << t.points.size() << " points; " << t.failed << " failed (" << rate << ")**";
  if (t.not_run > 0) md << ", of which " << t.not_run << " have no complete metrics.json";
  md << ". A failure is a run that diverged or did not finish.\n\n";
  md << "## Figures over the finished points\n\n"
     << "mse_sum = mse_x + mse_y + mse_z (Eq. 54, m^2); rms_error = sqrt(mse_sum) (m).\n\n"
     << "| metric | p50 | p95 | max | min | mean |\n|---|---|---|---|---|---|\n";
  for (const auto& m : t.metrics) {
    const auto v = t.Column(m);
    double mean = NAN;
    if (!v.empty()) {
      mean = 0;
      for (double x : v) mean += x;
      mean /= static_cast<double>(v.size());
    }
    md << "| " << m << " | " << Fmt(Percentile(v, 50)) << " | " << Fmt(Percentile(v, 95)) << " | "
       << Fmt(Percentile(v, 100)) << " | " << Fmt(Percentile(v, 0)) << " | " << Fmt(mean) << " |\n";
  }
  SummaryPoints(t, md);
}

// heatmap.svg (two grid axes): mse_sum per cell (p95 over the draws), a cell with a failed
// point left blank.
void WriteHeatMap(const StudyTable& t, const std::string& path) {
  const StudySpec& spec = t.spec;
  HeatMap h;
  const bool draws = spec.n_samples > 1;
  h.title = std::string(draws ? "p95 over the draws of " : "") +
            "Eq. 54 mse_sum = mse_x + mse_y + mse_z (m^2), log color scale";
  h.x_label = spec.axes[1].name;
  h.y_label = spec.axes[0].name;
  h.x_ticks = spec.axes[1].values;
  h.y_ticks = spec.axes[0].values;
  h.value_label = "mse_sum (m^2)";
  h.values.assign(t.cells, NAN);
  for (size_t c = 0; c < t.cells; ++c) {
    bool any_failed = false;
    for (size_t i = 0; i < t.points.size(); ++i) {
      if (t.points[i].cell == c && Failed(t.results[i])) any_failed = true;
    }
    if (!any_failed) h.values[c] = Percentile(t.Column("mse_sum", c), draws ? 95 : 50);
  }
  if (t.best >= 0) h.best = t.points[static_cast<size_t>(t.best)].cell;
  WriteHeatMapSvg(path, h);
}

// sweep.svg (one numeric grid axis, no draws): the MSE per axis against the axis; false when
// the axis is not numeric or no point finished.
bool WriteSweepPlot(const StudyTable& t, const std::string& path) {
  const StudySpec& spec = t.spec;
  std::vector<double> xs, ys[3];
  bool numeric = true;
  for (size_t i = 0; i < t.points.size() && numeric; ++i) {
    char* end = nullptr;
    const double x = std::strtod(t.points[i].values[0].c_str(), &end);
    numeric = end && *end == '\0' && !t.points[i].values[0].empty();
    if (numeric && !Failed(t.results[i])) {
      xs.push_back(x);
      ys[0].push_back(t.results[i].metrics.at("mse_x"));
      ys[1].push_back(t.results[i].metrics.at("mse_y"));
      ys[2].push_back(t.results[i].metrics.at("mse_z"));
    }
  }
  if (!numeric || xs.empty()) return false;
  PlotPanel panel;
  panel.title = "Eq. 54 MSE per axis against " + spec.axes[0].name + " (finished points)";
  panel.x_label = spec.axes[0].name;
  panel.y_label = "MSE (m^2)";
  panel.log_y = true;
  const char* names[3] = {"mse_x", "mse_y", "mse_z"};
  for (int a = 0; a < 3; ++a) panel.series.push_back({names[a], xs, ys[a], false});
  WriteSvg(path, "Sweep of " + spec.axes[0].name, {panel});
  return true;
}

// The empirical CDF of grid cell c's RMS tip error over its draws (a failed draw is +inf: the
// curve stops below 1).
PlotSeries CdfSeries(const StudyTable& t, size_t c) {
  const StudySpec& spec = t.spec;
  std::vector<double> v;
  for (size_t i = 0; i < t.points.size(); ++i) {
    if (t.points[i].cell != c) continue;
    v.push_back(Failed(t.results[i]) ? INFINITY : t.results[i].metrics.at("rms_error"));
  }
  std::sort(v.begin(), v.end());
  PlotSeries s;
  if (t.cells == 1) {
    s.label = "all draws";
  } else {
    const auto idx = t.points[c * static_cast<size_t>(spec.n_samples)].values;
    for (size_t a = 0; a < spec.axes.size(); ++a) {
      s.label += (a ? ", " : "") + spec.axes[a].name + "=" + idx[a];
    }
  }
  for (size_t k = 0; k < v.size(); ++k) {
    if (!std::isfinite(v[k])) break;
    const double f0 = static_cast<double>(k) / v.size(), f1 = (k + 1.0) / v.size();
    s.x.push_back(v[k]);
    s.y.push_back(f0);
    s.x.push_back(v[k]);
    s.y.push_back(f1);
  }
  return s;
}

// cdf.svg (draws): one curve per grid cell (at most 10), the p50 and p95 lines; summary.md's
// Monte Carlo section.
void WriteCdfPlot(const StudyTable& t, const std::string& path, std::ostream& md) {
  PlotPanel panel;
  panel.title = "Empirical CDF of the RMS tip error sqrt(mse_x + mse_y + mse_z) over " +
                std::to_string(t.spec.n_samples) + " draws (failed draws count as +inf)";
  panel.x_label = "RMS tip error (m)";
  panel.y_label = "fraction of draws <= x";
  for (size_t c = 0; c < std::min<size_t>(t.cells, 10); ++c) {
    PlotSeries s = CdfSeries(t, c);
    if (!s.x.empty()) panel.series.push_back(std::move(s));
  }
  const auto all = t.Column("rms_error");
  const double p50 = Percentile(all, 50), p95 = Percentile(all, 95);
  if (std::isfinite(p95)) {
    panel.series.push_back({"p50 = " + Fmt(p50) + " m", {p50, p50}, {0.0, 1.0}, true});
    panel.series.push_back({"p95 = " + Fmt(p95) + " m", {p95, p95}, {0.0, 1.0}, true});
  }
  WriteSvg(path, "Monte Carlo study", {panel});
  md << "\n## Monte Carlo\n\nRMS tip error over the finished draws: p50 = " << Fmt(p50)
     << " m, **p95 = " << Fmt(p95) << " m**, max = " << Fmt(Percentile(all, 100))
     << " m (cdf.svg).\n";
}

}  // namespace

std::vector<std::string> WriteStudyOutputs(const StudySpec& spec,
                                           const std::vector<StudyPoint>& points,
                                           const std::vector<PointResult>& results,
                                           const std::string& dir) {
  std::vector<std::string> written;
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = dir + "/" + name, tmp = path + ".tmp";
    {
      std::ofstream f(tmp);
      f << text;
      if (!f) throw std::runtime_error("cannot write " + tmp);
    }
    fs::rename(tmp, path);
    written.push_back(name);
  };
  const StudyTable t(spec, points, results);
  write("points.csv", PointsCsv(t));
  write("timing.csv", TimingCsv(t));
  std::ostringstream md;
  SummaryHead(t, md);
  std::vector<std::string> plots;
  if (spec.axes.size() == 2) {
    WriteHeatMap(t, dir + "/heatmap.svg");
    plots.push_back("heatmap.svg");
  }
  if (spec.axes.size() == 1 && spec.n_samples <= 1 && WriteSweepPlot(t, dir + "/sweep.svg")) {
    plots.push_back("sweep.svg");
  }
  if (spec.n_samples > 1) {
    WriteCdfPlot(t, dir + "/cdf.svg", md);
    plots.push_back("cdf.svg");
  }
  if (!plots.empty()) {
    md << "\nPlots:";
    for (const auto& p : plots) md << " [" << p << "](" << p << ")";
    md << "\n";
  }
  write("summary.md", md.str());
  written.insert(written.end(), plots.begin(), plots.end());
  return written;
}

}  // namespace armlab::sim
