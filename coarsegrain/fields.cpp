#include "coarsegrain/fields.hpp"

#include "io/system_memory.hpp"

#include <memory>

#include "coarsegrain/fft_accumulator.hpp"
#include "coarsegrain/frame_pipeline.hpp"
#include "coarsegrain/planar_contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace granflow::cg {

void RawFields::resize(std::size_t points, int dim) {
  for (const auto& f : kRawFields) {
    auto& v = this->*f.member;
    if (f.source == RawSource::particle)
      v.assign(points * static_cast<std::size_t>(components(f.rank, dim)), 0.0);
    else
      v.clear();
  }
}

void RawFields::add(const RawFields& o) {
  for (const auto& f : kRawFields) {
    auto& a = this->*f.member;
    const auto& b = o.*f.member;
    if (a.empty() && !b.empty()) a.assign(b.size(), 0.0);
    for (std::size_t i = 0; i < b.size(); ++i) a[i] += b[i];
  }
}

void RawFields::scale(double s) {
  for (const auto& f : kRawFields)
    for (double& x : this->*f.member) x *= s;
}

namespace {

// Row R of kRawFields at point q: its components of a particle's values, weighted by phi. The
// row, its size and offset are constants here, so each row's loop unrolls (a loop over rows
// with the sizes looked up ran the deposit 1.8-2.5x slower, `granflow bench --case cg`).
template <int D, std::size_t R>
inline void deposit_row(double* field, const double* values, std::size_t q, double phi) {
  constexpr int n = components(kRawFields[R].rank, D);
  constexpr int offset = [] {
    int o = 0;
    for (std::size_t r = 0; r < R; ++r) o += components(kRawFields[r].rank, D);
    return o;
  }();
  for (int c = 0; c < n; ++c) field[q * n + c] += values[offset + c] * phi;
}

template <int D, std::size_t... R>
inline void deposit_particle_rows(const std::array<double*, kParticleRawFields>& field,
                                  const double* values, std::size_t q, double phi,
                                  std::index_sequence<R...>) {
  (deposit_row<D, R>(field[R], values, q, phi), ...);
}

// One frame onto the grid, for one dimension (compiled apart, so the component loops unroll).
// The Gaussian is separable, phi = norm exp(-dx^2/2w^2) exp(-dy^2/2w^2) (...) inside the cutoff:
// its factors are computed once per particle and axis (about 7 exponentials in 2D instead of
// about 28, one per point), which measured 2.3x faster on the paper's grid, and along each axis
// by a recurrence (two exponentials an axis); the other kernels are evaluated per point.
template <int D>
void accumulate_dim(const Frame& f, const Grid& g, const Kernel& k, RawFields& out) {
  const double c = k.cutoff_m, c2 = c * c;
  const double vol_factor = D == 2 ? M_PI : 4.0 / 3.0 * M_PI;  // disc area (2D: spheres' cut)
  const bool separable = k.kind == KernelKind::Gaussian;
  constexpr int C = particle_components(D);
  std::array<double*, kParticleRawFields> field{};
  for (std::size_t r = 0; r < kParticleRawFields; ++r)
    field[r] = (out.*kRawFields[r].member).data();
  // Per axis and point of the particle's span: the squared distance and the Gaussian's factor.
  std::array<std::vector<double>, 3> d2, factor;
  std::array<int, 3> lo_idx{0, 0, 0}, hi_idx{0, 0, 0};
  std::array<double, 3> step_ratio{};  // Q = exp(-2 h^2 / 2w^2) of each axis
  for (int a = 0; a < D; ++a) step_ratio[a] = std::exp(-2 * g.h(a) * g.h(a) * k.inv_2w2);
  for (std::size_t p = 0; p < f.size(); ++p) {
    const double* x = &f.x[p * D];
    const double* v = &f.v[p * D];
    bool outside = false;
    for (int a = 0; a < D; ++a) {
      // The readers refuse such values; a frame made some other way must not index with them.
      if (!std::isfinite(x[a]))
        throw TrajectoryError("grain " + std::to_string(p) + " of the frame at t = " +
                              std::to_string(f.time_s) + " s has a position that is not finite");
      const double h = g.h(a);
      lo_idx[a] = std::max(0, static_cast<int>(std::ceil((x[a] - c - g.lo[a]) / h - 0.5)));
      hi_idx[a] =
          std::min(g.n[a] - 1, static_cast<int>(std::floor((x[a] + c - g.lo[a]) / h - 0.5)));
      outside = outside || lo_idx[a] > hi_idx[a];
    }
    if (outside) continue;
    for (int a = 0; a < D; ++a) {
      const auto span = static_cast<std::size_t>(hi_idx[a] - lo_idx[a] + 1);
      d2[a].resize(span);
      factor[a].resize(span);
      for (std::size_t i = 0; i < span; ++i) {
        const double d = g.coord(a, lo_idx[a] + static_cast<int>(i)) - x[a];
        d2[a][i] = d * d;
      }
      if (separable) {
        // exp(-(d0 + i h)^2 / 2w^2) by the recurrence of a Gaussian at equal steps,
        // E_i+1 = E_i R_i, R_i+1 = R_i Q: two exponentials an axis instead of one a point
        // (within the cutoff E >= exp(-4.5), so nothing underflows; rounding grows as i eps).
        const double h = g.h(a), d0 = g.coord(a, lo_idx[a]) - x[a];
        double e = std::exp(-d0 * d0 * k.inv_2w2), r = std::exp(-(2 * d0 + h) * h * k.inv_2w2);
        for (std::size_t i = 0; i < span; ++i) {
          factor[a][i] = e;
          e *= r;
          r *= step_ratio[a];
        }
      }
    }
    double values[C];
    particle_values(D, f.mass[p], vol_factor * std::pow(f.radius[p], D), v, values);
    const int kz0 = D == 3 ? lo_idx[2] : 0, kz1 = D == 3 ? hi_idx[2] : 0;
    for (int kz = kz0; kz <= kz1; ++kz) {
      const double dz2 = D == 3 ? d2[2][static_cast<std::size_t>(kz - kz0)] : 0.0;
      const double fz = D == 3 && separable ? factor[2][static_cast<std::size_t>(kz - kz0)] : 1.0;
      for (int jy = lo_idx[1]; jy <= hi_idx[1]; ++jy) {
        const auto j = static_cast<std::size_t>(jy - lo_idx[1]);
        const double dyz2 = d2[1][j] + dz2;
        const double fyz = separable ? k.norm * factor[1][j] * fz : 0.0;
        const double* const dx2 = d2[0].data();
        const double* const fx = factor[0].data();
        const std::size_t q0 = g.index(lo_idx[0], jy, kz);
        const int nx = hi_idx[0] - lo_idx[0] + 1;
        for (int i = 0; i < nx; ++i) {
          const double r2 = dx2[i] + dyz2;
          if (r2 >= c2) continue;
          const double phi = separable ? fyz * fx[i] : k(r2);
          if (phi == 0.0) continue;
          const std::size_t q = q0 + static_cast<std::size_t>(i);
          deposit_particle_rows<D>(field, values, q, phi,
                                   std::make_index_sequence<kParticleRawFields>{});
        }
      }
    }
  }
}

}  // namespace

