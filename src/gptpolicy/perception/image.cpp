#include "gptpolicy/perception/image.hpp"

// clang-format off
#include <cstdio>  // jpeglib.h needs FILE and size_t first
#include <jpeglib.h>
// clang-format on
#include <png.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace gptpolicy::perception {
namespace {

void check_encodable(const Image& image) {
  if (image.empty()) throw std::runtime_error("cannot encode an empty image");
  if (image.width <= 0 || image.height <= 0 || image.width > kMaxImageSide ||
      image.height > kMaxImageSide ||
      image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3)
    throw std::runtime_error("cannot encode an image of " + std::to_string(image.width) + "x" +
                             std::to_string(image.height) + " with " +
                             std::to_string(image.rgb.size()) + " bytes");
}

void check_side(long long width, long long height, const char* format) {
  if (width <= 0 || height <= 0 || width > kMaxImageSide || height > kMaxImageSide)
    throw std::runtime_error(std::string(format) + " of " + std::to_string(width) + "x" +
                             std::to_string(height) + " is outside 1.." +
                             std::to_string(kMaxImageSide));
}

// libjpeg reports errors by calling error_exit, which must not return: jump back to the caller.
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {};
};

void jpeg_exit(j_common_ptr c) {
  auto* e = reinterpret_cast<JpegError*>(c->err);
  (*c->err->format_message)(c, e->message);
  std::longjmp(e->jump, 1);
}

void jpeg_silent(j_common_ptr) {}  // warnings are counted (num_warnings), not printed

void install(JpegError& err) {
  jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_exit;
  err.mgr.output_message = jpeg_silent;
}

// Only trivially destructible locals live across setjmp here; the result is copied out after.
bool compress(const Image& image, int quality, unsigned char** out, unsigned long* size,
              JpegError& err) {
  jpeg_compress_struct c;
  c.err = &err.mgr;
  if (setjmp(err.jump)) {
    jpeg_destroy_compress(&c);
    return false;
  }
  jpeg_create_compress(&c);
  jpeg_mem_dest(&c, out, size);
  c.image_width = static_cast<JDIMENSION>(image.width);
  c.image_height = static_cast<JDIMENSION>(image.height);
  c.input_components = 3;
  c.in_color_space = JCS_RGB;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, quality, TRUE);
  jpeg_start_compress(&c, TRUE);
  const size_t row = static_cast<size_t>(image.width) * 3;
  while (c.next_scanline < c.image_height) {
    JSAMPROW line = const_cast<JSAMPROW>(image.rgb.data() + c.next_scanline * row);
    jpeg_write_scanlines(&c, &line, 1);
  }
  jpeg_finish_compress(&c);
  jpeg_destroy_compress(&c);
  return true;
}

enum class Decoded { ok, error, bad_size, warnings };

bool read_header(const std::vector<std::uint8_t>& bytes, ImageSize& size, JpegError& err) {
  jpeg_decompress_struct d;
  d.err = &err.mgr;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&d);
    return false;
  }
  jpeg_create_decompress(&d);
  jpeg_mem_src(&d, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&d, TRUE);
  size.width = static_cast<int>(std::min<JDIMENSION>(d.image_width, kMaxImageSide + 1));
  size.height = static_cast<int>(std::min<JDIMENSION>(d.image_height, kMaxImageSide + 1));
  jpeg_destroy_decompress(&d);
  return true;
}

