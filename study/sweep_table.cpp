#include "study/sweep_table.hpp"

#include <hdf5.h>

#include <cerrno>
#include <cstdio>
#include <fstream>
#include <functional>
#include <sstream>

#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"

namespace granflow::study {

namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string varied_value(const PointRecord& r, const std::string& key) {
  for (const auto& [k, v] : r.varied)
    if (k == key) return v;
  return "";
}

struct NumberColumn {
  const char* name;
  const char* unit;
  std::function<double(const PointRecord&)> get;
};
struct TextColumn {
  const char* name;
  std::function<std::string(const PointRecord&, const TableContext&)> get;
};

// The columns after the varied keys and the seed, in order; one list for both files.
const std::vector<NumberColumn>& number_columns() {
  static const std::vector<NumberColumn> c = {
      {"outflow_per_s", "1/s", [](const PointRecord& r) { return r.outflow_per_s; }},
      {"outflow_stderr_per_s", "1/s", [](const PointRecord& r) { return r.outflow_stderr_per_s; }},
      {"window_from_s", "s", [](const PointRecord& r) { return r.window_from_s; }},
      {"window_to_s", "s", [](const PointRecord& r) { return r.window_to_s; }},
      {"inflow_achieved_per_s", "1/s", [](const PointRecord& r) { return r.inflow_per_s; }},
      {"inflow_stderr_per_s", "1/s", [](const PointRecord& r) { return r.inflow_stderr_per_s; }},
      {"final_count", "1", [](const PointRecord& r) { return r.final_count; }},
      {"growth_per_s", "1/s", [](const PointRecord& r) { return r.growth_per_s; }},
      {"growth_stderr_per_s", "1/s", [](const PointRecord& r) { return r.growth_stderr_per_s; }},
      {"pile_height_m", "m", [](const PointRecord& r) { return r.pile_height_m; }},
      {"duration_s", "s", [](const PointRecord& r) { return r.duration_s; }},
      {"wall_time_s", "s", [](const PointRecord& r) { return r.wall_time_s; }},
      {"cpu_time_s", "s", [](const PointRecord& r) { return r.cpu_time_s; }},
      {"steps", "1", [](const PointRecord& r) { return static_cast<double>(r.steps); }},
  };
  return c;
}
// The rule a row's state came from: "this table's" (the classifier_rule attribute) for the
// usual row, else the other rule in full (a row reused without --reanalyse), or "unrecorded"
// (records before 2026-12-21 kept none).
std::string rule_of(const PointRecord& r, const TableContext& context) {
  if (r.rule.empty()) return "unrecorded";
  return r.rule == describe_rule(context.rule) ? "this table's" : r.rule;
}

const std::vector<TextColumn>& text_columns() {
  using C = const TableContext&;
  static const std::vector<TextColumn> c = {
      {"state", [](const PointRecord& r, C) { return r.state; }},
      {"reason", [](const PointRecord& r, C) { return r.reason; }},
      {"rule", rule_of},
      {"run_status", [](const PointRecord& r, C) { return r.run_status; }},
      {"trajectory", [](const PointRecord& r, C) { return r.trajectory; }},
      {"scene_key", [](const PointRecord& r, C) { return r.scene_key; }},
  };
  return c;
}

[[noreturn]] void failed(const std::string& path, const std::string& what) {
  const std::string why = io::hdf5_error_reason();
  throw io::OutputError("writing '" + path + "': " + what + (why.empty() ? "" : ": " + why));
}

class H5Table {
 public:
  H5Table(const std::string& path, const std::string& partial) : path_(path) {
    file_ = H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file_ < 0) failed(path_, "creating the file");
    group_ = H5Gcreate2(file_, "sweep", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (group_ < 0) failed(path_, "creating /sweep");
  }
  ~H5Table() {
    if (group_ >= 0) H5Gclose(group_);
    if (file_ >= 0) H5Fclose(file_);
  }
  H5Table(const H5Table&) = delete;
  H5Table& operator=(const H5Table&) = delete;

