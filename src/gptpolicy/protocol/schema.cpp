#include "gptpolicy/protocol/schema.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string_view>

namespace gptpolicy::protocol {
namespace {

using nlohmann::json;

std::string json_type_name(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return "boolean";
  if (v.is_number_integer() || v.is_number_unsigned()) return "integer";
  if (v.is_number()) return "number";
  if (v.is_string()) return "string";
  if (v.is_array()) return "array";
  return "object";
}

bool type_accepts(const std::string& type, const json& v) {
  if (type == "number") return v.is_number();
  if (type == "integer") {
    if (v.is_number_integer() || v.is_number_unsigned()) return true;
    if (!v.is_number_float()) return false;
    const double d = v.get<double>();
    return std::isfinite(d) && std::floor(d) == d;
  }
  return json_type_name(v) == type;
}

std::vector<std::string> schema_types(const json& schema) {
  std::vector<std::string> out;
  if (!schema.contains("type")) return out;
  const json& t = schema["type"];
  if (t.is_string()) out.push_back(t.get<std::string>());
  if (t.is_array())
    for (const auto& e : t) out.push_back(e.get<std::string>());
  return out;
}

bool schema_accepts_type(const json& schema, const json& v) {
  const auto types = schema_types(schema);
  if (types.empty()) return true;
  for (const auto& t : types)
    if (type_accepts(t, v)) return true;
  return false;
}

std::string join(const std::vector<std::string>& items, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? sep : "") + items[i];
  return out;
}

std::string label(const std::string& path) { return path.empty() ? "value" : path; }

// The names are checked when the catalog is loaded (check_schema), so fallback is only the default.
Reason reason_from(const json& schema, const char* key, Reason fallback) {
  if (schema.contains(key) && schema[key].is_string())
    if (auto r = reason_from_string(schema[key].get_ref<const std::string&>())) return *r;
  return fallback;
}

size_t trimmed_utf8_length(const std::string& s) {
  size_t b = 0, e = s.size();
  auto ws = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (b < e && ws(s[b])) ++b;
  while (e > b && ws(s[e - 1])) --e;
  size_t n = 0;
  for (size_t i = b; i < e; ++i)
    if ((static_cast<unsigned char>(s[i]) & 0xC0) != 0x80) ++n;
  return n;
}

std::string fmt_number(double d) {
  json j = d;
  return j.dump();
}

std::optional<Rejection> validate_any_of(const json& value, const json& branches,
                                         const std::string& path) {
  std::optional<Rejection> first_matching_error;
  std::vector<std::string> expected;
  for (const auto& branch : branches) {
    for (const auto& t : schema_types(branch)) expected.push_back(t);
    if (!schema_accepts_type(branch, value)) continue;
    auto err = validate_schema(value, branch, path);
    if (!err) return std::nullopt;
    if (!first_matching_error) first_matching_error = std::move(err);
  }
  if (first_matching_error) return first_matching_error;
  return Rejection{
      Reason::wrong_type,
      label(path) + ": expected " + join(expected, " or ") + ", got " + json_type_name(value),
      path};
}

}  // namespace

