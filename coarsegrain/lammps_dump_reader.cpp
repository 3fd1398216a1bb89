#include "coarsegrain/lammps_dump_reader.hpp"

#include <cmath>
#include <cstdlib>
#include <map>
#include <sstream>

namespace granflow::cg {

LammpsDumpReader::LammpsDumpReader(const std::string& path, const ReaderOptions& o)
    : path_(path), opt_(o), in_(path) {
  if (!in_) throw TrajectoryError("cannot open '" + path + "'");
  if (!(o.dump_dt_s > 0))
    throw TrajectoryError(path +
                          ": a LAMMPS dump stores steps, not times: give the time step "
                          "(--dt, > 0 s)");
}

void LammpsDumpReader::fail(const std::string& what) const {
  throw TrajectoryError(path_ + ":" + std::to_string(line_no_) + ": " + what);
}

bool LammpsDumpReader::getline(std::string& line) {
  if (!std::getline(in_, line)) return false;
  ++line_no_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

void LammpsDumpReader::rewind() {
  in_.clear();
  in_.seekg(0);
  line_no_ = 0;
}

std::vector<double> LammpsDumpReader::frame_times() {
  rewind();
  std::vector<double> t;
  std::string line;
  while (getline(line)) {
    if (line.rfind("ITEM: TIMESTEP", 0) == 0) {
      if (!getline(line)) fail("file ends inside a TIMESTEP item");
      t.push_back(std::strtod(line.c_str(), nullptr) * opt_.dump_dt_s);
    }
  }
  rewind();
  return t;
}

bool LammpsDumpReader::next(Frame& f) {
  std::string line;
  // Skip to the next frame.
  do {
    if (!getline(line)) return false;
  } while (line.find_first_not_of(" \t") == std::string::npos);
  if (line.rfind("ITEM: TIMESTEP", 0) != 0) fail("expected 'ITEM: TIMESTEP', found '" + line + "'");
  if (!getline(line)) fail("truncated frame: no timestep value");
  char* end = nullptr;
  f.step = std::strtoll(line.c_str(), &end, 10);
  if (end == line.c_str()) fail("timestep '" + line + "' is not an integer");
  f.time_s = static_cast<double>(f.step) * opt_.dump_dt_s;
  if (!getline(line) || line.rfind("ITEM: NUMBER OF ATOMS", 0) != 0)
    fail("truncated frame at step " + std::to_string(f.step) +
         ": expected 'ITEM: NUMBER OF ATOMS'");
  if (!getline(line)) fail("truncated frame: no atom count");
  const long long n = std::strtoll(line.c_str(), &end, 10);
  if (end == line.c_str() || n < 0) fail("atom count '" + line + "' is not a non-negative integer");
  if (!getline(line) || line.rfind("ITEM: BOX BOUNDS", 0) != 0)
    fail("truncated frame at step " + std::to_string(f.step) + ": expected 'ITEM: BOX BOUNDS'");
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    if (!getline(line)) fail("truncated box bounds");
    std::istringstream b(line);
    if (!(b >> lo[a] >> hi[a])) fail("box bounds line '" + line + "' is not two numbers");
  }
  if (!getline(line) || line.rfind("ITEM: ATOMS", 0) != 0)
    fail("truncated frame at step " + std::to_string(f.step) + ": expected 'ITEM: ATOMS ...'");
  std::map<std::string, int> col;
  {
    std::istringstream h(line.substr(11));
    std::string name;
    int k = 0;
    while (h >> name) col[name] = k++;
  }
  for (const char* need : {"id", "x", "y", "vx", "vy"})
    if (!col.count(need))
      fail(std::string("dump has no '") + need +
           "' column (need id x y [z] vx vy [vz] radius|mass)");
  const bool has_r = col.count("radius"), has_m = col.count("mass");
  if (!has_r && !has_m) fail("dump has neither a 'radius' nor a 'mass' column");
  if ((!has_r || !has_m) && !(opt_.density_kg_m3 > 0))
    fail("dump lacks a '" + std::string(has_r ? "mass" : "radius") +
         "' column: give the material density (--density, kg/m^3) to derive it for spheres");
  int dim = opt_.dimension;
  if (dim == 0) dim = (col.count("z") && col.count("vz") && hi[2] - lo[2] > 0) ? 3 : 2;
  const int ncols = static_cast<int>(col.size());
  f.dim = dim;
  f.box_lo.assign(lo, lo + dim);
  f.box_hi.assign(hi, hi + dim);
  f.x.resize(static_cast<std::size_t>(n) * dim);
  f.v.resize(static_cast<std::size_t>(n) * dim);
  f.radius.resize(n);
  f.mass.resize(n);
  f.id.resize(n);
  std::vector<double> cells(ncols);
  const char* xs[3] = {"x", "y", "z"};
  const char* vs[3] = {"vx", "vy", "vz"};
  bool all_z_equal = true;
  double z0 = 0;
  for (long long i = 0; i < n; ++i) {
    if (!getline(line))
      fail("truncated frame at step " + std::to_string(f.step) + ": " + std::to_string(i) + " of " +
           std::to_string(n) + " atom lines");
    const char* p = line.c_str();
    for (int c = 0; c < ncols; ++c) {
      char* e = nullptr;
      cells[c] = std::strtod(p, &e);
      if (e == p) fail("atom line has fewer than " + std::to_string(ncols) + " numbers");
      p = e;
    }
    f.id[i] = static_cast<std::int64_t>(cells[col["id"]]);
    for (int a = 0; a < dim; ++a) {
      if (!col.count(xs[a]) || !col.count(vs[a]))
        fail(std::string("3D dump needs '") + xs[a] + "' and '" + vs[a] + "'");
      f.x[i * dim + a] = cells[col[xs[a]]];
      f.v[i * dim + a] = cells[col[vs[a]]];
    }
    if (dim == 2 && col.count("z")) {
      const double z = cells[col["z"]];
      if (i == 0) z0 = z;
      all_z_equal = all_z_equal && z == z0;
    }
    const double k = 4.0 / 3.0 * M_PI * opt_.density_kg_m3;
    f.radius[i] = has_r ? cells[col["radius"]] : std::cbrt(cells[col["mass"]] / k);
    f.mass[i] = has_m ? cells[col["mass"]] : k * std::pow(f.radius[i], 3);
  }
  if (dim == 2 && !all_z_equal)
    fail(
        "grains of a 2D frame have different z: a 2D analysis would project them onto one plane "
        "(set the dimension to 3 to keep z)");
  return true;
}

}  // namespace granflow::cg
