#include "gptpolicy/sim/human_demonstrator.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "gptpolicy/perception/video.hpp"
#include "gptpolicy/record/video_encoder.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/sim/block_task.hpp"
#include "gptpolicy/sim/renderer.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path fresh(const std::string& name) {
  const auto d =
      fs::temp_directory_path() / ("gptpolicy_human_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

// The T-shape scene with the hand, physics only, reset to seed.
struct Scene {
  std::unique_ptr<Task> task = make_task("arrange_t_shape");
  robot::RobotProfile profile = robot::load_robot_profile("yam");
  std::unique_ptr<SimRobot> robot;
  explicit Scene(std::uint32_t seed, bool cameras = false) {
    SimOptions o;
    o.cameras = cameras;
    robot = std::make_unique<SimRobot>(
        profile,
        task->objects_xml() + human_hand_xml(task->human_graspable(), robot_body_names(profile)),
        o);
    task->reset(*robot, seed);
  }
  Eigen::Vector3d at(const std::string& body) const { return robot->body(body).pose.position; }
  Eigen::Vector3d hand() const { return robot->body(kHumanHandBody).pose.position; }
  std::vector<double> arms() {
    std::vector<double> q;
    for (const auto& m : robot->measure()) {
      for (Eigen::Index i = 0; i < m.joint_pos.size(); ++i) q.push_back(m.joint_pos[i]);
      q.push_back(m.gripper_normalized);
    }
    return q;
  }
};

HandKeyframe key(const Eigen::Vector3d& p, double duration_s, std::string grasp = {},
                 bool release = false) {
  HandKeyframe k;
  k.position = p;
  k.yaw = M_PI;
  k.duration_s = duration_s;
  k.grasp = std::move(grasp);
  k.release = release;
  return k;
}

TEST(HumanDemonstrator, AGraspWeldsOnlyWithinReach) {
  Scene s(1);
  const Eigen::Vector3d red = s.at("red_block");
  const auto start = s.robot->body("red_block").pose;
  HumanScript script;
  // 6 cm beside the block's centre (4 cm from its side), then on it; each followed by a lift.
  const Eigen::Vector3d beside = red + Eigen::Vector3d(0.0, 0.06, 0.0);
  script.keyframes = {key(beside + Eigen::Vector3d(0, 0, 0.1), 1.0),
                      key(beside + Eigen::Vector3d(0, 0, 0.01), 0.6, "red_block"),
                      key(beside + Eigen::Vector3d(0, 0, 0.1), 0.5),
                      key(red + Eigen::Vector3d(0, 0, 0.1), 0.5),
                      key(red, 0.6, "red_block"),
                      key(red + Eigen::Vector3d(0, 0, 0.1), 0.6)};
  HumanHandPlayer player(*s.robot, script, 0.03);
  // Over the first lift the out-of-reach block stays on the table.
  player.advance_to(0.5 + 1.0 + 0.6 + 0.5);
  EXPECT_NEAR(s.at("red_block").z(), red.z(), 0.002);
  EXPECT_TRUE(player.held().empty());
  player.advance_to(0.5 + 1.0 + 0.6 + 0.5 + 0.5 + 0.6 + 0.6);
  EXPECT_NEAR(s.at("red_block").z(), red.z() + 0.1, 0.003);
  ASSERT_EQ(player.held(), std::vector<std::string>{"red_block"});
  ASSERT_EQ(player.events().size(), 2u);
  EXPECT_FALSE(player.events()[0].taken);
  EXPECT_NE(player.events()[0].why.find("out of reach"), std::string::npos);
  // Measured to the block's surface (its seeded yaw brings a corner nearer), not its centre.
  const Eigen::Vector3d local = start.inverse().transform(beside + Eigen::Vector3d(0, 0, 0.01));
  Eigen::Vector3d half;
  for (const auto& b : dynamic_cast<const BlockArrangementTask&>(*s.task).blocks())
    if (b.name == "red_block") half = b.half_size;
  EXPECT_NEAR(player.events()[0].distance_m, (local - local.cwiseMax(-half).cwiseMin(half)).norm(),
              0.003);
  EXPECT_GT(player.events()[0].distance_m, 0.03);
  EXPECT_TRUE(player.events()[1].taken);
}

// A slab (a box 18 x 8 x 2 cm) on the table with the hand, which does not touch it, so only the
// reach decides; a large visual-only sphere round it must not count as its surface.
struct SlabScene {
  std::unique_ptr<SimRobot> robot;
  SlabScene() {
    const auto profile = robot::load_robot_profile("yam");
    auto exclude = robot_body_names(profile);
    exclude.push_back("slab");
    const std::string slab =
        "<body name=\"slab\" pos=\"0.35 0 0.0102\"><freejoint/>"
        "<geom type=\"box\" size=\"0.09 0.04 0.01\" mass=\"0.05\"/>"
        "<geom type=\"sphere\" size=\"0.2\" contype=\"0\" conaffinity=\"0\" mass=\"0.001\"/>"
        "</body>\n";
    SimOptions o;
    o.cameras = false;
    robot = std::make_unique<SimRobot>(profile, slab + human_hand_xml({"slab"}, exclude), o);
    robot->hold(0.3);
  }
  Eigen::Vector3d at() const { return robot->body("slab").pose.position; }
};

TEST(HumanDemonstrator, AGraspOnTheBodysSurfaceFarFromItsOriginTakesAndOneOffItMisses) {
  for (const double above_surface : {0.0, 0.035}) {
    SlabScene s;
    const Eigen::Vector3d start = s.at();
    // On the top face 7 cm along the slab from its centre (beyond the reach of the origin).
    const Eigen::Vector3d grasp = start + Eigen::Vector3d(0.07, 0.0, 0.01 + above_surface);
    HumanScript script;
    script.keyframes = {key(grasp + Eigen::Vector3d(0, 0, 0.1), 1.0), key(grasp, 0.6, "slab"),
                        key(grasp + Eigen::Vector3d(0, 0, 0.1), 0.6)};
    HumanHandPlayer player(*s.robot, script, 0.03);
    player.advance_to(0.5 + 1.0 + 0.6 + 0.6);
    ASSERT_EQ(player.events().size(), 1u) << above_surface;
    const auto& e = player.events()[0];
    EXPECT_NEAR(e.distance_m, above_surface, 0.002);
    if (above_surface == 0.0) {
      EXPECT_TRUE(e.taken) << e.why;
      EXPECT_NEAR(s.at().z(), start.z() + 0.1, 0.005);
    } else {
      EXPECT_FALSE(e.taken);
      EXPECT_NE(e.why.find("out of reach"), std::string::npos) << e.why;
      EXPECT_NEAR(s.at().z(), start.z(), 0.002);
    }
  }
}

TEST(HumanDemonstrator, TheCarriedBlockMovesWithTheHandAndStaysWhereReleased) {
  Scene s(2);
  const Eigen::Vector3d red = s.at("red_block");
  const Eigen::Vector3d place(0.3, -0.02, red.z() + 0.001);
  HumanScript script;
  script.keyframes = {key(red + Eigen::Vector3d(0, 0, 0.1), 1.0),
                      key(red, 0.6, "red_block"),
                      key(red + Eigen::Vector3d(0, 0, 0.12), 0.6),
                      key(place + Eigen::Vector3d(0, 0, 0.12), 1.0),
                      key(place, 0.6, "", true),
                      key(place + Eigen::Vector3d(0, 0, 0.12), 0.6)};
  HumanHandPlayer player(*s.robot, script, 0.03);
  player.advance_to(0.5 + 1.0 + 0.6);
  const Eigen::Vector3d offset = s.at("red_block") - s.hand();
  // All through the carry the block keeps its place in the hand (a few mm of lag at most).
  for (double t : {2.3, 2.8, 3.2, 3.7}) {
    player.advance_to(t);
    EXPECT_LT((s.at("red_block") - s.hand() - offset).norm(), 0.006) << t;
  }
  player.advance_to(0.5 + 1.0 + 0.6 + 0.6 + 1.0 + 0.6 + 0.6);
  EXPECT_TRUE(player.held().empty());
  const Eigen::Vector3d released = s.at("red_block");
  EXPECT_LT((released.head<2>() - place.head<2>()).norm(), 0.004);
  EXPECT_NEAR(released.z(), 0.02, 0.002);
  EXPECT_GT(s.hand().z(), released.z() + 0.1);  // the hand is up and gone
  player.advance_to(player.duration_s());
  EXPECT_LT((s.at("red_block") - released).norm(), 0.001);
}

TEST(HumanDemonstrator, TheBlocksScriptPlacesEveryBlockInItsSlotAndTheArmsStayStill) {
  Scene s(1000);
  const auto& blocks = dynamic_cast<const BlockArrangementTask&>(*s.task).blocks();
  EXPECT_EQ(s.task->human_graspable().size(), blocks.size());
  HumanHandPlayer player(*s.robot, s.task->human_script(*s.robot, 1000), 0.03);
  EXPECT_GE(player.duration_s(), 10.0);
  EXPECT_LE(player.duration_s(), 30.0);
  const std::vector<double> q0 = s.arms();
  double worst = 0.0;
  for (double t = 0.0; t <= player.duration_s(); t += 0.25) {
    player.advance_to(t);
    const auto q = s.arms();
    for (std::size_t i = 0; i < q.size(); ++i) worst = std::max(worst, std::abs(q[i] - q0[i]));
  }
  EXPECT_LT(worst, 1e-9);
  for (const auto& b : blocks) {
    const auto p = s.at(b.name);
    EXPECT_LT((p.head<2>() - b.target->head<2>()).norm(), 0.01) << b.name;
    EXPECT_NEAR(p.z(), b.half_size.z(), 0.003) << b.name;
  }
  EXPECT_TRUE(s.task->check(*s.robot).success) << s.task->check(*s.robot).details.dump();
  int taken = 0;
  for (const auto& e : player.events()) taken += e.taken;
  EXPECT_EQ(taken, static_cast<int>(blocks.size()));
}

TEST(HumanDemonstrator, AMalformedScriptIsRefusedNamingTheKeyframe) {
  Scene s(1);
  HumanScript script;
  script.keyframes = {key({0.3, 0, 0.1}, 1.0), key({0.3, 0, 0.1}, 0.0)};
  try {
    HumanHandPlayer player(*s.robot, script, 0.03);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("keyframes[1].duration_s"), std::string::npos) << e.what();
  }
  script.keyframes = {key({NAN, 0, 0.1}, 1.0)};
  EXPECT_THROW(HumanHandPlayer(*s.robot, script, 0.03), std::runtime_error);
  EXPECT_THROW(HumanHandPlayer(*s.robot, HumanScript{}, 0.03), std::runtime_error);
}

