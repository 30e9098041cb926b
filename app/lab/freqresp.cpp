#include "app/lab/freqresp.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/lab/number_format.h"
#include "app/lab/session.h"
#include "app/lab/svg_plot.h"
#include "engine/model/dynamics.h"

namespace armlab::sim {

namespace {

constexpr double kPi = 3.141592653589793;

double ThreadCpu() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string Where(const Scenario& s) { return s.path.empty() ? std::string("freqresp") : s.path; }

// The harmonics of the window the multisine excites: log-spaced from the band's low end to its
// high end, every harmonic where the log spacing is finer than one.
std::vector<long> Harmonics(double f0, double f_lo, double f_hi, int per_decade, long nyquist) {
  const long h_lo = std::max(1L, static_cast<long>(std::ceil(f_lo / f0 - 1e-9)));
  const long h_hi = std::min(nyquist - 1, static_cast<long>(std::floor(f_hi / f0 + 1e-9)));
  std::vector<long> h;
  if (h_hi < h_lo) return h;
  const double decades = std::log10(static_cast<double>(h_hi) / static_cast<double>(h_lo));
  const int steps = std::max(1, static_cast<int>(std::ceil(decades * per_decade)));
  for (int i = 0; i <= steps; ++i) {
    const long k = std::lround(static_cast<double>(h_lo) *
                               std::pow(static_cast<double>(h_hi) / h_lo, double(i) / steps));
    if (h.empty() || k > h.back()) h.push_back(k);
  }
  return h;
}

struct Measurement {
  std::vector<FreqRespLine> lines;
  std::string status = "finished";
  double peak = 0.0;
};

// `done0` / `share`: the fraction of the call's ticks before this measurement and its own share
// of them (spec.progress).
Measurement Measure(const Scenario& run, const FreqRespSpec& spec, const std::vector<long>& h,
                    long N, double line_amp, int settle, int periods, double done0, double share) {
  Measurement out;
  SessionOptions options;
  options.stop = spec.stop;
  Session session(run, options);
  const int n = session.dof();
  const size_t K = h.size();
  std::vector<double> phase(K);
  for (size_t k = 0; k < K; ++k) {  // Schroeder: phi_k = -pi k (k - 1) / K, k = 1..K
    const double kk = static_cast<double>(k + 1);
    phase[k] = -kPi * kk * (kk - 1.0) / static_cast<double>(K);
  }
  // One period of u, and the DFT twiddles exp(-j 2 pi m / N).
  std::vector<double> u(static_cast<size_t>(N), 0.0);
  std::vector<std::complex<double>> tw(static_cast<size_t>(N));
  for (long m = 0; m < N; ++m) tw[static_cast<size_t>(m)] = std::polar(1.0, -2.0 * kPi * m / N);
  for (long i = 0; i < N; ++i) {
    double v = 0.0;
    for (size_t k = 0; k < K; ++k)
      v += line_amp * std::cos(2.0 * kPi * static_cast<double>((h[k] * i) % N) / N + phase[k]);
    u[static_cast<size_t>(i)] = v;
    out.peak = std::max(out.peak, std::abs(v));
  }
  std::vector<std::complex<double>> U(K), Syu(K, 0.0);
  std::vector<double> Syy(K, 0.0);
  for (size_t k = 0; k < K; ++k) {
    std::complex<double> s = 0.0;
    for (long i = 0; i < N; ++i)
      s += u[static_cast<size_t>(i)] * tw[static_cast<size_t>((h[k] * i) % N)];
    U[k] = s;
  }
  Eigen::VectorXd inject = Eigen::VectorXd::Zero(n);
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  axis[spec.axis] = 1.0;
  const int j = spec.joint - 1;
  std::vector<double> y(static_cast<size_t>(N));
  const long total = static_cast<long>(settle + periods) * N;
  int averaged = 0;
  for (long t = 0; t < total; ++t) {
    if (spec.stop && spec.stop->load(std::memory_order_relaxed)) {
      throw Interrupted("interrupted at t = " + std::to_string(session.time()) + " s");
    }
    const double v = u[static_cast<size_t>(t % N)];
    if (spec.input == FreqRespSpec::Input::kJointTorque) {
      inject[j] = v;
      session.SetInjectedTorque(inject);
    } else {
      session.SetInjectedTipForce(v * axis);
    }
    if (!session.Step()) {
      out.status = session.status() == Session::Status::kDiverged ? session.message()
                                                                  : "the reference ended";
      break;
    }
    const Sample& s = session.last();
    y[static_cast<size_t>(t % N)] =
        spec.input == FreqRespSpec::Input::kJointTorque ? s.e[j] : s.e_p.dot(axis);
    if (spec.progress && t % N == N - 1)
      spec.progress(done0 + share * static_cast<double>(t + 1) / static_cast<double>(total));
    if (t % N == N - 1 && t / N >= settle) {  // one more period to average
      for (size_t k = 0; k < K; ++k) {
        std::complex<double> Y = 0.0;
        for (long i = 0; i < N; ++i)
          Y += y[static_cast<size_t>(i)] * tw[static_cast<size_t>((h[k] * i) % N)];
        Syu[k] += Y * std::conj(U[k]);
        Syy[k] += std::norm(Y);
      }
      ++averaged;
    }
  }
  if (averaged == 0) return out;
  const double f0 = 1.0 / (static_cast<double>(N) * session.reference().dt);
  double unwrap = 0.0, prev = 0.0;
  for (size_t k = 0; k < K; ++k) {
    const double suu = std::norm(U[k]);
    FreqRespLine L;
    L.f_Hz = static_cast<double>(h[k]) * f0;
    L.H = Syu[k] / (suu * averaged);
    L.gain = std::abs(L.H);
    L.coherence = Syy[k] > 0.0 ? std::norm(Syu[k]) / (suu * Syy[k] * averaged) : 0.0;
    // Phase unwrapped from the lowest line (which is in (-180, 180]).
    double ph = std::arg(L.H) * 180.0 / kPi;
    if (k > 0) {
      while (ph + unwrap - prev > 180.0) unwrap -= 360.0;
      while (ph + unwrap - prev < -180.0) unwrap += 360.0;
    }
    L.phase_deg = ph + unwrap;
    prev = L.phase_deg;
    out.lines.push_back(L);
  }
  return out;
}

}  // namespace

Scenario FreqRespScenario(const Scenario& scenario, const FreqRespSpec& spec,
                          Eigen::VectorXd* hold_q) {
  Scenario s = scenario;
  if (!spec.hold) return s;
  Eigen::VectorXd q = spec.hold_q;
  if (q.size() == 0) {
    Scenario first = scenario;
    first.duration_s = 1.0 / scenario.rates.control_hz;
    q = BuildSharedReference(first)->q[0];
  }
  const int n = LoadScenarioModel(scenario).dof();
  if (q.size() != n) {
    throw ScenarioError(Where(scenario) + ": the held pose has " + std::to_string(q.size()) +
                        " values; the arm has " + std::to_string(n) + " joints");
  }
  s.trajectory = TrajectorySpec();
  s.trajectory.kind = TrajectorySpec::Kind::kJoint;
  Waypoint a, b;
  a.time_s = 0.0;
  b.time_s = std::max(s.duration_s, 1.0);
  a.q_rad = b.q_rad = q;
  s.trajectory.waypoints = {a, b};
  if (hold_q) *hold_q = q;
  return s;
}

FreqRespResult MeasureFrequencyResponse(const Scenario& scenario, const FreqRespSpec& spec) {
  const double cpu0 = ThreadCpu();
  const double dt = 1.0 / scenario.rates.control_hz;
  const std::string where = Where(scenario);
  const double nyquist_Hz = 0.5 / dt;
  if (!(spec.f_lo_Hz > 0.0) || !(spec.f_hi_Hz > spec.f_lo_Hz) || !(spec.f_hi_Hz < nyquist_Hz)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  ": the band %g:%g Hz must satisfy 0 < F1 < F2 < %g Hz (half the control rate)",
                  spec.f_lo_Hz, spec.f_hi_Hz, nyquist_Hz);
    throw ScenarioError(where + buf);
  }
  const long N = std::lround(1.0 / (spec.f_lo_Hz * dt));  // ticks per window
  const double f0 = 1.0 / (static_cast<double>(N) * dt);
  const std::vector<long> h =
      Harmonics(f0, spec.f_lo_Hz, spec.f_hi_Hz, std::max(1, spec.lines_per_decade), N / 2);
  if (h.empty()) throw ScenarioError(where + ": no frequency line in the band");
  if (spec.settle_periods < 0 || spec.periods < 1)
    throw ScenarioError(where + ": expected settle >= 0 and at least one averaged period");
  if (!(spec.amplitude >= 0.0) || !std::isfinite(spec.amplitude))
    throw ScenarioError(where + ": --amplitude must be a finite number >= 0");
  FreqRespResult r;
  r.period_s = static_cast<double>(N) * dt;
  r.settle_periods = spec.settle_periods;
  r.periods = spec.periods;
  Scenario run = FreqRespScenario(scenario, spec, &r.hold_q);
  const int n = LoadScenarioModel(run).dof();
  if (spec.input == FreqRespSpec::Input::kJointTorque && (spec.joint < 1 || spec.joint > n)) {
    throw ScenarioError(where + ": --joint " + std::to_string(spec.joint) +
                        ": the arm has joints 1.." + std::to_string(n));
  }
  if (spec.input == FreqRespSpec::Input::kEeForce && (spec.axis < 0 || spec.axis > 2))
    throw ScenarioError(where + ": --axis: expected x, y or z");
  const double window_s = static_cast<double>(spec.settle_periods + spec.periods) * r.period_s;
  if (spec.hold) {
    run.duration_s = window_s + dt;  // one tick to spare
    run.trajectory.waypoints.back().time_s = run.duration_s;
  } else {
    // On the scenario's reference: as many periods as its duration holds.
    const int fits = static_cast<int>(std::floor(scenario.duration_s / r.period_s + 1e-9));
    if (fits < spec.settle_periods + 1) {
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    ": duration_s %g s holds %d window(s) of %g s; the measurement needs %d "
                    "(settle %d + at least one)",
                    scenario.duration_s, fits, r.period_s, spec.settle_periods + 1,
                    spec.settle_periods);
      throw ScenarioError(where + buf);
    }
    r.periods = std::min(spec.periods, fits - spec.settle_periods);
  }
  r.amplitude = spec.amplitude > 0.0
                    ? spec.amplitude
                    : (spec.input == FreqRespSpec::Input::kJointTorque ? 0.2 : 1.0);
  r.line_amplitude = r.amplitude * std::sqrt(2.0 / static_cast<double>(h.size()));
  {
    SessionOptions options;
    options.stop = spec.stop;
    Session probe(run, options);
    r.controller = probe.controller_name();
    r.dt = probe.reference().dt;
    for (const auto& p : probe.Params()) {
      if (p.name == "lambda") r.lambda = *p.value;
      if (p.name == "kv") r.kv = *p.value;
    }
    if (spec.input == FreqRespSpec::Input::kJointTorque) {
      ArmData data(probe.true_model());
      const Eigen::VectorXd q = spec.hold ? r.hold_q : probe.reference().q[0];
      const Eigen::MatrixXd M = MassMatrix(probe.true_model(), data, q);
      r.minv_jj = M.inverse()(spec.joint - 1, spec.joint - 1);
    }
  }
  const double share = spec.linearity ? 0.5 : 1.0;
  Measurement m =
      Measure(run, spec, h, N, r.line_amplitude, spec.settle_periods, r.periods, 0.0, share);
  r.lines = std::move(m.lines);
  r.status = m.status;
  r.peak = m.peak;
  if (spec.linearity && r.status == "finished") {
    Measurement half = Measure(run, spec, h, N, 0.5 * r.line_amplitude, spec.settle_periods,
                               r.periods, share, share);
    r.half = std::move(half.lines);
    double worst = 0.0;
    bool any = false;
    for (size_t k = 0; k < r.lines.size() && k < r.half.size(); ++k) {
      if (r.lines[k].coherence > 0.9 && r.half[k].coherence > 0.9 && r.half[k].gain > 0) {
        worst = std::max(worst, std::abs(20.0 * std::log10(r.lines[k].gain / r.half[k].gain)));
        any = true;
      }
    }
    r.linearity_db = any ? worst : NAN;
  }
  r.cpu_s = ThreadCpu() - cpu0;
  return r;
}

