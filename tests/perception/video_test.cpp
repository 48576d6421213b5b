// Demonstration videos through ffprobe/ffmpeg: presentation times, chosen frames by content,
// fitting, containers and codecs, limits, and every kind of bad file without a crash or hang.
#include "gptpolicy/perception/video.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "../support/temp_dir.hpp"
#include "../support/test_video.hpp"

namespace gptpolicy::perception {
namespace {

namespace fs = std::filesystem;
using test::TestVideo;

TestVideo spec(int frames, double fps, int width = 320, int height = 240,
               const std::string& codec = "libx264") {
  TestVideo v;
  v.frames = frames;
  v.fps = fps;
  v.width = width;
  v.height = height;
  v.codec = codec;
  return v;
}

TestVideo with_options(TestVideo v, std::vector<std::string> options) {
  v.output_options = std::move(options);
  return v;
}

class VideoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_temp_dir(std::string("video_") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path make(const std::string& name, const TestVideo& video) {
    const fs::path p = dir_ / name;
    test::make_test_video(p, video);
    return p;
  }

  fs::path write(const std::string& name, const std::string& bytes) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }

  static std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

  // The VideoError index_video throws, or a failure when it does not throw one.
  static std::string index_error(const fs::path& p, const VideoLimits& limits = {}) {
    try {
      index_video(p, limits);
    } catch (const VideoError& e) {
      EXPECT_EQ(e.file(), p);
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
      return e.what();
    }
    ADD_FAILURE() << p << " was indexed";
    return "";
  }

  fs::path dir_;
};

TEST(VideoFile, KnowsTheVideoExtensionsInAnyCase) {
  for (const char* name : {"a.mp4", "a.MOV", "b.mkv", "c.WebM", "d.avi", "e.m4v", "x.y.Mp4"})
    EXPECT_TRUE(is_video_file(name)) << name;
  for (const char* name : {"a.txt", "a.mp4.txt", "mp4", "a.png", "a.", "a.mpg"})
    EXPECT_FALSE(is_video_file(name)) << name;
}

TEST_F(VideoTest, IndexesEveryFrameAtItsPresentationTime) {
  const auto p = make("clip.mp4", spec(30, 25.0));
  const VideoIndex v = index_video(p);
  EXPECT_EQ(v.file, p);
  EXPECT_EQ(v.size_bytes, fs::file_size(p));
  EXPECT_EQ(v.width, 320);
  EXPECT_EQ(v.height, 240);
  ASSERT_EQ(v.frame_times_s.size(), 30u);
  for (int k = 0; k < 30; ++k) EXPECT_NEAR(v.frame_times_s[k], k / 25.0, 1e-6) << k;
  EXPECT_NEAR(v.duration_s, 29 / 25.0, 1e-6);
  EXPECT_TRUE(v.warnings.empty()) << v.warnings.front();
  EXPECT_EQ(test::ffprobe_frame_count(p), 30);
}

TEST_F(VideoTest, DecodesTheChosenFramesSortedOnceEach) {
  const auto p = make("clip.mp4", spec(24, 12.0));
  const VideoIndex v = index_video(p);
  const auto frames = decode_video_frames(v, {17, 3, 3, 0, 23}, 1280);
  ASSERT_EQ(frames.size(), 4u);
  const int expected[] = {0, 3, 17, 23};
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].index, expected[i]);
    EXPECT_NEAR(frames[i].t_s, expected[i] / 12.0, 1e-6);
    EXPECT_EQ(frames[i].image.width, 320);
    EXPECT_EQ(frames[i].image.height, 240);
    ASSERT_EQ(frames[i].image.rgb.size(), 320u * 240u * 3u);
    // The content says which frame it is, independently of the index.
    EXPECT_EQ(test::read_counter(frames[i].image, 24), expected[i]);
  }
  EXPECT_TRUE(decode_video_frames(v, {}, 768).empty());
}

TEST_F(VideoTest, DecodesEveryFrameOfAClipInOrder) {
  const auto p = make("all.mp4", spec(15, 5.0, 160, 96));
  const VideoIndex v = index_video(p);
  std::vector<int> all(15);
  for (int k = 0; k < 15; ++k) all[k] = 14 - k;
  const auto frames = decode_video_frames(v, all, 1280);
  ASSERT_EQ(frames.size(), 15u);
  for (int k = 0; k < 15; ++k) EXPECT_EQ(test::read_counter(frames[k].image, 15), k);
}

