// A measured frequency response of the closed loop (issue 20 item 3): `armlab freqresp`, the
// lesson "observer bandwidth", and the theory it is checked against.
//
// The excitation is a periodic multisine, not a chirp: every line is an integer number of
// periods of the window (the lowest frequency of the band, rounded to whole ticks), so that
// after a few periods to settle every period is the same for a linear loop and the DFT of a
// period has no leakage; lines are log-spaced harmonics of the window's frequency (every
// harmonic at the low end), equal amplitudes, Schroeder phases (phi_k = -pi k (k - 1) / K) for
// a low crest factor. It is injected as a disturbance torque at one joint (the plant's joint
// disturbance, held over each control period: the controller does not see it) or as a tip
// force along one axis. Per period p the DFT at each line gives U_p, Y_p; the H1 estimate is
// H = S_yu / S_uu with S_yu = mean_p Y_p conj(U_p), S_uu = mean_p |U_p|^2, and the coherence
// gamma^2 = |S_yu|^2 / (S_uu S_yy): 1 for a linear, noise-free loop, lower where the response
// changes from period to period (noise, learning, a nonlinearity that does not repeat).
//
// y is the tick record's error at the tick's start (e_J = q_d,J - q_J, or the tip error e_p
// along the axis) and u the value held over that tick, so H is the sampled loop's response
// from the held input to the sampled error (DisturbanceSensitivityCtc below for its theory).
#pragma once

#include <atomic>
#include <complex>
#include <functional>
#include <string>
#include <vector>

#include "app/lab/scenario.h"

namespace armlab::sim {

struct FreqRespSpec {
  enum class Input { kJointTorque, kEeForce };
  Input input = Input::kJointTorque;
  int joint = 1;  // 1-based: the injected joint and the measured error's
  int axis = 2;   // ee_force: 0, 1, 2 = x, y, z (base frame)
  double f_lo_Hz = 0.5, f_hi_Hz = 100.0;
  double amplitude = 0.0;     // RMS of the multisine (N m or N); 0: 0.2 N m, 1 N
  int lines_per_decade = 20;  // log-spaced harmonics (every one at the low end)
  int settle_periods = 2;
  int periods = 8;         // averaged
  bool hold = true;        // hold a pose (q_d constant) instead of the reference
  Eigen::VectorXd hold_q;  // the held pose (empty: q_d(0) of the scenario's reference)
  bool linearity = true;   // a second measurement at half the amplitude
  // Checked at every tick and while a reference is built (a signal's flag): the measurement
  // throws Interrupted (reference.h) within one tick of it.
  const std::atomic<bool>* stop = nullptr;
  // Called on the measuring thread after every period of the excitation with the fraction of
  // the call's ticks done (0..1, the linearity check's included); the window's progress bar.
  std::function<void(double)> progress;
};

struct FreqRespLine {
  double f_Hz = 0.0;
  std::complex<double> H;  // rad/(N m) (joint torque) or m/N (tip force)
  double gain = 0.0, phase_deg = 0.0, coherence = 0.0;
};

struct FreqRespResult {
  std::vector<FreqRespLine> lines;  // the measurement at `amplitude`
  std::vector<FreqRespLine> half;   // at amplitude / 2 (empty without the linearity check)
  double amplitude = 0.0;           // RMS (N m or N)
  double line_amplitude = 0.0;      // every line's amplitude
  double peak = 0.0;                // max |u| over a period
  double period_s = 0.0;
  int settle_periods = 0, periods = 0;
  Eigen::VectorXd hold_q;          // the held pose (empty: the scenario's reference)
  std::string controller, status;  // status: "finished", or the divergence message
  double cpu_s = 0.0;              // thread CPU time of the measurement(s)
  // The largest |gain(amplitude) / gain(amplitude / 2)| in dB over the lines where both
  // coherences exceed 0.9 (NaN without the check).
  double linearity_db = NAN;
  // Every line: [M^-1]_JJ of the true model at the held pose (joint torque input), for theory.
  double minv_jj = NAN;
  double lambda = NAN, kv = NAN;  // the controller's Lambda and kv (NaN: it has none)
  double dt = 0.001;              // the control period
};

// The scenario a measurement runs: its duration set to (settle + periods) windows, and when
// spec.hold, a joint trajectory that holds spec.hold_q (or q_d(0)). Throws ScenarioError.
Scenario FreqRespScenario(const Scenario& scenario, const FreqRespSpec& spec,
                          Eigen::VectorXd* hold_q);

// Runs the measurement (and the linearity check). Throws ScenarioError on a bad spec (band
// outside (0, Nyquist), joint or axis out of range, a reference too short for two periods).
FreqRespResult MeasureFrequencyResponse(const Scenario& scenario, const FreqRespSpec& spec);

// ctc's disturbance-to-error response at joint J on a held pose, exact model, no friction:
// M q_dd + h = tau + d with tau = M (q_dd_d + (Lambda + kv) e_dot + kv Lambda e) + h gives
//   e_ddot + (Lambda + kv) e_dot + kv Lambda e = -[M^-1 d],   e(s)/d_J(s) = -minv_jj / (s^2 +
//   (Lambda + kv) s + kv Lambda)
// (continuous); `sampled` instead: the control law computed at each tick and held with the
// disturbance over the tick (zero-order hold at the control period dt): per joint the exact
// discretisation of the double integrator driven by the held acceleration, e(k) sampled at
// the tick's start (H(z) = C (zI - A)^-1 B).
std::complex<double> DisturbanceSensitivityCtc(double f_Hz, double lambda, double kv,
                                               double minv_jj, double dt, bool sampled);

// DIR/freqresp.csv (f_Hz, gain_rad_per_Nm or gain_m_per_N, phase_deg, coherence), DIR/bode.svg,
// DIR/freqresp.json (amplitude, window, periods, CPU time, the linearity check; for ctc with a
// joint torque input the analytic response too, continuous and sampled, and the worst
// difference to each over the lines with coherence > 0.9). Returns the files written.
std::vector<std::string> WriteFreqRespOutputs(const FreqRespResult& r, const FreqRespSpec& spec,
                                              const std::string& dir, const std::string& title);

}  // namespace armlab::sim
