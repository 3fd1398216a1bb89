#include "coarsegrain/lammps_dump_reader.hpp"

#include "coarsegrain/dump_sidecar.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

namespace granflow::cg {

std::array<AxisColumn, 3> position_columns(const std::map<std::string, int>& col) {
  std::array<AxisColumn, 3> out;
  const char* axis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    for (const char* suffix : {"", "u", "s", "su"}) {
      const std::string name = std::string(axis[a]) + suffix;
      const auto it = col.find(name);
      if (it == col.end()) continue;
      out[a] = {it->second, suffix[0] == 's', name};
      break;
    }
  return out;
}

LammpsDumpReader::LammpsDumpReader(const std::string& path, const ReaderOptions& o)
    : path_(path), opt_(o), in_(path) {
  if (const auto side = read_sidecar(path)) {
    channel_ = side->channel;
    if (opt_.dump_dt_s > 0)
      io::check_agrees("--dt", opt_.dump_dt_s, "time step", side->timestep_s, sidecar_path(path));
    opt_.dump_dt_s = side->timestep_s;
  }
  if (!(opt_.dump_dt_s > 0))
    throw TrajectoryError(path +
                          ": a LAMMPS dump stores steps, not times: give the time step "
                          "(--dt, > 0 s)");
  if (!o.contacts_path.empty()) {
    contacts_.emplace(o.contacts_path);
    std::stringstream ss(o.contact_columns);
    std::string name;
    while (std::getline(ss, name, ',')) contact_names_.push_back(name);
    if (contact_names_.size() < 4)
      throw TrajectoryError("contact columns '" + o.contact_columns +
                            "': give the ENTRIES names of id1,id2,fx,fy[,fz] (e.g. "
                            "c_ids[1],c_ids[2],c_pl[1],c_pl[2])");
  }
}

void LammpsDumpReader::read_contacts(Frame& f) {
  auto fail_c = [&](const std::string& what) {
    throw TrajectoryError(opt_.contacts_path + ":" + std::to_string(contacts_->line_number()) +
                          ": " + what);
  };
  auto line_c = [&](std::string& line) { return contacts_->getline(line); };
  std::string line;
  do {
    if (!line_c(line)) fail_c("ends before step " + std::to_string(f.step) + " of the atom dump");
  } while (line.find_first_not_of(" \t") == std::string::npos);
  if (line.rfind("ITEM: TIMESTEP", 0) != 0) fail_c("expected 'ITEM: TIMESTEP'");
  if (!line_c(line)) fail_c("truncated frame");
  const long long step = std::strtoll(line.c_str(), nullptr, 10);
  if (step != f.step)
    fail_c("step " + std::to_string(step) + " where the atom dump has step " +
           std::to_string(f.step) + " (dump both at the same interval)");
  if (!line_c(line) || line.rfind("ITEM: NUMBER OF ENTRIES", 0) != 0)
    fail_c("expected 'ITEM: NUMBER OF ENTRIES'");
  if (!line_c(line)) fail_c("truncated frame");
  const long long n = std::strtoll(line.c_str(), nullptr, 10);
  if (!line_c(line) || line.rfind("ITEM: BOX BOUNDS", 0) != 0)
    fail_c("expected 'ITEM: BOX BOUNDS'");
  for (int a = 0; a < 3; ++a)
    if (!line_c(line)) fail_c("truncated box bounds");
  if (!line_c(line) || line.rfind("ITEM: ENTRIES", 0) != 0) fail_c("expected 'ITEM: ENTRIES ...'");
  std::map<std::string, int> col;
  {
    std::istringstream h(line.substr(13));
    std::string name;
    int k = 0;
    while (h >> name) col[name] = k++;
  }
  std::vector<int> idx;
  for (const auto& name : contact_names_) {
    if (!col.count(name)) fail_c("no column '" + name + "' in ENTRIES");
    idx.push_back(col[name]);
  }
  std::map<std::int64_t, std::size_t> where;
  for (std::size_t i = 0; i < f.id.size(); ++i) where[f.id[i]] = i;
  const int dim = f.dim;
  f.has_contacts = true;
  f.contact_force.clear();
  f.contact_branch.clear();
  f.contact_centre.clear();
  f.contact_wall.clear();
  std::vector<double> cells(col.size());
  for (long long e = 0; e < n; ++e) {
    if (!line_c(line)) fail_c("truncated frame at step " + std::to_string(step));
    const char* p = line.c_str();
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      cells[c] = std::strtod(p, &end);
      if (end == p)
        fail_c("entry line has fewer than " + std::to_string(cells.size()) + " numbers");
      p = end;
    }
    const auto a = where.find(static_cast<std::int64_t>(cells[idx[0]]));
    const auto b = where.find(static_cast<std::int64_t>(cells[idx[1]]));
    if (a == where.end() || b == where.end())
      fail_c("contact names an atom id missing from the atom dump");
    for (int d = 0; d < dim; ++d) {
      const double xi = f.x[a->second * dim + d], xj = f.x[b->second * dim + d];
      f.contact_centre.push_back(xi);
      f.contact_branch.push_back(xi - xj);
      f.contact_force.push_back(d + 2 < static_cast<int>(idx.size()) ? cells[idx[2 + d]] : 0.0);
    }
    f.contact_wall.push_back(0);
  }
}

