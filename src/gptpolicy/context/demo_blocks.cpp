#include "gptpolicy/context/demo_blocks.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/context/action_encoding.hpp"
#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

//! Demonstration images are sent at most this large (paper: fit within 1280 px, never upscaled).
constexpr int kDemoImageSide = 1280;
constexpr int kJpegQuality = 85;
constexpr std::size_t kMaxImageFileBytes = 64u << 20;
//! Separates P2's opening text from its closing text in assets/prompts/p2_*.md.
constexpr const char* kClosingMarker = "<!-- closing -->";

struct P2Text {
  std::string opening, closing;
};

std::string trim_newlines(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  std::size_t start = 0;
  while (start < s.size() && (s[start] == '\n' || s[start] == '\r')) ++start;
  return s.substr(start);
}

P2Text load_p2(DemoMode mode) {
  const fs::path path =
      asset_dir() / "prompts" / (mode == DemoMode::video ? "p2_video.md" : "p2_video_action.md");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open the demonstration prompt " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto at = text.find(kClosingMarker);
  if (at == std::string::npos)
    throw std::runtime_error(path.string() + ": no '" + kClosingMarker + "' line");
  return {trim_newlines(text.substr(0, at)),
          trim_newlines(text.substr(at + std::strlen(kClosingMarker)))};
}

// ---- the record text: indented JSON with short arrays and flat objects on one line ----

std::string scalar(const ojson& j) {
  return j.dump(-1, ' ', false, ojson::error_handler_t::replace);
}

int array_depth(const ojson& j) {
  if (!j.is_array()) return j.is_object() ? 100 : 0;
  int d = 0;
  for (const auto& e : j) d = std::max(d, array_depth(e));
  return d + 1;
}

void print(const ojson& j, int indent, std::string& out);

std::string inline_text(const ojson& j) {
  std::string out;
  print(j, -1, out);
  return out;
}

bool flat_object(const ojson& j) {
  if (!j.is_object() || j.empty()) return false;
  for (const auto& [k, v] : j.items())
    if (v.is_structured()) return false;
  return true;
}

void print(const ojson& j, int indent, std::string& out) {
  const bool one_line = indent < 0;
  const std::string pad(one_line ? 0 : indent + 2, ' '), end_pad(one_line ? 0 : indent, ' ');
  if (j.is_array()) {
    if (j.empty()) {
      out += "[]";
      return;
    }
    if (one_line || array_depth(j) <= 2) {
      out += "[";
      for (std::size_t i = 0; i < j.size(); ++i) {
        if (i) out += ", ";
        print(j[i], -1, out);
      }
      out += "]";
      return;
    }
    out += "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      out += pad;
      print(j[i], indent + 2, out);
      out += i + 1 < j.size() ? ",\n" : "\n";
    }
    out += end_pad + "]";
    return;
  }
  if (j.is_object()) {
    if (j.empty()) {
      out += "{}";
      return;
    }
    if (one_line ||
        (flat_object(j) && static_cast<std::size_t>(indent) + inline_text(j).size() <= 100)) {
      out += "{";
      bool first = true;
      for (const auto& [k, v] : j.items()) {
        if (!first) out += ", ";
        first = false;
        out += scalar(ojson(k)) + ": ";
        print(v, -1, out);
      }
      out += "}";
      return;
    }
    out += "{\n";
    std::size_t i = 0;
    for (const auto& [k, v] : j.items()) {
      out += pad + scalar(ojson(k)) + ": ";
      print(v, indent + 2, out);
      out += ++i < j.size() ? ",\n" : "\n";
    }
    out += end_pad + "}";
    return;
  }
  out += scalar(j);
}

std::string pretty(const ojson& j) {
  std::string out;
  print(j, 0, out);
  return out;
}

// ---- images ----

