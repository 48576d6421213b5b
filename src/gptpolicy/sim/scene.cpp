#include "gptpolicy/sim/scene.hpp"

#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/sim/simulator_error.hpp"

namespace gptpolicy::sim {
namespace {

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("scene: cannot open " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  for (size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size()))
    s.replace(pos, from.size(), to);
}

// Blocks of an arm template, keyed by the section named in "<!-- gptpolicy:NAME -->".
std::map<std::string, std::string> sections(const std::string& text, const std::string& origin) {
  std::map<std::string, std::string> out;
  const std::string open = "<!-- gptpolicy:";
  size_t pos = text.find(open);
  if (pos == std::string::npos) throw std::runtime_error("scene: " + origin + " has no sections");
  while (pos != std::string::npos) {
    const size_t name_end = text.find(" -->", pos);
    const std::string name = text.substr(pos + open.size(), name_end - pos - open.size());
    const size_t body = name_end + 4;
    const size_t next = text.find(open, body);
    out[name] = text.substr(body, next == std::string::npos ? std::string::npos : next - body);
    pos = next;
  }
  return out;
}

std::string fmt(double v) {
  std::ostringstream ss;
  ss.precision(12);
  ss << v;
  return ss.str();
}

}  // namespace

std::string build_scene_xml(const robot::RobotProfile& profile, const std::string& objects_xml,
                            const std::string& scene) {
  if (profile.mjcf.empty())
    throw std::runtime_error("scene: robot profile " + profile.name + " names no \"mjcf\"");
  std::string xml = read_text(asset_dir() / "scenes" / (scene + ".xml"));
  const auto arm = sections(read_text(profile.mjcf), profile.mjcf.string());
  std::string bodies;
  std::map<std::string, std::string> blocks;
  for (size_t i = 0; i < profile.arms.size(); ++i) {
    const auto& mount = profile.arms[i];
    // On a mobile body the arms hang from its attach body, placed where the URDF says.
    const auto& p = profile.body ? profile.body->mount_in_attach[i] : mount.base_in_world;
    const std::string pos =
        fmt(p.position.x()) + " " + fmt(p.position.y()) + " " + fmt(p.position.z());
    const auto& q = p.orientation;
    const std::string quat = fmt(q.w()) + " " + fmt(q.x()) + " " + fmt(q.y()) + " " + fmt(q.z());
    for (const auto& [name, text] : arm) {
      std::string t = text;
      replace_all(t, "{arm}", mount.name);
      replace_all(t, "{pos}", pos);
      replace_all(t, "{quat}", quat);
      if (name == "worldbody")
        bodies += t;
      else
        blocks[name] += t;
    }
  }
  if (profile.body) {
    // The body template holds the arms at its own marker; the body goes where arms would.
    // Its "gptpolicy:arms" marker splits its worldbody: what comes before, the arms, the rest.
    const auto body = sections(read_text(profile.body->mjcf), profile.body->mjcf.string());
    if (!body.count("worldbody") || !body.count("arms"))
      throw std::runtime_error("scene: body template " + profile.body->mjcf.string() +
                               " needs a worldbody section with a gptpolicy:arms marker");
    for (const auto& [name, text] : body)
      if (name != "worldbody" && name != "arms") blocks[name] = text + blocks[name];
    bodies = body.at("worldbody") + bodies + body.at("arms");
  }
  std::string extra;
  for (const auto& [name, text] : blocks) extra += "<" + name + ">\n" + text + "</" + name + ">\n";
  for (const auto& [marker, text] :
       {std::pair<std::string, std::string>{"<!-- gptpolicy:arms -->", bodies},
        {"<!-- gptpolicy:objects -->", objects_xml},
        {"<!-- gptpolicy:sections -->", extra}}) {
    const size_t at = xml.find(marker);
    if (at == std::string::npos)
      throw std::runtime_error("scene: template " + scene + ".xml lacks " + marker);
    xml.replace(at, marker.size(), text);
  }
  return xml;
}

std::shared_ptr<SimModel> SimModel::from_xml(const std::string& xml) {
  install_mujoco_handlers();
  // mjVFS holds 2000 file names of 1000 bytes: 2 MB, too large for the stack.
  auto vfs_deleter = [](mjVFS* v) {
    mj_deleteVFS(v);
    delete v;
  };
  std::unique_ptr<mjVFS, decltype(vfs_deleter)> vfs(new mjVFS, vfs_deleter);
  mj_defaultVFS(vfs.get());
  const char* name = "scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("scene: MuJoCo VFS is full");
  const int i = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[i], xml.data(), xml.size());
  char error[1024] = {0};
  mjModel* m = mj_loadXML(name, vfs.get(), error, sizeof error);
  if (!m)
    throw std::runtime_error(std::string("scene: MuJoCo could not compile the scene: ") + error);
  // Owned from here, so that a throwing constructor cannot leak it.
  std::unique_ptr<mjModel, void (*)(mjModel*)> owned(m, mj_deleteModel);
  auto model = std::shared_ptr<SimModel>(new SimModel(owned.get()));
  owned.release();
  return model;
}

SimModel::~SimModel() { mj_deleteModel(model_); }

}  // namespace gptpolicy::sim
