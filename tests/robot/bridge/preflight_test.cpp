// `check --robot-url`'s pre-flight: a served simulator passes every check; a server whose joints,
// TCP, bases or cameras are wrong fails the check that names it, and nothing is moved.
#include "gptpolicy/robot/bridge/preflight.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "robot/bridge/served_robot.hpp"

namespace gptpolicy::robot::bridge {
namespace {

using nlohmann::json;

const PreflightCheck* find(const PreflightReport& r, const std::string& name) {
  for (const auto& c : r.checks)
    if (c.name == name) return &c;
  return nullptr;
}

TEST(Preflight, AServedSimulatorPassesEveryCheckWithoutMoving) {
  sim::SimRobot served(load_robot_profile("arx_x5"), "");
  test::ServingThread serving(served, {});
  const auto before = served.measure()[0].joint_pos;
  auto remote = RemoteRobot::connect(serving.endpoint(), {});
  const auto r = preflight(*remote);
  EXPECT_TRUE(r.ok()) << r.to_json().dump(2);
  for (const char* name : {"protocol", "profile", "state", "joint_limits", "tcp_calibration",
                           "base_calibration", "camera:top", "camera:left_wrist", "camera:right_wrist"})
    EXPECT_TRUE(find(r, name)) << name;
  EXPECT_TRUE(served.measure()[0].joint_pos.isApprox(before, 1e-4)) << "nothing moved";
}

// A scripted server whose state and images are edited by the test.
struct Faulty {
  test::ScriptedServer server;
  std::function<void(json&)> edit_state = [](json&) {};
  std::function<void(perception::Image&)> edit_image = [](perception::Image&) {};
  double clock = 1.0;
  bool frozen = false;
  Faulty() {
    server.on_request([this](Connection& c, const Message& m) {
      if (m.type == "measure") {
        json s = server.state(m.id, clock, clock);
        edit_state(s);
        c.send_text(s.dump());
      } else if (m.type == "hold") {
        clock += m.body["seconds"].get<double>();
        c.send_text(json{{"type", "result"}, {"id", m.id}, {"now_s", clock}}.dump());
      } else if (m.type == "capture") {
        const auto& p = server.profile();
        FramesHeader h;
        std::vector<std::vector<std::uint8_t>> jpegs;
        for (const auto& cam : p.cameras) {
          perception::Image img{p.image_width, p.image_height,
                                std::vector<std::uint8_t>(3u * p.image_width * p.image_height)};
          for (size_t i = 0; i < img.rgb.size(); ++i) img.rgb[i] = static_cast<std::uint8_t>((i / 3 / 7) % 200);
          edit_image(img);
          jpegs.push_back(perception::encode_jpeg(img, 90));
          FrameHeader f;
          f.camera = cam;
          f.width = p.image_width;
          f.height = p.image_height;
          f.capture_s = frozen ? 1.0 : clock;
          f.bytes = jpegs.back().size();
          f.model = perception::pinhole_from_fovy(p.image_width, p.image_height, 1.0);
          f.model.name = cam;
          h.frames.push_back(f);
        }
        h.now_s = clock;
        json j = to_wire(h);
        j["type"] = "result";
        j["id"] = m.id;
        c.send_text(j.dump());
        for (const auto& b : jpegs) c.send_binary(std::string(b.begin(), b.end()));
      }
    });
  }
};

TEST(Preflight, AScriptedGoodServerPassesAndEachFaultFailsItsOwnCheck) {
  {
    Faulty good;
    auto remote = RemoteRobot::connect(good.server.endpoint(), {});
    const auto r = preflight(*remote);
    EXPECT_TRUE(r.ok()) << r.to_json().dump(2);
    // Only questions and a hold in place were asked: no motion, no gripper, no body.
    for (const auto& t : good.server.received())
      EXPECT_TRUE(t == "hello" || t == "measure" || t == "capture" || t == "hold") << t;
  }
  {
    Faulty f;
    f.edit_state = [](json& s) { s["arms"][1]["joint_pos"][2] = 40.0; };
    auto remote = RemoteRobot::connect(f.server.endpoint(), {});
    const auto r = preflight(*remote);
    EXPECT_FALSE(r.ok());
    ASSERT_TRUE(find(r, "joint_limits"));
    EXPECT_FALSE(find(r, "joint_limits")->ok);
    EXPECT_NE(find(r, "joint_limits")->detail.find("right joint 3"), std::string::npos)
        << find(r, "joint_limits")->detail;
  }
  {
    Faulty f;  // a TCP 5 mm off: another tool, or a URDF that is not the server's
    f.edit_state = [](json& s) { s["arms"][0]["tcp"][2] = s["arms"][0]["tcp"][2].get<double>() + 0.005; };
    auto remote = RemoteRobot::connect(f.server.endpoint(), {});
    const auto r = preflight(*remote);
    ASSERT_TRUE(find(r, "tcp_calibration"));
    EXPECT_FALSE(find(r, "tcp_calibration")->ok);
    EXPECT_NE(find(r, "tcp_calibration")->detail.find("left"), std::string::npos);
    EXPECT_TRUE(find(r, "joint_limits")->ok);
  }
  {
    Faulty f;  // the left base 3 cm from where the profile mounts it
    f.edit_state = [](json& s) { s["mounts"][0][0] = s["mounts"][0][0].get<double>() + 0.03; };
    auto remote = RemoteRobot::connect(f.server.endpoint(), {});
    const auto r = preflight(*remote);
    ASSERT_TRUE(find(r, "base_calibration"));
    EXPECT_FALSE(find(r, "base_calibration")->ok);
  }
  {
    Faulty f;
    f.edit_image = [](perception::Image& img) { std::fill(img.rgb.begin(), img.rgb.end(), 0); };
    auto remote = RemoteRobot::connect(f.server.endpoint(), {});
    const auto r = preflight(*remote);
    ASSERT_TRUE(find(r, "camera:top"));
    EXPECT_FALSE(find(r, "camera:top")->ok);
    EXPECT_NE(find(r, "camera:top")->detail.find("blank"), std::string::npos);
  }
  {
    Faulty f;
    f.frozen = true;  // the same capture time twice while time passes
    auto remote = RemoteRobot::connect(f.server.endpoint(), {});
    const auto r = preflight(*remote);
    ASSERT_TRUE(find(r, "camera:left_wrist"));
    EXPECT_FALSE(find(r, "camera:left_wrist")->ok) << r.to_json().dump(2);
  }
}

}  // namespace
}  // namespace gptpolicy::robot::bridge
