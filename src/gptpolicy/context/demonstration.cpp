#include "gptpolicy/context/demonstration.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>

#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

[[noreturn]] void fail(const fs::path& file, const std::string& field, const std::string& why) {
  throw DemoError(file, field, why);
}

// field.key; an empty key is written "" so that every error names a field.
std::string join(const std::string& field, const std::string& key) {
  const std::string k = key.empty() ? "\"\"" : key;
  return field.empty() ? k : field + "." + k;
}

const char* type_name(const json& j) { return j.type_name(); }

// Every key of obj must be one of allowed: a misspelt field is an error, not a silent default.
void only_keys(const json& obj, std::initializer_list<const char*> allowed, const fs::path& file,
               const std::string& field) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool known = false;
    for (const char* a : allowed) known = known || it.key() == a;
    if (!known) fail(file, join(field, it.key()), "unknown field");
  }
}

const json* member(const json& obj, const char* key) {
  const auto it = obj.find(key);
  return it == obj.end() || it->is_null() ? nullptr : &*it;
}

std::string opt_string(const json& obj, const char* key, const fs::path& file,
                       const std::string& field) {
  const json* v = member(obj, key);
  if (!v) return "";
  if (!v->is_string())
    fail(file, join(field, key), std::string("expected a string, got ") + type_name(*v));
  return v->get<std::string>();
}

