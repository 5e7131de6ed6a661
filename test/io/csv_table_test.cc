// The shared reader of the results and sweep tables (io/csv_table.h) and the
// text-file helpers (io/text_file.h).
#include "dynojepp/io/csv_table.h"

#include <cmath>
#include <filesystem>
#include <string>

#include "dynojepp/io/key_value_file.h"
#include "dynojepp/io/text_file.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

std::string ErrorOf(const std::string& text) {
  try {
    CsvTable table(text, "t.csv", "name,count,value\n", "test");
  } catch (const ParseError& e) {
    return e.what();
  }
  return "no error";
}

TEST(CsvTable, ReadsRowsSkippingBlankLinesAndCarriageReturns) {
  const CsvTable t("\nname,count,value\r\na,1,0.5\n\nb,-2,nan\r\nc,,\n",
                   "t.csv",
                   "name,count,value\n",
                   "test");
  EXPECT_THAT(t.columns(), ElementsAre("name", "count", "value"));
  ASSERT_EQ(t.rows().size(), 3u);
  EXPECT_EQ(t.rows()[0].line(), 3);
  EXPECT_EQ(t.rows()[0].Text(0), "a");
  EXPECT_EQ(t.rows()[0].Integer(1, 0, 10), 1);
  EXPECT_EQ(t.rows()[0].Number(2), 0.5);
  EXPECT_EQ(t.rows()[1].line(), 5);
  EXPECT_EQ(t.rows()[1].Integer(1, -5, 5), -2);
  EXPECT_TRUE(std::isnan(t.rows()[1].Number(2)));
  // Trailing empty fields count.
  EXPECT_THAT(t.rows()[2].fields(), ElementsAre("c", "", ""));
}

TEST(CsvTable, ErrorsNameTheFileLineAndColumn) {
  EXPECT_EQ(ErrorOf(""), "t.csv: empty (no test header)");
  EXPECT_EQ(ErrorOf("name,count\n"),
            "t.csv:1: expected the test header 'name,count,value'");
  EXPECT_EQ(ErrorOf("name,count,value\na,1\n"),
            "t.csv:2: expected 3 fields, found 2");
  const CsvTable t(
      "name,count,value\na,1.5,x\nb,7,\n", "t.csv", "name,count,value", "test");
  const CsvRow& a = t.rows()[0];
  const CsvRow& b = t.rows()[1];
  const auto message = [](auto f) {
    try {
      f();
    } catch (const ParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message([&] { a.Number(2); }),
            "t.csv:2: column value: 'x' is not a number");
  EXPECT_EQ(message([&] { b.Number(2); }),
            "t.csv:3: column value: '' is not a number");
  EXPECT_EQ(message([&] { a.Integer(1, 0, 9); }),
            "t.csv:2: column count: '1.5' is not an integer");
  EXPECT_EQ(message([&] { b.Integer(1, 0, 6); }),
            "t.csv:3: column count: '7' is outside [0, 6]");
  EXPECT_EQ(message([&] { b.Integer(1, 7, 7); }), "no error");
  EXPECT_EQ(message([&] { b.FailRow("bad row"); }), "t.csv:3: bad row");
}

TEST(CsvTable, ReadNamesAMissingFile) {
  EXPECT_THROW(CsvTable::Read("/nonexistent/t.csv", "a,b", "test"), ParseError);
  try {
    ReadTextFile("/nonexistent/t.csv");
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent/t.csv: cannot open file"));
  }
}

TEST(TextFile, SplitListAndWriteRead) {
  EXPECT_THAT(SplitList("a,,b,"), ElementsAre("a", "b"));
  EXPECT_THAT(SplitList(""), ElementsAre());
  EXPECT_THAT(SplitList("x y", ' '), ElementsAre("x", "y"));
  const std::string path = ::testing::TempDir() + "/text_file_test.txt";
  ASSERT_TRUE(WriteTextFile(path, "one\ntwo"));
  EXPECT_EQ(ReadTextFile(path), "one\ntwo");
  WriteTextFileOrThrow(path, std::string("a\0b", 3));
  EXPECT_EQ(ReadTextFile(path), std::string("a\0b", 3));
  EXPECT_FALSE(WriteTextFile("/nonexistent/dir/x.txt", "x"));
  EXPECT_THROW(WriteTextFileOrThrow("/nonexistent/dir/x.txt", "x"),
               std::runtime_error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace dynojepp
