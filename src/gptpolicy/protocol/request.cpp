#include "gptpolicy/protocol/request.hpp"

#include <climits>
#include <cmath>
#include <cstdint>

#include "gptpolicy/protocol/schema.hpp"

namespace gptpolicy::protocol {
namespace {

using nlohmann::json;

Unexpected<Rejection> reject(Reason r, std::string message, std::string field = {}) {
  return unexpected(Rejection{r, std::move(message), std::move(field)});
}

Reason reason_of(geometry::PoseErrorCode c) {
  switch (c) {
    case geometry::PoseErrorCode::wrong_length:
      return Reason::wrong_length;
    case geometry::PoseErrorCode::non_finite:
      return Reason::non_finite;
    case geometry::PoseErrorCode::zero_quaternion:
      return Reason::zero_quaternion;
  }
  return Reason::wrong_type;
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
  return out;
}

// Rewrites every {"pose_xyzrpy": [...]} under node into {"pose_xyzquat": [...]}.
std::optional<Rejection> convert_rpy_poses(json& node, const std::string& path) {
  if (node.is_array()) {
    for (size_t i = 0; i < node.size(); ++i)
      if (auto e = convert_rpy_poses(node[i], path + "[" + std::to_string(i) + "]")) return e;
    return std::nullopt;
  }
  if (!node.is_object()) return std::nullopt;
  if (node.contains("pose_xyzrpy")) {
    const std::string field = path + ".pose_xyzrpy";
    if (node.contains("pose_xyzquat"))
      return Rejection{Reason::conflicting_fields,
                       path + ": give either pose_xyzquat or pose_xyzrpy, not both", path};
    const json& v = node["pose_xyzrpy"];
    if (!v.is_array()) return Rejection{Reason::wrong_type, field + ": expected array", field};
    std::vector<double> values;
    for (size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number())
        return Rejection{Reason::wrong_type, field + "[" + std::to_string(i) + "]: expected number",
                         field + "[" + std::to_string(i) + "]"};
      values.push_back(v[i].get<double>());
    }
    auto pose = geometry::pose_from_xyzrpy(values);
    if (!pose)
      return Rejection{reason_of(pose.error().code), field + ": " + pose.error().message, field};
    node.erase("pose_xyzrpy");
    node["pose_xyzquat"] = geometry::to_xyzquat(*pose);
    return std::nullopt;
  }
  for (auto& [key, child] : node.items())
    if (auto e = convert_rpy_poses(child, path + "." + key)) return e;
  return std::nullopt;
}

// A schema-valid {"pose_xyzquat": [...]}: normalized in place, or zero_quaternion.
Expected<geometry::Pose, Rejection> take_pose(json& node, const std::string& path) {
  const std::string field = path + ".pose_xyzquat";
  const auto values = node["pose_xyzquat"].get<std::vector<double>>();
  auto pose = geometry::pose_from_xyzquat(values);
  if (!pose)
    return reject(reason_of(pose.error().code), field + ": " + pose.error().message, field);
  node["pose_xyzquat"] = geometry::to_xyzquat(*pose);
  return *pose;
}

Expected<ArmTargets, Rejection> take_targets(json& node, Embodiment e, const std::string& path) {
  ArmTargets out;
  if (e == Embodiment::single) {
    auto p = take_pose(node, path);
    if (!p) return unexpected(p.error());
    out.push_back(*p);
    return out;
  }
  for (const auto& arm : arm_names(e)) {
    json& side = node[arm];
    if (side.is_null()) {
      out.push_back(std::nullopt);
      continue;
    }
    auto p = take_pose(side, path + "." + arm);
    if (!p) return unexpected(p.error());
    out.push_back(*p);
  }
  return out;
}

bool any_target(const ArmTargets& t) {
  for (const auto& p : t)
    if (p) return true;
  return false;
}

Expected<std::vector<ArmTargets>, Rejection> take_sequence(json& poses, Embodiment e,
                                                           const std::string& path) {
  std::vector<ArmTargets> out;
  bool moves = false;
  for (size_t i = 0; i < poses.size(); ++i) {
    auto t = take_targets(poses[i], e, path + "[" + std::to_string(i) + "]");
    if (!t) return unexpected(t.error());
    moves = moves || any_target(*t);
    out.push_back(std::move(*t));
  }
  if (!moves)
    return reject(Reason::empty_motion,
                  path + ": every entry is null for every arm; give at least one pose", path);
  return out;
}

// A schema-checked integer as an int; refuses values outside int's range before the cast
// (the schema's bounds should already have, but a cast out of range is undefined behaviour).
Expected<int, Rejection> to_int(const json& v, const std::string& field) {
  if (v.is_number_unsigned()) {  // before the signed read: 2^64 - 1 must not wrap to -1
    const auto u = v.get<std::uint64_t>();
    if (u <= static_cast<std::uint64_t>(INT_MAX)) return static_cast<int>(u);
  } else if (v.is_number_integer()) {
    const auto i = v.get<std::int64_t>();
    if (i >= INT_MIN && i <= INT_MAX) return static_cast<int>(i);
  } else if (v.is_number()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d >= INT_MIN && d <= INT_MAX && std::floor(d) == d)
      return static_cast<int>(d);
  }
  return reject(Reason::out_of_range,
                field + ": " + v.dump() + " is not an integer in [" + std::to_string(INT_MIN) +
                    ", " + std::to_string(INT_MAX) + "]",
                field);
}

