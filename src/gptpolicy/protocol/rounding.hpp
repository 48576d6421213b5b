// Rounding of floats in JSON shown to models (paper F7: floats rounded to 1e-6).
#pragma once

#include <nlohmann/json.hpp>

namespace gptpolicy::protocol {

inline constexpr double kFeedbackQuantum = 1e-6;

//! x rounded to the nearest multiple of quantum (halves away from zero); -0 becomes 0.
double round_to(double x, double quantum = kFeedbackQuantum);

//! Every floating-point number in j rounded in place; non-finite numbers become null.
void round_floats(nlohmann::json& j, double quantum = kFeedbackQuantum);

}  // namespace gptpolicy::protocol
