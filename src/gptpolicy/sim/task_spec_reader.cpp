#include "gptpolicy/sim/task_spec_reader.hpp"

#include <cmath>
#include <stdexcept>

namespace gptpolicy::sim {

using nlohmann::json;

namespace {

double finite(const json& v) {
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw std::runtime_error("is not a finite number");
  return v.get<double>();
}

double positive_value(const json& v) {
  const double x = finite(v);
  if (x <= 0.0) throw std::runtime_error("is not a positive number");
  return x;
}

}  // namespace

const json& TaskSpecReader::member(const json& obj, const std::string& path, const char* key) {
  field = path + key;
  if (!obj.is_object() || !obj.contains(key)) throw std::runtime_error("is missing");
  return obj[key];
}

const json& TaskSpecReader::object(const json& obj, const std::string& path, const char* key) {
  const json& v = member(obj, path, key);
  if (!v.is_object()) throw std::runtime_error("is not an object");
  return v;
}

std::string TaskSpecReader::text(const json& obj, const std::string& path, const char* key) {
  const json& v = member(obj, path, key);
  if (!v.is_string() || v.get_ref<const std::string&>().empty())
    throw std::runtime_error("is not a non-empty string");
  return v.get<std::string>();
}

double TaskSpecReader::number(const json& obj, const std::string& path, const char* key) {
  return finite(member(obj, path, key));
}

double TaskSpecReader::number_or(const json& obj, const std::string& path, const char* key,
                                 double fallback) {
  field = path + key;
  if (!obj.is_object()) throw std::runtime_error("is in something that is not an object");
  return obj.contains(key) ? finite(obj[key]) : fallback;
}

double TaskSpecReader::positive(const json& obj, const std::string& path, const char* key) {
  return positive_value(member(obj, path, key));
}

double TaskSpecReader::positive_or(const json& obj, const std::string& path, const char* key,
                                   double fallback) {
  field = path + key;
  if (!obj.is_object()) throw std::runtime_error("is in something that is not an object");
  return obj.contains(key) ? positive_value(obj[key]) : fallback;
}

Eigen::VectorXd TaskSpecReader::numbers(const json& obj, const std::string& path, const char* key,
                                        std::size_t n) {
  return numbers_in(member(obj, path, key), n);
}

std::array<double, 2> TaskSpecReader::range(const json& obj, const std::string& path,
                                            const char* key) {
  const auto r = numbers(obj, path, key, 2);
  if (r[0] > r[1]) throw std::runtime_error("must be [low, high] with low <= high");
  return {r[0], r[1]};
}

Eigen::VectorXd TaskSpecReader::numbers_in(const json& value, std::size_t n) {
  if (!value.is_array()) throw std::runtime_error("is not an array of numbers");
  if (n ? value.size() != n : value.empty())
    throw std::runtime_error(n ? "needs " + std::to_string(n) + " numbers" : "is empty");
  Eigen::VectorXd out(static_cast<Eigen::Index>(value.size()));
  for (std::size_t i = 0; i < value.size(); ++i) {
    if (!value[i].is_number() || !std::isfinite(value[i].get<double>()))
      throw std::runtime_error("holds something that is not a finite number");
    out[static_cast<Eigen::Index>(i)] = value[i].get<double>();
  }
  return out;
}

void TaskSpecReader::fail(const std::exception& why) const {
  throw std::runtime_error("task: field \"" + field + "\": " + why.what());
}

}  // namespace gptpolicy::sim
