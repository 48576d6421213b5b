#include "gptpolicy/protocol/reply.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::protocol {
namespace {

Reason reason_of(std::string_view text, ReplyLimits limits = {}) {
  auto r = extract_object(text, limits);
  EXPECT_FALSE(r.has_value()) << text;
  return r ? Reason::too_large : r.error().reason;
}

TEST(Reply, BareObjectWithSurroundingWhitespace) {
  auto r = extract_object("  \n{\"name\": \"done\", \"arguments\": {}}\n ");
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["name"], "done");
}

TEST(Reply, OneFencedJsonBlock) {
  for (const char* text : {"```json\n{\"a\": 1}\n```", "```\n{\"a\": 1}\n```\n",
                           "  ```JSON\n{\"a\": 1}\n  ```  "}) {
    auto r = extract_object(text);
    ASSERT_TRUE(r) << text << " " << r.error().message;
    EXPECT_EQ((*r)["a"], 1);
  }
}

TEST(Reply, BracesInsideStringsDoNotConfuseTheScanner) {
  auto r = extract_object(R"({"note": "a } and { and \" and ``` inside"})");
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["note"], "a } and { and \" and ``` inside");
}

TEST(Reply, ProseAroundTheObjectIsTextOutsideObject) {
  EXPECT_EQ(reason_of("Sure! {\"a\": 1}"), Reason::text_outside_object);
  EXPECT_EQ(reason_of("{\"a\": 1} Let me know."), Reason::text_outside_object);
  EXPECT_EQ(reason_of("Here:\n```json\n{\"a\": 1}\n```"), Reason::text_outside_object);
  EXPECT_EQ(reason_of("```json\n{\"a\": 1} trailing\n```"), Reason::text_outside_object);
}

TEST(Reply, SeveralObjectsOrFencesAreMultipleObjects) {
  EXPECT_EQ(reason_of("{\"a\": 1}{\"b\": 2}"), Reason::multiple_objects);
  EXPECT_EQ(reason_of("{\"a\": 1}\n{\"b\": 2}"), Reason::multiple_objects);
  EXPECT_EQ(reason_of("```json\n{}\n```\n```json\n{}\n```"), Reason::multiple_objects);
}

TEST(Reply, BrokenJsonIsMalformed) {
  EXPECT_EQ(reason_of(""), Reason::malformed_json);
  EXPECT_EQ(reason_of("   "), Reason::malformed_json);
  EXPECT_EQ(reason_of("move to the left"), Reason::malformed_json);
  EXPECT_EQ(reason_of("{\"a\": 1"), Reason::malformed_json);
  EXPECT_EQ(reason_of("{\"a\": 1,}"), Reason::malformed_json);
  EXPECT_EQ(reason_of("{'a': 1}"), Reason::malformed_json);
  EXPECT_EQ(reason_of("```json\n{\"a\": 1}\n"), Reason::malformed_json);
  EXPECT_EQ(reason_of("{\"a\": \"\xff\xfe\"}"), Reason::malformed_json);
  auto r = extract_object("{\"a\": tru}");
  EXPECT_NE(r.error().message.find("parse error"), std::string::npos) << r.error().message;
}

TEST(Reply, ArrayIsWrongType) { EXPECT_EQ(reason_of("[{\"a\": 1}]"), Reason::wrong_type); }

TEST(Reply, NanAndInfinityLiteralsAreNonFinite) {
  EXPECT_EQ(reason_of("{\"a\": [NaN, 1]}"), Reason::non_finite);
  EXPECT_EQ(reason_of("{\"a\": -Infinity}"), Reason::non_finite);
  // A word containing "nan" inside a string is not a literal.
  EXPECT_EQ(reason_of("{\"a\": \"banana\", }"), Reason::malformed_json);
}

TEST(Reply, OverflowingNumberIsNonFinite) {
  EXPECT_EQ(reason_of("{\"a\": 1e999}"), Reason::non_finite);
  EXPECT_EQ(reason_of("{\"a\": -1e400}"), Reason::non_finite);
}

TEST(Reply, SizeLimitIsCheckedFirst) {
  ReplyLimits limits;
  limits.max_bytes = 16;
  EXPECT_EQ(reason_of("{\"a\": \"0123456789abcdef\"}", limits), Reason::too_large);
  EXPECT_TRUE(extract_object("{\"a\": 1}", limits));
  EXPECT_EQ(ReplyLimits{}.max_bytes, 1u << 20);
}

TEST(Reply, DeepNestingIsRefusedBeforeParsing) {
  std::string deep(100000, '[');
  EXPECT_EQ(reason_of("{\"a\": " + deep), Reason::too_deep);
  std::string ok = "{\"a\": " + std::string(60, '[') + std::string(60, ']') + "}";
  EXPECT_TRUE(extract_object(ok));
}

}  // namespace
}  // namespace gptpolicy::protocol
