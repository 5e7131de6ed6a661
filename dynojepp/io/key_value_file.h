// A reader for the flat "key: value" text files the project reads (ROS
// map_server YAML, scenarios, dataset headers): one entry a line, '#' starts a
// comment, blank lines are skipped, leading indentation is kept so that a
// caller can group entries under a header line ("object:" followed by
// indented entries). Values keep their text; helpers parse numbers and
// vectors and report errors as "file:line: field: message".
#ifndef DYNOJEPP_IO_KEY_VALUE_FILE_H_
#define DYNOJEPP_IO_KEY_VALUE_FILE_H_

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace dynojepp {

// Thrown for every malformed input file; what() names file, line and field.
class ParseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct KeyValueEntry {
  int line = 0;       // 1-based line number in the file
  int indent = 0;     // leading spaces
  std::string key;    // without the trailing ':'
  std::string value;  // trimmed, quotes removed, may be empty ("header:")
};

class KeyValueFile {
 public:
  // Reads and tokenises path; throws ParseError if it cannot be opened or a
  // line is not of the form "key: value".
  static KeyValueFile Read(const std::string& path);
  // Parses text as if it were the content of a file named path.
  static KeyValueFile Parse(const std::string& text, const std::string& path);

  const std::string& path() const { return path_; }
  const std::vector<KeyValueEntry>& entries() const { return entries_; }

  // The first top-level (indent 0) entry with this key, if any.
  const KeyValueEntry* Find(const std::string& key) const;
  // As Find, but throws ParseError "path: missing field 'key'".
  const KeyValueEntry& Require(const std::string& key) const;

  // Value parsers: throw ParseError "path:line: key: expected ...".
  double ToDouble(const KeyValueEntry& e) const;
  int ToInt(const KeyValueEntry& e) const;
  bool ToBool(const KeyValueEntry& e) const;
  // A list of numbers written "[a, b, c]" or "a b c" or "a, b, c"; if
  // expected_size >= 0 the count must match.
  std::vector<double> ToDoubles(const KeyValueEntry& e,
                                int expected_size = -1) const;

  // "path:line: key: message", for callers' own checks.
  std::string Where(const KeyValueEntry& e) const;
  [[noreturn]] void Fail(const KeyValueEntry& e, const std::string& message) const;

 private:
  std::string path_;
  std::vector<KeyValueEntry> entries_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_KEY_VALUE_FILE_H_
