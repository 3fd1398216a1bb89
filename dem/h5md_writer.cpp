#include "dem/h5md_writer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"

namespace granflow {

namespace {

constexpr hsize_t kChunkRows = 1024;
// Rows per chunk of the plain series (step, time, observables, outflow log): a chunk is stored
// whole from its first row on, so a short run's file carries one such chunk per series.
constexpr hsize_t kSeriesChunkRows = 128;
// Present (= 1) on h5md/modules/granflow when the slots are by id: what a resumed writer reads.
constexpr const char* kSlotsByIdAttribute = "slots_by_id";

// Every HDF5 call is checked: a failed write (a full disk, an I/O error) must stop the run with
// the reason, never leave a file that claims to be complete. The reason is read at once: the
// next HDF5 call (a close, say) clears the error stack.
using Outcome = io::Hdf5Outcome;
Outcome outcome(std::int64_t status) {
  return io::hdf5_outcome(status);
}
void check(const Outcome& o, const char* what) {
  io::throw_if_failed(o, what);
}
void check(herr_t status, const char* what) {
  check(outcome(status), what);
}
hid_t checked(hid_t id, const char* what) {
  check(outcome(id), what);
  return id;
}

// No modification times in object headers: the same run gives a bit-identical file.
hid_t make_group(hid_t parent, const char* name) {
  hid_t gcpl = checked(H5Pcreate(H5P_GROUP_CREATE), "property list");
  H5Pset_obj_track_times(gcpl, false);
  hid_t g = H5Gcreate2(parent, name, H5P_DEFAULT, gcpl, H5P_DEFAULT);
  const Outcome o = outcome(g);
  H5Pclose(gcpl);
  check(o, "group creation");
  return g;
}

hid_t untimed_dcpl() {
  hid_t dcpl = checked(H5Pcreate(H5P_DATASET_CREATE), "property list");
  H5Pset_obj_track_times(dcpl, false);
  return dcpl;
}

void attr_string(hid_t obj, const char* name, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, std::max<std::size_t>(value.size(), 1));
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a =
      checked(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), "attribute creation");
  check(H5Awrite(a, type, value.c_str()), "attribute write");
  check(H5Aclose(a), "attribute close");
  H5Sclose(space);
  H5Tclose(type);
}

// The H5MD units module's `unit` attribute: a variable-length string (a fixed-length one is
// refused by readers that follow the module, MDAnalysis among them).
void attr_unit(hid_t obj, const std::string& unit) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  hid_t space = H5Screate(H5S_SCALAR);
  const char* text = unit.c_str();
  hid_t a = H5Acreate2(obj, "unit", type, space, H5P_DEFAULT, H5P_DEFAULT);
  Outcome o = outcome(a);
  if (a >= 0) o = outcome(H5Awrite(a, type, &text));
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  check(o, "attribute write");
}

void attr_string_array(hid_t obj, const char* name, const std::vector<std::string>& values) {
  std::size_t len = 1;
  for (const auto& v : values) len = std::max(len, v.size() + 1);
  std::vector<char> buf(len * values.size(), '\0');
  for (std::size_t i = 0; i < values.size(); ++i)
    std::copy(values[i].begin(), values[i].end(), &buf[i * len]);
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, len);
  hsize_t n = values.size();
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t a =
      checked(H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT), "attribute creation");
  check(H5Awrite(a, type, buf.data()), "attribute write");
  check(H5Aclose(a), "attribute close");
  H5Sclose(space);
  H5Tclose(type);
}

void attr_ints(hid_t obj, const char* name, const std::vector<int>& values) {
  hsize_t n = values.size();
  hid_t space = n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr);
  hid_t a = checked(H5Acreate2(obj, name, H5T_NATIVE_INT, space, H5P_DEFAULT, H5P_DEFAULT),
                    "attribute creation");
  check(H5Awrite(a, H5T_NATIVE_INT, values.data()), "attribute write");
  check(H5Aclose(a), "attribute close");
  H5Sclose(space);
}

void text_dataset(hid_t parent, const char* name, const std::string& text) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, std::max<std::size_t>(text.size(), 1));
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t dcpl = untimed_dcpl();
  hid_t d = H5Dcreate2(parent, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  const Outcome o = outcome(d);
  H5Pclose(dcpl);
  check(o, "dataset creation");
  check(H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.c_str()), "dataset write");
  check(H5Dclose(d), "dataset close");
  H5Sclose(space);
  H5Tclose(type);
}

