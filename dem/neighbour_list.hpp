// Verlet pair list built from a cell list, with a skin. O(N) build (counting sort into cells),
// correct for polydisperse radii (cell size 2 r_max + skin covers every pair cutoff
// r_i + r_j + skin). A pair or wall missing from the list was at least one skin away at build
// time, so no contact can be missed until some particle has moved half a skin: that is the
// rebuild criterion.
//
// The build also re-orders the particles along the cell order (cells are visited row by row), so
// neighbours sit close in memory. The pairs come sorted by their first particle, which is what
// the force blocks (force_blocks.hpp) need for thread-count-independent sums.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <type_traits>
#include <vector>

#include "dem/pair_candidates.hpp"
#include "dem/particles.hpp"
#include "dem/state_archive.hpp"
#include "dem/walls.hpp"

namespace granflow {

template <int D>
class NeighbourList {
 public:
  explicit NeighbourList(double skin_m = 0.0) : skin_(skin_m) {}

  double skin() const { return skin_; }
  void set_skin(double s) { skin_ = s; }

  // Pair p joins first[p] < second[p] (indices after the re-ordering done by build()).
  std::vector<std::uint32_t> first, second;
  // Walls near particle i: wall_entry[wall_begin[i] .. wall_begin[i+1]) are wall indices.
  std::vector<std::uint32_t> wall_begin, wall_entry;

  std::size_t builds() const { return builds_; }
  // The radius every particle had at the last build, 0 where they differ (or none were there):
  // the paper laws' kernel then takes its equal-radii path (contact_kernel.hpp).
  double common_radius() const { return common_radius_; }
  // Slots the last build tested as pair candidates (what the cells cost against what they list).
  std::size_t candidates_tested() const { return candidates_tested_; }
  // Positions at the last build (the rebuild criterion measures displacements from them).
  const std::vector<Vec<D>>& reference_positions() const { return x_at_build_; }

