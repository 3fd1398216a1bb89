#include "io/hdf5_attributes.hpp"

#include <algorithm>

#include "io/hdf5_errors.hpp"

namespace granflow::io {

void write_scalar_attribute(hid_t obj, const char* name, hid_t type, const void* value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  Hdf5Outcome o = hdf5_outcome(a);
  if (a >= 0) o = hdf5_outcome(H5Awrite(a, type, value));
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  throw_if_failed(o, "attribute write");
}

void write_text_attribute(hid_t obj, const char* name, const std::string& text) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, std::max<std::size_t>(text.size(), 1));
  try {
    write_scalar_attribute(obj, name, type, text.c_str());
  } catch (...) {
    H5Tclose(type);
    throw;
  }
  H5Tclose(type);
}

std::optional<std::string> read_text_attribute(hid_t obj, const char* name) {
  if (H5Aexists(obj, name) <= 0) return std::nullopt;
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0) return std::nullopt;
  const hid_t type = H5Aget_type(a);
  std::optional<std::string> out;
  if (H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) <= 0) {
    // Read as stored: a memory type of another padding could drop the last character of a
    // string that fills its size.
    std::string s(H5Tget_size(type), '\0');
    if (H5Aread(a, type, s.data()) >= 0) out = s.substr(0, s.find('\0'));
  }
  H5Tclose(type);
  H5Aclose(a);
  return out;
}

}  // namespace granflow::io
