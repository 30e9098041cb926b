// The state file (session_state.h): one visitor per part of the state walks it in a fixed
// order, for writing (Writer) and reading (Reader), so that the two cannot disagree.
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <type_traits>

#include "app/lab/reference.h"
#include "app/lab/scenario.h"
#include "app/lab/session_state.h"
#include "engine/model/input_file.h"

namespace armlab::sim {
namespace {

// The layout's version: bump on any change.
constexpr char kMagic[] = "armlab-state 1\n";
constexpr size_t kMagicSize = sizeof kMagic - 1;
constexpr uint64_t kMaxValues = 32 * 1024 * 1024;  // any one array (doubles)

class Writer {
 public:
  static constexpr bool kReading = false;
  std::string out;
  template <typename T>
  void Raw(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void F(double& v, const char*, bool = false) { Raw(v); }
  void I(long& v, const char*) { Raw(static_cast<int64_t>(v)); }
  void I(int& v, const char*) { Raw(static_cast<int64_t>(v)); }
  template <typename T>
  void U(T& v, const char*) {
    Raw(static_cast<uint64_t>(v));
  }
  void B(bool& v, const char*) { Raw(static_cast<uint8_t>(v ? 1 : 0)); }
  void Doubles(double* p, size_t n, const char*, bool = false) {
    if (n > 0) out.append(reinterpret_cast<const char*>(p), n * sizeof(double));
  }
  void Vec(Eigen::VectorXd& v, int, const char* what) {
    Doubles(v.data(), static_cast<size_t>(v.size()), what);
  }
  template <int N>
  void Fixed(Eigen::Matrix<double, N, 1>& v, const char* what) {
    Doubles(v.data(), N, what);
  }
  // A length-prefixed array (size checked against `max` on reading).
  void Sized(std::vector<double>& v, uint64_t, const char* what) {
    uint64_t n = v.size();
    U(n, what);
    Doubles(v.data(), v.size(), what);
  }
  void SizedVec(Eigen::VectorXd& v, uint64_t, const char* what) {
    uint64_t n = static_cast<uint64_t>(v.size());
    U(n, what);
    Doubles(v.data(), n, what);
  }
  void Text(std::string& s, const char* what) {
    uint64_t n = s.size();
    U(n, what);
    out.append(s);
  }
  template <typename T>
  uint64_t Count(const std::vector<T>& v, uint64_t, size_t, const char* what) {
    uint64_t n = v.size();
    U(n, what);
    return n;
  }
};

class Reader {
 public:
  static constexpr bool kReading = true;
  Reader(const std::string& bytes, size_t at, size_t end, const std::string& path)
      : b_(bytes), at_(at), end_(end), path_(path) {}
  ScenarioError Bad(const std::string& what) const {
    return ScenarioError(path_ + ": not a state file armlab wrote (" + what + ")");
  }
  void Take(void* dst, size_t size, const char* what) {
    if (size == 0) return;  // (an empty array: dst may be null)
    if (end_ - at_ < size) throw Bad(std::string("truncated in ") + what);
    std::memcpy(dst, b_.data() + at_, size);
    at_ += size;
  }
  void Finite(const double* p, size_t n, const char* what, bool nan_ok) const {
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(p[i]) && !(nan_ok && std::isnan(p[i]))) {
        throw ScenarioError(path_ + ": the state file holds a " +
                            (std::isnan(p[i]) ? "NaN" : "non-finite number") + " in " + what);
      }
    }
  }
  void F(double& v, const char* what, bool nan_ok = false) {
    Take(&v, sizeof v, what);
    Finite(&v, 1, what, nan_ok);
  }
  template <typename T>
  void I(T& v, const char* what) {
    int64_t x = 0;
    Take(&x, sizeof x, what);
    if (x < static_cast<int64_t>(std::numeric_limits<T>::min()) ||
        x > static_cast<int64_t>(std::numeric_limits<T>::max())) {
      throw Bad(std::string(what) + " out of range");
    }
    v = static_cast<T>(x);
  }
  template <typename T>
  void U(T& v, const char* what) {
    uint64_t x = 0;
    Take(&x, sizeof x, what);
    v = static_cast<T>(x);
  }
  void B(bool& v, const char* what) {
    uint8_t x = 0;
    Take(&x, 1, what);
    if (x > 1) throw Bad(std::string(what) + " is not 0 or 1");
    v = x != 0;
  }
  void Doubles(double* p, size_t n, const char* what, bool nan_ok = false) {
    Take(p, n * sizeof(double), what);
    Finite(p, n, what, nan_ok);
  }
  void Vec(Eigen::VectorXd& v, int n, const char* what) {
    v.resize(n);
    Doubles(v.data(), static_cast<size_t>(n), what);
  }
  template <int N>
  void Fixed(Eigen::Matrix<double, N, 1>& v, const char* what) {
    Doubles(v.data(), N, what);
  }
  uint64_t Length(uint64_t max, size_t item, const char* what) {
    uint64_t n = 0;
    U(n, what);
    if (n > max || n > (end_ - at_) / item) throw Bad(std::string(what) + ": length out of range");
    return n;
  }
  void Sized(std::vector<double>& v, uint64_t max, const char* what) {
    v.resize(Length(max, sizeof(double), what));
    Doubles(v.data(), v.size(), what);
  }
  void SizedVec(Eigen::VectorXd& v, uint64_t max, const char* what) {
    v.resize(static_cast<Eigen::Index>(Length(max, sizeof(double), what)));
    Doubles(v.data(), static_cast<size_t>(v.size()), what);
  }
  void Text(std::string& s, const char* what) {
    const uint64_t n = Length(1 << 20, 1, what);
    s.assign(b_.data() + at_, n);
    at_ += n;
  }
  // `item`: the bytes one element takes in the file (bounds the allocation by the file's size).
  template <typename T>
  uint64_t Count(std::vector<T>& v, uint64_t max, size_t item, const char* what) {
    const uint64_t n = Length(max, item, what);
    v.resize(n);
    return n;
  }
  size_t left() const { return end_ - at_; }

