// Kernel coarse-graining of particle frames onto a regular grid (Goldhirsch 2010; Weinhart et al.
// 2012; physics.md 5): number density, mass density, volume (area) fraction, momentum and momentum
// flux are accumulated; velocity V = j / rho, kinetic stress sigma_k = k - rho V V and granular
// temperature T = tr(sigma_k) / (D rho) [m^2/s^2] are derived.
//
// Time averaging (steady flows, the paper's maps): the additive fields are averaged over the
// frames of the window and the derived ones formed from the averages, so T includes velocity
// fluctuations in time about the time-averaged local velocity (MercuryCG's TimeAveragedCG does
// the same). Standard errors come from B blocks of consecutive frames: each block's fields are
// formed from its own averages and SE = std(block values) / sqrt(B). Frames within a block may be
// correlated; blocks much longer than the correlation time are close to independent, which is
// the assumption of this error.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "coarsegrain/frame.hpp"
#include "coarsegrain/kernels.hpp"
#include "coarsegrain/raw_fields.hpp"

namespace granflow::cg {

// Deposits one frame onto the grid (direct path: each particle onto the points within the cutoff).
void accumulate(const Frame& f, const Grid& g, const Kernel& k, RawFields& out);
// The contact stress of one frame: each contact adds f (x) b psi(r), psi the line integral of
// the kernel along the branch vector from the grain's centre (Goldhirsch 2010; Weinhart et al.
// 2012 for wall contacts, whose branch ends at the contact point), Kernel::line_integral.
void accumulate_contacts(const Frame& f, const Grid& g, const Kernel& k, RawFields& out);

struct DerivedFields {
  std::vector<double> number_density, mass_density, volume_fraction;
  std::vector<double> momentum;            // points * dim, j = sum m v phi
  std::vector<double> momentum_flux;       // points * dim * dim, k = sum m v v phi
  std::vector<double> velocity;            // points * dim
  std::vector<double> kinetic_stress;      // points * dim * dim
  std::vector<double> contact_stress;      // points * dim * dim (empty without contacts)
  std::vector<double> stress;              // kinetic + contact, compression-positive
  std::vector<double> wall_force_density;  // points * dim, N m^-D (Weinhart et al. 2012)
  std::vector<double> temperature;         // m^2/s^2
  std::vector<double> speed;               // |V|
};

// The derived fields declared once: the writer's datasets and units, and the fields that get
// standard errors, all come from this table (in this order).
struct DerivedFieldSpec {
  const char* name;  // the field's group in the output file
  const char* unit_2d;
  const char* unit_3d;
  int rank;            // 0 scalar, 1 vector (dim components), 2 tensor (dim x dim)
  bool with_contacts;  // present only when the frames carry contacts
  std::vector<double> DerivedFields::*member;
};
inline constexpr std::array<DerivedFieldSpec, 12> kDerivedFields{{
    {"number_density", "m-2", "m-3", 0, false, &DerivedFields::number_density},
    {"mass_density", "kg m-2", "kg m-3", 0, false, &DerivedFields::mass_density},
    {"volume_fraction", "1", "1", 0, false, &DerivedFields::volume_fraction},
    {"momentum", "kg m-1 s-1", "kg m-2 s-1", 1, false, &DerivedFields::momentum},
    {"momentum_flux", "kg s-2", "kg m-1 s-2", 2, false, &DerivedFields::momentum_flux},
    {"velocity", "m s-1", "m s-1", 1, false, &DerivedFields::velocity},
    {"speed", "m s-1", "m s-1", 0, false, &DerivedFields::speed},
    {"kinetic_stress", "kg s-2", "kg m-1 s-2", 2, false, &DerivedFields::kinetic_stress},
    {"granular_temperature", "m2 s-2", "m2 s-2", 0, false, &DerivedFields::temperature},
    {"contact_stress", "kg s-2", "kg m-1 s-2", 2, true, &DerivedFields::contact_stress},
    {"stress", "kg s-2", "kg m-1 s-2", 2, true, &DerivedFields::stress},
    {"wall_force_density", "N m-2", "N m-3", 1, true, &DerivedFields::wall_force_density},
}};

// Grid points with no mass get velocity and temperature NaN (undefined, not zero).
DerivedFields derive(const RawFields& r, int dim);
// The same into `out`, reusing its memory.
void derive_into(const RawFields& r, int dim, DerivedFields& out);

// How the additive fields are deposited: each particle onto the points within the cutoff
// (direct), or cloud-in-cell on a finer grid convolved by FFTW (fft, fft_accumulator.hpp); auto
// takes the faster for the window (direct_over_fft_cost). Chosen when the options are parsed.
enum class CgPath { automatic, direct, fft };
// "auto" | "direct" | "fft"; throws std::invalid_argument naming the allowed values.
CgPath parse_cg_path(const std::string& name);
const char* cg_path_name(CgPath p);

struct CgOptions {
  // Window [t_from, t_to], s; frames within 1e-4 of the frame spacing of an end are in it.
  double t_from = -1e300, t_to = 1e300;
  int blocks = 10;                                // for standard errors (fewer if fewer frames)
  std::array<bool, 3> resolve{true, true, true};  // false: averaged over that axis
  CgPath path = CgPath::automatic;
  int refine = 3;  // FFT deposition grid: this many fine cells per output cell (odd)
  // 2: the frames are read on a thread of their own, ahead of the deposit (frame_pipeline.hpp);
  // the fields are the same bits as with 1.
  int threads = 1;
};

struct CgResult {
  Grid grid;
  Kernel kernel;
  DerivedFields mean, stderr_;
  std::size_t frames = 0, blocks = 0;
  CgPath path = CgPath::direct;  // the accumulation path used (never automatic)
  double t_first = 0, t_last = 0;
};

// Streams the reader through the window; throws TrajectoryError when no frame falls in it.
// Throws io::MemoryRequestError when the grid's fields need more memory than the machine has.
CgResult coarse_grain(TrajectoryReader& r, const Grid& g, const Kernel& k, const CgOptions& o);

// An upper estimate of the memory coarse_grain needs on `g`, bytes (one block is held at a time,
// whatever the number of blocks).
double memory_bytes(const Grid& g, const CgOptions& o);

// Averages additive fields over the axes not resolved (e.g. profiles along y only): the result
// lives on a grid with one point along each averaged axis.
RawFields reduce(const RawFields& r, const Grid& g, const std::array<bool, 3>& resolve, Grid& out);

}  // namespace granflow::cg