std::complex<double> DisturbanceSensitivityCtc(double f_Hz, double lambda, double kv,
                                               double minv_jj, double dt, bool sampled) {
  const double kd = lambda + kv, kp = kv * lambda;
  const std::complex<double> s(0.0, 2.0 * kPi * f_Hz);
  if (!sampled) return -minv_jj / (s * s + kd * s + kp);
  const double T = dt;
  const double a00 = 1.0 - 0.5 * T * T * kp, a01 = T - 0.5 * T * T * kd;
  const double a10 = -T * kp, a11 = 1.0 - T * kd;
  const double b0 = -0.5 * T * T, b1 = -T;
  const std::complex<double> z = std::exp(s * T);
  const std::complex<double> det = (z - a00) * (z - a11) - a01 * a10;
  return minv_jj * ((z - a11) * b0 + a01 * b1) / det;
}

namespace {

// Whether ctc's analytic response applies (a joint input, ctc's gains and M^-1_JJ known).
bool HasCtcTheory(const FreqRespResult& r, const FreqRespSpec& spec) {
  return spec.input == FreqRespSpec::Input::kJointTorque && r.controller == "ctc" &&
         std::isfinite(r.lambda) && std::isfinite(r.kv) && std::isfinite(r.minv_jj);
}

double Db(double g) { return 20.0 * std::log10(g); }

// freqresp.csv: f_Hz, gain, phase_deg, coherence, one row per line.
std::string WriteFreqRespCsv(const FreqRespResult& r, const std::string& dir, bool joint) {
  const char* gain_col = joint ? "gain_rad_per_Nm" : "gain_m_per_N";
  const std::string path = dir + "/freqresp.csv";
  std::ofstream f(path);
  f << "f_Hz," << gain_col << ",phase_deg,coherence\n";
  char buf[160];
  for (const auto& L : r.lines) {
    std::snprintf(buf, sizeof buf, "%.10g,%.10g,%.10g,%.10g\n", L.f_Hz, L.gain, L.phase_deg,
                  L.coherence);
    f << buf;
  }
  if (!f) throw std::runtime_error("cannot write " + path);
  return path;
}

// freqresp.json: the settings, the amplitude, the linearity check and ctc's theory.
nlohmann::ordered_json FreqRespJson(const FreqRespResult& r, const FreqRespSpec& spec, bool joint,
                                    bool theory) {
  const double ctc_lambda = r.lambda, ctc_kv = r.kv, dt = r.dt;
  auto db = Db;
  nlohmann::ordered_json j;
  j["controller"] = r.controller;
  j["status"] = r.status;
  j["input"] = joint ? "joint_torque" : "ee_force";
  if (joint) {
    j["joint"] = spec.joint;
  } else {
    j["axis"] = std::string(1, "xyz"[spec.axis]);
  }
  j["output"] = joint ? "e_J = q_d,J - q_J (rad)" : "e_p along the axis (m)";
  j["band_Hz"] = {spec.f_lo_Hz, spec.f_hi_Hz};
  j["excitation"] =
      "periodic multisine, Schroeder phases, log-spaced harmonics of the window, held over each "
      "control period";
  j["amplitude_rms"] = r.amplitude;
  j["amplitude_unit"] = joint ? "N m" : "N";
  j["line_amplitude"] = r.line_amplitude;
  j["peak"] = r.peak;
  j["lines"] = r.lines.size();
  j["window_s"] = r.period_s;
  j["settle_periods"] = r.settle_periods;
  j["averaged_periods"] = r.periods;
  j["pose"] = spec.hold ? "held" : "reference";
  if (r.hold_q.size())
    j["hold_q_rad"] = std::vector<double>(r.hold_q.data(), r.hold_q.data() + r.hold_q.size());
  if (std::isfinite(r.minv_jj)) j["minv_jj"] = r.minv_jj;
  if (std::isfinite(r.lambda)) j["gains"]["lambda"] = r.lambda;
  if (std::isfinite(r.kv)) j["gains"]["kv"] = r.kv;
  j["cpu_s"] = r.cpu_s;
  if (!r.half.empty()) {
    j["linearity"] = {{"second_amplitude_rms", 0.5 * r.amplitude},
                      {"max_gain_difference_db", std::isfinite(r.linearity_db)
                                                     ? nlohmann::ordered_json(r.linearity_db)
                                                     : nlohmann::ordered_json(nullptr)}};
  }
  if (theory) {
    // ctc's analytic response, continuous and sampled, and the worst difference to it over the
    // coherent lines.
    double worst_c = 0.0, worst_s = 0.0;
    auto& lines = j["theory"]["lines"] = nlohmann::ordered_json::array();
    for (const auto& L : r.lines) {
      const double gc =
          std::abs(DisturbanceSensitivityCtc(L.f_Hz, ctc_lambda, ctc_kv, r.minv_jj, dt, false));
      const double gs =
          std::abs(DisturbanceSensitivityCtc(L.f_Hz, ctc_lambda, ctc_kv, r.minv_jj, dt, true));
      if (L.coherence > 0.9) {
        worst_c = std::max(worst_c, std::abs(db(L.gain / gc)));
        worst_s = std::max(worst_s, std::abs(db(L.gain / gs)));
      }
      lines.push_back({{"f_Hz", L.f_Hz}, {"continuous", gc}, {"sampled", gs}});
    }
    j["theory"]["lambda"] = ctc_lambda;
    j["theory"]["kv"] = ctc_kv;
    j["theory"]["max_db_to_continuous"] = worst_c;
    j["theory"]["max_db_to_sampled"] = worst_s;
  }
  return j;
}

// bode.svg: gain (dB), phase and coherence over log10 f, with ctc's theory when it applies.
std::string WriteBodeSvg(const FreqRespResult& r, const FreqRespSpec& spec, const std::string& dir,
                         const std::string& title, bool joint, bool theory) {
  const double ctc_lambda = r.lambda, ctc_kv = r.kv, dt = r.dt;
  auto db = Db;
  // The Bode plot: gain (dB), phase, coherence over log10 f.
  PlotPanel g, p, c;
  const std::string xl = "frequency: log10(f / 1 Hz) (0 = 1 Hz, 1 = 10 Hz, 2 = 100 Hz)";
  g.title = std::string("|e / ") + (joint ? "d|, joint " + std::to_string(spec.joint)
                                          : std::string("F|, axis ") + "xyz"[spec.axis]);
  g.x_label = p.x_label = c.x_label = xl;
  g.y_label = joint ? "gain (dB re 1 rad/(N m))" : "gain (dB re 1 m/N)";
  p.title = "phase";
  p.y_label = "phase (deg)";
  c.title = "coherence";
  c.y_label = "gamma^2";
  auto add = [&](const std::vector<FreqRespLine>& lines, const std::string& label, bool dashed) {
    PlotSeries sg{label, {}, {}, dashed}, sp{label, {}, {}, dashed}, sc{label, {}, {}, dashed};
    for (const auto& L : lines) {
      const double x = std::log10(L.f_Hz);
      sg.x.push_back(x);
      sg.y.push_back(db(L.gain));
      sp.x.push_back(x);
      sp.y.push_back(L.phase_deg);
      sc.x.push_back(x);
      sc.y.push_back(L.coherence);
    }
    g.series.push_back(sg);
    p.series.push_back(sp);
    c.series.push_back(sc);
  };
  char amp[64];
  std::snprintf(amp, sizeof amp, "measured, %.3g %s RMS", r.amplitude, joint ? "N m" : "N");
  add(r.lines, amp, false);
  if (!r.half.empty()) {
    std::snprintf(amp, sizeof amp, "measured, %.3g %s RMS", 0.5 * r.amplitude, joint ? "N m" : "N");
    add(r.half, amp, true);
  }
  if (theory) {
    for (bool sampled : {false, true}) {
      PlotSeries sg{sampled ? "ctc theory, sampled (ZOH)" : "ctc theory, continuous", {}, {}, true};
      for (const auto& L : r.lines) {
        const auto H =
            DisturbanceSensitivityCtc(L.f_Hz, ctc_lambda, ctc_kv, r.minv_jj, dt, sampled);
        sg.x.push_back(std::log10(L.f_Hz));
        sg.y.push_back(db(std::abs(H)));
      }
      g.series.push_back(sg);  // gain only: the theory's phase is not unwrapped
    }
  }
  const std::string svg = dir + "/bode.svg";
  WriteSvg(svg, title, {g, p, c});
  return svg;
}

}  // namespace

std::vector<std::string> WriteFreqRespOutputs(const FreqRespResult& r, const FreqRespSpec& spec,
                                              const std::string& dir, const std::string& title) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  const bool joint = spec.input == FreqRespSpec::Input::kJointTorque;
  const bool theory = HasCtcTheory(r, spec);
  std::vector<std::string> files;
  files.push_back(WriteFreqRespCsv(r, dir, joint));
  const nlohmann::ordered_json j = FreqRespJson(r, spec, joint, theory);
  {
    const std::string path = dir + "/freqresp.json";
    std::ofstream f(path);
    f << j.dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write " + path);
    files.push_back(path);
  }
  files.push_back(WriteBodeSvg(r, spec, dir, title, joint, theory));
  return files;
}

}  // namespace armlab::sim
