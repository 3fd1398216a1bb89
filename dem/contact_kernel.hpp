// The contact forces of one pair of laws: a pair or a wall contact on its own (for reports and
// the contact stress) and a force block's pairs and walls into its slice of the buffer (the
// hot loop, force_blocks.hpp). It reads the state through ContactInputs and writes only the
// slice, the block's contact count and, for a law with history, the springs.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "dem/contact_history.hpp"
#include "dem/contact_laws.hpp"
#include "dem/force_blocks.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particles.hpp"
#include "dem/walls.hpp"
#include "io/cpu_features.hpp"

// The 2D pair forces have a form compiled for AVX-512 beside the build's (x86-64-v3), chosen
// when the kernel is made (io/cpu_features.hpp).
#if defined(__AVX2__) && defined(__FMA__) && defined(__GNUC__)
#define GRANFLOW_KERNEL_AVX512 1
#endif

namespace granflow {

#ifdef GRANFLOW_KERNEL_AVX512
inline constexpr bool kPairForcesHaveAvx512Form = true;
#else
inline constexpr bool kPairForcesHaveAvx512Form = false;
#endif

// What a force evaluation reads: positions and radii, the velocities the velocity-dependent
// forces see (v~ = v_n + lambda dt a_n, simulation.hpp; spins only for laws with tangential
// force), the lists and the walls. Raw pointers held by value: a store into a force slice cannot
// alias them, so the hot loop keeps them in registers (through references to the containers a
// 3D block ran 25% slower, reloading them after every pair).
template <int D, class WallT = Wall<D>>
struct ContactInputs {
  ContactInputs(const Particles<D>& p, const Vec<D>* vp_, const Spin<D>* wp_,
                const NeighbourList<D>& nl, const std::vector<WallT>& walls_)
      : x(p.x.data()),
        radius(p.radius.data()),
        vp(vp_),
        wp(wp_),
        first(nl.first.data()),
        second(nl.second.data()),
        wall_begin(nl.wall_begin.data()),
        wall_entry(nl.wall_entry.data()),
        walls(walls_.data()),
        common_radius(nl.common_radius()) {}
  const Vec<D>* x;
  const double* radius;
  const Vec<D>* vp;
  const Spin<D>* wp;
  const std::uint32_t* first;  // pair q joins first[q] < second[q], the list in rows
  const std::uint32_t* second;
  const std::uint32_t* wall_begin;  // particle i's wall entries: [wall_begin[i], wall_begin[i+1])
  const std::uint32_t* wall_entry;
  const WallT* walls;
  // Every particle's radius where all are equal, else 0 (NeighbourList::common_radius: radii
  // are fixed between list builds, whose cutoffs depend on them). The paper laws' chunks then
  // load no radii (and in 2D store none).
  double common_radius;
};

template <int D, class Normal, class Tangential, class WallT = Wall<D>>
class ContactKernel {
 public:
  using Inputs = ContactInputs<D, WallT>;
  using History = ContactHistory<D, Tangential::has_history>;

  // Per particle and block: the force (and torque, only with tangential force) summed so far.
  // A 2D entry (force, torque, a padding double) is aligned as one 32-byte vector, which the
  // paper law's sums update in one load and one store (scatter_chunk); a 3D one (48 bytes) to
  // 16, as a 32-byte vector (force, torque x) and a 16-byte one (torque y, z).
  struct alignas(D == 2 ? 32 : 16) ForceAndTorque {
    Vec<D> force = Vec<D>::Zero();
    Spin<D> torque = zero_spin<D>();
  };
  struct ForceOnly {
    Vec<D> force = Vec<D>::Zero();
  };
  using Accumulator = std::conditional_t<Tangential::has_force, ForceAndTorque, ForceOnly>;
  // Where an entry's torque starts, in doubles, for loops over the buffer as plain doubles
  // (Eigen's 2-vector is 16-byte aligned: a 2D entry is force, torque and a padding double).
  static_assert(std::is_standard_layout_v<ForceAndTorque>);
  static constexpr std::size_t kTorqueAt = offsetof(ForceAndTorque, torque) / sizeof(double);

  ContactKernel(Normal normal, Tangential tangential, double dt_s)
      : normal_(normal), tangential_(tangential), dt_s_(dt_s) {}

  const Normal& normal() const { return normal_; }
  const Tangential& tangential() const { return tangential_; }
  // The vectors of the paper laws' pair forces in chunks: "AVX-512" or the build's.
  const char* pair_vectors() const {
#ifdef GRANFLOW_KERNEL_AVX512
    if ((kPlanarViscous || kSpatialViscous) && avx512_) return "AVX-512";
    return "AVX2";
#else
    return "the build's";
#endif
  }