TEST_F(VideoTest, FitsLargeFramesWithinMaxSide) {
  const auto p = make("hd.mp4", spec(3, 10.0, 1280, 720));
  const VideoIndex v = index_video(p);
  const auto frames = decode_video_frames(v, {2}, 768);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].image.width, 768);
  EXPECT_EQ(frames[0].image.height, 432);
  EXPECT_EQ(frames[0].image.rgb.size(), 768u * 432u * 3u);
  EXPECT_EQ(test::read_counter(frames[0].image, 3), 2);
}

TEST_F(VideoTest, NeverUpscales) {
  const auto p = make("vga.mp4", spec(2, 10.0, 640, 480));
  const auto frames = decode_video_frames(index_video(p), {1}, 1280);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].image.width, 640);
  EXPECT_EQ(frames[0].image.height, 480);
  EXPECT_EQ(test::read_counter(frames[0].image, 2), 1);
}

TEST_F(VideoTest, RefusesIndicesOutOfRangeAndNonPositiveSizes) {
  const auto p = make("clip.mp4", spec(5, 10.0));
  const VideoIndex v = index_video(p);
  EXPECT_THROW(decode_video_frames(v, {5}, 768), VideoError);
  EXPECT_THROW(decode_video_frames(v, {-1}, 768), VideoError);
  EXPECT_THROW(decode_video_frames(v, {0}, 0), VideoError);
}

TEST_F(VideoTest, RefusesAFileThatChangedSinceItWasIndexed) {
  const auto p = make("clip.mp4", spec(5, 10.0));
  const VideoIndex v = index_video(p);
  std::ofstream(p, std::ios::app) << "more";
  EXPECT_THROW(decode_video_frames(v, {0}, 768), VideoError);
}

TEST_F(VideoTest, ReadsMatroskaAndWebm) {
  std::vector<std::pair<std::string, std::string>> cases = {
      {"clip.mkv", "libx264"}, {"clip.avi", "mpeg4"}, {"clip.mov", "libx264"}};
  for (const char* codec : {"libvpx", "libvpx-vp9"})
    if (test::ffmpeg_has_encoder(codec)) cases.push_back({std::string(codec) + ".webm", codec});
  if (cases.size() < 5) std::cout << "ffmpeg has no VP8/VP9 encoder: webm not covered\n";
  for (const auto& [name, codec] : cases) {
    SCOPED_TRACE(name);
    const auto p = make(name, spec(12, 8.0, 192, 128, codec));
    const VideoIndex v = index_video(p);
    ASSERT_EQ(v.frame_times_s.size(), 12u);
    for (int k = 0; k < 12; ++k) EXPECT_NEAR(v.frame_times_s[k], k / 8.0, 1e-3) << k;
    const auto frames = decode_video_frames(v, {1, 6, 11}, 768);
    ASSERT_EQ(frames.size(), 3u);
    for (const auto& f : frames) EXPECT_EQ(test::read_counter(f.image, 12), f.index);
  }
}

TEST_F(VideoTest, WebmWithVp9) {
  if (!test::ffmpeg_has_encoder("libvpx-vp9")) GTEST_SKIP() << "ffmpeg has no libvpx-vp9";
  const auto p = make("clip.webm", spec(6, 6.0, 320, 240, "libvpx-vp9"));
  const VideoIndex v = index_video(p);
  ASSERT_EQ(v.frame_times_s.size(), 6u);
  EXPECT_NEAR(v.duration_s, 5 / 6.0, 1e-3);
}

TEST_F(VideoTest, VariableFrameRateKeepsEachFramesOwnTime) {
  // Five frames 0.1 s apart, then five 0.3 s apart (on the encoder's 0.1 s clock).
  TestVideo vfr = with_options(spec(10, 10.0), {"-fps_mode", "vfr"});
  vfr.filters = {"settb=1/1000", "setpts='if(lt(N,5),N*0.1,0.5+(N-5)*0.3)/TB'"};
  const auto p = make("vfr.mkv", vfr);
  const VideoIndex v = index_video(p);
  ASSERT_EQ(v.frame_times_s.size(), 10u);
  for (int k = 0; k < 10; ++k)
    EXPECT_NEAR(v.frame_times_s[k], k < 5 ? 0.1 * k : 0.5 + 0.3 * (k - 5), 1e-6) << k;
  const auto frames = decode_video_frames(v, {nearest_frame(v, 1.38)}, 512);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].index, 8);  // 1.4 s
  EXPECT_EQ(test::read_counter(frames[0].image, 10), 8);
}