// Deflate for what is written once per chunk (a frame's slots, a frame's contacts); the short
// series (step, time, observables, outflow events) stay plain: their last chunk is rewritten at
// every flush, in place when plain, at a new place (the old one lost, see crash_safe_fapl)
// when compressed.
enum class Packing { plain, deflate };

// An extensible dataset whose first dimension (and second, if rank > 1 and grow_second) is
// unlimited; the remaining dimensions are fixed.
hid_t extensible(hid_t parent, const char* name, hid_t type, std::vector<hsize_t> dims,
                 std::vector<hsize_t> chunk, bool grow_second, const void* fill,
                 Packing packing = Packing::plain) {
  const int rank = static_cast<int>(dims.size());
  std::vector<hsize_t> maxdims = dims;
  maxdims[0] = H5S_UNLIMITED;
  if (grow_second && rank > 1) maxdims[1] = H5S_UNLIMITED;
  hid_t space = H5Screate_simple(rank, dims.data(), maxdims.data());
  hid_t dcpl = untimed_dcpl();
  check(H5Pset_chunk(dcpl, rank, chunk.data()), "chunk layout");
  if (packing == Packing::deflate) {
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, 4);
  }
  if (fill) H5Pset_fill_value(dcpl, type, fill);
  H5Pset_fill_time(dcpl, H5D_FILL_TIME_IFSET);
  hid_t d = H5Dcreate2(parent, name, type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  const Outcome o = outcome(d);
  H5Pclose(dcpl);
  H5Sclose(space);
  check(o, "dataset creation");
  return d;
}

std::vector<hsize_t> dims_of(hid_t d) {
  hid_t space = checked(H5Dget_space(d), "dataspace query");
  const int rank = H5Sget_simple_extent_ndims(space);
  const Outcome o = outcome(rank);
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  const Outcome got =
      rank < 0 ? o : outcome(H5Sget_simple_extent_dims(space, dims.data(), nullptr));
  H5Sclose(space);
  check(got, "dataspace query");
  return dims;
}

// The one hyperslab write: rows [first, first + rows) of dimension 0, extending it as needed;
// along dimension 1 only the first `second` entries when second > 0 (a frame's occupied slots),
// all other dimensions whole.
void write_block(hid_t d, hid_t type, hsize_t first, hsize_t rows, hsize_t second,
                 const void* data) {
  std::vector<hsize_t> dims = dims_of(d);
  if (dims[0] < first + rows) {
    dims[0] = first + rows;
    check(H5Dset_extent(d, dims.data()), "extend");
  }
  if (rows == 0) return;
  hid_t fspace = checked(H5Dget_space(d), "dataspace query");
  std::vector<hsize_t> start(dims.size(), 0), cnt = dims;
  start[0] = first;
  cnt[0] = rows;
  if (dims.size() > 1 && second > 0) cnt[1] = second;
  hid_t mspace = H5Screate_simple(static_cast<int>(cnt.size()), cnt.data(), nullptr);
  Outcome o = outcome(mspace);
  if (o.status >= 0)
    o = outcome(
        H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, cnt.data(), nullptr));
  if (o.status >= 0) o = outcome(H5Dwrite(d, type, mspace, fspace, H5P_DEFAULT, data));
  H5Sclose(mspace);
  H5Sclose(fspace);
  check(o, "dataset write");
}

// Frame `index` of a per-frame element: its first `count` slots (the rest keep the fill value).
void write_slab(hid_t d, hid_t type, hsize_t index, hsize_t count, const void* data) {
  if (count == 0) {  // an empty frame: extend only, every slot keeps the fill value
    std::vector<hsize_t> dims = dims_of(d);
    if (dims[0] < index + 1) {
      dims[0] = index + 1;
      check(H5Dset_extent(d, dims.data()), "extend");
    }
    return;
  }
  write_block(d, type, index, 1, count, data);
}

// Row `index` of a 1-D or (n, k) dataset.
void append_row(hid_t d, hid_t type, hsize_t index, const void* data) {
  write_block(d, type, index, 1, 0, data);
}

}  // namespace

H5mdWriter::H5mdWriter(const std::string& path, int dim, std::size_t initial_capacity,
                       const std::vector<double>& box_lo, const std::vector<double>& box_hi,
                       const std::string& scene_given, const std::string& scene_resolved,
                       SlotLayout slots)
    : path_(path),
      dim_(dim),
      capacity_(std::max<std::size_t>(initial_capacity, 1)),
      spin_components_(dim == 2 ? 1 : 3),
      slots_(slots) {
  try {
    create(path, box_lo, box_hi, scene_given, scene_resolved);
  } catch (...) {
    abandon();
    throw;
  }
}

