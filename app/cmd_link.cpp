// `armlab link`: drives the robot link from the command line (the GUI's Connect button does
// the same through LinkSession). Writes the desired/commanded/measured joints, round-trip
// times and events to CSV and prints a summary; exits 1 naming the fault when the link stops.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <thread>
#include <vector>

#include "app/command.h"
#include "engine/link/emulator.h"
#include "engine/link/joint_trajectory.h"
#include "engine/link/link_session.h"
#include "engine/link/real_arm.h"
#include "engine/model/dynamics.h"
#include "engine/model/model.h"

// The scenario loader and its IK'd reference (app/lab).
#include "app/lab/output_dir.h"
#include "app/lab/report.h"
#include "app/lab/scenario.h"
#include "app/lab/session.h"

namespace armlab::app {
namespace {

using link::DhJoints;
using link::LinkMode;
using link::LinkSession;
using link::LinkState;

std::atomic<bool> g_interrupted{false};
std::atomic<int> g_signal{0};  // the first stop signal, for the events and the message
// Longest --duration (s): an hour of samples at 100 Hz is about 100 MB of logs in memory.
constexpr double kMaxLinkDuration = 3600.0;
extern "C" void OnSignal(int sig) {
  int none = 0;
  g_signal.compare_exchange_strong(none, sig);
  g_interrupted = true;
}

struct LinkOptions {
  std::string device = "emu";
  std::string mode = "execute";
  std::string scenario;
  std::string trajectory;
  std::string out;
  std::string faults;
  std::string tables;
  double rate = 50.0;
  double duration = -1.0;
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  const std::size_t k =
      std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(p * v.size())) - 1);
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

// Tip positions of the paper's D-H arm (assets/r7f_arm.urdf, D-H base frame) for the
// Cartesian view of the same samples.
struct TipPositions {
  std::vector<Eigen::Vector3d> desired, measured;
};

TipPositions ComputeTips(const std::vector<link::LinkSample>& samples) {
  const ArmModel model = LoadUrdf(AssetPath("r7f_arm.urdf"));
  ArmData data(model);
  TipPositions tips;
  tips.desired.reserve(samples.size());
  tips.measured.reserve(samples.size());
  Eigen::VectorXd q(6);
  for (const auto& s : samples) {
    q = s.q_desired;
    tips.desired.push_back(TipPose(model, data, q).translation());
    q = s.q_measured;
    tips.measured.push_back(TipPose(model, data, q).translation());
  }
  return tips;
}

void WriteSamples(const std::string& path, const std::vector<link::LinkSample>& samples,
                  const TipPositions& tips) {
  std::ofstream f(path);
  if (!f) throw RunFailure("cannot write " + path);
  f << "time,tick,execute_time";
  for (const char* what : {"q_d", "q_cmd", "q_meas"})
    for (int j = 1; j <= 6; ++j) f << ',' << what << '_' << j << "_rad";
  for (const char* what : {"p_d", "p_meas"})
    for (const char* axis : {"x", "y", "z"}) f << ',' << what << '_' << axis << "_m";
  f << ",measured_valid,sent_motion,rtt_s,status_word\n";
  f.precision(9);
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    f << s.time_s << ',' << s.tick << ',' << s.execute_time_s;
    for (const DhJoints* q : {&s.q_desired, &s.q_commanded, &s.q_measured})
      for (int j = 0; j < 6; ++j) f << ',' << (*q)[j];
    for (const Eigen::Vector3d* p : {&tips.desired[k], &tips.measured[k]})
      for (int a = 0; a < 3; ++a) f << ',' << (*p)[a];
    char st[16];
    std::snprintf(st, sizeof(st), "0x%04X", s.status_word);
    f << ',' << s.measured_valid << ',' << s.sent_motion << ',' << s.rtt_s << ',' << st << '\n';
  }
}

void WriteEvents(const std::string& path, const std::vector<link::LinkEvent>& events) {
  std::ofstream f(path);
  if (!f) throw RunFailure("cannot write " + path);
  f << "time,event\n";
  for (const auto& e : events) {
    std::string text = e.text;
    std::replace(text.begin(), text.end(), '"', '\'');
    f << e.time_s << ",\"" << text << "\"\n";
  }
}

// What the simulated real arm did in a scenario: q(t) of the plant at every control tick.
struct RealPlan {
  std::shared_ptr<const ArmModel> model;
  link::RealJointPath path;
  std::string summary;  // the simulation's one-line summary
};

