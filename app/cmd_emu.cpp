// `armlab emu`: the upper controller board of the Seed Noid R7F on a pseudo-terminal, for
// `armlab link --device PATH`, the GUI or any other client. Prints the pty path, serves until
// Ctrl-C (or a hangup fault), then prints the audit of every frame received.
#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <thread>

#include "app/command.h"
#include "engine/link/emulator.h"
#include "engine/link/link_error.h"

namespace armlab::app {
namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnEmuSignal(int) { g_stop = true; }

struct EmuOptions {
  std::string faults;
  std::string tables;
  std::string log;
  double duration = -1.0;
};

int RunEmu(const EmuOptions& o) {
  // --log before serving: a path that cannot be written fails now (exit 2), not at exit
  // after the whole session. /dev/full opens and fails at the write (exit 1, at exit).
  if (!o.log.empty()) {
    const int fd = ::open(o.log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw InputError("--log " + o.log + ": cannot write the frame log (" + std::strerror(errno) +
                       ")");
    }
    ::close(fd);
  }
  link::EmulatorConfig config;
  config.faults = o.faults;
  config.tables_dir = o.tables;
  std::unique_ptr<link::BoardEmulator> emu;
  try {
    emu = std::make_unique<link::BoardEmulator>(config);
    emu->Start();
  } catch (const link::LinkError& e) {
    throw InputError(e.what());
  }
  std::signal(SIGINT, OnEmuSignal);
  std::signal(SIGTERM, OnEmuSignal);
  std::cout << emu->device() << std::endl;  // first line: the pty path, for scripts
  std::cerr << "armlab emu: upper board emulated on " << emu->device() << " ("
            << emu->stroke_model().description() << (o.faults.empty() ? "" : ", faults ")
            << o.faults << "); Ctrl-C to stop\n";
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop && !emu->hung_up()) {
    if (o.duration > 0.0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
            o.duration)
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (emu->hung_up()) std::cerr << "armlab emu: the port hung up (hangup fault)\n";
  emu->Stop();
  const link::EmulatorAudit a = emu->Audit();
  std::fprintf(stderr,
               "armlab emu: %zu frames (the log keeps the last %zu), %zu motion commands; %zu "
               "outside limits, %zu too fast, %zu jumps, %zu with servo off%s%s\n",
               a.frames, config.log_capacity, a.motion_commands, a.outside_limits, a.too_fast,
               a.jumps, a.while_servo_off, a.ok() ? "" : "; first: ", a.first_violation.c_str());
  errno = 0;
  if (!o.log.empty() && !emu->WriteLogCsv(o.log)) {
    throw RunFailure(o.log + ": cannot write the frame log" +
                     (errno ? std::string(" (") + std::strerror(errno) + ")" : std::string()));
  }
  return a.ok() ? 0 : 1;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<EmuOptions>();
  auto* sub = root.add_subcommand(
      "emu", "Emulate the robot's upper controller board on a pseudo-terminal (prints its path)");
  sub->add_option("--faults", o->faults,
                  "faults KIND@START[+DURATION][:PARAM],... (s since the first frame): "
                  "no_reply, late_reply[:s], bad_checksum, truncated, garbage, estop, "
                  "step_out, temperature[:C], protective_stop, power, hangup");
  sub->add_option("--tables", o->tables, "stroke-table directory; default: built-in linear");
  sub->add_option("--log", o->log,
                  "write the frames received to this CSV at exit (the last 65536; the audit "
                  "counts every frame)");
  sub->add_option("--duration", o->duration,
                  "stop after this many seconds, 0 < s <= 86400 (default: at Ctrl-C)")
      ->check(FiniteIn(0.0, 86400.0, true));
  sub->callback([o] { SetExitCode(RunEmu(*o)); });
});

}  // namespace
}  // namespace armlab::app