Eigen::Vector2d take_pixel(const json& v) { return {v[0].get<double>(), v[1].get<double>()}; }

Expected<Request, Rejection> build_request(const std::string& name, json& args, Embodiment e) {
  const std::string note = args.value("note", "");
  if (name == "move_to") {
    auto t = take_targets(args["target"], e, "arguments.target");
    if (!t) return unexpected(t.error());
    if (!any_target(*t))
      return reject(Reason::empty_motion,
                    "arguments.target: both arms are null; give a pose for at least one arm",
                    "arguments.target");
    return Request{MoveTo{std::move(*t), note}};
  }
  if (name == "move_eef_chunk" || name == "check_path") {
    auto seq = take_sequence(args["poses"], e, "arguments.poses");
    if (!seq) return unexpected(seq.error());
    if (name == "check_path") return Request{CheckPath{std::move(*seq), note}};
    return Request{MoveEefChunk{std::move(*seq), note}};
  }
  if (name == "set_gripper") {
    SetGripper g{{}, note};
    if (e == Embodiment::single) {
      g.openings.push_back(args["gripper"].get<double>());
    } else {
      for (const auto& arm : arm_names(e)) {
        const json& v = args["positions"][arm];
        g.openings.push_back(v.is_null() ? std::nullopt : std::optional<double>(v.get<double>()));
      }
      bool any = false;
      for (const auto& o : g.openings) any = any || o.has_value();
      if (!any)
        return reject(Reason::empty_motion,
                      "arguments.positions: both grippers are null; give an opening for at least "
                      "one arm",
                      "arguments.positions");
    }
    return Request{std::move(g)};
  }
  if (name == "locate_point") {
    LocatePoint l;
    l.camera = args["camera"].get<std::string>();
    l.pixel_xy = take_pixel(args["pixel_xy"]);
    l.note = note;
    // A reference is a second observation of the same feature: its pixel, and which step and/or
    // camera it is (each defaults to this call's).
    const bool has_step = args.contains("reference_step");
    const bool has_camera = args.contains("reference_camera");
    const bool has_pixel = args.contains("reference_pixel_xy");
    if ((has_step || has_camera) != has_pixel) {
      const std::string missing = has_pixel ? "reference_step" : "reference_pixel_xy";
      return reject(Reason::missing_field,
                    has_pixel ? "arguments: reference_pixel_xy needs reference_step (an earlier "
                                "step) or reference_camera (another camera), or both"
                              : "arguments: a reference observation needs reference_pixel_xy, "
                                "the same feature's pixel in it",
                    "arguments." + missing);
    }
    if (has_step) {
      auto step = to_int(args["reference_step"], "arguments.reference_step");
      if (!step) return unexpected(step.error());
      l.reference_step = *step;
    }
    if (has_camera) l.reference_camera = args["reference_camera"].get<std::string>();
    if (has_pixel) l.reference_pixel_xy = take_pixel(args["reference_pixel_xy"]);
    return Request{std::move(l)};
  }
  if (name == "wait") return Request{Wait{args["seconds"].get<double>(), note}};
  if (name == "move_base" || name == "turn_head" || name == "move_waist") {
    MoveBody b;
    b.note = note;
    if (name == "move_base") {
      b.part = MoveBody::Part::base;
      b.forward_m = args["forward_m"].get<double>();
      b.left_m = args["left_m"].get<double>();
      b.turn_rad = args["turn_rad"].get<double>();
      if (b.forward_m == 0.0 && b.left_m == 0.0 && b.turn_rad == 0.0)
        return reject(Reason::empty_motion,
                      "arguments: forward_m, left_m and turn_rad are all 0; the base would not move",
                      "arguments");
    } else if (name == "turn_head") {
      b.part = MoveBody::Part::head;
      b.pan_rad = args["pan_rad"].get<double>();
      b.tilt_rad = args["tilt_rad"].get<double>();
    } else {
      b.part = MoveBody::Part::waist;
      b.pitch_rad = args["pitch_rad"].get<double>();
    }
    return Request{std::move(b)};
  }
  if (name == "done")
    return Request{Done{args["summary"].get<std::string>(), args["hindsight"].get<std::string>()}};
  if (name == "give_up")
    return Request{GiveUp{args["reason"].get<std::string>(), args["hindsight"].get<std::string>()}};
  return reject(Reason::unknown_tool, "tool \"" + name + "\" has no request type", "name");
}

}  // namespace

