// The cell-list neighbour search against brute force on random polydisperse configurations, in 2D
// and 3D, including after displacements below half the skin (no contact may be missed) and the
// rebuild trigger.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "dem/force_blocks.hpp"
#include "dem/neighbour_list.hpp"

using namespace granflow;

namespace {

template <int D>
Particles<D> random_particles(std::size_t n, double box, double r_min, double r_max,
                              unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Particles<D> p;
  for (std::size_t i = 0; i < n; ++i) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = box * u(rng);
    p.add(x, Vec<D>::Zero(), r_min + (r_max - r_min) * u(rng), 1.0, 1.0,
          static_cast<std::int64_t>(i));
  }
  return p;
}

using IdPair = std::pair<std::int64_t, std::int64_t>;

template <int D>
std::set<IdPair> brute_force(const Particles<D>& p, double extra) {
  std::set<IdPair> s;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double cut = p.radius[i] + p.radius[j] + extra;
      if ((p.x[i] - p.x[j]).squaredNorm() < cut * cut)
        s.emplace(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
    }
  return s;
}

template <int D>
std::set<IdPair> listed(const Particles<D>& p, const NeighbourList<D>& nl) {
  std::set<IdPair> s;
  for (std::size_t q = 0; q < nl.first.size(); ++q) {
    const auto a = p.id[nl.first[q]], b = p.id[nl.second[q]];
    s.emplace(std::min(a, b), std::max(a, b));
  }
  return s;
}

template <int D>
void check_against_brute_force() {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    // Radii ratio 10, dense enough for many pairs.
    auto p = random_particles<D>(D == 2 ? 2000 : 3000, 0.05, 2e-4, 2e-3, seed);
    const double skin = 3e-4;
    NeighbourList<D> nl(skin);
    const std::vector<Wall<D>> no_walls;
    nl.build(p, no_walls);
    const auto expected = brute_force(p, skin);
    ASSERT_GT(expected.size(), 500u);
    EXPECT_EQ(listed(p, nl), expected) << "seed " << seed;
    // The pair list is sorted by its first particle (the force blocks rely on it) and then by
    // its second (the cells' order, which the sums' order follows), with first < second.
    const auto check_sorted = [](const NeighbourList<D>& l) {
      for (std::size_t q = 0; q < l.first.size(); ++q) {
        EXPECT_LT(l.first[q], l.second[q]);
        if (q > 0) {
          EXPECT_TRUE(l.first[q - 1] < l.first[q] ||
                      (l.first[q - 1] == l.first[q] && l.second[q - 1] < l.second[q]))
              << "pair " << q;
        }
      }
    };
    check_sorted(nl);
    // Without re-ordering (slots stay, cells map through a sorted index) the same pairs.
    {
      Particles<D> kept = p;
      NeighbourList<D> unordered(skin);
      unordered.build(kept, no_walls, false);
      EXPECT_EQ(kept.id, p.id);
      EXPECT_EQ(listed(kept, unordered), expected) << "seed " << seed << ", not re-ordered";
      check_sorted(unordered);
    }
    // A rebuild of fewer grains in the same list writes over the last build's room: only its
    // own pairs may remain.
    {
      Particles<D> few = random_particles<D>(200, 0.01, 2e-4, 2e-3, seed + 50);
      NeighbourList<D> reused = nl;
      reused.build(few, no_walls);
      EXPECT_EQ(listed(few, reused), brute_force(few, skin)) << "seed " << seed << ", reused";
    }

    // Move every particle by less than skin/2: every actual contact must still be listed.
    std::mt19937_64 rng(seed + 100);
    std::normal_distribution<double> g(0.0, 1.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      Vec<D> d;
      for (int a = 0; a < D; ++a) d[a] = g(rng);
      p.x[i] += (0.499 * skin) * d.normalized();
    }
    EXPECT_FALSE(nl.needs_rebuild(p));
    const auto contacts = brute_force(p, 0.0);
    const auto have = listed(p, nl);
    for (const auto& c : contacts) EXPECT_TRUE(have.count(c)) << c.first << "," << c.second;
    p.x[7] += Vec<D>::Constant(1.5 * skin);  // net move > skin/2 whatever the first move was
    EXPECT_TRUE(nl.needs_rebuild(p));
  }
}

}  // namespace