 private:
  const std::string& b_;
  size_t at_, end_;
  const std::string& path_;
};

template <typename IO>
void VisitSample(IO& io, Sample& x, int n) {
  io.F(x.t, "record.t");
  for (Eigen::VectorXd* v : {&x.q_d, &x.qd_d, &x.q, &x.qd, &x.e, &x.tau, &x.r, &x.rho, &x.rho_hat,
                             &x.rho_lumped, &x.f_hat, &x.f, &x.f_nominal}) {
    io.Vec(*v, n, "the tick record");
  }
  for (Eigen::Vector3d* v :
       {&x.p_d, &x.p, &x.e_p, &x.f_ext_N, &x.m_ext_Nm, &x.f_link_N, &x.p_link_m}) {
    io.Fixed(*v, "the tick record");
  }
  io.Doubles(x.R_d.coeffs().data(), 4, "the tick record");
  io.Doubles(x.R.coeffs().data(), 4, "the tick record");
  for (double* d : {&x.e_rot, &x.w_norm_M, &x.w_norm_C, &x.w_norm_G, &x.w_norm_F, &x.link_body}) {
    io.F(*d, "the tick record");
  }
  io.B(x.saturated, "record.saturated");
  io.B(x.diverged, "record.diverged");
}

template <typename IO>
void VisitMetrics(IO& io, Metrics& m, MetricsAccumulator& acc, int n) {
  io.I(m.ticks, "metrics.ticks");
  for (double* d :
       {&m.sim_time_s, &m.max_error_m, &m.rms_rotation_rad, &m.peak_torque_max_Nm, &m.chatter_Nm,
        &m.wall_time_s, &m.real_time_factor, &m.cpu_time_s, &m.real_time_factor_cpu}) {
    io.F(*d, "the metrics");
  }
  for (Eigen::Vector3d* v : {&m.mse_m2, &m.rms_m, &m.max_abs_m}) io.Fixed(*v, "the metrics");
  for (Eigen::VectorXd* v :
       {&m.joint_rms_rad, &m.peak_torque_Nm, &m.ndo_error_rms_Nm, &m.rho_lumped_rms_Nm}) {
    io.Vec(*v, n, "the metrics");
  }
  io.B(m.diverged, "metrics.diverged");
  io.Text(m.message, "metrics.message");
  acc.ForEachSum([&](auto& x) {
    using T = std::decay_t<decltype(x)>;
    if constexpr (std::is_same_v<T, Eigen::VectorXd>) {
      io.Vec(x, n, "the metric sums");
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      io.Fixed(x, "the metric sums");
    } else if constexpr (std::is_same_v<T, double>) {
      io.F(x, "the metric sums");
    } else {
      io.I(x, "the metric counts");
    }
  });
}

template <typename IO>
void VisitEvent(IO& io, ResponseEvent& e) {
  int kind = static_cast<int>(e.kind);
  io.I(kind, "an event's kind");
  if (kind < 0 || kind > static_cast<int>(EventKind::kBranch)) {
    throw ScenarioError("an event's kind is out of range");
  }
  e.kind = static_cast<EventKind>(kind);
  io.Fixed(e.force_change_N, "an event");
  io.Fixed(e.baseline_m, "an event");
  for (double* d :
       {&e.t_s, &e.peak_deviation_m, &e.time_to_peak_s, &e.band_m, &e.iae_m_s, &e.itae_m_s2,
        &e.peak_torque_Nm, &e.torque_rms_Nm, &e.recovery_s, &e.observed_s}) {
    io.F(*d, "an event");
  }
  io.F(e.settling_time_s, "an event's settling time", /*nan_ok=*/true);  // NaN: not settled
  io.B(e.settled, "an event's flag");
  io.B(e.open, "an event's flag");
}

template <typename IO>
void VisitEvents(IO& io, SessionState& s) {
  EventTracker::Checkpoint& c = s.events;
  io.U(c.events, "the event count");
  VisitEvent(io, c.last);
  io.U(c.samples, "the open event's samples");
  io.B(c.open, "the open event's flag");
  const uint64_t h = io.Count(c.history, 1 << 20, 24, "the baseline history");
  for (uint64_t i = 0; i < h; ++i) io.Fixed(c.history[i], "the baseline history");
  io.U(c.history_count, "the baseline history");
  io.U(c.history_head, "the baseline history");
  for (Eigen::Vector3d* v : {&c.prev_f, &c.prev2_f, &c.prev_held}) io.Fixed(*v, "the events");
  io.F(c.prev_link, "the events");
  io.I(c.ticks, "the events");
  io.B(c.marked, "the events");
  int mark = static_cast<int>(c.mark);
  io.I(mark, "the events");
  if (mark < 0 || mark > static_cast<int>(EventKind::kBranch)) {
    throw ScenarioError("an event mark is out of range");
  }
  c.mark = static_cast<EventKind>(mark);
  io.U(c.dropped, "the events");
  io.Sized(s.event_samples, kMaxValues, "the open event's samples");
  const uint64_t e = io.Count(s.event_list, EventTracker::kMaxEvents, 100, "the event list");
  for (uint64_t i = 0; i < e; ++i) VisitEvent(io, s.event_list[i]);
}

template <typename IO>
void VisitLearning(IO& io, SessionState& s) {
  LearningTracker::Checkpoint& c = s.learning;
  io.I(c.ticks, "the learning tracker");
  io.I(c.in_window, "the learning tracker");
  for (double* d : {&c.s_f, &c.s_fn, &c.s_m, &c.s_c, &c.s_g}) io.F(*d, "the learning sums");
  io.U(c.windows, "the learning windows");
  io.U(c.series, "the learning series");
  Learning& l = s.learning_result;
  io.F(l.window_s, "learning.window_s");
  const uint64_t w = io.Count(l.windows, kMaxValues, 96, "the learning windows");
  for (uint64_t i = 0; i < w; ++i) {
    LearningWindow& x = l.windows[i];
    for (double* d : {&x.t_end, &x.f_err, &x.f_err_nominal, &x.m_err, &x.c_err, &x.g_err, &x.w_M,
                      &x.w_C, &x.w_G, &x.w_F, &x.path_err_nominal, &x.path_err}) {
      io.F(*d, "a learning window");
    }
  }
  for (std::vector<double>* v : {&l.t, &l.f_err, &l.f_err_nominal, &l.m_err, &l.c_err, &l.g_err,
                                 &l.w_M, &l.w_C, &l.w_G, &l.w_F}) {
    io.Sized(*v, kMaxValues, "the learning series");
  }
}

// The state after the identity, in file order.
template <typename IO>
void VisitState(IO& io, SessionState& s) {
  const int n = s.dof;
  io.I(s.tick, "the tick");
  io.F(s.t, "the time");
  io.I(s.status, "the status");
  if (s.status < 0 || s.status > 2) throw ScenarioError("the run's status is out of range");
  io.U(s.timeline, "the timeline");
  io.Sized(s.plant, kMaxValues, "the plant's state");
  io.Sized(s.controller_state, kMaxValues, "the controller's state");
  VisitSample(io, s.sample, n);
  VisitMetrics(io, s.metrics, s.scores, n);
  std::string rng, normal;
  if constexpr (!IO::kReading) {
    std::ostringstream a, b;
    a << s.rng;
    b << s.normal;
    rng = a.str();
    normal = b.str();
  }
  io.Text(rng, "the noise generator");
  io.Text(normal, "the noise generator");
  if constexpr (IO::kReading) {
    std::istringstream a(rng), b(normal);
    a >> s.rng;
    b >> s.normal;
    if (a.fail() || b.fail()) throw ScenarioError("the noise generator's state does not parse");
  }
  io.F(s.step_until, "the force step");
  io.Fixed(s.step_force, "the force step");
  io.I(s.impulse_tick, "the impulse");
  io.Fixed(s.impulse_force, "the impulse");
  io.I(s.grab_wrench_body, "the perturbation");
  io.SizedVec(s.inject_tau, static_cast<uint64_t>(n), "the injected torque");
  io.Fixed(s.inject_force, "the injected force");
  io.I(s.grab_body, "the perturbation");
  for (Eigen::Vector3d* v : {&s.grab_point, &s.grab_origin, &s.grab_dir}) {
    io.Fixed(*v, "the perturbation");
  }
  VisitEvents(io, s);
  VisitLearning(io, s);
  io.U(s.log_rows, "the log's rows");
}

nlohmann::json IdentityJson(const StateIdentity& id) {
  return {{"scenario", id.scenario},
          {"reference_key", id.reference_key},
          {"controller", id.controller},
          {"dof", id.dof},
          {"dt", id.dt},
          {"tick", id.tick},
          {"t", id.t}};
}

}  // namespace

