// Typed, checked reads of an API response body: a field of the wrong type is recorded (the
// first one wins) and the read gives a neutral value, so parsers never throw and can say where
// a body left the vendor's shape. Absent and null read the same for optional fields.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gptpolicy::providers {

class JsonFields {
 public:
  //! Whether v nests arrays and objects at most max_depth deep (checked without recursion):
  //! deeper values would overflow the stack of recursive readers such as dump().
  static bool within_depth(const nlohmann::json& v, int max_depth);

  //! obj[key] when obj is an object holding key with a non-null value, else nullptr.
  static const nlohmann::json* find(const nlohmann::json& obj, std::string_view key);

  //! A string field; absent or null give "".
  std::string string(const nlohmann::json& obj, std::string_view key, std::string_view where);
  //! A token count: an integer in [0, 10^12]; absent or null give 0.
  std::int64_t count(const nlohmann::json& obj, std::string_view key, std::string_view where);
  //! An array field; absent or null give an empty array.
  const nlohmann::json& array(const nlohmann::json& obj, std::string_view key,
                              std::string_view where);
  //! An object field; absent or null give an empty object.
  const nlohmann::json& object(const nlohmann::json& obj, std::string_view key,
                               std::string_view where);
  //! Requires v to be an object (array elements); records an error otherwise.
  bool require_object(const nlohmann::json& v, std::string_view where);

  void fail(std::string message);
  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }

 private:
  std::string error_;
};

}  // namespace gptpolicy::providers
