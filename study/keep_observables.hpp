// `--keep observables`: a run's file without its frames. Everything at the top of the file but
// /particles and /contacts (h5md/, observables/, series/, outflow_events/, parameters/) is copied
// into a new file, which replaces the old one only when it is whole (io/output_file.hpp).
#pragma once

#include <string>

namespace granflow::study {

// Throws io::OutputError when the copy cannot be written; the original is then untouched.
void drop_frames(const std::string& path);

}  // namespace granflow::study