void LammpsDumpReader::fail(const std::string& what) const {
  throw TrajectoryError(path_ + ":" + std::to_string(in_.line_number()) + ": " + what);
}

bool LammpsDumpReader::getline(std::string& line) {
  return in_.getline(line);
}

void LammpsDumpReader::rewind() {
  in_.rewind();
  have_step_ = false;
  if (contacts_) contacts_->rewind();
}

void LammpsDumpReader::scan() {
  // One pass over the file for the frames' times and the dimension. A 2D LAMMPS run (dimension
  // 2, enforce2d) still writes z, vz and a z extent: the dimension is what the data say over
  // every frame, not what the columns or the box suggest.
  rewind();
  times_.clear();
  bool has_z = false, has_vz = false, vz_zero = true, first_z = true, z_scaled = false;
  double z_lo = 0, z_hi = 0, box_depth = 0, r_max = 0, box_z_lo = 0, frame_depth = 0;
  std::string line;
  int iz = -1, ivz = -1, ir = -1, last = -1;  // columns of the frame being read; -1: none
  while (getline(line)) {
    if (line.rfind("ITEM:", 0) == 0) {
      last = -1;  // a header line: not an atom line
      if (line.rfind("ITEM: TIMESTEP", 0) == 0) {
        if (!getline(line)) fail("file ends inside a TIMESTEP item");
        times_.push_back(std::strtod(line.c_str(), nullptr) * opt_.dump_dt_s);
      } else if (line.rfind("ITEM: BOX BOUNDS", 0) == 0) {
        for (int a = 0; a < 3 && getline(line); ++a) {
          std::istringstream b(line);
          double lo = 0, hi = 0;
          if (a == 2 && (b >> lo >> hi)) {
            box_depth = std::max(box_depth, hi - lo);
            box_z_lo = lo;
            frame_depth = hi - lo;
          }
        }
      } else if (line.rfind("ITEM: ATOMS", 0) == 0) {
        std::istringstream h(line.substr(11));
        std::map<std::string, int> col;
        std::string name;
        for (int k = 0; h >> name; ++k) col.emplace(name, k);
        const AxisColumn z = position_columns(col)[2];
        iz = z.column;
        z_scaled = z.scaled;
        ivz = col.count("vz") ? col["vz"] : -1;
        ir = col.count("radius") ? col["radius"] : -1;
        has_z = has_z || iz >= 0;
        has_vz = has_vz || ivz >= 0;
        last = std::max({iz, ivz, ir});
      }
      continue;
    }
    if (last < 0) continue;  // the lines of TIMESTEP and NUMBER OF ATOMS, or no column wanted
    const char* p = line.c_str();
    for (int c = 0; c <= last; ++c) {
      char* e = nullptr;
      double v = std::strtod(p, &e);
      if (e == p) break;  // a short line: next() names it
      if (c == iz) {
        if (z_scaled) v = box_z_lo + v * frame_depth;
        z_lo = first_z ? v : std::min(z_lo, v);
        z_hi = first_z ? v : std::max(z_hi, v);
        first_z = false;
      }
      if (c == ivz && v != 0) vz_zero = false;
      if (c == ir && v > r_max) r_max = v;
      p = e;
    }
  }
  rewind();
  if (opt_.dimension == 2 || opt_.dimension == 3) {
    dim_ = opt_.dimension;
    dim_note_ = std::to_string(dim_) + "D, as asked (--dimension)";
    return;
  }
  const bool flat = !has_z || (z_hi == z_lo && (!has_vz || vz_zero));
  dim_ = flat ? 2 : 3;
  if (!has_z) {
    dim_note_ = "2D: the dump has no z column";
  } else if (flat) {
    std::ostringstream o;
    o << "2D: z = " << z_lo << " m and " << (has_vz ? "vz = 0" : "no vz column")
      << " in every frame (as a LAMMPS 'dimension 2' run writes them); --dimension 3 to keep z";
    dim_note_ = o.str();
  } else {
    std::ostringstream o;
    o << "3D: z spans [" << z_lo << ", " << z_hi << "] m" << (vz_zero ? "" : " and vz is not zero");
    dim_note_ = o.str();
    // A box barely deeper than a grain with z not constant: maybe a 2D run whose grains drifted
    // off the plane, maybe a thin 3D slab; the data cannot tell, so say so.
    if (r_max > 0 && box_depth < 4 * r_max)
      dim_warning_ = "the box is only " + std::to_string(box_depth) + " m deep (" +
                     std::to_string(box_depth / r_max) +
                     " radii) but z is not constant: read as 3D; --dimension 2 projects onto the "
                     "x-y plane";
  }
}

