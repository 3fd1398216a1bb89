#include "coarsegrain/h5md_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <sstream>

#include "coarsegrain/chunked_rows.hpp"
#include "io/hdf5_errors.hpp"

namespace granflow::cg {

namespace {

// A live grain's or a contact's values are refused by name unless finite: the fields would
// carry a NaN into grid indices (a NaN branch sent the contact stress's table lookups past the
// table) or into every sum. Empty slots (id < 0) are NaN by design and never reach here.
bool all_finite(const double* v, int n) {
  bool finite = true;
  for (int a = 0; a < n; ++a) finite = finite && std::isfinite(v[a]);
  return finite;
}

struct NamedValues {
  const char* what;
  const double* v;
  int n;
};

[[noreturn]] void refuse_not_finite(const std::string& path, std::size_t frame, double time_s,
                                    const std::string& whose,
                                    std::initializer_list<NamedValues> values) {
  std::ostringstream o;
  o << path << ": frame " << frame << " (t = " << time_s << " s): " << whose;
  for (const NamedValues& nv : values) {
    if (all_finite(nv.v, nv.n)) continue;
    o << " has a " << nv.what << " that is not finite (";
    for (int a = 0; a < nv.n; ++a) o << (a ? ", " : "") << nv.v[a];
    o << ")";
    break;
  }
  o << "; the file is damaged or was written by a run that blew up";
  throw TrajectoryError(o.str());
}

// Every HDF5 call is checked: a file damaged on disk (a flipped byte, a truncated copy) is an
// error naming the dataset and HDF5's reason, never a frame of fill values.
class Checked {
 public:
  explicit Checked(const std::string& path) : path_(path) {}
  hid_t operator()(hid_t id, const std::string& what) const {
    if (id < 0) fail(what);
    return id;
  }
  const std::string& path() const { return path_; }
  [[noreturn]] void fail(const std::string& what) const {
    const std::string why = io::hdf5_error_reason();
    throw TrajectoryError(path_ + ": " + what + (why.empty() ? "" : ": " + why));
  }

 private:
  std::string path_;
};

// An open dataset and its shape, closed when it goes out of scope (also by an exception).
class Dataset {
 public:
  Dataset(hid_t file, const std::string& name, const Checked& ok) : name_(name), ok_(ok) {
    id_ = ok(H5Dopen2(file, name.c_str(), H5P_DEFAULT), "opening '" + name + "'");
    const hid_t s = H5Dget_space(id_);
    const int rank = s < 0 ? -1 : H5Sget_simple_extent_ndims(s);
    if (rank >= 0 && rank <= 8) {
      dims_.resize(static_cast<std::size_t>(rank));
      if (H5Sget_simple_extent_dims(s, dims_.data(), nullptr) < 0) dims_.clear();
    }
    const std::string why = rank < 0 || rank > 8 || dims_.size() != static_cast<std::size_t>(rank)
                                ? io::hdf5_error_reason()
                                : "";
    if (s >= 0) H5Sclose(s);
    if (rank < 0 || rank > 8 || dims_.size() != static_cast<std::size_t>(rank) || rank == 0) {
      H5Dclose(id_);
      throw TrajectoryError(ok.path() + ": reading the shape of '" + name + "'" +
                            (why.empty() ? "" : ": " + why));
    }
    read_chunking();
  }
  ~Dataset() { H5Dclose(id_); }
  Dataset(const Dataset&) = delete;
  Dataset& operator=(const Dataset&) = delete;

  const std::vector<hsize_t>& dims() const { return dims_; }
  std::size_t values() const {
    std::size_t n = 1;
    for (hsize_t x : dims_) n *= static_cast<std::size_t>(x);
    return n;
  }
  [[noreturn]] void bad_shape(const std::string& why) const {
    throw TrajectoryError(ok_.path() + ": '" + name_ + "' " + why);
  }

