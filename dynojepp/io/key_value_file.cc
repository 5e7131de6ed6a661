#include "dynojepp/io/key_value_file.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace dynojepp {
namespace {

std::string Trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const auto end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

// Strips a '#' comment that is not inside quotes.
std::string StripComment(const std::string& s) {
  char quote = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#') {
      return s.substr(0, i);
    }
  }
  return s;
}

std::string Unquote(const std::string& s) {
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') &&
      s.back() == s.front()) {
    return s.substr(1, s.size() - 2);
  }
  return s;
}

bool ParseDouble(const std::string& text, double* out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (errno == ERANGE || end == text.c_str() || *end != '\0') return false;
  *out = v;
  return true;
}

}  // namespace

KeyValueFile KeyValueFile::Read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path + ": cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return Parse(buffer.str(), path);
}

KeyValueFile KeyValueFile::Parse(const std::string& text,
                                 const std::string& path) {
  KeyValueFile file;
  file.path_ = path;
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    if (raw.find('\0') != std::string::npos) {
      throw ParseError(path + ":" + std::to_string(line) +
                       ": binary data in a text file");
    }
    const std::string content = StripComment(raw);
    if (Trim(content).empty()) continue;
    if (Trim(content) == "---" || Trim(content) == "...") continue;
    KeyValueEntry e;
    e.line = line;
    e.indent = static_cast<int>(content.find_first_not_of(' '));
    if (content[e.indent] == '\t') {
      throw ParseError(path + ":" + std::to_string(line) +
                       ": tabs are not allowed for indentation");
    }
    const auto colon = content.find(':');
    if (colon == std::string::npos) {
      throw ParseError(path + ":" + std::to_string(line) +
                       ": expected 'key: value', got '" + Trim(content) + "'");
    }
    e.key = Trim(content.substr(0, colon));
    e.value = Unquote(Trim(content.substr(colon + 1)));
    if (e.key.empty()) {
      throw ParseError(path + ":" + std::to_string(line) + ": empty key");
    }
    file.entries_.push_back(std::move(e));
  }
  return file;
}

const KeyValueEntry* KeyValueFile::Find(const std::string& key) const {
  for (const auto& e : entries_) {
    if (e.indent == 0 && e.key == key) return &e;
  }
  return nullptr;
}

const KeyValueEntry& KeyValueFile::Require(const std::string& key) const {
  const KeyValueEntry* e = Find(key);
  if (e == nullptr) throw ParseError(path_ + ": missing field '" + key + "'");
  return *e;
}

std::string KeyValueFile::Where(const KeyValueEntry& e) const {
  return path_ + ":" + std::to_string(e.line) + ": " + e.key;
}

void KeyValueFile::Fail(const KeyValueEntry& e,
                        const std::string& message) const {
  throw ParseError(Where(e) + ": " + message);
}

double KeyValueFile::ToDouble(const KeyValueEntry& e) const {
  double v = 0.0;
  if (!ParseDouble(e.value, &v) || !std::isfinite(v)) {
    Fail(e, "expected a finite number, got '" + e.value + "'");
  }
  return v;
}

int KeyValueFile::ToInt(const KeyValueEntry& e) const {
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(e.value.c_str(), &end, 10);
  if (e.value.empty() || errno == ERANGE || *end != '\0' || v < -2147483647L ||
      v > 2147483647L) {
    Fail(e, "expected an integer, got '" + e.value + "'");
  }
  return static_cast<int>(v);
}

bool KeyValueFile::ToBool(const KeyValueEntry& e) const {
  const std::string& v = e.value;
  if (v == "true" || v == "True" || v == "1" || v == "yes") return true;
  if (v == "false" || v == "False" || v == "0" || v == "no") return false;
  Fail(e, "expected true or false, got '" + v + "'");
}

std::vector<double> KeyValueFile::ToDoubles(const KeyValueEntry& e,
                                            int expected_size) const {
  std::string text = e.value;
  if (!text.empty() && text.front() == '[') {
    if (text.back() != ']') Fail(e, "unterminated '['");
    text = text.substr(1, text.size() - 2);
  }
  for (char& c : text) {
    if (c == ',') c = ' ';
  }
  std::istringstream in(text);
  std::vector<double> values;
  std::string token;
  while (in >> token) {
    double v = 0.0;
    if (!ParseDouble(token, &v) || !std::isfinite(v)) {
      Fail(e, "expected a finite number, got '" + token + "'");
    }
    values.push_back(v);
  }
  if (expected_size >= 0 && static_cast<int>(values.size()) != expected_size) {
    Fail(e,
         "expected " + std::to_string(expected_size) + " numbers, got " +
             std::to_string(values.size()));
  }
  return values;
}

}  // namespace dynojepp