Decoded decompress(const std::vector<std::uint8_t>& bytes, Image& image, JpegError& err) {
  jpeg_decompress_struct d;
  d.err = &err.mgr;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&d);
    return Decoded::error;
  }
  jpeg_create_decompress(&d);
  jpeg_mem_src(&d, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&d, TRUE);
  if (d.image_width == 0 || d.image_height == 0 || d.image_width > kMaxImageSide ||
      d.image_height > kMaxImageSide) {
    image.width = static_cast<int>(std::min<JDIMENSION>(d.image_width, kMaxImageSide + 1));
    image.height = static_cast<int>(std::min<JDIMENSION>(d.image_height, kMaxImageSide + 1));
    jpeg_destroy_decompress(&d);
    return Decoded::bad_size;
  }
  d.out_color_space = JCS_RGB;  // grey and YCbCr alike come out as RGB
  jpeg_start_decompress(&d);
  image.width = static_cast<int>(d.output_width);
  image.height = static_cast<int>(d.output_height);
  image.rgb.resize(static_cast<size_t>(image.width) * image.height * 3);
  const size_t row = static_cast<size_t>(image.width) * 3;
  while (d.output_scanline < d.output_height) {
    JSAMPROW line = image.rgb.data() + d.output_scanline * row;
    jpeg_read_scanlines(&d, &line, 1);
  }
  jpeg_finish_decompress(&d);
  const bool warned = err.mgr.num_warnings > 0;
  jpeg_destroy_decompress(&d);
  return warned ? Decoded::warnings : Decoded::ok;
}

std::vector<std::uint8_t> read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + " is missing or not an image");
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

// For each output sample along one axis, the source samples it covers and their share of it:
// the area average of a box of src / dst samples (dst <= src).
struct Tap {
  int first = 0;
  std::vector<float> weights;
};

std::vector<Tap> area_taps(int src, int dst) {
  std::vector<Tap> taps(static_cast<size_t>(dst));
  const double scale = static_cast<double>(src) / dst;
  for (int o = 0; o < dst; ++o) {
    const double lo = o * scale, hi = (o + 1) * scale;
    Tap& t = taps[static_cast<size_t>(o)];
    t.first = static_cast<int>(std::floor(lo));
    const int last = std::min(src - 1, static_cast<int>(std::ceil(hi)) - 1);
    for (int i = t.first; i <= last; ++i) {
      const double overlap = std::min(hi, i + 1.0) - std::max(lo, static_cast<double>(i));
      t.weights.push_back(static_cast<float>(std::max(0.0, overlap) / scale));
    }
  }
  return taps;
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

ImageSize fit_within(ImageSize size, int max_side) {
  if (max_side <= 0) throw std::invalid_argument("max_side must be positive");
  const int longest = std::max(size.width, size.height);
  if (longest <= max_side || size.width <= 0 || size.height <= 0) return size;
  const double scale = static_cast<double>(max_side) / longest;
  auto side = [&](int v) {
    return v == longest ? max_side : std::max(1, static_cast<int>(std::lround(v * scale)));
  };
  return {side(size.width), side(size.height)};
}

Image resize_to_fit(const Image& image, int max_side) {
  const ImageSize to = fit_within({image.width, image.height}, max_side);
  if (image.empty() || (to.width == image.width && to.height == image.height)) return image;
  if (image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3)
    throw std::runtime_error("cannot resize an image of " + std::to_string(image.width) + "x" +
                             std::to_string(image.height) + " with " +
                             std::to_string(image.rgb.size()) + " bytes");
  const auto cols = area_taps(image.width, to.width);
  const auto rows = area_taps(image.height, to.height);
  // Horizontal pass into floats, then vertical: separable box averaging.
  std::vector<float> wide(static_cast<size_t>(image.height) * to.width * 3, 0.0f);
  for (int y = 0; y < image.height; ++y) {
    const std::uint8_t* src = &image.rgb[static_cast<size_t>(y) * image.width * 3];
    float* dst = &wide[static_cast<size_t>(y) * to.width * 3];
    for (int x = 0; x < to.width; ++x) {
      const Tap& t = cols[static_cast<size_t>(x)];
      float acc[3] = {0, 0, 0};
      for (size_t k = 0; k < t.weights.size(); ++k) {
        const std::uint8_t* p = src + (static_cast<size_t>(t.first) + k) * 3;
        for (int c = 0; c < 3; ++c) acc[c] += t.weights[k] * p[c];
      }
      for (int c = 0; c < 3; ++c) dst[x * 3 + c] = acc[c];
    }
  }
  Image out;
  out.width = to.width;
  out.height = to.height;
  out.rgb.resize(static_cast<size_t>(to.width) * to.height * 3);
  const size_t stride = static_cast<size_t>(to.width) * 3;
  for (int y = 0; y < to.height; ++y) {
    const Tap& t = rows[static_cast<size_t>(y)];
    std::uint8_t* dst = &out.rgb[static_cast<size_t>(y) * stride];
    for (size_t i = 0; i < stride; ++i) {
      float acc = 0.0f;
      for (size_t k = 0; k < t.weights.size(); ++k)
        acc += t.weights[k] * wide[(static_cast<size_t>(t.first) + k) * stride + i];
      dst[i] = static_cast<std::uint8_t>(std::clamp(std::lround(acc), 0L, 255L));
    }
  }
  return out;
}

std::vector<std::uint8_t> encode_png(const Image& image) {
  check_encodable(image);
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width);
  png.height = static_cast<png_uint_32>(image.height);
  png.format = PNG_FORMAT_RGB;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&png, nullptr, &size, 0, image.rgb.data(), 0, nullptr))
    throw std::runtime_error(std::string("PNG encoding failed: ") + png.message);
  std::vector<std::uint8_t> out(size);
  if (!png_image_write_to_memory(&png, out.data(), &size, 0, image.rgb.data(), 0, nullptr))
    throw std::runtime_error(std::string("PNG encoding failed: ") + png.message);
  out.resize(size);
  return out;
}

