// An 8-bit RGB image and its encodings (PNG for files, JPEG for models).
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

//! Mean absolute difference per channel value (0..255) between two images of the same size.
double mean_abs_difference(const Image& a, const Image& b);

std::vector<std::uint8_t> encode_png(const Image& image);
std::vector<std::uint8_t> encode_jpeg(const Image& image, int quality = 85);
//! Throws std::runtime_error naming the path when the file cannot be written.
void write_png(const Image& image, const std::filesystem::path& path);
//! Throws std::runtime_error when the file is missing or not an image.
Image read_image(const std::filesystem::path& path);

}  // namespace gptpolicy::perception
