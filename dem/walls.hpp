// Flat wall patches: a segment in 2D, a rectangle in 3D (origin plus D-1 orthogonal edges). The
// closest point clamps onto the patch, so its edges and corners (the rims of an exit) act as
// contacts too. A wall has infinite mass and radius: its contacts use the pair law through
// effective_pair() with inverse mass and inverse radius 0.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "dem/vec.hpp"

namespace granflow {

template <int D>
struct Wall {
  Vec<D> origin;
  std::array<Vec<D>, D - 1> edges;
  std::string label;

  Wall(const Vec<D>& o, const std::array<Vec<D>, D - 1>& e, std::string name)
      : origin(o), edges(e), label(std::move(name)) {
    for (int a = 0; a < D - 1; ++a) {
      const double len2 = edges[a].squaredNorm();
      if (!(len2 > 0.0)) throw std::invalid_argument("wall '" + label + "': zero-length edge");
      inv_len2_[a] = 1.0 / len2;
      for (int b = a + 1; b < D - 1; ++b) {
        if (std::abs(edges[a].dot(edges[b])) > 1e-12 * std::sqrt(len2 * edges[b].squaredNorm()))
          throw std::invalid_argument("wall '" + label + "': edges must be orthogonal");
      }
    }
  }

  Vec<D> closest_point(const Vec<D>& p) const {
    Vec<D> c = origin;
    const Vec<D> d = p - origin;
    for (int a = 0; a < D - 1; ++a) {
      const double s = std::clamp(d.dot(edges[a]) * inv_len2_[a], 0.0, 1.0);
      c += s * edges[a];
    }
    return c;
  }

  double squared_distance(const Vec<D>& p) const { return (p - closest_point(p)).squaredNorm(); }
  double distance(const Vec<D>& p) const { return std::sqrt(squared_distance(p)); }

 private:
  std::array<double, D - 1> inv_len2_{};
};

}  // namespace granflow
