// Studies of many runs (armlab sweep, armlab tune): a grid of scenario fields (the cartesian
// product of the axes) times N random draws of other fields, each point one deterministic
// `armlab run`; the points file (study.json), the merged results (points.csv, summary.md) and
// their plots (heat map, empirical CDF). Process handling lives in app/; this is the pure part.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "app/lab/scenario.h"
#include "control/controller.h"

namespace armlab::sim {

// A random distribution of one scalar field: "uniform:a:b", "normal:mu:sigma",
// "loguniform:a:b" (0 < a < b), or for the tip force direction "sphere" (a uniform unit vector).
struct Distribution {
  enum class Kind { kUniform, kNormal, kLogUniform, kSphere };
  Kind kind = Kind::kUniform;
  double a = 0.0, b = 1.0;
  std::string text;  // as given
};
// Throws ScenarioError (naming `what`) on a malformed spec.
Distribution ParseDistribution(const std::string& spec, const std::string& what);

// The scenario field a study name stands for: short names (model_uncertainty, friction,
// viscous, tau_d, force, force_direction, initial_offset, q_noise, torque_noise) or any
// --set path (gains.X, disturbances.friction.coulomb_Nm, ...). Returns the path.
std::string StudyField(const std::string& name);
// The short names and their fields, for --help and docs.
const std::vector<std::pair<std::string, std::string>>& StudyAliases();

struct StudyAxis {
  std::string name;                 // as given (a short name or a field path)
  std::vector<std::string> values;  // JSON values as text
};

struct StudySample {
  std::string name;
  Distribution dist;
};

struct StudySpec {
  std::string scenario;           // absolute path
  std::vector<std::string> sets;  // fixed overrides of every point (--gains file first)
  std::vector<StudyAxis> axes;    // grid: cartesian product
  std::vector<StudySample> samples;
  long n_samples = 0;  // draws per grid point (0: none, one point per grid cell)
  uint64_t seed = 1;
  nlohmann::json ToJson() const;
  static StudySpec FromJson(const nlohmann::json& j, const std::string& file);
};

// Number of points (grid cells x max(1, n_samples)); throws ScenarioError beyond `hard_cap`.
size_t StudySize(const StudySpec& spec, size_t hard_cap);

struct StudyPoint {
  size_t index = 0;
  size_t cell = 0, draw = 0;        // grid cell and sample index
  std::vector<std::string> values;  // one per axis, then one per sample (JSON text)
  uint32_t seed = 1;                // disturbances.seed of the run
  std::vector<std::string> sets;    // every override of this point's run
  std::string dir;                  // "point_0007"
};

// The points, in order: grid cell major, draw minor. Draw d of every cell uses the same random
// values and the same run seed (common random numbers: cells differ only by their grid values);
// both derive from (study seed, d) alone, so adding points never changes existing ones.
std::vector<StudyPoint> MakePoints(const StudySpec& spec);
// A 31-bit run seed from the study seed and an index (splitmix64).
uint32_t DeriveSeed(uint64_t study_seed, uint64_t index);

// Column names of a study (axis names then sample names).
std::vector<std::string> StudyColumns(const StudySpec& spec);

// Loads every point's scenario (bad names or values: ScenarioError naming the point, before
// anything runs) and checks every controller gain override against the controller's own list
// and ranges.
void ValidatePoints(const StudySpec& spec, const std::vector<StudyPoint>& points);

// One gain of a controller: its value after the scenario's gain set and overrides, its range.
struct GainRange {
  std::string name;
  double value = 0.0, min = 0.0, max = 0.0;
  bool log_scale = false;
  std::string help;
  control::ParamKind kind = control::ParamKind::kReal;
  std::vector<std::string> choices = {};  // kEnum: the names of its values
};
// The controller of the scenario with its gain overrides applied; throws ScenarioError on an
// unknown or out-of-range gain (naming the scenario and the field).
std::vector<GainRange> ScenarioGains(const Scenario& scenario);

// A gain-set file, the format of the GUI's "Save gains" / "Load gains":
// {"controller": "rbf_ndo", "gains": {"lambda": 50, ...}} (other keys are ignored).
struct GainSet {
  std::string controller;
  std::vector<std::pair<std::string, double>> gains;
};
GainSet LoadGainSetFile(const std::string& path);  // ScenarioError naming the file and field
void WriteGainSetFile(const std::string& path, const GainSet& gains,
                      const nlohmann::json& extra = nlohmann::json::object());
// The --set overrides that select the gain set's controller and its gains.
std::vector<std::string> GainSetOverrides(const GainSet& gains);

// One point's outcome.
struct PointResult {
  enum class State { kMissing, kMalformed, kDone };
  State state = State::kMissing;
  std::string status;   // "finished", "diverged", ...
  std::string message;  // divergence reason
  std::map<std::string, double> metrics;
  std::string error;  // kMalformed: what is wrong with the file
};
// Reads DIR/metrics.json. kDone only for a complete file of a finished or diverged run.
PointResult ReadPointResult(const std::string& metrics_json);

// Figures of a study row: the metrics of MetricNames() that do not depend on the machine's
// speed, plus mse_sum (Eq. 54 summed over x, y, z, m^2) and rms_error = sqrt(mse_sum) (m).
const std::vector<std::string>& StudyMetrics();
// The wall-clock figures (timing.csv: they differ between two runs of the same point).
const std::vector<std::string>& TimingMetrics();

// Linear-interpolated percentile (p in [0, 100]) of the finite values; NaN when none.
double Percentile(std::vector<double> values, double p);

// points.csv, timing.csv, summary.md and the plots (heatmap.svg for two grid axes, cdf.svg
// with samples, sweep.svg for one numeric axis). Returns the files written (names only).
std::vector<std::string> WriteStudyOutputs(const StudySpec& spec,
                                           const std::vector<StudyPoint>& points,
                                           const std::vector<PointResult>& results,
                                           const std::string& dir);

}  // namespace armlab::sim
