#include "coarsegrain/chunk_codec.hpp"

#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace granflow::cg {

bool invertible_pipeline(hid_t dcpl, std::vector<ChunkFilter>& filters) {
  const int n = H5Pget_nfilters(dcpl);
  if (n < 0) return false;
  std::vector<ChunkFilter> found;
  int deflates = 0;
  for (int k = 0; k < n; ++k) {
    unsigned flags = 0, config = 0;
    unsigned values[8] = {};
    std::size_t n_values = 8;
    char name[64];
    const H5Z_filter_t id = H5Pget_filter2(dcpl, static_cast<unsigned>(k), &flags, &n_values,
                                           values, sizeof name, name, &config);
    if (id == H5Z_FILTER_DEFLATE) {
      if (++deflates > 1) return false;  // an intermediate length this file would not know
      found.push_back({ChunkFilter::deflate, 0});
    } else if (id == H5Z_FILTER_SHUFFLE && n_values >= 1 && values[0] >= 1) {
      found.push_back({ChunkFilter::shuffle, values[0]});
    } else {
      return false;
    }
  }
  filters = std::move(found);
  return true;
}

namespace {

// Eight planes of 16 bytes (byte b of elements i..i+15 in plane b) to 16 elements of 8 bytes:
// three rounds of interleaving, bytes, then pairs, then quadruples.
#if defined(__SSE2__)
void unshuffle_eight_sse2(const unsigned char* in, std::size_t elements, unsigned char* out,
                          std::size_t& done) {
  std::size_t i = 0;
  for (; i + 16 <= elements; i += 16) {
    __m128i a[8];
    for (int b = 0; b < 8; ++b)
      a[b] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + b * elements + i));
    __m128i t[8], u[8];
    for (int b = 0; b < 4; ++b) {
      t[2 * b] = _mm_unpacklo_epi8(a[2 * b], a[2 * b + 1]);      // elements 0-7, bytes 2b, 2b+1
      t[2 * b + 1] = _mm_unpackhi_epi8(a[2 * b], a[2 * b + 1]);  // elements 8-15
    }
    for (int h = 0; h < 2; ++h) {  // bytes 0-3 (h = 0) or 4-7, of element groups of four
      const __m128i* p = t + 4 * h;
      u[4 * h + 0] = _mm_unpacklo_epi16(p[0], p[2]);  // elements 0-3
      u[4 * h + 1] = _mm_unpackhi_epi16(p[0], p[2]);  // 4-7
      u[4 * h + 2] = _mm_unpacklo_epi16(p[1], p[3]);  // 8-11
      u[4 * h + 3] = _mm_unpackhi_epi16(p[1], p[3]);  // 12-15
    }
    __m128i* o = reinterpret_cast<__m128i*>(out + 8 * i);
    for (int g = 0; g < 4; ++g) {  // elements 4g..4g+3, all eight bytes
      _mm_storeu_si128(o + 2 * g, _mm_unpacklo_epi32(u[g], u[4 + g]));
      _mm_storeu_si128(o + 2 * g + 1, _mm_unpackhi_epi32(u[g], u[4 + g]));
    }
  }
  done = i;
}
#endif

}  // namespace

void unshuffle(const unsigned char* in, std::size_t bytes, std::size_t element_bytes,
               unsigned char* out) {
  if (bytes == 0) return;  // (an empty buffer may be a null pointer, which memcpy refuses)
  const std::size_t elements = element_bytes > 0 ? bytes / element_bytes : 0;
  // As HDF5's filter: one element, or one-byte elements, are stored as they were.
  if (element_bytes <= 1 || elements <= 1) {
    std::memcpy(out, in, bytes);
    return;
  }
  std::size_t first = 0;
#if defined(__SSE2__)
  if (element_bytes == 8) unshuffle_eight_sse2(in, elements, out, first);
#endif
  for (std::size_t i = first; i < elements; ++i)
    for (std::size_t b = 0; b < element_bytes; ++b)
      out[i * element_bytes + b] = in[b * elements + i];
  const std::size_t whole = elements * element_bytes;
  std::memcpy(out + whole, in + whole, bytes - whole);
}

