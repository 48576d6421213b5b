// Any byte string as a profile's "safety" section: SafetySettings within their documented
// ranges, or a std::runtime_error that names the origin and the field, never a crash, another
// exception or undefined behaviour.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "gptpolicy/safety/safety_settings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto section = nlohmann::json::parse(data, data + size, nullptr, false);
  if (section.is_discarded()) return 0;
  try {
    const auto s = gptpolicy::safety::parse_safety_settings(section, "fuzz.json");
    const double numbers[] = {s.min_separation_m, s.near_miss_m,
                              s.hard_margin_m,    s.joint_limit_margin_rad,
                              s.max_tcp_travel_m, s.fingertip_contact_depth_m};
    for (double x : numbers)
      if (!std::isfinite(x) || x < 0.0) __builtin_trap();
    if (!(s.max_tcp_travel_m > 0.0) || s.hard_margin_m > s.min_separation_m) __builtin_trap();
    for (const auto& o : s.obstacles) {
      if (o.name.empty() || !o.pose.position.allFinite()) __builtin_trap();
      if (std::abs(o.pose.orientation.norm() - 1.0) > 1e-9) __builtin_trap();
      if (o.shape == gptpolicy::safety::Obstacle::Shape::box && !(o.half_extents.minCoeff() > 0.0))
        __builtin_trap();
      if (o.shape != gptpolicy::safety::Obstacle::Shape::box && !(o.radius_m > 0.0))
        __builtin_trap();
    }
    for (const auto& [arm, box] : s.workspace)
      if (!(box.min_xyz.array() < box.max_xyz.array()).all()) __builtin_trap();
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind("fuzz.json: safety", 0) != 0) __builtin_trap();
  }
  return 0;
}
