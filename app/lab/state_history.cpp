// The GUI loop's snapshot ring (state_history.h).
#include "app/lab/state_history.h"

#include <algorithm>
#include <cmath>

#include "app/lab/session.h"

namespace armlab::sim {

void StateHistory::Configure(Session& session, double history_s) {
  history_s_ = history_s;
  const double dt = session.reference().dt;
  ticks_per_snapshot_ = std::max(1L, std::lround(kPeriod_s / dt));
  const double period = static_cast<double>(ticks_per_snapshot_) * dt;
  window_ = static_cast<size_t>(
      std::max(1LL, std::llround(session.event_tracker().settings().window_s / dt)));
  const size_t slots = static_cast<size_t>(std::ceil(history_s / period)) +
                       static_cast<size_t>(std::ceil(static_cast<double>(window_) * dt / period)) +
                       1;
  Entry proto;
  session.SaveState(&proto.state, false);
  proto.samples.assign(3 * static_cast<size_t>(ticks_per_snapshot_), 0.0);
  // The same layout as the ring has (another scenario of the arm and controller, a lesson's
  // next arm): the slots are kept, saving into them allocates nothing.
  const bool same = slots_.size() == slots && !slots_.empty() && [&] {
    const SessionState& a = slots_[0].state;
    const SessionState& b = proto.state;
    return a.dof == b.dof && a.plant.size() == b.plant.size() &&
           a.controller_state.size() == b.controller_state.size() &&
           a.events.history.size() == b.events.history.size() &&
           a.inject_tau.size() == b.inject_tau.size() &&
           a.metrics.message.capacity() >= b.metrics.message.size() &&
           slots_[0].samples.size() == proto.samples.size();
  }();
  if (!same) {
    slots_.clear();
    slots_.shrink_to_fit();
    slots_.assign(slots, proto);
  }
  scratch_ = proto.state;
  scratch_.event_samples.reserve(3 * window_);
  base_.assign(3 * window_, 0.0);
  controller_ = session.controller_name();
  controller_size_ = proto.state.controller_state.size();
  timeline_ = session.timeline();
  Clear();
}

void StateHistory::Clear() {
  head_ = count_ = 0;
  last_tick_ = -1;
  base_events_ = 0;
  base_count_ = 0;
}

bool StateHistory::Due(const Session& session) const {
  return session.tick() % ticks_per_snapshot_ == 0 &&
         (session.tick() != last_tick_ || session.timeline() != timeline_);
}

void StateHistory::Push(Session& session) {
  // Another arm (a lesson's session, parked and back): the slots take its sizes (allocates).
  if (slots_.empty() || slots_[0].state.dof != session.dof()) Configure(session, history_s_);
  // Another controller (or state size): its snapshots would not restore into it. The slots'
  // arrays are resized in place: no allocation unless the new state is larger than any before.
  const size_t size = session.controller().StateSize();
  if (session.timeline() != timeline_ || session.controller_name() != controller_ ||
      size != controller_size_) {
    Clear();
    timeline_ = session.timeline();
    controller_ = session.controller_name();
    controller_size_ = size;
  }
  const size_t cap = slots_.size();
  Entry* prev = count_ > 0 ? &Slot(count_ - 1) : nullptr;
  const size_t prev_samples = prev ? prev->state.events.samples : 0;
  const size_t prev_events = prev ? prev->state.events.events : 0;
  const bool prev_open = prev && prev->state.events.open;
  Entry* e;
  if (count_ < cap) {
    e = &Slot(count_++);
  } else {
    e = &slots_[head_];
    head_ = (head_ + 1) % cap;
  }
  session.SaveState(&e->state, false);
  // The open event's samples added since the previous snapshot (all of them when it is new).
  const EventTracker::Checkpoint& c = e->state.events;
  size_t from = 0;
  if (prev_open && c.open && prev_events == c.events && prev_samples <= c.samples) {
    from = prev_samples;
  }
  size_t n = c.open ? c.samples - from : 0;
  const size_t room = e->samples.size() / 3;
  if (n > room) {  // (only after a gap: the first snapshot of a ring)
    from = c.samples - room;
    n = room;
  }
  session.event_tracker().CopySamples(from, n, e->samples.data());
  e->samples_from = from;
  e->samples_count = n;
  if (!prev && c.open && c.samples <= base_.size() / 3) {
    // The first snapshot after a start (a load, a Reset, another controller) inside an open
    // event: its samples so far, for the snapshots that follow.
    session.event_tracker().CopySamples(0, c.samples, base_.data());
    base_events_ = c.events;
    base_count_ = c.samples;
  }
  last_tick_ = session.tick();
}

// scratch_ (a copy of snapshot i) gets its open event's samples from the pieces of i and the
// snapshots before it.
bool StateHistory::JoinSamples(size_t i) {
  const EventTracker::Checkpoint& c = scratch_.events;
  scratch_.event_samples.resize(3 * c.samples);
  if (c.samples == 0) return true;
  size_t end = c.samples;  // samples [end, c.samples) are joined
  for (size_t j = i + 1; j-- > 0;) {
    const Entry& e = Slot(j);
    const EventTracker::Checkpoint& cj = e.state.events;
    if (!cj.open || cj.events != c.events || e.samples_from + e.samples_count != end) break;
    std::copy(e.samples.begin(), e.samples.begin() + static_cast<long>(3 * e.samples_count),
              scratch_.event_samples.begin() + static_cast<long>(3 * e.samples_from));
    end = e.samples_from;
    if (end == 0) return true;
  }
  if (base_events_ == c.events && c.events > 0 && base_count_ >= end) {
    std::copy(base_.begin(), base_.begin() + static_cast<long>(3 * end),
              scratch_.event_samples.begin());
    return true;
  }
  return false;
}

bool StateHistory::Restore(size_t i, Session* session, std::string* why) {
  auto fail = [&](const char* text) {
    if (why) *why = text;
    return false;
  };
  if (i >= count_) return fail("no such snapshot");
  const Entry& e = Slot(i);
  if (e.state.timeline != session->timeline()) return fail("a snapshot of another timeline");
  scratch_ = e.state;  // no allocation: scratch_ has the slots' sizes (event samples reserved)
  if (!JoinSamples(i)) return fail("its open event began before the oldest snapshot kept");
  if (!session->RestoreState(scratch_, why)) return false;
  count_ = i + 1;
  last_tick_ = e.state.tick;
  return true;
}

size_t StateHistory::Nearest(double t) const {
  size_t lo = 0, hi = count_;  // the first snapshot at t or later
  while (lo < hi) {
    const size_t mid = lo + (hi - lo) / 2;
    if (time(mid) < t) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  if (lo >= count_) return count_ - 1;
  return lo > 0 && t - time(lo - 1) < time(lo) - t ? lo - 1 : lo;
}

size_t StateHistory::Bytes() const {
  size_t b = sizeof *this + scratch_.Bytes() + base_.capacity() * sizeof(double);
  for (const Entry& e : slots_) {
    b += e.state.Bytes() + e.samples.capacity() * sizeof(double) + sizeof e - sizeof e.state;
  }
  return b;
}

}  // namespace armlab::sim