std::vector<std::uint8_t> encode_jpeg(const Image& image, int quality) {
  check_encodable(image);
  JpegError err;
  install(err);
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  const bool ok = compress(image, std::clamp(quality, 1, 100), &buffer, &size, err);
  std::vector<std::uint8_t> out;
  if (ok) out.assign(buffer, buffer + size);
  std::free(buffer);  // jpeg_mem_dest allocates with malloc
  if (!ok) throw std::runtime_error(std::string("JPEG encoding failed: ") + err.message);
  return out;
}

Image decode_png(const std::vector<std::uint8_t>& bytes) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size()))
    throw std::runtime_error(std::string("not a readable PNG: ") + png.message);
  if (png.width == 0 || png.height == 0 || png.width > kMaxImageSide ||
      png.height > kMaxImageSide) {
    png_image_free(&png);
    check_side(png.width, png.height, "PNG");
  }
  png.format = PNG_FORMAT_RGB;  // grey, palette and alpha (over black) come out as RGB
  Image image;
  image.width = static_cast<int>(png.width);
  image.height = static_cast<int>(png.height);
  image.rgb.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr))
    throw std::runtime_error(std::string("not a readable PNG: ") + png.message);
  return image;
}

Image decode_jpeg(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 4) throw std::runtime_error("not a readable JPEG: too short");
  JpegError err;
  install(err);
  Image image;
  switch (decompress(bytes, image, err)) {
    case Decoded::ok:
      return image;
    case Decoded::bad_size:
      check_side(image.width, image.height, "JPEG");
      break;
    case Decoded::warnings:
      throw std::runtime_error("not a readable JPEG: corrupt or truncated data");
    case Decoded::error:
      break;
  }
  throw std::runtime_error(std::string("not a readable JPEG: ") + err.message);
}

ImageSize jpeg_size(const std::vector<std::uint8_t>& bytes) {
  if (bytes.size() < 4) throw std::runtime_error("not a readable JPEG: too short");
  JpegError err;
  install(err);
  ImageSize size;
  if (!read_header(bytes, size, err))
    throw std::runtime_error(std::string("not a readable JPEG: ") + err.message);
  check_side(size.width, size.height, "JPEG");
  return size;
}

void write_png(const Image& image, const std::filesystem::path& path) {
  if (image.empty()) throw std::runtime_error("cannot write an empty image to " + path.string());
  const auto bytes = encode_png(image);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

Image read_image(const std::filesystem::path& path) {
  const auto bytes = read_all(path);
  try {
    if (bytes.size() >= 8 && bytes[0] == 0x89 && bytes[1] == 'P' && bytes[2] == 'N' &&
        bytes[3] == 'G')
      return decode_png(bytes);
    if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF)
      return decode_jpeg(bytes);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
  throw std::runtime_error(path.string() + " is missing or not an image (neither PNG nor JPEG)");
}

}  // namespace gptpolicy::perception