Block demo_image(const Demonstration& demo, std::size_t keyframe, const std::string& camera,
                 const std::string& label) {
  const std::string& rel = demo.keyframes[keyframe].images.at(camera);
  const fs::path file = demo.dir / rel;
  const std::string field = "keyframes[" + std::to_string(keyframe) + "].images." + camera;
  const fs::path demo_file = demo.dir / "demo.json";
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DemoError(demo_file, field, "cannot open image " + rel);
  const BoundedRead read = read_bounded(in, kMaxImageFileBytes);
  if (read.too_large) throw DemoError(demo_file, field, "image " + rel + " is too large");
  std::vector<std::uint8_t> bytes(read.bytes.begin(), read.bytes.end());
  try {
    const bool jpeg = bytes.size() > 2 && bytes[0] == 0xFF && bytes[1] == 0xD8;
    if (jpeg) {
      const auto size = perception::jpeg_size(bytes);
      if (size.width <= kDemoImageSide && size.height <= kDemoImageSide)
        return Block::make_image(std::move(bytes), label, "demonstration", camera, true, size.width,
                                 size.height);
    }
    const perception::Image decoded =
        jpeg ? perception::decode_jpeg(bytes) : perception::decode_png(bytes);
    const perception::Image fitted = perception::resize_to_fit(decoded, kDemoImageSide);
    return Block::make_image(perception::encode_jpeg(fitted, kJpegQuality), label, "demonstration",
                             camera, true, fitted.width, fitted.height);
  } catch (const DemoError&) {
    throw;
  } catch (const std::exception& e) {
    throw DemoError(demo_file, field, "image " + rel + " does not decode: " + e.what());
  }
}

// Cameras of a keyframe in the demonstration's view order, then any others.
std::vector<std::string> keyframe_cameras(const Demonstration& demo, const Keyframe& k) {
  std::vector<std::string> out;
  for (const auto& c : demo.cameras)
    if (k.images.count(c)) out.push_back(c);
  for (const auto& [c, path] : k.images)
    if (std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
  return out;
}

ojson value_or_null(const std::optional<double>& v) {
  return v ? rounded_number(*v, kValueDecimals) : ojson(nullptr);
}

// F3a: measured state with the paper's flat field names.
ojson state_record(const KeyframeState& s) {
  ojson out = ojson::object();
  out["recording_t_s"] = value_or_null(s.recording_t_s);
  std::vector<std::string> arms;
  for (const char* a : {"left", "right"})
    if (s.arms.count(a)) arms.push_back(a);
  for (const auto& [name, arm] : s.arms)
    if (name != "left" && name != "right") arms.push_back(name);
  static const char* const pose_keys[] = {"eef_x_m", "eef_y_m", "eef_z_m", "eef_qx",
                                          "eef_qy",  "eef_qz",  "eef_qw"};
  for (const auto& name : arms) {
    const ArmRecord& a = s.arms.at(name);
    for (std::size_t i = 0; i < 7; ++i)
      out[name + "_" + pose_keys[i]] =
          a.eef_measured_xyz_xyzw ? rounded_number((*a.eef_measured_xyz_xyzw)[i], kValueDecimals)
                                  : ojson(nullptr);
    out[name + "_gripper_measured"] = value_or_null(a.gripper_measured);
    out[name + "_state_from_top_capture_s"] = value_or_null(a.state_from_top_capture_s);
    if (a.joint_measured_rad) {
      ojson joints = ojson::array();
      for (const double v : *a.joint_measured_rad)
        joints.push_back(rounded_number(v, kValueDecimals));
      out[name + "_joint_measured_rad"] = joints;
    }
  }
  return out;
}

ojson header_record(const Demonstration& demo, DemoMode mode) {
  ojson h = ojson::object();
  const auto put = [&](const char* key, const std::string& v) {
    if (!v.empty()) h[key] = v;
  };
  put("title", demo.title);
  put("source", demo.source);
  put("source_embodiment", demo.source_robot);
  put("demonstrator", demo.demonstrator);
  put("coverage", demo.coverage);
  put("summary", demo.summary);
  put("outcome", demo.outcome);
  h["input_mode"] = to_string(mode);
  h["cameras"] = demo.cameras;
  h["keyframes"] = demo.keyframes.size();
  ojson conv = ojson::object();
  conv["time"] = "t_s is seconds from the start of the demonstration video";
  conv["coordinate_frame"] = demo.coordinate_frame.empty()
                                 ? "each arm's own base frame: +x forward, +y left, +z up"
                                 : demo.coordinate_frame;
  conv["tcp_reference"] = "the calibrated grasp reference of the source robot's gripper";
  conv["quaternion_order"] = "x, y, z, w";
  if (mode == DemoMode::video_action) {
    conv["units"] = "metres, radians, seconds; gripper 0 closed to 1 open";
    conv["recording_t_s"] = "time on the action log's clock";
  }
  h["conventions"] = conv;
  if (mode == DemoMode::video_action)
    h["action_sample_encoding"] = {{"columns", action_sample_columns()}};
  return h;
}

ojson keyframe_record(const Demonstration& demo, std::size_t index, DemoMode mode,
                      const ojson& image_ids) {
  const Keyframe& k = demo.keyframes[index];
  ojson r = ojson::object();
  r["t_s"] = rounded_number(k.t_s, kValueDecimals);
  r["stage"] = k.stage;
  if (!k.subtask.empty()) r["subtask"] = k.subtask;
  if (!k.roles.empty()) r["roles"] = k.roles;
  r["observation"] = k.observation;
  r["result"] = k.result;
  r["image_ids"] = image_ids;
  if (mode == DemoMode::video_action) {
    r["state"] = k.state ? state_record(*k.state) : ojson(nullptr);
    if (k.action) {
      r["action"] = {{"kind", k.action->kind},
                     {"next_keyframe", k.action->next_keyframe},
                     {"sample_period_s", rounded_number(k.action->sample_period_s, kValueDecimals)},
                     {"sample_rows", encode_action_rows(k.action->samples)}};
    } else {
      r["action"] = nullptr;
    }
  }
  return r;
}

std::string time_label(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", t);
  return buf;
}

}  // namespace

