#include "dynojepp/io/json_writer.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

namespace dynojepp {

JsonValue JsonValue::Numbers(const std::vector<double>& values) {
  JsonValue array = Array();
  for (double v : values) array.Append(v);
  return array;
}

JsonValue& JsonValue::Set(const std::string& key, JsonValue value) {
  if (type_ == Type::kNull) type_ = Type::kObject;
  for (size_t i = 0; i < keys_.size(); ++i) {
    if (keys_[i] == key) {
      items_[i] = std::move(value);
      return *this;
    }
  }
  keys_.push_back(key);
  items_.push_back(std::move(value));
  return *this;
}

JsonValue& JsonValue::Append(JsonValue value) {
  if (type_ == Type::kNull) type_ = Type::kArray;
  items_.push_back(std::move(value));
  return *this;
}

const JsonValue* JsonValue::Find(const std::string& key) const {
  if (type_ != Type::kObject) return nullptr;
  for (size_t i = 0; i < keys_.size(); ++i) {
    if (keys_[i] == key) return &items_[i];
  }
  return nullptr;
}

size_t JsonValue::size() const {
  return type_ == Type::kArray || type_ == Type::kObject ? items_.size() : 0;
}

const JsonValue& JsonValue::operator[](size_t i) const { return items_.at(i); }

std::string JsonQuote(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
          out += buffer;
        } else {
          out += c;  // UTF-8 bytes pass through unchanged.
        }
    }
  }
  out += '"';
  return out;
}

std::string JsonNumber(double x) {
  if (!std::isfinite(x)) return "null";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", x);
  return buffer;
}

void JsonValue::Write(std::ostream& out, int indent) const {
  WriteAt(out, indent, 0);
}

std::string JsonValue::ToString(int indent) const {
  std::ostringstream out;
  Write(out, indent);
  return out.str();
}

void JsonValue::WriteAt(std::ostream& out, int indent, int level) const {
  const bool pretty = indent >= 0;
  auto newline = [&](int lvl) {
    if (pretty) out << '\n' << std::string(indent * lvl, ' ');
  };
  switch (type_) {
    case Type::kNull:
      out << "null";
      return;
    case Type::kBool:
      out << (bool_ ? "true" : "false");
      return;
    case Type::kNumber:
      out << JsonNumber(number_);
      return;
    case Type::kString:
      out << JsonQuote(string_);
      return;
    case Type::kArray: {
      if (items_.empty()) {
        out << "[]";
        return;
      }
      // Arrays of scalars stay on one line: vectors and matrices read well.
      bool scalars = true;
      for (const JsonValue& v : items_) {
        scalars =
            scalars && v.type_ != Type::kArray && v.type_ != Type::kObject;
      }
      out << '[';
      for (size_t i = 0; i < items_.size(); ++i) {
        if (i > 0) out << (pretty && scalars ? ", " : ",");
        if (!scalars) newline(level + 1);
        items_[i].WriteAt(out, indent, level + 1);
      }
      if (!scalars) newline(level);
      out << ']';
      return;
    }
    case Type::kObject: {
      if (items_.empty()) {
        out << "{}";
        return;
      }
      out << '{';
      for (size_t i = 0; i < items_.size(); ++i) {
        if (i > 0) out << ',';
        newline(level + 1);
        out << JsonQuote(keys_[i]) << (pretty ? ": " : ":");
        items_[i].WriteAt(out, indent, level + 1);
      }
      newline(level);
      out << '}';
      return;
    }
  }
}

bool WriteJsonFile(const std::string& path,
                   const JsonValue& value,
                   std::string* error) {
  std::ofstream file(path);
  if (!file) {
    if (error != nullptr) {
      *error = "cannot open " + path + " for writing: " + std::strerror(errno);
    }
    return false;
  }
  value.Write(file, 2);
  file << '\n';
  file.close();
  if (!file) {
    if (error != nullptr) *error = "failed writing " + path;
    return false;
  }
  return true;
}

}  // namespace dynojepp