TEST(NeighbourList, MatchesBruteForce2D) {
  check_against_brute_force<2>();
}
TEST(NeighbourList, MatchesBruteForce3D) {
  check_against_brute_force<3>();
}

// The search's inner test (CandidateSlots, four slots at a time with AVX2): every range of
// slots, empty, short, long and ending at the last slot, lists exactly the slots within
// r_i + r_j + skin of i, ascending, and writes nothing past the room it is given (the range
// (at least one slot) plus kLanes - 1).
template <int D>
void check_candidate_ranges() {
  const auto p = random_particles<D>(64, 4e-3, 2e-4, 1e-3, 21);
  const double skin = 3e-4;
  CandidateSlots<D> slots;
  slots.assign(p.x, p.radius);
  constexpr std::uint32_t kGuard = 0xDEADBEEF;
  std::size_t listed_total = 0;
  for (std::uint32_t i = 0; i < p.size(); ++i)
    for (std::uint32_t begin = 0; begin <= p.size(); begin += 3)
      for (std::uint32_t end = begin > 2 ? begin - 2 : 0; end <= p.size(); end += 5) {
        std::vector<std::uint32_t> expected;
        for (std::uint32_t j = begin; j < end; ++j) {
          const double cut = p.radius[i] + p.radius[j] + skin;
          if ((p.x[j] - p.x[i]).squaredNorm() < cut * cut) expected.push_back(j);
        }
        const std::size_t room = 2 + std::max<std::size_t>(end > begin ? end - begin : 0, 1) +
                                 CandidateSlots<D>::kLanes - 1;
        std::vector<std::uint32_t> first(room + 8, kGuard), second(room + 8, kGuard);
        const std::size_t count =
            slots.append_listed(i, begin, end, skin, first.data(), second.data(), 2);
        ASSERT_EQ(count, 2 + expected.size()) << "i " << i << ", [" << begin << ", " << end << ")";
        for (std::size_t k = 0; k < expected.size(); ++k) {
          ASSERT_EQ(first[2 + k], i);
          ASSERT_EQ(second[2 + k], expected[k]);
        }
        for (std::size_t k = 0; k < 2; ++k) ASSERT_EQ(first[k], kGuard) << "written before count";
        for (std::size_t k = room; k < first.size(); ++k)
          ASSERT_TRUE(first[k] == kGuard && second[k] == kGuard) << "written past the room";
        listed_total += expected.size();
      }
  EXPECT_GT(listed_total, 1000u);
}

TEST(NeighbourList, CandidateRangesListExactlyTheSlotsInReach2D) {
  check_candidate_ranges<2>();
}
TEST(NeighbourList, CandidateRangesListExactlyTheSlotsInReach3D) {
  check_candidate_ranges<3>();
}

TEST(NeighbourList, SparseDomainStaysLinear) {
  // Two clusters far apart: the cell count is capped, pairs still exact.
  Particles<2> p = random_particles<2>(200, 0.01, 5e-4, 5e-4, 9);
  for (std::size_t i = 0; i < 100; ++i) p.x[i] += Vec<2>(1000.0, 1000.0);
  NeighbourList<2> nl(1e-4);
  nl.build(p, {});
  EXPECT_EQ(listed(p, nl), brute_force(p, 1e-4));
}

TEST(NeighbourList, WallCandidates) {
  Particles<2> p = random_particles<2>(500, 0.02, 5e-4, 1e-3, 3);
  std::vector<Wall<2>> walls{Wall<2>(Vec<2>(0, 0.01), {Vec<2>(0.02, 0)}, "mid")};
  NeighbourList<2> nl(2e-4);
  nl.build(p, walls);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const bool near = walls[0].distance(p.x[i]) < p.radius[i] + 2e-4;
    EXPECT_EQ(nl.wall_begin[i + 1] - nl.wall_begin[i], near ? 1u : 0u);
  }
}