  // Rows [first, first + rows) along dimension 0, whole along the others, as `type`.
  void read_rows(hsize_t first, hsize_t rows, hid_t type, void* out) const {
    if (first + rows > dims_[0]) bad_shape("has fewer rows than its index says");
    if (rows == 0) return;
    if (direct_ && type == direct_->stored_as()) return direct_->read(first, rows, out);
    check_filter_masks(first, rows);
    std::vector<hsize_t> start(dims_.size(), 0), count = dims_;
    start[0] = first;
    count[0] = rows;
    // The memory space has the selection's shape: against a flat one HDF5 maps every element
    // to its chunk one by one (a quarter of the reader's instructions).
    const hid_t fs = H5Dget_space(id_);
    const hid_t ms = H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr);
    herr_t r = fs < 0 || ms < 0 ? -1 : 0;
    if (r >= 0)
      r = H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
    if (r >= 0) r = H5Dread(id_, type, ms, fs, H5P_DEFAULT, out);
    const std::string why = r < 0 ? io::hdf5_error_reason() : "";
    if (ms >= 0) H5Sclose(ms);
    if (fs >= 0) H5Sclose(fs);
    if (r < 0)
      throw TrajectoryError(ok_.path() + ": reading rows " + std::to_string(first) + " to " +
                            std::to_string(first + rows - 1) + " of '" + name_ + "': " + why);
  }

 private:
  // The chunk shape and the bytes of an unfiltered chunk, when the dataset is chunked and
  // filtered; empty otherwise. And the chunks decoded in this process when they can be
  // (chunked_rows.hpp).
  void read_chunking() {
    const hid_t dcpl = H5Dget_create_plist(id_);
    if (dcpl < 0) return;  // the read itself will then fail and say why
    const int rank = static_cast<int>(dims_.size());
    if (H5Pget_layout(dcpl) == H5D_CHUNKED && H5Pget_nfilters(dcpl) > 0) {
      std::vector<hsize_t> chunk(dims_.size());
      const hid_t type = H5Dget_type(id_);
      const std::size_t type_bytes = type < 0 ? 0 : H5Tget_size(type);
      if (type >= 0) H5Tclose(type);
      if (H5Pget_chunk(dcpl, rank, chunk.data()) == rank && type_bytes > 0 &&
          std::all_of(chunk.begin(), chunk.end(), [](hsize_t c) { return c > 0; })) {
        chunk_ = chunk;
        unfiltered_chunk_bytes_ = type_bytes;
        for (hsize_t c : chunk_) unfiltered_chunk_bytes_ *= c;
        direct_ = ChunkedRows::open(id_, dcpl, dims_, ok_.path(), name_);
      }
    }
    H5Pclose(dcpl);
  }

  // libhdf5 1.10.8 trusts a chunk's filter mask: a chunk marked as stored with its filters
  // skipped is copied as if it held a whole unfiltered chunk, whatever its stored size, and a
  // single flipped byte in the chunk index so reads past the end of a heap buffer (found by
  // BadTrajectories.FlippedBytesNeverCrashTheReader under AddressSanitizer). A writer skips an
  // optional filter only by storing the chunk unfiltered, i.e. whole, so a skipped filter on a
  // chunk smaller than that is damage, refused here before HDF5 reads the chunk.
  void check_filter_masks(hsize_t first, hsize_t rows) const {
    if (chunk_.empty()) return;
    std::vector<hsize_t> at(dims_.size(), 0);
    at[0] = first / chunk_[0] * chunk_[0];
    while (true) {
      unsigned mask = 0;
      haddr_t address = 0;
      hsize_t stored = 0;
      if (H5Dget_chunk_info_by_coord(id_, at.data(), &mask, &address, &stored) < 0)
        ok_.fail("reading the chunk index of '" + name_ + "'");
      if (address != HADDR_UNDEF && mask != 0 && stored < unfiltered_chunk_bytes_)
        refuse_damaged_chunk(ok_.path(), name_, at,
                             skipped_filters_damage(mask, stored, unfiltered_chunk_bytes_));
      // The next chunk: the last dimension fastest, dimension 0 up to the last row asked.
      std::size_t a = dims_.size();
      while (a-- > 0) {
        at[a] += chunk_[a];
        const hsize_t end = a == 0 ? first + rows : dims_[a];
        if (at[a] < end) break;
        if (a == 0) return;
        at[a] = 0;
      }
    }
  }

