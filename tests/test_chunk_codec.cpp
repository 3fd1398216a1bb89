// The reader's own chunk decode (coarsegrain/chunk_codec.hpp, chunked_rows.hpp) against HDF5's
// filters and H5Dread, the independent implementation: every value the same bytes.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "coarsegrain/chunk_codec.hpp"
#include "coarsegrain/chunked_rows.hpp"
#include "coarsegrain/frame.hpp"

using namespace granflow::cg;

namespace {

std::vector<unsigned char> random_bytes(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<unsigned char> b(n);
  for (auto& x : b) x = static_cast<unsigned char>(rng());
  return b;
}

std::string scratch(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("granflow_chunk_codec_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

// A chunked dataset of `dims`, `chunk`, the filters `pipeline` in order, values of `type`
// (double or int64, the fill value -7), written in the rows [0, written_rows) and, of those,
// only the columns [0, written_columns): the other chunks are never written.
struct Layout {
  std::vector<hsize_t> dims, chunk;
  std::vector<ChunkFilter::Kind> pipeline;
  hid_t type;
  hsize_t written_rows, written_columns;
};

hid_t make_dataset(hid_t file, const std::string& name, const Layout& l, std::uint64_t seed) {
  const int rank = static_cast<int>(l.dims.size());
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, rank, l.chunk.data());
  for (ChunkFilter::Kind k : l.pipeline) {
    if (k == ChunkFilter::shuffle) H5Pset_shuffle(dcpl);
    if (k == ChunkFilter::deflate) H5Pset_deflate(dcpl, 4);
  }
  const double fill_d = -7;
  const long long fill_i = -7;
  H5Pset_fill_value(dcpl, l.type,
                    l.type == H5T_NATIVE_DOUBLE ? static_cast<const void*>(&fill_d)
                                                : static_cast<const void*>(&fill_i));
  const hid_t space = H5Screate_simple(rank, l.dims.data(), nullptr);
  const hid_t d = H5Dcreate2(file, name.c_str(), l.type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  std::vector<hsize_t> start(l.dims.size(), 0), count = l.dims;
  count[0] = l.written_rows;
  if (rank > 1) count[1] = l.written_columns;
  std::size_t n = 1;
  for (hsize_t c : count) n *= c;
  // Values that compress a little (small integers, repeated exponents) and some that do not.
  std::mt19937_64 rng(seed);
  std::vector<double> vd(n);
  std::vector<long long> vi(n);
  for (std::size_t i = 0; i < n; ++i) {
    vd[i] = i % 3 ? std::ldexp(static_cast<double>(rng() % 1000003), -20) : 0.25 * (i % 7);
    vi[i] = i % 5 ? static_cast<long long>(rng() >> 20) : static_cast<long long>(i);
  }
  const hid_t fs = H5Dget_space(d);
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  const hid_t ms = H5Screate_simple(rank, count.data(), nullptr);
  H5Dwrite(d, l.type, ms, fs, H5P_DEFAULT,
           l.type == H5T_NATIVE_DOUBLE ? static_cast<const void*>(vd.data())
                                       : static_cast<const void*>(vi.data()));
  H5Sclose(ms);
  H5Sclose(fs);
  H5Sclose(space);
  H5Pclose(dcpl);
  return d;
}

// Rows [first, first + rows) of `d`, by H5Dread.
std::vector<unsigned char> hdf5_rows(hid_t d, const std::vector<hsize_t>& dims, hid_t type,
                                     hsize_t first, hsize_t rows) {
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = first;
  count[0] = rows;
  std::size_t n = 8;
  for (hsize_t c : count) n *= c;
  std::vector<unsigned char> out(n);
  const hid_t fs = H5Dget_space(d);
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  const hid_t ms = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
  EXPECT_GE(H5Dread(d, type, ms, fs, H5P_DEFAULT, out.data()), 0);
  H5Sclose(ms);
  H5Sclose(fs);
  return out;
}

std::unique_ptr<ChunkedRows> open_rows(hid_t d, const std::vector<hsize_t>& dims,
                                       const std::string& path, const std::string& name) {
  const hid_t dcpl = H5Dget_create_plist(d);
  auto r = ChunkedRows::open(d, dcpl, dims, path, name);
  H5Pclose(dcpl);
  return r;
}

}  // namespace

// The shuffle as HDF5 defines it (byte b of element i at b * elements + i, the bytes past the
// last whole element last, as they were), written out here, and undone by unshuffle: the
// original bytes, for element sizes and counts on both sides of the 16-element SSE2 block.
TEST(ChunkCodec, UnshuffleUndoesTheShuffleAsDefined) {
  for (std::size_t element : {1, 2, 3, 4, 7, 8, 9, 16}) {
    for (std::size_t elements : {0, 1, 2, 15, 16, 17, 31, 32, 33, 1024, 1025}) {
      for (std::size_t extra : {std::size_t{0}, element > 1 ? element - 1 : 0}) {
        const std::size_t bytes = element * elements + extra;
        const auto original = random_bytes(bytes, 1000 * element + elements + extra);
        std::vector<unsigned char> shuffled(original);
        if (element > 1 && elements > 1)
          for (std::size_t i = 0; i < elements; ++i)
            for (std::size_t b = 0; b < element; ++b)
              shuffled[b * elements + i] = original[i * element + b];
        std::vector<unsigned char> back(bytes + 1, 0xee);
        unshuffle(shuffled.data(), bytes, element, back.data());
        EXPECT_TRUE(std::equal(original.begin(), original.end(), back.begin()))
            << element << "-byte elements, " << elements << " of them, " << extra << " more";
        EXPECT_EQ(back[bytes], 0xee) << "wrote past the chunk";
      }
    }
  }
}

// Datasets of every shape and pipeline the reader decodes itself, some chunks never written,
// edge chunks in both chunked dimensions: rows read through ChunkedRows are H5Dread's bytes,
// fill values included; row ranges starting and ending inside a chunk, and read twice (the
// last chunk kept between reads).
TEST(ChunkCodec, RowsMatchHdf5sOwnRead) {
  const std::string path = scratch("rows.h5");
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  using K = ChunkFilter::Kind;
  const std::vector<Layout> layouts = {
      // The frames' elements: [frames][slots][D] and [frames][slots], a frame per chunk row.
      {{6, 1000, 2}, {1, 1000, 2}, {K::shuffle, K::deflate}, H5T_NATIVE_DOUBLE, 5, 1000},
      {{6, 1000}, {1, 1000}, {K::shuffle, K::deflate}, H5T_NATIVE_LLONG, 6, 1000},
      // Slots by id: several chunks per row, the last reaching past the slots, some not written.
      {{4, 37, 3}, {1, 8, 3}, {K::shuffle, K::deflate}, H5T_NATIVE_DOUBLE, 3, 20},
      // The contacts: one dimension (or [n][D]) in chunks of many rows, the last one partial.
      {{10000}, {4096}, {K::shuffle, K::deflate}, H5T_NATIVE_LLONG, 9000, 1},
      {{5000, 2}, {4096, 2}, {K::shuffle, K::deflate}, H5T_NATIVE_DOUBLE, 5000, 2},
      // Other pipelines: deflate alone, shuffle alone, and the two in the other order.
      {{5, 37}, {2, 8}, {K::deflate}, H5T_NATIVE_DOUBLE, 5, 37},
      {{5, 37}, {2, 8}, {K::shuffle}, H5T_NATIVE_LLONG, 3, 16},
      {{5, 37}, {2, 8}, {K::deflate, K::shuffle}, H5T_NATIVE_DOUBLE, 5, 30},
  };
  for (std::size_t n = 0; n < layouts.size(); ++n) {
    const Layout& l = layouts[n];
    std::string name = "layout";
    name += std::to_string(n);
    const hid_t d = make_dataset(file, name, l, n + 1);
    ASSERT_GE(d, 0);
    auto rows = open_rows(d, l.dims, path, name);
    ASSERT_TRUE(rows) << name << ": its chunks should be decoded here";
    EXPECT_EQ(rows->stored_as(), l.type);
    const hsize_t all = l.dims[0];
    const std::vector<std::pair<hsize_t, hsize_t>> ranges = {
        {0, all}, {0, 1}, {all - 1, 1}, {1, all / 2}, {all / 3, all - all / 3}, {1, all / 2}};
    for (const auto& [first, count] : ranges) {
      const auto expect = hdf5_rows(d, l.dims, l.type, first, count);
      std::vector<unsigned char> got(expect.size() + 8, 0xee);
      rows->read(first, count, got.data());
      EXPECT_EQ(0, std::memcmp(got.data(), expect.data(), expect.size()))
          << name << ": rows " << first << " to " << first + count - 1;
      EXPECT_EQ(got[expect.size()], 0xee) << name << ": wrote past the rows asked";
    }
    H5Dclose(d);
  }
  H5Fclose(file);
  std::filesystem::remove(path);
}

// A filter this reader does not invert (fletcher32) or a type other than the frames' (float)
// leave the dataset to HDF5.
TEST(ChunkCodec, OtherDatasetsAreLeftToHdf5) {
  const std::string path = scratch("other.h5");
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const std::vector<hsize_t> dims = {4, 16}, chunk = {1, 16};
  const hid_t space = H5Screate_simple(2, dims.data(), nullptr);
  auto dataset = [&](const char* name, hid_t type, bool checksum, bool deflate) {
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 2, chunk.data());
    if (deflate) H5Pset_deflate(dcpl, 4);
    if (checksum) H5Pset_fletcher32(dcpl);
    const hid_t d = H5Dcreate2(file, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    return d;
  };
  const hid_t checked = dataset("checked", H5T_NATIVE_DOUBLE, true, true);
  const hid_t single = dataset("single", H5T_NATIVE_FLOAT, false, true);
  EXPECT_FALSE(open_rows(checked, dims, path, "checked"));
  EXPECT_FALSE(open_rows(single, dims, path, "single"));
  H5Dclose(checked);
  H5Dclose(single);
  H5Sclose(space);
  H5Fclose(file);
  std::filesystem::remove(path);
}

// A chunk rewritten as stored (H5Dwrite_chunk) with its deflate stream cut short, followed by
// bytes that are no stream, or longer than any deflated chunk: each refused by name and
// place; the stream with a few bytes after its end (as HDF5 reads it) is the same values.
TEST(ChunkCodec, DamagedChunksAreRefusedByName) {
  const std::string path = scratch("damaged.h5");
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  using K = ChunkFilter::Kind;
  const Layout l{{3, 512, 2}, {1, 512, 2}, {K::shuffle, K::deflate}, H5T_NATIVE_DOUBLE, 3, 512};
  const hid_t d = make_dataset(file, "position", l, 7);
  const hsize_t at[3] = {1, 0, 0};
  hsize_t stored = 0;
  ASSERT_GE(H5Dget_chunk_storage_size(d, at, &stored), 0);
  std::vector<unsigned char> good(stored);
  std::uint32_t mask = 0;
  ASSERT_GE(H5Dread_chunk(d, H5P_DEFAULT, at, &mask, good.data()), 0);
  const auto expect = hdf5_rows(d, l.dims, l.type, 1, 1);
  auto rewrite_and_read = [&](const std::vector<unsigned char>& bytes) -> std::string {
    EXPECT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, 0, at, bytes.size(), bytes.data()), 0);
    auto rows = open_rows(d, l.dims, path, "position");
    std::vector<unsigned char> got(expect.size());
    try {
      rows->read(1, 1, got.data());
    } catch (const TrajectoryError& e) {
      return e.what();
    }
    return std::memcmp(got.data(), expect.data(), expect.size()) == 0 ? "same" : "different";
  };
  std::vector<unsigned char> longer(good);
  longer.insert(longer.end(), {1, 2, 3});
  EXPECT_EQ(rewrite_and_read(longer), "same");
  const std::vector<unsigned char> cut(good.begin(), good.begin() + good.size() / 2);
  const std::string short_stream = rewrite_and_read(cut);
  EXPECT_NE(short_stream.find(path + ": 'position' chunk at (1,0,0) its deflate stream"),
            std::string::npos)
      << short_stream;
  std::vector<unsigned char> garbage = random_bytes(good.size(), 3);
  const std::string no_stream = rewrite_and_read(garbage);
  EXPECT_NE(no_stream.find("'position' chunk at (1,0,0) its deflate stream is damaged"),
            std::string::npos)
      << no_stream;
  const std::vector<unsigned char> huge(compressBound(512 * 2 * 8) + 100, 0);
  const std::string too_long = rewrite_and_read(huge);
  EXPECT_NE(too_long.find("is recorded as " + std::to_string(huge.size()) + " bytes"),
            std::string::npos)
      << too_long;
  H5Dclose(d);
  H5Fclose(file);
  std::filesystem::remove(path);
}
