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
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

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
      return order;
    }
    double r_max = 0.0;
    Vec<D> lo = p.x[0], hi = p.x[0];
    for (std::size_t i = 0; i < n; ++i) {
      r_max = std::max(r_max, p.radius[i]);
      lo = lo.cwiseMin(p.x[i]);
      hi = hi.cwiseMax(p.x[i]);
    }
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

    // Pairs: visit the 3^D block of cells around each particle, keep j > i. The offsets come in
    // the order of the cells' indices, so with re-ordered slots (cell by cell) the first half of
    // them, the cells before i's own, hold only j < i and are skipped, and i's own cell is read
    // from i + 1: the same pairs in the same order, at half the cells (13 of 27 in 3D).
    constexpr int kOwnCell = (D == 2 ? 9 - 1 : 27 - 1) / 2;  // (3^D - 1) / 2 offsets before it
    for (std::size_t i = 0; i < n; ++i) {
      const Vec<D>& xi = p.x[i];
      std::array<std::int64_t, D> ci;
      for (int a = 0; a < D; ++a) ci[a] = cell_coord(xi, a);
      std::array<std::int64_t, D> off;
      off.fill(reorder ? 0 : -1);  // with re-ordered slots, from i's own cell
      for (int k = reorder ? kOwnCell : 0;; ++k) {
        bool inside = true;
        std::int64_t c = 0;
        for (int a = D - 1; a >= 0; --a) {
          const std::int64_t q = ci[a] + off[a];
          if (q < 0 || q >= dims[a]) {
            inside = false;
            break;
          }
          c = c * dims[a] + q;
        }
        if (inside) {
          const std::uint32_t s0 =
              reorder && k == kOwnCell ? static_cast<std::uint32_t>(i) + 1 : cell_start[c];
          for (std::uint32_t s = s0; s < cell_start[c + 1]; ++s) {
            const std::uint32_t j = sorted[s];
            if (j <= i) continue;
            const double cut = p.radius[i] + p.radius[j] + skin_;
            if ((p.x[j] - xi).squaredNorm() < cut * cut) {
              first.push_back(static_cast<std::uint32_t>(i));
              second.push_back(j);
            }
          }
        }
        int a = 0;
        while (a < D && ++off[a] > 1) off[a++] = -1;
        if (a == D) break;
      }
    }
    if (!reorder) sort_pairs();

    wall_begin.assign(n + 1, 0);
    wall_entry.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const double cut = p.radius[i] + skin_;
      for (std::size_t w = 0; w < walls.size(); ++w) {
        if (walls[w].squared_distance(p.x[i]) < cut * cut)
          wall_entry.push_back(static_cast<std::uint32_t>(w));
      }
      wall_begin[i + 1] = static_cast<std::uint32_t>(wall_entry.size());
    }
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
  std::size_t builds_ = 0;
  std::vector<Vec<D>> x_at_build_;
};

}  // namespace granflow
