#include "gptpolicy/perception/video.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>

#include "gptpolicy/perception/child_process.hpp"

namespace gptpolicy::perception {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kExtensions[] = {".mp4", ".mov", ".mkv", ".webm", ".avi", ".m4v"};
constexpr std::size_t kProbeOutputLimit = std::size_t{1} << 20;
// One line of about 40 bytes per frame: 64 MiB holds 1800 s at several hundred fps.
constexpr std::size_t kFrameListLimit = std::size_t{64} << 20;
constexpr std::size_t kMaxWarnings = 20;
// Frames per decoder run: keeps the select expression well under the kernel's argument limit.
constexpr std::size_t kFramesPerRun = 1024;
constexpr const char* kTimeKey = "best_effort_timestamp_time=";

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// A finite number that fills the whole text ("N/A" and garbage are not numbers).
bool parse_number(const std::string& text, double& out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (errno != 0 || end != text.c_str() + text.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

std::string last_line(const std::string& text) {
  const auto lines = lines_of(text);
  return lines.empty() ? std::string() : lines.back();
}

// The decoder's complaints, each distinct line once, at most kMaxWarnings of them.
void add_warnings(std::vector<std::string>& warnings, const ChildProcess::Exit& exit) {
  std::size_t more = 0;
  for (const auto& line : lines_of(exit.stderr_text)) {
    if (std::find(warnings.begin(), warnings.end(), line) != warnings.end()) continue;
    if (warnings.size() < kMaxWarnings)
      warnings.push_back(line);
    else
      ++more;
  }
  if (more > 0) warnings.push_back("(" + std::to_string(more) + " more decoder messages)");
  if (exit.stderr_truncated) warnings.push_back("(the decoder wrote more messages, not kept)");
}

// "file:" keeps a name with a colon or a leading '-' from being read as a protocol or option.
std::string input_url(const fs::path& file) { return "file:" + fs::absolute(file).string(); }

void check_run(const fs::path& file, const std::string& program, const ProgramRun& run,
               double timeout_s) {
  if (!run.started)
    throw VideoError(file,
                     run.start_error + " (" + program + " comes with Debian's ffmpeg package)");
  if (run.exit.interrupted || run.out.interrupted)
    throw VideoError(file, program + " was interrupted");
  if (run.exit.timed_out)
    throw VideoError(file,
                     program + " took longer than " + number(timeout_s) + " s and was stopped");
}

std::uintmax_t check_file(const fs::path& file, const VideoLimits& limits) {
  if (!is_video_file(file)) {
    std::string known;
    for (const char* e : kExtensions) known += std::string(known.empty() ? "" : " ") + e;
    const std::string ext = file.extension().string();
    throw VideoError(file,
                     (ext.empty() ? std::string("has no extension") : "has the extension " + ext) +
                         ", not a video extension (" + known + ")");
  }
  std::error_code ec;
  const auto status = fs::status(file, ec);
  if (ec || !fs::exists(status)) throw VideoError(file, "does not exist");
  if (!fs::is_regular_file(status)) throw VideoError(file, "is not a regular file");
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) throw VideoError(file, "cannot be read: " + ec.message());
  if (size == 0) throw VideoError(file, "is empty");
  if (size > limits.max_bytes)
    throw VideoError(file, "is " + std::to_string(size) + " bytes, over the limit of " +
                               std::to_string(limits.max_bytes) + " bytes");
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw VideoError(file, std::string("cannot be read: ") + std::strerror(errno));
  ::close(fd);
  return size;
}

std::string json_string(const json& j, const char* key) {
  return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}

int json_int(const json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number_integer()) return 0;
  const auto v = j[key].get<long long>();
  return v > 0 && v <= kMaxImageSide * 4LL ? static_cast<int>(v) : 0;
}

// The container's view: the first video stream's size and the longest declared duration.
void probe_container(const fs::path& file, const VideoLimits& limits, VideoIndex& index) {
  const double timeout = std::min(limits.timeout_s, 120.0);
  const ProgramRun run = run_program(
      {"ffprobe", "-v", "error", "-hide_banner", "-select_streams", "v:0", "-show_entries",
       "stream=codec_name,width,height,duration:format=duration", "-of", "json", input_url(file)},
      kProbeOutputLimit, timeout);
  check_run(file, "ffprobe", run, timeout);
  const json j = run.out.too_large ? json() : json::parse(run.out.bytes, nullptr, false);
  if (run.exit.code != 0 || j.is_discarded() || !j.is_object()) {
    const std::string why = last_line(run.exit.stderr_text);
    throw VideoError(file, "is not a readable video" + (why.empty() ? "" : " (" + why + ")"));
  }
  const json streams = j.contains("streams") ? j["streams"] : json();
  if (!streams.is_array() || streams.empty()) throw VideoError(file, "has no video stream");
  const json& s = streams[0];
  index.width = json_int(s, "width");
  index.height = json_int(s, "height");
  if (index.width <= 0 || index.height <= 0)
    throw VideoError(file, "has a video stream without a usable frame size");
  if (index.width > kMaxImageSide || index.height > kMaxImageSide)
    throw VideoError(file, "has frames of " + std::to_string(index.width) + "x" +
                               std::to_string(index.height) + ", over " +
                               std::to_string(kMaxImageSide) + " pixels a side");
  double declared = 0.0;
  for (const std::string& text :
       {json_string(s, "duration"),
        j.contains("format") ? json_string(j["format"], "duration") : std::string()}) {
    double v = 0.0;
    if (parse_number(text, v)) declared = std::max(declared, v);
  }
  if (declared > limits.max_duration_s)
    throw VideoError(file, "lasts " + number(declared) + " s, over the limit of " +
                               number(limits.max_duration_s) + " s");
}

// Decoder frame n of each indexed frame.
int decoder_frame(const VideoIndex& video, int index) {
  return video.decoder_frames.empty() ? index
                                      : video.decoder_frames[static_cast<std::size_t>(index)];
}

// A select expression true exactly for the sorted frame numbers in [lo, hi): a balanced tree of
// comparisons, so each frame costs log(n) evaluations, not n.
std::string select_expression(const std::vector<int>& frames, std::size_t lo, std::size_t hi) {
  if (hi - lo == 1) return "eq(n," + std::to_string(frames[lo]) + ")";
  const std::size_t mid = lo + (hi - lo) / 2;
  return "if(lt(n," + std::to_string(frames[mid]) + ")," + select_expression(frames, lo, mid) +
         "," + select_expression(frames, mid, hi) + ")";
}

}  // namespace