// What the CLI passes (cli::human_video_encoder): record's H.264 encoder.
HumanDemoOptions encoding_options() {
  HumanDemoOptions o;
  o.encode_video = [](const std::vector<fs::path>& jpegs, double fps, const fs::path& out) {
    const auto v = record::encode_video(jpegs, fps, out);
    return v.ok ? std::string() : v.error;
  };
  return o;
}

TEST(HumanDemonstrator, ATaskWithoutAHumanDemoIsRefusedAndNothingIsWritten) {
  const auto task = make_task("tabletop");
  EXPECT_FALSE(task->has_human_demo());
  const fs::path dir = fresh("none");
  EXPECT_THROW(render_human_demo(*task, robot::load_robot_profile("yam"), encoding_options(), dir),
               std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir));
}

TEST(HumanDemonstrator, WithoutAVideoEncoderNothingIsRenderedOrWritten) {
  const auto task = make_task("arrange_t_shape");
  const fs::path dir = fresh("no-encoder");
  try {
    render_human_demo(*task, robot::load_robot_profile("yam"), HumanDemoOptions{}, dir);
    ADD_FAILURE() << "rendered without an encoder";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no video encoder"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir));
}

// Skin-coloured: reddish with green about 0.45-0.76 of red (the table's wood is above 0.8, the
// red block and the orange pads below, the yellow block has almost no blue).
bool skin(const perception::Image& im, int x, int y) {
  const auto* p = &im.rgb[(static_cast<std::size_t>(y) * im.width + x) * 3];
  const double r = p[0], g = p[1], b = p[2];
  return r > 90 && g > 0.45 * r && g < 0.76 * r && b < g && b > 0.35 * r;
}

int skin_pixels(const perception::Image& im, const Eigen::Vector2d& centre, int half) {
  int n = 0;
  for (int y = std::max(0, static_cast<int>(centre.y()) - half);
       y < std::min(im.height, static_cast<int>(centre.y()) + half); ++y)
    for (int x = std::max(0, static_cast<int>(centre.x()) - half);
         x < std::min(im.width, static_cast<int>(centre.x()) + half); ++x)
      n += skin(im, x, y);
  return n;
}

TEST(HumanDemonstrator, TheVideoDecodesShowsTheHandAndNoRobotMotion) {
  const auto task = make_task("arrange_t_shape");
  const auto profile = robot::load_robot_profile("yam");
  HumanDemoOptions o = encoding_options();
  o.seed = 1000;
  o.fps = 4;
  const fs::path dir = fresh("video");
  const HumanDemoResult r = render_human_demo(*task, profile, o, dir);
  for (const char* f : {"human.mp4", "human.json", "stages.json"})
    EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
  EXPECT_FALSE(fs::exists(dir / ".parts"));
  const auto probe = record::probe_video(dir / "human.mp4");
  ASSERT_TRUE(probe.ok) << probe.error;
  EXPECT_EQ(probe.codec, "h264");
  EXPECT_EQ(probe.width, 640);
  EXPECT_EQ(probe.height, 480);
  const json manifest = read_json(dir / "human.json");
  EXPECT_EQ(probe.frames, manifest["frames"].get<int>());
  EXPECT_GE(probe.duration_s, 10.0);
  EXPECT_LE(probe.duration_s, 30.0);
  EXPECT_EQ(manifest["task"], "arrange_t_shape");
  EXPECT_EQ(manifest["seed"], 1000);
  EXPECT_EQ(manifest["grasped"].size(), 5u);
  EXPECT_TRUE(manifest["warnings"].empty()) << manifest.dump();
  EXPECT_LT(manifest["arm_joint_travel_rad"].get<double>(), 1e-9);
  const json stages = read_json(dir / "stages.json");
  ASSERT_TRUE(stages.is_array());
  ASSERT_GE(stages.size(), 10u);
  EXPECT_TRUE(stages[0].contains("t_s") && stages[0].contains("tool") &&
              stages[0].contains("note"));

  // The same scene again, to know where the hand and the arms are in the camera's image.
  Scene s(1000, false);
  HumanHandPlayer player(*s.robot, task->human_script(*s.robot, 1000), o.grasp_reach_m);
  Renderer renderer(s.robot->model(), 640, 480);
  const int cam = mj_name2id(s.robot->model(), mjOBJ_CAMERA, kHumanViewCamera);
  ASSERT_GE(cam, 0);
  const auto model = renderer.camera_model(s.robot->data(), cam);
  // The first grasp: the hand is on the red block, far from its rest pose.
  double grasp_t = -1;
  for (const auto& g : manifest["grasps"])
    if (g["action"] == "grasp") {
      grasp_t = g["t_s"].get<double>();
      break;
    }
  ASSERT_GT(grasp_t, 0);
  player.advance_to(grasp_t);
  const auto hand_px = model.project(s.hand() + Eigen::Vector3d(0, 0, 0.035));
  ASSERT_TRUE(hand_px.has_value());

  const auto index = perception::index_video(dir / "human.mp4");
  const int at_grasp = perception::nearest_frame(index, grasp_t);
  const int last = static_cast<int>(index.frame_times_s.size()) - 1;
  const auto frames = perception::decode_video_frames(index, {0, at_grasp, last}, 640);
  ASSERT_EQ(frames.size(), 3u);
  const int with_hand = skin_pixels(frames[1].image, *hand_px, 25);
  const int without = skin_pixels(frames[0].image, *hand_px, 25);
  EXPECT_GT(with_hand, 600) << "skin pixels where the hand is: " << with_hand;
  EXPECT_LT(without * 5, with_hand) << "skin pixels there before the hand came: " << without;

  // The arms' image: a window around every arm body is the same at the start and the end.
  const mjModel* m = s.robot->model();
  double diff = 0.0;
  int values = 0;
  for (const auto& name : robot_body_names(profile)) {
    const int b = mj_name2id(m, mjOBJ_BODY, name.c_str());
    ASSERT_GE(b, 0) << name;
    const auto px = model.project(Eigen::Vector3d(s.robot->data()->xpos + 3 * b));
    ASSERT_TRUE(px.has_value()) << name;
    for (int y = static_cast<int>(px->y()) - 6; y <= static_cast<int>(px->y()) + 6; ++y)
      for (int x = static_cast<int>(px->x()) - 6; x <= static_cast<int>(px->x()) + 6; ++x) {
        if (x < 0 || y < 0 || x >= 640 || y >= 480) continue;
        for (int c = 0; c < 3; ++c) {
          const std::size_t i = (static_cast<std::size_t>(y) * 640 + x) * 3 + c;
          diff += std::abs(frames[0].image.rgb[i] - frames[2].image.rgb[i]);
          ++values;
        }
      }
  }
  ASSERT_GT(values, 1000);
  EXPECT_LT(diff / values, 2.0) << "mean difference around the arms, first to last frame";
  fs::remove_all(dir);
}

TEST(HumanDemonstrator, AnExistingNonEmptyDirectoryIsRefused) {
  const auto task = make_task("arrange_t_shape");
  const fs::path dir = fresh("busy");
  fs::create_directories(dir);
  std::ofstream(dir / "keep.txt") << "x";
  EXPECT_THROW(render_human_demo(*task, robot::load_robot_profile("yam"), encoding_options(), dir),
               std::invalid_argument);
  EXPECT_TRUE(fs::is_regular_file(dir / "keep.txt"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::sim
