// A fixed partition of the pair list into blocks of rows, for force sums that are the same
// whatever the thread count.
//
// The pair list is sorted by its first particle, so the pairs of row i are contiguous. A block
// owns a fixed run of rows and accumulates the forces of its pairs, Newton's third
// law included, into a private slice of a shared buffer that covers every particle its pairs
// touch. After the pair loop each particle sums the slices that cover it in block order. The
// blocks, their slices and that order depend only on the list, never on the threads, so 1 and
// 2 threads give bit-identical forces. Because the list is spatially sorted, a slice is the
// block's rows plus about one cell row of neighbours; a block is made at least that long, so
// the buffer stays within about twice the particles and each particle reads one or two slices
// instead of one record per pair.
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace granflow {

class ForceBlocks {
 public:
  // At least this many rows per block: enough to amortise the slice bookkeeping, few enough
  // that a few thousand particles still give each of two threads several blocks to balance.
  static constexpr std::uint32_t kMinRowsPerBlock = 128;

  // Rebuilds the partition for n particles, the pair list (first sorted ascending) and the
  // walls near each particle (wall_begin, n + 1 entries as NeighbourList keeps them).
  void build(std::size_t n, const std::vector<std::uint32_t>& first,
             const std::vector<std::uint32_t>& second,
             const std::vector<std::uint32_t>& wall_begin) {
    const auto nn = static_cast<std::uint32_t>(n);
    row_begin_.assign(n + 1, 0);
    for (const std::uint32_t i : first) ++row_begin_[i + 1];
    for (std::size_t i = 0; i < n; ++i) row_begin_[i + 1] += row_begin_[i];

    // Rows per block: at least the index span of nearly every pair (its 99th percentile; a
    // cell row in the sort order), else each slice would be mostly neighbours and a particle
    // would sum many slices (measured: 1e6 grains in a wide box, 1000 per cell row, ran at
    // 44 ns per particle-step with 128-row blocks).
    rows_ = kMinRowsPerBlock;
    if (!first.empty()) {
      std::vector<std::uint32_t> span(first.size());
      for (std::size_t q = 0; q < first.size(); ++q) span[q] = second[q] - first[q];
      const auto k = span.begin() + static_cast<std::ptrdiff_t>(span.size() * 99 / 100);
      std::nth_element(span.begin(), k, span.end());
      rows_ = std::max(rows_, *k);
    }
    const std::uint32_t nb = (nn + rows_ - 1) / rows_;
    lo_.resize(nb);
    offset_.assign(nb + 1, 0);
    for (std::uint32_t b = 0; b < nb; ++b) {
      const std::uint32_t r0 = b * rows_, r1 = std::min(nn, r0 + rows_);
      std::uint32_t hi = r1;
      for (std::uint32_t q = row_begin_[r0]; q < row_begin_[r1]; ++q)
        hi = std::max(hi, second[q] + 1);
      lo_[b] = r0;
      offset_[b + 1] = offset_[b] + (hi - r0);
    }
    // Slices covering each particle, in block order.
    cover_begin_.assign(n + 1, 0);
    for (std::uint32_t b = 0; b < nb; ++b)
      for (std::uint32_t k = lo_[b]; k < lo_[b] + slice_size(b); ++k) ++cover_begin_[k + 1];
    for (std::size_t k = 0; k < n; ++k) cover_begin_[k + 1] += cover_begin_[k];
    cover_.resize(cover_begin_[n]);
    std::vector<std::uint32_t> fill(cover_begin_.begin(), cover_begin_.end() - 1);
    for (std::uint32_t b = 0; b < nb; ++b)
      for (std::uint32_t k = lo_[b]; k < lo_[b] + slice_size(b); ++k)
        cover_[fill[k]++] = offset_[b] + (k - lo_[b]);
    // How far the slices of the blocks before each block reach.
    reach_before_.assign(nb + 1, 0);
    for (std::uint32_t b = 0; b < nb; ++b)
      reach_before_[b + 1] = std::max(reach_before_[b], lo_[b] + slice_size(b));
    // The rows that list a pair or a wall, block by block: in dilute flow most grains fall
    // alone, and a row loop that visits them paid about 40 instructions each for nothing
    // (bench/README.md, "Rows with nothing listed").
    working_begin_.assign(nb + 1, 0);
    working_.clear();
    walled_begin_.assign(nb + 1, 0);
    walled_.clear();
    for (std::uint32_t b = 0; b < nb; ++b) {
      for (std::uint32_t i = lo_[b]; i < rows_end(b); ++i) {
        if (row_begin_[i + 1] > row_begin_[i] || wall_begin[i + 1] > wall_begin[i])
          working_.push_back(i);
        if (wall_begin[i + 1] > wall_begin[i]) walled_.push_back(i);
      }
      working_begin_[b + 1] = static_cast<std::uint32_t>(working_.size());
      walled_begin_[b + 1] = static_cast<std::uint32_t>(walled_.size());
    }
    // Until a force pass has counted the contacts, every listed pair counts as one.
    touching_.assign(nb, 0);
    for (std::uint32_t b = 0; b < nb; ++b)
      touching_[b] = row_begin_[rows_end(b)] - row_begin_[lo_[b]];
  }

  // The force pass records how many of a block's pairs touch (block b is written by one thread).
  void set_touching(std::uint32_t b, std::uint32_t count) { touching_[b] = count; }
  // Block b's touching pairs at the last force pass (its listed pairs before the first).
  std::uint32_t touching(std::uint32_t b) const { return touching_[b]; }

  // Splits the blocks into `threads` contiguous runs of about equal work for the coming steps:
  // each touching pair and each particle count 1 (the weights that balanced the dense packing
  // best among 0, 1, 2 and 4 per particle: 2 threads at 3000 grains went from 1.33x to 1.7x).
  // Contiguous runs keep every loop of a step on the same particles per thread; the balance
  // matters because a pile's compressed bottom has far more contacts per block than its loose
  // top (the bottom half of the dense packing took 2.1 times the force time of the top half).
  // The sums do not depend on the split. `speed` (one per thread, any positive scale; empty
  // for equal) gives each thread a share of the work in proportion: the cores of a shared
  // machine do not run at one speed (on the development host one vCPU ran at 3.6 GHz while the
  // other ran at 2.2-2.3), and an even split leaves the faster one waiting.
  void plan(int threads, const std::vector<double>& speed = {}) {
    const auto nb = blocks();
    threads = std::max(threads, 1);
    split_.assign(static_cast<std::size_t>(threads) + 1, nb);
    split_[0] = 0;
    prefix_.assign(nb + 1, 0.0);
    for (std::uint32_t b = 0; b < nb; ++b) {
      const double rows = rows_end(b) - lo_[b];
      prefix_[b + 1] = prefix_[b] + touching_[b] + rows;
    }
    const double total = prefix_[nb];
    const bool weighted = speed.size() == static_cast<std::size_t>(threads);
    double speed_sum = 0;
    for (int t = 0; weighted && t < threads; ++t) speed_sum += speed[static_cast<std::size_t>(t)];
    double share = 0;
    for (int t = 1; t < threads; ++t) {
      share = weighted ? share + speed[static_cast<std::size_t>(t) - 1] / speed_sum
                       : static_cast<double>(t) / threads;
      const auto it = std::lower_bound(prefix_.begin(), prefix_.end(), total * share);
      split_[static_cast<std::size_t>(t)] = static_cast<std::uint32_t>(
          std::min<std::ptrdiff_t>(it - prefix_.begin(), static_cast<std::ptrdiff_t>(nb)));
    }
  }
  // The work (touching pairs plus particles, as plan counts it) of thread t's planned run.
  double planned_work(int t) const {
    const auto k = static_cast<std::size_t>(t);
    if (k + 1 >= split_.size() || prefix_.empty()) return 0.0;
    return prefix_[split_[k + 1]] - prefix_[split_[k]];
  }
  // Blocks [first, second) of `thread` in a team of `threads`: the planned run, or an even split
  // when the team is not the planned one.
  std::pair<std::uint32_t, std::uint32_t> range(int thread, int threads) const {
    const auto nb = blocks();
    if (threads <= 1) return {0, nb};
    if (split_.size() == static_cast<std::size_t>(threads) + 1 && split_.back() == nb)
      return {split_[static_cast<std::size_t>(thread)],
              split_[static_cast<std::size_t>(thread) + 1]};
    const auto even = [&](int t) {
      return static_cast<std::uint32_t>(static_cast<std::uint64_t>(nb) * t / threads);
    };
    return {even(thread), even(thread + 1)};
  }

  std::uint32_t blocks() const { return static_cast<std::uint32_t>(lo_.size()); }
  // One past the last particle that a slice of a block before b covers (0 for b = 0). Pairs
  // run forward (j > i), so a particle at or beyond this in block b or later is read and
  // written by blocks b... only: once those are done, its force is complete.
  std::uint32_t reach_before(std::uint32_t b) const { return reach_before_[b]; }
  // Block b's particles when no block before b - 1 reaches them (nearly always: a block is at
  // least a pair's span long): particle k's entries are previous_offset + k (for k below
  // previous_reach, block b - 1's slice) and own_offset + k, in that order. Else simple = false
  // and the general list (cover_begin, cover) holds them. The offsets are buffer index minus
  // particle index, so they wrap as unsigned numbers and come right once k is added.
  struct Cover {
    bool simple;
    std::size_t own_offset, previous_offset;
    std::uint32_t previous_reach;
  };
  Cover simple_cover(std::uint32_t b) const {
    const std::size_t own = std::size_t{offset_[b]} - lo_[b];
    if (b == 0) return {true, own, 0, 0};
    if (reach_before_[b - 1] > lo_[b]) return {false, 0, 0, 0};
    return {true, own, std::size_t{offset_[b - 1]} - lo_[b - 1], lo_[b - 1] + slice_size(b - 1)};
  }
  std::uint32_t rows_begin(std::uint32_t b) const { return lo_[b]; }
  // Block b's rows that list a pair or a wall: working_row(k) for k in
  // [working_begin(b), working_begin(b + 1)), ascending. A row not among them adds nothing.
  std::uint32_t working_begin(std::uint32_t b) const { return working_begin_[b]; }
  std::uint32_t working_row(std::uint32_t k) const { return working_[k]; }
  // Block b's rows with a wall entry: walled_row(k) for k in [walled_begin(b),
  // walled_begin(b + 1)), ascending (kernels that take the walls apart from the pairs).
  std::uint32_t walled_begin(std::uint32_t b) const { return walled_begin_[b]; }
  std::uint32_t walled_row(std::uint32_t k) const { return walled_[k]; }
  std::uint32_t rows_end(std::uint32_t b) const { return std::min(particles(), lo_[b] + rows_); }
  // Particles the partition was built for.
  std::uint32_t particles() const {
    return row_begin_.empty() ? 0 : static_cast<std::uint32_t>(row_begin_.size() - 1);
  }
  // Pairs of row i: [row_begin(i), row_begin(i + 1)).
  std::uint32_t row_begin(std::size_t i) const { return row_begin_[i]; }
  // Slice of block b: buffer entries [offset(b), offset(b) + slice_size(b)) for particles
  // first_particle(b) ...
  std::uint32_t offset(std::uint32_t b) const { return offset_[b]; }
  std::uint32_t slice_size(std::uint32_t b) const { return offset_[b + 1] - offset_[b]; }
  std::uint32_t first_particle(std::uint32_t b) const { return lo_[b]; }
  std::size_t buffer_size() const { return offset_.empty() ? 0 : offset_.back(); }
  // Buffer entries that hold particle k's contributions: cover(c) for c in
  // [cover_begin(k), cover_begin(k + 1)).
  std::uint32_t cover_begin(std::size_t k) const { return cover_begin_[k]; }
  std::uint32_t cover(std::uint32_t c) const { return cover_[c]; }

 private:
  std::vector<std::uint32_t> row_begin_, lo_, offset_, cover_begin_, cover_;
  std::vector<std::uint32_t> touching_, split_, reach_before_, working_begin_, working_;
  std::vector<std::uint32_t> walled_begin_, walled_;
  std::vector<double> prefix_;  // work before each block, as the last plan counted it
  std::uint32_t rows_ = kMinRowsPerBlock;
};

}  // namespace granflow