std::vector<Block> human_video_blocks(const Demonstration& demo) {
  std::vector<Block> blocks;
  int image_number = 0;
  for (std::size_t i = 0; i < demo.keyframes.size(); ++i) {
    const Keyframe& k = demo.keyframes[i];
    blocks.push_back(
        Block::make_text("Historical human demonstration, t=" + time_label(k.t_s) + "s", true));
    for (const auto& camera : keyframe_cameras(demo, k))
      blocks.push_back(demo_image(demo, i, camera, "image_" + std::to_string(image_number++)));
  }
  blocks.push_back(Block::make_text(
      "End historical demonstration.\nUse the live scene for the current task.", true));
  return blocks;
}

std::vector<Block> robot_demo_blocks(const Demonstration& demo, DemoMode mode) {
  // Video + Action without any recorded state or segment would be Video under another name.
  if (mode == DemoMode::video_action && !demo.has_actions())
    throw DemoError(demo.dir / "demo.json", "keyframes",
                    "no keyframe has recorded state or actions, so Video + Action cannot be shown");
  const P2Text p2 = load_p2(mode);
  std::vector<Block> blocks;
  blocks.push_back(Block::make_text("HISTORICAL DEMONSTRATION.\n" + p2.opening +
                                        "\n\nDemonstration header:\n" +
                                        pretty(header_record(demo, mode)),
                                    true));
  int image_number = 0;
  for (std::size_t i = 0; i < demo.keyframes.size(); ++i) {
    const auto cameras = keyframe_cameras(demo, demo.keyframes[i]);
    ojson ids = ojson::object();
    std::vector<std::string> labels;
    for (const auto& c : cameras) {
      labels.push_back("image_" + std::to_string(image_number++));
      ids[c] = labels.back();
    }
    blocks.push_back(Block::make_text(pretty(keyframe_record(demo, i, mode, ids)), true));
    for (std::size_t c = 0; c < cameras.size(); ++c)
      blocks.push_back(demo_image(demo, i, cameras[c], labels[c]));
  }
  blocks.push_back(Block::make_text("END HISTORICAL DEMONSTRATION.\n" + p2.closing, true));
  return blocks;
}

}  // namespace gptpolicy::context
