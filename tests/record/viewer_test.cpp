// viewer.html in headless Chromium, served from the run directory on loopback: every camera's
// video loads and plays (a duration above 0), beside the decisions, the references the model was
// given and the task check; the page asks for nothing outside the run.
#include <gtest/gtest.h>
#include <httplib.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <thread>

#include "gptpolicy/perception/image.hpp"
#include "support/temp_dir.hpp"
#include "gptpolicy/record/run_recorder.hpp"

namespace gptpolicy::record {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

fs::path fresh(const std::string& name) { return test::fresh_temp_dir("viewer_" + name); }

std::vector<std::uint8_t> frame_jpeg(int i, int width, int height) {
  perception::Image im;
  im.width = width;
  im.height = height;
  im.rgb.resize(static_cast<size_t>(width) * height * 3);
  for (size_t k = 0; k < im.rgb.size(); ++k) im.rgb[k] = static_cast<std::uint8_t>(k / 3 + i * 25);
  return perception::encode_jpeg(im);
}

// Serves one directory on 127.0.0.1 and notes every path asked for.
class DirServer {
 public:
  explicit DirServer(const fs::path& dir) {
    server_.set_mount_point("/", dir.string());
    server_.set_logger([this](const httplib::Request& req, const httplib::Response&) {
      std::lock_guard lock(mutex_);
      paths_.insert(req.path);
    });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ~DirServer() {
    server_.stop();
    thread_.join();
  }
  std::string url(const std::string& path) const {
    return "http://127.0.0.1:" + std::to_string(port_) + path;
  }
  std::set<std::string> paths() {
    std::lock_guard lock(mutex_);
    return paths_;
  }

 private:
  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
  std::mutex mutex_;
  std::set<std::string> paths_;
};

std::string attribute(const std::string& tag, const std::string& name) {
  const std::regex re(name + "=\"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(tag, m, re) ? m[1].str() : "";
}

std::string inner_of(const std::string& html, const std::string& id) {
  const auto start = html.find("id=\"" + id + "\"");
  if (start == std::string::npos) return "";
  const auto end = html.find("</section>", start);
  return html.substr(start, end == std::string::npos ? std::string::npos : end - start);
}

TEST(Viewer, EveryCameraVideoLoadsInChromiumBesideTheDecisions) {
  ASSERT_EQ(std::system("command -v chromium > /dev/null"), 0) << "chromium is missing (make deps)";
  const auto dir = fresh("run");
  {
    RunRecorder rec(dir, {{"video_fps", 5.0}}, {});
    rec.reference_text("Target image of the desired final arrangement:");
    rec.reference_image("goal_top", "goal", "top", frame_jpeg(9, 80, 60));
    rec.event({{"type", "episode_start"}, {"step", 0}, {"instruction", "arrange the blocks"}});
    for (int step = 0; step < 2; ++step) {
      rec.frame(step, "top", frame_jpeg(step, 64, 48));
      rec.event({{"type", "decision"},
                 {"step", step},
                 {"raw", "{}"},
                 {"request", {{"name", "move_to"}}}});
      rec.event({{"type", "tool_result"},
                 {"step", step},
                 {"result", {{"status", "executed"}}},
                 {"sim_time_s", 1.0 + step}});
    }
    for (int i = 0; i < 15; ++i) {
      rec.video_frame("top", frame_jpeg(i, 64, 48));
      rec.video_frame("left_wrist", frame_jpeg(i, 48, 32));
    }
    rec.finish({{"outcome", "success"},
                {"outcome_source", "simulator"},
                {"task_check", {{"cube_error_m", 0.0123}}}},
               5.0);
  }
  ASSERT_TRUE(fs::exists(dir / "viewer.html"));

  DirServer server(dir);
  const auto profile = fresh("profile");
  const std::string cmd =
      "chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run "
      "--disable-background-networking --disable-component-update --disable-sync "
      "--user-data-dir=" +
      profile.string() + " --virtual-time-budget=10000 --dump-dom " + server.url("/viewer.html") +
      " > " + dir.string() + "/dom.html 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(dir / "dom.html");
  const std::string html((std::istreambuf_iterator<char>(in)), {});

  // Each camera's video element reached its metadata: the browser decoded the file.
  std::map<std::string, std::string> durations;
  const std::regex video_tag("<video[^>]*>");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), video_tag);
       it != std::sregex_iterator(); ++it) {
    const std::string tag = it->str();
    EXPECT_EQ(attribute(tag, "data-error"), "") << tag;
    durations[attribute(tag, "data-camera")] = attribute(tag, "data-duration");
  }
  ASSERT_EQ(durations.size(), 2u) << html.substr(0, 2000);
  for (const auto& [camera, duration] : durations) {
    ASSERT_FALSE(duration.empty()) << camera << " never loaded";
    EXPECT_NEAR(std::stod(duration), 15 / 5.0, 0.05) << camera;
  }
  // The decisions, the reference image and text, and the task check are on the same page.
  const std::regex section("<section class=\"step\"");
  EXPECT_EQ(std::distance(std::sregex_iterator(html.begin(), html.end(), section),
                          std::sregex_iterator()),
            2);
  const std::string refs = inner_of(html, "references");
  EXPECT_NE(refs.find("data:image/jpeg;base64,"), std::string::npos) << refs;
  EXPECT_NE(refs.find("Target image of the desired final arrangement:"), std::string::npos);
  const std::string check = inner_of(html, "check");
  EXPECT_NE(check.find("0.0123"), std::string::npos) << check;
  EXPECT_NE(check.find("success"), std::string::npos) << check;
  // Nothing but the page and its videos was asked for (the page needs no network).
  for (const auto& p : server.paths())
    EXPECT_TRUE(p == "/viewer.html" || p == "/video/top.mp4" || p == "/video/left_wrist.mp4" ||
                p == "/favicon.ico")
        << p;
  fs::remove_all(dir);
  fs::remove_all(profile);
}

TEST(Viewer, ARunWithoutVideoOrReferencesSaysSo) {
  const auto dir = fresh("empty");
  {
    RunRecorder rec(dir, {}, {});
    rec.finish({{"outcome", "unlabeled"}}, 0.0);
  }
  std::ifstream in(dir / "viewer.html");
  const std::string page((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(page.find("\"videos\":[]"), std::string::npos);
  EXPECT_NE(page.find("\"references\":[]"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::record
