#include "coarsegrain/fft_accumulator.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace granflow::cg {

FftAccumulator::FftAccumulator(const Grid& out, const Kernel& k, int refine)
    : out_(out), kernel_(k), refine_(refine), dim_(out.dim) {
  if (refine < 1 || refine % 2 == 0)
    throw std::invalid_argument("FFT refine factor must be odd and >= 1");
  // components: number, mass, volume, momentum (dim), flux (dim*dim)
  components_ = particle_components(dim_);
  for (int a = 0; a < 3; ++a) {
    if (a >= dim_) {
      fine_n_[a] = total_n_[a] = 1;
      pad_[a] = 0;
      continue;
    }
    fine_h_[a] = out.h(a) / refine;
    fine_lo_[a] = out.lo[a];
    fine_n_[a] = static_cast<long>(out.n[a]) * refine;
    pad_[a] = static_cast<long>(std::ceil(k.cutoff_m / fine_h_[a])) + 1;
    total_n_[a] = fine_n_[a] + 2 * pad_[a];
  }
  total_ = static_cast<std::size_t>(total_n_[0] * total_n_[1] * total_n_[2]);
  // r2c: the last (fastest) axis is halved. Our flat index has x fastest, so FFTW's dims are
  // given slowest first: (z, y, x).
  std::vector<int> dims;
  for (int a = dim_ - 1; a >= 0; --a) dims.push_back(static_cast<int>(total_n_[a]));
  spectral_ = total_ / static_cast<std::size_t>(total_n_[0]) *
              static_cast<std::size_t>(total_n_[0] / 2 + 1);
  real_ = fftw_alloc_real(total_);
  hat_ = fftw_alloc_complex(spectral_);
  kernel_hat_ = fftw_alloc_complex(spectral_);
  forward_ = fftw_plan_dft_r2c(dim_, dims.data(), real_, hat_, FFTW_ESTIMATE);
  backward_ = fftw_plan_dft_c2r(dim_, dims.data(), hat_, real_, FFTW_ESTIMATE);
  // Kernel sampled at fine-grid offsets, wrapped (circular) so offset 0 sits at index 0.
  std::fill(real_, real_ + total_, 0.0);
  const long rz = dim_ == 3 ? pad_[2] : 0;
  for (long dz = -rz; dz <= rz; ++dz)
    for (long dy = -pad_[1]; dy <= pad_[1]; ++dy)
      for (long dx = -pad_[0]; dx <= pad_[0]; ++dx) {
        const double x = dx * fine_h_[0], y = dy * fine_h_[1],
                     z = dim_ == 3 ? dz * fine_h_[2] : 0.0;
        const double phi = k(x * x + y * y + z * z);
        if (phi == 0.0) continue;
        const long ix = (dx + total_n_[0]) % total_n_[0], iy = (dy + total_n_[1]) % total_n_[1],
                   iz = (dz + total_n_[2]) % total_n_[2];
        real_[(iz * total_n_[1] + iy) * total_n_[0] + ix] = phi;
      }
  fftw_execute(forward_);
  std::memcpy(kernel_hat_, hat_, sizeof(fftw_complex) * spectral_);
  deposit_.assign(components_, std::vector<double>(total_, 0.0));
}

FftAccumulator::~FftAccumulator() {
  fftw_destroy_plan(forward_);
  fftw_destroy_plan(backward_);
  fftw_free(real_);
  fftw_free(hat_);
  fftw_free(kernel_hat_);
}

std::size_t FftAccumulator::fine_index(const std::array<long, 3>& c) const {
  return static_cast<std::size_t>((c[2] * total_n_[1] + c[1]) * total_n_[0] + c[0]);
}

void FftAccumulator::clear() {
  for (auto& d : deposit_) std::fill(d.begin(), d.end(), 0.0);
}

