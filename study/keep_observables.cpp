#include "study/keep_observables.hpp"

#include <hdf5.h>

#include <string>
#include <vector>

#include "io/hdf5_errors.hpp"
#include "io/output_file.hpp"

namespace granflow::study {

namespace {

herr_t collect(hid_t, const char* name, const H5L_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->push_back(name);
  return 0;
}

}  // namespace

void drop_frames(const std::string& path) {
  const std::string partial = io::partial_path(path);
  const hid_t from = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (from < 0)
    throw io::OutputError("dropping the frames of '" + path +
                          "': cannot open it: " + io::hdf5_error_reason());
  std::vector<std::string> names;
  herr_t r = H5Literate(from, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &names);
  const hid_t to = r < 0 ? -1 : H5Fcreate(partial.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (to < 0) r = -1;
  for (const auto& n : names) {
    if (r < 0) break;
    if (n == "particles" || n == "contacts") continue;
    r = H5Ocopy(from, n.c_str(), to, n.c_str(), H5P_DEFAULT, H5P_DEFAULT);
  }
  const std::string why = r < 0 ? io::hdf5_error_reason() : "";
  if (to >= 0 && H5Fclose(to) < 0 && r >= 0) r = -1;
  H5Fclose(from);
  if (r < 0)
    throw io::OutputError("dropping the frames of '" + path + "': writing '" + partial + "'" +
                          (why.empty() ? "" : ": " + why));
  io::commit_partial(partial, path);
}

}  // namespace granflow::study
