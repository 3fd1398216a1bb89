#include "io/hdf5_errors.hpp"

#include <hdf5.h>

#include <atomic>

#include "io/output_file.hpp"

namespace granflow::io {

namespace {

struct Walk {
  std::string innermost;
  std::string system;
};

herr_t collect(unsigned n, const H5E_error2_t* e, void* data) {
  auto* w = static_cast<Walk*>(data);
  const std::string desc = e->desc ? e->desc : "";
  if (n == 0) w->innermost = desc;
  // The POSIX driver reports "..., errno = 28, error message = 'No space left on device', ...".
  const std::string key = "error message = '";
  const auto at = desc.find(key);
  if (w->system.empty() && at != std::string::npos) {
    const auto end = desc.find('\'', at + key.size());
    w->system =
        desc.substr(at + key.size(), end == std::string::npos ? end : end - at - key.size());
  }
  return 0;
}

std::atomic<bool> diagnostics_on{true};  // HDF5's own default

}  // namespace

bool hdf5_diagnostics() {
  return diagnostics_on.load();
}

void set_hdf5_diagnostics(bool on) {
  diagnostics_on.store(on);
  if (on)
    H5Eset_auto2(H5E_DEFAULT, reinterpret_cast<H5E_auto2_t>(H5Eprint2), stderr);
  else
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}

std::string hdf5_error_reason() {
  Walk w;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect, &w);
  return w.system.empty() ? w.innermost : w.system;
}

Hdf5Outcome hdf5_outcome(std::int64_t status) {
  return {status, status < 0 ? hdf5_error_reason() : std::string()};
}

void throw_if_failed(const Hdf5Outcome& o, const char* what) {
  if (o.status < 0) throw OutputError(std::string("HDF5 ") + what + " failed: " + o.reason);
}

}  // namespace granflow::io
