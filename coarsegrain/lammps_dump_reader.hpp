// LAMMPS / LIGGGHTS `dump custom` text files, read frame by frame (memory: one frame).
#pragma once

#include <cstdint>
#include <fstream>

#include "coarsegrain/frame.hpp"

namespace granflow::cg {

class LammpsDumpReader : public TrajectoryReader {
 public:
  LammpsDumpReader(const std::string& path, const ReaderOptions& o);
  bool next(Frame& f) override;
  std::vector<double> frame_times() override;
  void rewind() override;
  std::string dimension_note() const override { return dim_note_; }
  std::string warning() const override { return dim_warning_; }

 private:
  [[noreturn]] void fail(const std::string& what) const;
  // One pass over the file: the frames' times, and the dimension from the data of every frame
  // (z constant and vz zero: 2D) unless forced.
  void scan();
  bool getline(std::string& line);
  void read_contacts(Frame& f);
  std::string path_;
  ReaderOptions opt_;
  std::ifstream in_;
  std::uint64_t file_bytes_ = 0;  // to refuse an atom count the file cannot hold
  std::size_t line_no_ = 0;
  long long last_step_ = 0;
  bool have_step_ = false;  // since the last rewind
  int dim_ = 0;             // 0 until scanned
  std::vector<double> times_;
  std::string dim_note_, dim_warning_;
  std::ifstream contacts_;
  std::size_t contact_line_ = 0;
  std::vector<std::string> contact_names_;
};

}  // namespace granflow::cg
