// A full-state snapshot of a Session (issue 20 item 1): everything the next Step() reads that
// is not a setting, so that Session::RestoreState(s) followed by Step() gives bit-identical
// ticks (tests/headless/session_state_test.cpp checks every controller). What it holds:
//   - time: the tick, t, the run's status;
//   - the plant (BulletPlant::SaveState): q, qd, the last step's reports, the held joint
//     disturbance and external wrenches, the stick-slip friction solver's warm start;
//   - the controller's internal state (Controller::SaveState: the observer, the RBF or fuzzy
//     weights, the last command, the held diagnostics);
//   - the disturbance generators: the noise generator (mt19937_64 and the normal
//     distribution's cached value), the one-shot force step's end time and force, the
//     injected impulse's tick, the injected torque and tip force, the mouse perturbation's
//     spring (body, point, ray; its stiffness is a setting). The scheduled force step, the
//     sinusoidal tau_d and the scheduled impulse are functions of t, so t is their state;
//   - the tick record (the last Sample: what the GUI shows of that moment), the running
//     metrics and their accumulators (MetricsAccumulator), the event tracker and the learning
//     tracker (their sums, the last event; with_history also the event list, the open event's
//     samples and the learning series).
// Not in it (settings, the session's own): gains, disturbance parameters, the interactive
// force's magnitude and direction, the scenario, the reference, passes, the log's rows.
//
// The state file (`armlab run --save-state-at T --state-out FILE`, `--from-state FILE`; the
// Python module's Session.state()): "armlab-state 1\n", a JSON identity (scenario name, the
// reference key: arm path + URDF digest, trajectory, rate and duration; controller, dof, dt,
// tick, t), the binary state in a fixed order (native doubles and integers: a state file is
// for the machine that wrote it, like the reference files), and a CRC-32 of everything before
// it. A damaged or truncated file, a NaN or inf in its numbers (except an unsettled event's
// settling time), or sizes that do not fit are refused (ScenarioError naming the file, exit 2);
// so is a file for another arm, trajectory, rate, duration, scenario, controller or joint
// count, naming what differs.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "app/lab/events.h"
#include "app/lab/learning.h"
#include "app/lab/metrics.h"
#include "app/lab/record.h"
#include "engine/model/input_file.h"

namespace armlab::sim {

class Session;
struct Scenario;

// A state file's size cap (a few MB for the arms here; bounds what a damaged length can ask).
inline constexpr InputKind kStateFile{"state file", 256 * kMiB};

struct SessionState {
  // Identity.
  std::string controller;  // Controller::Name()
  int dof = 0;
  double dt = 0.0;
  uint64_t timeline = 0;  // Session::timeline() at the save
  bool with_history = false;
  // Time.
  long tick = 0;
  double t = 0.0;
  int status = 0;                        // Session::Status
  std::vector<double> plant;             // BulletPlant::SaveState
  std::vector<double> controller_state;  // Controller::SaveState
  Sample sample;                         // the last tick record
  Metrics metrics;
  MetricsAccumulator scores;
  // Disturbance generators.
  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  double step_until = -1.0;
  Eigen::Vector3d step_force = Eigen::Vector3d::Zero();
  long impulse_tick = -1;
  Eigen::Vector3d impulse_force = Eigen::Vector3d::Zero();
  int grab_wrench_body = -1;
  Eigen::VectorXd inject_tau;  // empty: none
  Eigen::Vector3d inject_force = Eigen::Vector3d::Zero();
  int grab_body = -1;
  Eigen::Vector3d grab_point = Eigen::Vector3d::Zero(), grab_origin = Eigen::Vector3d::Zero(),
                  grab_dir = Eigen::Vector3d::UnitX();
  // Trackers.
  EventTracker::Checkpoint events;
  std::vector<double> event_samples;  // the open event's samples, 3 per tick (see SaveState)
  LearningTracker::Checkpoint learning;
  size_t log_rows = 0;  // the log's rows at the save
  // The histories (with_history only).
  std::vector<ResponseEvent> event_list;
  Learning learning_result;

  // Bytes held (capacities of the vectors included; not the allocator's overhead).
  size_t Bytes() const;
};

// Who a state belongs to: what the file records and the loader compares.
struct StateIdentity {
  std::string scenario;       // the scenario's name
  std::string reference_key;  // ReferenceKey(scenario): arm, trajectory, rate, duration
  std::string controller;
  int dof = 0;
  double dt = 0.0;
  long tick = 0;
  double t = 0.0;
};
StateIdentity IdentityOf(const Session& session, const SessionState& state);

// The state file's bytes, and the file itself (atomic, app/lab/output_dir.h OutputFile;
// std::runtime_error naming the file on a write error). `state` must carry its history.
std::string StateFileBytes(const StateIdentity& id, const SessionState& state);
void WriteStateFile(const std::string& path, const StateIdentity& id, const SessionState& state);
// Parses a state file (ScenarioError naming `path`: not a state file, damaged, truncated,
// non-finite numbers, sizes out of range).
void ParseStateFile(const std::string& bytes, const std::string& path, StateIdentity* id,
                    SessionState* state);
// ReadInputFile (regular file, size cap kStateFile) then ParseStateFile.
void ReadStateFile(const std::string& path, StateIdentity* id, SessionState* state);
// Throws ScenarioError naming `path` and every field of the identity that differs from the
// session's (arm, trajectory, rate, duration, scenario, controller, joint count).
void CheckStateIdentity(const std::string& path, const StateIdentity& id, const Session& session);
// The same before a session is built (the joint count is then checked by RestoreState).
void CheckStateIdentity(const std::string& path, const StateIdentity& id, const Scenario& scenario);
// What differs between `id` and a run of this scenario name, reference key and controller,
// in words ("" when nothing does).
std::string StateIdentityDifferences(const StateIdentity& id, const std::string& scenario,
                                     const std::string& reference_key,
                                     const std::string& controller);
// ReadStateFile + CheckStateIdentity + Session::RestoreState (ScenarioError on any failure).
void RestoreStateFile(const std::string& path, Session* session);

}  // namespace armlab::sim