void WriteRealSamples(const std::string& path, const std::vector<link::LinkSample>& samples,
                      const RealPlan& plan) {
  std::ofstream f(path);
  if (!f) throw RunFailure("cannot write " + path);
  f << "time,tick,execute_time";
  for (const char* what : {"q_sim", "q_cmd", "q_meas"})
    for (int j = 0; j < link::kRealJoints; ++j)
      f << ',' << what << '_' << link::kRealJointNames[j] << "_rad";
  for (const char* what : {"p_sim", "p_meas"})
    for (const char* axis : {"x", "y", "z"}) f << ',' << what << '_' << axis << "_m";
  f << ",measured_valid,sent_motion,rtt_s,status_word\n";
  f.precision(9);
  ArmData data(*plan.model);
  for (const auto& s : samples) {
    f << s.time_s << ',' << s.tick << ',' << s.execute_time_s;
    for (const link::RealJoints* q : {&s.q_desired_real, &s.q_commanded_real, &s.q_measured_real})
      for (int j = 0; j < link::kRealJoints; ++j) f << ',' << (*q)[j];
    for (const link::RealJoints* q : {&s.q_desired_real, &s.q_measured_real}) {
      const Eigen::Vector3d p = link::RealTip(*plan.model, data, *q);
      for (int a = 0; a < 3; ++a) f << ',' << p[a];
    }
    char st[16];
    std::snprintf(st, sizeof(st), "0x%04X", s.status_word);
    f << ',' << s.measured_valid << ',' << s.sent_motion << ',' << s.rtt_s << ',' << st << '\n';
  }
}

// Simulates a scenario of the real arm (its controller, disturbances and the Bullet plant)
// and returns the joints the simulated arm followed: what the robot is then sent, unmapped.
std::unique_ptr<RealPlan> SimulateRealArm(const sim::Scenario& scenario) {
  sim::Session session(scenario);
  auto q = std::make_shared<std::vector<link::RealJoints>>();
  q->reserve(session.reference().size());
  const auto follow = [&q](const sim::Sample& tick) {
    link::RealJoints joints;
    for (int j = 0; j < link::kRealJoints; ++j) joints[j] = tick.q[j];
    q->push_back(joints);
  };
  if (session.RunToEnd(nullptr, follow) == sim::Session::Status::kDiverged)
    throw RunFailure(scenario.path + ": the simulation diverged: " + session.message());
  auto plan = std::make_unique<RealPlan>();
  plan->model = std::make_shared<const ArmModel>(session.true_model());
  plan->path.dt = session.reference().dt;
  plan->path.q = q;
  plan->summary = sim::Summary(session);
  return plan;
}

// q_d(t) of a scenario: its trajectory through the IK of app/lab (the same reference the
// headless run and the GUI use), sampled at the scenario's control rate.
std::unique_ptr<link::JointTrajectory> ScenarioTrajectory(const std::string& path) {
  const sim::Scenario scenario = sim::LoadScenario(path);
  const ArmModel model = sim::LoadScenarioModel(scenario);
  if (model.dof() != 6)
    throw InputError(path + ": urdf " + scenario.urdf + " has " + std::to_string(model.dof()) +
                     " joints; the robot link needs 6");
  const sim::Reference ref = sim::BuildReference(scenario, model);
  std::vector<double> t;
  std::vector<DhJoints> q;
  t.reserve(ref.size());
  q.reserve(ref.size());
  for (std::size_t k = 0; k < ref.size(); ++k) {
    t.push_back(ref.t[k] - ref.t[0]);
    q.push_back(ref.q[k].head<6>());
  }
  return std::make_unique<link::JointTrajectory>(
      link::JointTrajectory::FromSamples(std::move(t), std::move(q), "scenario " + path));
}

// The options' consistency (exit 2 on a contradiction) and the mode they ask for.
LinkMode CheckLinkOptions(const LinkOptions& o) {
  LinkMode mode = LinkMode::kExecute;
  if (o.mode == "mirror") mode = LinkMode::kMirror;
  if (o.mode == "monitor") mode = LinkMode::kMonitor;
  if (!o.faults.empty() && o.device != "emu")
    throw InputError("--faults needs --device emu (faults are injected by the emulator)");
  if (!o.scenario.empty() && !o.trajectory.empty())
    throw InputError("give either --scenario or --trajectory, not both");
  if (mode != LinkMode::kMonitor && o.trajectory.empty() && o.scenario.empty())
    throw InputError("--mode " + o.mode + " needs --trajectory FILE.csv|spiral (or --scenario)");
  return mode;
}

