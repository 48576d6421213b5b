// Run videos: H.264 (yuv420p, moov atom first) MP4 files that browsers play, encoded by Debian's
// ffmpeg program (libx264) from JPEG frames, and checked by reading the written file back with
// ffprobe. The programs run as child processes so that the gptpolicy binary does not load
// FFmpeg's hundred-odd libraries at start-up.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gptpolicy::record {

//! What ffprobe reads from a video file (decoding every frame to count them).
struct VideoProbe {
  bool ok = false;      //!< the file opened and has a video stream
  std::string codec;    //!< "h264"
  std::string pix_fmt;  //!< "yuv420p"
  int frames = 0;       //!< frames decoded
  int width = 0, height = 0;
  double duration_s = 0;  //!< container duration
  std::string error;      //!< why ok is false
};

VideoProbe probe_video(const std::filesystem::path& file);

//! The result of encoding one camera's frames.
struct VideoResult {
  std::string camera;
  std::filesystem::path file;  //!< video/<camera>.mp4
  bool ok = false;             //!< written and verified (probe: h264, frames == written)
  int frames = 0;              //!< frames written to the encoder
  int skipped = 0;             //!< parts that were unreadable (cut short) or of another size
  std::string error;           //!< why ok is false; the camera's JPEG parts are kept then

  nlohmann::json to_json() const;
};

//! Encodes jpegs (JPEG files, in order) at fps into out; frames that are not complete JPEGs of
//! the first frame's size are skipped. Verified by probe_video before it is reported ok; a
//! failed file is removed.
VideoResult encode_video(const std::vector<std::filesystem::path>& jpegs, double fps,
                         const std::filesystem::path& out);

//! Encodes each video/.parts/<camera>/ of a run into video/<camera>.mp4 and removes the parts
//! of the cameras whose video was verified; the parts of any other camera are kept.
std::vector<VideoResult> encode_videos(const std::filesystem::path& run, double fps);

}  // namespace gptpolicy::record
