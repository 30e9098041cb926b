// Full-state snapshots of a Session (app/lab/session_state.h) and the GUI loop's ring of them
// (app/lab/state_history.h): restoring a state and stepping gives the ticks the saved session
// took, bit for bit, for every controller; saving and restoring allocate nothing; the state
// file is refused when damaged or for another run.
#include "app/lab/session_state.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <new>
#include <string>
#include <vector>

#include "app/lab/session.h"
#include "app/lab/state_history.h"
#include "control/controller.h"
#include "engine/model/input_file.h"
#include "tests/common/new_counter.h"  // counts operator new in this program

using armlab::test::AllocationsDuring;

namespace {

using armlab::sim::Scenario;
using armlab::sim::Session;
using armlab::sim::SessionState;
using armlab::sim::StateHistory;
using armlab::sim::StateIdentity;

Scenario Load(const std::string& file, std::vector<std::string> sets) {
  return armlab::sim::LoadScenario(std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/" + file,
                                   sets);
}

// The paper's scenario, short, with the noise generator on (its state is part of the state).
Scenario Noisy(const std::string& controller, double duration_s = 2.6) {
  return Load("paper_spiral.json",
              {"duration_s=" + std::to_string(duration_s), "controller.name=\"" + controller + "\"",
               "disturbances.q_noise_rad=1e-6", "disturbances.torque_noise_Nm=0.01"});
}

void StepTo(Session& s, long tick) {
  while (s.tick() < tick) ASSERT_TRUE(s.Step()) << s.message();
}

// The log's rows from `first` on, as bytes.
std::string Rows(const Session& s, size_t first) {
  const auto& log = s.log();
  std::string out;
  for (size_t i = first; i < log.rows(); ++i) {
    out.append(reinterpret_cast<const char*>(log.Row(i)),
               static_cast<size_t>(log.columns()) * sizeof(double));
  }
  return out;
}

// The figures of every event, as bytes (NaN settling times compare by their bits too).
std::string EventBytes(const Session& s) {
  std::string out;
  for (const auto& e : s.events()) {
    for (double v : {e.t_s, e.peak_deviation_m, e.time_to_peak_s, e.settling_time_s, e.iae_m_s,
                     e.itae_m_s2, e.peak_torque_Nm, e.torque_rms_Nm, e.observed_s}) {
      out.append(reinterpret_cast<const char*>(&v), sizeof v);
    }
  }
  return out;
}

TEST(SessionState, RestoreAndStepIsBitIdenticalForEveryController) {
  for (const std::string& name : armlab::control::ControllerNames()) {
    Session s(Noisy(name));
    // Saved inside the force step's event (2 s): its samples are part of the state.
    StepTo(s, 2050);
    SessionState state;
    s.SaveState(&state, /*with_history=*/true);
    const size_t rows_at_save = s.log().rows();
    StepTo(s, 2600);
    const std::string first = Rows(s, rows_at_save);
    const std::string events = EventBytes(s);
    const auto metrics = s.metrics().Named();
    ASSERT_EQ(first.size(), 550u * static_cast<size_t>(s.log().columns()) * sizeof(double));

    std::string why;
    ASSERT_TRUE(s.RestoreState(state, &why)) << name << ": " << why;
    EXPECT_EQ(s.tick(), 2050);
    EXPECT_EQ(s.log().rows(), rows_at_save) << name << ": the log is cut back to the state";
    StepTo(s, 2600);
    EXPECT_TRUE(Rows(s, rows_at_save) == first) << name << ": the rows after the state differ";
    EXPECT_TRUE(EventBytes(s) == events) << name;
    EXPECT_EQ(s.metrics().Named(), metrics) << name;
    ASSERT_GE(s.events().size(), 1u) << name;
    EXPECT_NEAR(s.events()[0].t_s, 2.0, 1e-9) << name;
  }
}

TEST(SessionState, AStateFileContinuesTheRunInAFreshSession) {
  Session a(Noisy("rbf_ndo"));
  StepTo(a, 1500);
  SessionState state;
  a.SaveState(&state, true);
  const std::string bytes = armlab::sim::StateFileBytes(armlab::sim::IdentityOf(a, state), state);
  const size_t at = a.log().rows();
  StepTo(a, 2600);
  const std::string rows = Rows(a, at);

  Session b(Noisy("rbf_ndo"));
  StateIdentity id;
  SessionState loaded;
  armlab::sim::ParseStateFile(bytes, "s.bin", &id, &loaded);
  EXPECT_EQ(id.tick, 1500);
  EXPECT_EQ(id.controller, "rbf_ndo");
  armlab::sim::CheckStateIdentity("s.bin", id, b);
  std::string why;
  ASSERT_TRUE(b.RestoreState(loaded, &why)) << why;
  EXPECT_EQ(b.log().rows(), 0u) << "another session's state starts the log at the next tick";
  StepTo(b, 2600);
  EXPECT_TRUE(Rows(b, 0) == rows);
  EXPECT_TRUE(EventBytes(b) == EventBytes(a));
  EXPECT_EQ(b.metrics().Named(), a.metrics().Named());
  EXPECT_EQ(b.learning().windows.size(), a.learning().windows.size());
  EXPECT_EQ(b.learning().t, a.learning().t);
}

TEST(SessionState, BranchWithNewGainsStartsFromTheSameMoment) {
  Session s(Noisy("rbf_ndo"));
  StepTo(s, 1900);
  SessionState state;
  s.SaveState(&state, true);
  const Eigen::VectorXd q = s.last().q;
  StepTo(s, 2300);
  const double peak = s.events().at(0).peak_deviation_m;
  ASSERT_TRUE(s.RestoreState(state));
  s.SetParam("kv", 50.0);  // a much softer loop from the same state
  EXPECT_EQ(s.last().q, q);
  StepTo(s, 2300);
  EXPECT_GT(s.events().at(0).peak_deviation_m, 1.5 * peak)
      << "a softer kv deviates further on the same force step";
}

TEST(SessionState, SaveAndRestoreWithoutHistoryAllocateNothing) {
  Session s(Noisy("rbf_ndo"));
  SessionState state;
  StepTo(s, 100);
  s.SaveState(&state, false);  // sizes it
  StepTo(s, 2100);             // into the force step's event
  EXPECT_EQ(AllocationsDuring([&] { s.SaveState(&state, false); }), 0);
  EXPECT_EQ(state.events.events, 1u);
  EXPECT_EQ(state.events.samples, 100u);
  StepTo(s, 2200);
  SessionState with_samples = state;  // the ring joins the open event's samples back
  with_samples.event_samples.resize(3 * state.events.samples);
  s.event_tracker().CopySamples(0, state.events.samples, with_samples.event_samples.data());
  bool ok = false;
  EXPECT_EQ(AllocationsDuring([&] { ok = s.RestoreState(with_samples); }), 0);
  EXPECT_TRUE(ok);
  EXPECT_EQ(s.tick(), 2100);
}

TEST(SessionState, RestoreRefusesAnotherControllerOrTimeline) {
  Session s(Noisy("rbf_ndo", 0.5));
  StepTo(s, 100);
  SessionState state;
  s.SaveState(&state, false);
  s.SetController("smc_ndo");
  std::string why;
  EXPECT_FALSE(s.RestoreState(state, &why));
  EXPECT_NE(why.find("controller rbf_ndo"), std::string::npos) << why;
  s.SetController("rbf_ndo");
  s.Reset();  // a new timeline: a snapshot without history does not fit it
  StepTo(s, 200);
  EXPECT_FALSE(s.RestoreState(state, &why));
  EXPECT_NE(why.find("timeline"), std::string::npos) << why;
  EXPECT_EQ(s.tick(), 200);
}

// --------------------------------------------------------------------------------- the ring

TEST(StateHistory, EverySnapshotRestoresTheTicksThatFollowedIt) {
  Session s(Noisy("rbf_ndo", 3.0));
  StateHistory ring;
  ring.Configure(s, 1.0);  // 1 s of history (+ the 1 s event window)
  EXPECT_EQ(ring.capacity(), 100u + 100u + 1u);
  std::vector<std::string> rows_after;  // log rows 2400.. of the first pass
  while (s.tick() < 3000) {
    ASSERT_TRUE(s.Step());
    if (ring.Due(s)) ring.Push(s);
  }
  EXPECT_EQ(ring.count(), ring.capacity()) << "a full ring keeps its newest snapshots";
  EXPECT_NEAR(ring.time(ring.count() - 1), 3.0, 1e-9);
  EXPECT_NEAR(ring.time(0), 3.0 - 0.01 * static_cast<double>(ring.capacity() - 1), 1e-9);
  // The log keeps the last 3000 rows: row i is tick i.
  const std::string tail = Rows(s, 2100);
  // Snapshot at 2.1 s: inside the force step's event (open since 2 s): its samples are joined
  // from the pieces of the snapshots before it.
  size_t i = 0;
  while (ring.tick(i) != 2100) ++i;
  EXPECT_NEAR(ring.sample(i).t, 2.099, 1e-12);
  std::string why;
  ASSERT_TRUE(ring.Restore(i, &s, &why)) << why;
  EXPECT_EQ(ring.count(), i + 1) << "the newer snapshots are dropped";
  EXPECT_EQ(s.tick(), 2100);
  while (s.tick() < 3000) {
    ASSERT_TRUE(s.Step());
    if (ring.Due(s)) ring.Push(s);
  }
  EXPECT_TRUE(Rows(s, 2100) == tail);
  // The oldest snapshot (1 s, before the event) restores too.
  ASSERT_TRUE(ring.Restore(0, &s, &why)) << why;
  EXPECT_NEAR(s.time(), ring.time(0), 1e-12);
}

TEST(StateHistory, PushAllocatesNothing) {
  Session s(Noisy("rbf_ndo", 2.5));
  StateHistory ring;
  ring.Configure(s, 0.5);
  StepTo(s, 10);
  ring.Push(s);
  auto step_and_push = [&](int ticks) {
    return AllocationsDuring([&] {
      for (int k = 0; k < ticks; ++k) {
        s.Step();
        if (ring.Due(s)) ring.Push(s);
      }
    });
  };
  EXPECT_EQ(step_and_push(2400), 0);
  EXPECT_EQ(ring.count(), ring.capacity());
  // Another controller (a smaller state): the ring starts again, still without allocating.
  s.SetController("smc_ndo");
  EXPECT_EQ(step_and_push(20), 0);
  EXPECT_EQ(ring.count(), 2u);
  std::string why;
  EXPECT_TRUE(ring.Restore(0, &s, &why)) << why;
}

// The memory of 60 s of history (printed for docs/headless.md), bounded.
TEST(StateHistory, SixtySecondsOfSnapshotsHaveABoundedSize) {
  for (const char* file : {"paper_spiral.json", "real_arm_spiral.json"}) {
    Session s(Load(file, {"duration_s=0.1"}));
    StateHistory ring;
    const auto first = std::chrono::steady_clock::now();
    ring.Configure(s, 60.0);
    std::cout << "  configured (allocated) in "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - first).count()
              << " s\n";
    EXPECT_GE(ring.capacity(), 6000u);
    const double mb = static_cast<double>(ring.Bytes()) / (1 << 20);
    std::cout << file << " (" << s.dof() << " joints, " << s.controller_name()
              << "): " << ring.capacity() << " snapshots, " << ring.Bytes() << " bytes (" << mb
              << " MiB), "
              << static_cast<double>(ring.Bytes()) / static_cast<double>(ring.capacity())
              << " bytes each\n";
    EXPECT_LT(mb, 160.0);
    EXPECT_GT(mb, 10.0);
    // A session of the same layout (the GUI's next load of this arm): the slots are kept.
    Session again(Load(file, {"duration_s=0.2"}));
    const auto t0 = std::chrono::steady_clock::now();
    const long allocations = AllocationsDuring([&] { ring.Configure(again, 60.0); });
    std::cout << "  configured again for the same layout in "
              << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
              << " s\n";
    EXPECT_LT(allocations, 100) << "the slots are reused";
    EXPECT_EQ(ring.count(), 0u);
  }
}