  hid_t id_ = -1;
  std::vector<hsize_t> dims_;
  std::vector<hsize_t> chunk_;
  std::size_t unfiltered_chunk_bytes_ = 0;
  // The chunks decoded here (kept between frames: read_rows is a read, but the decoder's
  // buffers and stream are reused); null when HDF5 must read them.
  std::unique_ptr<ChunkedRows> direct_;
  std::string name_;
  Checked ok_;
};

// A whole dataset, checked to hold `expect` values when given.
template <class T>
std::vector<T> read_all(hid_t file, const char* name, hid_t type, const Checked& ok,
                        std::size_t expect = SIZE_MAX) {
  const Dataset d(file, name, ok);
  if (expect != SIZE_MAX && d.values() != expect)
    d.bad_shape("has " + std::to_string(d.values()) + " values where " + std::to_string(expect) +
                " are expected");
  std::vector<T> out(d.values());
  d.read_rows(0, d.dims()[0], type, out.data());
  return out;
}

}  // namespace

struct H5mdReader::FrameElements {
  std::unique_ptr<Dataset> dataset[kElements];
  std::unique_ptr<Dataset> contacts[4];  // id, other, force, branch
  std::vector<double> row[kElements];    // all but the ids
  std::vector<long long> ids;  // read as the integers they are: HDF5 converting them to doubles
                               // calloc'ed a 1 MiB buffer per frame
};

H5mdReader::H5mdReader(const std::string& path) : path_(path) {
  const Checked ok(path);
  // Objects left open by a failed read close with the file.
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl);
  H5Pclose(fapl);
  if (file_ < 0) ok.fail("cannot open as HDF5");
  try {
    read_layout();
  } catch (...) {
    elements_.reset();
    H5Fclose(file_);
    file_ = -1;
    throw;
  }
}

