#include "coarsegrain/h5md_reader.hpp"

#include <algorithm>
#include <cmath>

namespace granflow::cg {

namespace {
std::vector<hsize_t> dims_of(hid_t d) {
  hid_t s = H5Dget_space(d);
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)));
  H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  H5Sclose(s);
  return dims;
}
}  // namespace

H5mdReader::H5mdReader(const std::string& path) : path_(path) {
  H5E_auto2_t func;
  void* data;
  H5Eget_auto2(H5E_DEFAULT, &func, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const bool ok = file_ >= 0 && H5Lexists(file_, "h5md", H5P_DEFAULT) > 0 &&
                  H5Lexists(file_, "particles", H5P_DEFAULT) > 0 &&
                  H5Lexists(file_, "particles/all", H5P_DEFAULT) > 0 &&
                  H5Lexists(file_, "particles/all/position", H5P_DEFAULT) > 0;
  H5Eset_auto2(H5E_DEFAULT, func, data);
  if (!ok) {
    if (file_ >= 0) H5Fclose(file_);
    file_ = -1;
    throw TrajectoryError("'" + path +
                          "' is not an H5MD trajectory (no h5md/ and "
                          "particles/all/position)");
  }
  for (const char* e : {"velocity", "radius", "mass", "id"}) {
    const std::string p = std::string("particles/all/") + e + "/value";
    if (H5Lexists(file_, ("particles/all/" + std::string(e)).c_str(), H5P_DEFAULT) <= 0)
      throw TrajectoryError(path + ": trajectory has no particles/all/" + e +
                            " (needed for coarse-graining)");
  }
  hid_t t = H5Dopen2(file_, "particles/all/position/time", H5P_DEFAULT);
  times_.resize(dims_of(t)[0]);
  H5Dread(t, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, times_.data());
  H5Dclose(t);
  hid_t s = H5Dopen2(file_, "particles/all/position/step", H5P_DEFAULT);
  steps_.resize(dims_of(s)[0]);
  H5Dread(s, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, steps_.data());
  H5Dclose(s);
  hid_t p = H5Dopen2(file_, "particles/all/position/value", H5P_DEFAULT);
  const auto d = dims_of(p);
  H5Dclose(p);
  if (d.size() != 3 || d[0] != times_.size())
    throw TrajectoryError(path + ": particles/all/position/value has an unexpected shape");
  capacity_ = d[1];
  dim_ = static_cast<int>(d[2]);
  hid_t box = H5Gopen2(file_, "particles/all/box", H5P_DEFAULT);
  hid_t edges = H5Dopen2(box, "edges", H5P_DEFAULT);
  std::vector<double> e(dim_);
  H5Dread(edges, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, e.data());
  H5Dclose(edges);
  lo_.assign(dim_, 0.0);
  if (H5Aexists(box, "granflow_offset") > 0) {
    hid_t a = H5Aopen(box, "granflow_offset", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, lo_.data());
    H5Aclose(a);
  }
  H5Gclose(box);
  if (H5Lexists(file_, "contacts", H5P_DEFAULT) > 0) {
    contacts_ = true;
    for (auto [name, vec] :
         {std::pair{"contacts/offset", &c_offset_}, std::pair{"contacts/count", &c_count_}}) {
      hid_t ds = H5Dopen2(file_, name, H5P_DEFAULT);
      vec->resize(dims_of(ds)[0]);
      H5Dread(ds, H5T_NATIVE_LLONG, H5S_ALL, H5S_ALL, H5P_DEFAULT, vec->data());
      H5Dclose(ds);
    }
    if (c_offset_.size() != times_.size())
      throw TrajectoryError(path + ": contacts/ has " + std::to_string(c_offset_.size()) +
                            " frames, particles/ has " + std::to_string(times_.size()));
  }
  hi_.resize(dim_);
  for (int a = 0; a < dim_; ++a) hi_[a] = lo_[a] + e[a];
}

H5mdReader::~H5mdReader() {
  if (file_ >= 0) H5Fclose(file_);
}

std::vector<double> H5mdReader::read_row(const char* element, std::size_t frame,
                                         std::size_t per_slot) {
  const std::string path = std::string("particles/all/") + element + "/value";
  hid_t d = H5Dopen2(file_, path.c_str(), H5P_DEFAULT);
  const auto dims = dims_of(d);
  const std::size_t cap = dims[1];
  std::vector<hsize_t> start(dims.size(), 0), count = dims;
  start[0] = frame;
  count[0] = 1;
  hid_t fs = H5Dget_space(d);
  H5Sselect_hyperslab(fs, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  const hsize_t n = cap * per_slot;
  hid_t ms = H5Screate_simple(1, &n, nullptr);
  std::vector<double> out(n);
  H5Dread(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, out.data());
  H5Sclose(ms);
  H5Sclose(fs);
  H5Dclose(d);
  return out;
}

bool H5mdReader::next(Frame& f) {
  if (frame_ >= times_.size()) return false;
  const std::size_t k = frame_++;
  const auto ids = read_row("id", k, 1);  // ids as doubles are exact below 2^53
  const auto x = read_row("position", k, dim_), v = read_row("velocity", k, dim_);
  const auto r = read_row("radius", k, 1), m = read_row("mass", k, 1);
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
    for (int a = 0; a < dim_; ++a) {
      f.x.push_back(x[i * dim_ + a]);
      f.v.push_back(v[i * dim_ + a]);
    }
    f.radius.push_back(r[i]);
    f.mass.push_back(m[i]);
    f.id.push_back(static_cast<std::int64_t>(ids[i]));
  }
  f.has_contacts = contacts_;
  f.contact_force.clear();
  f.contact_branch.clear();
  f.contact_centre.clear();
  f.contact_wall.clear();
  if (contacts_ && c_count_[k] > 0) {
    const hsize_t n = static_cast<hsize_t>(c_count_[k]), start = static_cast<hsize_t>(c_offset_[k]);
    std::vector<double> force(n * dim_), branch(n * dim_);
    std::vector<long long> cid(n), other(n);
    auto read = [&](const char* name, hid_t type, void* out, hsize_t width) {
      hid_t ds = H5Dopen2(file_, name, H5P_DEFAULT);
      hid_t fs = H5Dget_space(ds);
      const hsize_t st[2] = {start, 0}, ct[2] = {n, width};
      H5Sselect_hyperslab(fs, H5S_SELECT_SET, st, nullptr, ct, nullptr);
      const hsize_t total = n * width;
      hid_t ms = H5Screate_simple(1, &total, nullptr);
      H5Dread(ds, type, ms, fs, H5P_DEFAULT, out);
      H5Sclose(ms);
      H5Sclose(fs);
      H5Dclose(ds);
    };
    read("contacts/id", H5T_NATIVE_LLONG, cid.data(), 1);
    read("contacts/other", H5T_NATIVE_LLONG, other.data(), 1);
    read("contacts/force", H5T_NATIVE_DOUBLE, force.data(), dim_);
    read("contacts/branch", H5T_NATIVE_DOUBLE, branch.data(), dim_);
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
