// resize_to_fit and fit_within: the fitted size, area averaging, never an upscale.
#include <gtest/gtest.h>

#include <random>

#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::perception {
namespace {

Image filled(int w, int h, std::vector<std::uint8_t> values) {
  Image im;
  im.width = w;
  im.height = h;
  im.rgb = std::move(values);
  return im;
}

TEST(FitWithin, ScalesTheLongSideToMaxSideAndKeepsTheAspect) {
  auto fit = [](int w, int h, int m) {
    const ImageSize s = fit_within({w, h}, m);
    return std::make_pair(s.width, s.height);
  };
  EXPECT_EQ(fit(1280, 720, 768), std::make_pair(768, 432));
  EXPECT_EQ(fit(720, 1280, 768), std::make_pair(432, 768));
  EXPECT_EQ(fit(640, 480, 1280), std::make_pair(640, 480));  // never upscaled
  EXPECT_EQ(fit(768, 768, 768), std::make_pair(768, 768));
  EXPECT_EQ(fit(1920, 1080, 1280), std::make_pair(1280, 720));
  EXPECT_EQ(fit(5000, 2, 100), std::make_pair(100, 1));  // never below one pixel
  EXPECT_THROW(fit_within({10, 10}, 0), std::invalid_argument);
}

TEST(ResizeToFit, AveragesWholeBlocks) {
  // 4x2 grey levels into 2x1: each output pixel is the mean of a 2x2 block.
  std::vector<std::uint8_t> v;
  for (int g : {0, 40, 100, 200, 80, 120, 0, 4})
    for (int c = 0; c < 3; ++c) v.push_back(static_cast<std::uint8_t>(g));
  const Image out = resize_to_fit(filled(4, 2, v), 2);
  ASSERT_EQ(out.width, 2);
  ASSERT_EQ(out.height, 1);
  EXPECT_EQ(out.rgb[0], 60);  // (0 + 40 + 80 + 120) / 4
  EXPECT_EQ(out.rgb[3], 76);  // (100 + 200 + 0 + 4) / 4
}

TEST(ResizeToFit, WeighsPartlyCoveredPixelsByTheirArea) {
  // 3 pixels into 2: each output covers 1.5 source pixels.
  const Image out = resize_to_fit(filled(3, 1, {0, 0, 0, 90, 90, 90, 210, 210, 210}), 2);
  ASSERT_EQ(out.width, 2);
  ASSERT_EQ(out.height, 1);
  EXPECT_EQ(out.rgb[0], 30);   // (0 + 0.5 * 90) / 1.5
  EXPECT_EQ(out.rgb[3], 170);  // (0.5 * 90 + 210) / 1.5
}

TEST(ResizeToFit, KeepsAnImageThatFitsAndTheMeanOfOneThatDoesNot) {
  std::mt19937 rng(3);
  Image im;
  im.width = 101;
  im.height = 57;
  for (int i = 0; i < 101 * 57 * 3; ++i) im.rgb.push_back(static_cast<std::uint8_t>(rng()));
  EXPECT_EQ(resize_to_fit(im, 101).rgb, im.rgb);
  EXPECT_EQ(resize_to_fit(im, 4000).rgb, im.rgb);
  const Image small = resize_to_fit(im, 40);
  EXPECT_EQ(small.width, 40);
  EXPECT_EQ(small.height, 23);
  auto mean = [](const Image& i) {
    double s = 0;
    for (auto v : i.rgb) s += v;
    return s / static_cast<double>(i.rgb.size());
  };
  EXPECT_NEAR(mean(small), mean(im), 1.0);
  EXPECT_THROW(resize_to_fit(filled(4, 4, {1, 2, 3}), 2), std::runtime_error);
}

}  // namespace
}  // namespace gptpolicy::perception