// What the link plays: a D-H joint trajectory (a CSV file, a scenario's reference, or the
// spiral, made once connected) or a real-arm scenario simulated beforehand.
struct LinkPlan {
  link::LinkConfig config;
  std::unique_ptr<link::JointTrajectory> trajectory;
  std::unique_ptr<RealPlan> real;
};

LinkPlan BuildLinkPlan(const LinkOptions& o, LinkMode mode) {
  LinkPlan plan;
  plan.config.device = o.device;
  plan.config.tables_dir = o.tables;
  plan.config.rate_hz = o.rate;
  plan.config.emu_faults = o.faults;
  // emulator_frames.csv holds every frame of the run (bounded by the run, like the samples).
  plan.config.emu_log_frames = std::numeric_limits<std::size_t>::max();
  if (!o.faults.empty()) link::ParseFaultSpec(o.faults);  // bad spec: exit 2 below
  if (!o.trajectory.empty() && o.trajectory != "spiral")
    plan.trajectory =
        std::make_unique<link::JointTrajectory>(link::JointTrajectory::LoadCsv(o.trajectory));
  if (!o.scenario.empty()) {
    const sim::Scenario scenario = sim::LoadScenario(o.scenario);
    if (link::IsRealArm(sim::LoadScenarioModel(scenario))) {
      if (mode != LinkMode::kExecute)
        throw InputError("--scenario " + o.scenario +
                         ": a real-arm scenario runs in --mode execute");
      std::cout << "link: simulating " << o.scenario << " on the real arm's model ...\n";
      plan.real = SimulateRealArm(scenario);
      std::cout << plan.real->summary << "\n";
    }
    if (!plan.real) plan.trajectory = ScenarioTrajectory(o.scenario);
  }
  return plan;
}

// Once connected: the spiral from the measured pose, and what is about to be streamed.
void CompletePlan(const LinkOptions& o, const link::LinkSnapshot& snap, LinkPlan* plan) {
  if (o.trajectory == "spiral") {
    const double d = o.duration > 0.0 ? o.duration : 10.0;
    plan->trajectory =
        std::make_unique<link::JointTrajectory>(link::JointTrajectory::Spiral(snap.q_measured, d));
  }
  if (plan->real) {
    std::printf(
        "link: streaming the simulated arm's joints r_shoulder_p .. r_wrist_r (%zu samples, "
        "%.2f s), no D-H mapping\n",
        plan->real->path.q->size(), plan->real->path.duration());
  } else if (plan->trajectory) {
    int j = 0;
    double at = 0.0;
    const double out = plan->trajectory->OutsideRealLimits(&j, &at);
    if (out > 0.0)
      std::printf("link: note: %s\n", link::JointTrajectory::LimitsNote(out, j, at).c_str());
  }
}

// Enables the servos and starts the mode; returns how long a mirror or monitor run lasts (s).
double StartLinkMode(const LinkOptions& o, LinkMode mode, const LinkPlan& plan,
                     LinkSession* session) {
  std::string why;
  if (mode != LinkMode::kMonitor) {
    if (!session->Enable(&why)) {
      session->Disconnect();
      throw RunFailure("link: cannot enable: " + why);
    }
  }
  double run_until = o.duration > 0.0 ? o.duration : 2.0;
  if (mode == LinkMode::kExecute) {
    if (plan.real) {
      session->SetRealTrajectory(plan.real->path.AsFunction());
    } else {
      session->SetTrajectory(plan.trajectory->AsFunction());
    }
    if (!session->StartExecute(&why)) {
      session->Disconnect();
      throw RunFailure("link: cannot start execute: " + why);
    }
  } else if (mode == LinkMode::kMirror) {
    // The trajectory plays the simulated arm at wall-clock time; the link mirrors it.
    run_until = o.duration > 0.0 ? o.duration : plan.trajectory->duration();
  }
  return run_until;
}

