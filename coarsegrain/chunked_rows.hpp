// Rows of a chunked, filtered HDF5 dataset read as their chunks are stored (H5Dread_chunk) and
// decoded in this process (chunk_codec.hpp), for the datasets whose every filter that file
// inverts; the others are read through H5Dread.
#pragma once

#include <hdf5.h>

#include <memory>
#include <string>
#include <vector>

#include "coarsegrain/chunk_codec.hpp"

namespace granflow::cg {

// A TrajectoryError naming the file, the dataset and the chunk at `at`: "PATH: 'NAME' chunk at
// (a,b,c) WHY". Both ways of reading a chunk (here and through H5Dread) refuse damage so.
[[noreturn]] void refuse_damaged_chunk(const std::string& path, const std::string& name,
                                       const std::vector<hsize_t>& at, const std::string& why);

class ChunkedRows {
 public:
  // nullptr unless the dataset (of extent `dims`, creation properties `dcpl`) is chunked with
  // chunks spanning every dimension past the second, its filters are ones chunk_codec inverts,
  // its values are stored as a native double or 64-bit integer, and a chunk never written
  // reads as a fill value. `path` and `name` go into the errors.
  static std::unique_ptr<ChunkedRows> open(hid_t dataset, hid_t dcpl,
                                           const std::vector<hsize_t>& dims,
                                           const std::string& path, const std::string& name);

  // H5T_NATIVE_DOUBLE or H5T_NATIVE_LLONG: the memory type read() gives.
  hid_t stored_as() const { return stored_as_; }

  // Rows [first, first + rows) along dimension 0, whole along the others, into `out` (rows x
  // the rest of dims, row-major). A chunk never written gives the fill value, as H5Dread
  // does; a damaged chunk or chunk index is a TrajectoryError naming the chunk.
  void read(hsize_t first, hsize_t rows, void* out);

 private:
  ChunkedRows() = default;
  // The chunk at `at` into decoded_.
  void load(const std::vector<hsize_t>& at);
  // The chunk at `at`'s stored bytes into `stored`; false for a chunk never written.
  bool stored_size(const std::vector<hsize_t>& at, hsize_t& stored) const;
  [[noreturn]] void failed(const std::string& what) const;  // an HDF5 call, with its reason

  hid_t dataset_ = -1;  // not owned
  std::vector<hsize_t> dims_, chunk_;
  std::size_t value_bytes_ = 0, chunk_bytes_ = 0;
  hid_t stored_as_ = -1;
  std::vector<ChunkFilter> pipeline_;
  std::vector<unsigned char> fill_;  // one value
  std::string path_, name_;
  ChunkDecoder decoder_;
  std::vector<unsigned char> stored_, decoded_;  // one chunk, kept between reads
  std::vector<hsize_t> decoded_at_;              // where decoded_ is from; empty: nowhere
};

}  // namespace granflow::cg
