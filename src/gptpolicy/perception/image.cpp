#include "gptpolicy/perception/image.hpp"

#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace gptpolicy::perception {
namespace {

cv::Mat to_bgr(const Image& image) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

std::vector<std::uint8_t> encode(const Image& image, const std::string& ext,
                                 const std::vector<int>& params) {
  if (image.empty()) throw std::runtime_error("cannot encode an empty image");
  std::vector<std::uint8_t> out;
  if (!cv::imencode(ext, to_bgr(image), out, params))
    throw std::runtime_error("image encoding to " + ext + " failed");
  return out;
}

}  // namespace

double Image::contrast() const {
  if (rgb.empty()) return 0.0;
  double sum = 0.0, sq = 0.0;
  for (auto v : rgb) {
    sum += v;
    sq += static_cast<double>(v) * v;
  }
  const double n = static_cast<double>(rgb.size());
  return std::sqrt(std::max(0.0, sq / n - (sum / n) * (sum / n)));
}

double mean_abs_difference(const Image& a, const Image& b) {
  if (a.width != b.width || a.height != b.height || a.rgb.size() != b.rgb.size())
    throw std::invalid_argument("images differ in size");
  double sum = 0.0;
  for (size_t i = 0; i < a.rgb.size(); ++i) sum += std::abs(int(a.rgb[i]) - int(b.rgb[i]));
  return a.rgb.empty() ? 0.0 : sum / static_cast<double>(a.rgb.size());
}

std::vector<std::uint8_t> encode_png(const Image& image) { return encode(image, ".png", {}); }

std::vector<std::uint8_t> encode_jpeg(const Image& image, int quality) {
  return encode(image, ".jpg", {cv::IMWRITE_JPEG_QUALITY, quality});
}

void write_png(const Image& image, const std::filesystem::path& path) {
  if (image.empty()) throw std::runtime_error("cannot write an empty image to " + path.string());
  if (!cv::imwrite(path.string(), to_bgr(image)))
    throw std::runtime_error("cannot write " + path.string());
}

Image read_image(const std::filesystem::path& path) {
  const cv::Mat bgr = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (bgr.empty()) throw std::runtime_error(path.string() + " is missing or not an image");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  Image out;
  out.width = rgb.cols;
  out.height = rgb.rows;
  out.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  return out;
}

}  // namespace gptpolicy::perception