  // Re-orders `p` spatially (if reorder) and rebuilds all lists. Returns the permutation applied
  // (new slot k holds old slot order[k]).
  template <class WallT = Wall<D>>
  std::vector<std::uint32_t> build(Particles<D>& p, const std::vector<WallT>& walls,
                                   bool reorder = true) {
    ++builds_;
    const std::size_t n = p.size();
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    first.clear();
    second.clear();
    if (n == 0) {
      wall_begin.assign(1, 0);
      wall_entry.clear();
      x_at_build_.clear();
      common_radius_ = 0.0;
      return order;
    }
    double r_max = 0.0, r_min = p.radius[0];
    Vec<D> lo = p.x[0], hi = p.x[0];
    for (std::size_t i = 0; i < n; ++i) {
      r_max = std::max(r_max, p.radius[i]);
      r_min = std::min(r_min, p.radius[i]);
      lo = lo.cwiseMin(p.x[i]);
      hi = hi.cwiseMax(p.x[i]);
    }
    common_radius_ = r_min == r_max ? r_max : 0.0;
    double h = 2.0 * r_max + skin_;
    // Sparse or huge domains: widen cells so the cell count stays O(N).
    const double max_cells = 4.0 * static_cast<double>(n) + 64.0;
    for (;;) {
      double cells = 1.0;
      for (int a = 0; a < D; ++a) cells *= std::floor((hi[a] - lo[a]) / h) + 1.0;
      if (cells <= max_cells) break;
      h *= 1.5;
    }
    std::array<std::int64_t, D> dims{};
    for (int a = 0; a < D; ++a)
      dims[a] = static_cast<std::int64_t>(std::floor((hi[a] - lo[a]) / h)) + 1;
    const double inv_h = 1.0 / h;
    auto cell_coord = [&](const Vec<D>& x, int a) {
      auto c = static_cast<std::int64_t>((x[a] - lo[a]) * inv_h);
      return std::clamp<std::int64_t>(c, 0, dims[a] - 1);
    };
    auto cell_index = [&](const Vec<D>& x) {
      std::int64_t c = 0;
      for (int a = D - 1; a >= 0; --a) c = c * dims[a] + cell_coord(x, a);
      return c;
    };
    std::int64_t ncells = 1;
    for (int a = 0; a < D; ++a) ncells *= dims[a];

    // Counting sort of particles by cell.
    std::vector<std::uint32_t> cell_of(n);
    std::vector<std::uint32_t> cell_start(static_cast<std::size_t>(ncells) + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      cell_of[i] = static_cast<std::uint32_t>(cell_index(p.x[i]));
      ++cell_start[cell_of[i] + 1];
    }
    for (std::int64_t c = 0; c < ncells; ++c) cell_start[c + 1] += cell_start[c];
    {
      std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
      for (std::size_t i = 0; i < n; ++i) order[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
    }
    if (reorder) {
      p.permute(order);
    } else {
      std::iota(order.begin(), order.end(), 0u);
    }
    // Slots grouped by cell: with reorder they are contiguous; otherwise map through `sorted`.
    std::vector<std::uint32_t> sorted(n);
    if (reorder) {
      std::iota(sorted.begin(), sorted.end(), 0u);
    } else {
      std::vector<std::uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
      for (std::size_t i = 0; i < n; ++i)
        sorted[fill[cell_of[i]]++] = static_cast<std::uint32_t>(i);
    }

    // Pairs: the 3^D block of cells around each particle, keep j > i. Cells are numbered x
    // fastest and slots grouped by cell in that order, so the three cells of a row along x hold
    // one range of (sorted) slots: the block is 3^(D-1) ranges, visited in the cells' order. With
    // re-ordered slots a row before i's own holds only j < i and is skipped, and i's own row is
    // read from i + 1: 5 ranges in 3D, 2 in 2D. A range's candidates are tested four at a time
    // (CandidateSlots); the pairs come sorted by first, then second. (Cells of half the cutoff,
    // as LAMMPS bins by default, read 15.6 cutoff cubes around a bead where these read 27, but
    // at 13 ranges a bead they made the 3D search 2.4x slower: bench/README.md.)
    first.resize(first.capacity());  // the last build's room, written over
    second.resize(first.size());
    std::size_t count = 0, tested = 0;
    const auto reserve = [&](std::size_t more) {
      if (count + more + CandidateSlots<D>::kLanes > first.size()) {
        const std::size_t grown =
            std::max(2 * first.size(), count + more + CandidateSlots<D>::kLanes + 64);
        first.resize(grown);
        second.resize(grown);
      }
    };
    if (reorder) candidates_.assign(p.x, p.radius);
    const auto list_pairs = [&](auto reordered) {
      constexpr bool kReordered = decltype(reordered)::value;
      constexpr int kRows = D == 2 ? 3 : 9;
      constexpr int kOwnRow = (kRows - 1) / 2;  // rows before it in the block's order
      for (std::size_t i = 0; i < n; ++i) {
        const Vec<D>& xi = p.x[i];
        std::array<std::int64_t, D> ci;
        for (int a = 0; a < D; ++a) ci[a] = cell_coord(xi, a);
        const std::int64_t x_first = std::max<std::int64_t>(ci[0] - 1, 0);
        const std::int64_t x_last = std::min<std::int64_t>(ci[0] + 1, dims[0] - 1);
        for (int row = kReordered ? kOwnRow : 0; row < kRows; ++row) {
          const std::int64_t y = ci[1] + row % 3 - 1;
          if (y < 0 || y >= dims[1]) continue;
          std::int64_t row_cell = y * dims[0];
          if constexpr (D == 3) {
            const std::int64_t z = ci[2] + row / 3 - 1;
            if (z < 0 || z >= dims[2]) continue;
            row_cell += z * dims[1] * dims[0];
          }
          const std::uint32_t s_end = cell_start[row_cell + x_last + 1];
          const std::uint32_t s_begin = kReordered && row == kOwnRow
                                            ? static_cast<std::uint32_t>(i) + 1
                                            : cell_start[row_cell + x_first];
          const std::size_t range = s_end > s_begin ? s_end - s_begin : 0;
          reserve(range);
          tested += range;
          if constexpr (kReordered) {
            count = candidates_.append_listed(static_cast<std::uint32_t>(i), s_begin, s_end, skin_,
                                              first.data(), second.data(), count);
          } else {
            for (std::uint32_t s = s_begin; s < s_end; ++s) {
              const std::uint32_t j = sorted[s];
              const double cut = p.radius[i] + p.radius[j] + skin_;
              if (j > i && (p.x[j] - xi).squaredNorm() < cut * cut) {
                first[count] = static_cast<std::uint32_t>(i);
                second[count] = j;
                ++count;
              }
            }
          }
        }
      }
    };
    if (reorder) {
      list_pairs(std::true_type{});
    } else {
      list_pairs(std::false_type{});
    }
    first.resize(count);
    second.resize(count);
    candidates_tested_ = tested;
    if (!reorder) sort_pairs();

    list_walls(p, walls);
    x_at_build_ = p.x;
    return order;
  }

  // The lists as built and the positions they were built at (checkpoints).
  void visit_state(StateArchive& a) {
    a.items("lists.first", first);
    a.items("lists.second", second);
    a.items("lists.wall_begin", wall_begin);
    a.items("lists.wall_entry", wall_entry);
    a.items("lists.x_at_build", x_at_build_);
    a.value("lists.builds", builds_);
    a.value("lists.skin", skin_);
  }

  // Largest displacement since the last build exceeds half the skin (or the count changed).
  bool needs_rebuild(const Particles<D>& p) const {
    if (p.size() != x_at_build_.size()) return true;
    const double lim2 = 0.25 * skin_ * skin_;
    for (std::size_t i = 0; i < p.size(); ++i)
      if ((p.x[i] - x_at_build_[i]).squaredNorm() > lim2) return true;
    return false;
  }

 private:
  // Walls within the skin of each particle, in ascending order. A wall whose distance takes a
  // root (a wall of revolution: its meridian plane's radius) is tested in one pass over the
  // particles, marking bits: a loop without branches that the compiler vectorises, roots four
  // at a time (the 3D poured tube's search 57.9 -> 50.9 ns a bead). A flat wall's distance is
  // cheap enough that the per-particle loop is faster (the marks cost 2D 2.5 ns a grain).
  template <class WallT>
  void list_walls(const Particles<D>& p, const std::vector<WallT>& walls) {
    const std::size_t n = p.size();
    wall_begin.assign(n + 1, 0);
    wall_entry.clear();
    if constexpr (requires { WallT::kDistanceTakesARoot; }) {
      constexpr std::size_t kBits = 64;
      const std::size_t words = (walls.size() + kBits - 1) / kBits;
      near_wall_.assign(n * words, 0);
      for (std::size_t w = 0; w < walls.size(); ++w) {
        const WallT& wall = walls[w];
        const std::uint64_t bit = std::uint64_t{1} << (w % kBits);
        std::uint64_t* const mark = near_wall_.data() + w / kBits;
        for (std::size_t i = 0; i < n; ++i) {
          const double cut = p.radius[i] + skin_;
          mark[i * words] |= wall.squared_distance(p.x[i]) < cut * cut ? bit : 0;
        }
      }
      for (std::size_t i = 0; i < n; ++i) {
        for (std::size_t k = 0; k < words; ++k)
          for (std::uint64_t m = near_wall_[i * words + k]; m != 0; m &= m - 1)
            wall_entry.push_back(static_cast<std::uint32_t>(k * kBits) +
                                 static_cast<std::uint32_t>(std::countr_zero(m)));
        wall_begin[i + 1] = static_cast<std::uint32_t>(wall_entry.size());
      }
    } else {
      for (std::size_t i = 0; i < n; ++i) {
        const double cut = p.radius[i] + skin_;
        for (std::size_t w = 0; w < walls.size(); ++w) {
          if (walls[w].squared_distance(p.x[i]) < cut * cut)
            wall_entry.push_back(static_cast<std::uint32_t>(w));
        }
        wall_begin[i + 1] = static_cast<std::uint32_t>(wall_entry.size());
      }
    }
  }

  void sort_pairs() {
    std::vector<std::uint32_t> idx(first.size());
    std::iota(idx.begin(), idx.end(), 0u);
    std::sort(idx.begin(), idx.end(), [&](auto a, auto b) {
      return first[a] != first[b] ? first[a] < first[b] : second[a] < second[b];
    });
    std::vector<std::uint32_t> f2(idx.size()), s2(idx.size());
    for (std::size_t k = 0; k < idx.size(); ++k) {
      f2[k] = first[idx[k]];
      s2[k] = second[idx[k]];
    }
    first.swap(f2);
    second.swap(s2);
  }

  double skin_;
  double common_radius_ = 0.0;
  CandidateSlots<D> candidates_;
  std::vector<std::uint64_t> near_wall_;  // per particle, a bit per wall within the skin
  std::size_t builds_ = 0;
  std::size_t candidates_tested_ = 0;
  std::vector<Vec<D>> x_at_build_;
};

}  // namespace granflow
