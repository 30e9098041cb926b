// The GUI's background frequency-response measurement (issue 20 item 3): one thread, beside the
// simulation loop and the tuning worker (tune_worker.h, the same shape), that runs
// sim::MeasureFrequencyResponse (app/lab/freqresp.h) in process on a copy of the live scenario
// (its file, the live controller and every gain by name), never touching the live session. The
// Controller tab's Frequency section posts a FreqCommand and copies the FreqView, which the
// worker publishes under a mutex after every period of the excitation; Cancel sets an atomic
// flag that the measurement checks at every tick (FreqRespSpec::stop). The Lessons menu's
// bandwidth lesson runs here too: the lab's two measurements (app/lab/lessons.h
// BandwidthLessonSpec, observer on and off) and their crossovers. Nice 10, as the tuner.
#pragma once

#include "app/loops/command_thread.h"
#include "ui/exchange/freq_view.h"

namespace armlab::gui {

class FreqWorker final : public ui::FreqChannel {
 public:
  FreqWorker();            // the view names the bandwidth lesson (title, caption, scenario)
  ~FreqWorker() override;  // Stop()
  FreqWorker(const FreqWorker&) = delete;
  FreqWorker& operator=(const FreqWorker&) = delete;

  void Start();
  void Stop();  // cancels a measurement and joins

  // ui::FreqChannel (any thread). A start while one runs is refused (the view says so).
  void Post(const ui::FreqCommand& command) override;
  void CopyView(ui::FreqView* out) override;

 private:
  void Run(const ui::FreqCommand& c);      // on the worker thread
  void Measure(const ui::FreqCommand& c);  // on the worker thread
  void Lesson(const ui::FreqCommand& c);   // on the worker thread
  void AddCurve(ui::FreqCurve curve);      // under the lock: keeps the last kMaxCurves, compares
  template <typename F>
  void Update(F f) {
    std::lock_guard<std::mutex> lock(thread_.mutex());
    f(view_);
  }

  ui::FreqView view_;  // guarded by thread_.mutex()
  CommandThread<ui::FreqCommand> thread_;
};

}  // namespace armlab::gui