H5mdWriter::H5mdWriter(const std::string& path, int dim, const Counts& c)
    : path_(path), dim_(dim), capacity_(1), spin_components_(dim == 2 ? 1 : 3) {
  try {
    resume(c);
  } catch (...) {
    abandon();
    throw;
  }
}

H5mdWriter::Counts H5mdWriter::counts() const {
  Counts c;
  c.frames = frames_;
  c.outflow_rows = outflow_rows_;
  c.contact_frames = contact_frames_;
  c.contact_rows = contact_rows_;
  c.last_contacts = last_contacts_;
  for (const auto& [name, s] : series_) {
    c.series.push_back(name);
    c.series_rows.push_back(s.n);
  }
  return c;
}

void H5mdWriter::resume(const Counts& c) {
  hid_t fapl = crash_safe_fapl();
  file_ = H5Fopen(path_.c_str(), H5F_ACC_RDWR, fapl);
  const Outcome o = outcome(file_);
  H5Pclose(fapl);
  if (file_ < 0) throw io::OutputError("cannot reopen '" + path_ + "': " + o.reason);
  auto open = [&](const std::string& name, hsize_t rows) {
    const hid_t d = checked(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), "dataset open");
    std::vector<hsize_t> dims = dims_of(d);
    if (dims.empty() || dims[0] < rows)
      throw io::OutputError("'" + name + "' holds fewer rows than the checkpoint recorded");
    dims[0] = rows;
    check(H5Dset_extent(d, dims.data()), "cut back to the checkpoint");
    return d;
  };
  const struct {
    hid_t* id;
    const char* path;
    std::uint64_t rows;
  } datasets[] = {
      {&step_, "particles/all/position/step", c.frames},
      {&time_, "particles/all/position/time", c.frames},
      {&pos_, "particles/all/position/value", c.frames},
      {&vel_, "particles/all/velocity/value", c.frames},
      {&ang_, "particles/all/angular_velocity/value", c.frames},
      {&rad_, "particles/all/radius/value", c.frames},
      {&mass_, "particles/all/mass/value", c.frames},
      {&id_, "particles/all/id/value", c.frames},
      {&edges_, "particles/all/box/edges/value", c.frames},
      {&out_step_, "outflow_events/id/step", c.outflow_rows},
      {&out_time_, "outflow_events/id/time", c.outflow_rows},
      {&out_id_, "outflow_events/id/value", c.outflow_rows},
      {&out_vel_, "outflow_events/velocity/value", c.outflow_rows},
  };
  for (const auto& d : datasets) *d.id = open(d.path, d.rows);
  capacity_ = dims_of(pos_)[1];
  {
    // The layout and the box the run began with.
    hid_t gf = checked(H5Gopen2(file_, "h5md/modules/granflow", H5P_DEFAULT), "group open");
    const htri_t by_id = H5Aexists(gf, kSlotsByIdAttribute);
    H5Gclose(gf);
    slots_ = by_id > 0 ? SlotLayout::by_id : SlotLayout::compact;
    edges_row_.assign(static_cast<std::size_t>(dim_ * dim_), 0.0);
    if (c.frames == 0) throw io::OutputError("the checkpoint records no frame to resume after");
    hid_t fspace = checked(H5Dget_space(edges_), "dataspace query");
    const hsize_t start[3] = {0, 0, 0},
                  count[3] = {1, static_cast<hsize_t>(dim_), static_cast<hsize_t>(dim_)};
    H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr);
    hid_t mspace = H5Screate_simple(3, count, nullptr);
    const Outcome r =
        outcome(H5Dread(edges_, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, edges_row_.data()));
    H5Sclose(mspace);
    H5Sclose(fspace);
    check(r, "reading the box edges");
  }
  for (std::size_t k = 0; k < c.series.size(); ++k) {
    const std::string g = c.series[k] + "/";
    Series s;
    s.step = open(g + "step", c.series_rows[k]);
    s.time = open(g + "time", c.series_rows[k]);
    s.value = open(g + "value", c.series_rows[k]);
    s.n = c.series_rows[k];
    series_.emplace(c.series[k], s);
  }
  if (H5Lexists(file_, "contacts", H5P_DEFAULT) > 0) {
    const struct {
      hid_t* id;
      const char* path;
      std::uint64_t rows;
    } contacts[] = {
        {&c_step_, "contacts/step", c.contact_frames},
        {&c_time_, "contacts/time", c.contact_frames},
        {&c_offset_, "contacts/offset", c.contact_frames},
        {&c_count_, "contacts/count", c.contact_frames},
        {&c_id_, "contacts/id", c.contact_rows},
        {&c_other_, "contacts/other", c.contact_rows},
        {&c_force_, "contacts/force", c.contact_rows},
        {&c_branch_, "contacts/branch", c.contact_rows},
    };
    for (const auto& d : contacts) *d.id = open(d.path, d.rows);
  }
  frames_ = c.frames;
  outflow_rows_ = c.outflow_rows;
  contact_frames_ = c.contact_frames;
  contact_rows_ = c.contact_rows;
  last_contacts_ = c.last_contacts;
  set_status("running");
}