std::optional<Rejection> validate_schema(const json& value, const json& schema,
                                         const std::string& path) {
  if (value.is_number_float() && !std::isfinite(value.get<double>()))
    return Rejection{Reason::non_finite, label(path) + ": number is not finite", path};
  if (schema.contains("anyOf")) return validate_any_of(value, schema["anyOf"], path);

  if (!schema_accepts_type(schema, value))
    return Rejection{Reason::wrong_type,
                     label(path) + ": expected " + join(schema_types(schema), " or ") + ", got " +
                         json_type_name(value),
                     path};

  if (value.is_object()) {
    const json empty = json::object();
    const json& props = schema.contains("properties") ? schema["properties"] : empty;
    const bool closed =
        schema.contains("additionalProperties") && schema["additionalProperties"] == false;
    if (closed) {
      for (const auto& [key, _] : value.items()) {
        if (props.contains(key)) continue;
        std::vector<std::string> allowed;
        for (const auto& [k, _v] : props.items()) allowed.push_back(k);
        const Reason r = reason_from(schema, "x-unknown-key-reason", Reason::unexpected_field);
        return Rejection{
            r, label(path) + ": unexpected field \"" + key + "\"; allowed: " + join(allowed, ", "),
            path.empty() ? key : path + "." + key};
      }
    }
    if (schema.contains("required")) {
      for (const auto& req : schema["required"]) {
        const std::string key = req.get<std::string>();
        if (value.contains(key)) continue;
        const bool nullable = props.contains(key) && props[key].contains("anyOf");
        return Rejection{Reason::missing_field,
                         label(path) + ": missing required field \"" + key + "\"" +
                             (nullable ? " (use null to keep that side unchanged)" : ""),
                         path.empty() ? key : path + "." + key};
      }
    }
    for (const auto& [key, sub] : props.items()) {
      if (!value.contains(key)) continue;
      if (auto err = validate_schema(value[key], sub, path.empty() ? key : path + "." + key))
        return err;
    }
    return std::nullopt;
  }

  if (value.is_array()) {
    const size_t n = value.size();
    const bool has_min = schema.contains("minItems"), has_max = schema.contains("maxItems");
    const size_t lo = has_min ? schema["minItems"].get<size_t>() : 0;
    const size_t hi = has_max ? schema["maxItems"].get<size_t>() : SIZE_MAX;
    if (n < lo || n > hi) {
      std::string want = lo == hi  ? "exactly " + std::to_string(lo)
                         : has_max ? std::to_string(lo) + " to " + std::to_string(hi)
                                   : "at least " + std::to_string(lo);
      return Rejection{Reason::wrong_length,
                       label(path) + ": expected " + want + " entries, got " + std::to_string(n),
                       path};
    }
    if (schema.contains("items")) {
      for (size_t i = 0; i < n; ++i)
        if (auto err =
                validate_schema(value[i], schema["items"], path + "[" + std::to_string(i) + "]"))
          return err;
    }
    return std::nullopt;
  }

  if (value.is_number()) {
    const double d = value.get<double>();
    if (schema.contains("minimum") && d < schema["minimum"].get<double>())
      return Rejection{Reason::out_of_range,
                       label(path) + ": " + fmt_number(d) + " is below the minimum " +
                           fmt_number(schema["minimum"].get<double>()),
                       path};
    if (schema.contains("maximum") && d > schema["maximum"].get<double>())
      return Rejection{Reason::out_of_range,
                       label(path) + ": " + fmt_number(d) + " is above the maximum " +
                           fmt_number(schema["maximum"].get<double>()),
                       path};
  }

  if (value.is_string()) {
    const std::string& s = value.get_ref<const std::string&>();
    if (schema.contains("minLength") && trimmed_utf8_length(s) < schema["minLength"].get<size_t>())
      return Rejection{reason_from(schema, "x-empty-reason", Reason::wrong_length),
                       label(path) + ": must not be empty or blank", path};
  }

  if (schema.contains("enum")) {
    for (const auto& e : schema["enum"])
      if (e == value) return std::nullopt;
    std::vector<std::string> options;
    for (const auto& e : schema["enum"]) options.push_back(e.dump());
    return Rejection{Reason::out_of_range,
                     label(path) + ": " + value.dump() + " is not one of " + join(options, ", "),
                     path};
  }
  return std::nullopt;
}

namespace {

json resolve(const json& node, const json& defs, std::set<std::string>& active) {
  if (node.is_array()) {
    json out = json::array();
    for (const auto& e : node) out.push_back(resolve(e, defs, active));
    return out;
  }
  if (!node.is_object()) return node;
  json out = json::object();
  if (node.contains("$ref")) {
    const std::string ref = node["$ref"].get<std::string>();
    const std::string prefix = "#/$defs/";
    if (ref.rfind(prefix, 0) != 0) throw std::runtime_error("unsupported $ref \"" + ref + "\"");
    const std::string name = ref.substr(prefix.size());
    if (!defs.contains(name)) throw std::runtime_error("unknown $ref \"" + ref + "\"");
    if (active.count(name)) throw std::runtime_error("cyclic $ref \"" + ref + "\"");
    active.insert(name);
    out = resolve(defs[name], defs, active);
    active.erase(name);
  }
  for (const auto& [key, value] : node.items()) {
    if (key == "$ref") continue;
    out[key] = resolve(value, defs, active);
  }
  return out;
}

}  // namespace

