#include "dem/progress.hpp"

#include <unistd.h>

namespace granflow {

Progress::Progress(double total_sim_s, double interval_wall_s, std::FILE* out)
    : total_(total_sim_s),
      interval_(interval_wall_s),
      out_(out),
      tty_(out != nullptr && isatty(fileno(out))),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {
  if (!tty_) interval_ *= 10;  // plain lines: one per 10 intervals
}

void Progress::update(double sim_s, std::size_t n, double outflow_per_s) {
  if (interval_ <= 0 || !out_) return;
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < interval_) return;
  last_ = now;
  print(sim_s, n, outflow_per_s, false);
}

void Progress::finish(double sim_s, std::size_t n, double outflow_per_s) {
  if (interval_ <= 0 || !out_) return;
  if (printed_ || !tty_) print(sim_s, n, outflow_per_s, true);
}

void Progress::print(double sim_s, std::size_t n, double outflow_per_s, bool final) {
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double frac = total_ > 0 ? sim_s / total_ : 1.0;
  const double eta = frac > 0 ? wall * (1.0 - frac) / frac : 0.0;
  const int eta_s = static_cast<int>(eta + 0.5);
  std::fprintf(
      out_, "%st = %.4f s (%5.1f%%)  wall %.0f s  ETA %d:%02d:%02d  N = %zu  outflow = %.0f /s%s",
      tty_ ? "\r" : "", sim_s, 100.0 * frac, wall, eta_s / 3600, (eta_s / 60) % 60, eta_s % 60, n,
      outflow_per_s, tty_ ? (final ? "\n" : "   ") : "\n");
  std::fflush(out_);
  printed_ = true;
}

}  // namespace granflow
