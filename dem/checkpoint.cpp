#include "dem/checkpoint.hpp"

#include <hdf5.h>

#include <cstdio>
#include <cstring>

#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"

namespace granflow {

namespace {

constexpr int kFormatVersion = 1;

void put_bytes(hid_t group, const std::string& name, const std::vector<char>& bytes,
               std::size_t element_size) {
  const hsize_t n = bytes.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t d = H5Dcreate2(group, name.c_str(), H5T_NATIVE_UCHAR, space, H5P_DEFAULT, H5P_DEFAULT,
                             H5P_DEFAULT);
  io::Hdf5Outcome o = io::hdf5_outcome(d);
  if (d >= 0 && n > 0)
    o = io::hdf5_outcome(
        H5Dwrite(d, H5T_NATIVE_UCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()));
  if (d >= 0 && o.status >= 0) {
    const unsigned long long es = element_size;
    const hid_t as = H5Screate(H5S_SCALAR);
    const hid_t a = H5Acreate2(d, "element_size", H5T_NATIVE_ULLONG, as, H5P_DEFAULT, H5P_DEFAULT);
    o = io::hdf5_outcome(a < 0 ? a : H5Awrite(a, H5T_NATIVE_ULLONG, &es));
    if (a >= 0) H5Aclose(a);
    H5Sclose(as);
  }
  if (d >= 0) H5Dclose(d);
  H5Sclose(space);
  io::throw_if_failed(o, "checkpoint write");
}

std::vector<char> text_bytes(const std::string& s) {
  return {s.begin(), s.end()};
}

struct ReadCtx {
  Checkpoint* c;
  std::string error;
};

herr_t read_item(hid_t group, const char* name, const H5L_info_t*, void* data) {
  auto* ctx = static_cast<ReadCtx*>(data);
  const hid_t d = H5Dopen2(group, name, H5P_DEFAULT);
  if (d < 0) {
    ctx->error = std::string("cannot open '") + name + "'";
    return -1;
  }
  const hid_t space = H5Dget_space(d);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  H5Sclose(space);
  unsigned long long es = 0;
  const hid_t a = H5Aopen(d, "element_size", H5P_DEFAULT);
  const herr_t ra = a < 0 ? -1 : H5Aread(a, H5T_NATIVE_ULLONG, &es);
  if (a >= 0) H5Aclose(a);
  std::vector<char> bytes(n > 0 ? static_cast<std::size_t>(n) : 0);
  const herr_t rd =
      n > 0 ? H5Dread(d, H5T_NATIVE_UCHAR, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) : 0;
  H5Dclose(d);
  if (n < 0 || ra < 0 || rd < 0 || es == 0) {
    ctx->error = std::string("cannot read '") + name + "'";
    return -1;
  }
  ctx->c->state.put_raw(name, std::move(bytes), static_cast<std::size_t>(es));
  return 0;
}

std::string bytes_text(const StateArchive& a, const std::string& name) {
  const auto it = a.bytes().find(name);
  return it == a.bytes().end() ? std::string() : std::string(it->second.begin(), it->second.end());
}

}  // namespace

std::string checkpoint_path(const std::string& output_file) {
  return output_file + ".checkpoint";
}

void write_checkpoint(const std::string& path, const Scene& s, const std::string& trajectory,
                      double sim_time_s, double wall_time_s, double cpu_time_s,
                      const StateArchive& state) {
  const std::string tmp = io::partial_path(path);
  const hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw io::OutputError("cannot create '" + tmp + "': " + io::hdf5_error_reason());
  try {
    const hid_t meta = H5Gcreate2(f, "run", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    io::throw_if_failed(io::hdf5_outcome(meta), "checkpoint group");
    std::string overrides;
    for (const auto& o : s.overrides) overrides += o + "\n";
    put_bytes(meta, "scene_text", text_bytes(s.source_text), 1);
    put_bytes(meta, "scene_origin", text_bytes(s.source_origin), 1);
    put_bytes(meta, "overrides", text_bytes(overrides), 1);
    put_bytes(meta, "trajectory", text_bytes(trajectory), 1);
    std::vector<char> t(sizeof(double)), w(sizeof(double)), cpu(sizeof(double)), v(sizeof(int));
    std::memcpy(t.data(), &sim_time_s, sizeof(double));
    std::memcpy(w.data(), &wall_time_s, sizeof(double));
    std::memcpy(cpu.data(), &cpu_time_s, sizeof(double));
    std::memcpy(v.data(), &kFormatVersion, sizeof(int));
    put_bytes(meta, "sim_time_s", t, sizeof(double));
    put_bytes(meta, "wall_time_s", w, sizeof(double));
    put_bytes(meta, "cpu_time_s", cpu, sizeof(double));
    put_bytes(meta, "format_version", v, sizeof(int));
    H5Gclose(meta);
    const hid_t g = H5Gcreate2(f, "state", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    io::throw_if_failed(io::hdf5_outcome(g), "checkpoint group");
    for (const auto& [name, bytes] : state.bytes())
      put_bytes(g, name, bytes, state.element_sizes().at(name));
    H5Gclose(g);
    io::throw_if_failed(io::hdf5_outcome(H5Fclose(f)), "checkpoint close");
  } catch (...) {
    H5Fclose(f);
    std::remove(tmp.c_str());
    throw;
  }
  io::commit_partial(tmp, path);
}

Checkpoint read_checkpoint(const std::string& path) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0)
    throw CheckpointError("cannot open checkpoint '" + path + "': " + io::hdf5_error_reason());
  Checkpoint c;
  ReadCtx ctx{&c, {}};
  StateArchive meta(StateArchive::Mode::restore);
  std::swap(meta, c.state);
  herr_t r = H5Literate_by_name(f, "run", H5_INDEX_NAME, H5_ITER_INC, nullptr, read_item, &ctx,
                                H5P_DEFAULT);
  std::swap(meta, c.state);
  if (r >= 0)
    r = H5Literate_by_name(f, "state", H5_INDEX_NAME, H5_ITER_INC, nullptr, read_item, &ctx,
                           H5P_DEFAULT);
  H5Fclose(f);
  if (r < 0)
    throw CheckpointError("'" + path + "' is not a granflow checkpoint" +
                          (ctx.error.empty() ? "" : " (" + ctx.error + ")"));
  int version = 0;
  meta.value("format_version", version);
  if (version != kFormatVersion)
    throw CheckpointError("'" + path + "' has checkpoint format " + std::to_string(version) +
                          "; this build reads " + std::to_string(kFormatVersion));
  meta.value("sim_time_s", c.sim_time_s);
  if (meta.has("wall_time_s")) meta.value("wall_time_s", c.wall_time_s);
  if (meta.has("cpu_time_s")) meta.value("cpu_time_s", c.cpu_time_s);
  c.scene_text = bytes_text(meta, "scene_text");
  c.scene_origin = bytes_text(meta, "scene_origin");
  c.trajectory = bytes_text(meta, "trajectory");
  std::string line;
  for (char ch : bytes_text(meta, "overrides")) {
    if (ch == '\n') {
      c.overrides.push_back(line);
      line.clear();
    } else {
      line += ch;
    }
  }
  return c;
}

}  // namespace granflow