double number_value(const json& v, const fs::path& file, const std::string& field) {
  if (!v.is_number()) fail(file, field, std::string("expected a number, got ") + type_name(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(file, field, "not a finite number");
  return d;
}

std::optional<double> opt_number(const json& obj, const char* key, const fs::path& file,
                                 const std::string& field) {
  const json* v = member(obj, key);
  if (!v) return std::nullopt;
  return number_value(*v, file, join(field, key));
}

double req_number(const json& obj, const char* key, const fs::path& file,
                  const std::string& field) {
  const auto d = opt_number(obj, key, file, field);
  if (!d) fail(file, join(field, key), "missing");
  return *d;
}

long long integer_value(const json& v, const fs::path& file, const std::string& field) {
  if (v.is_number_unsigned()) {
    if (v.get<std::uint64_t>() > static_cast<std::uint64_t>(LLONG_MAX))
      fail(file, field, "integer out of range");
    return static_cast<long long>(v.get<std::uint64_t>());
  }
  if (!v.is_number_integer())
    fail(file, field, std::string("expected an integer, got ") + type_name(v));
  return v.get<long long>();
}

std::optional<long long> opt_integer(const json& obj, const char* key, const fs::path& file,
                                     const std::string& field) {
  const json* v = member(obj, key);
  if (!v) return std::nullopt;
  return integer_value(*v, file, join(field, key));
}

const json& require_object(const json& v, const fs::path& file, const std::string& field) {
  if (!v.is_object()) fail(file, field, std::string("expected an object, got ") + type_name(v));
  return v;
}

std::vector<double> number_array(const json& v, std::size_t min_size, std::size_t max_size,
                                 const fs::path& file, const std::string& field) {
  if (!v.is_array()) fail(file, field, std::string("expected an array, got ") + type_name(v));
  if (v.size() < min_size || v.size() > max_size)
    fail(file, field,
         "wrong arity: " + std::to_string(v.size()) + " values, expected " +
             (min_size == max_size ? std::to_string(min_size)
                                   : std::to_string(min_size) + " to " + std::to_string(max_size)));
  std::vector<double> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    out.push_back(number_value(v[i], file, field + "[" + std::to_string(i) + "]"));
  return out;
}

std::optional<std::array<double, 7>> opt_pose(const json& obj, const char* key,
                                              const fs::path& file, const std::string& field) {
  const json* v = member(obj, key);
  if (!v) return std::nullopt;
  const auto values = number_array(*v, 7, 7, file, join(field, key));
  std::array<double, 7> pose{};
  std::copy(values.begin(), values.end(), pose.begin());
  return pose;
}

std::optional<std::vector<double>> opt_joints(const json& obj, const char* key,
                                              const fs::path& file, const std::string& field) {
  const json* v = member(obj, key);
  if (!v) return std::nullopt;
  return number_array(*v, 1, kMaxArmJoints, file, join(field, key));
}

std::map<std::string, ArmRecord> parse_arms(const json& obj, const char* key, const fs::path& file,
                                            const std::string& field) {
  std::map<std::string, ArmRecord> arms;
  const json* v = member(obj, key);
  if (!v) return arms;
  const std::string f = join(field, key);
  require_object(*v, file, f);
  for (auto it = v->begin(); it != v->end(); ++it) {
    if (it.key().empty()) fail(file, f, "empty arm name");
    if (it->is_null()) continue;
    arms[it.key()] = parse_arm_record(*it, file, join(f, it.key()));
  }
  return arms;
}

std::map<std::string, std::string> string_map(const json& obj, const char* key,
                                              const fs::path& file, const std::string& field) {
  std::map<std::string, std::string> out;
  const json* v = member(obj, key);
  if (!v) return out;
  const std::string f = join(field, key);
  require_object(*v, file, f);
  for (auto it = v->begin(); it != v->end(); ++it) {
    if (it.key().empty()) fail(file, f, "empty key");
    if (!it->is_string())
      fail(file, join(f, it.key()), std::string("expected a string, got ") + type_name(*it));
    out[it.key()] = it->get<std::string>();
  }
  return out;
}

// A relative path that stays inside the demonstration directory (checked again on disk by load).
void check_image_path(const std::string& p, const fs::path& file, const std::string& field) {
  if (p.empty()) fail(file, field, "empty image path");
  if (p.find('\0') != std::string::npos) fail(file, field, "image path contains a NUL byte");
  const fs::path path(p);
  if (path.is_absolute() || path.has_root_name() || path.has_root_directory())
    fail(file, field, "image path must be relative to the demonstration directory");
  const fs::path norm = path.lexically_normal();
  if (norm.empty() || norm == "." || *norm.begin() == "..")
    fail(file, field, "image path leaves the demonstration directory");
}

ActionSample parse_sample(const json& v, const fs::path& file, const std::string& field) {
  require_object(v, file, field);
  only_keys(v, {"control_sample_index", "video_frame_index", "t_s", "recording_t_s", "arms"}, file,
            field);
  ActionSample s;
  const auto index = opt_integer(v, "control_sample_index", file, field);
  if (!index) fail(file, join(field, "control_sample_index"), "missing");
  s.control_sample_index = static_cast<long>(*index);
  if (auto f = opt_integer(v, "video_frame_index", file, field)) {
    if (*f < 0) fail(file, join(field, "video_frame_index"), "negative");
    s.video_frame_index = static_cast<long>(*f);
  }
  s.t_s = req_number(v, "t_s", file, field);
  s.recording_t_s = opt_number(v, "recording_t_s", file, field);
  s.arms = parse_arms(v, "arms", file, field);
  return s;
}

ActionSegment parse_segment(const json& v, int index, int count, const fs::path& file,
                            const std::string& field) {
  require_object(v, file, field);
  only_keys(v, {"kind", "next_keyframe", "sample_period_s", "samples", "samples_before_sampling"},
            file, field);
  ActionSegment seg;
  seg.kind = opt_string(v, "kind", file, field);
  if (seg.kind.empty()) seg.kind = "recorded_bimanual_segment";
  const auto next = opt_integer(v, "next_keyframe", file, field);
  if (!next) fail(file, join(field, "next_keyframe"), "missing");
  if (*next <= index || *next >= count)
    fail(file, join(field, "next_keyframe"),
         "must name a later keyframe (" + std::to_string(index + 1) + " to " +
             std::to_string(count - 1) + ")");
  seg.next_keyframe = static_cast<int>(*next);
  if (auto p = opt_number(v, "sample_period_s", file, field)) {
    if (*p <= 0) fail(file, join(field, "sample_period_s"), "must be positive");
    seg.sample_period_s = *p;
  }
  if (const json* samples = member(v, "samples")) {
    const std::string f = join(field, "samples");
    if (!samples->is_array())
      fail(file, f, std::string("expected an array, got ") + type_name(*samples));
    for (std::size_t i = 0; i < samples->size(); ++i) {
      const std::string fi = f + "[" + std::to_string(i) + "]";
      seg.samples.push_back(parse_sample((*samples)[i], file, fi));
      if (i > 0 && !(seg.samples[i].t_s > seg.samples[i - 1].t_s))
        fail(file, fi + ".t_s", "sample times must strictly increase");
    }
  }
  const auto before = opt_integer(v, "samples_before_sampling", file, field);
  if (before && (*before < 0 || *before > INT_MAX))
    fail(file, join(field, "samples_before_sampling"), "out of range");
  seg.samples_before_sampling =
      before ? static_cast<int>(*before) : static_cast<int>(seg.samples.size());
  if (seg.samples_before_sampling < static_cast<int>(seg.samples.size()))
    fail(file, join(field, "samples_before_sampling"), "smaller than the number of samples kept");
  return seg;
}

Keyframe parse_keyframe(const json& v, int index, int count,
                        const std::vector<std::string>& cameras, const fs::path& file,
                        const std::string& field) {
  require_object(v, file, field);
  only_keys(v,
            {"t_s", "stage", "subtask", "observation", "result", "roles", "images", "image_times_s",
             "state", "alignment", "action"},
            file, field);
  Keyframe k;
  k.t_s = req_number(v, "t_s", file, field);
  if (k.t_s < 0) fail(file, join(field, "t_s"), "negative time");
  k.stage = opt_string(v, "stage", file, field);
  k.subtask = opt_string(v, "subtask", file, field);
  k.observation = opt_string(v, "observation", file, field);
  k.result = opt_string(v, "result", file, field);
  k.roles = string_map(v, "roles", file, field);
  k.images = string_map(v, "images", file, field);
  if (k.images.empty()) fail(file, join(field, "images"), "a keyframe needs at least one image");
  for (const auto& [camera, path] : k.images) {
    const std::string f = join(join(field, "images"), camera);
    if (!cameras.empty() && std::find(cameras.begin(), cameras.end(), camera) == cameras.end())
      fail(file, f, "camera not listed in cameras");
    check_image_path(path, file, f);
  }
  if (const json* times = member(v, "image_times_s")) {
    const std::string f = join(field, "image_times_s");
    require_object(*times, file, f);
    for (auto it = times->begin(); it != times->end(); ++it) {
      if (it->is_null()) continue;
      if (!k.images.count(it.key())) fail(file, join(f, it.key()), "no image for this camera");
      k.image_times_s[it.key()] = number_value(*it, file, join(f, it.key()));
    }
  }
  if (const json* state = member(v, "state")) {
    const std::string f = join(field, "state");
    require_object(*state, file, f);
    only_keys(*state, {"recording_t_s", "arms"}, file, f);
    KeyframeState s;
    s.recording_t_s = opt_number(*state, "recording_t_s", file, f);
    s.arms = parse_arms(*state, "arms", file, f);
    k.state = std::move(s);
  }
  if (const json* alignment = member(v, "alignment")) {
    require_object(*alignment, file, join(field, "alignment"));
    k.alignment = *alignment;
  }
  if (const json* action = member(v, "action"))
    k.action = parse_segment(*action, index, count, file, join(field, "action"));
  return k;
}

}  // namespace

const char* to_string(DemoMode m) { return m == DemoMode::video ? "video" : "video+action"; }

DemoMode demo_mode_from_string(const std::string& text) {
  if (text == "video") return DemoMode::video;
  if (text == "video+action") return DemoMode::video_action;
  throw std::invalid_argument("unknown demonstration mode '" + text +
                              "' (expected video or video+action)");
}

bool Demonstration::has_actions() const {
  for (const auto& k : keyframes)
    if (k.state || k.action) return true;
  return false;
}

ArmRecord parse_arm_record(const json& j, const fs::path& file, const std::string& field) {
  require_object(j, file, field);
  only_keys(j,
            {"joint_measured_rad", "joint_target_rad", "eef_measured_xyz_xyzw",
             "eef_target_xyz_xyzw", "gripper_command", "gripper_measured",
             "command_from_top_capture_s", "state_from_top_capture_s"},
            file, field);
  ArmRecord a;
  a.joint_measured_rad = opt_joints(j, "joint_measured_rad", file, field);
  a.joint_target_rad = opt_joints(j, "joint_target_rad", file, field);
  a.eef_measured_xyz_xyzw = opt_pose(j, "eef_measured_xyz_xyzw", file, field);
  a.eef_target_xyz_xyzw = opt_pose(j, "eef_target_xyz_xyzw", file, field);
  a.gripper_command = opt_number(j, "gripper_command", file, field);
  a.gripper_measured = opt_number(j, "gripper_measured", file, field);
  a.command_from_top_capture_s = opt_number(j, "command_from_top_capture_s", file, field);
  a.state_from_top_capture_s = opt_number(j, "state_from_top_capture_s", file, field);
  return a;
}

json to_json(const ArmRecord& a) {
  const auto opt = [](const auto& v) { return v ? json(*v) : json(nullptr); };
  return {{"joint_measured_rad", opt(a.joint_measured_rad)},
          {"joint_target_rad", opt(a.joint_target_rad)},
          {"eef_measured_xyz_xyzw", opt(a.eef_measured_xyz_xyzw)},
          {"eef_target_xyz_xyzw", opt(a.eef_target_xyz_xyzw)},
          {"gripper_command", opt(a.gripper_command)},
          {"gripper_measured", opt(a.gripper_measured)},
          {"command_from_top_capture_s", opt(a.command_from_top_capture_s)},
          {"state_from_top_capture_s", opt(a.state_from_top_capture_s)}};
}

Demonstration parse_demonstration(const std::string& text, const fs::path& file) {
  const json root = json::parse(text, nullptr, false);
  if (root.is_discarded()) fail(file, "(file)", "not valid JSON");
  require_object(root, file, "(top level)");
  only_keys(root,
            {"schema_version", "title", "source", "demonstrator", "coverage", "summary", "outcome",
             "coordinate_frame", "source_robot", "cameras", "keyframes"},
            file, "");
  Demonstration d;
  const auto version = opt_integer(root, "schema_version", file, "");
  if (!version) fail(file, "schema_version", "missing");
  if (*version != 1)
    fail(file, "schema_version",
         "unsupported version " + std::to_string(*version) + " (expected 1)");
  d.schema_version = 1;
  d.title = opt_string(root, "title", file, "");
  d.source = opt_string(root, "source", file, "");
  if (d.source != "human" && d.source != "robot")
    fail(
        file, "source",
        d.source.empty() ? "missing (human or robot)" : "'" + d.source + "' is not human or robot");
  d.demonstrator = opt_string(root, "demonstrator", file, "");
  d.coverage = opt_string(root, "coverage", file, "");
  d.summary = opt_string(root, "summary", file, "");
  d.outcome = opt_string(root, "outcome", file, "");
  d.coordinate_frame = opt_string(root, "coordinate_frame", file, "");
  d.source_robot = opt_string(root, "source_robot", file, "");
  if (const json* cams = member(root, "cameras")) {
    if (!cams->is_array())
      fail(file, "cameras", std::string("expected an array, got ") + type_name(*cams));
    for (std::size_t i = 0; i < cams->size(); ++i) {
      const std::string f = "cameras[" + std::to_string(i) + "]";
      const json& c = (*cams)[i];
      if (!c.is_string() || c.get<std::string>().empty()) fail(file, f, "expected a camera name");
      if (std::find(d.cameras.begin(), d.cameras.end(), c.get<std::string>()) != d.cameras.end())
        fail(file, f, "camera listed twice");
      d.cameras.push_back(c.get<std::string>());
    }
  }
  const json* frames = member(root, "keyframes");
  if (!frames) fail(file, "keyframes", "missing");
  if (!frames->is_array())
    fail(file, "keyframes", std::string("expected an array, got ") + type_name(*frames));
  if (frames->empty() || frames->size() > static_cast<std::size_t>(kMaxKeyframes))
    fail(file, "keyframes",
         std::to_string(frames->size()) + " keyframes, expected 1 to " +
             std::to_string(kMaxKeyframes));
  const int count = static_cast<int>(frames->size());
  std::set<std::string> distinct;
  for (int i = 0; i < count; ++i) {
    const std::string f = "keyframes[" + std::to_string(i) + "]";
    d.keyframes.push_back(
        parse_keyframe((*frames)[static_cast<std::size_t>(i)], i, count, d.cameras, file, f));
    if (i > 0 && !(d.keyframes[static_cast<std::size_t>(i)].t_s >
                   d.keyframes[static_cast<std::size_t>(i) - 1].t_s))
      fail(file, f + ".t_s", "keyframe times must strictly increase");
    for (const auto& [camera, path] : d.keyframes.back().images)
      distinct.insert(fs::path(path).lexically_normal().string());
  }
  if (distinct.size() > static_cast<std::size_t>(kMaxDemoImages))
    fail(file, "keyframes",
         std::to_string(distinct.size()) + " distinct images, at most " +
             std::to_string(kMaxDemoImages));
  // Without a camera list the views are those the keyframes use, top first.
  if (d.cameras.empty()) {
    std::set<std::string> seen;
    for (const auto& k : d.keyframes)
      for (const auto& [camera, path] : k.images) seen.insert(camera);
    if (seen.erase("top")) d.cameras.push_back("top");
    d.cameras.insert(d.cameras.end(), seen.begin(), seen.end());
  }
  return d;
}

Demonstration load_demonstration(const fs::path& dir_or_file) {
  std::error_code ec;
  const bool is_dir = fs::is_directory(dir_or_file, ec);
  const fs::path file = is_dir ? dir_or_file / "demo.json" : dir_or_file;
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, "(file)", std::string("cannot open: ") + std::strerror(errno));
  const BoundedRead read = read_bounded(in, kMaxDemoJsonBytes);
  if (read.too_large)
    fail(file, "(file)", "larger than " + std::to_string(kMaxDemoJsonBytes >> 20) + " MiB");
  if (in.bad()) fail(file, "(file)", "read error");
  Demonstration d = parse_demonstration(read.bytes, file);
  d.dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  const fs::path root = fs::weakly_canonical(d.dir, ec);
  for (std::size_t i = 0; i < d.keyframes.size(); ++i) {
    for (const auto& [camera, rel] : d.keyframes[i].images) {
      const std::string f = "keyframes[" + std::to_string(i) + "].images." + camera;
      const fs::path image = d.dir / rel;
      if (!fs::is_regular_file(image, ec)) fail(file, f, "image " + rel + " not found");
      // A symbolic link may not lead out of the directory either.
      const fs::path real = fs::weakly_canonical(image, ec);
      const auto rel_to_root = real.lexically_relative(root);
      if (ec || rel_to_root.empty() || *rel_to_root.begin() == "..")
        fail(file, f, "image " + rel + " resolves outside the demonstration directory");
      try {
        (void)perception::read_image(image);
      } catch (const std::exception& e) {
        fail(file, f, "image " + rel + " does not decode: " + e.what());
      }
    }
  }
  return d;
}