  void numbers(const std::string& name, const std::vector<double>& v, const char* unit) {
    const hsize_t n = v.size();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t d = space < 0 ? -1
                              : H5Dcreate2(group_, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                           H5P_DEFAULT, H5P_DEFAULT);
    herr_t r = d < 0 ? -1 : 0;
    if (r >= 0 && n > 0)
      r = H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    if (r >= 0) r = text_attribute(d, "unit", unit);
    if (d >= 0) H5Dclose(d);
    if (space >= 0) H5Sclose(space);
    if (r < 0) failed(path_, "writing /sweep/" + name);
  }
  void texts(const std::string& name, const std::vector<std::string>& v) {
    std::vector<const char*> p;
    for (const auto& s : v) p.push_back(s.c_str());
    const hsize_t n = v.size();
    const hid_t type = utf8_type();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t d = space < 0 || type < 0 ? -1
                                          : H5Dcreate2(group_, name.c_str(), type, space,
                                                       H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    herr_t r = d < 0 ? -1 : 0;
    if (r >= 0 && n > 0) r = H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data());
    if (d >= 0) H5Dclose(d);
    if (space >= 0) H5Sclose(space);
    if (type >= 0) H5Tclose(type);
    if (r < 0) failed(path_, "writing /sweep/" + name);
  }
  void attribute(const std::string& name, const std::string& value) {
    if (text_attribute(group_, name.c_str(), value) < 0)
      failed(path_, "writing the attribute /sweep@" + name);
  }
  void attribute(const std::string& name, double value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = space < 0 ? -1
                              : H5Acreate2(group_, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT,
                                           H5P_DEFAULT);
    const herr_t r = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_DOUBLE, &value);
    if (a >= 0) H5Aclose(a);
    if (space >= 0) H5Sclose(space);
    if (r < 0) failed(path_, "writing the attribute /sweep@" + name);
  }
  void close() {
    const herr_t a = H5Gclose(group_);
    group_ = -1;
    const herr_t b = H5Fclose(file_);
    file_ = -1;
    if (a < 0 || b < 0) failed(path_, "closing the file");
  }

 private:
  // Variable-length UTF-8 strings: what h5py reads as str and MDAnalysis-era tools expect.
  static hid_t utf8_type() {
    const hid_t t = H5Tcopy(H5T_C_S1);
    if (t < 0) return t;
    if (H5Tset_size(t, H5T_VARIABLE) < 0 || H5Tset_cset(t, H5T_CSET_UTF8) < 0) {
      H5Tclose(t);
      return -1;
    }
    return t;
  }
  static herr_t text_attribute(hid_t on, const char* name, const std::string& value) {
    const hid_t type = utf8_type();
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a =
        type < 0 || space < 0 ? -1 : H5Acreate2(on, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char* p = value.c_str();
    const herr_t r = a < 0 ? -1 : H5Awrite(a, type, &p);
    if (a >= 0) H5Aclose(a);
    if (space >= 0) H5Sclose(space);
    if (type >= 0) H5Tclose(type);
    return r;
  }
  std::string path_;
  hid_t file_ = -1, group_ = -1;
};

}  // namespace

void write_sweep_csv(const std::string& path, const std::vector<PointRecord>& rows,
                     const TableContext& context) {
  std::ostringstream o;
  for (const auto& k : context.varied_keys) o << csv_field(k) << ",";
  o << "seed";
  for (const auto& c : number_columns()) o << "," << c.name;
  for (const auto& c : text_columns()) o << "," << c.name;
  o << "\n";
  for (const auto& r : rows) {
    for (const auto& k : context.varied_keys) o << csv_field(varied_value(r, k)) << ",";
    o << r.seed;
    for (const auto& c : number_columns()) o << "," << exact_text(c.get(r));
    for (const auto& c : text_columns()) o << "," << csv_field(c.get(r, context));
    o << "\n";
  }
  io::write_text_file(path, o.str());
}

void write_sweep_h5(const std::string& path, const std::vector<PointRecord>& rows,
                    const TableContext& context) {
  const std::string partial = io::partial_path(path);
  {
    H5Table t(path, partial);
    for (const auto& k : context.varied_keys) {
      std::vector<std::string> v;
      for (const auto& r : rows) v.push_back(varied_value(r, k));
      t.texts(k, v);  // as given on the command line (a value may be a word: a law's name)
    }
    std::vector<double> seeds;
    for (const auto& r : rows) seeds.push_back(static_cast<double>(r.seed));
    t.numbers("seed", seeds, "1");
    for (const auto& c : number_columns()) {
      std::vector<double> v;
      for (const auto& r : rows) v.push_back(c.get(r));
      t.numbers(c.name, v, c.unit);
    }
    for (const auto& c : text_columns()) {
      std::vector<std::string> v;
      for (const auto& r : rows) v.push_back(c.get(r, context));
      t.texts(c.name, v);
    }
    std::string order;
    for (const auto& k : context.varied_keys) order += k + ",";
    order += "seed";
    for (const auto& c : number_columns()) order += std::string(",") + c.name;
    for (const auto& c : text_columns()) order += std::string(",") + c.name;
    t.attribute("columns", order);
    t.attribute("classifier_rule", describe_rule(context.rule));
    t.attribute("window_start_fraction", context.rule.window_start_fraction);
    t.attribute("blocks", context.rule.blocks);
    t.attribute("z", context.rule.z);
    t.attribute("growth_tolerance_fraction", context.rule.growth_tolerance_fraction);
    t.attribute("drift_fraction", context.rule.drift_fraction);
    t.attribute("dense_pile_height_m", context.rule.dense_pile_height_m);
    t.attribute("command", context.command);
    t.attribute("scene", context.scene);
    t.close();
  }
  io::commit_partial(partial, path);
}

}  // namespace granflow::study