void accumulate(const Frame& f, const Grid& g, const Kernel& k, RawFields& out) {
  if (f.dim == 3)
    accumulate_dim<3>(f, g, k, out);
  else
    accumulate_dim<2>(f, g, k, out);
}

void accumulate_contacts(const Frame& f, const Grid& g, const Kernel& k, RawFields& out) {
  const int dim = f.dim;
  if (out.contact.empty()) out.contact.assign(g.points() * dim * dim, 0.0);
  if (out.boundary.empty()) out.boundary.assign(g.points() * dim, 0.0);
  const double c = k.cutoff_m;
  std::vector<double> scratch;
  static const detail::PlanarContactPath planar_path = detail::widest_planar_contact_path();
  for (std::size_t q = 0; q < f.contacts(); ++q) {
    const double* ctr = &f.contact_centre[q * dim];
    const double* fo = &f.contact_force[q * dim];
    const double* b = &f.contact_branch[q * dim];
    // The readers refuse such values; a frame made some other way must not index with them.
    for (int a = 0; a < dim; ++a)
      if (!std::isfinite(ctr[a]) || !std::isfinite(b[a]))
        throw TrajectoryError("contact " + std::to_string(q) +
                              " of the frame at t = " + std::to_string(f.time_s) +
                              " s has a centre or branch that is not "
                              "finite");
    // Grid points within a cutoff of the segment from the centre to centre - b.
    std::array<int, 3> lo{0, 0, 0}, hi{0, 0, 0};
    bool outside = false;
    for (int a = 0; a < dim; ++a) {
      const double x0 = std::min(ctr[a], ctr[a] - b[a]) - c,
                   x1 = std::max(ctr[a], ctr[a] - b[a]) + c;
      lo[a] = std::max(0, static_cast<int>(std::ceil((x0 - g.lo[a]) / g.h(a) - 0.5)));
      hi[a] = std::min(g.n[a] - 1, static_cast<int>(std::floor((x1 - g.lo[a]) / g.h(a) - 0.5)));
      outside = outside || lo[a] > hi[a];
    }
    if (outside) continue;
    const bool wall = !f.contact_wall.empty() && f.contact_wall[q];
    if (dim == 2 && k.kind == KernelKind::Gaussian && !wall && (b[0] != 0 || b[1] != 0) &&
        detail::planar_gaussian_contact(planar_path, g, k, ctr, fo, b, lo[0], hi[0], lo[1], hi[1],
                                        out.contact.data(), scratch))
      continue;
    const SegmentIntegral along(k, ctr, b);
    const int kz0 = dim == 3 ? lo[2] : 0, kz1 = dim == 3 ? hi[2] : 0;
    for (int kz = kz0; kz <= kz1; ++kz)
      for (int jy = lo[1]; jy <= hi[1]; ++jy)
        for (int ix = lo[0]; ix <= hi[0]; ++ix) {
          const double p[3] = {g.coord(0, ix), g.coord(1, jy), dim == 3 ? g.coord(2, kz) : 0.0};
          const double psi = along(p);
          const std::size_t gq = g.index(ix, jy, kz);
          if (!f.contact_wall.empty() && f.contact_wall[q]) {
            // The wall's force density, smeared around the contact point c = centre - b.
            double r2 = 0;
            for (int a = 0; a < dim; ++a) r2 += (p[a] - (ctr[a] - b[a])) * (p[a] - (ctr[a] - b[a]));
            const double phi = k(r2);
            for (int a = 0; a < dim; ++a) out.boundary[gq * dim + a] += fo[a] * phi;
          }
          if (psi == 0.0) continue;
          for (int a = 0; a < dim; ++a)
            for (int bb = 0; bb < dim; ++bb)
              out.contact[(gq * dim + a) * dim + bb] += fo[a] * b[bb] * psi;
        }
  }
}

