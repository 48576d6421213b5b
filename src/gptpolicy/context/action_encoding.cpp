#include "gptpolicy/context/action_encoding.hpp"

#include <cmath>
#include <string>

namespace gptpolicy::context {
namespace {

using ojson = nlohmann::ordered_json;
const char* const kArms[] = {"left", "right"};
// The per-arm columns in order, after the four shared ones.
const char* const kArmColumns[] = {
    "joint_target_rad", "eef_target_xyz_xyzw",        "gripper_command",
    "gripper_measured", "command_from_top_capture_s", "state_from_top_capture_s"};
constexpr std::size_t kSharedColumns = 4, kPerArm = 6, kColumns = kSharedColumns + 2 * kPerArm;

template <typename Seq>
ojson rounded_array(const Seq& values, int decimals) {
  ojson a = ojson::array();
  for (const double v : values) a.push_back(rounded_number(v, decimals));
  return a;
}

template <typename T>
ojson optional_value(const std::optional<T>& v, int decimals) {
  if (!v) return nullptr;
  if constexpr (std::is_same_v<T, double>) {
    return rounded_number(*v, decimals);
  } else {
    return rounded_array(*v, decimals);
  }
}

// The value of column c (arm columns only) of a sample, rounded.
ojson arm_cell(const ActionSample& s, const char* arm, std::size_t c) {
  const auto it = s.arms.find(arm);
  if (it == s.arms.end()) return nullptr;
  const ArmRecord& a = it->second;
  switch (c) {
    case 0:
      return optional_value(a.joint_target_rad, kMotionDecimals);
    case 1:
      return optional_value(a.eef_target_xyz_xyzw, kMotionDecimals);
    case 2:
      return optional_value(a.gripper_command, kValueDecimals);
    case 3:
      return optional_value(a.gripper_measured, kValueDecimals);
    case 4:
      return optional_value(a.command_from_top_capture_s, kValueDecimals);
    default:
      return optional_value(a.state_from_top_capture_s, kValueDecimals);
  }
}

// Joint, pose and gripper columns may repeat as "="; times and capture offsets are always given.
bool repeatable(std::size_t c) { return c < 4; }

[[noreturn]] void bad(std::size_t row, std::size_t column, const std::string& why) {
  throw EncodingError("sample_rows[" + std::to_string(row) + "][" + std::to_string(column) +
                      "]: " + why);
}

double number(const nlohmann::json& v, std::size_t row, std::size_t column) {
  if (!v.is_number()) bad(row, column, std::string("expected a number, got ") + v.type_name());
  const double d = v.get<double>();
  if (!std::isfinite(d)) bad(row, column, "not finite");
  return d;
}

std::optional<long> opt_index(const nlohmann::json& v, std::size_t row, std::size_t column) {
  if (v.is_null()) return std::nullopt;
  if (!v.is_number_integer() || (v.is_number_unsigned() && v.get<std::uint64_t>() > (1ull << 62)))
    bad(row, column, "expected an integer");
  return static_cast<long>(v.get<long long>());
}

std::vector<double> numbers(const nlohmann::json& v, std::size_t min, std::size_t max,
                            std::size_t row, std::size_t column) {
  if (!v.is_array() || v.size() < min || v.size() > max)
    bad(row, column,
        "expected an array of " + std::to_string(min) +
            (min == max ? "" : " to " + std::to_string(max)) + " numbers");
  std::vector<double> out;
  for (const auto& x : v) out.push_back(number(x, row, column));
  return out;
}

}  // namespace

double round_to(double v, int decimals) {
  // Beyond 1e15 a double has no decimals left to round (and v * scale could overflow).
  if (!std::isfinite(v) || std::abs(v) >= 1e15) return v;
  const double scale = std::pow(10.0, decimals);
  const double r = std::round(v * scale) / scale;
  return r == 0 ? 0.0 : r;
}

ojson rounded_number(double v, int decimals) {
  const double r = round_to(v, decimals);
  if (std::abs(r) < 9e15 && r == std::floor(r)) return static_cast<long long>(r);
  return r;
}

ojson action_sample_columns() {
  ojson cols = ojson::array();
  for (const char* c : {"control_sample_index", "video_frame_index", "t_s", "recording_t_s"})
    cols.push_back(ojson::array({c}));
  for (const char* arm : kArms)
    for (const char* c : kArmColumns) cols.push_back(ojson::array({arm, c}));
  return cols;
}

ojson encode_action_rows(const std::vector<ActionSample>& samples) {
  ojson rows = ojson::array();
  std::vector<ojson> previous;
  for (const ActionSample& s : samples) {
    ojson row = ojson::array();
    row.push_back(s.control_sample_index);
    row.push_back(s.video_frame_index ? ojson(*s.video_frame_index) : ojson(nullptr));
    row.push_back(rounded_number(s.t_s, kValueDecimals));
    row.push_back(optional_value(s.recording_t_s, kValueDecimals));
    std::vector<ojson> current;
    for (const char* arm : kArms)
      for (std::size_t c = 0; c < kPerArm; ++c) current.push_back(arm_cell(s, arm, c));
    for (std::size_t i = 0; i < current.size(); ++i) {
      const bool same = !previous.empty() && repeatable(i % kPerArm) && !current[i].is_null() &&
                        current[i] == previous[i];
      row.push_back(same ? ojson(kRepeatMarker) : current[i]);
    }
    previous = std::move(current);
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<ActionSample> decode_action_rows(const nlohmann::json& rows) {
  if (!rows.is_array()) throw EncodingError("sample_rows: expected an array");
  std::vector<ActionSample> out;
  std::vector<nlohmann::json> previous;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const auto& row = rows[r];
    if (!row.is_array() || row.size() != kColumns)
      throw EncodingError("sample_rows[" + std::to_string(r) + "]: expected " +
                          std::to_string(kColumns) + " columns");
    ActionSample s;
    const auto index = opt_index(row[0], r, 0);
    if (!index) bad(r, 0, "control_sample_index missing");
    s.control_sample_index = *index;
    s.video_frame_index = opt_index(row[1], r, 1);
    s.t_s = number(row[2], r, 2);
    if (!row[3].is_null()) s.recording_t_s = number(row[3], r, 3);
    std::vector<nlohmann::json> current;
    for (std::size_t i = 0; i < 2 * kPerArm; ++i) {
      const std::size_t column = kSharedColumns + i;
      nlohmann::json cell = row[column];
      if (cell.is_string() && cell.get<std::string>() == kRepeatMarker) {
        if (previous.empty()) bad(r, column, "\"=\" in the first row");
        if (!repeatable(i % kPerArm)) bad(r, column, "\"=\" in a time column");
        if (previous[i].is_null()) bad(r, column, "\"=\" after a missing value");
        cell = previous[i];
      }
      current.push_back(cell);
      if (cell.is_null()) continue;
      ArmRecord& a = s.arms[kArms[i / kPerArm]];
      switch (i % kPerArm) {
        case 0:
          a.joint_target_rad = numbers(cell, 1, kMaxArmJoints, r, column);
          break;
        case 1: {
          const auto p = numbers(cell, 7, 7, r, column);
          a.eef_target_xyz_xyzw.emplace();
          std::copy(p.begin(), p.end(), a.eef_target_xyz_xyzw->begin());
          break;
        }
        case 2:
          a.gripper_command = number(cell, r, column);
          break;
        case 3:
          a.gripper_measured = number(cell, r, column);
          break;
        case 4:
          a.command_from_top_capture_s = number(cell, r, column);
          break;
        default:
          a.state_from_top_capture_s = number(cell, r, column);
          break;
      }
    }
    previous = std::move(current);
    out.push_back(std::move(s));
  }
  return out;
}

ActionSample encoded_part(const ActionSample& in) {
  ActionSample s;
  s.control_sample_index = in.control_sample_index;
  s.video_frame_index = in.video_frame_index;
  s.t_s = round_to(in.t_s, kValueDecimals);
  if (in.recording_t_s) s.recording_t_s = round_to(*in.recording_t_s, kValueDecimals);
  const auto r = [](const std::optional<double>& v) {
    return v ? std::optional<double>(round_to(*v, kValueDecimals)) : std::nullopt;
  };
  for (const char* name : kArms) {
    const auto it = in.arms.find(name);
    if (it == in.arms.end()) continue;
    const ArmRecord& a = it->second;
    ArmRecord o;
    if (a.joint_target_rad) {
      o.joint_target_rad.emplace();
      for (const double v : *a.joint_target_rad)
        o.joint_target_rad->push_back(round_to(v, kMotionDecimals));
    }
    if (a.eef_target_xyz_xyzw) {
      o.eef_target_xyz_xyzw.emplace();
      for (std::size_t k = 0; k < 7; ++k)
        (*o.eef_target_xyz_xyzw)[k] = round_to((*a.eef_target_xyz_xyzw)[k], kMotionDecimals);
    }
    o.gripper_command = r(a.gripper_command);
    o.gripper_measured = r(a.gripper_measured);
    o.command_from_top_capture_s = r(a.command_from_top_capture_s);
    o.state_from_top_capture_s = r(a.state_from_top_capture_s);
    const bool any = o.joint_target_rad || o.eef_target_xyz_xyzw || o.gripper_command ||
                     o.gripper_measured || o.command_from_top_capture_s ||
                     o.state_from_top_capture_s;
    if (any) s.arms[name] = o;
  }
  return s;
}

}  // namespace gptpolicy::context