// A file that a SIGKILL or a power loss can stop at any moment and that still opens and holds
// every frame up to the last flush. HDF5 (without SWMR) keeps the file consistent on disk only
// right after a flush; between flushes two things can break that: the metadata cache writing
// some entries early (evictions), and freed space (a chunk rewritten at a new place, a grown
// object header) being handed out again and overwritten while the flushed index still points
// there. Evictions are turned off (the metadata of a trajectory is small: it stays in memory
// until the flush) and freed space is never reused (strategy NONE: the file grows by what
// rewritten chunks leave behind, a few per cent). What remains is a kill during the flush
// itself: HDF5 writes the superblock (the file's end address) last, so the frame being flushed
// can point past it; the readers leave such a last frame out (coarsegrain/h5md_reader.cpp).
// SWMR would close that window too, but leaves a killed file that most readers refuse until
// `h5clear -s` is run on it.
hid_t H5mdWriter::crash_safe_fapl() {
  hid_t fapl = checked(H5Pcreate(H5P_FILE_ACCESS), "property list");
  // Objects still open at H5Fclose are closed with it (an abandoned file leaves nothing open).
  H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  H5AC_cache_config_t mdc;
  mdc.version = H5AC__CURR_CACHE_CONFIG_VERSION;
  check(H5Pget_mdc_config(fapl, &mdc), "metadata cache configuration");
  mdc.evictions_enabled = false;
  mdc.incr_mode = H5C_incr__off;
  mdc.flash_incr_mode = H5C_flash_incr__off;
  mdc.decr_mode = H5C_decr__off;
  check(H5Pset_mdc_config(fapl, &mdc), "metadata cache configuration");
  return fapl;
}

