#include "coarsegrain/field_writer.hpp"

#include <hdf5.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace granflow::cg {

namespace {

void attr_str(hid_t obj, const char* name, const std::string& v) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<std::size_t>(v.size(), 1));
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, t, v.c_str());
  H5Aclose(a);
  H5Sclose(s);
  H5Tclose(t);
}
void attr_num(hid_t obj, const char* name, double v) {
  hid_t s = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(obj, name, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_DOUBLE, &v);
  H5Aclose(a);
  H5Sclose(s);
}
void dataset(hid_t parent, const char* name, const std::vector<hsize_t>& dims,
             const std::vector<double>& data) {
  hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t d = H5Dcreate2(parent, name, H5T_NATIVE_DOUBLE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0) throw std::runtime_error(std::string("cannot write dataset ") + name);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Dclose(d);
  H5Sclose(s);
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
  std::ofstream x(path);
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << "  <Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const auto& [file, r] : windows)
    x << xdmf_grid(
        r,
        file.substr(file.find_last_of('/') == std::string::npos ? 0 : file.find_last_of('/') + 1),
        true);
  x << "  </Grid>\n </Domain>\n</Xdmf>\n";
}

void write_fields(const std::string& path, const CgResult& r, const std::string& source) {
  const Grid& g = r.grid;
  const int dim = g.dim;
  // Write to a temporary name and rename: a failed write leaves no file called a result.
  const std::string tmp = path + ".partial";
  hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot create '" + path + "'");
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
  hid_t grid = H5Gcreate2(f, "grid", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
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
  hid_t fields = H5Gcreate2(f, "fields", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const std::string per_vol = dim == 2 ? "m-2" : "m-3";
  auto put = [&](const char* name, const char* unit, const std::vector<double>& mean,
                 const std::vector<double>& se, int components) {
    hid_t grp = H5Gcreate2(fields, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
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
  H5Fclose(f);
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot rename to '" + path + "'");

  // XDMF beside it (ParaView, VisIt).
  std::string xdmf = path;
  const auto dot = xdmf.rfind(".h5");
  xdmf = (dot == std::string::npos ? xdmf : xdmf.substr(0, dot)) + ".xdmf";
  std::ofstream x(xdmf);
  x << "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
    << xdmf_grid(r,
                 path.substr(
                     path.find_last_of('/') == std::string::npos ? 0 : path.find_last_of('/') + 1),
                 false)
    << " </Domain>\n</Xdmf>\n";
}

}  // namespace granflow::cg
