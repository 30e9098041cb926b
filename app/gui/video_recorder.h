// The window's video: what it shows (the whole window, or the 3D view alone) as an MP4
// (H.264, yuv420p) at a fixed frame rate in *simulated* time, so that a recording made at
// "as fast as possible" plays back at real speed, through Debian's ffmpeg on a pipe.
//
// Why a pipe to ffmpeg and not libavcodec/libavformat: the encoder runs in its own process
// (an encoder fault cannot take the window down, and its CPU is its own), the pipe's raw-frame
// interface does not change between FFmpeg releases (libav*'s API does, e.g. 4.x -> 5.x), and
// the window links nothing new.
//
// Timing. Frame k shows the window as it was when the recording's simulated time first
// reached k / fps (the time advances only while the simulation runs: paused time and a
// Reset's jump back are not recorded). One drawn window frame can cover several video frames
// (fast-forward): the same image then stands for each of them, counted as `repeated`.
//
// Cost on the window thread: one glReadPixels of the recorded region per drawn frame that
// starts a new video frame, into one of three preallocated buffers (about 1 ms for 1280x800 on
// llvmpipe). A writer thread feeds ffmpeg; when it is behind, the window thread never waits:
// a frame whose buffer is not free reuses the last image (counted as `repeated`), and the
// simulation loop, on its own thread, is never touched. Finish() waits for the writer.
//
// The file is written through sim::OutputFile (app/lab/output_dir.h): its locked temporary
// twin .FILE.armlab-tmp beside it, renamed over FILE when the recording finishes whole; a
// failed recording leaves FILE as it was.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "app/lab/output_dir.h"

namespace armlab::app {

class VideoRecorder {
 public:
  struct Stats {
    int64_t frames = 0;      // video frames written to ffmpeg so far
    int64_t repeated = 0;    // of them, a repeat of an earlier image (fast-forward, busy)
    int64_t read_backs = 0;  // glReadPixels calls
    double recorded_s = 0;   // simulated time covered
  };

  VideoRecorder() = default;
  ~VideoRecorder();  // a recording still running is abandoned (FILE left as it was)
  VideoRecorder(const VideoRecorder&) = delete;
  VideoRecorder& operator=(const VideoRecorder&) = delete;

  // Starts ffmpeg writing `path` for a region of w x h pixels (rounded down to even sizes:
  // yuv420p), `fps` frames per simulated second. False (and *error) when ffmpeg cannot be
  // started or the file's folder cannot be written.
  // from_run_start: the recording covers the current run from its t = 0 (a lesson's video:
  // the first frame stands for the time the run ran before it).
  bool Start(const std::string& path, int width, int height, int fps, bool from_run_start,
             std::string* error);
  bool running() const { return pid_ > 0; }
  // The simulated time a drawn frame shows: its run (a new run_id: a reset, a load, a
  // lesson's next arm, which started at t = 0), and the run that ended last with its final
  // time (so the time between a run's last drawn frame and its end is counted too).
  struct SimTime {
    double t = 0.0;
    uint64_t run_id = 0, ended_run_id = 0;
    double ended_t = 0.0;
  };
  // After the window is drawn (before the buffer swap): the region to read (GL pixels, origin
  // bottom-left; cropped to the recording's size, padded with black when smaller).
  // `max_frames` > 0: the recording ends at that many frames.
  void OnFrame(const SimTime& time, int x, int y, int w, int h, int64_t max_frames);
  // Video frames due so far (written or still to write); window thread only.
  int64_t frames_due() const { return slots_; }
  // Frames the writer has not passed to ffmpeg yet.
  int64_t backlog() const;
  Stats stats() const;
  // Closes the pipe, waits for ffmpeg, renames the file into place. False (and *error) when
  // ffmpeg failed; `path()` then is left as it was.
  bool Finish(std::string* error);
  const std::string& path() const { return path_; }
  int width() const { return w_; }
  int height() const { return h_; }
  int fps() const { return fps_; }

 private:
  void WriterLoop();

  std::string path_, tmp_;
  std::unique_ptr<sim::OutputFile> out_;  // the file and its temporary twin
  int w_ = 0, h_ = 0, fps_ = 30;
  int pid_ = -1, pipe_fd_ = -1;
  double last_t_ = -1.0, recorded_s_ = 0.0;
  uint64_t run_id_ = 0;
  bool from_run_start_ = false;
  int64_t slots_ = 0;  // video frames due so far (the window thread's count)
  int64_t read_backs_ = 0;
  // Shared with the writer thread (mutex_).
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::vector<unsigned char>> buffers_;  // 3 images
  int latest_ = -1;                                  // the buffer of the newest image
  int writing_ = -1;                                 // the buffer the writer is writing now
  int64_t due_ = 0;                                  // frames to write (the newest image for each)
  int64_t written_ = 0, repeated_ = 0;
  int64_t image_frames_ = 0;  // frames written of the newest image
  bool closing_ = false, write_failed_ = false;
  std::string write_error_;
  std::thread writer_;
};

}  // namespace armlab::app