void H5mdWriter::create(const std::string& path, const std::vector<double>& box_lo,
                        const std::vector<double>& box_hi, const std::string& scene_given,
                        const std::string& scene_resolved) {
  const int dim = dim_;
  hid_t fcpl = checked(H5Pcreate(H5P_FILE_CREATE), "property list");
  H5Pset_file_space_strategy(fcpl, H5F_FSPACE_STRATEGY_NONE, false, 1);
  hid_t fapl = crash_safe_fapl();
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl, fapl);
  const Outcome o = outcome(file_);
  H5Pclose(fapl);
  H5Pclose(fcpl);
  if (file_ < 0) throw io::OutputError("cannot create '" + path + "': " + o.reason);

  hid_t h5md = make_group(file_, "h5md");
  attr_ints(h5md, "version", {1, 1});
  attr_string(h5md, "granflow_status", "running");
  hid_t author = make_group(h5md, "author");
  attr_string(author, "name", "granflow user");
  H5Gclose(author);
  hid_t creator = make_group(h5md, "creator");
  attr_string(creator, "name", "granflow");
  attr_string(creator, "version", GRANFLOW_VERSION);
  H5Gclose(creator);
  hid_t modules = make_group(h5md, "modules");
  hid_t units = make_group(modules, "units");
  attr_ints(units, "version", {1, 0});
  attr_string(units, "system", "SI");
  H5Gclose(units);
  hid_t gf = make_group(modules, "granflow");
  attr_ints(gf, "version", {2, 0});
  attr_string(gf, "description",
              "radius and angular_velocity elements (2D: z component only); empty slots have "
              "id = -1 and NaN in float elements; slots: see the attribute slots; observables/ "
              "are sampled at the frames (same steps), series/ holds observables sampled at an "
              "interval of their own; outflow_events/{id, velocity} has a row per removed grain; "
              "parameters/scene_* hold the scene as INI text and parameters' attributes the "
              "channel (channel_*, exit_*); positions are absolute: the box "
              "spans [granflow_offset, granflow_offset + edges] (particles/all/box attribute)");
  attr_string(gf, "slots",
              slots_ == SlotLayout::by_id
                  ? "by_id: slot = grain id in every frame (empty: id -1)"
                  : "compact: a frame's grains in its first slots in id order; a slot may hold "
                    "another grain in the next frame (follow grains by particles/all/id)");
  if (slots_ == SlotLayout::by_id) attr_ints(gf, kSlotsByIdAttribute, {1});
  H5Gclose(gf);
  H5Gclose(modules);
  H5Gclose(h5md);

  hid_t particles = make_group(file_, "particles");
  hid_t all = make_group(particles, "all");
  hid_t box = make_group(all, "box");
  attr_ints(box, "dimension", {dim});
  attr_string_array(box, "boundary", std::vector<std::string>(dim, "none"));
  {
    edges_row_.assign(static_cast<std::size_t>(dim * dim), 0.0);
    for (int a = 0; a < dim; ++a) edges_row_[a * dim + a] = box_hi[a] - box_lo[a];
    hsize_t n = dim;
    hid_t aspace = H5Screate_simple(1, &n, nullptr);
    hid_t a =
        H5Acreate2(box, "granflow_offset", H5T_NATIVE_DOUBLE, aspace, H5P_DEFAULT, H5P_DEFAULT);
    const Outcome oa = outcome(a);
    H5Sclose(aspace);
    check(oa, "attribute creation");
    check(H5Awrite(a, H5T_NATIVE_DOUBLE, box_lo.data()), "attribute write");
    check(H5Aclose(a), "attribute close");
  }

  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::int64_t no_id = -1;
  const hsize_t cap = capacity_, chunk_rows = std::min<hsize_t>(cap, kChunkRows), d = dim;
  auto element = [&](const char* name, const char* unit, hid_t type, std::vector<hsize_t> dims,
                     std::vector<hsize_t> chunk, const void* fill, hid_t& value_out) {
    hid_t g = make_group(all, name);
    if (step_ < 0) {
      step_ = extensible(g, "step", H5T_NATIVE_INT64, {0}, {kSeriesChunkRows}, false, nullptr);
      time_ = extensible(g, "time", H5T_NATIVE_DOUBLE, {0}, {kSeriesChunkRows}, false, nullptr);
      attr_unit(time_, "s");
    } else {
      // step and time are shared by all elements written together (H5MD hard links).
      check(H5Lcreate_hard(all, "position/step", g, "step", H5P_DEFAULT, H5P_DEFAULT), "link");
      check(H5Lcreate_hard(all, "position/time", g, "time", H5P_DEFAULT, H5P_DEFAULT), "link");
    }
    value_out = extensible(g, "value", type, dims, chunk, true, fill, Packing::deflate);
    if (unit[0]) attr_unit(value_out, unit);
    H5Gclose(g);
  };
  element("position", "m", H5T_NATIVE_DOUBLE, {0, cap, d}, {1, chunk_rows, d}, &nan, pos_);
  element("velocity", "m s-1", H5T_NATIVE_DOUBLE, {0, cap, d}, {1, chunk_rows, d}, &nan, vel_);
  if (dim == 2) {
    element("angular_velocity", "s-1", H5T_NATIVE_DOUBLE, {0, cap}, {1, chunk_rows}, &nan, ang_);
  } else {
    element("angular_velocity", "s-1", H5T_NATIVE_DOUBLE, {0, cap, 3}, {1, chunk_rows, 3}, &nan,
            ang_);
  }
  element("radius", "m", H5T_NATIVE_DOUBLE, {0, cap}, {1, chunk_rows}, &nan, rad_);
  element("mass", "kg", H5T_NATIVE_DOUBLE, {0, cap}, {1, chunk_rows}, &nan, mass_);
  element("id", "", H5T_NATIVE_INT64, {0, cap}, {1, chunk_rows}, &no_id, id_);
  {
    // The box as a time-dependent element: its rows pair with the frames.
    hid_t edges = make_group(box, "edges");
    check(H5Lcreate_hard(all, "position/step", edges, "step", H5P_DEFAULT, H5P_DEFAULT), "link");
    check(H5Lcreate_hard(all, "position/time", edges, "time", H5P_DEFAULT, H5P_DEFAULT), "link");
    edges_ = extensible(edges, "value", H5T_NATIVE_DOUBLE, {0, d, d}, {kSeriesChunkRows, d, d},
                        false, nullptr);
    attr_unit(edges_, "m");
    H5Gclose(edges);
  }
  H5Gclose(box);
  H5Gclose(all);
  H5Gclose(particles);

  H5Gclose(make_group(file_, "observables"));
  hid_t outflow = make_group(file_, "outflow_events");
  hid_t out_id = make_group(outflow, "id");
  out_step_ = extensible(out_id, "step", H5T_NATIVE_INT64, {0}, {kSeriesChunkRows}, false, nullptr);
  out_time_ =
      extensible(out_id, "time", H5T_NATIVE_DOUBLE, {0}, {kSeriesChunkRows}, false, nullptr);
  attr_unit(out_time_, "s");
  out_id_ = extensible(out_id, "value", H5T_NATIVE_INT64, {0}, {kSeriesChunkRows}, false, nullptr);
  H5Gclose(out_id);
  hid_t out_vel = make_group(outflow, "velocity");
  check(H5Lcreate_hard(outflow, "id/step", out_vel, "step", H5P_DEFAULT, H5P_DEFAULT), "link");
  check(H5Lcreate_hard(outflow, "id/time", out_vel, "time", H5P_DEFAULT, H5P_DEFAULT), "link");
  out_vel_ = extensible(out_vel, "value", H5T_NATIVE_DOUBLE, {0, d}, {kSeriesChunkRows, d}, false,
                        nullptr);
  attr_unit(out_vel_, "m s-1");
  H5Gclose(out_vel);
  H5Gclose(outflow);

  hid_t params = make_group(file_, "parameters");
  text_dataset(params, "scene_given", scene_given);
  text_dataset(params, "scene_resolved", scene_resolved);
  H5Gclose(params);
  flush();
}

