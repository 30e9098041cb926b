// The GUI's background gain tuning (issue 13): one thread, beside the simulation and link
// loops, that runs the optimiser of app/lab/tune.h in process on a copy of the live
// scenario (its file, the live controller and gains), never touching the live session. The
// Tune section (ui/panel_controller.cpp) posts a TuneCommand and copies the TuneView, which
// the worker publishes under a mutex after every evaluation; Cancel sets an atomic flag that
// the optimiser and the run under way check. The thread runs at a lower priority (nice 10) so
// that the render and simulation loops keep their pace. When a run ends (its budget, converged
// or cancelled after the starting gains) the best gains go to the command's gain-set file.
#pragma once

#include "app/loops/command_thread.h"
#include "ui/exchange/tune_view.h"

namespace armlab::gui {

class TuneWorker final : public ui::TuneChannel {
 public:
  TuneWorker();
  ~TuneWorker() override;  // Stop()
  TuneWorker(const TuneWorker&) = delete;
  TuneWorker& operator=(const TuneWorker&) = delete;

  void Start();
  void Stop();  // cancels a run and joins

  // ui::TuneChannel (any thread). A Start while a run is under way is refused (the view says so).
  void Post(const ui::TuneCommand& command) override;
  void CopyView(ui::TuneView* out) override;

 private:
  void Tune(const ui::TuneCommand& c);  // on the worker thread
  template <typename F>
  void Update(F f) {
    std::lock_guard<std::mutex> lock(thread_.mutex());
    f(view_);
  }

  ui::TuneView view_;  // guarded by thread_.mutex()
  CommandThread<ui::TuneCommand> thread_;
};

}  // namespace armlab::gui
