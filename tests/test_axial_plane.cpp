// A tube's axial plane (coarsegrain/axial_plane.hpp) against the azimuthal average done by
// quadrature: a ring of grains about the axis, coarse-grained in 3D with a Gaussian kernel, has
// the mean number density (N / 2 pi) int_0^2pi phi(r^2 + r0^2 - 2 r r0 cos a + (y - y0)^2) da at
// (r, y), averaged here over each annulus by a second quadrature; the ring's grains all fall at
// the same speed and turn about the axis at the same angular speed, so v_y is exact, v_theta is
// the ring's own (less the spread of directions within the kernel) and v_r vanishes; the grains
// counted over the annuli are all of them.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "coarsegrain/axial_plane.hpp"
#include "coarsegrain/frame.hpp"
#include "tests/max_counting_nan.hpp"

using granflow::test_util::max_counting_nan;

using namespace granflow::cg;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double W = 7e-3, r_ring = 2e-3, y_ring = 3e-3, omega = 50.0, fall = 1.5;  // m, rad/s, m/s
constexpr int kGrains = 720;

CgResult ring_fields(const Kernel& k) {
  Frame f;
  f.dim = 3;
  f.box_lo = {0, 0, 0};
  f.box_hi = {W, 6e-3, W};
  for (int i = 0; i < kGrains; ++i) {
    const double a = 2 * kPi * i / kGrains;
    f.x.insert(f.x.end(), {W / 2 + r_ring * std::cos(a), y_ring, W / 2 + r_ring * std::sin(a)});
    f.v.insert(f.v.end(), {-omega * r_ring * std::sin(a), -fall, omega * r_ring * std::cos(a)});
    f.radius.push_back(0.1e-3);
    f.mass.push_back(1e-8);
    f.id.push_back(i);
  }
  Grid g;
  g.dim = 3;
  g.lo = {0, 0, 0};
  g.hi = {W, 6e-3, W};
  g.n = {70, 60, 70};  // 0.1 mm spacing
  MemoryTrajectory r({f});
  return coarse_grain(r, g, k, {});
}

double ring_density(const Kernel& k, double r, double y) {
  const int steps = 4000;
  double sum = 0;
  for (int s = 0; s < steps; ++s) {
    const double a = 2 * kPi * (s + 0.5) / steps;
    sum += k(r * r + r_ring * r_ring - 2 * r * r_ring * std::cos(a) + (y - y_ring) * (y - y_ring));
  }
  return kGrains * sum / steps;  // (N / 2 pi) times the integral over a
}
}  // namespace

TEST(AxialPlane, ARingAboutTheAxisAgainstTheAzimuthalQuadrature) {
  const Kernel k = Kernel::make("gaussian", 0.3e-3, 3);
  const CgResult res = ring_fields(k);
  const double dr = 0.1e-3;
  const AxialPlaneFields a = axial_plane(res, W / 2, W / 2, W / 2, dr);
  ASSERT_EQ(a.n_r, 35);
  ASSERT_EQ(a.n_y, 60);
  const double peak = ring_density(k, r_ring, y_ring);
  double counted = 0, worst = 0;
  for (int j = 0; j < a.n_y; ++j)
    for (int b = 0; b < a.n_r; ++b) {
      const std::size_t c = static_cast<std::size_t>(j) * a.n_r + b;
      ASSERT_GT(a.points[b], 0);
      // The annulus' area average of the quadrature, over 20 radii.
      double num = 0, den = 0;
      for (int s = 0; s < 20; ++s) {
        const double r = (b + (s + 0.5) / 20) * dr;
        num += r * ring_density(k, r, a.y_m[j]);
        den += r;
      }
      worst = max_counting_nan(worst, std::abs(a.number_density[c] - num / den));
      counted += a.number_density[c] * kPi * (2 * b + 1) * dr * dr * (6e-3 / a.n_y);
      if (a.number_density[c] > 0.3 * peak) {
        EXPECT_NEAR(a.velocity[3 * c + 1], -fall, 1e-9) << "v_y at r = " << a.r_m[b];
        EXPECT_NEAR(a.velocity[3 * c + 2], omega * r_ring, 0.02 * omega * r_ring) << "v_theta";
        EXPECT_NEAR(a.velocity[3 * c + 0], 0.0, 0.02 * omega * r_ring) << "v_r";
        // The only spread within an annulus: the directions of the ring's velocities.
        EXPECT_NEAR(a.speed[c], std::hypot(fall, omega * r_ring), 0.02 * fall);
      }
    }
  // The grid's points sample each annulus unevenly in r (dr / w = 1/3): 1.4% of the peak at
  // worst, measured; allowed 2%. The count over the annuli: 0.9991 of the ring, allowed 0.5%.
  EXPECT_LT(worst, 0.02 * peak);
  EXPECT_NEAR(counted / kGrains, 1.0, 0.005);
  // Bad requests name what is wrong.
  EXPECT_THROW(axial_plane(res, W / 2, W / 2, W / 2, 0.05e-3), std::invalid_argument);
  EXPECT_THROW(axial_plane(res, W / 2, W / 2, 0.0, dr), std::invalid_argument);
}