std::vector<double> LammpsDumpReader::frame_times() {
  if (dim_ == 0) scan();
  rewind();
  return times_;
}

bool LammpsDumpReader::next(Frame& f) {
  if (dim_ == 0) {
    // The first frame: the scan rewinds, so it must come before anything is read.
    scan();
  }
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
  if (have_step_ && f.step <= last_step_)
    fail("timestep " + std::to_string(f.step) + " does not follow the previous frame's " +
         std::to_string(last_step_) + " (frames must be in increasing time)");
  last_step_ = f.step;
  have_step_ = true;
  f.time_s = static_cast<double>(f.step) * opt_.dump_dt_s;
  if (!getline(line) || line.rfind("ITEM: NUMBER OF ATOMS", 0) != 0)
    fail("truncated frame at step " + std::to_string(f.step) +
         ": expected 'ITEM: NUMBER OF ATOMS'");
  if (!getline(line)) fail("truncated frame: no atom count");
  const long long n = std::strtoll(line.c_str(), &end, 10);
  if (end == line.c_str() || n < 0) fail("atom count '" + line + "' is not a non-negative integer");
  const std::size_t count_line = in_.line_number();
  if (!getline(line) || line.rfind("ITEM: BOX BOUNDS", 0) != 0)
    fail("truncated frame at step " + std::to_string(f.step) + ": expected 'ITEM: BOX BOUNDS'");
  // A triclinic box ('ITEM: BOX BOUNDS xy xz yz ...') gives its bounding box and tilts.
  const bool triclinic = line.find(" xy ") != std::string::npos;
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    if (!getline(line)) fail("truncated box bounds");
    std::istringstream b(line);
    if (!(b >> lo[a] >> hi[a])) fail("box bounds line '" + line + "' is not two numbers");
    if (!std::isfinite(lo[a]) || !std::isfinite(hi[a]) || hi[a] < lo[a])
      fail("box bounds '" + line + "' are not a finite interval lo <= hi");
  }
  if (!getline(line) || line.rfind("ITEM: ATOMS", 0) != 0)
    fail("truncated frame at step " + std::to_string(f.step) + ": expected 'ITEM: ATOMS ...'");
  std::map<std::string, int> col;
  std::vector<std::string> names;
  std::set<std::string> repeated;
  {
    std::istringstream h(line.substr(11));
    std::string name;
    while (h >> name) {
      if (!col.emplace(name, static_cast<int>(names.size())).second) repeated.insert(name);
      names.push_back(name);
    }
  }
  // LIGGGHTS's tutorials dump 'id type type x y z ...': a repeated column is harmless unless it
  // is one this reader takes values from, where it would be ambiguous.
  for (const auto& name : repeated)
    if (name == "id" || name == "radius" || name == "mass" || name[0] == 'x' || name[0] == 'y' ||
        name[0] == 'z' || name[0] == 'v')
      fail("column '" + name + "' appears twice in 'ITEM: ATOMS'");
  std::set<std::int64_t> seen_ids;
  for (const char* need : {"id", "vx", "vy"})
    if (!col.count(need))
      fail(std::string("dump has no '") + need +
           "' column (need id x y [z] vx vy [vz] radius|mass)");
  const std::array<AxisColumn, 3> pos = position_columns(col);
  for (int a = 0; a < 2; ++a)
    if (pos[a].column < 0)
      fail(std::string("dump has no ") + "xy"[a] + " position (a column " + "xy"[a] + ", " +
           "xy"[a] + "u, " + "xy"[a] + "s or " + "xy"[a] + "su)");
  if (triclinic && (pos[0].scaled || pos[1].scaled || pos[2].scaled))
    fail(
        "scaled coordinates in a triclinic box are not read (the tilt mixes the axes): dump x y "
        "z or xu yu zu");
  const bool has_r = col.count("radius"), has_m = col.count("mass");
  if (!has_r && !has_m) fail("dump has neither a 'radius' nor a 'mass' column");
  if ((!has_r || !has_m) && !(opt_.density_kg_m3 > 0))
    fail("dump lacks a '" + std::string(has_r ? "mass" : "radius") +
         "' column: give the material density (--density, kg/m^3) to derive it for spheres");
  const int dim = dim_;
  const int ncols = static_cast<int>(names.size());
  // Each atom line holds at least a digit and a separator per column: a count beyond what the
  // rest of the file can hold is a damaged header, refused before anything is allocated.
  const std::uint64_t left = in_.max_bytes_left();
  if (static_cast<std::uint64_t>(n) > left / (2 * static_cast<std::uint64_t>(ncols)))
    throw TrajectoryError(path_ + ":" + std::to_string(count_line) + ": atom count " +
                          std::to_string(n) + " is more than the rest of the file (" +
                          std::to_string(left) + " bytes) can hold at " + std::to_string(ncols) +
                          " columns a line (a truncated frame, or a damaged count)");
  f.dim = dim;
  f.box_lo.assign(lo, lo + dim);
  f.box_hi.assign(hi, hi + dim);
  f.x.resize(static_cast<std::size_t>(n) * dim);
  f.v.resize(static_cast<std::size_t>(n) * dim);
  f.radius.resize(n);
  f.mass.resize(n);
  f.id.resize(n);
  std::vector<double> cells(ncols);
  const char* vs[3] = {"vx", "vy", "vz"};
  for (long long i = 0; i < n; ++i) {
    if (!getline(line))
      fail("truncated frame at step " + std::to_string(f.step) + ": " + std::to_string(i) + " of " +
           std::to_string(n) + " atom lines");
    const char* p = line.c_str();
    for (int c = 0; c < ncols; ++c) {
      char* e = nullptr;
      cells[c] = std::strtod(p, &e);
      if (e == p) fail("atom line has fewer than " + std::to_string(ncols) + " numbers");
      if (!std::isfinite(cells[c]))
        fail("column " + std::to_string(c + 1) + " ('" + names[c] + "') is '" +
             std::string(p, static_cast<std::size_t>(e - p)) + "', not a finite number");
      p = e;
    }
    const double id = cells[col["id"]];
    if (!(id >= 0 && id < 9.007199254740992e15 && id == std::floor(id)))
      fail("atom id " + std::to_string(id) + " is not a non-negative integer");
    f.id[i] = static_cast<std::int64_t>(id);
    if (!seen_ids.insert(f.id[i]).second)
      fail("atom id " + std::to_string(f.id[i]) + " appears twice in the frame at step " +
           std::to_string(f.step));
    for (int a = 0; a < dim; ++a) {
      if (pos[a].column < 0 || !col.count(vs[a]))
        fail(std::string("3D dump needs a ") + "xyz"[a] + " position and '" + vs[a] + "'");
      const double c = cells[pos[a].column];
      f.x[i * dim + a] = pos[a].scaled ? lo[a] + c * (hi[a] - lo[a]) : c;
      f.v[i * dim + a] = cells[col[vs[a]]];
    }
    const double k = 4.0 / 3.0 * M_PI * opt_.density_kg_m3;
    if (has_r && !(cells[col["radius"]] > 0))
      fail("radius " + std::to_string(cells[col["radius"]]) + " of atom " +
           std::to_string(f.id[i]) + " is not positive");
    if (has_m && !(cells[col["mass"]] > 0))
      fail("mass " + std::to_string(cells[col["mass"]]) + " of atom " + std::to_string(f.id[i]) +
           " is not positive");
    f.radius[i] = has_r ? cells[col["radius"]] : std::cbrt(cells[col["mass"]] / k);
    f.mass[i] = has_m ? cells[col["mass"]] : k * std::pow(f.radius[i], 3);
  }
  if (contacts_) read_contacts(f);
  return true;
}

}  // namespace granflow::cg
