// PNG and JPEG through libpng and libjpeg-turbo: round trips, quality, sizes, refusals.
#include "gptpolicy/perception/image.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

namespace gptpolicy::perception {
namespace {

namespace fs = std::filesystem;

// A smooth colour gradient with a few sharp edges: like a rendered scene, not like noise.
Image scene(int width, int height) {
  Image im;
  im.width = width;
  im.height = height;
  im.rgb.resize(static_cast<size_t>(width) * height * 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      auto* p = &im.rgb[(static_cast<size_t>(y) * width + x) * 3];
      const bool block = (x / 16 + y / 16) % 5 == 0;
      p[0] = static_cast<std::uint8_t>(block ? 220 : 255 * x / std::max(1, width - 1));
      p[1] = static_cast<std::uint8_t>(block ? 30 : 255 * y / std::max(1, height - 1));
      p[2] = static_cast<std::uint8_t>(block ? 40 : 128);
    }
  return im;
}

// PNG chunk CRC (ISO 3309), so that an edited header is still a well-formed chunk.
std::uint32_t crc32(const std::uint8_t* data, size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    c ^= data[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return c ^ 0xFFFFFFFFu;
}

fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / ("gptpolicy_img_" + name + "_" + std::to_string(::getpid()));
}

TEST(Image, PngRoundTripIsLossless) {
  Image noise;
  noise.width = 37;  // odd sizes: no padding assumptions
  noise.height = 23;
  std::mt19937 rng(7);
  for (int i = 0; i < 37 * 23 * 3; ++i) noise.rgb.push_back(static_cast<std::uint8_t>(rng()));
  const auto png = encode_png(noise);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png[0], 0x89);
  EXPECT_EQ(png[1], 'P');
  const Image back = decode_png(png);
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 23);
  EXPECT_EQ(back.rgb, noise.rgb);
}

TEST(Image, WrittenPngReadsBackThroughReadImage) {
  const auto path = temp("file.png");
  const Image im = scene(64, 48);
  write_png(im, path);
  const Image back = read_image(path);
  EXPECT_EQ(back.width, 64);
  EXPECT_EQ(back.height, 48);
  EXPECT_EQ(back.rgb, im.rgb);
  fs::remove(path);
}

TEST(Image, JpegRoundTripKeepsSizeAndIsCloseAtHighQuality) {
  const Image im = scene(640, 480);
  const auto jpeg = encode_jpeg(im, 90);
  ASSERT_GE(jpeg.size(), 4u);
  EXPECT_EQ(jpeg[0], 0xFF);
  EXPECT_EQ(jpeg[1], 0xD8);
  EXPECT_EQ(jpeg[jpeg.size() - 2], 0xFF);
  EXPECT_EQ(jpeg[jpeg.size() - 1], 0xD9);
  const Image back = decode_jpeg(jpeg);
  EXPECT_EQ(back.width, 640);
  EXPECT_EQ(back.height, 480);
  EXPECT_LT(mean_abs_difference(im, back), 4.0);
  const auto size = jpeg_size(jpeg);
  EXPECT_EQ(size.width, 640);
  EXPECT_EQ(size.height, 480);
}

TEST(Image, JpegQualityTradesBytesForFidelity) {
  const Image im = scene(320, 240);
  const auto low = encode_jpeg(im, 20), high = encode_jpeg(im, 95);
  EXPECT_LT(low.size(), high.size());
  const double low_err = mean_abs_difference(im, decode_jpeg(low));
  const double high_err = mean_abs_difference(im, decode_jpeg(high));
  EXPECT_LT(high_err, low_err);
  // Out-of-range qualities are clamped, not refused.
  EXPECT_EQ(encode_jpeg(im, 500), encode_jpeg(im, 100));
  EXPECT_EQ(encode_jpeg(im, -3), encode_jpeg(im, 1));
}

TEST(Image, GreyJpegComesOutAsRgb) {
  Image grey;
  grey.width = 16;
  grey.height = 8;
  grey.rgb.assign(16 * 8 * 3, 100);
  const Image back = decode_jpeg(encode_jpeg(grey, 95));
  ASSERT_EQ(back.rgb.size(), 16u * 8u * 3u);
  for (auto v : back.rgb) EXPECT_NEAR(v, 100, 3);
}

TEST(Image, ReadImageTellsJpegFromPng) {
  const auto path = temp("file.jpg");
  const auto jpeg = encode_jpeg(scene(32, 16));
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
  const Image back = read_image(path);
  EXPECT_EQ(back.width, 32);
  EXPECT_EQ(back.height, 16);
  fs::remove(path);
}

TEST(Image, TruncatedAndForeignBytesAreRefusedWithAReason) {
  const auto jpeg = encode_jpeg(scene(64, 48));
  const std::vector<std::uint8_t> cut(jpeg.begin(), jpeg.begin() + jpeg.size() / 2);
  EXPECT_THROW(decode_jpeg(cut), std::runtime_error);
  EXPECT_THROW(decode_jpeg({1, 2, 3}), std::runtime_error);
  EXPECT_THROW(decode_png(std::vector<std::uint8_t>(jpeg.begin(), jpeg.end())), std::runtime_error);
  const auto png = encode_png(scene(64, 48));
  EXPECT_THROW(decode_png(std::vector<std::uint8_t>(png.begin(), png.begin() + 40)),
               std::runtime_error);
  const auto path = temp("text.png");
  std::ofstream(path) << "not an image at all";
  try {
    read_image(path);
    ADD_FAILURE() << "a text file was read as an image";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  fs::remove(path);
  EXPECT_THROW(read_image(temp("missing.png")), std::runtime_error);
}

TEST(Image, InconsistentImagesAreNotEncoded) {
  Image bad;
  bad.width = 10;
  bad.height = 10;
  bad.rgb.assign(10, 0);  // 10 bytes for 100 pixels
  EXPECT_THROW(encode_jpeg(bad), std::runtime_error);
  EXPECT_THROW(encode_png(bad), std::runtime_error);
  EXPECT_THROW(encode_png(Image{}), std::runtime_error);
}

TEST(Image, OversizedHeaderIsRefusedBeforeDecoding) {
  // A PNG header claiming 100000 x 1 pixels: refused without allocating the pixels.
  auto png = encode_png(scene(1, 1));
  // IHDR width is big-endian at byte 16.
  png[16] = 0x00;
  png[17] = 0x01;
  png[18] = 0x86;
  png[19] = 0xA0;
  const std::uint32_t crc = crc32(png.data() + 12, 17);  // "IHDR" and its 13 bytes
  for (int i = 0; i < 4; ++i) png[29 + i] = static_cast<std::uint8_t>(crc >> (24 - 8 * i));
  try {
    decode_png(png);
    ADD_FAILURE() << "a 100000-pixel-wide PNG was decoded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("100000"), std::string::npos) << e.what();
  }
}

TEST(Image, ContrastAndDifference) {
  Image flat;
  flat.width = 4;
  flat.height = 4;
  flat.rgb.assign(48, 50);
  EXPECT_DOUBLE_EQ(flat.contrast(), 0.0);
  Image other = flat;
  for (auto& v : other.rgb) v = 60;
  EXPECT_DOUBLE_EQ(mean_abs_difference(flat, other), 10.0);
  EXPECT_GT(scene(32, 32).contrast(), 10.0);
}

}  // namespace
}  // namespace gptpolicy::perception
