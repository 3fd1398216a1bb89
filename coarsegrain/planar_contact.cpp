#include "coarsegrain/planar_contact.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "coarsegrain/erf_polynomial.hpp"
#include "io/cpu_features.hpp"

namespace granflow::cg::detail {

namespace {

// Over the box of grid points the signed distance t from the branch's line and the foot s* of
// the point on it are linear in the indices, t = t00 + i dt + j dt_row and s* = s00 + i ds +
// j ds_row, so exp(-a t^2) is exp of a quadratic in them and follows rows and columns by
// products: e(i+1, j) = e(i, j) r(i, j), r(i+1, j) = r(i, j) q; e(i, j+1) = e(i, j) v(i, j),
// v(i, j+1) = v(i, j) q_row, v(i+1, j) = v(i, j) rho, r(i, j+1) = r(i, j) rho (six
// exponentials a contact). Per point psi = prefactor e (erf(x2) - erf(x1)) over the chord of
// the cutoff circle on the branch; outside the cutoff the chord is empty, both erf arguments
// are equal and psi is exactly zero, so nothing branches on the point.
struct Box {
  int n = 0, rows = 0;
  double kk = 0, prefactor = 0, c2 = 0, inv_l = 0;
  double dt = 0, ds = 0, dt_row = 0, ds_row = 0, t00 = 0, s00 = 0;
  double q = 0, q_row = 0, rho = 0, e00 = 0, v00 = 0, r00 = 0;
};

// False when the box is too many widths across for the products to stay within the doubles'
// range. Each factor a point of the box uses is e at a point of the box, a ratio of two such or
// a ratio of two such ratios, so lies within exp(+-2 a t_max^2), t_max the largest |t| over
// the box (at a corner, t being linear); the others fall on the rows' padding or past the last
// row and are never read.
bool set_up(const Grid& g, const Kernel& k, const double* ctr, const double* b, int ix0, int ix1,
            int jy0, int jy1, Box& x) {
  const double l2 = b[0] * b[0] + b[1] * b[1], l = std::sqrt(l2), inv_l2 = 1 / l2, a = k.inv_2w2;
  x.n = ix1 - ix0 + 1;
  x.rows = jy1 - jy0 + 1;
  x.inv_l = 1 / l;
  x.kk = l / (std::sqrt(2.0) * k.width_m);
  x.prefactor = k.norm * std::sqrt(M_PI) / (2 * x.kk);
  x.c2 = k.cutoff_m * k.cutoff_m;
  // t = (dx b_y - dy b_x) / l and s* = -(dx b_x + dy b_y) / l^2 step by these along x and y.
  x.dt = g.h(0) * b[1] * x.inv_l;
  x.ds = -g.h(0) * b[0] * inv_l2;
  x.dt_row = -g.h(1) * b[0] * x.inv_l;
  x.ds_row = -g.h(1) * b[1] * inv_l2;
  const double dx0 = g.coord(0, ix0) - ctr[0], dy0 = g.coord(1, jy0) - ctr[1];
  x.t00 = (dx0 * b[1] - dy0 * b[0]) * x.inv_l;
  x.s00 = -(dx0 * b[0] + dy0 * b[1]) * inv_l2;
  const double t_max =
      std::max(std::max(std::abs(x.t00), std::abs(x.t00 + (x.n - 1) * x.dt)),
               std::max(std::abs(x.t00 + (x.rows - 1) * x.dt_row),
                        std::abs(x.t00 + (x.n - 1) * x.dt + (x.rows - 1) * x.dt_row)));
  if (!(2 * a * t_max * t_max < 700)) return false;
  x.q = std::exp(-2 * a * x.dt * x.dt);
  x.q_row = std::exp(-2 * a * x.dt_row * x.dt_row);
  x.rho = std::exp(-2 * a * x.dt_row * x.dt);
  x.e00 = std::exp(-a * x.t00 * x.t00);
  x.v00 = std::exp(-a * (2 * x.t00 * x.dt_row + x.dt_row * x.dt_row));
  x.r00 = std::exp(-a * (2 * x.t00 * x.dt + x.dt * x.dt));
  return true;
}

// x^W for W a power of two, by squaring.
template <int W>
double power(double x) {
  for (int k = 1; k < W; k *= 2) x *= x;
  return x;
}

// A row's first vector of W lanes (points 0 to W-1 of row 0): e and v there, and the ratio
// that moves e a whole vector (W points) along the row, e(m+W)/e(m) = r(m) ... r(m+W-1),
// which itself gains q^(W^2) a vector and rho^W a row.
template <int W>
struct Lanes {
  alignas(64) double e[W], v[W], step[W];
  double step_gain = 0, step_row_gain = 0;
};
template <int W>
Lanes<W> first_lanes(const Box& x) {
  Lanes<W> s;
  double e = x.e00, r = x.r00, v = x.v00, step = 1;
  for (int m = 0; m < W; ++m) {
    s.e[m] = e;
    s.v[m] = v;
    step *= r;
    e *= r;
    r *= x.q;
    v *= x.rho;
  }
  const double q_w = power<W>(x.q);
  for (int m = 0; m < W; ++m) {
    s.step[m] = step;
    step *= q_w;
  }
  s.step_gain = power<W>(q_w);
  s.step_row_gain = power<W>(x.rho);
  return s;
}

// psi row by row into rows of `stride` values, point by point.
void psi_scalar(const Box& x, double* psi, int stride) {
  double e_first = x.e00, v_first = x.v00, r_first = x.r00;
  for (int j = 0; j < x.rows; ++j) {
    double e = e_first, r = r_first;
    const double t0 = x.t00 + j * x.dt_row, s0 = x.s00 + j * x.ds_row;
    double* const pj = psi + static_cast<std::size_t>(j) * static_cast<std::size_t>(stride);
    for (int i = 0; i < x.n; ++i) {
      const double t = t0 + i * x.dt, s = s0 + i * x.ds;
      const double half = std::sqrt(std::max(0.0, x.c2 - t * t)) * x.inv_l;
      const double s1 = std::max(0.0, s - half);
      const double s2 = std::max(s1, std::min(1.0, s + half));
      pj[i] = x.prefactor * e *
              (erf_polynomial::inside(x.kk * (s2 - s)) - erf_polynomial::inside(x.kk * (s1 - s)));
      e *= r;
      r *= x.q;
    }
    e_first *= v_first;
    v_first *= x.q_row;
    r_first *= x.rho;
  }
}

#ifdef GRANFLOW_ERF_AVX2
// The same, four points a vector: t, s* and the exponentials stay in registers and step a
// vector at a time (bench/README.md, "Contact stress: erf as a polynomial").
void psi_avx2(const Box& x, double* psi, int stride) {
  const Lanes<4> start = first_lanes<4>(x);
  __m256d e_row = _mm256_load_pd(start.e), v_row = _mm256_load_pd(start.v),
          step_row = _mm256_load_pd(start.step);
  const __m256d step_gain = _mm256_set1_pd(start.step_gain),
                step_row_gain = _mm256_set1_pd(start.step_row_gain),
                q_row = _mm256_set1_pd(x.q_row), lane = _mm256_set_pd(3, 2, 1, 0),
                dt = _mm256_set1_pd(x.dt), ds = _mm256_set1_pd(x.ds),
                dt4 = _mm256_set1_pd(4 * x.dt), ds4 = _mm256_set1_pd(4 * x.ds),
                c2 = _mm256_set1_pd(x.c2), inv_l = _mm256_set1_pd(x.inv_l),
                zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), kk = _mm256_set1_pd(x.kk),
                prefactor = _mm256_set1_pd(x.prefactor);
  for (int j = 0; j < x.rows; ++j) {
    __m256d t = _mm256_fmadd_pd(lane, dt, _mm256_set1_pd(x.t00 + j * x.dt_row));
    __m256d s = _mm256_fmadd_pd(lane, ds, _mm256_set1_pd(x.s00 + j * x.ds_row));
    __m256d e = e_row, step = step_row;
    double* const pj = psi + static_cast<std::size_t>(j) * static_cast<std::size_t>(stride);
    for (int i = 0; i < x.n; i += 4) {
      const __m256d half =
          _mm256_mul_pd(_mm256_sqrt_pd(_mm256_max_pd(zero, _mm256_fnmadd_pd(t, t, c2))), inv_l);
      const __m256d s1 = _mm256_max_pd(zero, _mm256_sub_pd(s, half));
      const __m256d s2 = _mm256_max_pd(s1, _mm256_min_pd(one, _mm256_add_pd(s, half)));
      const __m256d x1 = _mm256_mul_pd(kk, _mm256_sub_pd(s1, s)),
                    x2 = _mm256_mul_pd(kk, _mm256_sub_pd(s2, s));
      _mm256_storeu_pd(
          pj + i, _mm256_mul_pd(_mm256_mul_pd(prefactor, e), erf_polynomial::difference4(x2, x1)));
      t = _mm256_add_pd(t, dt4);
      s = _mm256_add_pd(s, ds4);
      e = _mm256_mul_pd(e, step);
      step = _mm256_mul_pd(step, step_gain);
    }
    e_row = _mm256_mul_pd(e_row, v_row);
    v_row = _mm256_mul_pd(v_row, q_row);
    step_row = _mm256_mul_pd(step_row, step_row_gain);
  }
}

// GCC 12's own AVX-512 header warns of an uninitialised value in _mm512_max_pd and others (its
// _mm512_undefined_pd; GCC bug 105593, fixed in GCC 13): not this code's.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
// Eight points a vector: a row of the paper's grid and 1 mm Gaussian (6 to 8 points) is one
// vector, and such rows go two at a time, their chains interleaved; 1.5x faster than four a
// vector on the AMD EPYC here (bench/README.md, "Contact stress: erf as a polynomial").
struct Constants8 {
  __m512d zero, one, c2, inv_l, kk;
};
[[gnu::target("avx512f")]] inline void chord_arguments8(const Constants8& k, __m512d t, __m512d s,
                                                        __m512d& x1, __m512d& x2) {
  const __m512d half =
      _mm512_mul_pd(_mm512_sqrt_pd(_mm512_max_pd(k.zero, _mm512_fnmadd_pd(t, t, k.c2))), k.inv_l);
  const __m512d s1 = _mm512_max_pd(k.zero, _mm512_sub_pd(s, half));
  const __m512d s2 = _mm512_max_pd(s1, _mm512_min_pd(k.one, _mm512_add_pd(s, half)));
  x1 = _mm512_mul_pd(k.kk, _mm512_sub_pd(s1, s));
  x2 = _mm512_mul_pd(k.kk, _mm512_sub_pd(s2, s));
}

[[gnu::target("avx512f")]] void psi_avx512(const Box& x, double* psi, int stride) {
  const Lanes<8> start = first_lanes<8>(x);
  __m512d e_row = _mm512_load_pd(start.e), v_row = _mm512_load_pd(start.v),
          step_row = _mm512_load_pd(start.step);
  const Constants8 k{_mm512_setzero_pd(), _mm512_set1_pd(1.0), _mm512_set1_pd(x.c2),
                     _mm512_set1_pd(x.inv_l), _mm512_set1_pd(x.kk)};
  const __m512d step_gain = _mm512_set1_pd(start.step_gain),
                step_row_gain = _mm512_set1_pd(start.step_row_gain),
                q_row = _mm512_set1_pd(x.q_row), lane = _mm512_set_pd(7, 6, 5, 4, 3, 2, 1, 0),
                dt = _mm512_set1_pd(x.dt), ds = _mm512_set1_pd(x.ds),
                dt_row = _mm512_set1_pd(x.dt_row), ds_row = _mm512_set1_pd(x.ds_row),
                dt8 = _mm512_set1_pd(8 * x.dt), ds8 = _mm512_set1_pd(8 * x.ds),
                prefactor = _mm512_set1_pd(x.prefactor);
  int j = 0;
  // Rows of one vector (n <= 8, the paper's grid) two at a time: rows j and j + 1 with their
  // four erf chains interleaved, e of row j + 1 as e_row v_row and of row j + 2 as e_next v_next
  // (the Gaussian's ratio between rows, v, itself steps by q_row). A row of one vector never
  // steps along itself, so step_row is not advanced here: the loop below takes an odd last row,
  // whose one vector needs no step.
  if (x.n <= 8) {
    for (; j + 2 <= x.rows; j += 2) {
      __m512d x1a, x2a, x1b, x2b, da, db;
      const __m512d ta = _mm512_fmadd_pd(lane, dt, _mm512_set1_pd(x.t00 + j * x.dt_row)),
                    sa = _mm512_fmadd_pd(lane, ds, _mm512_set1_pd(x.s00 + j * x.ds_row));
      chord_arguments8(k, ta, sa, x1a, x2a);
      chord_arguments8(k, _mm512_add_pd(ta, dt_row), _mm512_add_pd(sa, ds_row), x1b, x2b);
      erf_polynomial::difference8x2(x2a, x1a, x2b, x1b, da, db);
      const __m512d e_next = _mm512_mul_pd(e_row, v_row), v_next = _mm512_mul_pd(v_row, q_row);
      double* const pj = psi + static_cast<std::size_t>(j) * static_cast<std::size_t>(stride);
      _mm512_storeu_pd(pj, _mm512_mul_pd(_mm512_mul_pd(prefactor, e_row), da));
      _mm512_storeu_pd(pj + stride, _mm512_mul_pd(_mm512_mul_pd(prefactor, e_next), db));
      e_row = _mm512_mul_pd(e_next, v_next);
      v_row = _mm512_mul_pd(v_next, q_row);
    }
  }
  for (; j < x.rows; ++j) {
    __m512d t = _mm512_fmadd_pd(lane, dt, _mm512_set1_pd(x.t00 + j * x.dt_row)),
            s = _mm512_fmadd_pd(lane, ds, _mm512_set1_pd(x.s00 + j * x.ds_row)), x1, x2;
    __m512d e = e_row, step = step_row;
    double* const pj = psi + static_cast<std::size_t>(j) * static_cast<std::size_t>(stride);
    for (int i = 0; i < x.n; i += 8) {
      chord_arguments8(k, t, s, x1, x2);
      _mm512_storeu_pd(
          pj + i, _mm512_mul_pd(_mm512_mul_pd(prefactor, e), erf_polynomial::difference8(x2, x1)));
      t = _mm512_add_pd(t, dt8);
      s = _mm512_add_pd(s, ds8);
      e = _mm512_mul_pd(e, step);
      step = _mm512_mul_pd(step, step_gain);
    }
    e_row = _mm512_mul_pd(e_row, v_row);
    v_row = _mm512_mul_pd(v_row, q_row);
    step_row = _mm512_mul_pd(step_row, step_row_gain);
  }
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

// f (x) b psi added to the grid, a row at a time.
void add_to_grid(const Grid& g, const double* fo, const double* b, int ix0, int jy0, int n,
                 int rows, const double* psi, int stride, double* contact) {
  const double fb[4] = {fo[0] * b[0], fo[0] * b[1], fo[1] * b[0], fo[1] * b[1]};
  for (int j = 0; j < rows; ++j) {
    double* const row = contact + 4 * g.index(ix0, jy0 + j, 0);
    const double* const pj = psi + static_cast<std::size_t>(j) * static_cast<std::size_t>(stride);
#ifdef GRANFLOW_ERF_AVX2
    // A point's four components are one vector (GCC's own vectorisation of the loop below took
    // 10% longer for the whole contact: bench/README.md).
    const __m256d v_fb = _mm256_loadu_pd(fb);
    for (int i = 0; i < n; ++i)
      _mm256_storeu_pd(row + 4 * i, _mm256_fmadd_pd(v_fb, _mm256_broadcast_sd(pj + i),
                                                    _mm256_loadu_pd(row + 4 * i)));
#else
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 4; ++c) row[4 * i + c] += fb[c] * pj[i];
#endif
  }
}

}  // namespace

