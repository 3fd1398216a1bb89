#include "coarsegrain/field_writer.hpp"

#include <hdf5.h>

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"

namespace granflow::cg {

namespace {

// Every HDF5 call is checked: a field file that failed to write is never renamed to its name.
// Each reason is read before the next HDF5 call clears it.
using io::hdf5_outcome;
using io::throw_if_failed;

void attr_write(hid_t obj, const char* name, hid_t type, const void* value) {
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, type, s, H5P_DEFAULT, H5P_DEFAULT);
  io::Hdf5Outcome o = hdf5_outcome(a);
  if (a >= 0) o = hdf5_outcome(H5Awrite(a, type, value));
  if (a >= 0) H5Aclose(a);
  H5Sclose(s);
  throw_if_failed(o, "attribute write");
}
void attr_str(hid_t obj, const char* name, const std::string& v) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<std::size_t>(v.size(), 1));
  try {
    attr_write(obj, name, t, v.c_str());
  } catch (...) {
    H5Tclose(t);
    throw;
  }
  H5Tclose(t);
}
void attr_num(hid_t obj, const char* name, double v) {
  attr_write(obj, name, H5T_NATIVE_DOUBLE, &v);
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

// Writes `text` to `path` through its partial name.
void write_text_file(const std::string& path, const std::string& text) {
  const std::string tmp = io::partial_path(path);
  {
    std::ofstream x(tmp);
    x << text;
    x.flush();
    if (!x) {
      std::remove(tmp.c_str());
      throw io::OutputError("writing '" + tmp + "' failed: " + io::errno_text(errno));
    }
  }
  io::commit_partial(tmp, path);
}

void write_fields_to(const std::string& tmp, const CgResult& r, const std::string& source) {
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
  const std::string per_vol = dim == 2 ? "m-2" : "m-3";
  auto put = [&](const char* name, const char* unit, const std::vector<double>& mean,
                 const std::vector<double>& se, int components) {
    hid_t grp = group(fields, name);
    auto dims = shape;
    if (components == dim) dims.push_back(dim);
    if (components == dim * dim) {
      dims.push_back(dim);
      dims.push_back(dim);
    }
    dataset(grp, "mean", dims, mean);
    if (!se.empty()) dataset(grp, "stderr", dims, se);
    attr_str(grp, "unit", unit);
    H5Gclose(grp);
  };
  const std::string nd = per_vol, md = "kg " + per_vol, st = dim == 2 ? "kg s-2" : "kg m-1 s-2";
  put("number_density", nd.c_str(), r.mean.number_density, r.stderr_.number_density, 1);
  put("mass_density", md.c_str(), r.mean.mass_density, r.stderr_.mass_density, 1);
  put("volume_fraction", "1", r.mean.volume_fraction, r.stderr_.volume_fraction, 1);
  const std::string mom = dim == 2 ? "kg m-1 s-1" : "kg m-2 s-1";
  put("momentum", mom.c_str(), r.mean.momentum, r.stderr_.momentum, dim);
  put("momentum_flux", (dim == 2 ? "kg s-2" : "kg m-1 s-2"), r.mean.momentum_flux,
      r.stderr_.momentum_flux, dim * dim);
  put("velocity", "m s-1", r.mean.velocity, r.stderr_.velocity, dim);
  put("speed", "m s-1", r.mean.speed, r.stderr_.speed, 1);
  put("kinetic_stress", st.c_str(), r.mean.kinetic_stress, r.stderr_.kinetic_stress, dim * dim);
  put("granular_temperature", "m2 s-2", r.mean.temperature, r.stderr_.temperature, 1);
  if (!r.mean.contact_stress.empty()) {
    put("contact_stress", st.c_str(), r.mean.contact_stress, r.stderr_.contact_stress, dim * dim);
    put("stress", st.c_str(), r.mean.stress, r.stderr_.stress, dim * dim);
    const std::string fd = dim == 2 ? "N m-2" : "N m-3";
    put("wall_force_density", fd.c_str(), r.mean.wall_force_density, r.stderr_.wall_force_density,
        dim);
  }
  H5Gclose(fields);
  file.close();
}

}  // namespace

std::string xdmf_grid(const CgResult& r, const std::string& h5name, bool with_time) {
  const Grid& g = r.grid;
  const int dim = g.dim;
  const char* axes[3] = {"x", "y", "z"};
  std::string dims_text;
  for (int a = dim - 1; a >= 0; --a) {
    if (a != dim - 1) dims_text += ' ';
    dims_text += std::to_string(g.n[a]);
  }
  std::ostringstream x;
  x << "  <Grid Name=\"fields\" GridType=\"Uniform\">\n";
  if (with_time) x << "   <Time Value=\"" << 0.5 * (r.t_first + r.t_last) << "\"/>\n";
  x << "   <Topology TopologyType=\"" << (dim == 2 ? "2DRectMesh" : "3DRectMesh")
    << "\" Dimensions=\"" << dims_text << "\"/>\n"
    << "   <Geometry GeometryType=\"" << (dim == 2 ? "VXVY" : "VXVYVZ") << "\">\n";
  for (int a = 0; a < dim; ++a)
    x << "    <DataItem Dimensions=\"" << g.n[a]
      << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5name << ":/grid/" << axes[a]
      << "</DataItem>\n";
  x << "   </Geometry>\n";
  for (const char* name :
       {"number_density", "mass_density", "volume_fraction", "speed", "granular_temperature"})
    x << "   <Attribute Name=\"" << name << "\" AttributeType=\"Scalar\" Center=\"Node\">\n"
      << "    <DataItem Dimensions=\"" << dims_text
      << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5name << ":/fields/" << name
      << "/mean</DataItem>\n   </Attribute>\n";
  x << "   <Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\">\n"
    << "    <DataItem Dimensions=\"" << dims_text << " " << dim
    << "\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">" << h5name
    << ":/fields/velocity/mean</DataItem>\n   </Attribute>\n";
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
  write_text_file(path, x.str());
}

std::string xdmf_path_for(const std::string& h5_path) {
  const bool h5 = h5_path.size() > 3 && h5_path.compare(h5_path.size() - 3, 3, ".h5") == 0;
  return (h5 ? h5_path.substr(0, h5_path.size() - 3) : h5_path) + ".xdmf";
}

void write_fields(const std::string& path, const CgResult& r, const std::string& source) {
  // Write to a temporary name and rename: a failed write leaves no file called a result.
  const std::string tmp = io::partial_path(path);
  try {
    write_fields_to(tmp, r, source);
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
  write_text_file(xdmf, x.str());
}

}  // namespace granflow::cg
