#include "dynojepp/io/json_writer.h"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "gtest/gtest.h"

namespace dynojepp {
namespace {

// A strict recursive-descent JSON reader (RFC 8259, \u escapes below 0x80
// only), independent of the writer, to check that the output parses and
// round-trips.
class Reader {
 public:
  explicit Reader(const std::string& text) : s_(text) {}
  bool Parse(JsonValue* out) {
    if (!Value(out)) return false;
    Skip();
    return i_ == s_.size();
  }

 private:
  void Skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_])))
      ++i_;
  }
  bool Literal(const char* word) {
    const size_t n = std::strlen(word);
    if (s_.compare(i_, n, word) != 0) return false;
    i_ += n;
    return true;
  }
  bool String(std::string* out) {
    if (s_[i_] != '"') return false;
    ++i_;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (static_cast<unsigned char>(c) < 0x20) return false;
      if (c == '\\') {
        if (i_ >= s_.size()) return false;
        const char e = s_[i_++];
        switch (e) {
          case '"':
            c = '"';
            break;
          case '\\':
            c = '\\';
            break;
          case '/':
            c = '/';
            break;
          case 'b':
            c = '\b';
            break;
          case 'f':
            c = '\f';
            break;
          case 'n':
            c = '\n';
            break;
          case 'r':
            c = '\r';
            break;
          case 't':
            c = '\t';
            break;
          case 'u': {
            if (i_ + 4 > s_.size()) return false;
            const long code =
                std::strtol(s_.substr(i_, 4).c_str(), nullptr, 16);
            i_ += 4;
            if (code >= 0x80) return false;
            c = static_cast<char>(code);
            break;
          }
          default:
            return false;
        }
      }
      out->push_back(c);
    }
    if (i_ >= s_.size()) return false;
    ++i_;
    return true;
  }
  bool Value(JsonValue* out) {
    Skip();
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      *out = JsonValue::Object();
      Skip();
      if (s_[i_] == '}') return ++i_, true;
      while (true) {
        Skip();
        std::string key;
        if (!String(&key)) return false;
        Skip();
        if (s_[i_++] != ':') return false;
        JsonValue v;
        if (!Value(&v)) return false;
        out->Set(key, v);
        Skip();
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (s_[i_] == '}') return ++i_, true;
        return false;
      }
    }
    if (c == '[') {
      ++i_;
      *out = JsonValue::Array();
      Skip();
      if (s_[i_] == ']') return ++i_, true;
      while (true) {
        JsonValue v;
        if (!Value(&v)) return false;
        out->Append(v);
        Skip();
        if (s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (s_[i_] == ']') return ++i_, true;
        return false;
      }
    }
    if (c == '"') {
      std::string str;
      if (!String(&str)) return false;
      *out = JsonValue(str);
      return true;
    }
    if (Literal("true")) return *out = JsonValue(true), true;
    if (Literal("false")) return *out = JsonValue(false), true;
    if (Literal("null")) return *out = JsonValue(), true;
    const char* begin = s_.c_str() + i_;
    char* end = nullptr;
    const double x = std::strtod(begin, &end);
    if (end == begin) return false;
    i_ += end - begin;
    *out = JsonValue(x);
    return true;
  }

  const std::string& s_;
  size_t i_ = 0;
};

JsonValue Sample() {
  JsonValue inner = JsonValue::Object();
  inner.Set("pi", M_PI)
      .Set("tiny", 1e-300)
      .Set("third", 1.0 / 3.0)
      .Set("neg", -0.1);
  JsonValue root = JsonValue::Object();
  root.Set("name", "quote \" backslash \\ newline \n tab \t bell \x07")
      .Set("flag", true)
      .Set("off", false)
      .Set("none", JsonValue())
      .Set("count", 42)
      .Set("numbers", JsonValue::Numbers({1.0, 0.1, 2.5e-17}))
      .Set("nested", inner)
      .Set("empty_array", JsonValue::Array())
      .Set("empty_object", JsonValue::Object());
  JsonValue list = JsonValue::Array();
  list.Append(JsonValue::Numbers({1, 2})).Append(inner).Append("s");
  root.Set("list", list);
  return root;
}

void ExpectRoundTrip(int indent) {
  const JsonValue sample = Sample();
  const std::string text = sample.ToString(indent);
  JsonValue parsed;
  ASSERT_TRUE(Reader(text).Parse(&parsed)) << text;
  EXPECT_EQ(parsed.ToString(indent), text);
  EXPECT_EQ(parsed.Find("name")->string(), sample.Find("name")->string());
  const JsonValue* nested = parsed.Find("nested");
  ASSERT_NE(nested, nullptr);
  // Full precision: doubles read back bit-exactly.
  EXPECT_EQ(nested->Find("pi")->number(), M_PI);
  EXPECT_EQ(nested->Find("third")->number(), 1.0 / 3.0);
  EXPECT_EQ(nested->Find("tiny")->number(), 1e-300);
  EXPECT_EQ((*parsed.Find("numbers"))[2].number(), 2.5e-17);
  EXPECT_EQ(parsed.Find("list")->size(), 3u);
  EXPECT_EQ(parsed.Find("none")->type(), JsonValue::Type::kNull);
}

TEST(JsonWriterTest, PrettyOutputParsesAndRoundTrips) { ExpectRoundTrip(2); }
TEST(JsonWriterTest, CompactOutputParsesAndRoundTrips) {
  ExpectRoundTrip(-1);
  EXPECT_EQ(Sample().ToString(-1).find('\n'), std::string::npos);
}

TEST(JsonWriterTest, EscapesControlCharacters) {
  EXPECT_EQ(JsonQuote("a\"b\\c\n\x01"), "\"a\\\"b\\\\c\\n\\u0001\"");
  EXPECT_EQ(JsonQuote("caf\xc3\xa9"),
            "\"caf\xc3\xa9\"");  // UTF-8 passes through
}

TEST(JsonWriterTest, NonFiniteNumbersBecomeNull) {
  EXPECT_EQ(JsonNumber(std::numeric_limits<double>::quiet_NaN()), "null");
  EXPECT_EQ(JsonNumber(HUGE_VAL), "null");
  EXPECT_EQ(JsonNumber(0.1), "0.10000000000000001");
}

TEST(JsonWriterTest, SetReplacesKeepingOrder) {
  JsonValue o = JsonValue::Object();
  o.Set("a", 1).Set("b", 2).Set("a", 3);
  EXPECT_EQ(o.ToString(-1), "{\"a\":3,\"b\":2}");
}

TEST(JsonWriterTest, WritesFilesAndReportsFailures) {
  const std::string path =
      std::string(DYNOJEPP_BINARY_DIR) + "/json_writer_test.json";
  std::string error;
  ASSERT_TRUE(WriteJsonFile(path, Sample(), &error)) << error;
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  JsonValue parsed;
  EXPECT_TRUE(Reader(text.str()).Parse(&parsed));
  std::remove(path.c_str());
  EXPECT_FALSE(WriteJsonFile("/nonexistent-dir/x.json", Sample(), &error));
  EXPECT_NE(error.find("/nonexistent-dir/x.json"), std::string::npos);
}

}  // namespace
}  // namespace dynojepp
