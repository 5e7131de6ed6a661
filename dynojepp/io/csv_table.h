// The reader of the project's result tables (eval/experiment_table.h's
// results CSV, eval/sweep.h's sweep CSV): comma-separated, one fixed header
// line naming the columns, one row a line. Fields are split on ',' only
// (there is no quoting: the writers replace commas in text fields). Blank
// lines and a trailing '\r' are ignored. Every error is a ParseError
// "<path>:<line>: ..." and, for a field, names the column:
// "<path>:<line>: column steps: 'ten' is not an integer".
#ifndef DYNOJEPP_IO_CSV_TABLE_H_
#define DYNOJEPP_IO_CSV_TABLE_H_

#include <cstdint>
#include <string>
#include <vector>

namespace dynojepp {

// Splits one line on ',' ("a,,b," -> {"a", "", "b", ""}).
std::vector<std::string> SplitCsvLine(const std::string& line);

class CsvRow {
 public:
  int line() const { return line_; }
  const std::vector<std::string>& fields() const { return fields_; }
  const std::string& Text(int column) const { return fields_[column]; }
  // The whole field as a number (strtod: "nan" and "inf" included).
  double Number(int column) const;
  // The whole field as a number with an integral value in [min, max]
  // ("3", "3.0", "3e2"; written by the tables as integers).
  int64_t Integer(int column, int64_t min, int64_t max) const;
  // "<path>:<line>: column <name>: <message>".
  [[noreturn]] void Fail(int column, const std::string& message) const;
  // "<path>:<line>: <message>".
  [[noreturn]] void FailRow(const std::string& message) const;

 private:
  friend class CsvTable;
  std::string path_;
  int line_ = 0;
  std::vector<std::string> fields_;
  const std::vector<std::string>* columns_ = nullptr;
};

class CsvTable {
 public:
  // Parses `text` (read from `path`, for messages). `header` is the
  // expected header line (a trailing newline is ignored); it gives the
  // column names and count. what names the table in the header error ("results",
  // "sweep"). Throws ParseError if the text is empty, its first non-blank
  // line is not the header, or a row has the wrong number of fields.
  CsvTable(const std::string& text,
           const std::string& path,
           const std::string& header,
           const std::string& what);
  // Reads the file first (ParseError "<path>: cannot open file").
  static CsvTable Read(const std::string& path,
                       const std::string& header,
                       const std::string& what);

  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<CsvRow>& rows() const { return rows_; }

  CsvTable(const CsvTable&) = delete;
  CsvTable& operator=(const CsvTable&) = delete;
  CsvTable(CsvTable&& other) noexcept;

 private:
  std::vector<std::string> columns_;
  std::vector<CsvRow> rows_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_CSV_TABLE_H_
