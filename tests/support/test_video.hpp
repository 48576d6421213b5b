// Videos made in tests: generated frames (frame k carries a bar whose length encodes k, so a
// decoded frame is identified by its content) encoded by Debian's ffmpeg program.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "gptpolicy/perception/child_process.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::test {

struct TestVideo {
  int frames = 20;
  double fps = 10.0;
  int width = 320, height = 240;
  std::string codec = "libx264";            //!< ffmpeg encoder name
  std::vector<std::string> filters;         //!< extra -vf filters, applied first
  std::vector<std::string> output_options;  //!< before the output file, e.g. -movflags
};

//! Frame k of n: black, with a white bar over the middle third of the height from the left
//! edge across (k + 1) / (n + 1) of the width.
inline perception::Image counter_frame(int k, int n, int width, int height) {
  perception::Image im;
  im.width = width;
  im.height = height;
  im.rgb.assign(static_cast<std::size_t>(width) * height * 3, 16);
  const int bar = static_cast<int>(std::lround(static_cast<double>(k + 1) * width / (n + 1)));
  for (int y = height / 3; y < 2 * height / 3; ++y)
    for (int x = 0; x < bar; ++x)
      for (int c = 0; c < 3; ++c) im.rgb[(static_cast<std::size_t>(y) * width + x) * 3 + c] = 235;
  return im;
}

//! The k a decoded frame of an n-frame test video shows (-1 for an image without a bar).
inline int read_counter(const perception::Image& im, int n) {
  if (im.empty()) return -1;
  const int y = im.height / 2;
  int bright = 0;
  for (int x = 0; x < im.width; ++x) {
    const auto* p = &im.rgb[(static_cast<std::size_t>(y) * im.width + x) * 3];
    if ((p[0] + p[1] + p[2]) / 3 > 128) ++bright;
  }
  return static_cast<int>(std::lround(static_cast<double>(bright) * (n + 1) / im.width)) - 1;
}

//! Encodes the frames of spec into out; throws std::runtime_error with ffmpeg's message.
inline void make_test_video(const std::filesystem::path& out, const TestVideo& spec) {
  const std::filesystem::path raw = out.string() + ".rgb";
  {
    std::ofstream f(raw, std::ios::binary);
    for (int k = 0; k < spec.frames; ++k) {
      const auto im = counter_frame(k, spec.frames, spec.width, spec.height);
      f.write(reinterpret_cast<const char*>(im.rgb.data()),
              static_cast<std::streamsize>(im.rgb.size()));
    }
    if (!f) throw std::runtime_error("cannot write " + raw.string());
  }
  std::string fps = std::to_string(spec.fps);
  std::vector<std::string> args = {
      "ffmpeg",     "-nostdin", "-hide_banner",
      "-loglevel",  "error",    "-y",
      "-f",         "rawvideo", "-pix_fmt",
      "rgb24",      "-s",       std::to_string(spec.width) + "x" + std::to_string(spec.height),
      "-framerate", fps,        "-i",
      raw.string()};
  std::string vf;
  for (const auto& f : spec.filters) vf += (vf.empty() ? "" : ",") + f;
  if (!vf.empty()) args.insert(args.end(), {"-vf", vf});
  args.insert(args.end(), {"-c:v", spec.codec, "-pix_fmt", "yuv420p"});
  if (spec.codec == "libx264") args.insert(args.end(), {"-preset", "ultrafast"});
  if (spec.codec.rfind("libvpx", 0) == 0)
    args.insert(args.end(), {"-deadline", "realtime", "-cpu-used", "8", "-b:v", "1M"});
  args.insert(args.end(), spec.output_options.begin(), spec.output_options.end());
  args.push_back(out.string());
  const auto run = perception::run_program(args, 1 << 20, 120.0);
  std::error_code ec;
  std::filesystem::remove(raw, ec);
  if (!run.started || run.exit.code != 0)
    throw std::runtime_error("ffmpeg could not make " + out.string() + ": " + run.start_error +
                             run.exit.stderr_text);
}

//! True when Debian's ffmpeg has the named encoder (libvpx, libvpx-vp9, ...).
inline bool ffmpeg_has_encoder(const std::string& name) {
  const auto run = perception::run_program({"ffmpeg", "-hide_banner", "-encoders"}, 1 << 20, 60.0);
  return run.started && run.out.bytes.find(" " + name + " ") != std::string::npos;
}

//! The frames ffprobe counts by decoding (an independent count for the index).
inline int ffprobe_frame_count(const std::filesystem::path& file) {
  const auto run = perception::run_program(
      {"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
       "stream=nb_read_frames", "-of", "csv=p=0", file.string()},
      1 << 16, 60.0);
  try {
    return std::stoi(run.out.bytes);
  } catch (const std::exception&) {
    return -1;
  }
}

}  // namespace gptpolicy::test