DerivedFields derive(const RawFields& r, int dim) {
  DerivedFields d;
  derive_into(r, dim, d);
  return d;
}

void derive_into(const RawFields& r, int dim, DerivedFields& d) {
  const std::size_t n = r.number.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  d.number_density = r.number;
  d.mass_density = r.mass;
  d.volume_fraction = r.volume;
  d.momentum = r.momentum;
  d.momentum_flux = r.flux;
  d.velocity.assign(n * dim, nan);
  d.kinetic_stress.assign(n * dim * dim, nan);
  d.temperature.assign(n, nan);
  d.speed.assign(n, nan);
  if (!r.contact.empty()) {
    d.contact_stress = r.contact;
    d.stress.assign(n * dim * dim, nan);
    d.wall_force_density = r.boundary;
  }
  for (std::size_t q = 0; q < n; ++q) {
    const double rho = r.mass[q];
    if (!(rho > 0)) continue;
    double s2 = 0, trace = 0;
    for (int a = 0; a < dim; ++a) {
      d.velocity[q * dim + a] = r.momentum[q * dim + a] / rho;
      s2 += d.velocity[q * dim + a] * d.velocity[q * dim + a];
    }
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b) {
        // sigma_k = k - rho V V = sum m v' v' phi, exact with v' relative to the field at q.
        const double s = r.flux[(q * dim + a) * dim + b] -
                         rho * d.velocity[q * dim + a] * d.velocity[q * dim + b];
        d.kinetic_stress[(q * dim + a) * dim + b] = s;
        if (a == b) trace += s;
      }
    d.temperature[q] = trace / (dim * rho);
    d.speed[q] = std::sqrt(s2);
    if (!r.contact.empty())
      for (int c = 0; c < dim * dim; ++c)
        d.stress[q * dim * dim + c] =
            d.kinetic_stress[q * dim * dim + c] + r.contact[q * dim * dim + c];
  }
}

