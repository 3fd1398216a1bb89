// The cell-list neighbour search against brute force on random polydisperse configurations, in 2D
// and 3D, including after displacements below half the skin (no contact may be missed) and the
// rebuild trigger.
#include <gtest/gtest.h>

#include <random>
#include <set>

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
    // Incidence lists: every pair appears once for each of its particles.
    std::size_t total = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      for (auto k = nl.incident_begin[i]; k < nl.incident_begin[i + 1]; ++k) {
        const auto e = nl.incident[k];
        EXPECT_EQ((e & 1u) ? nl.second[e >> 1] : nl.first[e >> 1], i);
      }
      total += nl.incident_begin[i + 1] - nl.incident_begin[i];
    }
    EXPECT_EQ(total, 2 * nl.first.size());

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