void H5mdReader::read_layout() {
  const Checked ok(path_);
  const std::string& path = path_;
  const bool is_h5md = H5Lexists(file_, "h5md", H5P_DEFAULT) > 0 &&
                       H5Lexists(file_, "particles", H5P_DEFAULT) > 0 &&
                       H5Lexists(file_, "particles/all", H5P_DEFAULT) > 0 &&
                       H5Lexists(file_, "particles/all/position", H5P_DEFAULT) > 0;
  if (!is_h5md)
    throw TrajectoryError("'" + path +
                          "' is not an H5MD trajectory (no h5md/ and "
                          "particles/all/position)");
  for (const char* e : {"velocity", "radius", "mass", "id"}) {
    if (H5Lexists(file_, ("particles/all/" + std::string(e)).c_str(), H5P_DEFAULT) <= 0)
      throw TrajectoryError(path + ": trajectory has no particles/all/" + e +
                            " (needed for coarse-graining)");
  }
  times_ = read_all<double>(file_, "particles/all/position/time", H5T_NATIVE_DOUBLE, ok);
  steps_ = read_all<long long>(file_, "particles/all/position/step", H5T_NATIVE_LLONG, ok,
                               times_.size());
  for (std::size_t k = 0; k < times_.size(); ++k) {
    if (!std::isfinite(times_[k]) || (k > 0 && !(times_[k] >= times_[k - 1])))
      throw TrajectoryError(path + ": frame " + std::to_string(k) + " has time " +
                            std::to_string(times_[k]) +
                            " s (times must be finite and never decrease)");
  }
  std::vector<hsize_t> d = Dataset(file_, "particles/all/position/value", ok).dims();
  if (d.size() != 3 || d[0] != times_.size() || (d[2] != 2 && d[2] != 3))
    throw TrajectoryError(path + ": particles/all/position/value has an unexpected shape");
  capacity_ = d[1];
  dim_ = static_cast<int>(d[2]);
  // A writer killed while flushing (HDF5 writes the superblock last) can leave its last frame
  // pointing past the file's recorded end: that frame is left out, the ones before it are
  // whole. Damage anywhere else is an error.
  if (!times_.empty()) {
    const std::size_t last = times_.size() - 1;
    try {
      for (const Element e : {kId, kPosition, kVelocity, kRadius, kMass}) read_row(e, last);
    } catch (const TrajectoryError& e) {
      warning_ = "the last frame (" + std::to_string(last) +
                 ", t = " + std::to_string(times_[last]) +
                 " s) is damaged, as a writer killed while writing it leaves it, and is left "
                 "out; the " +
                 std::to_string(last) + " frames before it are read (" + e.what() + ")";
      times_.pop_back();
      steps_.pop_back();
    }
  }
  // The box: a time-dependent element (module version 2: edges/value [frames][D][D], its first
  // row; the channel's box never changes) or one dataset [D] (version 1).
  std::vector<double> e(static_cast<std::size_t>(dim_));
  if (H5Lexists(file_, "particles/all/box/edges/value", H5P_DEFAULT) > 0) {
    const Dataset d(file_, "particles/all/box/edges/value", ok);
    const auto& s = d.dims();
    const bool matrix = s.size() == 3 && s[1] == hsize_t(dim_) && s[2] == hsize_t(dim_),
               vector = s.size() == 2 && s[1] == hsize_t(dim_);
    if (!(matrix || vector) || s[0] == 0)
      d.bad_shape("is not a [frames][" + std::to_string(dim_) + "] or [frames][" +
                  std::to_string(dim_) + "][" + std::to_string(dim_) + "] box");
    std::vector<double> row(matrix ? dim_ * dim_ : dim_);
    d.read_rows(0, 1, H5T_NATIVE_DOUBLE, row.data());
    for (int a = 0; a < dim_; ++a) e[a] = matrix ? row[a * dim_ + a] : row[a];
  } else {
    e = read_all<double>(file_, "particles/all/box/edges", H5T_NATIVE_DOUBLE, ok,
                         static_cast<std::size_t>(dim_));
  }
  lo_.assign(dim_, 0.0);
  const hid_t box = ok(H5Gopen2(file_, "particles/all/box", H5P_DEFAULT), "opening the box");
  if (H5Aexists(box, "granflow_offset") > 0) {
    const hid_t a = H5Aopen(box, "granflow_offset", H5P_DEFAULT);
    const herr_t r = a < 0 ? -1 : H5Aread(a, H5T_NATIVE_DOUBLE, lo_.data());
    if (a >= 0) H5Aclose(a);
    if (r < 0) {
      H5Gclose(box);
      ok.fail("reading the box offset");
    }
  }
  H5Gclose(box);
  if (H5Lexists(file_, "parameters", H5P_DEFAULT) > 0) {
    const hid_t params = ok(H5Gopen2(file_, "parameters", H5P_DEFAULT), "opening /parameters");
    try {
      channel_ = io::read_channel_geometry(params, path + ":/parameters");
    } catch (const std::runtime_error& e) {
      H5Gclose(params);
      throw TrajectoryError(e.what());
    }
    H5Gclose(params);
  }
  hi_.resize(dim_);
  for (int a = 0; a < dim_; ++a) {
    hi_[a] = lo_[a] + e[a];
    if (!std::isfinite(lo_[a]) || !std::isfinite(hi_[a]) || !(e[a] > 0))
      throw TrajectoryError(path + ": the box edge " + std::to_string(e[a]) + " m along axis " +
                            std::to_string(a) + " is not a positive finite length");
  }
  if (H5Lexists(file_, "contacts", H5P_DEFAULT) > 0) {
    contacts_ = true;
    c_offset_ = read_all<long long>(file_, "contacts/offset", H5T_NATIVE_LLONG, ok);
    c_count_ = read_all<long long>(file_, "contacts/count", H5T_NATIVE_LLONG, ok);
    if (!warning_.empty() && c_offset_.size() == times_.size() + 1 &&
        c_count_.size() == times_.size() + 1) {
      c_offset_.pop_back();  // the damaged last frame's contacts
      c_count_.pop_back();
    }
    if (c_offset_.size() != times_.size() || c_count_.size() != times_.size())
      throw TrajectoryError(path + ": contacts/ has " + std::to_string(c_offset_.size()) +
                            " frames, particles/ has " + std::to_string(times_.size()));
  }
}

ObservablesReader::ObservablesReader(const std::string& path) : path_(path) {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl);
  H5Pclose(fapl);
  if (file_ < 0) Checked(path).fail("cannot open as HDF5");
}

ObservablesReader::~ObservablesReader() {
  if (file_ >= 0) H5Fclose(file_);
}

bool ObservablesReader::has_frames() const {
  return H5Lexists(file_, "particles", H5P_DEFAULT) > 0 &&
         H5Lexists(file_, "particles/all", H5P_DEFAULT) > 0 &&
         H5Lexists(file_, "particles/all/position", H5P_DEFAULT) > 0;
}

