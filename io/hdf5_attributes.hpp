// Scalar attributes on an HDF5 object (a file, group or dataset), written and read in one place:
// a number of a native type, or a fixed-length string.
#pragma once

#include <hdf5.h>

#include <optional>
#include <string>

namespace granflow::io {

// Throws io::OutputError naming HDF5's reason when the attribute cannot be made or written.
void write_scalar_attribute(hid_t obj, const char* name, hid_t type, const void* value);
void write_text_attribute(hid_t obj, const char* name, const std::string& text);

// A fixed-length string attribute as stored, up to its first null; nullopt when `obj` has no
// such attribute or it is not a fixed-length string.
std::optional<std::string> read_text_attribute(hid_t obj, const char* name);

}  // namespace granflow::io
