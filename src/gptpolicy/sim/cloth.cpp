#include "gptpolicy/sim/cloth.hpp"

#include <cstdio>
#include <set>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"

namespace gptpolicy::sim {
namespace {

using nlohmann::json;

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// "a b c" from numbers; a solref/solimp string must hold 2 or 3..5 finite numbers.
std::string numbers_text(const Eigen::VectorXd& v) {
  std::string s;
  for (int i = 0; i < v.size(); ++i) s += (i ? " " : "") + num(v[i]);
  return s;
}

}  // namespace

ClothSpec parse_cloth_spec(const json& obj, const std::string& path) {
  static const std::set<std::string> known = {
      "$comment",       "name",         "count",         "spacing_m",
      "node_radius_m",  "node_mass_kg", "joint_damping", "joint_stiffness",
      "friction",       "rgba",         "solref",        "solimp",
      "skin_inflate_m", "wrinkle_rad",  "condim",        "priority"};
  TaskSpecReader r;
  ClothSpec s;
  try {
    r.field = path.substr(0, path.size() - 1);
    if (!obj.is_object()) throw std::runtime_error("is not an object");
    for (const auto& [key, value] : obj.items()) {
      r.field = path + key;
      if (!known.count(key)) throw std::runtime_error("is not a cloth field");
    }
    if (obj.contains("name")) s.name = r.text(obj, path, "name");
    if (obj.contains("count")) {
      r.field = path + "count";
      const json& c = obj["count"];
      if (!c.is_number_integer() || c.get<long long>() < 3 || c.get<long long>() > 15 ||
          c.get<long long>() % 2 == 0)
        throw std::runtime_error("must be an odd integer in [3, 15]");
      s.count = static_cast<int>(c.get<long long>());
    }
    s.spacing_m = r.positive_or(obj, path, "spacing_m", s.spacing_m);
    s.node_radius_m = r.positive_or(obj, path, "node_radius_m", s.node_radius_m);
    s.node_mass_kg = r.positive_or(obj, path, "node_mass_kg", s.node_mass_kg);
    s.joint_damping = r.number_or(obj, path, "joint_damping", s.joint_damping);
    s.joint_stiffness = r.number_or(obj, path, "joint_stiffness", s.joint_stiffness);
    s.skin_inflate_m = r.number_or(obj, path, "skin_inflate_m", s.skin_inflate_m);
    s.wrinkle_rad = r.number_or(obj, path, "wrinkle_rad", s.wrinkle_rad);
    if (s.joint_damping < 0 || s.joint_stiffness < 0 || s.wrinkle_rad < 0 || s.wrinkle_rad > 1)
      throw std::runtime_error("damping and stiffness must be >= 0, wrinkle_rad in [0, 1]");
    if (obj.contains("condim")) {
      r.field = path + "condim";
      const json& c = obj["condim"];
      if (!c.is_number_integer() || (c.get<long long>() != 1 && c.get<long long>() != 3 &&
                                     c.get<long long>() != 4 && c.get<long long>() != 6))
        throw std::runtime_error("must be 1, 3, 4 or 6");
      s.condim = static_cast<int>(c.get<long long>());
    }
    if (obj.contains("priority")) {
      r.field = path + "priority";
      const json& c = obj["priority"];
      if (!c.is_number_integer() || c.get<long long>() < 0 || c.get<long long>() > 10)
        throw std::runtime_error("must be an integer in [0, 10]");
      s.priority = static_cast<int>(c.get<long long>());
    }
    if (obj.contains("friction")) {
      const auto f = r.numbers(obj, path, "friction", 3);
      for (int i = 0; i < 3; ++i) s.friction[i] = f[i];
    }
    if (obj.contains("rgba")) {
      const auto c = r.numbers(obj, path, "rgba", 4);
      for (int i = 0; i < 4; ++i) s.rgba[i] = c[i];
    }
    if (obj.contains("solref")) s.solref = numbers_text(r.numbers(obj, path, "solref", 2));
    if (obj.contains("solimp")) s.solimp = numbers_text(r.numbers(obj, path, "solimp", 0));
  } catch (const std::exception& e) {
    r.fail(e);
  }
  return s;
}

std::string cloth_node_name(const ClothSpec& spec, int i, int j) {
  return spec.name + "B" + std::to_string(i) + "_" + std::to_string(j);
}

std::string cloth_root_name(const ClothSpec& spec) {
  return cloth_node_name(spec, spec.count / 2, spec.count / 2);
}

std::string cloth_xml(const ClothSpec& s) {
  const std::string rgba =
      num(s.rgba[0]) + " " + num(s.rgba[1]) + " " + num(s.rgba[2]) + " " + num(s.rgba[3]);
  std::ostringstream x;
  x << "<body name=\"" << cloth_root_name(s) << "\" pos=\"0 0 " << num(s.node_radius_m) << "\">\n"
    << "  <freejoint name=\"" << s.name << "_root\"/>\n"
    << "  <composite prefix=\"" << s.name << "\" type=\"cloth\" count=\"" << s.count << " "
    << s.count << " 1\" spacing=\"" << num(s.spacing_m) << "\" flatinertia=\"0.01\">\n"
    << "    <joint kind=\"main\" damping=\"" << num(s.joint_damping) << "\" stiffness=\""
    << num(s.joint_stiffness) << "\"/>\n"
    << "    <skin texcoord=\"false\" inflate=\"" << num(s.skin_inflate_m)
    << "\" subgrid=\"2\" rgba=\"" << rgba << "\"/>\n"
    << "    <geom type=\"sphere\" size=\"" << num(s.node_radius_m) << "\" rgba=\"" << rgba
    << "\" mass=\"" << num(s.node_mass_kg) << "\" friction=\"" << num(s.friction[0]) << " "
    << num(s.friction[1]) << " " << num(s.friction[2]) << "\" solref=\"" << s.solref
    << "\" solimp=\"" << s.solimp << "\" condim=\"" << s.condim << "\" priority=\"" << s.priority
    << "\"/>\n"
    << "  </composite>\n"
    << "</body>\n";
  return x.str();
}

std::vector<int> cloth_node_bodies(const mjModel* m, const ClothSpec& s) {
  std::vector<int> ids;
  ids.reserve(static_cast<std::size_t>(s.count * s.count));
  for (int i = 0; i < s.count; ++i)
    for (int j = 0; j < s.count; ++j) {
      const std::string n = cloth_node_name(s, i, j);
      const int id = mj_name2id(m, mjOBJ_BODY, n.c_str());
      if (id < 0) throw std::runtime_error("cloth: the model has no body " + n);
      ids.push_back(id);
    }
  return ids;
}

void place_cloth(SimRobot& robot, const ClothSpec& s, const geometry::Pose& pose,
                 std::mt19937& rng) {
  const mjModel* m = robot.model();
  mjData* d = robot.data();
  const auto bodies = cloth_node_bodies(m, s);
  std::uniform_real_distribution<double> wrinkle(-s.wrinkle_rad, s.wrinkle_rad);
  for (const int b : bodies) {
    for (int k = 0; k < m->body_jntnum[b]; ++k) {
      const int j = m->body_jntadr[b] + k;
      const int q = m->jnt_qposadr[j], v = m->jnt_dofadr[j];
      if (m->jnt_type[j] == mjJNT_FREE) {
        d->qpos[q + 0] = pose.position.x();
        d->qpos[q + 1] = pose.position.y();
        d->qpos[q + 2] = pose.position.z() + s.node_radius_m;
        const Eigen::Quaterniond o = pose.orientation.normalized();
        d->qpos[q + 3] = o.w();
        d->qpos[q + 4] = o.x();
        d->qpos[q + 5] = o.y();
        d->qpos[q + 6] = o.z();
        for (int i = 0; i < 6; ++i) d->qvel[v + i] = 0;
      } else {
        d->qpos[q] = s.wrinkle_rad > 0 ? wrinkle(rng) : 0.0;
        d->qvel[v] = 0;
      }
    }
  }
  mj_forward(m, d);
}

std::vector<Eigen::Vector3d> cloth_nodes(SimRobot& robot, const ClothSpec& s) {
  const auto bodies = cloth_node_bodies(robot.model(), s);
  std::vector<Eigen::Vector3d> out;
  out.reserve(bodies.size());
  const mjData* d = robot.data();
  for (const int b : bodies)
    out.emplace_back(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]);
  return out;
}

double cloth_lowest_z(SimRobot& robot, const ClothSpec& s) {
  double low = 1e9;
  for (const auto& p : cloth_nodes(robot, s)) low = std::min(low, p.z());
  return low - s.node_radius_m;
}

}  // namespace gptpolicy::sim
