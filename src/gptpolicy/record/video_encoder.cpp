#include "gptpolicy/record/video_encoder.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>

#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/perception/child_process.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::record {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// A child program with stdin from a pipe (or /dev/null) and stdout / stderr into files.
struct Child {
  pid_t pid = -1;
  int stdin_fd = -1;  //!< write end of the child's stdin, when asked for
  std::string error;  //!< why it did not start
};

Child spawn(const std::vector<std::string>& args, bool pipe_stdin, const fs::path& out,
            const fs::path& err) {
  Child child;
  int fds[2] = {-1, -1};
  if (pipe_stdin && ::pipe2(fds, O_CLOEXEC) != 0) {
    child.error = std::string("cannot make a pipe: ") + std::strerror(errno);
    return child;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (pipe_stdin)
    posix_spawn_file_actions_adddup2(&actions, fds[0], 0);
  else
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  // Own process group: a Ctrl+C at the terminal must not kill the encoder finishing the record.
  const int rc = perception::spawn_in_own_group(args, &actions, &child.pid);
  posix_spawn_file_actions_destroy(&actions);
  if (pipe_stdin) ::close(fds[0]);
  if (rc != 0) {
    child.pid = -1;
    child.error = "cannot start " + args[0] + ": " + std::strerror(rc) +
                  " (it comes with Debian's ffmpeg package)";
    if (pipe_stdin) ::close(fds[1]);
    return child;
  }
  child.stdin_fd = pipe_stdin ? fds[1] : -1;
  return child;
}

//! Exit code of the child, or -1 when it was killed by a signal.
int wait_child(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read_text(const fs::path& p, std::size_t limit = 1 << 20) {
  std::ifstream in(p, std::ios::binary);
  return read_bounded(in, limit).bytes;
}

std::string last_line(std::string text) {
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  const auto pos = text.rfind('\n');
  return pos == std::string::npos ? text : text.substr(pos + 1);
}

bool write_all(int fd, const std::vector<std::uint8_t>& bytes) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

// A write into a pipe whose reader died must fail with EPIPE, not kill the process.
class SigpipeBlock {
 public:
  SigpipeBlock() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &set_, &old_);
  }
  ~SigpipeBlock() {
    const timespec zero{0, 0};
    while (sigtimedwait(&set_, nullptr, &zero) > 0) {
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }

 private:
  sigset_t set_, old_;
};

std::vector<std::uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

// A part written completely ends with the JPEG end-of-image marker; a crash can cut it short.
bool complete_jpeg(const std::vector<std::uint8_t>& b) {
  return b.size() > 4 && b[0] == 0xFF && b[1] == 0xD8 && b[b.size() - 2] == 0xFF &&
         b[b.size() - 1] == 0xD9;
}

std::string fps_text(double fps) {
  std::ostringstream s;
  s.precision(10);
  s << fps;
  return s.str();
}

int int_field(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key)) return 0;
  const json& v = j[key];
  if (v.is_number_integer()) return v.get<int>();
  if (v.is_string()) {
    try {
      return std::stoi(v.get<std::string>());
    } catch (const std::exception&) {
    }
  }
  return 0;
}

std::string string_field(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}

}  // namespace

json VideoResult::to_json() const {
  json j = {{"camera", camera},
            {"file", file.filename().string()},
            {"ok", ok},
            {"frames", frames},
            {"skipped", skipped}};
  if (!ok) j["error"] = error;
  return j;
}

VideoProbe probe_video(const fs::path& file) {
  VideoProbe p;
  const fs::path out = file.string() + ".probe.json", err = file.string() + ".probe.log";
  Child child =
      spawn({"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
             "stream=codec_name,pix_fmt,width,height,nb_read_frames:"
             "format=duration",
             "-of", "json", file.string()},
            false, out, err);
  if (child.pid < 0) {
    p.error = child.error;
    return p;
  }
  const int code = wait_child(child.pid);
  const json j = json::parse(read_text(out), nullptr, false);
  const std::string log = last_line(read_text(err));
  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(err, ec);
  if (code != 0 || j.is_discarded() || !j.is_object()) {
    p.error = "ffprobe cannot read " + file.filename().string() + (log.empty() ? "" : ": " + log);
    return p;
  }
  const json streams = j.contains("streams") ? j["streams"] : json();
  if (!streams.is_array() || streams.empty()) {
    p.error = file.filename().string() + " has no video stream";
    return p;
  }
  const json& s = streams[0];
  p.codec = string_field(s, "codec_name");
  p.pix_fmt = string_field(s, "pix_fmt");
  p.width = int_field(s, "width");
  p.height = int_field(s, "height");
  p.frames = int_field(s, "nb_read_frames");
  const std::string duration = j.contains("format") ? string_field(j["format"], "duration") : "";
  try {
    p.duration_s = duration.empty() ? 0.0 : std::stod(duration);
  } catch (const std::exception&) {
  }
  p.ok = true;
  return p;
}

