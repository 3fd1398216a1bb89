// The FFT path of the coarse-graining: particles are deposited with cloud-in-cell weights on a
// grid `refine` times finer than the output grid (refine odd, so output points are fine-grid
// points), and the deposit is convolved with the kernel sampled on that grid, by FFTW, with
// zero padding of one cutoff so nothing wraps around. The convolution is linear, so a whole time
// window (or block) is deposited first and convolved once: the cost per frame is the deposit.
//
// Particles on fine-grid points give exactly the direct sum (to rounding); elsewhere the
// cloud-in-cell step widens the kernel by a variance of (h/refine)^2 / 6 per axis, a relative
// error of order (h / (refine w))^2 / 12 on smooth fields.
#pragma once

#include <fftw3.h>

#include <vector>

#include "coarsegrain/frame.hpp"
#include "coarsegrain/kernels.hpp"
#include "coarsegrain/raw_fields.hpp"

namespace granflow::cg {

class FftAccumulator {
 public:
  FftAccumulator(const Grid& out, const Kernel& k, int refine = 3);
  ~FftAccumulator();
  FftAccumulator(const FftAccumulator&) = delete;
  FftAccumulator& operator=(const FftAccumulator&) = delete;

  void deposit(const Frame& f);
  // Fields on the output grid for everything deposited since the last clear(), divided by `frames`.
  RawFields fields(double frames) const;
  void clear();

 private:
  std::size_t fine_index(const std::array<long, 3>& c) const;
  Grid out_;
  Kernel kernel_;
  int refine_, dim_, components_;
  std::array<long, 3> pad_{}, fine_n_{}, total_n_{};  // padding, fine interior, padded size
  std::array<double, 3> fine_h_{}, fine_lo_{};
  std::size_t total_ = 1, spectral_ = 1;
  std::vector<std::vector<double>> deposit_;  // per component, padded fine grid
  fftw_complex* kernel_hat_ = nullptr;
  mutable double* real_ = nullptr;
  mutable fftw_complex* hat_ = nullptr;
  fftw_plan forward_ = nullptr, backward_ = nullptr;
};

// Predicted cost ratio direct / FFT for a window of `frames` frames with `particles` each: the
// rule `coarse_grain` uses to pick the faster path.
double direct_over_fft_cost(const Grid& g, const Kernel& k, double particles, double frames,
                            int refine = 3);

}  // namespace granflow::cg
