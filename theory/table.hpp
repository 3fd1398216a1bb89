// Numeric tables from CSV files: a header row of column names, then numbers. Errors name the
// file, the line of the file (1-based, as an editor numbers it) and the column. A UTF-8 byte
// order mark (spreadsheets write one) is skipped.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace granflow::theory {

class TableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Table {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[c][row]
  std::string origin;
  // What can still be used but deserves a look: rows repeated exactly (each copy counts as an
  // independent measurement and shrinks the fitted errors by sqrt(copies)).
  std::vector<std::string> warnings;
  std::vector<std::size_t> lines;  // the file line of each data row (the header is a line too)

  std::size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  bool has(const std::string& name) const;
  // The column, or a TableError listing the columns present.
  const std::vector<double>& column(const std::string& name) const;
};

Table parse_csv(const std::string& text, const std::string& origin = "<text>");
Table read_csv(const std::string& path);

}  // namespace granflow::theory
