// The GUI loop's history of session states (issue 20 item 1): one snapshot every 10 ms of
// simulated time (Session::SaveState without history, session_state.h) in a ring preallocated
// for the last history_s (60 s by default) plus the event window, so that every snapshot of
// the last history_s restores exactly: restoring snapshot i and stepping gives the ticks the
// session took after it, bit for bit, and with changed gains or disturbances it is a branch.
//
// Memory: Configure() allocates all of it (Bytes(): about 16 KB a snapshot for rbf_ndo on the
// paper's 6-DOF arm, 92 MiB for 60 s; docs/headless.md has the measured figures); Push() then
// allocates nothing. Another controller (a switch, a needs-reset gain that changes its state
// size) or a Reset() of the session (a new timeline) empties the ring; after a switch to a
// controller with a larger state, each slot's array grows once as the ring refills.
//
// The open disturbance event's samples are not copied into every snapshot (up to 3 x 1000
// doubles each): each snapshot keeps the samples added since the one before, and Restore()
// joins them back (the first snapshot after a start keeps its open event's samples so far
// whole). A snapshot whose open event began before the oldest one kept (only in the first
// event window of a full ring) does not restore (Restore returns false).
//
// The ring holds one timeline: the run since the session's last Reset(). A Reset() clears the
// metrics, events and log the snapshots refer to, so it empties the ring; the GUI's looping
// trajectory resets at the end of each pass (8 s on the paper's scenario), and its ring then
// reaches back to the start of the pass, 60 s only on a longer trajectory.
//
// For a GUI timeline (the loop thread owns the ring, as it owns the session; a UI reads it
// through the loop): count(), time(i) / tick(i) / sample(i) of snapshot i (0 = oldest: the
// moment's record, for the 3D view and a cursor in the scopes without restoring), and
// Restore(i, session): the session back at snapshot i, the newer snapshots dropped (the
// abandoned continuation is the caller's to keep, e.g. as a ghost trace).
// Not thread-safe; no Bullet in this header.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "app/lab/session_state.h"

namespace armlab::sim {

class Session;

class StateHistory {
 public:
  static constexpr double kPeriod_s = 0.01;  // one snapshot per 10 ms of simulated time

  // Sizes the ring for `session` (its controller's state, its event window, its rate) and
  // allocates all of it; empties it.
  void Configure(Session& session, double history_s = 60.0);
  void Clear();  // no allocation
  // The session's tick is on the 10 ms grid and not yet saved (or of a new timeline).
  bool Due(const Session& session) const;
  // Saves the session as the newest snapshot (the oldest dropped when the ring is full).
  void Push(Session& session);

  size_t count() const { return count_; }
  size_t capacity() const { return slots_.size(); }
  double time(size_t i) const { return Slot(i).state.t; }  // s
  long tick(size_t i) const { return Slot(i).state.tick; }
  const Sample& sample(size_t i) const { return Slot(i).state.sample; }
  // The controller the snapshots are of (Controller::Name()).
  const std::string& controller() const { return controller_; }
  // The snapshot nearest time t (s); count() must be > 0.
  size_t Nearest(double t) const;
  // Snapshot i into `session` (Session::RestoreState), dropping the newer snapshots. False,
  // with the reason, and nothing changed: i out of range, another timeline, or an open
  // event that began before the oldest snapshot.
  bool Restore(size_t i, Session* session, std::string* why = nullptr);
  // Bytes held by the ring (its snapshots, their event samples, the restore scratch).
  size_t Bytes() const;

 private:
  struct Entry {
    SessionState state;
    std::vector<double> samples;  // the open event's samples since the previous snapshot
    size_t samples_from = 0, samples_count = 0;
  };
  const Entry& Slot(size_t i) const { return slots_[(head_ + i) % slots_.size()]; }
  Entry& Slot(size_t i) { return slots_[(head_ + i) % slots_.size()]; }
  bool JoinSamples(size_t i);

  std::vector<Entry> slots_;
  size_t head_ = 0, count_ = 0;
  SessionState scratch_;
  double history_s_ = 60.0;
  uint64_t timeline_ = 0;
  std::string controller_;
  size_t controller_size_ = 0;
  long ticks_per_snapshot_ = 10, last_tick_ = -1;
  size_t window_ = 1;  // the event window in ticks
  // The open event's samples at the first snapshot after a start (Clear), when it had one.
  std::vector<double> base_;
  size_t base_events_ = 0, base_count_ = 0;
};

}  // namespace armlab::sim
