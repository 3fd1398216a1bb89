// The neighbour search's inner test: which slots of a contiguous range lie within the pair
// cutoff of a particle, appended to the pair lists. The positions and radii are read from a copy
// by coordinate, so that with AVX2 four candidates are tested by one compare and the listed ones
// packed to the front of one store (a table of the 16 masks' lane orders): a range costs about
// one pass of straight-line code per four slots, with no branch on each candidate's outcome
// (which a predictor cannot learn: one candidate in two to five is listed). The baseline build
// tests them one by one. Callers leave room for the range (at least one slot) plus kLanes - 1 in
// the lists, which the vector path writes past the last listed pair.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "dem/vec.hpp"

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define GRANFLOW_PAIR_CANDIDATES_AVX2 1
#endif

namespace granflow {

template <int D>
class CandidateSlots {
 public:
  static constexpr std::uint32_t kLanes = 4;

  // Copies the slots' positions and radii (after the search's re-ordering), by coordinate.
  void assign(const std::vector<Vec<D>>& x, const std::vector<double>& radius) {
    const std::size_t n = x.size();
    stride_ = n + kLanes;  // a range's last load reads up to kLanes - 1 slots past its end
    data_.assign((D + 1) * stride_, 0.0);
    for (std::size_t s = 0; s < n; ++s) {
      for (int a = 0; a < D; ++a) data_[a * stride_ + s] = x[s][a];
      data_[D * stride_ + s] = radius[s];
    }
  }

  // Appends (i, j) at first/second[count ...] for each j in [begin, end) with
  // |x_j - x_i| < r_i + r_j + skin, and returns the new count. An empty range (end <= begin) is
  // allowed and lists nothing: the vector path tests one group of lanes whatever the range, so
  // that a range of up to kLanes slots takes no branch on its length. Writes within the first
  // count + max(end - begin, 1) + kLanes - 1 entries.
  std::size_t append_listed(std::uint32_t i, std::uint32_t begin, std::uint32_t end, double skin_m,
                            std::uint32_t* first, std::uint32_t* second, std::size_t count) const {
    const double* const radius = data_.data() + D * stride_;
#if GRANFLOW_PAIR_CANDIDATES_AVX2
    __m256d xi[D];
    for (int a = 0; a < D; ++a) xi[a] = _mm256_set1_pd(data_[a * stride_ + i]);
    const __m256d ri = _mm256_set1_pd(radius[i]);
    const __m256d skin = _mm256_set1_pd(skin_m);
    const __m128i first_i = _mm_set1_epi32(static_cast<int>(i));
    std::uint32_t s = begin;
    do {
      __m256d d2 = _mm256_setzero_pd();
      for (int a = 0; a < D; ++a) {
        const __m256d d = _mm256_sub_pd(_mm256_loadu_pd(data_.data() + a * stride_ + s), xi[a]);
        d2 = a == 0 ? _mm256_mul_pd(d, d) : _mm256_fmadd_pd(d, d, d2);
      }
      const __m256d cut = _mm256_add_pd(_mm256_add_pd(ri, _mm256_loadu_pd(radius + s)), skin);
      const std::int64_t left = static_cast<std::int64_t>(end) - static_cast<std::int64_t>(s);
      const unsigned in_range = kInRange[std::clamp<std::int64_t>(left, 0, kLanes)];
      const unsigned listed = static_cast<unsigned>(_mm256_movemask_pd(
                                  _mm256_cmp_pd(d2, _mm256_mul_pd(cut, cut), _CMP_LT_OQ))) &
                              in_range;
      const __m128i lanes = _mm_load_si128(reinterpret_cast<const __m128i*>(kPacked[listed]));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(second + count),
                       _mm_add_epi32(_mm_set1_epi32(static_cast<int>(s)), lanes));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(first + count), first_i);
      count += static_cast<std::size_t>(__builtin_popcount(listed));
      s += kLanes;
    } while (s < end);
#else
    for (std::uint32_t j = begin; j < end; ++j) {
      double d2 = 0.0;
      for (int a = 0; a < D; ++a) {
        const double d = data_[a * stride_ + j] - data_[a * stride_ + i];
        d2 += d * d;
      }
      const double cut = radius[i] + radius[j] + skin_m;
      first[count] = i;
      second[count] = j;
      count += d2 < cut * cut ? 1 : 0;
    }
#endif
    return count;
  }

 private:
#if GRANFLOW_PAIR_CANDIDATES_AVX2
  // For each 4-bit mask of listed lanes, the listed lanes' offsets packed to the front.
  static constexpr unsigned kInRange[kLanes + 1] = {0x0, 0x1, 0x3, 0x7, 0xF};
  alignas(16) static constexpr std::uint32_t kPacked[16][4] = {
      {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {2, 0, 0, 0}, {0, 2, 0, 0},
      {1, 2, 0, 0}, {0, 1, 2, 0}, {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0},
      {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};
#endif
  std::size_t stride_ = 0;
  std::vector<double> data_;  // D coordinate arrays, then the radii; stride_ slots each
};

}  // namespace granflow
