// Any byte string as an embodiment profile file (configs/robots/*.json, which may "extends" a
// shipped one such as kino, issue 14): a RobotProfile whose mobile body is consistent, or a
// std::runtime_error naming the profile, never a crash, another exception or undefined
// behaviour.
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "gptpolicy/robot/robot_profile.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path file =
      std::filesystem::temp_directory_path() /
      ("gptpolicy_fuzz_profile_" + std::to_string(::getpid()) + ".json");
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const auto p = gptpolicy::robot::load_robot_profile(file.string());
    if (p.arms.empty() || p.model.dof() < 1) __builtin_trap();
    if (!p.motion.joint_limits.velocity.allFinite() ||
        !(p.motion.joint_limits.velocity.array() > 0.0).all())
      __builtin_trap();
    if (p.image_width < 1 || p.image_height < 1 || p.cameras.empty()) __builtin_trap();
    if (p.body) {
      const auto& b = *p.body;
      if (b.mount_chains.size() != p.arms.size() || b.mount_in_attach.size() != p.arms.size())
        __builtin_trap();
      for (const auto& j : b.joints)
        if (!(j.speed > 0.0) || !std::isfinite(j.home) || j.home < j.lower || j.home > j.upper)
          __builtin_trap();
      const auto home = b.home();
      for (size_t a = 0; a < p.arms.size(); ++a)
        if (!b.mount(a, home).position.allFinite()) __builtin_trap();
      if (!(b.base_half_extents.array() > 0.0).all() || !(b.base_height_m > 0.0))
        __builtin_trap();
    }
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).rfind("robot profile", 0) != 0 &&
        std::string(e.what()).find("robot profile") == std::string::npos)
      __builtin_trap();
  }
  return 0;
}
