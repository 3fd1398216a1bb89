// Dimension-generic small vectors. Spin (angular velocity, torque) is a scalar in 2D (the z
// component) and a 3-vector in 3D, so the same contact code serves both.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace granflow {

template <int D>
using Vec = Eigen::Matrix<double, D, 1>;

template <int D>
struct SpinTraits;
template <>
struct SpinTraits<2> {
  using type = double;
  static constexpr int components = 1;
};
template <>
struct SpinTraits<3> {
  using type = Eigen::Vector3d;
  static constexpr int components = 3;
};
template <int D>
using Spin = typename SpinTraits<D>::type;

template <int D>
inline Spin<D> zero_spin() {
  if constexpr (D == 2) {
    return 0.0;
  } else {
    return Eigen::Vector3d::Zero();
  }
}

// a x b: a scalar (z component) in 2D.
inline double cross(const Vec<2>& a, const Vec<2>& b) {
  return a.x() * b.y() - a.y() * b.x();
}
inline Vec<3> cross(const Vec<3>& a, const Vec<3>& b) {
  return a.cross(b);
}
// omega x r for a 2D spin omega along z.
inline Vec<2> cross(double omega, const Vec<2>& r) {
  return {-omega * r.y(), omega * r.x()};
}

template <int D>
constexpr int spin_components() {
  return SpinTraits<D>::components;
}

// An array of vectors or spins as its doubles, component after component (Eigen's fixed-size
// vectors hold no padding), for loops the compiler vectorises over elements; null stays null.
template <int D>
double* doubles(Vec<D>* p) {
  static_assert(sizeof(Vec<D>) == D * sizeof(double));
  return p ? p->data() : nullptr;
}
template <int D>
const double* doubles(const Vec<D>* p) {
  return p ? p->data() : nullptr;
}
inline double* doubles(double* p) {
  return p;
}
inline const double* doubles(const double* p) {
  return p;
}

inline double squared_norm(double s) {
  return s * s;
}
inline double squared_norm(const Eigen::Vector3d& s) {
  return s.squaredNorm();
}
inline bool all_finite(double s) {
  return std::isfinite(s);
}
template <typename Derived>
inline bool all_finite(const Eigen::MatrixBase<Derived>& v) {
  return v.allFinite();
}

}  // namespace granflow