  // Force on i from the pair (i, j) and n x F_t (the torque of both bodies is -R n x F_t,
  // physics.md 1.1). `hist` is the pair's spring for laws with history (else unused); kAdvance
  // false evaluates the spring as it stands (for reports between steps) without stretching it.
  struct PairForce {
    bool touching = false;
    Vec<D> force = Vec<D>::Zero();
    Spin<D> spin = zero_spin<D>();
  };
  template <bool kAdvance = true>
  PairForce pair(const Inputs& in, std::uint32_t i, std::uint32_t j, Vec<D>* hist) const {
    PairForce out;
    const Vec<D> d = in.x[i] - in.x[j];
    const double sum = in.radius[i] + in.radius[j];
    const double r2 = d.squaredNorm();
    if (r2 >= sum * sum) return out;
    out.touching = true;
    if constexpr (kPlanarViscous) {
      (void)hist;
      const Vec<D> dv = in.vp[i] - in.vp[j];
      const PlanarForce c =
          planar_viscous_force(d.x(), d.y(), dv.x(), dv.y(), r2, in.radius[i], in.radius[j],
                               in.radius[i] * in.wp[i], in.radius[j] * in.wp[j]);
      out.force = Vec<D>(c.fx, c.fy);
      out.spin = c.ft;  // n x (ft t) = ft
      return out;
    }
    const double r = std::sqrt(r2);
    const Vec<D> nrm = d * (1.0 / r);
    const Vec<D> vrel = in.vp[i] - in.vp[j];
    const double fn = normal_.force(sum - r, -nrm.dot(vrel));
    out.force = fn * nrm;
    if constexpr (Tangential::has_force) {
      const Spin<D> arm = in.radius[i] * in.wp[i] + in.radius[j] * in.wp[j];
      const Vec<D> vc = vrel - cross(arm, nrm);
      const Vec<D> ft = tangential_force<kAdvance>(vc, nrm, fn, hist);
      out.force += ft;
      out.spin = cross(nrm, ft);
    } else {
      (void)hist;
    }
    return out;
  }

  // Force and torque on particle i from its wall entry e. Does not modify state: the caller
  // stores the updated spring.
  struct WallContact {
    Vec<D> force = Vec<D>::Zero();
    Spin<D> torque = zero_spin<D>();
    Vec<D> spring = Vec<D>::Zero();  // updated history (laws with history only)
  };
  template <bool kAdvance = true>
  WallContact wall(const Inputs& in, const History& history, std::size_t i, std::uint32_t e) const {
    WallContact out;
    const WallT& wall = in.walls[in.wall_entry[e]];
    const Vec<D> d = in.x[i] - wall.closest_point(in.x[i]);
    const double r2 = d.squaredNorm();
    const double ri = in.radius[i];
    if (r2 >= ri * ri) return out;
    const Vec<D>& vi = in.vp[i];
    if constexpr (kSpatialViscous) {
      // The pair kernel with a body of radius and speed zero, as in 2D: fewer instructions than
      // the vector path below (a division per component, the cap's own norm): 20.0 -> 15.6 ns
      // per wall contact, the 2D kernel's 9.4 (bench/README.md, "... the wall kernel apart").
      (void)history;
      const Spin<D> arm = ri * in.wp[i];
      const SpatialForce c = spatial_pair_force(d.x(), d.y(), d.z(), r2, vi.x(), vi.y(), vi.z(),
                                                arm.x(), arm.y(), arm.z(), ri);
      out.force = Vec<D>(c.fx, c.fy, c.fz);
      out.torque = -ri * Spin<D>(c.n0, c.n1, c.n2);
      return out;
    }
    if constexpr (kPlanarViscous) {
      // The pair kernel with a body of radius and speed zero (effective_pair's wall).
      (void)history;
      const PlanarForce c =
          planar_viscous_force(d.x(), d.y(), vi.x(), vi.y(), r2, ri, 0.0, ri * in.wp[i], 0.0);
      out.force = Vec<D>(c.fx, c.fy);
      out.torque = -ri * c.ft;
      return out;
    }
    const double r = std::sqrt(r2);
    const Vec<D> n = d / r;
    const double fn = normal_.force(ri - r, -n.dot(vi));
    out.force = fn * n;
    if constexpr (Tangential::has_force) {
      const Spin<D> arm = ri * in.wp[i];
      const Vec<D> vc = vi - cross(arm, n);
      if constexpr (Tangential::has_history) out.spring = history.wall(e);
      const Vec<D> ft = tangential_force<kAdvance>(vc, n, fn, &out.spring);
      out.force += ft;
      out.torque = -ri * cross(n, ft);
    } else {
      (void)history;
    }
    return out;
  }