void FftAccumulator::deposit(const Frame& f) {
  const int dim = dim_;
  const double vol_factor = dim == 2 ? M_PI : 4.0 / 3.0 * M_PI;
  std::vector<double> q(components_);
  for (std::size_t p = 0; p < f.size(); ++p) {
    const double* x = &f.x[p * dim];
    const double* v = &f.v[p * dim];
    particle_values(dim, f.mass[p], vol_factor * std::pow(f.radius[p], dim), v, q.data());
    // Cloud-in-cell: fine node j sits at lo + (j + 0.5) h_f.
    std::array<long, 3> base{0, 0, 0};
    std::array<double, 3> frac{0, 0, 0};
    bool outside = false;
    for (int a = 0; a < dim; ++a) {
      const double s = (x[a] - fine_lo_[a]) / fine_h_[a] - 0.5;
      const double fl = std::floor(s);
      base[a] = static_cast<long>(fl) + pad_[a];
      frac[a] = s - fl;
      // Both CIC nodes must lie inside the padded grid (particles beyond one cutoff of the
      // domain do not reach it anyway).
      outside = outside || base[a] < 0 || base[a] + 1 >= total_n_[a];
    }
    if (outside) continue;
    const int corners = 1 << dim;
    for (int c = 0; c < corners; ++c) {
      double w = 1;
      std::array<long, 3> node{0, 0, 0};
      for (int a = 0; a < dim; ++a) {
        const int bit = (c >> a) & 1;
        node[a] = base[a] + bit;
        w *= bit ? frac[a] : 1 - frac[a];
      }
      if (w == 0.0) continue;
      const std::size_t idx = fine_index(node);
      for (int k = 0; k < components_; ++k) deposit_[k][idx] += w * q[k];
    }
  }
}

RawFields FftAccumulator::fields(double frames) const {
  RawFields out;
  out.resize(out_.points(), dim_);
  const double norm = 1.0 / (static_cast<double>(total_) * frames);
  const int off = (refine_ - 1) / 2;
  // Component k of the deposit is component k - first of the particle row it falls in.
  std::size_t row = 0;
  int first = 0;
  for (int k = 0; k < components_; ++k) {
    while (k >= first + components(kRawFields[row].rank, dim_))
      first += components(kRawFields[row++].rank, dim_);
    const int n = components(kRawFields[row].rank, dim_);
    std::vector<double>& field = out.*kRawFields[row].member;
    std::memcpy(real_, deposit_[k].data(), sizeof(double) * total_);
    fftw_execute(forward_);
    for (std::size_t s = 0; s < spectral_; ++s) {
      const double re = hat_[s][0] * kernel_hat_[s][0] - hat_[s][1] * kernel_hat_[s][1];
      const double im = hat_[s][0] * kernel_hat_[s][1] + hat_[s][1] * kernel_hat_[s][0];
      hat_[s][0] = re;
      hat_[s][1] = im;
    }
    fftw_execute(backward_);
    const int nz = dim_ == 3 ? out_.n[2] : 1;
    for (int kz = 0; kz < nz; ++kz)
      for (int jy = 0; jy < out_.n[1]; ++jy)
        for (int ix = 0; ix < out_.n[0]; ++ix) {
          const std::array<long, 3> node{pad_[0] + ix * refine_ + off, pad_[1] + jy * refine_ + off,
                                         dim_ == 3 ? pad_[2] + kz * refine_ + off : 0};
          field[out_.index(ix, jy, kz) * n + (k - first)] = real_[fine_index(node)] * norm;
        }
  }
  return out;
}

double direct_over_fft_cost(const Grid& g, const Kernel& k, double particles, double frames,
                            int refine) {
  double stencil = 1, padded = 1;
  for (int a = 0; a < g.dim; ++a) {
    stencil *= 2 * k.cutoff_m / g.h(a) + 1;
    padded *= g.n[a] * refine + 2 * (k.cutoff_m / (g.h(a) / refine) + 1);
  }
  const int components = particle_components(g.dim);
  // Direct: each particle visits its stencil and adds all components. FFT: deposit 2^D nodes per
  // particle, then one forward and one backward transform per component per block (10 blocks).
  const double direct = particles * frames * stencil * components;
  const double fft = particles * frames * (1 << g.dim) * components +
                     10.0 * 2 * components * padded * std::log2(padded) * 2.5;
  return direct / fft;
}

}  // namespace granflow::cg
