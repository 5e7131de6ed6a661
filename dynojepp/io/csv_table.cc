#include "dynojepp/io/csv_table.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "dynojepp/io/key_value_file.h"
#include "dynojepp/io/text_file.h"

namespace dynojepp {
namespace {

std::string WithoutNewline(const std::string& s) {
  return !s.empty() && s.back() == '\n' ? s.substr(0, s.size() - 1) : s;
}

}  // namespace

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

double CsvRow::Number(int column) const {
  const std::string& s = fields_[column];
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0') Fail(column, "'" + s + "' is not a number");
  return x;
}

int64_t CsvRow::Integer(int column, int64_t min, int64_t max) const {
  const double x = Number(column);
  if (x != std::floor(x)) {
    Fail(column, "'" + fields_[column] + "' is not an integer");
  }
  if (!(x >= static_cast<double>(min) && x <= static_cast<double>(max))) {
    Fail(column,
         "'" + fields_[column] + "' is outside [" + std::to_string(min) + ", " +
             std::to_string(max) + "]");
  }
  return static_cast<int64_t>(x);
}

void CsvRow::Fail(int column, const std::string& message) const {
  FailRow("column " + (*columns_)[column] + ": " + message);
}

void CsvRow::FailRow(const std::string& message) const {
  throw ParseError(path_ + ":" + std::to_string(line_) + ": " + message);
}

CsvTable::CsvTable(const std::string& text,
                   const std::string& path,
                   const std::string& header,
                   const std::string& what)
    : columns_(SplitCsvLine(WithoutNewline(header))) {
  const std::string expected = WithoutNewline(header);
  std::istringstream in(text);
  std::string line;
  int number = 0;
  bool seen_header = false;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::string where = path + ":" + std::to_string(number) + ": ";
    if (!seen_header) {
      if (line != expected) {
        throw ParseError(where + "expected the " + what + " header '" +
                         expected + "'");
      }
      seen_header = true;
      continue;
    }
    CsvRow row;
    row.path_ = path;
    row.line_ = number;
    row.fields_ = SplitCsvLine(line);
    if (row.fields_.size() != columns_.size()) {
      throw ParseError(where + "expected " + std::to_string(columns_.size()) +
                       " fields, found " + std::to_string(row.fields_.size()));
    }
    rows_.push_back(std::move(row));
  }
  if (!seen_header) {
    throw ParseError(path + ": empty (no " + what + " header)");
  }
  for (CsvRow& r : rows_) r.columns_ = &columns_;
}

CsvTable::CsvTable(CsvTable&& other) noexcept
    : columns_(std::move(other.columns_)), rows_(std::move(other.rows_)) {
  for (CsvRow& r : rows_) r.columns_ = &columns_;
}

CsvTable CsvTable::Read(const std::string& path,
                        const std::string& header,
                        const std::string& what) {
  return CsvTable(ReadTextFile(path), path, header, what);
}

}  // namespace dynojepp