TimeSeries ObservablesReader::observable(const std::string& name) const {
  const Checked ok(path_);
  auto has = [&](const std::string& group) {
    return H5Lexists(file_, group.c_str(), H5P_DEFAULT) > 0 &&
           H5Lexists(file_, (group + "/" + name).c_str(), H5P_DEFAULT) > 0;
  };
  // The interval the run asked of this observer (series/) before the frames' (observables/).
  const std::string base = (has("series") ? "series/" : "observables/") + name;
  if (!has("series") && !has("observables"))
    throw TrajectoryError(path_ + ": has no observable '" + name + "' (series/" + name +
                          " or observables/" + name + ")");
  TimeSeries s;
  s.time_s = read_all<double>(file_, (base + "/time").c_str(), H5T_NATIVE_DOUBLE, ok);
  s.step =
      read_all<long long>(file_, (base + "/step").c_str(), H5T_NATIVE_LLONG, ok, s.time_s.size());
  s.value =
      read_all<double>(file_, (base + "/value").c_str(), H5T_NATIVE_DOUBLE, ok, s.time_s.size());
  for (std::size_t k = 0; k < s.time_s.size(); ++k)
    if (!std::isfinite(s.time_s[k]) || (k > 0 && !(s.time_s[k] >= s.time_s[k - 1])))
      throw TrajectoryError(path_ + ": " + base + " sample " + std::to_string(k) + " has time " +
                            std::to_string(s.time_s[k]) +
                            " s (times must be finite and never decrease)");
  return s;
}

std::vector<double> ObservablesReader::outflow_times() const {
  const Checked ok(path_);
  auto exists = [&](const char* a, const char* b) {
    return H5Lexists(file_, a, H5P_DEFAULT) > 0 && H5Lexists(file_, b, H5P_DEFAULT) > 0;
  };
  // Module version 2: outflow_events/id/time; version 1: observables/outflow_events/time.
  const char* name = exists("outflow_events", "outflow_events/id") ? "outflow_events/id/time"
                     : exists("observables", "observables/outflow_events")
                         ? "observables/outflow_events/time"
                         : nullptr;
  if (!name) throw TrajectoryError(path_ + ": has no outflow_events");
  auto t = read_all<double>(file_, name, H5T_NATIVE_DOUBLE, ok);
  for (double x : t)
    if (!std::isfinite(x)) throw TrajectoryError(path_ + ": " + name + " holds a non-finite time");
  return t;
}

H5mdReader::~H5mdReader() {
  elements_.reset();  // its datasets close before the file
  if (file_ >= 0) H5Fclose(file_);
}

void H5mdReader::read_row(Element e, std::size_t frame) {
  if (!elements_) elements_ = std::make_unique<FrameElements>();
  std::unique_ptr<Dataset>& d = elements_->dataset[e];
  const std::size_t per_slot = e == kPosition || e == kVelocity ? std::size_t(dim_) : 1;
  if (!d) {
    static const char* const names[kElements] = {"id", "position", "velocity", "radius", "mass"};
    d = std::make_unique<Dataset>(file_, std::string("particles/all/") + names[e] + "/value",
                                  Checked(path_));
    const auto& dims = d->dims();
    std::size_t slot_values = 1;
    for (std::size_t a = 2; a < dims.size(); ++a) slot_values *= dims[a];
    if (dims.size() < 2 || dims[0] < times_.size() || dims[1] != capacity_ ||
        slot_values != per_slot) {
      const std::unique_ptr<Dataset> bad = std::move(d);  // opened again if asked again
      bad->bad_shape("has a shape that does not match position's");
    }
  }
  if (e == kId) {
    elements_->ids.resize(capacity_);
    d->read_rows(frame, 1, H5T_NATIVE_LLONG, elements_->ids.data());
  } else {
    elements_->row[e].resize(capacity_ * per_slot);
    d->read_rows(frame, 1, H5T_NATIVE_DOUBLE, elements_->row[e].data());
  }
}