// ---------------------------------------------------------------------------- the state file

std::string FileBytes(Session& s) {
  SessionState state;
  s.SaveState(&state, true);
  return armlab::sim::StateFileBytes(armlab::sim::IdentityOf(s, state), state);
}

std::string ParseError(const std::string& bytes) {
  StateIdentity id;
  SessionState state;
  try {
    armlab::sim::ParseStateFile(bytes, "damaged.bin", &id, &state);
  } catch (const armlab::sim::ScenarioError& e) {
    return e.what();
  }
  return "";
}

TEST(StateFile, RefusesAFlippedByteATruncationAndANaN) {
  Session s(Noisy("rbf_ndo", 0.5));
  StepTo(s, 300);
  const std::string bytes = FileBytes(s);
  EXPECT_EQ(ParseError(bytes), "");
  for (size_t at : {size_t{3}, size_t{40}, bytes.size() / 2, bytes.size() - 2}) {
    std::string flipped = bytes;
    flipped[at] = static_cast<char>(flipped[at] ^ 0x20);
    const std::string e = ParseError(flipped);
    EXPECT_EQ(e.rfind("damaged.bin: ", 0), 0u) << at << ": " << e;
  }
  EXPECT_NE(ParseError(bytes.substr(0, bytes.size() / 3)).find("damaged or truncated"),
            std::string::npos);
  // A NaN with a valid checksum (the writer's bug, not the disk's): refused by the value check.
  std::string nan = bytes.substr(0, bytes.size() - 4);
  const double q = s.last().q[0];
  const size_t pos = nan.find(std::string(reinterpret_cast<const char*>(&q), sizeof q));
  ASSERT_NE(pos, std::string::npos);
  const double bad = std::nan("");
  std::memcpy(&nan[pos], &bad, sizeof bad);
  const uint32_t crc = armlab::Crc32(nan.data(), nan.size());
  nan.append(reinterpret_cast<const char*>(&crc), sizeof crc);
  EXPECT_NE(ParseError(nan).find("damaged.bin: the state file holds a NaN"), std::string::npos)
      << ParseError(nan);
}

