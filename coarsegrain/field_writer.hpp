// fields.h5: grid/{x, y[, z]} coordinates (m), one group per field under fields/ with datasets
// `mean` and `stderr` (shape [nz][ny][nx] or [ny][nx]; vectors and tensors carry trailing
// component axes) and a `unit` attribute; root attributes record the kernel, width, cutoff, time
// window, frame and block counts and the source. A 2D result also holds xdmf/, 3D copies of its
// vectors and tensors (z components 0) for the XDMF. The .xdmf beside it shows every field and
// its standard error in both of ParaView's XDMF readers, as a 3D rectilinear mesh (one point deep
// in 2D); it names the .h5 relative to itself, so the two move together. The fields of a tube's
// trajectory also hold axial_plane/, their average over the azimuth (axial_plane.hpp).
#pragma once

#include <optional>
#include <string>

#include "coarsegrain/fields.hpp"

namespace granflow::cg {

// The XDMF file written beside a fields file: a trailing ".h5" replaced by ".xdmf".
std::string xdmf_path_for(const std::string& h5_path);

// `channel`, when the source trajectory records it, goes on the root as its attributes
// (io/channel_geometry.hpp), for the maps.
void write_fields(const std::string& path, const CgResult& r, const std::string& source,
                  const std::optional<io::ChannelGeometry>& channel = std::nullopt);

// The XDMF <Grid> element of one result (fields in `h5name`), with a <Time> at the window's
// middle when with_time.
std::string xdmf_grid(const CgResult& r, const std::string& h5name, bool with_time);
// A temporal collection over the files of a running window, for ParaView's time slider.
void write_series_xdmf(const std::string& path,
                       const std::vector<std::pair<std::string, CgResult>>& windows);

}  // namespace granflow::cg