bool is_video_file(const fs::path& file) {
  const std::string ext = lower(file.extension().string());
  return std::any_of(std::begin(kExtensions), std::end(kExtensions),
                     [&](const char* e) { return ext == e; });
}

VideoIndex index_video(const fs::path& file, const VideoLimits& limits) {
  VideoIndex index;
  index.file = file;
  index.decode_timeout_s = limits.timeout_s;
  index.size_bytes = check_file(file, limits);
  probe_container(file, limits, index);

  // Every frame the decoder produces, with its presentation time (decoding, not the container's
  // packet list: a frame that does not decode is not indexed).
  const ProgramRun run = run_program(
      {"ffprobe", "-v", "warning", "-hide_banner", "-select_streams", "v:0", "-show_entries",
       "frame=best_effort_timestamp_time", "-of", "default=nw=1", input_url(file)},
      kFrameListLimit, limits.timeout_s);
  check_run(file, "ffprobe", run, limits.timeout_s);
  if (run.out.too_large)
    throw VideoError(file, "has more frames than can be indexed (over " +
                               std::to_string(kFrameListLimit) + " bytes of frame list)");
  int decoded = 0, untimed = 0, reversed = 0;
  double first = 0.0, previous = 0.0;
  std::istringstream in(run.out.bytes);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(kTimeKey, 0) != 0) continue;  // side data and other sections
    const int n = decoded++;
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    double t = 0.0;
    if (!parse_number(line.substr(std::strlen(kTimeKey)), t)) {
      ++untimed;
      continue;
    }
    if (index.frame_times_s.empty()) {
      first = t;
    } else if (t <= previous) {
      ++reversed;
      continue;
    }
    previous = t;
    index.frame_times_s.push_back(t - first);
    index.decoder_frames.push_back(n);
  }
  add_warnings(index.warnings, run.exit);
  if (index.frame_times_s.empty()) {
    const std::string why = last_line(run.exit.stderr_text);
    throw VideoError(file, "has no decodable frame" + (why.empty() ? "" : " (" + why + ")"));
  }
  if (run.exit.code != 0)
    index.warnings.push_back("ffprobe ended with exit code " + std::to_string(run.exit.code) +
                             " after " + std::to_string(decoded) + " frames");
  if (untimed > 0)
    index.warnings.push_back(std::to_string(untimed) +
                             " decoded frames have no presentation time and are not indexed");
  if (reversed > 0)
    index.warnings.push_back(std::to_string(reversed) +
                             " decoded frames are not after the frame before them and are not "
                             "indexed");
  // The identity needs no table.
  if (index.decoder_frames.back() == static_cast<int>(index.decoder_frames.size()) - 1)
    index.decoder_frames.clear();
  index.duration_s = index.frame_times_s.back();
  if (index.duration_s > limits.max_duration_s)
    throw VideoError(file, "lasts " + number(index.duration_s) + " s, over the limit of " +
                               number(limits.max_duration_s) + " s");
  return index;
}

