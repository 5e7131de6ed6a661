#include "dynojepp/io/key_value_file.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& text, const std::string& field = "") {
  try {
    const KeyValueFile f = KeyValueFile::Parse(text, "f.yaml");
    if (!field.empty()) f.ToDoubles(f.Require(field), 3);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

TEST(KeyValueFileTest, ParsesMapServerStyle) {
  const KeyValueFile f = KeyValueFile::Parse(
      "image: \"map.pgm\"  # the image\n"
      "resolution: 0.050000\n"
      "origin: [-1.5, 2, 0.0]\n"
      "\n"
      "negate: 0\n"
      "object:\n"
      "  id: 3\n"
      "# trailing comment\n",
      "m.yaml");
  ASSERT_EQ(f.entries().size(), 6u);
  EXPECT_EQ(f.Require("image").value, "map.pgm");
  EXPECT_DOUBLE_EQ(f.ToDouble(f.Require("resolution")), 0.05);
  EXPECT_EQ(f.ToDoubles(f.Require("origin"), 3),
            (std::vector<double>{-1.5, 2.0, 0.0}));
  EXPECT_FALSE(f.ToBool(f.Require("negate")));
  EXPECT_EQ(f.Find("id"), nullptr);  // Indented: not top level.
  EXPECT_EQ(f.entries()[5].indent, 2);
  EXPECT_EQ(f.entries()[5].line, 7);
}

TEST(KeyValueFileTest, ErrorsNameFileLineAndField) {
  EXPECT_THAT(ErrorOf("a: 1\nnot a pair\n"), HasSubstr("f.yaml:2"));
  EXPECT_EQ(ErrorOf("a: 1\n"), "");
  EXPECT_THAT(ErrorOf("a: 1\n", "origin"), HasSubstr("missing field 'origin'"));
  EXPECT_THAT(ErrorOf("x: 0\norigin: [1, 2]\n", "origin"),
              HasSubstr("f.yaml:2: origin: expected 3 numbers, got 2"));
  EXPECT_THAT(ErrorOf("origin: [1, nan, 2]\n", "origin"),
              HasSubstr("f.yaml:1: origin: expected a finite number"));
  EXPECT_THAT(ErrorOf("origin: [1, 2, 3\n", "origin"), HasSubstr("unterminated"));
  EXPECT_THAT(ErrorOf("\tkey: 1\n"), HasSubstr("tabs"));
  EXPECT_THAT(ErrorOf(": 1\n"), HasSubstr("empty key"));
  try {
    KeyValueFile::Read("/nonexistent/dir/x.yaml");
    FAIL() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/dir/x.yaml: cannot open"));
  }
}

TEST(KeyValueFileTest, NumberParsing) {
  const KeyValueFile f =
      KeyValueFile::Parse("a: 1e-3\nb: 12abc\nc: 7\nd: 1e999\n", "n.yaml");
  EXPECT_DOUBLE_EQ(f.ToDouble(f.Require("a")), 1e-3);
  EXPECT_THROW(f.ToDouble(f.Require("b")), ParseError);
  EXPECT_EQ(f.ToInt(f.Require("c")), 7);
  EXPECT_THROW(f.ToInt(f.Require("a")), ParseError);
  EXPECT_THROW(f.ToDouble(f.Require("d")), ParseError);
}

}  // namespace
}  // namespace dynojepp
