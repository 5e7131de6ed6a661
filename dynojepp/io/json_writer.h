// A small JSON value and writer for summaries and results: objects (keys in
// insertion order), arrays, numbers written with full precision (%.17g, so
// that a double reads back bit-exactly), strings escaped per RFC 8259, bools
// and null. Non-finite numbers have no JSON form and are written as null.
#ifndef DYNOJEPP_IO_JSON_WRITER_H_
#define DYNOJEPP_IO_JSON_WRITER_H_

#include <initializer_list>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace dynojepp {

class JsonValue {
 public:
  enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

  JsonValue() = default;  // null
  JsonValue(bool b) : type_(Type::kBool), bool_(b) {}
  JsonValue(double x) : type_(Type::kNumber), number_(x) {}
  JsonValue(int x) : type_(Type::kNumber), number_(x) {}
  JsonValue(long x) : type_(Type::kNumber), number_(static_cast<double>(x)) {}
  JsonValue(const char* s) : type_(Type::kString), string_(s) {}
  JsonValue(std::string s) : type_(Type::kString), string_(std::move(s)) {}

  static JsonValue Object() { return JsonValue(Type::kObject); }
  static JsonValue Array() { return JsonValue(Type::kArray); }
  // An array of numbers.
  static JsonValue Numbers(const std::vector<double>& values);

  Type type() const { return type_; }

  // Object: sets `key` (replacing an existing entry, keeping its position).
  // Turns a null value into an object. Returns *this for chaining.
  JsonValue& Set(const std::string& key, JsonValue value);
  // Array: appends. Turns a null value into an array.
  JsonValue& Append(JsonValue value);

  // Object lookup; nullptr if absent or not an object.
  const JsonValue* Find(const std::string& key) const;
  size_t size() const;  // entries of an array or object, else 0
  const JsonValue& operator[](size_t i) const;  // array element
  double number() const { return number_; }
  const std::string& string() const { return string_; }

  // indent < 0: compact on one line; otherwise pretty-printed with `indent`
  // spaces per level.
  void Write(std::ostream& out, int indent = 2) const;
  std::string ToString(int indent = 2) const;

 private:
  explicit JsonValue(Type type) : type_(type) {}
  void WriteAt(std::ostream& out, int indent, int level) const;

  Type type_ = Type::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<JsonValue> items_;   // array elements or object values
  std::vector<std::string> keys_;  // object keys, parallel to items_
};

// Escapes a string for inclusion in JSON, including the quotes.
std::string JsonQuote(const std::string& s);
// A number in JSON form: %.17g, or null if not finite.
std::string JsonNumber(double x);

// Writes `value` to `path` (pretty-printed, trailing newline). Returns false
// with a message in *error when the file cannot be written.
bool WriteJsonFile(const std::string& path,
                   const JsonValue& value,
                   std::string* error);

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_JSON_WRITER_H_
