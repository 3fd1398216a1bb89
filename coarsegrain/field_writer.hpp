// fields.h5: grid/{x, y[, z]} coordinates (m), one group per field under fields/ with datasets
// `mean` and `stderr` (shape [nz][ny][nx] or [ny][nx]; vectors and tensors carry trailing
// component axes) and a `unit` attribute; root attributes record the kernel, width, cutoff, time
// window, frame and block counts and the source. An .xdmf file beside it lets ParaView open the
// scalar and vector fields on the rectilinear grid.
#pragma once

#include <string>

#include "coarsegrain/fields.hpp"

namespace granflow::cg {

void write_fields(const std::string& path, const CgResult& r, const std::string& source);

}  // namespace granflow::cg
