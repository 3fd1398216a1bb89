// The sweep's table, a row per run, in two forms with the same columns: DIR/sweep.csv (plain CSV,
// a header line, for pandas and spreadsheets) and DIR/sweep.h5 (group /sweep, one dataset per
// column with its unit, and the classifier's rule and thresholds as attributes, for h5py).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "study/classifier.hpp"
#include "study/sweep_record.hpp"

namespace granflow::study {

struct TableContext {
  std::vector<std::string> varied_keys;  // the first columns, in --vary order
  ClassifierRule rule;
  std::string command;  // the command line that made the sweep
  std::string scene;    // the sweep's scene file ("" for the defaults)
};

// Both files go through their partial names (io/output_file.hpp); throws io::OutputError.
void write_sweep_csv(const std::string& path, const std::vector<PointRecord>& rows,
                     const TableContext& context);
void write_sweep_h5(const std::string& path, const std::vector<PointRecord>& rows,
                    const TableContext& context);

}  // namespace granflow::study
