#include "coarsegrain/chunked_rows.hpp"

#include <algorithm>
#include <cstring>

#include "coarsegrain/frame.hpp"
#include "io/hdf5_errors.hpp"

namespace granflow::cg {

std::unique_ptr<ChunkedRows> ChunkedRows::open(hid_t dataset, hid_t dcpl,
                                               const std::vector<hsize_t>& dims,
                                               const std::string& path, const std::string& name) {
  const int rank = static_cast<int>(dims.size());
  if (rank < 1 || H5Pget_layout(dcpl) != H5D_CHUNKED) return nullptr;
  std::unique_ptr<ChunkedRows> r(new ChunkedRows);
  r->dataset_ = dataset;
  r->dims_ = dims;
  r->path_ = path;
  r->name_ = name;
  r->chunk_.resize(dims.size());
  if (H5Pget_chunk(dcpl, rank, r->chunk_.data()) != rank) return nullptr;
  for (std::size_t a = 0; a < dims.size(); ++a)
    if (r->chunk_[a] == 0 || (a >= 2 && r->chunk_[a] != dims[a])) return nullptr;
  const hid_t type = H5Dget_type(dataset);
  if (type < 0) return nullptr;
  r->value_bytes_ = H5Tget_size(type);
  for (const hid_t native : {H5T_NATIVE_DOUBLE, H5T_NATIVE_LLONG})
    if (H5Tequal(type, native) > 0) r->stored_as_ = native;
  H5Tclose(type);
  if (r->stored_as_ < 0 || r->value_bytes_ == 0) return nullptr;
  r->chunk_bytes_ = r->value_bytes_;
  for (hsize_t c : r->chunk_) r->chunk_bytes_ *= static_cast<std::size_t>(c);
  // A chunk never written reads as the fill value (the by-id layout leaves the chunks of ids
  // not yet seen unwritten); a dataset that never fills is left to HDF5.
  H5D_fill_time_t fill_time = H5D_FILL_TIME_NEVER;
  r->fill_.resize(r->value_bytes_);
  if (H5Pget_fill_time(dcpl, &fill_time) < 0 || fill_time == H5D_FILL_TIME_NEVER ||
      H5Pget_fill_value(dcpl, r->stored_as_, r->fill_.data()) < 0)
    return nullptr;
  if (!invertible_pipeline(dcpl, r->pipeline_)) return nullptr;
  return r;
}

void ChunkedRows::failed(const std::string& what) const {
  const std::string why = io::hdf5_error_reason();
  throw TrajectoryError(path_ + ": " + what + " of '" + name_ + "'" +
                        (why.empty() ? "" : ": " + why));
}

void refuse_damaged_chunk(const std::string& path, const std::string& name,
                          const std::vector<hsize_t>& at, const std::string& why) {
  std::string where;
  for (hsize_t x : at) {
    if (!where.empty()) where += ',';
    where += std::to_string(x);
  }
  throw TrajectoryError(path + ": '" + name + "' chunk at (" + where + ") " + why);
}

bool ChunkedRows::stored_size(const std::vector<hsize_t>& at, hsize_t& stored) const {
  // H5Dget_chunk_storage_size looks the chunk up in the index; H5Dget_chunk_info_by_coord
  // (libhdf5 1.10.8) walks the whole index, every chunk of the dataset, which made reading a
  // file quadratic in its frames. The first fails for a chunk never written, as for a damaged
  // index: only then is the second asked which it is.
  herr_t found = -1;
  H5E_BEGIN_TRY {
    found = H5Dget_chunk_storage_size(dataset_, at.data(), &stored);
  }
  H5E_END_TRY;
  if (found >= 0) return true;
  unsigned mask = 0;
  haddr_t address = 0;
  if (H5Dget_chunk_info_by_coord(dataset_, at.data(), &mask, &address, &stored) < 0)
    failed("reading the chunk index");
  if (address != HADDR_UNDEF) failed("reading the chunk index");
  return false;
}

void ChunkedRows::load(const std::vector<hsize_t>& at) {
  decoded_at_.clear();
  decoded_.resize(chunk_bytes_);
  hsize_t stored = 0;
  if (!stored_size(at, stored)) {
    for (std::size_t v = 0; v < chunk_bytes_ / value_bytes_; ++v)
      std::memcpy(decoded_.data() + v * value_bytes_, fill_.data(), value_bytes_);
    decoded_at_ = at;
    return;
  }
  // A deflated chunk takes at most zlib's bound; a few bytes more are allowed after the stream
  // (BadTrajectories rewrites a chunk a byte longer, as other tools may).
  if (stored > compressBound(static_cast<uLong>(chunk_bytes_)) + 64)
    refuse_damaged_chunk(path_, name_, at,
                         "is recorded as " + std::to_string(stored) +
                             " bytes, more than a deflated chunk of " +
                             std::to_string(chunk_bytes_) + " bytes can take: the file is damaged");
  stored_.resize(static_cast<std::size_t>(stored));
  std::uint32_t skipped = 0;
  if (H5Dread_chunk(dataset_, H5P_DEFAULT, at.data(), &skipped, stored_.data()) < 0)
    failed("reading a chunk");
  const std::string why = decoder_.decode(pipeline_, skipped, stored_.data(), stored_.size(),
                                          decoded_.data(), decoded_.size());
  if (!why.empty()) refuse_damaged_chunk(path_, name_, at, why);
  decoded_at_ = at;
}

void ChunkedRows::read(hsize_t first, hsize_t rows, void* out) {
  const bool one_d = dims_.size() == 1;
  const hsize_t columns = one_d ? 1 : dims_[1], chunk_rows = chunk_[0],
                chunk_columns = one_d ? 1 : chunk_[1];
  std::size_t rest = 1;  // values per (row, column)
  for (std::size_t a = 2; a < dims_.size(); ++a) rest *= static_cast<std::size_t>(dims_[a]);
  std::vector<hsize_t> at(dims_.size(), 0);
  for (hsize_t r0 = first / chunk_rows * chunk_rows; r0 < first + rows; r0 += chunk_rows) {
    for (hsize_t c0 = 0; c0 < columns; c0 += chunk_columns) {
      at[0] = r0;
      if (!one_d) at[1] = c0;
      // The contacts' chunks hold several frames' rows: the last one decoded is kept.
      if (at != decoded_at_) load(at);
      // The chunk's rows and columns inside the selection (an edge chunk reaches past it).
      const hsize_t row_lo = std::max(r0, first), row_hi = std::min(r0 + chunk_rows, first + rows),
                    used_columns = std::min(chunk_columns, columns - c0);
      const std::size_t run = static_cast<std::size_t>(used_columns) * rest * value_bytes_;
      for (hsize_t r = row_lo; r < row_hi; ++r) {
        const std::size_t from = static_cast<std::size_t>((r - r0) * chunk_columns) * rest,
                          to = static_cast<std::size_t>((r - first) * columns + c0) * rest;
        std::memcpy(static_cast<unsigned char*>(out) + to * value_bytes_,
                    decoded_.data() + from * value_bytes_, run);
      }
    }
  }
}

}  // namespace granflow::cg
