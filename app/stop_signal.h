// SIGINT / SIGTERM for the commands that write outputs (run, compare, lesson, ik, sim): the
// first one sets a flag that every phase checks (loading, the reference's IK, stepping,
// writing), so that the command stops within a tick or an IK sample and writes what exists,
// marked interrupted (exit 1); a second one kills (SA_RESETHAND). Install it before any work.
#pragma once

#include <atomic>
#include <string>

namespace armlab::app {

void CatchStopSignals();
// The flag the handler sets (pass it to Session::RunToEnd, SessionOptions::stop, ...).
const std::atomic<bool>* StopFlag();
bool StopRequested();
// "SIGINT" or "SIGTERM" (the first signal received; "" when none).
std::string StopSignalName();

}  // namespace armlab::app