RawFields reduce(const RawFields& r, const Grid& g, const std::array<bool, 3>& resolve, Grid& out) {
  out = g;
  const int dim = g.dim;
  for (int a = 0; a < dim; ++a)
    if (!resolve[a]) out.n[a] = 1;
  std::size_t merged = 1;
  for (int a = 0; a < dim; ++a)
    if (!resolve[a]) merged *= static_cast<std::size_t>(g.n[a]);
  RawFields o;
  const int nz = dim == 3 ? g.n[2] : 1;
  for (const auto& f : kRawFields) {
    const auto& from = r.*f.member;
    if (from.empty()) continue;
    const auto n = static_cast<std::size_t>(components(f.rank, dim));
    auto& to = o.*f.member;
    to.assign(out.points() * n, 0.0);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < g.n[1]; ++j)
        for (int i = 0; i < g.n[0]; ++i) {
          const std::size_t q = g.index(i, j, k);
          const std::size_t t =
              out.index(resolve[0] ? i : 0, resolve[1] ? j : 0, (dim == 3 && resolve[2]) ? k : 0);
          for (std::size_t c = 0; c < n; ++c) to[t * n + c] += from[q * n + c];
        }
  }
  o.scale(1.0 / static_cast<double>(merged));
  return o;
}

namespace {

// A field's mean and sum of squared deviations over the blocks so far, updated one block at a
// time (Welford 1962), so that no block's derived fields need to be kept: keeping them cost more
// than the frames of a 1000-grain window on the paper's grid (fresh memory for every block).
struct BlockMoments {
  std::vector<double> mean, m2;
  std::size_t blocks = 0;
  void add(const std::vector<double>& x) {
    if (blocks == 0) {
      mean.assign(x.size(), 0.0);
      m2.assign(x.size(), 0.0);
    }
    ++blocks;
    const double inv = 1.0 / static_cast<double>(blocks);
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double delta = x[i] - mean[i];
      mean[i] += delta * inv;
      m2[i] += delta * (x[i] - mean[i]);
    }
  }
  // SE = std(block values) / sqrt(B); NaN with fewer than two blocks.
  void standard_error_into(std::vector<double>& se) const {
    se.assign(mean.size(), std::numeric_limits<double>::quiet_NaN());
    if (blocks < 2) return;
    const double b = static_cast<double>(blocks);
    for (std::size_t i = 0; i < se.size(); ++i) se[i] = std::sqrt(m2[i] / (b - 1) / b);
  }
};

}  // namespace

CgPath parse_cg_path(const std::string& name) {
  if (name == "auto") return CgPath::automatic;
  if (name == "direct") return CgPath::direct;
  if (name == "fft") return CgPath::fft;
  throw std::invalid_argument("accumulation path '" + name + "'; allowed: auto|direct|fft");
}

const char* cg_path_name(CgPath p) {
  switch (p) {
    case CgPath::automatic:
      return "auto";
    case CgPath::direct:
      return "direct";
    case CgPath::fft:
      return "fft";
  }
  return "?";
}

double memory_bytes(const Grid& g, const CgOptions& o) {
  const double d = g.dim, points = static_cast<double>(g.points());
  // Additive fields (number, mass, volume, momentum, flux, contact, boundary) for the block being
  // filled, the running total and a reduced copy; derived fields for the mean, one block, and
  // the standard errors' mean and sum of squares and result; the FFT path's finer deposition
  // grid, real and complex, for one field at a time.
  const double raw = 3 + d + d * d + d * d + d;
  const double derived = 3 + 2 * d + 3 * d * d;
  const double fine = o.path == CgPath::direct ? 0.0 : 3.0 * std::pow(o.refine, d);
  return 8.0 * points * (3 * raw + 5 * derived + fine);
}