H5mdWriter::~H5mdWriter() {
  abandon();
}

void H5mdWriter::grow_capacity(std::size_t needed) {
  std::size_t cap = capacity_;
  while (cap < needed) cap *= 2;
  for (hid_t d : {pos_, vel_, ang_, rad_, mass_, id_}) {
    std::vector<hsize_t> dims = dims_of(d);
    dims[1] = cap;
    check(H5Dset_extent(d, dims.data()), "grow capacity");
  }
  capacity_ = cap;
}

void H5mdWriter::write_frame(const FrameData& f) {
  if (slots_ == SlotLayout::by_id)
    write_frame_by_id(f);
  else
    write_slots(f);
}

void H5mdWriter::write_slots(const FrameData& f) {
  if (f.count > capacity_) grow_capacity(f.count);
  const hsize_t k = frames_;
  append_row(step_, H5T_NATIVE_INT64, k, &f.step);
  append_row(time_, H5T_NATIVE_DOUBLE, k, &f.time_s);
  append_row(edges_, H5T_NATIVE_DOUBLE, k, edges_row_.data());
  write_slab(pos_, H5T_NATIVE_DOUBLE, k, f.count, f.position);
  write_slab(vel_, H5T_NATIVE_DOUBLE, k, f.count, f.velocity);
  write_slab(ang_, H5T_NATIVE_DOUBLE, k, f.count, f.angular_velocity);
  write_slab(rad_, H5T_NATIVE_DOUBLE, k, f.count, f.radius);
  write_slab(mass_, H5T_NATIVE_DOUBLE, k, f.count, f.mass);
  write_slab(id_, H5T_NATIVE_INT64, k, f.count, f.id);
  ++frames_;
  flush();
}

void H5mdWriter::write_frame_by_id(const FrameData& f) {
  // Grain i goes to slot id[i]; the slots between are empty (fill values).
  std::size_t slots = 0;
  for (std::size_t i = 0; i < f.count; ++i) {
    if (f.id[i] < 0) throw io::OutputError("a grain without an id cannot have a slot by id");
    slots = std::max(slots, static_cast<std::size_t>(f.id[i]) + 1);
  }
  const std::size_t d = dim_, sc = spin_components_;
  FrameBuffers b(slots, dim_, spin_components_, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t i = 0; i < f.count; ++i) {
    const std::size_t s = static_cast<std::size_t>(f.id[i]);
    std::copy_n(f.position + i * d, d, &b.position[s * d]);
    std::copy_n(f.velocity + i * d, d, &b.velocity[s * d]);
    std::copy_n(f.angular_velocity + i * sc, sc, &b.angular_velocity[s * sc]);
    b.radius[s] = f.radius[i];
    b.mass[s] = f.mass[i];
    b.id[s] = f.id[i];
  }
  write_slots(b.view(f.step, f.time_s, dim_, spin_components_));
}