TEST(StateFile, IsRefusedForAnotherScenarioOrController) {
  Session s(Noisy("rbf_ndo", 0.5));
  StepTo(s, 100);
  const std::string bytes = FileBytes(s);
  StateIdentity id;
  SessionState state;
  armlab::sim::ParseStateFile(bytes, "s.bin", &id, &state);
  auto refusal = [&](const Scenario& other) {
    try {
      armlab::sim::CheckStateIdentity("s.bin", id, other);
    } catch (const armlab::sim::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(refusal(Noisy("rbf_ndo", 0.5)), "");
  EXPECT_EQ(
      refusal(Load("paper_spiral.json", {"duration_s=0.5", "disturbances.seed=9", "gains.kv=50"})),
      "")
      << "gains and disturbance settings are not the identity (a branch changes them)";
  const std::string controller = refusal(Noisy("ctc", 0.5));
  EXPECT_NE(controller.find("s.bin: the state file is for another run: controller rbf_ndo"),
            std::string::npos)
      << controller;
  const std::string scenario = refusal(Load("pick_and_place.json", {}));
  EXPECT_NE(scenario.find("scenario 'paper_spiral'"), std::string::npos) << scenario;
  EXPECT_NE(scenario.find("trajectory"), std::string::npos) << scenario;
  const std::string rate =
      refusal(Load("paper_spiral.json", {"duration_s=0.5", "rates.control_hz=500"}));
  EXPECT_NE(rate.find("control_hz"), std::string::npos) << rate;
}

}  // namespace
