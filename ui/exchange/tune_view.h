// What the Controller tab's Tune section exchanges with the app's tuning worker
// (app/loops/tune_worker.h), like LinkCommand / LinkView with the link's loop: the panel posts a
// TuneCommand and reads a TuneView; the worker owns the thread and runs the optimiser
// (app/lab/tune.h) on its own copy of the scenario, never on the live session. Plain data.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace armlab::ui {

enum class TuneCommandType : std::uint8_t { kStart, kCancel };

struct TuneCommand {
  TuneCommandType type = TuneCommandType::kStart;
  std::string scenario;    // the live session's scenario file
  std::string controller;  // the live controller
  // Every gain as the live controller runs it (by name): the tuning runs start from these.
  std::vector<std::pair<std::string, double>> gains;
  std::vector<std::string> tune;  // the gains to tune, by name
  int budget = 30;                // optimiser evaluations after the starting gains'
  double duration_s = 0.0;        // of each tuning run (0: the scenario's)
  std::string out;                // the gain-set file to write (gains*.json in the config dir)
};

struct TuneView {
  bool running = false;
  std::uint64_t run = 0;  // counts the runs started
  bool done = false;      // the latest run ended and wrote `gains_file`
  std::string controller;
  std::vector<std::string> names;  // the gains tuned
  int evaluations = 0, budget = 0;
  double objective = NAN;          // of the latest evaluation
  double best_objective = NAN;     // J = mse_x + mse_y + mse_z (m^2), best so far
  double default_objective = NAN;  // of the starting gains (eval 0)
  std::vector<double> best_gains;  // one per name
  double elapsed_s = 0.0;
  std::string message;     // "evaluating the starting gains", "done: budget reached", an error
  std::string gains_file;  // written when done (also when cancelled after eval 0)
};

// Implemented by the app's tuning worker; the panel holds a pointer (null: no tuning here).
class TuneChannel {
 public:
  virtual ~TuneChannel() = default;
  virtual void Post(const TuneCommand& command) = 0;  // never blocks on a run
  virtual void CopyView(TuneView* out) = 0;
};

}  // namespace armlab::ui