void H5mdWriter::append_observable(const std::string& name, const std::string& unit,
                                   std::int64_t step, double time_s, double value,
                                   Sampling sampling) {
  const char* group = sampling == Sampling::at_frames ? "observables" : "series";
  const std::string key = std::string(group) + "/" + name;
  auto it = series_.find(key);
  if (it == series_.end() && H5Lexists(file_, group, H5P_DEFAULT) > 0 &&
      H5Lexists(file_, key.c_str(), H5P_DEFAULT) > 0) {
    // Begun after the checkpoint this run resumes from: written again from its first row.
    Series s;
    const std::string g = key + "/";
    hid_t* ids[] = {&s.step, &s.time, &s.value};
    const char* parts[] = {"step", "time", "value"};
    for (int k = 0; k < 3; ++k) {
      *ids[k] = checked(H5Dopen2(file_, (g + parts[k]).c_str(), H5P_DEFAULT), "dataset open");
      std::vector<hsize_t> dims = dims_of(*ids[k]);
      dims[0] = 0;
      check(H5Dset_extent(*ids[k], dims.data()), "cut back to the checkpoint");
    }
    it = series_.emplace(key, s).first;
  }
  if (it == series_.end()) {
    Series s;
    if (H5Lexists(file_, group, H5P_DEFAULT) <= 0) H5Gclose(make_group(file_, group));
    hid_t parent = checked(H5Gopen2(file_, group, H5P_DEFAULT), "group open");
    hid_t g = make_group(parent, name.c_str());
    s.step = extensible(g, "step", H5T_NATIVE_INT64, {0}, {kSeriesChunkRows}, false, nullptr);
    s.time = extensible(g, "time", H5T_NATIVE_DOUBLE, {0}, {kSeriesChunkRows}, false, nullptr);
    attr_unit(s.time, "s");
    s.value = extensible(g, "value", H5T_NATIVE_DOUBLE, {0}, {kSeriesChunkRows}, false, nullptr);
    if (!unit.empty()) attr_unit(s.value, unit);
    H5Gclose(g);
    H5Gclose(parent);
    it = series_.emplace(key, s).first;
  }
  Series& s = it->second;
  append_row(s.step, H5T_NATIVE_INT64, s.n, &step);
  append_row(s.time, H5T_NATIVE_DOUBLE, s.n, &time_s);
  append_row(s.value, H5T_NATIVE_DOUBLE, s.n, &value);
  ++s.n;
}

void H5mdWriter::append_outflow(std::int64_t id, std::int64_t step, double time_s,
                                const double* velocity) {
  append_row(out_step_, H5T_NATIVE_INT64, outflow_rows_, &step);
  append_row(out_time_, H5T_NATIVE_DOUBLE, outflow_rows_, &time_s);
  append_row(out_id_, H5T_NATIVE_INT64, outflow_rows_, &id);
  append_row(out_vel_, H5T_NATIVE_DOUBLE, outflow_rows_, velocity);
  ++outflow_rows_;
}

void H5mdWriter::write_contacts(std::int64_t step, double time_s, std::size_t n,
                                const std::int64_t* id, const std::int64_t* other,
                                const double* force, const double* branch) {
  const hsize_t d = dim_;
  if (c_id_ < 0) {
    hid_t g = make_group(file_, "contacts");
    attr_string(g, "description",
                "granflow module: rows offset[k] .. offset[k] + count[k] - 1 are the contacts of "
                "frame k; force on grain `id` from `other` (other < 0: wall -1 - other), branch "
                "= centre of id minus centre of other (or minus the wall contact point)");
    c_step_ = extensible(g, "step", H5T_NATIVE_INT64, {0}, {kSeriesChunkRows}, false, nullptr);
    c_time_ = extensible(g, "time", H5T_NATIVE_DOUBLE, {0}, {kSeriesChunkRows}, false, nullptr);
    attr_unit(c_time_, "s");
    c_offset_ = extensible(g, "offset", H5T_NATIVE_INT64, {0}, {kSeriesChunkRows}, false, nullptr);
    c_count_ = extensible(g, "count", H5T_NATIVE_INT64, {0}, {kSeriesChunkRows}, false, nullptr);
    c_id_ = extensible(g, "id", H5T_NATIVE_INT64, {0}, {4096}, false, nullptr, Packing::deflate);
    c_other_ =
        extensible(g, "other", H5T_NATIVE_INT64, {0}, {4096}, false, nullptr, Packing::deflate);
    c_force_ = extensible(g, "force", H5T_NATIVE_DOUBLE, {0, d}, {4096, d}, false, nullptr,
                          Packing::deflate);
    attr_unit(c_force_, "N");
    c_branch_ = extensible(g, "branch", H5T_NATIVE_DOUBLE, {0, d}, {4096, d}, false, nullptr,
                           Packing::deflate);
    attr_unit(c_branch_, "m");
    H5Gclose(g);
  }
  last_contacts_ = std::max<std::size_t>(last_contacts_, n);
  const std::int64_t offset = static_cast<std::int64_t>(contact_rows_),
                     count = static_cast<std::int64_t>(n);
  append_row(c_step_, H5T_NATIVE_INT64, contact_frames_, &step);
  append_row(c_time_, H5T_NATIVE_DOUBLE, contact_frames_, &time_s);
  append_row(c_offset_, H5T_NATIVE_INT64, contact_frames_, &offset);
  append_row(c_count_, H5T_NATIVE_INT64, contact_frames_, &count);
  ++contact_frames_;
  if (n > 0) {
    write_block(c_id_, H5T_NATIVE_INT64, contact_rows_, n, 0, id);
    write_block(c_other_, H5T_NATIVE_INT64, contact_rows_, n, 0, other);
    write_block(c_force_, H5T_NATIVE_DOUBLE, contact_rows_, n, 0, force);
    write_block(c_branch_, H5T_NATIVE_DOUBLE, contact_rows_, n, 0, branch);
    contact_rows_ += n;
  }
  flush();
}

