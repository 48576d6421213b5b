// An 8-bit RGB image and its encodings (PNG for files, JPEG for models), through libpng and
// libjpeg-turbo.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace gptpolicy::perception {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  //!< row-major, top row first, 3 bytes per pixel

  bool empty() const { return rgb.empty(); }
  //! Standard deviation of all channel values: 0 for a blank image.
  double contrast() const;
};

//! Largest width or height decoded; larger headers are refused before any pixel is allocated.
inline constexpr int kMaxImageSide = 16384;

struct ImageSize {
  int width = 0;
  int height = 0;
};

//! Mean absolute difference per channel value (0..255) between two images of the same size.
double mean_abs_difference(const Image& a, const Image& b);

//! The size that fits within max_side x max_side with the aspect kept (the long side becomes
//! max_side, the other rounded, at least 1); a size that already fits is kept.
ImageSize fit_within(ImageSize size, int max_side);

//! The image scaled to fit within max_side x max_side with its aspect kept (area averaging);
//! an image that already fits is returned unchanged, never upscaled.
Image resize_to_fit(const Image& image, int max_side);

//! Throw std::runtime_error on an empty or inconsistent image (rgb.size() != 3 * width * height).
std::vector<std::uint8_t> encode_png(const Image& image);
//! quality 1..100 (clamped); baseline JPEG, 4:2:0 chroma.
std::vector<std::uint8_t> encode_jpeg(const Image& image, int quality = 85);
//! Throw std::runtime_error naming what is wrong when bytes are not a readable image.
Image decode_png(const std::vector<std::uint8_t>& bytes);
Image decode_jpeg(const std::vector<std::uint8_t>& bytes);
//! Width and height from a JPEG's header alone (no pixels decoded); throws like decode_jpeg.
ImageSize jpeg_size(const std::vector<std::uint8_t>& bytes);
//! Throws std::runtime_error naming the path when the file cannot be written.
void write_png(const Image& image, const std::filesystem::path& path);
//! PNG or JPEG, told apart by their signatures. Throws std::runtime_error when the file is
//! missing or not an image.
Image read_image(const std::filesystem::path& path);

}  // namespace gptpolicy::perception