std::string StateFileBytes(const StateIdentity& id, const SessionState& state) {
  if (!state.with_history) {
    throw std::logic_error("StateFileBytes: the state must be saved with its history");
  }
  Writer w;
  w.out.append(kMagic, kMagicSize);
  std::string head =
      IdentityJson(id).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  w.Text(head, "identity");
  VisitState(w, const_cast<SessionState&>(state));
  const uint32_t crc = Crc32(w.out.data(), w.out.size());
  w.Raw(crc);
  return std::move(w.out);
}

void ParseStateFile(const std::string& bytes, const std::string& path, StateIdentity* id,
                    SessionState* state) {
  auto bad = [&](const std::string& what) {
    return ScenarioError(path + ": not a state file armlab wrote (" + what + ")");
  };
  if (bytes.compare(0, kMagicSize, kMagic) != 0) throw bad("no armlab-state 1 header");
  uint32_t crc = 0;
  if (bytes.size() < kMagicSize + sizeof crc) throw bad("truncated before its checksum");
  const size_t body = bytes.size() - sizeof crc;
  std::memcpy(&crc, bytes.data() + body, sizeof crc);
  if (Crc32(bytes.data(), body) != crc) {
    throw ScenarioError(path +
                        ": the state file is damaged or truncated (its CRC-32 does not match)");
  }
  Reader r(bytes, kMagicSize, body, path);
  std::string head;
  r.Text(head, "the identity");
  const nlohmann::json j = nlohmann::json::parse(head, nullptr, false);
  if (!j.is_object()) throw bad("the identity is not a JSON object");
  try {
    id->scenario = j.at("scenario").get<std::string>();
    id->reference_key = j.at("reference_key").get<std::string>();
    id->controller = j.at("controller").get<std::string>();
    id->dof = j.at("dof").get<int>();
    id->dt = j.at("dt").get<double>();
    id->tick = j.at("tick").get<long>();
    id->t = j.at("t").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw bad(std::string("the identity: ") + e.what());
  }
  if (id->dof < 1 || id->dof > kMaxSessionJoints || !(id->dt > 0) || !std::isfinite(id->dt) ||
      id->tick < 0 || !std::isfinite(id->t)) {
    throw bad("the identity's sizes are out of range");
  }
  SessionState& s = *state;
  s.controller = id->controller;
  s.dof = id->dof;
  s.dt = id->dt;
  s.with_history = true;
  try {
    VisitState(r, s);
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    if (what.rfind(path, 0) == 0) throw;
    throw ScenarioError(path + ": " + what);
  }
  if (r.left() != 0) throw bad("bytes after the state");
  if (s.tick != id->tick || s.t != id->t) throw bad("the state's tick differs from its identity");
  if (s.inject_tau.size() != 0 && s.inject_tau.size() != s.dof) throw bad("the injected torque");
  if (s.event_samples.size() != 3 * s.events.samples) throw bad("the open event's samples");
  // The lengths a checkpoint records against what the file holds.
  const EventTracker::Checkpoint& c = s.events;
  if (s.event_list.size() != c.events || (c.open && c.events == 0) ||
      c.history_count > c.history.size() ||
      (c.history_head >= c.history.size() && c.history_head)) {
    throw bad("the event tracker's lengths");
  }
  const Learning& l = s.learning_result;
  for (const std::vector<double>* v : {&l.t, &l.f_err, &l.f_err_nominal, &l.m_err, &l.c_err,
                                       &l.g_err, &l.w_M, &l.w_C, &l.w_G, &l.w_F}) {
    if (v->size() != s.learning.series) throw bad("the learning series' lengths");
  }
  if (l.windows.size() != s.learning.windows || s.learning.ticks < 0 || s.learning.in_window < 0) {
    throw bad("the learning tracker's lengths");
  }
  if (s.sample.q.size() != s.dof) throw bad("the tick record");
}

