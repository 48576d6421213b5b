#include "gptpolicy/sim/task.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/data_paths.hpp"

namespace gptpolicy::sim {
namespace {

using nlohmann::json;

class TabletopTask : public Task {
 public:
  explicit TabletopTask(const json& spec) : Task(spec) {}
};

std::string vec(const Eigen::VectorXd& v) {
  std::ostringstream ss;
  ss.precision(9);
  for (Eigen::Index i = 0; i < v.size(); ++i) ss << (i ? " " : "") << v[i];
  return ss.str();
}

// n finite numbers: the fixed-size vectors of a block spec.
Eigen::VectorXd to_vec(const json& j, size_t n) {
  const auto v = j.get<std::vector<double>>();
  if (v.size() != n) throw std::runtime_error("needs " + std::to_string(n) + " numbers");
  for (double x : v)
    if (!std::isfinite(x)) throw std::runtime_error("holds a number that is not finite");
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// A placement range [low, high], low <= high, both finite.
void check_range(const json& j) {
  const auto r = j.get<std::vector<double>>();
  if (r.size() != 2 || !std::isfinite(r[0]) || !std::isfinite(r[1]) || r[0] > r[1])
    throw std::runtime_error("must be [low, high] with low <= high");
}

}  // namespace

Task::Task(const json& spec) {
  std::string field;  // the field being read, named in the error
  auto at = [&](const json& obj, const std::string& path, const char* key) -> const json& {
    field = path + key;
    if (!obj.is_object() || !obj.contains(key)) throw std::runtime_error("is missing");
    return obj[key];
  };
  try {
    if (!spec.is_object()) throw std::runtime_error("is not an object");
    id_ = at(spec, "", "id").get<std::string>();
    field = "title";
    title_ = spec.value("title", id_);
    instruction_ = at(spec, "", "instruction").get<std::string>();
    const json& blocks = at(spec, "", "blocks");
    if (!blocks.is_array()) throw std::runtime_error("is not an array");
    for (size_t i = 0; i < blocks.size(); ++i) {
      const json& b = blocks[i];
      const std::string where = "blocks[" + std::to_string(i) + "].";
      BlockSpec s;
      s.name = at(b, where, "name").get<std::string>();
      s.half_size = to_vec(at(b, where, "half_size"), 3);
      s.rgba = to_vec(at(b, where, "rgba"), 4);
      field = where + "mass";
      s.mass = b.value("mass", 0.05);
      if (b.contains("target")) s.target = to_vec(at(b, where, "target"), 3);
      field = where + "start";
      s.start = b.value("start", json());
      if (!s.start.is_null() && !s.start.is_object()) throw std::runtime_error("is not an object");
      for (const char* key : {"x", "y"})
        if (s.start.contains(key)) check_range(at(s.start, where + "start.", key));
      blocks_.push_back(s);
    }
    placement_ = at(spec, "", "placement");
    if (!placement_.is_object()) throw std::runtime_error("is not an object");
    for (const char* key : {"x", "y", "yaw"})
      if (placement_.contains(key)) check_range(at(placement_, "placement.", key));
    field = "placement.min_separation_m";
    if (placement_.contains("min_separation_m") && !placement_["min_separation_m"].is_number())
      throw std::runtime_error("is not a number");
    // reset() draws from these: each block needs x and y (its own or the placement's), and yaw.
    for (size_t i = 0; i < blocks_.size(); ++i)
      for (const char* key : {"x", "y"})
        if (!blocks_[i].start.contains(key) && !placement_.contains(key)) {
          field = "blocks[" + std::to_string(i) + "].start." + key;
          throw std::runtime_error("is missing (and placement has none)");
        }
    at(placement_, "placement.", "yaw");
    if (spec.contains("success")) {
      const json& r = at(spec, "", "success");
      SuccessRule rule;
      for (auto [key, value] : {std::pair{"position_tolerance_m", &rule.position_tolerance_m},
                                {"yaw_tolerance_rad", &rule.yaw_tolerance_rad},
                                {"rest_height_tolerance_m", &rule.rest_height_tolerance_m},
                                {"gripper_open_min", &rule.gripper_open_min}}) {
        field = std::string("success.") + key;
        *value = r.value(key, *value);
      }
      success_ = rule;
      for (size_t i = 0; i < blocks_.size(); ++i)
        if (!blocks_[i].target) {
          field = "blocks[" + std::to_string(i) + "].target";
          throw std::runtime_error("is missing (a task with a success rule needs every target)");
        }
    }
  } catch (const std::exception& e) {
    throw std::runtime_error("task: field \"" + field + "\": " + e.what());
  }
}

std::string Task::objects_xml() const {
  std::string xml;
  for (const auto& b : blocks_)
    xml += "<body name=\"" + b.name + "\" pos=\"0.3 0 " + std::to_string(b.half_size.z()) +
           "\"><freejoint name=\"" + b.name + "\"/><geom name=\"" + b.name +
           "\" type=\"box\" size=\"" + vec(b.half_size) + "\" rgba=\"" + vec(b.rgba) +
           "\" mass=\"" + std::to_string(b.mass) +
           "\" friction=\"1 0.01 0.001\" condim=\"4\"/></body>\n";
  return xml;
}

void Task::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  std::mt19937 rng(seed);
  const auto range = [&](const json& region, const char* key) {
    const auto r = (region.is_object() && region.contains(key) ? region : placement_)
                       .at(key)
                       .get<std::vector<double>>();
    return std::uniform_real_distribution<double>(r.at(0), r.at(1));
  };
  auto uyaw = range(placement_, "yaw");
  const double sep = placement_.value("min_separation_m", 0.06);
  std::vector<Eigen::Vector2d> placed;
  for (const auto& b : blocks_) {
    auto ux = range(b.start, "x"), uy = range(b.start, "y");
    Eigen::Vector2d xy;
    int tries = 0;
    do {
      xy = {ux(rng), uy(rng)};
      if (++tries > 10000) throw std::runtime_error("task " + id_ + ": cannot place " + b.name);
    } while (std::any_of(placed.begin(), placed.end(),
                         [&](const Eigen::Vector2d& p) { return (p - xy).norm() < sep; }));
    placed.push_back(xy);
    geometry::Pose pose;
    pose.position = {xy.x(), xy.y(), b.half_size.z() + 1e-4};
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(uyaw(rng), Eigen::Vector3d::UnitZ()));
    robot.set_body_pose(b.name, pose);
  }
  robot.hold(0.2);  // let the blocks rest on the table
}

