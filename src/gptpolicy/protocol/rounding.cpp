#include "gptpolicy/protocol/rounding.hpp"

#include <cmath>

namespace gptpolicy::protocol {

double round_to(double x, double quantum) {
  if (!std::isfinite(x)) return x;
  // Multiplying by the integral inverse yields the shortest decimal (0.123456, not ...0001).
  const double inv = quantum < 1.0 ? std::round(1.0 / quantum) : 1.0 / quantum;
  const double v = std::round(x * inv) / inv;
  return v == 0.0 ? 0.0 : v;
}

void round_floats(nlohmann::json& j, double quantum) {
  if (j.is_number_float()) {
    const double d = j.get<double>();
    j = std::isfinite(d) ? nlohmann::json(round_to(d, quantum)) : nlohmann::json(nullptr);
    return;
  }
  if (j.is_array() || j.is_object())
    for (auto& child : j) round_floats(child, quantum);
}

}  // namespace gptpolicy::protocol