  // Block b's pairs and its rows' walls into its slice of `buffer` (zero on entry: the
  // per-particle pass that read it last cleared it), counting its contacts for the next split.
  void block(const Inputs in, ForceBlocks& blocks, Accumulator* buffer, History& history,
             std::uint32_t b) const {
    if constexpr (kSpatialViscous) {
      // A block whose rows touch walls often (a pile in the tube) takes them into its chunks;
      // one where they are rare (the fcc lattice, inflow) row by row, as its chunks' rows then
      // pay the walls' bookkeeping for nothing (bench/README.md, "... wall contacts in the
      // chunks").
      spatial_block(in, blocks, buffer, b);
      return;
    }
    if constexpr (kPlanarViscous) {
      planar_block(in, blocks, buffer, b);
      return;
    }
    std::uint32_t touching = 0;
    Accumulator* const slice = buffer + blocks.offset(b);
    const std::uint32_t lo = blocks.first_particle(b);
    const std::uint32_t k1 = blocks.working_begin(b + 1);
    for (std::uint32_t k = blocks.working_begin(b); k < k1; ++k) {
      const std::uint32_t i = blocks.working_row(k);
      Accumulator own{};
      const double ri = in.radius[i];
      for (std::uint32_t q = blocks.row_begin(i); q < blocks.row_begin(i + 1); ++q) {
        const std::uint32_t j = in.second[q];
        Vec<D>* hist = nullptr;
        if constexpr (Tangential::has_history) hist = &history.pair(q);
        const PairForce c = pair(in, i, j, hist);
        if (!c.touching) {
          if constexpr (Tangential::has_history) history.pair(q).setZero();
          continue;
        }
        ++touching;
        own.force += c.force;
        Accumulator& other = slice[j - lo];
        other.force -= c.force;
        if constexpr (Tangential::has_force) {
          own.torque -= ri * c.spin;
          other.torque -= in.radius[j] * c.spin;
        }
      }
      finish_row(in, history, i, own, slice[i - lo]);
    }
    blocks.set_touching(b, touching);
  }

 private:
  // The paper's law in 2D (the default scene's) has a kernel of its own (planar_block): the pair
  // force is a chain of two roots and a division, too long for the processor to overlap many
  // pairs, and this form shortens it. Eigen's two-vectors spent shuffles on every dot product, and
  // their stores, which may alias anything, made every array pointer reload after each pair.
  static constexpr bool kPlanarViscous =
      D == 2 && std::is_same_v<Tangential, ViscousCoulombTangential>;
  struct PlanarForce {
    double fx, fy;  // on i, N
    double ft;      // tangential component along t = (-n_y, n_x); n x F_t = ft
  };
  // Pair force on i at separation (dx, dy) = x_i - x_j with r2 = |d|^2 < (r_i + r_j)^2,
  // relative velocity (dvx, dvy) = v_i - v_j and rim speeds s_i = r_i w_i, s_j = r_j w_j.
  PlanarForce planar_viscous_force(double dx, double dy, double dvx, double dvy, double r2,
                                   double ri, double rj, double si, double sj) const {
    return planar_pair_force<false>(dx, dy, dvx, dvy, r2, ri + rj, si + sj);
  }
  // The same with R_i + R_j = sum and s = s_i + s_j; kBranchless: the cap as a clamp, for a
  // loop that vectorises (the same values).
  template <bool kBranchless>
  PlanarForce planar_pair_force(double dx, double dy, double dvx, double dvy, double r2, double sum,
                                double s) const {
    // |d| times the normal and tangential relative speeds, while the root is computed.
    const double dv_n = dx * dvx + dy * dvy, dv_t = dx * dvy - dy * dvx;
    // 1/r as r / r^2: the root and the division run side by side, not one after the other.
    const double r = std::sqrt(r2);
    const double inv_r = r * (1.0 / r2);
    const double nx = dx * inv_r, ny = dy * inv_r;
    const double fn = normal_.force(sum - r, -dv_n * inv_r);
    // In 2D v_t is a scalar: the law's planar form.
    const double v_t = dv_t * inv_r - s;
    const double ft = kBranchless ? tangential_.planar_force_branchless(v_t, fn)
                                  : tangential_.planar_force(v_t, fn);
    return {fn * nx - ft * ny, fn * ny + ft * nx, ft};
  }

  // Row i's walls into `own`, then `own` into its slot of the block's slice.
  void finish_row(const Inputs& in, History& history, std::uint32_t i, Accumulator& own,
                  Accumulator& mine) const {
    add_walls(in, history, i, own);
    mine.force += own.force;
    if constexpr (Tangential::has_force) mine.torque += own.torque;
  }
  // Row i's wall contacts (wall()) into `into`, one by one.
  void add_walls(const Inputs& in, History& history, std::uint32_t i, Accumulator& into) const {
    for (auto e = in.wall_begin[i]; e < in.wall_begin[i + 1]; ++e) {
      const WallContact c = wall(in, history, i, e);
      into.force += c.force;
      if constexpr (Tangential::has_force) into.torque += c.torque;
      if constexpr (Tangential::has_history) history.wall(e) = c.spring;
    }
  }

  // The paper's laws in 3D (the tube's, experiment3d.ini) in the same form as in 2D: scalars
  // (Eigen's 3-vectors kept the rows' pointers reloading after each pair), the tangential
  // velocity from 1/r^2, which is computed beside the root, and the friction's cap compared as
  // squares (ViscousCoulombTangential::factor_from_squared).
  static constexpr bool kSpatialViscous =
      D == 3 && std::is_same_v<Tangential, ViscousCoulombTangential>;
  // A 3D block with many wall entries takes its rows' wall contacts in chunks too
  // (gather_walls): a quarter of a poured pile's beads touch the tube, and a wall contact alone
  // took 32 ns (bench/README.md, "... wall contacts in the chunks"): one entry in 8 rows or
  // more. In 2D a wall contact is a third of that and rarer: one by one.
  static constexpr std::uint32_t kWallRowsPerEntry = 8;