double block_yaw(const Eigen::Quaterniond& q) {
  const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

double quarter_turn_wrap(double yaw) { return yaw - M_PI / 2 * std::round(yaw / (M_PI / 2)); }

TaskCheck Task::check(SimRobot& robot) const {
  TaskCheck c;
  if (!success_) return c;
  c.has_criterion = true;
  c.success = true;
  json blocks = json::object();
  for (const auto& b : blocks_) {
    const auto truth = robot.body(b.name);
    const Eigen::Vector3d& p = truth.pose.position;
    const double err = (p.head<2>() - b.target->head<2>()).norm();
    const double yaw_err = std::abs(quarter_turn_wrap(block_yaw(truth.pose.orientation) - b.target->z()));
    // Upright: the block's z axis stays vertical.
    const double tilt = std::acos(std::clamp((truth.pose.orientation * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
    const double tilt_err = std::min(tilt, std::abs(M_PI / 2 - tilt));
    const bool resting = std::abs(p.z() - b.half_size.z()) <= success_->rest_height_tolerance_m;
    bool touched = false;
    for (const auto& other : robot.contacts_of(b.name))
      touched = touched || other.rfind("left_", 0) == 0 || other.rfind("right_", 0) == 0;
    const bool ok = err <= success_->position_tolerance_m &&
                    yaw_err <= success_->yaw_tolerance_rad && resting && !touched &&
                    tilt_err < 0.2;
    c.success = c.success && ok;
    blocks[b.name] = {{"position_error_m", err}, {"yaw_error_rad", yaw_err},
                      {"resting", resting}, {"touched_by_robot", touched}, {"ok", ok}};
  }
  json grippers = json::object();
  for (const auto& m : robot.measure()) {
    const bool open = m.gripper_normalized >= success_->gripper_open_min;
    c.success = c.success && open;
    grippers[m.arm] = {{"normalized", m.gripper_normalized}, {"open", open}};
  }
  c.details = {{"blocks", blocks}, {"grippers", grippers}};
  return c;
}

perception::Image Task::render_goal(const robot::RobotProfile& profile, int width,
                                    int height) const {
  SimOptions options;
  options.image_width = width;
  options.image_height = height;
  SimRobot robot(profile, objects_xml(), options);
  for (const auto& b : blocks_) {
    if (!b.target) continue;
    geometry::Pose pose;
    pose.position = {b.target->x(), b.target->y(), b.half_size.z()};
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(b.target->z(), Eigen::Vector3d::UnitZ()));
    robot.set_body_pose(b.name, pose);
  }
  for (const auto& f : robot.capture())
    if (f.camera == "top") return f.image;
  throw std::runtime_error("task " + id_ + ": the scene has no top camera");
}

std::unique_ptr<Task> make_task(const std::string& id) {
  const auto path = asset_dir() / "tasks" / (id + ".json");
  std::ifstream in(path);
  if (!in) {
    std::string known;
    for (const auto& t : task_ids()) known += (known.empty() ? "" : ", ") + t;
    throw std::invalid_argument("unknown task \"" + id + "\"; tasks: " + known);
  }
  const json spec = json::parse(in, nullptr, false);
  if (spec.is_discarded()) throw std::runtime_error("task: " + path.string() + " is not JSON");
  try {
    return std::make_unique<TabletopTask>(spec);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

std::vector<std::string> task_ids() {
  std::vector<std::string> ids;
  const auto dir = asset_dir() / "tasks";
  if (std::filesystem::exists(dir))
    for (const auto& e : std::filesystem::directory_iterator(dir))
      if (e.path().extension() == ".json") ids.push_back(e.path().stem().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace gptpolicy::sim
