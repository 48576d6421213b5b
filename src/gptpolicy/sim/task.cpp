#include "gptpolicy/sim/task.hpp"

#include <algorithm>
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

Eigen::VectorXd to_vec(const json& j) {
  const auto v = j.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

}  // namespace

Task::Task(const json& spec) {
  try {
    id_ = spec.at("id").get<std::string>();
    title_ = spec.value("title", id_);
    instruction_ = spec.at("instruction").get<std::string>();
    for (const auto& b : spec.at("blocks")) {
      BlockSpec s;
      s.name = b.at("name").get<std::string>();
      s.half_size = to_vec(b.at("half_size"));
      s.rgba = to_vec(b.at("rgba"));
      s.mass = b.value("mass", 0.05);
      blocks_.push_back(s);
    }
    placement_ = spec.at("placement");
  } catch (const json::exception& e) {
    throw std::runtime_error("task: " + std::string(e.what()));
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
  const auto range = [&](const char* key) {
    const auto r = placement_.at(key).get<std::vector<double>>();
    return std::uniform_real_distribution<double>(r.at(0), r.at(1));
  };
  auto ux = range("x"), uy = range("y"), uyaw = range("yaw");
  const double sep = placement_.value("min_separation_m", 0.06);
  std::vector<Eigen::Vector2d> placed;
  for (const auto& b : blocks_) {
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

TaskCheck Task::check(SimRobot&) const { return {}; }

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
  return std::make_unique<TabletopTask>(spec);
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
