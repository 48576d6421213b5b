// Reading demonstration videos (.mp4 .mov .mkv .webm .avi .m4v): the presentation time of every
// frame, and selected frames decoded and fitted to a size, never upscaled. Decoding runs in
// Debian's ffmpeg/ffprobe programs as child processes, so a corrupt file cannot crash gptpolicy
// and the binary does not load FFmpeg's libraries at start-up (the encoder does the same).
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::perception {

//! Paper, "Demonstration Data Details": inputs up to 1800 s and 2 GiB.
struct VideoLimits {
  double max_duration_s = 1800.0;
  std::uintmax_t max_bytes = std::uintmax_t{2} << 30;
  double timeout_s = 1200.0;  //!< longest one decoder run may take before it is killed
};

//! A video that cannot be used: names the file and the problem.
class VideoError : public std::runtime_error {
 public:
  VideoError(const std::filesystem::path& file, const std::string& problem)
      : std::runtime_error(file.string() + ": " + problem), file_(file) {}
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
};

//! True for the extensions above (case-insensitive).
bool is_video_file(const std::filesystem::path& file);

//! What a video holds, frame by frame.
struct VideoIndex {
  std::filesystem::path file;
  std::uintmax_t size_bytes = 0;
  int width = 0, height = 0;
  double duration_s = 0.0;            //!< last frame time - first frame time
  std::vector<double> frame_times_s;  //!< presentation times of the frames that decoded,
                                      //!< relative to the first, strictly increasing
  //! A partly corrupt file: the frames that decoded are indexed and the decoder's complaints
  //! are kept here (empty for a clean file).
  std::vector<std::string> warnings;
  //! For each indexed frame, its number among the frames the decoder produced (frames without a
  //! usable time are not indexed); empty means the identity.
  std::vector<int> decoder_frames;
  double decode_timeout_s = 1200.0;  //!< VideoLimits::timeout_s, for decode_video_frames
};

//! Indexes every decodable frame. Throws VideoError for a missing, unreadable, empty, over-limit
//! or undecodable file (no frame at all), naming the file and the problem.
VideoIndex index_video(const std::filesystem::path& file, const VideoLimits& limits = {});

struct VideoFrame {
  int index = 0;     //!< position in VideoIndex::frame_times_s
  double t_s = 0.0;  //!< its presentation time
  Image image;       //!< fitted within max_side x max_side, aspect kept, never upscaled
};

//! Decodes the frames at the given indices (any order, duplicates allowed; returned sorted by
//! index, once each). Throws VideoError when an index is out of range or a frame that indexed
//! cannot be decoded now.
std::vector<VideoFrame> decode_video_frames(const VideoIndex& video, std::vector<int> indices,
                                            int max_side);

//! The index of the frame nearest to t_s (ties: the earlier); -1 for an empty index.
int nearest_frame(const VideoIndex& video, double t_s);

}  // namespace gptpolicy::perception