std::vector<VideoFrame> decode_video_frames(const VideoIndex& video, std::vector<int> indices,
                                            int max_side) {
  const fs::path& file = video.file;
  if (max_side <= 0) throw VideoError(file, "frames must fit a positive size");
  std::sort(indices.begin(), indices.end());
  indices.erase(std::unique(indices.begin(), indices.end()), indices.end());
  const int count = static_cast<int>(video.frame_times_s.size());
  if (!video.decoder_frames.empty() && video.decoder_frames.size() != video.frame_times_s.size())
    throw VideoError(file, "has an inconsistent index");
  for (int i : indices)
    if (i < 0 || i >= count)
      throw VideoError(
          file, "has no frame " + std::to_string(i) + " (it has " + std::to_string(count) + ")");
  std::vector<VideoFrame> frames;
  if (indices.empty()) return frames;
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec || size != video.size_bytes)
    throw VideoError(file, "changed or disappeared since it was indexed");
  if (video.width <= 0 || video.height <= 0 || video.width > kMaxImageSide ||
      video.height > kMaxImageSide)
    throw VideoError(file, "has an index without a usable frame size");
  const ImageSize fit = fit_within({video.width, video.height}, max_side);
  const std::size_t frame_bytes = static_cast<std::size_t>(fit.width) * fit.height * 3;

  for (std::size_t start = 0; start < indices.size(); start += kFramesPerRun) {
    const std::size_t stop = std::min(indices.size(), start + kFramesPerRun);
    std::vector<int> numbers;
    for (std::size_t k = start; k < stop; ++k) numbers.push_back(decoder_frame(video, indices[k]));
    // Decoded in order and stopped after the last selected frame; only selected frames reach
    // the pipe, scaled there to a fixed size even if the stream changes size mid-way.
    const std::string filter = "select='" + select_expression(numbers, 0, numbers.size()) +
                               "',scale=" + std::to_string(fit.width) + ":" +
                               std::to_string(fit.height) + ":flags=area";
    ChildProcess child({"ffmpeg",
                        "-nostdin",
                        "-hide_banner",
                        "-loglevel",
                        "error",
                        "-i",
                        input_url(file),
                        "-map",
                        "0:v:0",
                        "-an",
                        "-sn",
                        "-dn",
                        "-vf",
                        filter,
                        "-fps_mode",
                        "passthrough",
                        "-frames:v",
                        std::to_string(numbers.size()),
                        "-f",
                        "rawvideo",
                        "-pix_fmt",
                        "rgb24",
                        "pipe:1"},
                       video.decode_timeout_s);
    if (!child.started())
      throw VideoError(file, child.start_error() + " (ffmpeg comes with Debian's ffmpeg package)");
    std::size_t got = 0;
    bool interrupted = false;
    for (; got < numbers.size(); ++got) {
      BoundedRead r = child.read_stdout_exact(frame_bytes);
      if (r.interrupted) interrupted = true;
      if (r.bytes.size() != frame_bytes) break;
      VideoFrame f;
      f.index = indices[start + got];
      f.t_s = video.frame_times_s[static_cast<std::size_t>(f.index)];
      f.image.width = fit.width;
      f.image.height = fit.height;
      f.image.rgb.assign(r.bytes.begin(), r.bytes.end());
      frames.push_back(std::move(f));
    }
    if (got < numbers.size()) child.kill();
    const ChildProcess::Exit exit = child.finish();
    if (interrupted || exit.interrupted) throw VideoError(file, "ffmpeg was interrupted");
    if (exit.timed_out)
      throw VideoError(
          file, "ffmpeg took longer than " + number(video.decode_timeout_s) + " s and was stopped");
    if (got < numbers.size()) {
      const int missing = indices[start + got];
      const std::string why = last_line(exit.stderr_text);
      throw VideoError(file,
                       "frame " + std::to_string(missing) +
                           " (t=" + number(video.frame_times_s[static_cast<std::size_t>(missing)]) +
                           " s) could not be decoded" + (why.empty() ? "" : " (" + why + ")"));
    }
  }
  return frames;
}

int nearest_frame(const VideoIndex& video, double t_s) {
  const auto& t = video.frame_times_s;
  if (t.empty()) return -1;
  const auto it = std::lower_bound(t.begin(), t.end(), t_s);
  if (it == t.begin()) return 0;
  if (it == t.end()) return static_cast<int>(t.size()) - 1;
  const auto before = it - 1;
  // Ties go to the earlier frame.
  return static_cast<int>((t_s - *before <= *it - t_s ? before : it) - t.begin());
}

}  // namespace gptpolicy::perception