  // A row is too short (2.7 listed pairs per grain in the 2D pile, 5.4 in the tube) to overlap
  // the chains of its pairs' roots and divisions, so the paper's laws take a block in chunks:
  // their touching pairs are gathered, their forces computed in one loop without branches
  // that the compiler vectorises (4 pairs per instruction with AVX2, 8 with AVX-512), and
  // summed in the order of the list.
  static constexpr std::uint32_t kChunkPairs = 256;  // a chunk's arrays in a core's L1 (35 kB)

  // A chunk's touching pairs, structure of arrays: what the force loop reads (d = x_i - x_j,
  // u = v_i - v_j, the rims' arm r_i w_i + r_j w_j, R_i + R_j) and what it leaves (the force on
  // i, n x F_t).
  struct alignas(64) SpatialChunk {
    double d0[kChunkPairs], d1[kChunkPairs], d2[kChunkPairs], r2[kChunkPairs];
    double u0[kChunkPairs], u1[kChunkPairs], u2[kChunkPairs];
    double a0[kChunkPairs], a1[kChunkPairs], a2[kChunkPairs], sum[kChunkPairs];
    double fx[kChunkPairs], fy[kChunkPairs], fz[kChunkPairs];
    double n0[kChunkPairs], n1[kChunkPairs], n2[kChunkPairs];
    std::uint64_t ij[kChunkPairs];  // as in PlanarChunk; a wall contact's grain in both halves
  };
  // The same in 2D: d, u, the rims' speeds s = r_i w_i + r_j w_j and both radii in; the force
  // on i and the torques on i and j out (t_i = -R_i ft, t_j = R_j ft with ft the force along
  // the tangent; the torque on j is -t_j), in the order scatter_chunk adds them to the slots;
  // the pair's grains i and j in one word (i in the low half), one store in the gather: the 2D
  // kernel is bound by its stores (bench/README.md, "The 2D kernel's stores").
  struct alignas(64) PlanarChunk {
    double dx[kChunkPairs], dy[kChunkPairs], r2[kChunkPairs], ux[kChunkPairs], uy[kChunkPairs];
    double s[kChunkPairs], ri[kChunkPairs], rj[kChunkPairs];
    double fx[kChunkPairs], fy[kChunkPairs], ti[kChunkPairs], tj[kChunkPairs];
    std::uint64_t ij[kChunkPairs];
  };
  static std::uint64_t pair_word(std::uint32_t i, std::uint32_t j) {
    return std::uint64_t{i} | std::uint64_t{j} << 32;
  }
  static std::uint32_t first_of(std::uint64_t ij) {
    return static_cast<std::uint32_t>(ij);
  }
  static std::uint32_t second_of(std::uint64_t ij) {
    return static_cast<std::uint32_t>(ij >> 32);
  }

  // The 2D paper law's blocks, dilute or dense: the block's listed pairs in chunks cut anywhere
  // in the list (rows of 2.7 listed pairs are too short to carry loops of their own: a row's
  // bookkeeping in the gather and the sums took as many instructions as its pairs), the
  // touching ones gathered, their forces in one vectorised loop, and each force then added to
  // both grains' slots in the list's order; then the walls of the block's rows. A slot so
  // sums, in this order: its pairs as the second grain (rows before its own), its own row's
  // pairs summed apart (a row that two chunks share gives two partial sums), then its walls one
  // by one. The blocks and the chunks' bounds depend on the list alone, so any thread count
  // gives the same sums (bench/README.md, "The 2D pairs in flat chunks").
  [[gnu::noinline]] void planar_block(const Inputs& in, ForceBlocks& blocks, Accumulator* buffer,
                                      std::uint32_t b) const {
    Accumulator* const slice = buffer + blocks.offset(b);
    const std::uint32_t lo = blocks.first_particle(b);
    blocks.set_touching(b, in.common_radius > 0
                               ? flat_pairs<PlanarChunk, true>(in, blocks, b, slice, lo)
                               : flat_pairs<PlanarChunk, false>(in, blocks, b, slice, lo));
    walls_one_by_one(in, blocks, b, slice, lo);
  }

  // Block b's listed pairs in flat chunks into the slice (first particle lo); returns how many
  // touch. kEqualRadii: every grain's radius is in.common_radius.
  template <class Chunk, bool kEqualRadii = false>
  std::uint32_t flat_pairs(const Inputs& in, const ForceBlocks& blocks, std::uint32_t b,
                           Accumulator* slice, std::uint32_t lo) const {
    Chunk chunk;
    std::uint32_t touching = 0;
    const std::uint32_t q_end = blocks.row_begin(blocks.rows_end(b));
    for (std::uint32_t q = blocks.row_begin(blocks.rows_begin(b)); q < q_end; q += kChunkPairs) {
      const std::uint32_t n =
          gather_pairs<kEqualRadii>(in, q, std::min(q_end, q + kChunkPairs), chunk);
      vector_forces<kEqualRadii>(chunk, n, in.common_radius);
      scatter_chunk<kEqualRadii>(in, chunk, n, slice, lo);
      touching += n;
    }
    return touching;
  }