std::string skipped_filters_damage(std::uint32_t skipped, std::size_t stored_bytes,
                                   std::size_t chunk_bytes) {
  return "is marked as stored with filters skipped (mask " + std::to_string(skipped) +
         ") but holds " + std::to_string(stored_bytes) + " bytes, " +
         (stored_bytes < chunk_bytes ? "fewer than" : "not") + " the " +
         std::to_string(chunk_bytes) + " of an unfiltered chunk: the file is damaged";
}

ChunkDecoder::ChunkDecoder() = default;

ChunkDecoder::~ChunkDecoder() {
  if (stream_ready_) inflateEnd(&stream_);
}

std::string ChunkDecoder::inflate_exactly(const unsigned char* in, std::size_t in_bytes,
                                          unsigned char* out, std::size_t out_bytes) {
  // One stream, reset for each chunk: inflateInit allocates its window every time.
  const int ready = stream_ready_ ? inflateReset(&stream_) : inflateInit(&stream_);
  if (ready != Z_OK) return "zlib could not start inflating (" + std::to_string(ready) + ")";
  stream_ready_ = true;
  if (in_bytes > UINT32_MAX || out_bytes > UINT32_MAX)
    return "a chunk larger than zlib's 4 GiB input or output";
  stream_.next_in = const_cast<unsigned char*>(in);
  stream_.avail_in = static_cast<uInt>(in_bytes);
  stream_.next_out = out;
  stream_.avail_out = static_cast<uInt>(out_bytes);
  const int r = inflate(&stream_, Z_FINISH);
  // Bytes after the stream's end are ignored, as HDF5's deflate filter ignores them.
  if (r == Z_STREAM_END && stream_.avail_out == 0) return {};
  if (r == Z_STREAM_END)
    return "its deflate stream ends after " + std::to_string(out_bytes - stream_.avail_out) +
           " of the chunk's " + std::to_string(out_bytes) + " bytes";
  if (r == Z_BUF_ERROR && stream_.avail_out == 0)
    return "its deflate stream holds more than the chunk's " + std::to_string(out_bytes) + " bytes";
  if (r == Z_BUF_ERROR)
    return "its deflate stream stops after " + std::to_string(out_bytes - stream_.avail_out) +
           " of the chunk's " + std::to_string(out_bytes) + " bytes (cut short)";
  return std::string("its deflate stream is damaged (zlib: ") +
         (stream_.msg ? stream_.msg : "error " + std::to_string(r)) + ")";
}

std::string ChunkDecoder::decode(const std::vector<ChunkFilter>& pipeline, std::uint32_t skipped,
                                 const unsigned char* stored, std::size_t stored_bytes,
                                 unsigned char* out, std::size_t chunk_bytes) {
  std::vector<const ChunkFilter*> undo;  // the filters applied, last applied first
  bool inflates = false;
  for (std::size_t k = pipeline.size(); k-- > 0;) {
    if (k < 32 && (skipped >> k & 1u)) continue;
    undo.push_back(&pipeline[k]);
    inflates = inflates || pipeline[k].kind == ChunkFilter::deflate;
  }
  // Without an inflate every stage keeps the length: the stored bytes must be a whole chunk's
  // (libhdf5 1.10.8 would copy a whole chunk out of a shorter buffer).
  if (!inflates && stored_bytes != chunk_bytes)
    return skipped_filters_damage(skipped, stored_bytes, chunk_bytes);
  const unsigned char* in = stored;
  std::size_t in_bytes = stored_bytes;
  if (undo.empty()) {
    if (in_bytes > 0) std::memcpy(out, in, in_bytes);
    return {};
  }
  for (std::size_t s = 0; s < undo.size(); ++s) {
    const bool last = s + 1 == undo.size();
    // Each filter's output goes to `out` if it is the last to undo, else to the stage buffer
    // the input is not in.
    const std::size_t out_bytes = undo[s]->kind == ChunkFilter::deflate ? chunk_bytes : in_bytes;
    unsigned char* to = out;
    if (!last) {
      std::vector<unsigned char>& stage = stage_[s % 2];
      stage.resize(out_bytes);
      to = stage.data();
    }
    if (undo[s]->kind == ChunkFilter::deflate) {
      std::string why = inflate_exactly(in, in_bytes, to, out_bytes);
      if (!why.empty()) return why;
    } else {
      unshuffle(in, in_bytes, undo[s]->element_bytes, to);
    }
    in = to;
    in_bytes = out_bytes;
  }
  return {};
}

}  // namespace granflow::cg
