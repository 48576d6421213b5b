#include "gptpolicy/providers/json_fields.hpp"

namespace gptpolicy::providers {

using nlohmann::json;

namespace {

const json& empty_array() {
  static const json a = json::array();
  return a;
}

const json& empty_object() {
  static const json o = json::object();
  return o;
}

// Far above any real count; keeps sums of counts clear of overflow.
constexpr std::int64_t kMaxCount = 1'000'000'000'000;

std::string type_name(const json* v) { return v ? v->type_name() : "absent"; }

}  // namespace

bool JsonFields::within_depth(const json& v, int max_depth) {
  std::vector<std::pair<const json*, int>> stack{{&v, 0}};
  while (!stack.empty()) {
    const auto [node, depth] = stack.back();
    stack.pop_back();
    if (!node->is_structured()) continue;
    if (depth >= max_depth) return false;
    for (const auto& child : *node) stack.emplace_back(&child, depth + 1);
  }
  return true;
}

const json* JsonFields::find(const json& obj, std::string_view key) {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return nullptr;
  return &*it;
}

void JsonFields::fail(std::string message) {
  if (error_.empty()) error_ = std::move(message);
}

bool JsonFields::require_object(const json& v, std::string_view where) {
  if (v.is_object()) return true;
  fail(std::string(where) + " is " + v.type_name() + ", not an object");
  return false;
}

std::string JsonFields::string(const json& obj, std::string_view key, std::string_view where) {
  const json* v = find(obj, key);
  if (!v) return "";
  if (v->is_string()) return v->get_ref<const std::string&>();
  fail(std::string(where) + "." + std::string(key) + " is " + type_name(v) + ", not a string");
  return "";
}

std::int64_t JsonFields::count(const json& obj, std::string_view key, std::string_view where) {
  const json* v = find(obj, key);
  if (!v) return 0;
  if (v->is_number_unsigned()) {
    const auto u = v->get<std::uint64_t>();
    if (u <= static_cast<std::uint64_t>(kMaxCount)) return static_cast<std::int64_t>(u);
  } else if (v->is_number_integer()) {
    const auto i = v->get<std::int64_t>();
    if (i >= 0 && i <= kMaxCount) return i;
  }
  fail(std::string(where) + "." + std::string(key) + " is " + type_name(v) +
       ", not a non-negative integer");
  return 0;
}

const json& JsonFields::array(const json& obj, std::string_view key, std::string_view where) {
  const json* v = find(obj, key);
  if (!v) return empty_array();
  if (v->is_array()) return *v;
  fail(std::string(where) + "." + std::string(key) + " is " + type_name(v) + ", not an array");
  return empty_array();
}

const json& JsonFields::object(const json& obj, std::string_view key, std::string_view where) {
  const json* v = find(obj, key);
  if (!v) return empty_object();
  if (v->is_object()) return *v;
  fail(std::string(where) + "." + std::string(key) + " is " + type_name(v) + ", not an object");
  return empty_object();
}

}  // namespace gptpolicy::providers