namespace {

constexpr std::string_view kTypes[] = {"null",   "boolean", "integer", "number",
                                       "string", "array",   "object"};

bool known_type(const json& t) {
  if (!t.is_string()) return false;
  for (auto k : kTypes)
    if (t.get_ref<const std::string&>() == k) return true;
  return false;
}

bool non_negative_integer(const json& v) { return v.is_number_unsigned(); }

std::optional<std::string> check_node(const json& schema, const std::string& path);

std::optional<std::string> check_keyword(const std::string& key, const json& v,
                                         const std::string& path) {
  const std::string at = path + "." + key;
  auto bad = [&](const std::string& what) { return std::optional<std::string>(at + ": " + what); };
  if (key == "type") {
    if (known_type(v)) return std::nullopt;
    if (!v.is_array() || v.empty()) return bad("must be a type name or an array of them");
    for (const auto& t : v)
      if (!known_type(t)) return bad("unknown type " + t.dump());
    return std::nullopt;
  }
  if (key == "properties") {
    if (!v.is_object()) return bad("must be an object");
    for (const auto& [name, sub] : v.items())
      if (auto e = check_node(sub, at + "." + name)) return e;
    return std::nullopt;
  }
  if (key == "required") {
    if (!v.is_array()) return bad("must be an array of field names");
    for (const auto& r : v)
      if (!r.is_string()) return bad("must be an array of field names");
    return std::nullopt;
  }
  if (key == "additionalProperties") {
    // Only the closed form is implemented; true (the default) would be a silent no-op.
    if (v != false) return bad("only false is supported");
    return std::nullopt;
  }
  if (key == "items") return check_node(v, at);
  if (key == "anyOf") {
    if (!v.is_array() || v.empty()) return bad("must be a non-empty array of schemas");
    for (size_t i = 0; i < v.size(); ++i)
      if (auto e = check_node(v[i], at + "[" + std::to_string(i) + "]")) return e;
    return std::nullopt;
  }
  if (key == "minItems" || key == "maxItems" || key == "minLength")
    return non_negative_integer(v) ? std::nullopt : bad("must be a non-negative integer");
  if (key == "minimum" || key == "maximum") {
    if (!v.is_number() || !std::isfinite(v.get<double>())) return bad("must be a finite number");
    return std::nullopt;
  }
  if (key == "enum")
    return v.is_array() && !v.empty() ? std::nullopt : bad("must be a non-empty array");
  if (key == "description" || key == "$comment")
    return v.is_string() ? std::nullopt : bad("must be a string");
  if (key == "x-unknown-key-reason" || key == "x-empty-reason") {
    if (!v.is_string() || !reason_from_string(v.get_ref<const std::string&>()))
      return bad("must name a reason code (see `gptpolicy protocol reasons`), got " + v.dump());
    return std::nullopt;
  }
  return at + ": unknown keyword \"" + key + "\"";
}

std::optional<std::string> check_node(const json& schema, const std::string& path) {
  if (!schema.is_object()) return path + ": a schema must be an object";
  for (const auto& [key, v] : schema.items())
    if (auto e = check_keyword(key, v, path)) return e;
  // Integers become C++ ints: both bounds are required and must fit.
  const json& t = schema.contains("type") ? schema["type"] : json();
  const bool integer =
      t == "integer" || (t.is_array() && std::find(t.begin(), t.end(), "integer") != t.end());
  if (integer) {
    for (const char* bound : {"minimum", "maximum"}) {
      if (!schema.contains(bound))
        return path + ": an integer needs \"" + bound + "\" (values become C++ ints)";
      const double b = schema[bound].get<double>();
      if (b < static_cast<double>(INT_MIN) || b > static_cast<double>(INT_MAX))
        return path + "." + bound + ": must lie within [" + std::to_string(INT_MIN) + ", " +
               std::to_string(INT_MAX) + "]";
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> check_schema(const json& schema, const std::string& path) {
  return check_node(schema, path);
}

json resolve_refs(const json& schema, const json& defs) {
  std::set<std::string> active;
  return resolve(schema, defs, active);
}

json strip_extensions(const json& schema) {
  if (schema.is_array()) {
    json out = json::array();
    for (const auto& e : schema) out.push_back(strip_extensions(e));
    return out;
  }
  if (!schema.is_object()) return schema;
  json out = json::object();
  for (const auto& [key, value] : schema.items()) {
    if (key.rfind("x-", 0) == 0 || key == "$comment") continue;
    if (key == "properties" && value.is_object()) {
      // Field names are kept whatever they look like; only their schemas are stripped.
      json props = json::object();
      for (const auto& [name, sub] : value.items()) props[name] = strip_extensions(sub);
      out[key] = std::move(props);
      continue;
    }
    out[key] = strip_extensions(value);
  }
  return out;
}

}  // namespace gptpolicy::protocol