VideoResult encode_video(const std::vector<fs::path>& jpegs, double fps, const fs::path& out) {
  VideoResult r;
  r.camera = out.stem().string();
  r.file = out;
  if (!(fps > 0.0) || fps > 1000.0) {
    r.error = "frame rate " + fps_text(fps) + " is outside (0, 1000]";
    return r;
  }
  const fs::path partial = out.string() + ".partial", log = out.string() + ".log";
  Child child;
  int width = 0, height = 0;
  bool writing = true;
  {
    SigpipeBlock block;
    for (const auto& f : jpegs) {
      const auto bytes = read_bytes(f);
      perception::ImageSize size;
      try {
        if (!complete_jpeg(bytes)) throw std::runtime_error("cut short");
        size = perception::jpeg_size(bytes);
      } catch (const std::runtime_error&) {
        ++r.skipped;  // a part cut short by a crash
        continue;
      }
      if (child.pid < 0 && child.error.empty()) {
        width = size.width;
        height = size.height;
        // Even sides for 4:2:0; +faststart puts the index first so a browser can start at once.
        child = spawn({"ffmpeg",
                       "-nostdin",
                       "-hide_banner",
                       "-loglevel",
                       "error",
                       "-y",
                       "-f",
                       "image2pipe",
                       "-framerate",
                       fps_text(fps),
                       "-c:v",
                       "mjpeg",
                       "-i",
                       "pipe:0",
                       "-vf",
                       "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                       "-c:v",
                       "libx264",
                       "-preset",
                       "veryfast",
                       "-crf",
                       "23",
                       "-pix_fmt",
                       "yuv420p",
                       "-tag:v",
                       "avc1",
                       "-movflags",
                       "+faststart",
                       "-f",
                       "mp4",
                       partial.string()},
                      true, "/dev/null", log);
        if (child.pid < 0) break;
      }
      if (size.width != width || size.height != height) {
        ++r.skipped;
        continue;
      }
      if (!write_all(child.stdin_fd, bytes)) {
        writing = false;
        break;
      }
      ++r.frames;
    }
    if (child.stdin_fd >= 0) ::close(child.stdin_fd);
  }
  std::error_code ec;
  if (child.pid < 0) {
    r.error = child.error.empty() ? "no readable frames" : child.error;
    return r;
  }
  const int code = wait_child(child.pid);
  const std::string why = last_line(read_text(log));
  fs::remove(log, ec);
  if (code != 0 || !writing) {
    r.error = "ffmpeg failed (exit " + std::to_string(code) + ")" + (why.empty() ? "" : ": " + why);
    fs::remove(partial, ec);
    return r;
  }
  const VideoProbe p = probe_video(partial);
  if (!p.ok || p.codec != "h264" || p.frames != r.frames) {
    r.error = p.ok ? "the encoded video has " + std::to_string(p.frames) + " " + p.codec +
                         " frames, expected " + std::to_string(r.frames) + " h264 frames"
                   : p.error;
    fs::remove(partial, ec);
    return r;
  }
  fs::rename(partial, out, ec);
  if (ec) {
    r.error = "cannot rename " + partial.string() + ": " + ec.message();
    fs::remove(partial, ec);
    return r;
  }
  r.ok = true;
  return r;
}

std::vector<VideoResult> encode_videos(const fs::path& run, double fps) {
  std::vector<VideoResult> results;
  const fs::path parts = run / "video" / ".parts";
  std::error_code ec;
  if (!fs::is_directory(parts, ec)) return results;
  std::vector<fs::path> cameras;
  for (const auto& cam : fs::directory_iterator(parts, ec))
    if (cam.is_directory()) cameras.push_back(cam.path());
  std::sort(cameras.begin(), cameras.end());
  for (const auto& cam : cameras) {
    std::vector<fs::path> files;
    for (const auto& f : fs::directory_iterator(cam, ec))
      if (f.path().extension() == ".jpg") files.push_back(f.path());
    std::sort(files.begin(), files.end());
    if (files.empty()) continue;
    VideoResult r = encode_video(files, fps, run / "video" / (cam.filename().string() + ".mp4"));
    r.camera = cam.filename().string();
    if (r.ok) fs::remove_all(cam, ec);  // only once the video was read back
    results.push_back(std::move(r));
  }
  fs::remove(parts, ec);  // only when empty
  return results;
}

}  // namespace gptpolicy::record