json to_json(const Demonstration& d) {
  json frames = json::array();
  for (const auto& k : d.keyframes) {
    json f = {{"t_s", k.t_s},
              {"stage", k.stage},
              {"subtask", k.subtask},
              {"observation", k.observation},
              {"result", k.result},
              {"roles", k.roles},
              {"images", k.images},
              {"image_times_s", k.image_times_s},
              {"state", nullptr},
              {"alignment", k.alignment.is_object() ? k.alignment : json(nullptr)},
              {"action", nullptr}};
    if (k.state) {
      json arms = json::object();
      for (const auto& [name, arm] : k.state->arms) arms[name] = to_json(arm);
      f["state"] = {
          {"recording_t_s", k.state->recording_t_s ? json(*k.state->recording_t_s) : json(nullptr)},
          {"arms", arms}};
    }
    if (k.action) {
      json samples = json::array();
      for (const auto& s : k.action->samples) {
        json arms = json::object();
        for (const auto& [name, arm] : s.arms) arms[name] = to_json(arm);
        samples.push_back(
            {{"control_sample_index", s.control_sample_index},
             {"video_frame_index",
              s.video_frame_index ? json(*s.video_frame_index) : json(nullptr)},
             {"t_s", s.t_s},
             {"recording_t_s", s.recording_t_s ? json(*s.recording_t_s) : json(nullptr)},
             {"arms", arms}});
      }
      f["action"] = {{"kind", k.action->kind},
                     {"next_keyframe", k.action->next_keyframe},
                     {"sample_period_s", k.action->sample_period_s},
                     {"samples_before_sampling", k.action->samples_before_sampling},
                     {"samples", samples}};
    }
    frames.push_back(std::move(f));
  }
  return {{"schema_version", 1},
          {"title", d.title},
          {"source", d.source},
          {"demonstrator", d.demonstrator},
          {"coverage", d.coverage},
          {"summary", d.summary},
          {"outcome", d.outcome},
          {"coordinate_frame", d.coordinate_frame},
          {"source_robot", d.source_robot},
          {"cameras", d.cameras},
          {"keyframes", frames}};
}

void write_file_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp." + std::to_string(::getpid());
  const auto error = [&](const std::string& what) {
    const std::string why = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path.string() + ": " + what + ": " + why);
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) error("open");
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      error("write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    error("fsync");
  }
  if (::close(fd) != 0) error("close");
  if (::rename(tmp.c_str(), path.c_str()) != 0) error("rename");
}

void save_demonstration(const Demonstration& demo, const fs::path& dir) {
  const fs::path file = dir / "demo.json";
  const std::string text = to_json(demo).dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  // What is written must load again: an invalid demonstration is refused before any byte.
  (void)parse_demonstration(text, file);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  write_file_atomic(file, text);
}

}  // namespace gptpolicy::context
