// `armlab lesson NAME --video FILE` (lesson_video.cpp): the lesson's two runs as the window
// shows them, recorded to an MP4.
#pragma once

#include <string>

namespace armlab::app {

// Runs the window on the lesson and waits for it; exit code 0, or throws InputError (a bad
// path, exit 2) / RunFailure (the window or the recording failed, exit 1).
int RecordLessonVideo(const std::string& lesson, const std::string& video);

}  // namespace armlab::app
