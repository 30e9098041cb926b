// The GUI's robot-link loop, beside the simulation loop (sim_loop.h): one thread that owns the
// LinkSession (and through it the serial port, or the in-process emulator, and the link
// thread). The panel (ui/link_panel.h) never blocks on the device:
//   - commands: posted to a queue, carried out here one at a time (Connect, Enable, ... wait
//     on the link for up to seconds; the view says "busy" meanwhile);
//   - mirror: every loop period (10 ms) the simulated arm's joints, read from the mirror
//     source, are written to the link through its RobotInterface while enabled in Mirror;
//   - view: the link's snapshot, samples and events, published under a mutex for CopyView().
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>

#include "app/loops/sim_loop.h"
#include "engine/link/link_session.h"
#include "engine/link/real_arm.h"
#include "ui/exchange/link_view.h"

namespace armlab::gui {

class LinkLoop final : public ui::LinkChannel {
 public:
  // Where Mirror takes the desired joints from (the simulation loop's snapshot); called from
  // the loop thread; false when there are none.
  using MirrorSource = std::function<bool(ui::LinkJoints* q)>;
  // Where Execute takes the simulated real arm's joints from (SimLoop::LastCompletedRun);
  // called from the loop thread; null: none.
  using RunSource = std::function<std::shared_ptr<const CompletedRun>()>;
  explicit LinkLoop(MirrorSource mirror, RunSource runs = nullptr);
  ~LinkLoop() override;  // Stop()
  LinkLoop(const LinkLoop&) = delete;
  LinkLoop& operator=(const LinkLoop&) = delete;

  void Start();
  void Stop();  // disconnects (servo off, best effort) and joins

  // ui::LinkChannel (any thread).
  void Post(const ui::LinkCommand& command) override;
  void CopyView(ui::LinkView* out) override;

 private:
  void Run();
  std::string Handle(const ui::LinkCommand& c);  // "" or the error
  std::string Execute(const ui::LinkCommand& c);
  void Mirror();
  void PublishView();

  MirrorSource mirror_;
  RunSource runs_;
  link::LinkSession session_;
  RobotInterface& robot_ = session_;  // the seam Mirror writes through
  std::thread thread_;
  std::atomic<bool> quit_{false};

  std::mutex mu_;  // guards queue_ and view_
  std::condition_variable wake_;
  std::deque<ui::LinkCommand> queue_;
  ui::LinkView view_;

  // Loop thread only.
  std::vector<link::LinkSample> drained_;
  std::vector<link::LinkEvent> events_;
  std::string message_;
  std::string execute_source_;  // what the last Execute streams
  std::string execute_note_;    // LinkView::execute_note
  // The real-arm execute: its model's gap accumulator (null: the last execute was D-H).
  std::unique_ptr<link::RealGapAccumulator> gap_;
};

}  // namespace armlab::gui
