#include "theory/table.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace granflow::theory {

namespace {
std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}
}  // namespace

bool Table::has(const std::string& name) const {
  for (const auto& n : names)
    if (n == name) return true;
  return false;
}

const std::vector<double>& Table::column(const std::string& name) const {
  for (std::size_t c = 0; c < names.size(); ++c)
    if (names[c] == name) return columns[c];
  std::string present;
  for (const auto& n : names) present += (present.empty() ? "" : ", ") + n;
  throw TableError(origin + ": missing column '" + name + "' (columns present: " + present + ")");
}

Table parse_csv(const std::string& text, const std::string& origin) {
  Table t;
  t.origin = origin;
  const std::string bom = "\xEF\xBB\xBF";
  std::stringstream in(text.rfind(bom, 0) == 0 ? text.substr(bom.size()) : text);
  std::string line;
  std::size_t row = 0;
  std::map<std::vector<double>, std::size_t> first_line_of;
  while (std::getline(in, line)) {
    ++row;
    const std::string content = trim(line);
    if (content.empty() || content[0] == '#') continue;
    const auto cells = split(content);
    if (t.names.empty()) {
      t.names = cells;
      for (const auto& n : t.names)
        if (n.empty())
          throw TableError(origin + ": line " + std::to_string(row) + ": empty column name");
      t.columns.assign(t.names.size(), {});
      continue;
    }
    if (cells.size() != t.names.size())
      throw TableError(origin + ": line " + std::to_string(row) + " has " +
                       std::to_string(cells.size()) + " cells, the header has " +
                       std::to_string(t.names.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      errno = 0;
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || end != cells[c].c_str() + cells[c].size() || errno == ERANGE ||
          !std::isfinite(v))
        throw TableError(origin + ": line " + std::to_string(row) + ", column '" + t.names[c] +
                         "': '" + cells[c] + "' is not a finite number");
      t.columns[c].push_back(v);
    }
    t.lines.push_back(row);
    std::vector<double> values;
    for (const auto& col : t.columns) values.push_back(col.back());
    const auto [it, fresh] = first_line_of.emplace(values, row);
    if (!fresh)
      t.warnings.push_back(origin + ": line " + std::to_string(row) + " repeats line " +
                           std::to_string(it->second) +
                           " exactly (each copy counts as a measurement)");
  }
  if (t.names.empty()) throw TableError(origin + ": no header row");
  return t;
}

Table read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw TableError("cannot open table '" + path + "'");
  std::stringstream b;
  b << in.rdbuf();
  return parse_csv(b.str(), path);
}

}  // namespace granflow::theory