  // Block b's rows' wall contacts (wall()) into their slots, one by one.
  void walls_one_by_one(const Inputs& in, const ForceBlocks& blocks, std::uint32_t b,
                        Accumulator* slice, std::uint32_t lo) const {
    const std::uint32_t k1 = blocks.walled_begin(b + 1);
    for (std::uint32_t k = blocks.walled_begin(b); k < k1; ++k) {
      const std::uint32_t i = blocks.walled_row(k);
      wall_row_one_by_one(in, i, slice[i - lo]);
    }
  }
  // The paper's laws keep no springs.
  void wall_row_one_by_one(const Inputs& in, std::uint32_t i, Accumulator& mine) const {
    static_assert(!Tangential::has_history);
    History none;
    add_walls(in, none, i, mine);
  }

  // Listed pairs q0 to q1 (q1 - q0 <= kChunkPairs), the touching ones into the chunk; returns
  // their count. With kEqualRadii the radii are in.common_radius, neither loaded nor stored (two
  // loads a listed pair and two stores a touching one fewer, the same values).
  template <bool kEqualRadii>
  std::uint32_t gather_pairs(const Inputs& in, std::uint32_t q0, std::uint32_t q1,
                             PlanarChunk& c) const {
    const Vec<D>* __restrict const x = in.x;
    const Vec<D>* __restrict const v = in.vp;
    const double* __restrict const w = in.wp;
    const double* __restrict const radius = in.radius;
    const std::uint32_t* __restrict const first = in.first;
    const std::uint32_t* __restrict const second = in.second;
    std::uint32_t n = 0;
    for (std::uint32_t q = q0; q < q1; ++q) {
      const std::uint32_t i = first[q], j = second[q];
      // A grain's two coordinates in one load and one subtraction.
      const Vec<D> d = x[i] - x[j];
      const double dx = d[0], dy = d[1];
      const double ri = kEqualRadii ? in.common_radius : radius[i],
                   rj = kEqualRadii ? in.common_radius : radius[j];
      const double sum = ri + rj;
      const double r2 = dx * dx + dy * dy;
      if (r2 >= sum * sum) continue;
      const Vec<D> u = v[i] - v[j];
      c.dx[n] = dx;
      c.dy[n] = dy;
      c.r2[n] = r2;
      if constexpr (!kEqualRadii) {
        c.ri[n] = ri;
        c.rj[n] = rj;
      }
      c.ux[n] = u[0];
      c.uy[n] = u[1];
      c.s[n] = ri * w[i] + rj * w[j];
      c.ij[n] = pair_word(i, j);
      ++n;
    }
    return n;
  }

  // A 2D slot as one vector (force, torque, padding), and a chunk pair's (fx, fy, t_i, t_j).
  // may_alias: the slots are Accumulators, written here through another type.
  typedef double Slot __attribute__((vector_size(32), aligned(32), may_alias));
  typedef std::int64_t SlotLanes __attribute__((vector_size(32)));

  // The chunk's n forces into both grains' slots of the block's slice (first particle lo). A
  // slot is updated as one vector: a load and a store, where force and torque apart took two of
  // each. Four pairs' (fx, fy, t_i, t_j) come from the chunk as four vectors by eight shuffles,
  // where building each pair's two vectors from its parts took about 13 instructions
  // (bench/README.md, "The 2D kernel's stores", "... four pairs' sums at a time").
  template <bool /*kEqualRadii: the chunk holds the torques*/>
  void scatter_chunk(const Inputs& /*in: likewise*/, const PlanarChunk& c, std::uint32_t n,
                     Accumulator* __restrict slice, std::uint32_t lo) const {
    static_assert(sizeof(Accumulator) == sizeof(Slot) && alignof(Accumulator) == alignof(Slot) &&
                  kTorqueAt == 2);
    const Slot zero = {0, 0, 0, 0};
    // The row's own sum carries t_j in its last lane, dropped when it is added to the slot.
    constexpr SlotLanes kOwn = {0, 1, 2, 4}, kOther = {0, 1, 3, 4};
    std::uint32_t row = n > 0 ? first_of(c.ij[0]) : 0;
    Slot own = zero;
    const auto flush_row = [&] {
      *reinterpret_cast<Slot*>(slice + (row - lo)) += __builtin_shuffle(own, zero, kOwn);
    };
    // Pair p's (fx, fy, t_i, t_j) into the slots.
    const auto add = [&](std::uint32_t p, const Slot& f) {
      const std::uint32_t i = first_of(c.ij[p]), j = second_of(c.ij[p]);
      if (i != row) {
        flush_row();
        own = zero;
        row = i;
      }
      own += f;
      *reinterpret_cast<Slot*>(slice + (j - lo)) -= __builtin_shuffle(f, zero, kOther);
    };
    const auto load = [](const double* a) { return *reinterpret_cast<const Slot*>(a); };
    std::uint32_t p = 0;
    for (; p + 4 <= n; p += 4) {
      const Slot fx = load(c.fx + p), fy = load(c.fy + p), ti = load(c.ti + p), tj = load(c.tj + p);
      constexpr SlotLanes kEven = {0, 4, 2, 6}, kOdd = {1, 5, 3, 7}, kLow = {0, 1, 4, 5},
                          kHigh = {2, 3, 6, 7};
      const Slot f02 = __builtin_shuffle(fx, fy, kEven), f13 = __builtin_shuffle(fx, fy, kOdd);
      const Slot t02 = __builtin_shuffle(ti, tj, kEven), t13 = __builtin_shuffle(ti, tj, kOdd);
      add(p, __builtin_shuffle(f02, t02, kLow));
      add(p + 1, __builtin_shuffle(f13, t13, kLow));
      add(p + 2, __builtin_shuffle(f02, t02, kHigh));
      add(p + 3, __builtin_shuffle(f13, t13, kHigh));
    }
    for (; p < n; ++p) add(p, Slot{c.fx[p], c.fy[p], c.ti[p], c.tj[p]});
    if (n > 0) flush_row();
  }