json ToolCall::to_json() const { return {{"name", name}, {"arguments", arguments}}; }

Expected<ToolCall, Rejection> normalize_call(std::string_view name_view, const json& arguments,
                                             const ToolCatalog& catalog,
                                             const ReplyLimits& limits) {
  const std::string name(name_view);
  const ToolSpec* tool = catalog.find(name);
  if (!tool)
    return reject(Reason::unknown_tool,
                  "unknown tool \"" + name + "\"; available: " + join(catalog.names()), "name");
  json args;
  if (arguments.is_string()) {
    auto parsed = extract_object(arguments.get_ref<const std::string&>(), limits);
    if (!parsed) {
      Rejection r = parsed.error();
      r.message = "arguments (a JSON-encoded string): " + r.message;
      r.field = "arguments";
      return unexpected(std::move(r));
    }
    args = std::move(*parsed);
  } else {
    args = arguments;
  }
  if (!args.is_object())
    return reject(Reason::wrong_type, "arguments: expected an object", "arguments");
  if (auto e = convert_rpy_poses(args, "arguments")) return unexpected(std::move(*e));
  if (auto e = validate_schema(args, tool->parameters, "arguments"))
    return unexpected(std::move(*e));
  auto request = build_request(name, args, catalog.embodiment());
  if (!request) return unexpected(request.error());
  return ToolCall{name, std::move(args), std::move(*request)};
}

Expected<ToolCall, Rejection> normalize_reply(std::string_view text, const ToolCatalog& catalog,
                                              const ReplyLimits& limits) {
  auto object = extract_object(text, limits);
  if (!object) return unexpected(object.error());
  const json& obj = *object;
  for (const auto& [key, _] : obj.items())
    if (key != "name" && key != "arguments")
      return reject(Reason::unexpected_field,
                    "unexpected top-level field \"" + key +
                        "\"; a reply is {\"name\": ..., \"arguments\": {...}}",
                    key);
  if (!obj.contains("name"))
    return reject(Reason::missing_field, "missing \"name\" (the tool to call)", "name");
  if (!obj["name"].is_string())
    return reject(Reason::wrong_type, "\"name\" must be a string", "name");
  if (!catalog.find(obj["name"].get<std::string>()))
    return normalize_call(obj["name"].get<std::string>(), json::object(), catalog, limits);
  if (!obj.contains("arguments"))
    return reject(Reason::missing_field, "missing \"arguments\" (an object)", "arguments");
  return normalize_call(obj["name"].get<std::string>(), obj["arguments"], catalog, limits);
}

}  // namespace gptpolicy::protocol