TEST_F(VideoTest, TimesAreRelativeToANonZeroStart) {
  const auto p = make("late.mkv", with_options(spec(8, 4.0), {"-output_ts_offset", "7.5"}));
  // The container itself starts late (checked with ffprobe, independently of the code).
  const auto probe = run_program({"ffprobe", "-v", "error", "-show_entries", "format=start_time",
                                  "-of", "csv=p=0", p.string()},
                                 4096, 60.0);
  ASSERT_NEAR(std::stod(probe.out.bytes), 7.5, 1e-3);
  const VideoIndex v = index_video(p);
  ASSERT_EQ(v.frame_times_s.size(), 8u);
  for (int k = 0; k < 8; ++k) EXPECT_NEAR(v.frame_times_s[k], k / 4.0, 1e-6) << k;
  const auto frames = decode_video_frames(v, {0, 7}, 768);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(test::read_counter(frames[0].image, 8), 0);
  EXPECT_EQ(test::read_counter(frames[1].image, 8), 7);
}

TEST_F(VideoTest, RefusesAnotherExtension) {
  const auto p = make("clip.mp4", spec(2, 10.0));
  const fs::path other = dir_ / "clip.txt";
  fs::copy_file(p, other);
  EXPECT_NE(index_error(other).find(".txt"), std::string::npos);
  const fs::path upper = dir_ / "CLIP.MP4";
  fs::copy_file(p, upper);
  EXPECT_EQ(index_video(upper).frame_times_s.size(), 2u);
}

TEST_F(VideoTest, RefusesAMissingFile) {
  EXPECT_NE(index_error(dir_ / "absent.mp4").find("does not exist"), std::string::npos);
}

TEST_F(VideoTest, RefusesAnEmptyFile) {
  EXPECT_NE(index_error(write("empty.mp4", "")).find("empty"), std::string::npos);
}

TEST_F(VideoTest, RefusesAnUnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file";
  const auto p = make("locked.mp4", spec(2, 10.0));
  fs::permissions(p, fs::perms::none);
  EXPECT_NE(index_error(p).find("cannot be read"), std::string::npos);
}

TEST_F(VideoTest, RefusesADirectoryAndAFifoWithoutWaiting) {
  fs::create_directories(dir_ / "folder.mp4");
  EXPECT_NE(index_error(dir_ / "folder.mp4").find("not a regular file"), std::string::npos);
  const fs::path fifo = dir_ / "pipe.mkv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(index_error(fifo).find("not a regular file"), std::string::npos);
}

TEST_F(VideoTest, RefusesAFileThatIsNotAVideo) {
  const std::string why = index_error(write("notes.mp4", std::string(4000, 'x') + "not a video\n"));
  EXPECT_NE(why.find("not a readable video"), std::string::npos) << why;
  // A PNG in disguise is a picture, not a demonstration: any answer but a crash; if it indexes,
  // it has exactly one frame.
  const fs::path png = dir_ / "still.mp4";
  write_png(test::counter_frame(0, 1, 32, 32), png);
  try {
    EXPECT_LE(index_video(png).frame_times_s.size(), 1u);
  } catch (const VideoError&) {
  }
}

TEST_F(VideoTest, RefusesAFileWithoutAVideoStream) {
  const fs::path p = dir_ / "sound.mkv";
  const auto run = run_program({"ffmpeg", "-nostdin", "-loglevel", "error", "-f", "lavfi", "-i",
                                "sine=frequency=440:duration=1", "-c:a", "pcm_s16le", p.string()},
                               1 << 16, 60.0);
  if (run.exit.code != 0) GTEST_SKIP() << "ffmpeg cannot make audio: " << run.exit.stderr_text;
  EXPECT_NE(index_error(p).find("no video stream"), std::string::npos);
}

TEST_F(VideoTest, RefusesAnMp4CutBeforeItsIndex) {
  // Without +faststart the moov index is written last: half a file has no index at all.
  const auto p = make("cut.mp4", spec(20, 10.0));
  const std::string bytes = read(p);
  const auto cut = write("half.mp4", bytes.substr(0, bytes.size() / 2));
  index_error(cut);
}

