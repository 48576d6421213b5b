#include "gptpolicy/protocol/schema.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::protocol {
namespace {

using nlohmann::json;

const json kSchema = json::parse(R"({
  "type": "object",
  "properties": {
    "n": {"type": "number", "minimum": 0, "maximum": 1},
    "i": {"type": "integer"},
    "s": {"type": "string", "minLength": 1, "x-empty-reason": "empty_note"},
    "a": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
    "e": {"type": "string", "enum": ["top", "left"]},
    "o": {"anyOf": [{"type": "object", "properties": {"k": {"type": "number"}},
                     "required": ["k"], "additionalProperties": false}, {"type": "null"}]},
    "arms": {"type": "object", "properties": {"left": {}}, "additionalProperties": false,
             "x-unknown-key-reason": "unknown_arm"}
  },
  "required": ["n"],
  "additionalProperties": false
})");

Reason reason_for(const json& v) {
  auto r = validate_schema(v, kSchema, "arguments");
  EXPECT_TRUE(r.has_value()) << v.dump();
  return r ? r->reason : Reason::too_large;
}

TEST(Schema, AcceptsValidValues) {
  EXPECT_FALSE(validate_schema(json::parse(R"({"n": 0.5, "i": 3, "s": "x", "a": [1, 2],
      "e": "top", "o": null, "arms": {"left": 1}})"), kSchema, "arguments"));
  EXPECT_FALSE(validate_schema(json::parse(R"({"n": 1, "i": 3.0, "o": {"k": 2}})"), kSchema, ""));
}

TEST(Schema, EachKeywordMapsToItsReasonCode) {
  EXPECT_EQ(reason_for(json::parse(R"({})")), Reason::missing_field);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "zz": 1})")), Reason::unexpected_field);
  EXPECT_EQ(reason_for(json::parse(R"({"n": "0"})")), Reason::wrong_type);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "i": 1.5})")), Reason::wrong_type);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 1.5})")), Reason::out_of_range);
  EXPECT_EQ(reason_for(json::parse(R"({"n": -0.1})")), Reason::out_of_range);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "s": "  \n"})")), Reason::empty_note);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "a": [1]})")), Reason::wrong_length);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "a": [1, "x"]})")), Reason::wrong_type);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "e": "side"})")), Reason::out_of_range);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "o": 3})")), Reason::wrong_type);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "o": {}})")), Reason::missing_field);
  EXPECT_EQ(reason_for(json::parse(R"({"n": 0, "arms": {"middle": 1}})")), Reason::unknown_arm);
  EXPECT_EQ(reason_for(json{{"n", std::numeric_limits<double>::infinity()}}), Reason::non_finite);
}

TEST(Schema, MessagesNameTheFieldAndWhatWasExpected) {
  auto r = validate_schema(json::parse(R"({"n": 0, "a": [1, 2, 3]})"), kSchema, "arguments");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->field, "arguments.a");
  EXPECT_NE(r->message.find("exactly 2"), std::string::npos) << r->message;
  auto t = validate_schema(json::parse(R"({"n": 0, "o": "x"})"), kSchema, "arguments");
  EXPECT_NE(t->message.find("object or null"), std::string::npos) << t->message;
}

TEST(Schema, RefsResolveWithSiblingOverridesAndCyclesAreConfigErrors) {
  const json defs = json::parse(R"({"num": {"type": "number", "description": "d"},
                                   "loop": {"$ref": "#/$defs/loop"}})");
  const json s = resolve_refs(json::parse(R"({"$ref": "#/$defs/num", "description": "own"})"), defs);
  EXPECT_EQ(s["type"], "number");
  EXPECT_EQ(s["description"], "own");
  EXPECT_THROW(resolve_refs(json::parse(R"({"$ref": "#/$defs/loop"})"), defs), std::runtime_error);
  EXPECT_THROW(resolve_refs(json::parse(R"({"$ref": "#/$defs/none"})"), defs), std::runtime_error);
}

TEST(Schema, StripRemovesOnlyExtensionKeywords) {
  const json s = strip_extensions(kSchema);
  EXPECT_FALSE(s["properties"]["s"].contains("x-empty-reason"));
  EXPECT_FALSE(s["properties"]["arms"].contains("x-unknown-key-reason"));
  EXPECT_EQ(s["properties"]["s"]["minLength"], 1);
  EXPECT_TRUE(s["properties"].contains("arms"));
}

}  // namespace
}  // namespace gptpolicy::protocol
