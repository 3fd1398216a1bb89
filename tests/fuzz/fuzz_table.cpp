// Fuzz target: the CSV table reader of `granflow fit`. A bad table must be a TableError naming
// the line and column.
#include <cstddef>
#include <cstdint>
#include <string>

#include "theory/table.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const granflow::theory::Table t = granflow::theory::parse_csv(
        std::string(reinterpret_cast<const char*>(data), size), "f.csv");
    for (const auto& name : t.names) (void)t.column(name);
  } catch (const granflow::theory::TableError&) {
  }
  return 0;
}
