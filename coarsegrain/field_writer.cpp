#include "coarsegrain/field_writer.hpp"

#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "coarsegrain/axial_plane.hpp"
#include "io/hdf5_attributes.hpp"
#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"

namespace granflow::cg {

namespace {

// Every HDF5 call is checked: a field file that failed to write is never renamed to its name.
// Each reason is read before the next HDF5 call clears it.
using io::hdf5_outcome;
using io::throw_if_failed;

void attr_str(hid_t obj, const char* name, const std::string& v) {
  io::write_text_attribute(obj, name, v);
}
void attr_num(hid_t obj, const char* name, double v) {
  io::write_scalar_attribute(obj, name, H5T_NATIVE_DOUBLE, &v);
}
void dataset(hid_t parent, const char* name, const std::vector<hsize_t>& dims,
             const std::vector<double>& data) {
  hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t d = H5Dcreate2(parent, name, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  io::Hdf5Outcome o = hdf5_outcome(d);
  H5Sclose(s);
  throw_if_failed(o, "dataset creation");
  o = hdf5_outcome(H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()));
  const io::Hdf5Outcome c = hdf5_outcome(H5Dclose(d));
  throw_if_failed(o, "dataset write");
  throw_if_failed(c, "dataset close");
}
hid_t group(hid_t parent, const char* name) {
  hid_t g = H5Gcreate2(parent, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  throw_if_failed(hdf5_outcome(g), "group creation");
  return g;
}

// The file being written: closed (with everything still open in it) when the writer leaves,
// also by an exception.
class OpenFile {
 public:
  explicit OpenFile(const std::string& path) {
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG);
    id_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    const io::Hdf5Outcome o = hdf5_outcome(id_);
    H5Pclose(fapl);
    if (id_ < 0) throw io::OutputError("cannot create '" + path + "': " + o.reason);
  }
  ~OpenFile() {
    if (id_ >= 0) H5Fclose(id_);
  }
  OpenFile(const OpenFile&) = delete;
  OpenFile& operator=(const OpenFile&) = delete;
  hid_t id() const { return id_; }
  void close() {
    const io::Hdf5Outcome c = hdf5_outcome(H5Fclose(id_));
    id_ = -1;
    throw_if_failed(c, "close");
  }

 private:
  hid_t id_ = -1;
};

// Every field of a result with its unit, in the order fields.h5 and the XDMF list them: the one
// list both writers walk.
struct FieldEntry {
  std::string name, unit;
  const std::vector<double>* mean;
  const std::vector<double>* stderr_;
  int rank;  // 0 scalar, 1 vector (dim components), 2 tensor (dim x dim)
  // The datasets of the field's group: its mean and its standard error.
  std::array<std::pair<std::string, const std::vector<double>*>, 2> parts() const {
    return {{{"mean", mean}, {"stderr", stderr_}}};
  }
};

std::vector<FieldEntry> field_table(const CgResult& r) {
  const bool two = r.grid.dim == 2;
  std::vector<FieldEntry> t;
  for (const DerivedFieldSpec& f : kDerivedFields)
    if (!f.with_contacts || !r.mean.contact_stress.empty())
      t.push_back({f.name, two ? f.unit_2d : f.unit_3d, &(r.mean.*f.member), &(r.stderr_.*f.member),
                   f.rank});
  return t;
}

// A 2D vector (tensor) field's values with 3 (3 x 3) components per point, z ones 0.
std::vector<double> padded_to_3d(const std::vector<double>& v, int rank) {
  const std::size_t in = rank == 1 ? 2 : 4, points = v.size() / in;
  std::vector<double> out(points * (rank == 1 ? 3 : 9), 0.0);
  for (std::size_t q = 0; q < points; ++q)
    for (std::size_t c = 0; c < in; ++c)
      out[q * (rank == 1 ? 3 : 9) + (rank == 1 ? c : 3 * (c / 2) + c % 2)] = v[q * in + c];
  return out;
}

// A tube's axial plane (axial_plane.hpp) in annuli as wide as the grid's coarser spacing in x
// and z: axial_plane/{r, y, points} and one dataset per field, shape [ny][nr] (velocity
// [ny][nr][3], components r, y, theta).
void write_axial_plane(hid_t f, const CgResult& r, const io::ChannelGeometry& c) {
  const AxialPlaneFields a = axial_plane(r, c.tube_axis_x_m(), c.tube_axis_z_m(), c.tube_radius_m(),
                                         std::max(r.grid.h(0), r.grid.h(2)));
  hid_t grp = group(f, "axial_plane");
  attr_str(grp, "about",
           "the fields averaged over the azimuth about the tube's axis, in annuli dr_m wide: the "
           "additive fields' area means, velocity (v_r, v_y, v_theta), speed and temperature "
           "formed from them; NaN where an annulus has no grid point or no mass");
  attr_num(grp, "dr_m", a.dr_m);
  const auto nr = static_cast<hsize_t>(a.n_r), ny = static_cast<hsize_t>(a.n_y);
  dataset(grp, "r", {nr}, a.r_m);
  dataset(grp, "y", {ny}, a.y_m);
  dataset(grp, "points", {nr}, std::vector<double>(a.points.begin(), a.points.end()));
  const struct {
    const char* name;
    const char* unit;
    const std::vector<double>* values;
    bool vector;
  } rows[] = {{"number_density", "m-3", &a.number_density, false},
              {"mass_density", "kg m-3", &a.mass_density, false},
              {"volume_fraction", "1", &a.volume_fraction, false},
              {"velocity", "m s-1", &a.velocity, true},
              {"speed", "m s-1", &a.speed, false},
              {"granular_temperature", "m2 s-2", &a.temperature, false}};
  for (const auto& row : rows) {
    std::vector<hsize_t> dims{ny, nr};
    if (row.vector) dims.push_back(3);
    dataset(grp, row.name, dims, *row.values);
    hid_t d = H5Dopen2(grp, row.name, H5P_DEFAULT);
    throw_if_failed(hdf5_outcome(d), "dataset open");
    attr_str(d, "unit", row.unit);
    H5Dclose(d);
  }
  H5Gclose(grp);
}

void write_fields_to(const std::string& tmp, const CgResult& r, const std::string& source,
                     const std::optional<io::ChannelGeometry>& channel) {
  const Grid& g = r.grid;
  const int dim = g.dim;
  OpenFile file(tmp);
  const hid_t f = file.id();
  attr_str(f, "creator", "granflow cg " GRANFLOW_VERSION);
  attr_str(f, "source", source);
  attr_str(f, "kernel", r.kernel.name());
  attr_num(f, "width_m", r.kernel.width_m);
  attr_num(f, "cutoff_m", r.kernel.cutoff_m);
  attr_num(f, "t_first_s", r.t_first);
  attr_num(f, "t_last_s", r.t_last);
  attr_num(f, "frames", static_cast<double>(r.frames));
  attr_num(f, "blocks", static_cast<double>(r.blocks));
  if (channel) io::write_channel_geometry(f, *channel);
  attr_str(
      f, "conventions",
      "time-averaged additive fields, derived fields from the averages; stderr from block "
      "averages; kinetic and contact stress compression-positive (sum m v' v' phi, sum f b psi); "
      "temperature per unit "
      "mass, tr(sigma_k)/(D rho); NaN where there is no mass");
  hid_t grid = group(f, "grid");
  const char* axes[3] = {"x", "y", "z"};
  for (int a = 0; a < dim; ++a) {
    std::vector<double> c(g.n[a]);
    for (int k = 0; k < g.n[a]; ++k) c[k] = g.coord(a, k);
    dataset(grid, axes[a], {static_cast<hsize_t>(g.n[a])}, c);
  }
  H5Gclose(grid);
  std::vector<hsize_t> shape;
  if (dim == 3) shape.push_back(g.n[2]);
  shape.push_back(g.n[1]);
  shape.push_back(g.n[0]);
  hid_t fields = group(f, "fields");
  for (const FieldEntry& e : field_table(r)) {
    hid_t grp = group(fields, e.name.c_str());
    auto dims = shape;
    if (e.rank >= 1) dims.push_back(dim);
    if (e.rank == 2) dims.push_back(dim);
    dataset(grp, "mean", dims, *e.mean);
    if (!e.stderr_->empty()) dataset(grp, "stderr", dims, *e.stderr_);
    attr_str(grp, "unit", e.unit);
    H5Gclose(grp);
  }
  H5Gclose(fields);
  if (dim == 2) {
    // XDMF readers (ParaView's two) draw a 2D field only as a 3D mesh one point deep, with
    // 3-component vectors and 3x3 tensors, and cannot pad components themselves: the copies.
    hid_t padded = group(f, "xdmf");
    attr_str(padded, "about",
             "3D copies of the 2D vector and tensor fields (z components 0, shape [1][ny][nx][3] "
             "or [1][ny][nx][3][3]) for fields.xdmf; the data are in /fields");
    for (const FieldEntry& e : field_table(r)) {
      if (e.rank == 0) continue;
      for (const auto& [suffix, values] : e.parts()) {
        if (values->empty()) continue;
        auto dims = shape;
        dims.insert(dims.begin(), 1);
        dims.push_back(3);
        if (e.rank == 2) dims.push_back(3);
        dataset(padded, (e.name + "_" + suffix).c_str(), dims, padded_to_3d(*values, e.rank));
      }
    }
    H5Gclose(padded);
  }
  if (channel && channel->shape == "tube" && dim == 3) write_axial_plane(f, r, *channel);
  file.close();
}

}  // namespace

std::string xdmf_grid(const CgResult& r, const std::string& h5name, bool with_time) {
  // Always a 3D rectilinear mesh (a 2D field one point deep at z = 0): ParaView's legacy XDMF
  // reader fails on 2-component vectors and draws a 2DRectMesh as a line. Every field of
  // fields.h5 is an attribute, its standard error another (NAME_stderr).
  const Grid& g = r.grid;
  const int dim = g.dim;
  const std::string dims = std::to_string(dim == 3 ? g.n[2] : 1) + " " + std::to_string(g.n[1]) +
                           " " + std::to_string(g.n[0]);
  auto item = [&](const std::string& shape, const std::string& where) {
    return "<DataItem Dimensions=\"" + shape +
           "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" + h5name + ":" + where +
           "</DataItem>";
  };
  std::ostringstream x;
  x << "  <Grid Name=\"fields\" GridType=\"Uniform\">\n";
  if (with_time) x << "   <Time Value=\"" << 0.5 * (r.t_first + r.t_last) << "\"/>\n";
  x << "   <Topology TopologyType=\"3DRectMesh\" Dimensions=\"" << dims << "\"/>\n"
    << "   <Geometry GeometryType=\"VXVYVZ\">\n";
  for (int a = 0; a < 3; ++a) {
    if (a < dim)
      x << "    " << item(std::to_string(g.n[a]), std::string("/grid/") + "xyz"[a]) << "\n";
    else
      x << "    <DataItem Dimensions=\"1\" NumberType=\"Float\" Precision=\"8\" "
           "Format=\"XML\">0</DataItem>\n";
  }
  x << "   </Geometry>\n";
  const char* types[3] = {"Scalar", "Vector", "Tensor"};
  const char* components[3] = {"", " 3", " 9"};
  for (const FieldEntry& e : field_table(r))
    for (const auto& [suffix, values] : e.parts()) {
      if (values->empty()) continue;
      const std::string where = dim == 2 && e.rank > 0 ? "/xdmf/" + e.name + "_" + suffix
                                                       : "/fields/" + e.name + "/" + suffix;
      x << "   <Attribute Name=\"" << e.name << (suffix == "mean" ? "" : "_stderr")
        << "\" AttributeType=\"" << types[e.rank] << "\" Center=\"Node\">\n    "
        << item(dims + components[e.rank], where) << "\n   </Attribute>\n";
    }
  x << "  </Grid>\n";
  return x.str();
}

void write_series_xdmf(const std::string& path,
                       const std::vector<std::pair<std::string, CgResult>>& windows) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& [file, r] : windows)
    x << xdmf_grid(
        r,
        file.substr(file.find_last_of('/') == std::string::npos ? 0 : file.find_last_of('/') + 1),
        true);
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
  io::write_text_file(path, x.str());
}

std::string xdmf_path_for(const std::string& h5_path) {
  const bool h5 = h5_path.size() > 3 && h5_path.compare(h5_path.size() - 3, 3, ".h5") == 0;
  return (h5 ? h5_path.substr(0, h5_path.size() - 3) : h5_path) + ".xdmf";
}

void write_fields(const std::string& path, const CgResult& r, const std::string& source,
                  const std::optional<io::ChannelGeometry>& channel) {
  // Write to a temporary name and rename: a failed write leaves no file called a result.
  const std::string tmp = io::partial_path(path);
  try {
    write_fields_to(tmp, r, source, channel);
  } catch (const io::OutputError& e) {
    std::remove(tmp.c_str());
    throw io::OutputError("writing '" + tmp + "': " + e.what() + " ('" + path + "' is untouched)");
  }
  io::commit_partial(tmp, path);

  // XDMF beside it (ParaView, VisIt).
  const std::string xdmf = xdmf_path_for(path);
  std::ostringstream x;
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << xdmf_grid(r,
                 path.substr(
                     path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1),
                 false)
    << " </Domain>\n</Xdmf>\n";
  io::write_text_file(xdmf, x.str());
}

}  // namespace granflow::cg