void H5mdWriter::set_channel(const io::ChannelGeometry& g) {
  hid_t params = checked(H5Gopen2(file_, "parameters", H5P_DEFAULT), "group open");
  try {
    io::write_channel_geometry(params, g);
  } catch (...) {
    H5Gclose(params);
    throw;
  }
  H5Gclose(params);
  flush();
}

void H5mdWriter::set_status(const std::string& status) {
  hid_t h5md = checked(H5Gopen2(file_, "h5md", H5P_DEFAULT), "group open");
  try {
    check(H5Adelete(h5md, "granflow_status"), "attribute delete");
    attr_string(h5md, "granflow_status", status);
  } catch (...) {
    H5Gclose(h5md);
    throw;
  }
  H5Gclose(h5md);
  flush();
}

void H5mdWriter::flush() {
  if (file_ < 0) return;
  check(H5Fflush(file_, H5F_SCOPE_GLOBAL), "flush");
  // A flush that fails half-way leaves a file that no longer opens, so the room for everything
  // up to the next flush is made sure of now, while the file on disk is whole: short of it, the
  // run stops here and the file keeps every frame written so far.
  const std::string shortfall = io::room_shortfall(path_, bytes_until_next_flush());
  if (!shortfall.empty()) throw io::OutputError(shortfall);
}

// An upper bound of what the file grows by until the next flush: a frame's chunks uncompressed
// (twice, for a capacity growth that rewrites them), a new chunk for each series and the
// outflow log, a frame's contacts (twice) and their chunks, and the metadata.
std::uint64_t H5mdWriter::bytes_until_next_flush() const {
  constexpr std::uint64_t kMetadata = 256 * 1024, kSeriesChunk = kSeriesChunkRows * 8;
  const std::uint64_t per_slot = 8 * (2 * dim_ + spin_components_ + 3);
  const std::uint64_t frame = 2 * capacity_ * per_slot;
  const std::uint64_t series = (3 * series_.size() + 3 + dim_ + dim_ * dim_) * kSeriesChunk;
  const std::uint64_t contact_row = 8 * (2 + 2 * dim_);
  const std::uint64_t contacts =
      c_id_ < 0 ? 0 : 2 * last_contacts_ * contact_row + 4096 * contact_row;
  return frame + series + contacts + kMetadata;
}

void H5mdWriter::close() {
  if (file_ < 0) return;
  Outcome first{0, {}};
  auto keep = [&](herr_t status) {
    if (status < 0 && first.status >= 0) first = outcome(status);
  };
  for (auto& [name, s] : series_)
    for (hid_t d : {s.step, s.time, s.value}) keep(H5Dclose(d));
  series_.clear();
  for (hid_t* d :
       {&step_,   &time_,     &pos_,      &vel_,      &ang_,     &rad_,     &mass_,
        &id_,     &edges_,    &out_step_, &out_time_, &out_id_,  &out_vel_, &c_step_,
        &c_time_, &c_offset_, &c_count_,  &c_id_,     &c_other_, &c_force_, &c_branch_}) {
    if (*d >= 0) keep(H5Dclose(*d));
    *d = -1;
  }
  keep(H5Fclose(file_));
  file_ = -1;
  check(first, "close");
}

void H5mdWriter::abandon() noexcept {
  try {
    close();
  } catch (...) {
  }
  if (file_ >= 0) H5Fclose(file_);  // close() failed before reaching it
  file_ = -1;
}

}  // namespace granflow