// The force pass visits only a block's working rows: they must be exactly the rows that list a
// pair or a wall, ascending, and together the blocks' rows. A loose gas (most grains alone) and
// a wall across the box, so that rows with walls only, pairs only, both and neither all occur.
TEST(ForceBlocks, WorkingRowsAreTheRowsThatListAPairOrAWall) {
  Particles<2> p = random_particles<2>(2000, 0.2, 5e-4, 1e-3, 7);
  std::vector<Wall<2>> walls{Wall<2>(Vec<2>(0, 0.1), {Vec<2>(0.2, 0)}, "mid")};
  NeighbourList<2> nl(2e-4);
  nl.build(p, walls);
  ForceBlocks blocks;
  blocks.build(p.size(), nl.first, nl.second, nl.wall_begin);
  std::size_t walls_only = 0, pairs_only = 0, idle = 0, working = 0;
  for (std::uint32_t b = 0; b < blocks.blocks(); ++b) {
    std::vector<std::uint32_t> expected;
    for (std::uint32_t i = blocks.rows_begin(b); i < blocks.rows_end(b); ++i) {
      const bool pairs = blocks.row_begin(i + 1) > blocks.row_begin(i);
      const bool near_wall = nl.wall_begin[i + 1] > nl.wall_begin[i];
      walls_only += near_wall && !pairs;
      pairs_only += pairs && !near_wall;
      idle += !pairs && !near_wall;
      if (pairs || near_wall) expected.push_back(i);
    }
    std::vector<std::uint32_t> got;
    for (auto k = blocks.working_begin(b); k < blocks.working_begin(b + 1); ++k)
      got.push_back(blocks.working_row(k));
    EXPECT_EQ(got, expected) << "block " << b;
    working += got.size();
  }
  EXPECT_EQ(blocks.working_begin(blocks.blocks()), working);
  EXPECT_GT(walls_only, 0u);
  EXPECT_GT(pairs_only, 0u);
  EXPECT_GT(idle, p.size() / 2) << "the gas should leave most rows with nothing listed";
}

// The block accumulation of force_blocks.hpp against a direct sum: pair q adds (q + 1) to its
// first particle and subtracts it from its second. Integers below 2^53 add exactly in doubles,
// so the two sums must agree exactly whatever the order.
TEST(ForceBlocks, SlicesReproduceTheDirectSum) {
  // Seeds 1-3 in a square box; seed 4 in a strip 8 times wider than high, whose long cell rows
  // make the blocks longer than the minimum (the buffer must still stay near the particle count).
  for (unsigned seed = 1; seed <= 4; ++seed) {
    Particles<2> p = random_particles<2>(3000, 0.06, 2e-4, 2e-3, seed);
    if (seed == 4)
      for (auto& x : p.x) x = Vec<2>(8 * x.x(), 0.25 * x.y());
    NeighbourList<2> nl(2e-4);
    nl.build(p, {});
    ForceBlocks blocks;
    blocks.build(p.size(), nl.first, nl.second, nl.wall_begin);
    ASSERT_GT(blocks.blocks(), seed == 4 ? 2u : 10u);
    EXPECT_LT(blocks.buffer_size(), 3 * p.size()) << "seed " << seed;
    if (seed == 4) {
      EXPECT_GT(blocks.rows_end(0), ForceBlocks::kMinRowsPerBlock);
    }
    std::vector<double> direct(p.size(), 0.0), buffer(blocks.buffer_size(), 0.0);
    for (std::size_t q = 0; q < nl.first.size(); ++q) {
      direct[nl.first[q]] += static_cast<double>(q + 1);
      direct[nl.second[q]] -= static_cast<double>(q + 1);
    }
    for (std::uint32_t b = 0; b < blocks.blocks(); ++b) {
      const std::uint32_t lo = blocks.first_particle(b);
      for (std::uint32_t i = blocks.rows_begin(b); i < blocks.rows_end(b); ++i)
        for (std::uint32_t q = blocks.row_begin(i); q < blocks.row_begin(i + 1); ++q) {
          ASSERT_EQ(nl.first[q], i);
          const std::uint32_t j = nl.second[q];
          ASSERT_LT(j - lo, blocks.slice_size(b)) << "pair outside its block's slice";
          buffer[blocks.offset(b) + (i - lo)] += static_cast<double>(q + 1);
          buffer[blocks.offset(b) + (j - lo)] -= static_cast<double>(q + 1);
        }
    }
    for (std::size_t k = 0; k < p.size(); ++k) {
      double sum = 0.0;
      for (auto c = blocks.cover_begin(k); c < blocks.cover_begin(k + 1); ++c)
        sum += buffer[blocks.cover(c)];
      ASSERT_EQ(sum, direct[k]) << "particle " << k << ", seed " << seed;
    }
    // The fused step integrates a particle once the blocks up to its own are done, and defers
    // those below reach_before(b0) of a thread's first block b0. That needs: no pair of a block
    // at or after b reads a particle before block b, and every particle a block before b reaches
    // lies below reach_before(b).
    for (std::uint32_t b = 0; b < blocks.blocks(); ++b) {
      std::uint32_t reach = 0;
      for (std::uint32_t e = 0; e < b; ++e)
        for (auto q = blocks.row_begin(blocks.rows_begin(e));
             q < blocks.row_begin(blocks.rows_end(e)); ++q)
          reach = std::max(reach, nl.second[q] + 1);
      EXPECT_GE(blocks.reach_before(b), reach) << "block " << b << ", seed " << seed;
      for (auto q = blocks.row_begin(blocks.rows_begin(b)); q < nl.first.size(); ++q)
        ASSERT_GE(nl.second[q], blocks.rows_begin(b)) << "a later pair reads an earlier block";
    }
  }
}

