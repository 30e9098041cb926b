#include "app/gui/video_recorder.h"

#include <fcntl.h>
#include <pthread.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>

#include "ui/gl.h"

extern char** environ;

namespace armlab::app {

VideoRecorder::~VideoRecorder() {
  if (!running()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
    due_ = 0;  // abandoned: nothing more is written
  }
  cv_.notify_all();
  if (writer_.joinable()) writer_.join();
  if (pipe_fd_ >= 0) ::close(pipe_fd_);
  ::kill(pid_, SIGTERM);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  out_.reset();  // removes the temporary file
}

bool VideoRecorder::Start(const std::string& path, int width, int height, int fps,
                          bool from_run_start, std::string* error) {
  if (running()) {
    *error = "a video is already being recorded to " + path_;
    return false;
  }
  w_ = width & ~1;
  h_ = height & ~1;
  fps_ = fps;
  if (path.empty() || w_ < 16 || h_ < 16 || fps_ < 1 || fps_ > 240) {
    *error = "video " + path + ": nothing to record (" + std::to_string(width) + "x" +
             std::to_string(height) + " at " + std::to_string(fps) + " fps)";
    return false;
  }
  try {  // the folder exists and takes the file; a temporary twin, locked (output_dir.h)
    out_ = std::make_unique<sim::OutputFile>(path, "video");
  } catch (const std::exception& e) {
    *error = e.what();
    return false;
  }
  path_ = path;
  tmp_ = out_->staging();
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    *error = std::string("video: pipe: ") + std::strerror(errno);
    out_.reset();
    return false;
  }
  const std::string size = std::to_string(w_) + "x" + std::to_string(h_);
  const std::string rate = std::to_string(fps_);
  std::vector<std::string> args = {
      "ffmpeg",  "-hide_banner", "-loglevel",  "error",   "-f",      "rawvideo", "-pix_fmt",
      "rgb24",   "-s",           size,         "-r",      rate,      "-i",       "pipe:0",
      "-vf",     "vflip",        "-c:v",       "libx264", "-preset", "veryfast", "-pix_fmt",
      "yuv420p", "-movflags",    "+faststart", "-f",      "mp4",     "-y",       tmp_};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[0], 0);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, "ffmpeg", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(fds[0]);
  if (rc != 0) {
    ::close(fds[1]);
    *error = std::string("video: cannot start ffmpeg (") + std::strerror(rc) +
             "); install Debian's ffmpeg (scripts/deps.sh)";
    out_.reset();
    return false;
  }
  pid_ = pid;
  pipe_fd_ = fds[1];
  buffers_.assign(3, std::vector<unsigned char>(static_cast<size_t>(w_) * h_ * 3, 0));
  last_t_ = -1.0;
  recorded_s_ = 0.0;
  from_run_start_ = from_run_start;
  slots_ = read_backs_ = 0;
  latest_ = writing_ = -1;
  due_ = written_ = repeated_ = image_frames_ = 0;
  closing_ = write_failed_ = false;
  write_error_.clear();
  writer_ = std::thread([this] { WriterLoop(); });
  return true;
}

void VideoRecorder::OnFrame(const SimTime& time, int x, int y, int w, int h, int64_t max_frames) {
  if (!running()) return;
  const double sim_t = time.t;
  if (last_t_ < 0.0) {
    if (from_run_start_) recorded_s_ = sim_t;
  } else if (time.run_id != run_id_) {
    if (time.ended_run_id == run_id_ && time.ended_t > last_t_)
      recorded_s_ += time.ended_t - last_t_;  // the old run's end, after its last frame drawn
    recorded_s_ += sim_t;                     // the new run, from its t = 0
  } else if (sim_t > last_t_) {
    recorded_s_ += sim_t - last_t_;  // paused: no time, no frame
  }
  last_t_ = sim_t;
  run_id_ = time.run_id;
  int64_t target = static_cast<int64_t>(std::floor(recorded_s_ * fps_ + 1e-9)) + 1;
  if (max_frames > 0 && target > max_frames) target = max_frames;
  const int64_t n = target - slots_;
  if (n <= 0) return;
  slots_ = target;
  int free_buffer = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    while (free_buffer == latest_ || free_buffer == writing_) ++free_buffer;  // 3: one is free
  }
  std::vector<unsigned char>& buf = buffers_[static_cast<size_t>(free_buffer)];
  const int rw = std::min(w, w_), rh = std::min(h, h_);
  if (rw < w_ || rh < h_) std::fill(buf.begin(), buf.end(), 0);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glPixelStorei(GL_PACK_ROW_LENGTH, w_);
  glReadBuffer(GL_BACK);
  glReadPixels(x, y, rw, rh, GL_RGB, GL_UNSIGNED_BYTE, buf.data());
  glPixelStorei(GL_PACK_ROW_LENGTH, 0);
  ++read_backs_;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    latest_ = free_buffer;
    image_frames_ = 0;
    due_ += n;
  }
  cv_.notify_one();
}

void VideoRecorder::WriterLoop() {
  sigset_t pipe_signal;  // a dead ffmpeg: EPIPE here, not SIGPIPE for the window
  sigemptyset(&pipe_signal);
  sigaddset(&pipe_signal, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipe_signal, nullptr);
  for (;;) {
    int b = -1;
    bool repeat = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return due_ > 0 || closing_; });
      if (due_ == 0 || write_failed_) return;
      b = latest_;
      writing_ = b;
      --due_;
      repeat = image_frames_ > 0;
      ++image_frames_;
    }
    const auto& buf = buffers_[static_cast<size_t>(b)];
    size_t done = 0;
    while (done < buf.size()) {
      const ssize_t k = ::write(pipe_fd_, buf.data() + done, buf.size() - done);
      if (k < 0 && errno == EINTR) continue;
      if (k <= 0) {
        std::lock_guard<std::mutex> lock(mutex_);
        write_failed_ = true;
        write_error_ = std::string("ffmpeg stopped reading (") + std::strerror(errno) + ")";
        writing_ = -1;
        return;
      }
      done += static_cast<size_t>(k);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    writing_ = -1;
    ++written_;
    if (repeat) ++repeated_;
  }
}

int64_t VideoRecorder::backlog() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return due_;
}

VideoRecorder::Stats VideoRecorder::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stats s;
  s.frames = written_;
  s.repeated = repeated_;
  s.read_backs = read_backs_;
  s.recorded_s = recorded_s_;
  return s;
}

bool VideoRecorder::Finish(std::string* error) {
  if (!running()) {
    *error = "no video is being recorded";
    return false;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;  // the writer writes what is due, then stops
  }
  cv_.notify_all();
  writer_.join();
  ::close(pipe_fd_);
  pipe_fd_ = -1;
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (write_failed_ || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    *error =
        "video " + path_ + ": " +
        (write_failed_ ? write_error_ : "ffmpeg failed (status " + std::to_string(status) + ")") +
        "; the file is left as it was";
    out_.reset();  // removes the temporary file
    return false;
  }
  try {
    out_->Commit();
  } catch (const std::exception& e) {
    *error = "video " + std::string(e.what());
    out_.reset();
    return false;
  }
  out_.reset();
  return true;
}

}  // namespace armlab::app