PlanarContactPath widest_planar_contact_path() {
#ifdef GRANFLOW_ERF_AVX2
  return avx512_allowed() ? PlanarContactPath::avx512 : PlanarContactPath::avx2;
#else
  return PlanarContactPath::scalar;
#endif
}

const char* name(PlanarContactPath p) {
  return p == PlanarContactPath::avx512 ? "AVX-512"
         : p == PlanarContactPath::avx2 ? "AVX2"
                                        : "scalar";
}

bool planar_gaussian_contact(PlanarContactPath path, const Grid& g, const Kernel& k,
                             const double* ctr, const double* fo, const double* b, int ix0, int ix1,
                             int jy0, int jy1, double* contact, std::vector<double>& scratch) {
  Box x;
  if (!set_up(g, k, ctr, b, ix0, ix1, jy0, jy1, x)) return false;
  const int width = path == PlanarContactPath::avx512 ? 8 : path == PlanarContactPath::avx2 ? 4 : 1;
  const int stride = (x.n + width - 1) / width * width;  // rows padded to whole vectors
  const std::size_t need = static_cast<std::size_t>(x.rows) * static_cast<std::size_t>(stride);
  if (scratch.size() < need) scratch.resize(need);
  switch (path) {
#ifdef GRANFLOW_ERF_AVX2
    case PlanarContactPath::avx512:
      psi_avx512(x, scratch.data(), stride);
      break;
    case PlanarContactPath::avx2:
      psi_avx2(x, scratch.data(), stride);
      break;
#endif
    default:
      psi_scalar(x, scratch.data(), stride);
  }
  add_to_grid(g, fo, b, ix0, jy0, x.n, x.rows, scratch.data(), stride, contact);
  return true;
}

}  // namespace granflow::cg::detail
