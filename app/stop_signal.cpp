#include "app/stop_signal.h"

#include <csignal>

namespace armlab::app {
namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
extern "C" void OnStopSignal(int sig) {
  int none = 0;
  g_signal.compare_exchange_strong(none, sig);
  g_stop = true;
}
}  // namespace

void CatchStopSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sa.sa_flags = SA_RESETHAND;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

const std::atomic<bool>* StopFlag() { return &g_stop; }
bool StopRequested() { return g_stop.load(); }
std::string StopSignalName() {
  const int s = g_signal.load();
  return s == SIGTERM ? "SIGTERM" : s == SIGINT ? "SIGINT" : "";
}

}  // namespace armlab::app