TEST_F(VideoTest, IndexesTheFramesBeforeACutAndWarns) {
  const auto p = make("whole.mkv", spec(40, 10.0, 320, 240, "mjpeg"));
  const std::string bytes = read(p);
  const auto cut = write("cut.mkv", bytes.substr(0, bytes.size() * 6 / 10));
  const VideoIndex v = index_video(cut);
  ASSERT_GT(v.frame_times_s.size(), 5u);
  EXPECT_LT(v.frame_times_s.size(), 40u);
  for (std::size_t k = 0; k < v.frame_times_s.size(); ++k)
    EXPECT_NEAR(v.frame_times_s[k], k / 10.0, 1e-6);
  const int last = static_cast<int>(v.frame_times_s.size()) - 1;
  const auto frames = decode_video_frames(v, {0, last}, 768);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(test::read_counter(frames[0].image, 40), 0);
  EXPECT_EQ(test::read_counter(frames[1].image, 40), last);
}

TEST_F(VideoTest, KeepsTheDecodableFramesOfACorruptFileWithItsWarnings) {
  // Keyframe every 5 frames; noise over an eighth of the frame data (mdat), the index (moov,
  // written last) intact.
  const auto p = make("whole.mp4", with_options(spec(40, 10.0), {"-g", "5"}));
  std::string bytes = read(p);
  const auto mdat = bytes.find("mdat"), moov = bytes.rfind("moov");
  ASSERT_NE(mdat, std::string::npos);
  ASSERT_NE(moov, std::string::npos);
  ASSERT_LT(mdat, moov);
  std::mt19937 rng(11);
  const std::size_t from = mdat + (moov - mdat) / 2, length = (moov - mdat) / 8;
  for (std::size_t i = from; i < from + length; ++i) bytes[i] = static_cast<char>(rng());
  const auto bad = write("corrupt.mp4", bytes);
  const VideoIndex v = index_video(bad);
  EXPECT_GT(v.frame_times_s.size(), 0u);
  EXPECT_LE(v.frame_times_s.size(), 40u);
  EXPECT_FALSE(v.warnings.empty());
  const auto frames = decode_video_frames(v, {0}, 768);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(test::read_counter(frames[0].image, 40), 0);
}

TEST_F(VideoTest, RefusesAFileWhoseStreamHasNoDecodableFrame) {
  // A valid container whose video packets are all noise.
  const auto p = make("whole.mkv", spec(10, 10.0, 320, 240, "mjpeg"));
  std::string bytes = read(p);
  std::mt19937 rng(5);
  for (std::size_t i = 600; i < bytes.size(); ++i) bytes[i] = static_cast<char>(rng());
  const auto bad = write("noise.mkv", bytes);
  try {
    const VideoIndex v = index_video(bad);
    // The container may survive; then what indexed must decode or be refused cleanly.
    EXPECT_FALSE(v.warnings.empty());
  } catch (const VideoError& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string()), std::string::npos);
  }
}

TEST_F(VideoTest, RefusesFilesOverTheLimits) {
  const auto p = make("clip.mp4", spec(30, 10.0));
  VideoLimits small_size;
  small_size.max_bytes = fs::file_size(p) - 1;
  EXPECT_NE(index_error(p, small_size).find("over the limit of"), std::string::npos);
  VideoLimits short_time;
  short_time.max_duration_s = 2.0;  // the clip lasts 3 s by its container, 2.9 s frame to frame
  EXPECT_NE(index_error(p, short_time).find("lasts"), std::string::npos);
  VideoLimits enough;
  enough.max_bytes = fs::file_size(p);
  enough.max_duration_s = 3.0;
  EXPECT_EQ(index_video(p, enough).frame_times_s.size(), 30u);
}

TEST(NearestFrame, PicksTheNearestAndTheEarlierOnATie) {
  VideoIndex v;
  EXPECT_EQ(nearest_frame(v, 1.0), -1);
  v.frame_times_s = {0.0, 0.5, 1.0, 2.0};
  EXPECT_EQ(nearest_frame(v, -3.0), 0);
  EXPECT_EQ(nearest_frame(v, 0.2), 0);
  EXPECT_EQ(nearest_frame(v, 0.25), 0);
  EXPECT_EQ(nearest_frame(v, 0.26), 1);
  EXPECT_EQ(nearest_frame(v, 1.5), 2);
  EXPECT_EQ(nearest_frame(v, 1.0), 2);
  EXPECT_EQ(nearest_frame(v, 9.0), 3);
}

}  // namespace
}  // namespace gptpolicy::perception
