// The subset of JSON Schema the tool catalog uses, validated with gptpolicy's reason codes.
// Keywords: type, properties, required, additionalProperties (false), items, minItems, maxItems,
// minimum, maximum, minLength (on trimmed text), enum, anyOf, description, $comment; plus
// x-unknown-key-reason and x-empty-reason, which choose the reason code for unknown keys and
// empty strings. Any other keyword is refused when the catalog is loaded (check_schema).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "gptpolicy/protocol/reason.hpp"

namespace gptpolicy::protocol {

//! The first violation of schema by value, or nullopt. path names value in messages.
std::optional<Rejection> validate_schema(const nlohmann::json& value, const nlohmann::json& schema,
                                         const std::string& path);

//! Why a resolved schema cannot be validated as written, or nullopt: an unknown keyword (a typo
//! would silently disable a check), a keyword value of the wrong type, an unknown x- reason code,
//! or an "integer" without both bounds inside int's range. path names schema in the message.
std::optional<std::string> check_schema(const nlohmann::json& schema, const std::string& path);

//! schema with every "$ref": "#/$defs/<name>" replaced by defs[name] (siblings override).
//! Throws std::runtime_error on an unknown or cyclic reference (broken catalog).
nlohmann::json resolve_refs(const nlohmann::json& schema, const nlohmann::json& defs);

//! schema without gptpolicy's x- keys and $comment: what a provider sends to a model.
nlohmann::json strip_extensions(const nlohmann::json& schema);

}  // namespace gptpolicy::protocol
