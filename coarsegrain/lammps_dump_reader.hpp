// LAMMPS / LIGGGHTS `dump custom` text files, plain or gzip-compressed, read frame by frame
// (memory: one frame); the time step and channel from the sidecar DUMP.granflow when there is one
// (dump_sidecar.hpp). Positions from x|xu|xs|xsu (and y, z alike), the first present in that
// order: wrapped, unwrapped, scaled, scaled unwrapped.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>

#include "coarsegrain/frame.hpp"
#include "coarsegrain/text_lines.hpp"

namespace granflow::cg {

// Where a frame's coordinate along one axis comes from: its column and whether it is scaled
// (a fraction of the box, x = lo + s (hi - lo)).
struct AxisColumn {
  int column = -1;  // -1: absent
  bool scaled = false;
  std::string name;
};
// The position column of each axis from an 'ITEM: ATOMS' header's names (name -> index).
std::array<AxisColumn, 3> position_columns(const std::map<std::string, int>& col);

class LammpsDumpReader : public TrajectoryReader {
 public:
  LammpsDumpReader(const std::string& path, const ReaderOptions& o);
  bool next(Frame& f) override;
  std::vector<double> frame_times() override;
  void rewind() override;
  std::string dimension_note() const override { return dim_note_; }
  std::string warning() const override { return dim_warning_; }
  // From the sidecar DUMP.granflow that `granflow export lammps` writes (dump_sidecar.hpp).
  std::optional<io::ChannelGeometry> channel() const override { return channel_; }

 private:
  [[noreturn]] void fail(const std::string& what) const;
  // One pass over the file: the frames' times, and the dimension from the data of every frame
  // (z constant and vz zero: 2D) unless forced.
  void scan();
  bool getline(std::string& line);
  void read_contacts(Frame& f);
  std::string path_;
  ReaderOptions opt_;
  TextLines in_;
  long long last_step_ = 0;
  bool have_step_ = false;  // since the last rewind
  int dim_ = 0;             // 0 until scanned
  std::vector<double> times_;
  std::string dim_note_, dim_warning_;
  std::optional<TextLines> contacts_;
  std::vector<std::string> contact_names_;
  std::optional<io::ChannelGeometry> channel_;
};

}  // namespace granflow::cg