// The per-particle pass finds a particle's entries by arithmetic where simple_cover says it
// may: they must be the general cover list's, in its order. Seed 4's strip and a tiny box, whose
// pairs span more than a block, check that the general list is used where the arithmetic fails.
TEST(ForceBlocks, SimpleCoverIsTheCoverList) {
  std::size_t simple_blocks = 0, general_blocks = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    Particles<2> p = random_particles<2>(3000, 0.06, 2e-4, 2e-3, seed);
    if (seed == 4)
      for (auto& x : p.x) x = Vec<2>(8 * x.x(), 0.25 * x.y());
    if (seed == 5)  // dense enough that the blocks are the minimum length but pairs span more
      for (auto& x : p.x) x = Vec<2>(40 * x.x(), 0.05 * x.y());
    NeighbourList<2> nl(2e-4);
    nl.build(p, {});
    ForceBlocks blocks;
    blocks.build(p.size(), nl.first, nl.second, nl.wall_begin);
    for (std::uint32_t b = 0; b < blocks.blocks(); ++b) {
      const ForceBlocks::Cover c = blocks.simple_cover(b);
      if (!c.simple) {
        ++general_blocks;
        continue;
      }
      ++simple_blocks;
      for (std::uint32_t k = blocks.rows_begin(b); k < blocks.rows_end(b); ++k) {
        std::vector<std::size_t> arithmetic;
        if (k < c.previous_reach) arithmetic.push_back(c.previous_offset + k);
        arithmetic.push_back(c.own_offset + k);
        std::vector<std::size_t> listed;
        for (auto e = blocks.cover_begin(k); e < blocks.cover_begin(k + 1); ++e)
          listed.push_back(blocks.cover(e));
        ASSERT_EQ(arithmetic, listed) << "particle " << k << ", block " << b << ", seed " << seed;
      }
    }
  }
  EXPECT_GT(simple_blocks, 50u);
  EXPECT_GT(general_blocks, 0u) << "no configuration exercised the general list";
}

