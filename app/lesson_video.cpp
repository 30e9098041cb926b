// `armlab lesson NAME --video FILE`: the window runs the lesson as its Lessons menu does (A,
// then B, the caption on screen) and records it (`armlab gui --lesson NAME --record-video
// FILE`, app/gui/video_recorder.h), in a fresh settings folder so that the video does not
// depend on the user's last window; under Xvfb (xvfb-run) where there is no display.
#include "app/lesson_video.h"

#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "app/command.h"
#include "app/lab/output_dir.h"

extern char** environ;

namespace armlab::app {
namespace fs = std::filesystem;

int RecordLessonVideo(const std::string& lesson, const std::string& video) {
  std::error_code ec;
  sim::OutputFile(video, "lesson: --video");  // a file its folder takes, before the window
  const std::string gui = (fs::path(SelfExe()).parent_path() / "armlab-gui").string();
  if (::access(gui.c_str(), X_OK) != 0)
    throw RunFailure("lesson: --video needs the window (" + gui +
                     "), which this build does not have");
  char tmpl[] = "/tmp/armlab-lesson-video-XXXXXX";
  if (!::mkdtemp(tmpl)) throw RunFailure(std::string("lesson: mkdtemp: ") + std::strerror(errno));
  const std::string config = tmpl;
  std::vector<std::string> args;
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display) {  // a virtual display of the window's default size
    args = {"xvfb-run", "-a", "-s", "-screen 0 1280x800x24"};
  }
  for (const std::string& a :
       {gui, std::string("gui"), std::string("--lesson"), lesson, std::string("--record-video"),
        video, std::string("--config-dir"), config, std::string("--size"), std::string("1280x800")})
    args.push_back(a);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
  if (rc != 0) {
    fs::remove_all(config, ec);
    throw RunFailure("lesson: cannot start " + std::string(argv[0]) + " (" + std::strerror(rc) +
                     ")" + (args[0] == "xvfb-run" ? "; install xvfb (scripts/deps.sh)" : ""));
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  fs::remove_all(config, ec);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw RunFailure("lesson: the window's recording of " + lesson + " failed (status " +
                     std::to_string(status) + "); " + video + " is left as it was");
  return 0;
}

}  // namespace armlab::app
