// The inverse of HDF5's shuffle and deflate filters, for chunks read as stored
// (H5Dread_chunk). Reading a frame through H5Dread spent more than a third of the reader's time
// in HDF5 itself around zlib (its chunk cache, copies, the filter pipeline's bookkeeping and
// its byte-by-byte unshuffle: bench/README.md "The H5MD reader's own chunk decode"); decoding
// here leaves zlib's inflate as the only large part. The decoder makes no HDF5 call: one per
// thread may run beside the one thread that talks to HDF5.
#pragma once

#include <hdf5.h>
#include <zlib.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace granflow::cg {

// One filter of a dataset's pipeline, in the order HDF5 applied them on writing.
struct ChunkFilter {
  enum Kind { shuffle, deflate } kind;
  std::size_t element_bytes = 0;  // shuffle: the size of the elements it interleaved
};

// The pipeline of a dataset creation property list when every filter in it is one this file
// inverts (shuffle, and deflate at most once); false with `filters` untouched otherwise
// (fletcher32, szip, ...: the caller then reads through HDF5).
bool invertible_pipeline(hid_t dcpl, std::vector<ChunkFilter>& filters);

// The bytes HDF5's shuffle filter wrote for `bytes` bytes of elements of `element_bytes`
// (byte 0 of every element, then byte 1, ...; the bytes past the last whole element as they
// were), put back in element order. `in` and `out` do not overlap.
void unshuffle(const unsigned char* in, std::size_t bytes, std::size_t element_bytes,
               unsigned char* out);

// Why a chunk whose filter mask marks every size-changing filter skipped cannot be what it
// says: a writer skips an optional filter only by storing its input as it is, i.e. a whole
// chunk's bytes, so `stored_bytes` other than `chunk_bytes` is damage.
std::string skipped_filters_damage(std::uint32_t skipped, std::size_t stored_bytes,
                                   std::size_t chunk_bytes);

class ChunkDecoder {
 public:
  ChunkDecoder();
  ~ChunkDecoder();
  ChunkDecoder(const ChunkDecoder&) = delete;
  ChunkDecoder& operator=(const ChunkDecoder&) = delete;

  // The chunk of `chunk_bytes` unfiltered bytes from its `stored_bytes` stored ones, through
  // the inverse of each filter of `pipeline` that `skipped` (H5Dread_chunk's filter mask: bit
  // k set, filter k was skipped) does not mark, the last filter first. Empty on success, else
  // why the bytes are not such a chunk (a damaged deflate stream, a stream of another length,
  // a chunk whose filters are all skipped but which holds fewer bytes than a whole one).
  std::string decode(const std::vector<ChunkFilter>& pipeline, std::uint32_t skipped,
                     const unsigned char* stored, std::size_t stored_bytes, unsigned char* out,
                     std::size_t chunk_bytes);

 private:
  // Inflates `in` into exactly `out_bytes` of `out`; empty or the reason.
  std::string inflate_exactly(const unsigned char* in, std::size_t in_bytes, unsigned char* out,
                              std::size_t out_bytes);
  z_stream stream_{};
  bool stream_ready_ = false;
  std::vector<unsigned char> stage_[2];  // between filters
};

}  // namespace granflow::cg