bool H5mdReader::next(Frame& f) {
  if (frame_ >= times_.size()) return false;
  const std::size_t k = frame_++;
  for (const Element e : {kId, kPosition, kVelocity, kRadius, kMass}) read_row(e, k);
  const auto& ids = elements_->ids;
  const auto& x = elements_->row[kPosition];
  const auto& v = elements_->row[kVelocity];
  const auto& r = elements_->row[kRadius];
  const auto& m = elements_->row[kMass];
  f.step = steps_[k];
  f.time_s = times_[k];
  f.dim = dim_;
  f.box_lo = lo_;
  f.box_hi = hi_;
  f.x.clear();
  f.v.clear();
  f.radius.clear();
  f.mass.clear();
  f.id.clear();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < 0) continue;
    if (!(all_finite(&x[i * dim_], dim_) && all_finite(&v[i * dim_], dim_) && std::isfinite(r[i]) &&
          std::isfinite(m[i])))
      refuse_not_finite(path_, k, times_[k], "grain id " + std::to_string(ids[i]),
                        {{"position", &x[i * dim_], dim_},
                         {"velocity", &v[i * dim_], dim_},
                         {"radius", &r[i], 1},
                         {"mass", &m[i], 1}});
    for (int a = 0; a < dim_; ++a) {
      f.x.push_back(x[i * dim_ + a]);
      f.v.push_back(v[i * dim_ + a]);
    }
    f.radius.push_back(r[i]);
    f.mass.push_back(m[i]);
    f.id.push_back(ids[i]);
  }
  f.has_contacts = contacts_;
  f.contact_force.clear();
  f.contact_branch.clear();
  f.contact_centre.clear();
  f.contact_wall.clear();
  if (contacts_ && (c_count_[k] < 0 || c_offset_[k] < 0))
    throw TrajectoryError(path_ + ": frame " + std::to_string(k) +
                          " has a negative contact count or offset");
  if (contacts_ && c_count_[k] > 0) {
    const hsize_t n = static_cast<hsize_t>(c_count_[k]), start = static_cast<hsize_t>(c_offset_[k]);
    std::vector<double> force(n * dim_), branch(n * dim_);
    std::vector<long long> cid(n), other(n);
    if (!elements_) elements_ = std::make_unique<FrameElements>();
    // Opened once, and kept with the chunk last decoded: a chunk holds several frames' contacts.
    auto read = [&](int which, hid_t type, void* out, hsize_t width) {
      static const char* const names[4] = {"contacts/id", "contacts/other", "contacts/force",
                                           "contacts/branch"};
      std::unique_ptr<Dataset>& d = elements_->contacts[which];
      if (!d) {
        d = std::make_unique<Dataset>(file_, names[which], Checked(path_));
        if (d->dims().size() > 1 ? d->dims()[1] != width : width != 1) {
          const std::unique_ptr<Dataset> bad = std::move(d);
          bad->bad_shape("has rows of another width than the frame's dimension");
        }
      }
      d->read_rows(start, n, type, out);
    };
    read(0, H5T_NATIVE_LLONG, cid.data(), 1);
    read(1, H5T_NATIVE_LLONG, other.data(), 1);
    read(2, H5T_NATIVE_DOUBLE, force.data(), dim_);
    read(3, H5T_NATIVE_DOUBLE, branch.data(), dim_);
    // Centre of each contact's grain, by id.
    std::vector<std::pair<long long, std::size_t>> by_id;
    for (std::size_t i = 0; i < f.id.size(); ++i) by_id.emplace_back(f.id[i], i);
    std::sort(by_id.begin(), by_id.end());
    for (hsize_t c = 0; c < n; ++c) {
      auto it = std::lower_bound(by_id.begin(), by_id.end(),
                                 std::pair<long long, std::size_t>{cid[c], 0});
      if (it == by_id.end() || it->first != cid[c])
        throw TrajectoryError(path_ + ": contact of grain id " + std::to_string(cid[c]) +
                              " at frame " + std::to_string(k) + " names no grain of that frame");
      if (!(all_finite(&force[c * dim_], dim_) && all_finite(&branch[c * dim_], dim_)))
        refuse_not_finite(
            path_, k, times_[k],
            "the contact of grain id " + std::to_string(cid[c]) + " with " +
                (other[c] < 0 ? std::string("a wall") : "grain id " + std::to_string(other[c])),
            {{"force", &force[c * dim_], dim_}, {"branch vector", &branch[c * dim_], dim_}});
      f.contact_wall.push_back(other[c] < 0 ? 1 : 0);
      for (int a = 0; a < dim_; ++a) {
        f.contact_centre.push_back(f.x[it->second * dim_ + a]);
        f.contact_force.push_back(force[c * dim_ + a]);
        f.contact_branch.push_back(branch[c * dim_ + a]);
      }
    }
  }
  return true;
}

}  // namespace granflow::cg
