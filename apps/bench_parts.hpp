// `granflow bench --case parts` (issue 19: "the neighbour search and the wall kernels in 3D as
// fast as the 2D ones relative to their contact counts"): the two parts timed apart on a
// settled state, so that 2D and 3D compare per contact and not through the pair force, whose
// arithmetic differs (a 3D contact has three tangential components and a torque vector).
// - The search: the neighbour list rebuilt from the state (cells, pairs within the skin, the
//   walls within the skin), per particle, per contact it finds and per candidate it tests (a 3D
//   bead's block of cells holds 2-3x a 2D grain's candidates per contact).
// - The wall kernel: every listed wall entry's distance and, where touching, its force (the
//   kernel's wall contact, as the step evaluates it in 2D and in 3D blocks with few walls),
//   per touching wall contact. 3D blocks with many take their wall contacts into the pairs'
//   chunks; that path is timed by the step itself (`--case tube`, the poured pile).
// Each is the best of kRounds rounds of at least kRoundSeconds (a shared host only slows them).
#pragma once

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <type_traits>

#include <cstdint>
#include <vector>

#include "dem/contact_kernel.hpp"
#include "dem/neighbour_list.hpp"
#include "dem/particles.hpp"

namespace granflow::app {

struct PartsTiming {
  double search_ns_per_particle = 0, search_ns_per_contact = 0;
  double wall_ns_per_entry = 0, wall_ns_per_contact = 0;
  std::size_t particles = 0, pair_contacts = 0, wall_contacts = 0, listed_pairs = 0,
              wall_entries = 0, candidates = 0;
};

namespace parts_detail {
inline constexpr int kRounds = 5;
inline constexpr double kRoundSeconds = 0.05;

// Best seconds per call of f over the rounds.
template <class F>
double best_seconds_per_call(F&& f) {
  using clock = std::chrono::steady_clock;
  double best = 1e300;
  for (int r = 0; r < kRounds; ++r) {
    std::size_t calls = 0;
    const auto t0 = clock::now();
    double s = 0;
    do {
      f();
      ++calls;
      s = std::chrono::duration<double>(clock::now() - t0).count();
    } while (s < kRoundSeconds);
    best = std::min(best, s / static_cast<double>(calls));
  }
  return best;
}
}  // namespace parts_detail

// The parts of `sim`'s step at its current state (lists up to date).
template <class Sim>
PartsTiming time_parts(Sim& sim) {
  constexpr int D = Sim::dim;
  PartsTiming t;
  const auto stats = sim.contact_stats();
  t.particles = sim.particles().size();
  t.pair_contacts = stats.particle_contacts;
  t.wall_contacts = stats.wall_contacts;
  t.listed_pairs = sim.listed_pairs();
  t.wall_entries = sim.neighbours().wall_entry.size();
  // The search on a copy of the state (a build re-orders the particles it is given; after the
  // first the order holds, as between a run's builds).
  Particles<D> copy = sim.particles();
  NeighbourList<D> lists(sim.neighbours().skin());
  const double search_s =
      parts_detail::best_seconds_per_call([&] { lists.build(copy, sim.walls(), true); });
  const double contacts = static_cast<double>(t.pair_contacts + t.wall_contacts);
  t.candidates = lists.candidates_tested();
  t.search_ns_per_particle = 1e9 * search_s / static_cast<double>(t.particles);
  t.search_ns_per_contact = 1e9 * search_s / std::max(contacts, 1.0);
  // The wall kernel over the particles that have wall entries (a pass over every particle
  // would time the loop, not the kernel: 0.02-0.1 entries per grain), the state's velocities.
  using WallT = typename std::decay_t<decltype(sim.walls())>::value_type;
  using Kernel = ContactKernel<D, typename Sim::normal_law, typename Sim::tangential_law, WallT>;
  const Kernel kernel(sim.normal(), sim.tangential(), sim.dt());
  const typename Kernel::History history;
  const auto& p = sim.particles();
  const auto& nl = sim.neighbours();
  const typename Kernel::Inputs in(p, p.v.data(), p.w.data(), nl, sim.walls());
  std::vector<std::uint32_t> with_walls;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    if (nl.wall_begin[i + 1] > nl.wall_begin[i]) with_walls.push_back(i);
  // A volatile store: the compiler may not drop the pass whose sums nobody reads.
  volatile double sink = 0;
  const double wall_s = parts_detail::best_seconds_per_call([&] {
    Vec<D> sum = Vec<D>::Zero();
    for (const std::uint32_t i : with_walls)
      for (auto e = nl.wall_begin[i]; e < nl.wall_begin[i + 1]; ++e)
        sum += kernel.wall(in, history, i, e).force;
    sink = sum[0];
  });
  t.wall_ns_per_entry = 1e9 * wall_s / std::max<double>(static_cast<double>(t.wall_entries), 1.0);
  t.wall_ns_per_contact =
      1e9 * wall_s / std::max<double>(static_cast<double>(t.wall_contacts), 1.0);
  return t;
}

inline void print_parts(const char* name, const PartsTiming& t) {
  std::printf(
      "%-22s N = %8zu, %.2f pair and %.3f wall contacts per grain, %.2f listed pairs and %.3f "
      "wall entries per grain\n"
      "%-22s search %6.1f ns per particle, %6.1f ns per contact, %5.2f ns per candidate (%.1f "
      "a grain); wall kernel %5.1f ns per entry, %5.1f ns per wall contact\n",
      name, t.particles, static_cast<double>(t.pair_contacts) / static_cast<double>(t.particles),
      static_cast<double>(t.wall_contacts) / static_cast<double>(t.particles),
      static_cast<double>(t.listed_pairs) / static_cast<double>(t.particles),
      static_cast<double>(t.wall_entries) / static_cast<double>(t.particles), "",
      t.search_ns_per_particle, t.search_ns_per_contact,
      t.search_ns_per_particle * static_cast<double>(t.particles) /
          std::max<double>(static_cast<double>(t.candidates), 1.0),
      static_cast<double>(t.candidates) / static_cast<double>(t.particles), t.wall_ns_per_entry,
      t.wall_ns_per_contact);
  std::fflush(stdout);
}

}  // namespace granflow::app