  // The 3D paper laws' blocks in the 2D form (planar_block): the listed pairs in flat chunks,
  // each force into both grains' slots, the first grain's through a register; then the walls of
  // the block's rows into their slots one by one, in chunks of their own where the block has
  // many (a pile in the tube, kWallRowsPerEntry), else one by one through wall(), which gives
  // the same values. A slot sums as in 2D: pairs as the second grain, its own row's pairs (a
  // sum per chunk), its walls one by one.
  [[gnu::noinline]] void spatial_block(const Inputs& in, ForceBlocks& blocks, Accumulator* buffer,
                                       std::uint32_t b) const {
    Accumulator* const slice = buffer + blocks.offset(b);
    const std::uint32_t lo = blocks.first_particle(b);
    blocks.set_touching(b, in.common_radius > 0
                               ? flat_pairs<SpatialChunk, true>(in, blocks, b, slice, lo)
                               : flat_pairs<SpatialChunk, false>(in, blocks, b, slice, lo));
    const std::uint32_t r0 = blocks.rows_begin(b), r1 = blocks.rows_end(b);
    if (kWallRowsPerEntry * (in.wall_begin[r1] - in.wall_begin[r0]) < r1 - r0) {
      walls_one_by_one(in, blocks, b, slice, lo);
      return;
    }
    SpatialChunk chunk;
    const std::uint32_t k1 = blocks.walled_begin(b + 1);
    for (std::uint32_t k = blocks.walled_begin(b); k < k1;) {
      std::uint32_t m = 0;
      for (; k < k1; ++k) {
        const std::uint32_t i = blocks.walled_row(k),
                            entries = in.wall_begin[i + 1] - in.wall_begin[i];
        if (entries > kChunkPairs) {
          wall_row_one_by_one(in, i, slice[i - lo]);  // more walls than a chunk holds
          continue;
        }
        if (m + entries > kChunkPairs) break;
        m = gather_walls(in, i, chunk, m);
      }
      vector_forces<false>(chunk, m, 0.0);
      for (std::uint32_t p = 0; p < m; ++p) {
        const std::uint32_t i = first_of(chunk.ij[p]);
        add(slice[i - lo], share(chunk, p, -in.radius[i]));
      }
    }
  }

  // Listed pairs q0 to q1 (q1 - q0 <= kChunkPairs), the touching ones into the 3D chunk;
  // returns their count. With kEqualRadii the radii are in.common_radius, not loaded (the chunk
  // still holds R_i + R_j, which its wall contacts' R_i shares: the force loop stays one).
  template <bool kEqualRadii>
  std::uint32_t gather_pairs(const Inputs& in, std::uint32_t q0, std::uint32_t q1,
                             SpatialChunk& c) const {
    const double* __restrict const x = in.x->data();
    const double* __restrict const v = in.vp->data();
    const double* __restrict const w = in.wp->data();
    const double* __restrict const radius = in.radius;
    const std::uint32_t* __restrict const first = in.first;
    const std::uint32_t* __restrict const second = in.second;
    std::uint32_t n = 0;
    for (std::uint32_t q = q0; q < q1; ++q) {
      const std::uint32_t i = first[q], j = second[q];
      const double d0 = x[3 * i] - x[3 * j], d1 = x[3 * i + 1] - x[3 * j + 1],
                   d2 = x[3 * i + 2] - x[3 * j + 2];
      const double ri = kEqualRadii ? in.common_radius : radius[i],
                   rj = kEqualRadii ? in.common_radius : radius[j];
      const double sum = ri + rj;
      const double r2 = d0 * d0 + d1 * d1 + d2 * d2;
      if (r2 >= sum * sum) continue;
      c.d0[n] = d0;
      c.d1[n] = d1;
      c.d2[n] = d2;
      c.r2[n] = r2;
      c.sum[n] = sum;
      c.u0[n] = v[3 * i] - v[3 * j];
      c.u1[n] = v[3 * i + 1] - v[3 * j + 1];
      c.u2[n] = v[3 * i + 2] - v[3 * j + 2];
      c.a0[n] = ri * w[3 * i] + rj * w[3 * j];
      c.a1[n] = ri * w[3 * i + 1] + rj * w[3 * j + 1];
      c.a2[n] = ri * w[3 * i + 2] + rj * w[3 * j + 2];
      c.ij[n] = pair_word(i, j);
      ++n;
    }
    return n;
  }

