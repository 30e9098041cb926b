// What the study tests through the command line share (study_cli_test.cpp,
// study_workers_test.cpp): the paper's scenario, text split into lines, a point's folder name,
// and `armlab` started in a process group of its own (to be signalled or killed as a whole).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "tests/common/cli_util.h"

extern char** environ;

namespace armlab::test {

inline std::string Spiral() { return Scenario("paper_spiral.json"); }

inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

// point_0000, point_0001, ...: the folder of point i in a study.
inline std::string PointDir(int i) {
  char dir[32];
  std::snprintf(dir, sizeof dir, "point_%04d", i);
  return dir;
}

// `armlab ARGS` (words split at spaces) in its own process group, stdout and stderr to `log`;
// returns its pid, or -1.
inline pid_t Spawn(const std::string& args, const std::string& log) {
  std::vector<std::string> words = {ARMLAB_EXE};
  std::stringstream ss(args);
  for (std::string w; ss >> w;) words.push_back(w);
  std::vector<char*> argv;
  for (auto& s : words) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  return rc == 0 ? pid : -1;
}

// The exit code of `pid` (128 + the signal that ended it).
inline int WaitExit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace armlab::test