CgResult coarse_grain(TrajectoryReader& reader, const Grid& g, const Kernel& k,
                      const CgOptions& o) {
  const std::vector<double> times = reader.frame_times();
  // Frame times are whole steps, up to half a step off the nominal output times (a frame due at
  // 0.2 s may be at 0.1999999 s): a frame within 1e-4 of the frame spacing of a window's end is
  // in the window.
  double spacing = 0;
  for (std::size_t i = 1; i < times.size(); ++i)
    if (times[i] > times[i - 1] && (spacing == 0 || times[i] - times[i - 1] < spacing))
      spacing = times[i] - times[i - 1];
  const double slack = 1e-4 * spacing;
  const auto in_time_window = [&](double t) {
    return t >= o.t_from - slack && t <= o.t_to + slack;
  };
  std::vector<double> in_window;
  for (double t : times)
    if (in_time_window(t)) in_window.push_back(t);
  if (in_window.empty()) {
    std::string span = times.empty() ? "the trajectory has no frames"
                                     : "frames span [" + std::to_string(times.front()) + ", " +
                                           std::to_string(times.back()) + "] s";
    throw TrajectoryError("no frame in the window [" + std::to_string(o.t_from) + ", " +
                          std::to_string(o.t_to) + "] s: " + span);
  }
  const std::size_t nf = in_window.size();
  const std::size_t nb = std::max<std::size_t>(1, std::min<std::size_t>(o.blocks, nf));
  io::require_memory(memory_bytes(g, o), "coarse-graining onto " + std::to_string(g.n[0]) + " x " +
                                             std::to_string(g.n[1]) +
                                             (g.dim == 3 ? " x " + std::to_string(g.n[2]) : "") +
                                             " points");
  // With every axis resolved the reduction is the identity (x * 1 exactly): no copy.
  bool all_resolved = true;
  for (int a = 0; a < g.dim; ++a) all_resolved = all_resolved && o.resolve[a];
  RawFields reduced_storage;
  const auto reduced = [&](const RawFields& r, Grid& out) -> const RawFields& {
    if (all_resolved) {
      out = g;
      return r;
    }
    reduced_storage = reduce(r, g, o.resolve, out);
    return reduced_storage;
  };
  // The blocks are runs of consecutive frames, so one is filled at a time: when it is full it
  // joins the total (in block order, as a sum over all blocks at the end would) and the
  // moments of the standard errors, and its memory takes the next block.
  RawFields current, total;
  current.resize(g.points(), g.dim);
  total.resize(g.points(), g.dim);
  std::size_t current_block = 0, current_frames = 0;
  std::array<BlockMoments, kDerivedFields.size()> moments;
  DerivedFields scratch;
  std::unique_ptr<FftAccumulator> fft;
  const auto fold = [&] {
    if (current_frames == 0) return;
    if (fft) {
      auto contact = std::move(current.contact);  // the contact terms are direct
      auto boundary = std::move(current.boundary);
      current = fft->fields(1.0);  // sums over the block's frames
      current.contact = std::move(contact);
      current.boundary = std::move(boundary);
      fft->clear();
    }
    total.add(current);
    current.scale(1.0 / static_cast<double>(current_frames));
    Grid tmp;
    derive_into(reduced(current, tmp), g.dim, scratch);
    for (std::size_t i = 0; i < kDerivedFields.size(); ++i)
      moments[i].add(scratch.*kDerivedFields[i].member);
    for (auto* v : {&current.number, &current.mass, &current.volume, &current.momentum,
                    &current.flux, &current.contact, &current.boundary})
      std::fill(v->begin(), v->end(), 0.0);
    current_frames = 0;
  };
  Frame f;
  std::size_t seen = 0;
  reader.rewind();
  CgResult res;
  res.kernel = k;
  FramePipeline frames(reader, o.threads);
  while (frames.next(f)) {
    if (!in_time_window(f.time_s)) continue;
    if (f.dim != g.dim)
      throw TrajectoryError("frame dimension " + std::to_string(f.dim) +
                            " differs from the grid's");
    if (seen == 0) {
      res.path = o.path;
      if (o.path == CgPath::automatic)
        res.path = direct_over_fft_cost(g, k, static_cast<double>(f.size()),
                                        static_cast<double>(nf), o.refine) > 1
                       ? CgPath::fft
                       : CgPath::direct;
      if (res.path == CgPath::fft) fft = std::make_unique<FftAccumulator>(g, k, o.refine);
    }
    const std::size_t bi = std::min(nb - 1, seen * nb / nf);
    if (bi != current_block) {
      fold();
      current_block = bi;
    }
    if (fft)
      fft->deposit(f);
    else
      accumulate(f, g, k, current);
    if (f.has_contacts) accumulate_contacts(f, g, k, current);
    ++current_frames;
    if (seen == 0) res.t_first = f.time_s;
    res.t_last = f.time_s;
    ++seen;
  }
  fold();
  if (seen != nf) throw TrajectoryError("the trajectory changed while it was read");
  total.scale(1.0 / static_cast<double>(nf));
  Grid out;
  res.mean = derive(reduced(total, out), g.dim);
  res.grid = out;
  for (std::size_t i = 0; i < kDerivedFields.size(); ++i)
    if (!kDerivedFields[i].with_contacts || !res.mean.contact_stress.empty())
      moments[i].standard_error_into(res.stderr_.*kDerivedFields[i].member);
  res.frames = nf;
  res.blocks = nb;
  return res;
}

}  // namespace granflow::cg