  // A 3D slot as the two vectors the paper laws' sums update it in: (force, torque x) and
  // (torque y, z). may_alias: the slots are Accumulators, written here through other types.
  typedef double SpatialHead __attribute__((vector_size(32), aligned(16), may_alias));
  typedef double SpatialTail __attribute__((vector_size(16), aligned(16), may_alias));
  static SpatialHead& head_of(Accumulator& a) {
    return *reinterpret_cast<SpatialHead*>(&a);
  }
  static SpatialTail& tail_of(Accumulator& a) {
    return *reinterpret_cast<SpatialTail*>(reinterpret_cast<double*>(&a) + 4);
  }
  // A 3D chunk entry's share of a slot: its force and r n x F_t (r = -R_i for the first grain,
  // R_j for the second, whose share is subtracted), as the slot's two vectors.
  struct SpatialShare {
    SpatialHead head;
    SpatialTail tail;
  };
  static SpatialShare share(const SpatialChunk& c, std::uint32_t p, double r) {
    return {SpatialHead{c.fx[p], c.fy[p], c.fz[p], r * c.n0[p]},
            SpatialTail{r * c.n1[p], r * c.n2[p]}};
  }
  static void add(SpatialShare& sum, const SpatialShare& s) {
    sum.head += s.head;
    sum.tail += s.tail;
  }
  static void add(Accumulator& a, const SpatialShare& s) {
    head_of(a) += s.head;
    tail_of(a) += s.tail;
  }
  static void subtract(Accumulator& a, const SpatialShare& s) {
    head_of(a) -= s.head;
    tail_of(a) -= s.tail;
  }

  // The 3D chunk's n forces into both grains' slots of the block's slice (first particle lo),
  // each slot as two vectors (head_of, tail_of), as the walls in chunks update them: a slot
  // stored in one shape and loaded in another stalls the load until the stores retire. With
  // kEqualRadii the torques' radii are in.common_radius.
  template <bool kEqualRadii>
  void scatter_chunk(const Inputs& in, const SpatialChunk& c, std::uint32_t n,
                     Accumulator* __restrict slice, std::uint32_t lo) const {
    static_assert(sizeof(Accumulator) == sizeof(SpatialHead) + sizeof(SpatialTail) &&
                  alignof(Accumulator) == alignof(SpatialHead) && kTorqueAt == 3);
    const double* __restrict const radius = in.radius;
    if (n == 0) return;
    const SpatialShare zero = {SpatialHead{0, 0, 0, 0}, SpatialTail{0, 0}};
    std::uint32_t row = first_of(c.ij[0]);
    const auto radius_of = [&](std::uint32_t k) {
      return kEqualRadii ? in.common_radius : radius[k];
    };
    double r_row = radius_of(row);
    SpatialShare own = zero;
    for (std::uint32_t p = 0; p < n; ++p) {
      const std::uint32_t i = first_of(c.ij[p]), j = second_of(c.ij[p]);
      if (i != row) {
        add(slice[row - lo], own);
        own = zero;
        row = i;
        r_row = radius_of(row);
      }
      add(own, share(c, p, -r_row));
      subtract(slice[j - lo], share(c, p, radius_of(j)));
    }
    add(slice[row - lo], own);
  }

  // Row i's touching wall contacts appended to the 3D chunk from entry m, as wall() finds them;
  // returns the new count.
  std::uint32_t gather_walls(const Inputs& in, std::uint32_t i, SpatialChunk& c,
                             std::uint32_t m) const {
    const double ri = in.radius[i];
    const Vec<D>& xi = in.x[i];
    for (auto e = in.wall_begin[i]; e < in.wall_begin[i + 1]; ++e) {
      const Vec<D> d = xi - in.walls[in.wall_entry[e]].closest_point(xi);
      const double r2 = d.squaredNorm();
      if (r2 >= ri * ri) continue;
      const Vec<D>& vi = in.vp[i];
      const Spin<D> arm = ri * in.wp[i];
      c.d0[m] = d.x();
      c.d1[m] = d.y();
      c.d2[m] = d.z();
      c.r2[m] = r2;
      c.sum[m] = ri;
      c.u0[m] = vi.x();
      c.u1[m] = vi.y();
      c.u2[m] = vi.z();
      c.a0[m] = arm.x();
      c.a1[m] = arm.y();
      c.a2[m] = arm.z();
      c.ij[m] = pair_word(i, i);
      ++m;
    }
    return m;
  }
  // The chunk's n pair forces: the vector law of physics.md 1.1 in the form of
  // spatial_pair_force, with no branch (the cap a select), so that the loop vectorises.
  template <bool kEqualRadii>
  [[gnu::always_inline]] void chunk_forces(SpatialChunk& c, std::uint32_t n, double) const {
    for (std::uint32_t p = 0; p < n; ++p) {
      const SpatialForce f =
          spatial_pair_force(c.d0[p], c.d1[p], c.d2[p], c.r2[p], c.u0[p], c.u1[p], c.u2[p], c.a0[p],
                             c.a1[p], c.a2[p], c.sum[p]);
      c.fx[p] = f.fx;
      c.fy[p] = f.fy;
      c.fz[p] = f.fz;
      c.n0[p] = f.n0;
      c.n1[p] = f.n1;
      c.n2[p] = f.n2;
    }
  }

