// Numeric tables from CSV files: a header row of column names, then numbers. Errors name the
// file, the row (1-based, header = row 1) and the column.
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

  std::size_t rows() const { return columns.empty() ? 0 : columns[0].size(); }
  bool has(const std::string& name) const;
  // The column, or a TableError listing the columns present.
  const std::vector<double>& column(const std::string& name) const;
};

Table parse_csv(const std::string& text, const std::string& origin = "<text>");
Table read_csv(const std::string& path);

}  // namespace granflow::theory
