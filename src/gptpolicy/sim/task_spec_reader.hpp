// Reading a task file (assets/tasks/*.json): untrusted input, so every read checks the shape
// and an error names the field's path, e.g. `task: field "plug.rgba": needs 4 numbers`.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>

namespace gptpolicy::sim {

//! The readers every task kind's constructor uses. Each sets `field` to the path it reads
//! (`path` + `key`, paths end with a dot: "layout.goal.") and throws std::runtime_error with
//! the reason; the constructor catches and calls fail(), which names the field.
class TaskSpecReader {
 public:
  std::string field;  //!< the field being read, named by fail()

  //! obj[key]; obj must be an object holding key.
  const nlohmann::json& member(const nlohmann::json& obj, const std::string& path, const char* key);
  //! obj[key], itself an object.
  const nlohmann::json& object(const nlohmann::json& obj, const std::string& path, const char* key);
  //! A non-empty string.
  std::string text(const nlohmann::json& obj, const std::string& path, const char* key);
  //! A finite number.
  double number(const nlohmann::json& obj, const std::string& path, const char* key);
  //! A finite number, or `fallback` when obj (an object) lacks key.
  double number_or(const nlohmann::json& obj, const std::string& path, const char* key,
                   double fallback);
  //! A finite number > 0.
  double positive(const nlohmann::json& obj, const std::string& path, const char* key);
  //! A finite number > 0, or `fallback` when obj (an object) lacks key.
  double positive_or(const nlohmann::json& obj, const std::string& path, const char* key,
                     double fallback);
  //! An array of n finite numbers (n = 0: any count >= 1).
  Eigen::VectorXd numbers(const nlohmann::json& obj, const std::string& path, const char* key,
                          std::size_t n);
  //! [low, high] with low <= high, both finite.
  std::array<double, 2> range(const nlohmann::json& obj, const std::string& path, const char* key);

  //! The same checks on a value that is not at a key (array elements).
  static Eigen::VectorXd numbers_in(const nlohmann::json& value, std::size_t n);

  //! Throws `task: field "<field>": <why>`.
  [[noreturn]] void fail(const std::exception& why) const;
};

}  // namespace gptpolicy::sim
