#include "gptpolicy/sim/task_spec_reader.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace gptpolicy::sim {
namespace {

using nlohmann::json;

// The message fail() gives after `read` threw.
template <class Read>
std::string error_of(Read read) {
  TaskSpecReader r;
  try {
    read(r);
  } catch (const std::exception& e) {
    try {
      r.fail(e);
    } catch (const std::runtime_error& named) {
      return named.what();
    }
  }
  return "";
}

TEST(TaskSpecReader, ReadsEachShape) {
  const json spec = json::parse(R"({"a": {"b": 2.5, "name": "cap", "v": [1, 2, 3],
                                          "r": [-1, 1], "o": {}}})");
  TaskSpecReader r;
  const json& a = r.object(spec, "", "a");
  EXPECT_EQ(r.number(a, "a.", "b"), 2.5);
  EXPECT_EQ(r.positive(a, "a.", "b"), 2.5);
  EXPECT_EQ(r.number_or(a, "a.", "missing", 7.0), 7.0);
  EXPECT_EQ(r.positive_or(a, "a.", "b", 7.0), 2.5);
  EXPECT_EQ(r.text(a, "a.", "name"), "cap");
  EXPECT_EQ(r.numbers(a, "a.", "v", 3), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(r.numbers(a, "a.", "v", 0).size(), 3);
  EXPECT_EQ(r.range(a, "a.", "r"), (std::array<double, 2>{-1, 1}));
  EXPECT_TRUE(r.object(a, "a.", "o").empty());
  EXPECT_EQ(r.field, "a.o");
}

TEST(TaskSpecReader, EveryErrorNamesTheFieldAndTheReason) {
  const json a = json::parse(R"({"n": null, "s": "", "neg": -1, "v": [1, "x"], "r": [2, 1],
                                 "short": [1], "empty": []})");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.member(a, "a.", "gone"); }),
            "task: field \"a.gone\": is missing");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.number(a, "a.", "n"); }),
            "task: field \"a.n\": is not a finite number");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.number_or(a, "a.", "n", 1.0); }),
            "task: field \"a.n\": is not a finite number");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.positive(a, "a.", "neg"); }),
            "task: field \"a.neg\": is not a positive number");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.text(a, "a.", "s"); }),
            "task: field \"a.s\": is not a non-empty string");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.object(a, "a.", "v"); }),
            "task: field \"a.v\": is not an object");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.numbers(a, "a.", "v", 2); }),
            "task: field \"a.v\": holds something that is not a finite number");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.numbers(a, "a.", "short", 2); }),
            "task: field \"a.short\": needs 2 numbers");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.numbers(a, "a.", "empty", 0); }),
            "task: field \"a.empty\": is empty");
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.range(a, "a.", "r"); }),
            "task: field \"a.r\": must be [low, high] with low <= high");
  // A section that is not an object: the optional readers refuse it too, not only a lookup.
  EXPECT_EQ(error_of([&](TaskSpecReader& r) { r.number_or(json(3), "a.", "x", 1.0); }),
            "task: field \"a.x\": is in something that is not an object");
}

TEST(TaskSpecReader, NonFiniteNumbersAreRefused) {
  // JSON has no NaN, but a spec built in code (tests, tools) can carry one.
  const json a = {{"nan", std::numeric_limits<double>::quiet_NaN()},
                  {"v", {1.0, std::numeric_limits<double>::infinity()}}};
  EXPECT_NE(error_of([&](TaskSpecReader& r) { r.number(a, "", "nan"); }), "");
  EXPECT_NE(error_of([&](TaskSpecReader& r) { r.numbers(a, "", "v", 2); }), "");
}

}  // namespace
}  // namespace gptpolicy::sim