void ReadStateFile(const std::string& path, StateIdentity* id, SessionState* state) {
  ParseStateFile(ReadInputFile(path, kStateFile), path, id, state);
}

std::string StateIdentityDifferences(const StateIdentity& id, const std::string& scenario,
                                     const std::string& reference_key,
                                     const std::string& controller) {
  std::string differs;
  auto add = [&](const std::string& what) { differs += (differs.empty() ? "" : "; ") + what; };
  if (id.scenario != scenario) add("scenario '" + id.scenario + "' (this run: '" + scenario + "')");
  if (id.controller != controller) {
    add("controller " + id.controller + " (this run: " + controller + ")");
  }
  if (id.reference_key != reference_key) {
    // Name the parts of the key that differ (urdf, control_hz, trajectory, ...).
    const nlohmann::json a = nlohmann::json::parse(id.reference_key, nullptr, false);
    const nlohmann::json b = nlohmann::json::parse(reference_key, nullptr, false);
    std::string fields;
    if (a.is_object() && b.is_object()) {
      for (const auto& [key, value] : b.items()) {
        if (!a.contains(key) || a[key] != value) fields += (fields.empty() ? "" : ", ") + key;
      }
    }
    add("the arm, rate, duration or trajectory (" +
        (fields.empty() ? std::string("the key") : fields) + ")");
  }
  return differs;
}

void CheckStateIdentity(const std::string& path, const StateIdentity& id,
                        const Scenario& scenario) {
  const std::string differs =
      StateIdentityDifferences(id, scenario.name, ReferenceKey(scenario), scenario.controller.name);
  if (!differs.empty()) {
    throw ScenarioError(path + ": the state file is for another run: " + differs);
  }
}

}  // namespace armlab::sim
