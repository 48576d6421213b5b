// The ARX X5 through ARX's C++ SDK (arx5-sdk's arx::Arx5JointController over SocketCAN). Built
// only with -DGPTPOLICY_ARX5_SDK=ON on a machine that has the SDK installed; not on CI.
#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "gptpolicy/robot/hardware/arm_driver.hpp"

namespace gptpolicy::robot::hardware {

#ifdef GPTPOLICY_WITH_ARX5_SDK
//! model "X5", can interface "can0"; the gripper's full opening in metres normalizes it.
std::unique_ptr<ArmDriver> make_arx5_driver(const std::string& model, const std::string& can,
                                            double gripper_width_m);
#endif
//! Whether this build has the driver.
#ifdef GPTPOLICY_WITH_ARX5_SDK
bool have_arx5_driver();
#else
inline bool have_arx5_driver() { return false; }
inline std::unique_ptr<ArmDriver> make_arx5_driver(const std::string&, const std::string&, double) {
  throw std::logic_error("this build has no ARX X5 driver (-DGPTPOLICY_ARX5_SDK=ON)");
}
#endif

}  // namespace gptpolicy::robot::hardware