// The run: until done (execute), the time is up (mirror, monitor), an alarm or a signal.
// Returns when the approach to q_d(0) ended (s since `start`; -1: it did not).
double RunLinkLoop(LinkMode mode, const LinkPlan& plan, double run_until,
                   std::chrono::steady_clock::time_point start, LinkSession* session,
                   std::vector<link::LinkSample>* samples) {
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  double approach_s = -1.0;
  while (!g_interrupted) {
    const link::LinkSnapshot snap = session->Snapshot();
    if (snap.alarm || snap.state == LinkState::kHungUp) break;
    if (mode == LinkMode::kExecute) {
      if (approach_s < 0.0 && snap.execute_phase != link::ExecutePhase::kApproach)
        approach_s = elapsed();
      if (snap.execute_phase == link::ExecutePhase::kDone) break;
    } else {
      const double t = elapsed();
      if (t > run_until) break;
      if (mode == LinkMode::kMirror) {
        DhJoints q;
        if (plan.trajectory->Sample(t, &q)) session->SetDesired(q);
      }
    }
    session->DrainSamples(samples);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  session->DrainSamples(samples);
  return approach_s;
}

// The link's counters, the round trips and the approach time.
void PrintLinkStats(const link::LinkSnapshot& snap, const std::vector<link::LinkSample>& samples,
                    LinkMode mode, double approach_s) {
  std::vector<double> rtt;
  for (const auto& s : samples)
    if (s.rtt_s >= 0.0) rtt.push_back(s.rtt_s);
  std::printf(
      "link: %llu ticks, %llu valid replies, %llu missed, %llu bad frames, %llu stray bytes "
      "skipped (%llu replies accepted after resynchronising)\n",
      static_cast<unsigned long long>(snap.stats.ticks),
      static_cast<unsigned long long>(snap.stats.replies),
      static_cast<unsigned long long>(snap.stats.misses),
      static_cast<unsigned long long>(snap.stats.bad_frames),
      static_cast<unsigned long long>(snap.stats.stray_bytes),
      static_cast<unsigned long long>(snap.stats.resynced_replies));
  if (!rtt.empty())
    std::printf("round trip: median %.3f ms, p99 %.3f ms, max %.3f ms (%zu replies)\n",
                1e3 * Percentile(rtt, 0.5), 1e3 * Percentile(rtt, 0.99),
                1e3 * *std::max_element(rtt.begin(), rtt.end()), rtt.size());
  if (mode == LinkMode::kExecute && approach_s >= 0.0)
    std::printf("approach to q_d(0): %.2f s\n", approach_s);
}

// The gap between the simulated real arm and the measured one, on the real arm's model.
// A reply reports the pose reached under the previous command, so the gap is taken against
// the simulated joints one tick earlier (the same-tick figure is printed too), over the
// ticks that got a reply.
void PrintRealGap(const RealPlan& real, const std::vector<link::LinkSample>& samples) {
  const link::RealGap g = link::ComputeRealGap(real.model, samples);
  const int n = g.ticks;
  if (n <= 0) return;
  std::printf("gap simulated - measured over %d ticks (rad)  joint:", n);
  for (int j = 0; j < link::kRealJoints; ++j) std::printf("  %12s", link::kRealJointNames[j]);
  std::printf("\n  RMS q_sim(t_k-1) - q_meas(k)              ");
  for (int j = 0; j < link::kRealJoints; ++j) std::printf("  %12.2e", g.rms[j]);
  std::printf("\n  max                                       ");
  for (int j = 0; j < link::kRealJoints; ++j) std::printf("  %12.2e", g.max[j]);
  std::printf(
      "\n  tip gap |p_sim - p_meas| (real arm model): RMS %.3f mm, max %.3f mm (same tick: "
      "RMS %.3f mm)\n",
      1e3 * g.tip_rms_m, 1e3 * g.tip_max_m, 1e3 * g.tip_rms_same_tick_m);
}

// Tracking error of the measured joints against q_d(t) while running (execute) or against
// the mirrored target (mirror). A reply reports the pose reached under the previous command,
// so the error against q_d one tick earlier is printed too.
void PrintTrackingError(const std::vector<link::LinkSample>& samples, const TipPositions& tips,
                        LinkMode mode) {
  double sq[6] = {0}, mx[6] = {0}, sq_lag[6] = {0};
  double sq_tip = 0.0, mx_tip = 0.0;
  int n = 0;
  for (std::size_t k = 1; k < samples.size(); ++k) {
    const auto& s = samples[k];
    const auto& p = samples[k - 1];
    const bool use = mode == LinkMode::kExecute
                         ? (s.execute_time_s >= 0.0 && p.execute_time_s >= 0.0)
                         : (s.sent_motion && p.sent_motion);
    if (!use || !s.measured_valid) continue;
    ++n;
    for (int j = 0; j < 6; ++j) {
      const double e = s.q_desired[j] - s.q_measured[j];
      const double e_lag = p.q_desired[j] - s.q_measured[j];
      sq[j] += e * e;
      sq_lag[j] += e_lag * e_lag;
      mx[j] = std::max(mx[j], std::abs(e));
    }
    const double e_tip = (tips.desired[k] - tips.measured[k]).norm();
    sq_tip += e_tip * e_tip;
    mx_tip = std::max(mx_tip, e_tip);
  }
  if (n <= 0) return;
  std::printf("tracking error over %d ticks (rad)   joint:", n);
  for (int j = 1; j <= 6; ++j) std::printf("  %9d", j);
  std::printf("\n  RMS q_d(t_k) - q_meas(k)           ");
  for (int j = 0; j < 6; ++j) std::printf("  %9.2e", std::sqrt(sq[j] / n));
  std::printf("\n  max |q_d(t_k) - q_meas(k)|         ");
  for (int j = 0; j < 6; ++j) std::printf("  %9.2e", mx[j]);
  std::printf("\n  RMS q_d(t_k-1) - q_meas(k) (lag)   ");
  for (int j = 0; j < 6; ++j) std::printf("  %9.2e", std::sqrt(sq_lag[j] / n));
  std::printf("\n  tip position |p_d - p_meas| (D-H model): RMS %.3f mm, max %.3f mm\n",
              1e3 * std::sqrt(sq_tip / n), 1e3 * mx_tip);
}

// The emulator's audit of every command it received (and its frame log under --out); true
// when there is no emulator or the audit passed.
bool AuditEmulator(const std::string& dir, LinkSession* session) {
  link::BoardEmulator* emu = session->Emulator();
  if (!emu) return true;
  const link::EmulatorAudit a = emu->Audit();
  std::printf(
      "emulator audit: %zu frames, %zu motion commands, %zu outside limits, %zu faster than "
      "the velocity limits, %zu jumps from the measured pose, %zu with servo off; max step "
      "%.3f of the velocity limit\n",
      a.frames, a.motion_commands, a.outside_limits, a.too_fast, a.jumps, a.while_servo_off,
      a.max_speed_ratio);
  if (!a.ok()) std::printf("emulator audit FAILED: %s\n", a.first_violation.c_str());
  if (!dir.empty() && !emu->WriteLogCsv(dir + "/emulator_frames.csv"))
    throw RunFailure("cannot write " + dir + "/emulator_frames.csv");
  return a.ok();
}

// link_samples.csv and link_events.csv under --out.
// Written into the output folder's temporary folder, renamed into place at the end (the
// events last): app/lab/output_dir.h's contract.
void WriteLinkOutputs(const LinkOptions& o, sim::OutputDir* out, const LinkPlan& plan,
                      const TipPositions& tips, const std::vector<link::LinkSample>& samples,
                      const std::vector<link::LinkEvent>& events, bool emulator) {
  if (!out) return;
  const std::string& dir = out->staging();
  if (plan.real) {
    WriteRealSamples(dir + "/link_samples.csv", samples, *plan.real);
  } else {
    WriteSamples(dir + "/link_samples.csv", samples, tips);
  }
  WriteEvents(dir + "/link_events.csv", events);
  out->Commit({"link_samples.csv", "link_events.csv", "emulator_frames.csv"}, "link_events.csv");
  std::cout << "link: wrote " << o.out << "/link_samples.csv, link_events.csv"
            << (emulator ? ", emulator_frames.csv" : "") << "\n";
}

int RunLink(const LinkOptions& o) {
  // --out locked and checked before any work (a second link into it fails at once).
  std::optional<sim::OutputDir> out;
  if (!o.out.empty()) out.emplace(o.out);
  const LinkMode mode = CheckLinkOptions(o);
  LinkPlan plan = BuildLinkPlan(o, mode);
  LinkSession session;
  session.Connect(plan.config);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  link::LinkSnapshot snap = session.Snapshot();
  std::cout << "link: connected to " << snap.device << " (board " << snap.board_version << ", "
            << snap.tables << ", " << o.rate << " Hz)\n";
  CompletePlan(o, snap, &plan);
  session.SetMode(mode);
  const auto start = std::chrono::steady_clock::now();
  const double run_until = StartLinkMode(o, mode, plan, &session);
  std::cout << "link: " << o.mode << (o.faults.empty() ? "" : " with faults " + o.faults) << "\n";
  std::vector<link::LinkSample> samples;
  const double approach_s = RunLinkLoop(mode, plan, run_until, start, &session, &samples);
  snap = session.Snapshot();
  session.Disconnect();
  std::vector<link::LinkEvent> events;
  session.DrainEvents(&events);
  if (g_interrupted) {  // link_events.csv says why the run ended there
    events.push_back({snap.time_s, std::string("interrupted by ") +
                                       (g_signal == SIGTERM ? "SIGTERM" : "SIGINT") +
                                       "; streaming stopped, servo off sent, disconnected"});
  }
  PrintLinkStats(snap, samples, mode, approach_s);
  const TipPositions tips = plan.real ? TipPositions{} : ComputeTips(samples);
  if (plan.real) {
    PrintRealGap(*plan.real, samples);
  } else if (mode != LinkMode::kMonitor) {
    PrintTrackingError(samples, tips, mode);
  }
  const bool audit_ok = AuditEmulator(out ? out->staging() : std::string(), &session);
  WriteLinkOutputs(o, out ? &*out : nullptr, plan, tips, samples, events,
                   session.Emulator() != nullptr);
  for (const auto& e : events) std::printf("  [%8.3f s] %s\n", e.time_s, e.text.c_str());
  if (g_interrupted) {
    std::cerr << "armlab link: interrupted by " << (g_signal == SIGTERM ? "SIGTERM" : "SIGINT")
              << "; servo off sent\n";
    return 1;
  }
  if (snap.alarm || snap.state == LinkState::kHungUp)
    throw RunFailure("link stopped safely: " + snap.alarm_reason);
  if (!audit_ok) throw RunFailure("the emulator's audit found an unsafe command");
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<LinkOptions>();
  auto* sub = root.add_subcommand(
      "link",
      "Drive the Seed Noid R7F arm (or its emulator) over the serial link: execute a desired "
      "joint trajectory, mirror it, or monitor the measured joints");
  sub->add_option("--device", o->device,
                  "serial device of the upper board, or `emu` for the "
                  "in-process emulator")
      ->default_val("emu");
  sub->add_option("--mode", o->mode,
                  "execute: stream q_d(t) after a rate-limited approach to "
                  "q_d(0); mirror: follow the trajectory played at wall "
                  "time; monitor: read only")
      ->check(CLI::IsMember({"execute", "mirror", "monitor"}))
      ->default_val("execute");
  sub->add_option("--scenario", o->scenario,
                  "scenario JSON (assets/scenarios/*.json): q_d(t) is its IK'd reference, as "
                  "in the headless run and the GUI");
  sub->add_option("--trajectory", o->trajectory,
                  "CSV time_s,q1_rad..q6_rad of the paper's D-H joints, or `spiral` (a joint "
                  "spiral around the measured pose, --duration s long, default 10)");
  sub->add_option("--out", o->out,
                  "directory for link_samples.csv, link_events.csv and "
                  "emulator_frames.csv");
  sub->add_option("--faults", o->faults,
                  "emulator faults KIND@START[+DURATION][:PARAM],... (s since connect): "
                  "no_reply, late_reply[:s], bad_checksum, truncated, garbage, estop, "
                  "step_out, temperature[:C], protective_stop, power, hangup");
  sub->add_option("--tables", o->tables,
                  "stroke-table directory (seed_r7_description/csv); "
                  "default: the built-in linear model");
  sub->add_option("--rate", o->rate, "link rate (Hz), 10..100")
      ->check(FiniteIn(10.0, 100.0, false))
      ->capture_default_str();
  sub->add_option("--duration", o->duration,
                  "run time for monitor (default 2 s) and mirror (default: the trajectory's), "
                  "spiral length (default 10 s); 0 < s <= " +
                      std::to_string(static_cast<int>(kMaxLinkDuration)))
      ->check(FiniteIn(0.0, kMaxLinkDuration, true));
  sub->callback([o] {
    try {
      SetExitCode(RunLink(*o));
    } catch (const link::LinkError& e) {
      const std::string what = e.what();
      // Configuration problems (files, fault spec, device) are bad input.
      if (what.rfind("fault spec", 0) == 0 || what.rfind("stroke table", 0) == 0 ||
          what.rfind("trajectory", 0) == 0 || what.rfind("link rate", 0) == 0 ||
          what.rfind("serial port", 0) == 0)
        throw InputError(what);
      throw RunFailure(what);
    }
  });
});

}  // namespace
}  // namespace armlab::app