TEST(ForceBlocks, ThreadRunsTileTheBlocksAndBalanceTheContacts) {
  // Half the grains packed tight (many contacts), half loose: the runs planned for 1-4 threads
  // are contiguous, cover every block once, and hold equal shares of the work (touching pairs
  // plus particles) to within the largest block's. Before any force pass the listed pairs
  // stand in for the touching ones.
  Particles<2> p = random_particles<2>(3000, 0.06, 1e-3, 1e-3, 4);
  for (std::size_t i = 0; i < 1500; ++i) p.x[i] *= 0.35;
  NeighbourList<2> nl(2e-4);
  nl.build(p, {});
  ForceBlocks blocks;
  blocks.build(p.size(), nl.first, nl.second, nl.wall_begin);
  std::vector<double> work(blocks.blocks());
  double total = 0, largest = 0;
  for (std::uint32_t b = 0; b < blocks.blocks(); ++b) {
    const auto r0 = blocks.rows_begin(b), r1 = blocks.rows_end(b);
    std::uint32_t touching = 0;
    for (auto q = blocks.row_begin(r0); q < blocks.row_begin(r1); ++q) {
      const double cut = p.radius[nl.first[q]] + p.radius[nl.second[q]];
      touching += (p.x[nl.first[q]] - p.x[nl.second[q]]).squaredNorm() < cut * cut;
    }
    blocks.set_touching(b, touching);
    work[b] = touching + (r1 - r0);
    total += work[b];
    largest = std::max(largest, work[b]);
  }
  for (int threads = 1; threads <= 4; ++threads) {
    blocks.plan(threads);
    std::uint32_t next = 0;
    for (int t = 0; t < threads; ++t) {
      const auto [b0, b1] = blocks.range(t, threads);
      EXPECT_EQ(b0, next) << threads << " threads, thread " << t;
      double w = 0;
      for (auto b = b0; b < b1; ++b) w += work[b];
      EXPECT_NEAR(w, total / threads, largest) << threads << " threads, thread " << t;
      next = b1;
    }
    EXPECT_EQ(next, blocks.blocks());
    // A team other than the planned one gets an even split that still tiles the blocks.
    const auto [c0, c1] = blocks.range(threads, threads + 1);
    EXPECT_EQ(c1, blocks.blocks());
    EXPECT_LE(c0, c1);
  }
}

// A plan weighted by thread speed gives each thread its share of the work (touching pairs plus
// particles), to within one block, and the runs still tile the blocks in order.
TEST(ForceBlocks, PlanSharesWorkBySpeed) {
  Particles<2> p = random_particles<2>(3000, 0.06, 2e-4, 2e-3, 1);
  NeighbourList<2> nl(2e-4);
  nl.build(p, {});
  ForceBlocks blocks;
  blocks.build(p.size(), nl.first, nl.second, nl.wall_begin);
  ASSERT_GT(blocks.blocks(), 10u);
  double largest_block = 0;
  for (std::uint32_t b = 0; b < blocks.blocks(); ++b) {
    const double pairs =
        blocks.row_begin(blocks.rows_end(b)) - blocks.row_begin(blocks.rows_begin(b));
    largest_block = std::max(largest_block, pairs + (blocks.rows_end(b) - blocks.rows_begin(b)));
  }
  for (const std::vector<double>& speed :
       {std::vector<double>{}, {1.0, 1.0}, {3.0, 1.0}, {1.0, 2.5}, {2.0, 1.0, 1.0}}) {
    const int threads = speed.empty() ? 2 : static_cast<int>(speed.size());
    blocks.plan(threads, speed);
    double total = 0, speed_sum = 0;
    for (int t = 0; t < threads; ++t) {
      total += blocks.planned_work(t);
      speed_sum += speed.empty() ? 1.0 : speed[static_cast<std::size_t>(t)];
    }
    std::uint32_t next = 0;
    for (int t = 0; t < threads; ++t) {
      const auto [b0, b1] = blocks.range(t, threads);
      EXPECT_EQ(b0, next);
      next = b1;
      const double want =
          total * (speed.empty() ? 1.0 : speed[static_cast<std::size_t>(t)]) / speed_sum;
      EXPECT_NEAR(blocks.planned_work(t), want, largest_block) << "thread " << t;
    }
    EXPECT_EQ(next, blocks.blocks());
  }
}
