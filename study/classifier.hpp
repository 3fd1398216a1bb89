// Is a run's steady flow dilute or dense? Decided from the run's own observables, with an error,
// and never guessed: when the numbers do not settle it the answer is `undecided`, with the reason.
//
// The rule (describe_rule() prints it with the thresholds; the sweep's --help and its table's
// attributes carry that text):
//   The window is the last (1 - window_start_fraction) of the run, cut into `blocks` equal
//   blocks. The growth rate G of the particle count is the least-squares slope through the
//   blocks' mean (time, count) points, with its standard error from the scatter about that line
//   (blocks - 2 degrees of freedom): block means much longer than the count's correlation time
//   are close to independent, where the raw samples are not. The outflow and the achieved inflow
//   are the mean of the blocks' rates, with the standard error of that mean.
//   tolerance = growth_tolerance_fraction * the scene's inflow rate.
//   dense     when G - z s_G > tolerance (the count grows, by more than z errors), or when the
//             inflow could not place its grains (queue growing) while the outflow falls short of
//             the target inflow by more than tolerance + z s_out (the channel is full);
//   dilute    when |G| + z s_G < tolerance, not (G > z s_G and G > drift), and |outflow -
//             achieved inflow| < tolerance + z s_diff (the count is steady: measured inside
//             the tolerance and not growing by more than z errors beyond a steady pile's
//             drift; and what comes in goes out), drift = drift_fraction * the inflow rate;
//   fixed N   (inflow.fixed_n > 0, reached in the window): the count is held, so it no longer
//             tells the state; dense when the pile above the exit stands at least
//             dense_pile_height_m, else undecided;
//   otherwise undecided, and the reason says which bound failed and by how much.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace granflow::study {

// `stopped`: the engine's stability guard ended the run, so it has no flow state (a sweep's
// table keeps such a row as undecided, with its run_status).
enum class FlowState { dilute, dense, undecided, stopped };
std::string to_string(FlowState s);

// What the classifier reads from one run (the run's observables; study/run_observables.hpp
// reads them from a trajectory file).
struct RunSeries {
  double duration_s = 0;
  double target_inflow_per_s = 0;  // the scene's inflow.rate_per_s
  std::int64_t fixed_n = 0;        // the scene's inflow.fixed_n (0: rate-driven throughout)
  std::vector<double> count_time_s, count;        // particle_count
  std::vector<double> inserted_time_s, inserted;  // inserted_count (cumulative)
  std::vector<double> queue_time_s, queue;        // inflow_queue: grains due but not placed
  std::vector<double> outflow_time_s;             // one entry per grain through the exit
  std::optional<double> pile_height_m;            // mean over the window's frames, if any
};

struct ClassifierRule {
  double window_start_fraction = 0.5;  // chosen: the second half, as `granflow run` reports
  int blocks = 10;                     // chosen: 8 degrees of freedom for the growth's error
  double z = 3;                        // chosen: a state is called at 3 standard errors
  // chosen: 2% of the inflow (60 /s at the paper's 3000 /s): a pile growing this slowly gains
  // under 1000 grains in a 15 s run, where a dense pile gains thousands.
  double growth_tolerance_fraction = 0.02;
  // chosen: 0.25% of the inflow (7.5 /s at 3000 /s) is taken as a steady pile's drift. Measured
  // (sitting 21, data/results/huang2006/dc_error): a 5 s run 4 mm above d_c at v0 = 4 drifts
  // 4.7 +- 1.4 /s; the slowest growth seen to end dense is 26 +- 2 /s (5 s, D = 20.5 mm, v0 =
  // 0, the channel full at 11 s). Without a floor a long enough run makes any drift significant.
  double drift_fraction = 0.0025;
  // chosen: a pile of 50 mm is 25 grain diameters, well above the dilute piles of the paper's
  // Figs. 5-6 (under 20 mm) and below its dense ones.
  double dense_pile_height_m = 0.05;
  int min_samples_per_block = 3;  // fewer count samples: the block means are not measured
};

struct RateEstimate {
  double value = 0, error = 0;  // per second; error: one standard error
};

struct Classification {
  FlowState state = FlowState::undecided;
  std::string reason;
  double window_from_s = 0, window_to_s = 0;
  RateEstimate growth, outflow, inflow;  // per second, over the window
  double final_count = 0;
  std::optional<double> fixed_n_reached_s;
};

// Checks the rule's values; throws std::invalid_argument naming the bad one and its range.
void check_rule(const ClassifierRule& rule);
std::string describe_rule(const ClassifierRule& rule);

Classification classify(const RunSeries& run, const ClassifierRule& rule);

}  // namespace granflow::study