  struct SpatialForce {
    double fx, fy, fz;  // on i, N
    double n0, n1, n2;  // n x F_t, the torque of both bodies over -R (physics.md 1.1), N
  };
  // Pair force on i at separation d = x_i - x_j with r2 = |d|^2 < sum^2 (sum = R_i + R_j),
  // relative velocity u = v_i - v_j and the rims' arm a = R_i w_i + R_j w_j.
  SpatialForce spatial_pair_force(double d0, double d1, double d2, double r2, double u0, double u1,
                                  double u2, double a0, double a1, double a2, double sum) const {
    const double du_n = d0 * u0 + d1 * u1 + d2 * u2;  // |d| times the normal speed
    // 1/r as r / r^2: the root and the division run side by side.
    const double r = std::sqrt(r2);
    const double inv_r2 = 1.0 / r2;
    const double inv_r = r * inv_r2;
    // v_t = u - (u.n) n - a x n: the first two from 1/r^2, the last (normal to n) from 1/r.
    const double g = du_n * inv_r2;
    const double vt0 = u0 - g * d0 - (a1 * d2 - a2 * d1) * inv_r;
    const double vt1 = u1 - g * d1 - (a2 * d0 - a0 * d2) * inv_r;
    const double vt2 = u2 - g * d2 - (a0 * d1 - a1 * d0) * inv_r;
    const double fn = normal_.force(sum - r, -du_n * inv_r);
    const double c = tangential_.factor_from_squared(vt0 * vt0 + vt1 * vt1 + vt2 * vt2, fn);
    const double ft0 = -c * vt0, ft1 = -c * vt1, ft2 = -c * vt2;
    const double fn_r = fn * inv_r;
    return {fn_r * d0 + ft0,
            fn_r * d1 + ft1,
            fn_r * d2 + ft2,
            (d1 * ft2 - d2 * ft1) * inv_r,
            (d2 * ft0 - d0 * ft2) * inv_r,
            (d0 * ft1 - d1 * ft0) * inv_r};
  }

  // The chunk's n pair forces (the cap a clamp, so that the loop vectorises); with kEqualRadii
  // every radius is r.
  template <bool kEqualRadii>
  [[gnu::always_inline]] void chunk_forces(PlanarChunk& c, std::uint32_t n, double r) const {
    for (std::uint32_t p = 0; p < n; ++p) {
      const double ri = kEqualRadii ? r : c.ri[p], rj = kEqualRadii ? r : c.rj[p];
      const PlanarForce f =
          planar_pair_force<true>(c.dx[p], c.dy[p], c.ux[p], c.uy[p], c.r2[p], ri + rj, c.s[p]);
      c.fx[p] = f.fx;
      c.fy[p] = f.fy;
      c.ti[p] = -ri * f.ft;
      c.tj[p] = rj * f.ft;
    }
  }
#ifdef GRANFLOW_KERNEL_AVX512
  // The same loops compiled for AVX-512 (eight pairs a vector; the same operations lane by lane,
  // so the same values), for CPUs that run it.
  template <bool kEqualRadii, class Chunk>
  [[gnu::target("avx512f,prefer-vector-width=512")]] [[gnu::noinline]] void chunk_forces_avx512(
      Chunk& c, std::uint32_t n, double r) const {
    chunk_forces<kEqualRadii>(c, n, r);
  }
#endif
  // A chunk's forces in the widest vectors the kernel was made for.
  template <bool kEqualRadii, class Chunk>
  void vector_forces(Chunk& c, std::uint32_t n, double r) const {
#ifdef GRANFLOW_KERNEL_AVX512
    if (avx512_) return chunk_forces_avx512<kEqualRadii>(c, n, r);
#endif
    chunk_forces<kEqualRadii>(c, n, r);
  }

  // Tangential force on i for contact point relative velocity vc and normal n (from the other
  // body to i).
  template <bool kAdvance>
  Vec<D> tangential_force(const Vec<D>& vc, const Vec<D>& n, double fn, Vec<D>* hist) const {
    const Vec<D> vt = vc - vc.dot(n) * n;
    if constexpr (Tangential::has_history) {
      return tangential_.template force<kAdvance>(vt, n, fn, *hist, dt_s_);
    } else {
      (void)hist;
      return tangential_.force(vt, fn);
    }
  }

  Normal normal_;
  Tangential tangential_;
  double dt_s_;  // the spring's stretch per step (laws with history)
#ifdef GRANFLOW_KERNEL_AVX512
  bool avx512_ = avx512_allowed();
#endif
};

}  // namespace granflow
