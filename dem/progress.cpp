#include "dem/progress.hpp"

#include <unistd.h>

#include <cmath>

namespace granflow {

double eta_seconds(double total_sim_s, double start_sim_s, double sim_s, double leg_wall_s) {
  if (sim_s >= total_sim_s) return 0;
  if (sim_s <= start_sim_s) return -1;
  return leg_wall_s * (total_sim_s - sim_s) / (sim_s - start_sim_s);
}

Progress::Progress(double total_sim_s, double interval_wall_s, std::FILE* out, double start_sim_s,
                   double wall_before_s)
    : total_(total_sim_s),
      interval_(interval_wall_s),
      start_sim_(start_sim_s),
      wall_before_(wall_before_s),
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
  const double leg =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double frac = total_ > 0 ? sim_s / total_ : 1.0;
  const double eta = eta_seconds(total_, start_sim_, sim_s, leg);
  char eta_text[32] = "-:--:--";
  if (eta >= 0) {
    const long s = std::lround(eta);
    std::snprintf(eta_text, sizeof eta_text, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  }
  std::fprintf(out_, "%st = %.4f s (%5.1f%%)  wall %.0f s  ETA %s  N = %zu  outflow = %.0f /s%s",
               tty_ ? "\r" : "", sim_s, 100.0 * frac, wall_before_ + leg, eta_text, n,
               outflow_per_s, tty_ ? (final ? "\n" : "   ") : "\n");
  std::fflush(out_);
  printed_ = true;
}

}  // namespace granflow
