// The tangential springs of the current contacts, for a law with history (Cundall-Strack): one
// per listed pair and one per wall entry, carried across list rebuilds by particle ids. A law
// without history gets the empty store, which holds nothing and does nothing, so its scenes
// carry no per-contact memory and no rebuild bookkeeping (chosen by the law's has_history).
#pragma once

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

#include "dem/neighbour_list.hpp"
#include "dem/particles.hpp"
#include "dem/state_archive.hpp"

namespace granflow {

template <int D, bool kEnabled>
class ContactHistory;

template <int D>
class ContactHistory<D, true> {
 public:
  // Springs keyed by particle ids while the lists are rebuilt (indices change on re-ordering).
  struct Saved {
    std::vector<std::pair<std::uint64_t, Vec<D>>> pairs, walls;
  };

  // Listed pair q's spring, as seen from its first particle; wall entry e's spring.
  Vec<D>& pair(std::size_t q) { return pair_[q]; }
  const Vec<D>& pair(std::size_t q) const { return pair_[q]; }
  Vec<D>& wall(std::size_t e) { return wall_[e]; }
  const Vec<D>& wall(std::size_t e) const { return wall_[e]; }

  // Before a rebuild, from the lists as they were built: a pair's spring is stored as seen from
  // the particle with the smaller id, and only springs that are stretched.
  Saved save(const NeighbourList<D>& nl) const {
    Saved s;
    for (std::size_t q = 0; q < pair_.size() && q < nl.first.size(); ++q) {
      if (pair_[q].squaredNorm() == 0.0) continue;
      const auto a = ids_at_build_[nl.first[q]], b = ids_at_build_[nl.second[q]];
      s.pairs.emplace_back(a < b ? key(a, b) : key(b, a), a < b ? pair_[q] : Vec<D>(-pair_[q]));
    }
    for (std::size_t i = 0; i + 1 < nl.wall_begin.size(); ++i)
      for (auto e = nl.wall_begin[i]; e < nl.wall_begin[i + 1]; ++e)
        if (e < wall_.size() && wall_[e].squaredNorm() != 0.0)
          s.walls.emplace_back(key(ids_at_build_[i], nl.wall_entry[e]), wall_[e]);
    const auto by_key = [](const auto& l, const auto& r) { return l.first < r.first; };
    std::sort(s.pairs.begin(), s.pairs.end(), by_key);
    std::sort(s.walls.begin(), s.walls.end(), by_key);
    return s;
  }

  // After the rebuild: every listed contact gets its saved spring, the others start unstretched.
  void restore(const Saved& s, const NeighbourList<D>& nl, const std::vector<std::int64_t>& ids) {
    auto find = [](const auto& table, std::uint64_t k) -> const Vec<D>* {
      auto it = std::lower_bound(table.begin(), table.end(), k,
                                 [](const auto& e, std::uint64_t x) { return e.first < x; });
      return (it != table.end() && it->first == k) ? &it->second : nullptr;
    };
    pair_.assign(nl.first.size(), Vec<D>::Zero());
    for (std::size_t q = 0; q < nl.first.size(); ++q) {
      const auto a = ids[nl.first[q]], b = ids[nl.second[q]];
      if (const Vec<D>* h = find(s.pairs, a < b ? key(a, b) : key(b, a)))
        pair_[q] = a < b ? *h : Vec<D>(-*h);
    }
    wall_.assign(nl.wall_entry.size(), Vec<D>::Zero());
    for (std::size_t i = 0; i < ids.size(); ++i)
      for (auto e = nl.wall_begin[i]; e < nl.wall_begin[i + 1]; ++e)
        if (const Vec<D>* h = find(s.walls, key(ids[i], nl.wall_entry[e]))) wall_[e] = *h;
    ids_at_build_ = ids;
  }

  void visit_state(StateArchive& a) {
    a.items("sim.pair_hist", pair_);
    a.items("sim.wall_hist", wall_);
    a.items("sim.p_id_at_build", ids_at_build_);
  }

 private:
  static std::uint64_t key(std::int64_t a, std::int64_t b) {
    return (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b);
  }
  std::vector<Vec<D>> pair_, wall_;
  std::vector<std::int64_t> ids_at_build_;  // which particle each index held at the last build
};

template <int D>
class ContactHistory<D, false> {
 public:
  struct Saved {};
  Saved save(const NeighbourList<D>&) const { return {}; }
  void restore(const Saved&, const NeighbourList<D>&, const std::vector<std::int64_t>&) {}
  void visit_state(StateArchive&) {}
};

}  // namespace granflow
