// Runs the points of a sweep side by side, one thread each, as child processes of this program
// (`granflow run`, apps/child_process.hpp) here or, under mpirun, on every rank (apps/
// run_pool.hpp), and keeps what each leaves in DIR:
//   DIR/runs/NAME.h5          the trajectory (--keep all), its observables (observables), or
//                             nothing (none); NAME = the point's label and its scene key
//   DIR/runs/NAME.log         the run's own output
//   DIR/runs/NAME.row         the finished point (study/sweep_record.hpp), written last
//   DIR/runs/NAME.h5.checkpoint  while a stopped point waits to be continued
//   DIR/sweep.csv, sweep.h5   the table, made again after every finished point
// A point whose record exists (same resolved scene) is reused; one with a checkpoint continues
// from it; any other starts afresh.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "study/classifier.hpp"
#include "study/sweep_plan.hpp"
#include "study/sweep_record.hpp"
#include "study/sweep_table.hpp"

namespace granflow::app {

enum class Keep { all, observables, none };

struct SweepSettings {
  std::string scene_path;         // "" for the defaults
  std::vector<std::string> sets;  // the user's --set overrides, for every point
  std::string dir;
  int jobs = 1;  // runs at a time; under mpirun, on each rank (apps/mpi_runs.hpp)
  Keep keep = Keep::observables;
  study::ClassifierRule rule;
  double extend_undecided_to_s = 0;  // > 0: rerun an undecided point with twice the duration,
                                     // up to this long
  bool reanalyse = false;  // classify finished points again from their files (nothing reruns)
  bool quiet = false;
  study::TableContext table;  // varied keys, command, scene
};

// How a sweep ended; the exit status the command returns.
struct SweepOutcome {
  std::vector<study::PointRecord> rows;  // finished points, in plan order
  std::size_t planned = 0, reused = 0, ran = 0, failed = 0, interrupted = 0;
  std::size_t extended = 0;  // of `rows`, the longer runs of undecided points (--extend-undecided)
  std::size_t reanalysed = 0, changed_state = 0;  // of the reused points, with --reanalyse
  // Reused rows (without --reanalyse) whose state was given by another rule than this
  // command's, or by one their record did not keep.
  std::size_t other_rule = 0, unrecorded_rule = 0;
  int stop_signal = 0;         // the signal that stopped it, or 0
  bool output_failed = false;  // a run or a table could not be written: exit 5
};

// The scene key of one point of a sweep over `scene_path` with the user's `sets` (each run with
// one thread): what names its files and finds it again (study::scene_key).
std::string sweep_point_key(const std::string& scene_path, const std::vector<std::string>& sets,
                            const study::SweepPoint& p);

class SweepRunner {
 public:
  SweepRunner(SweepSettings settings, const std::atomic<int>* stop_request);
  // Checks every point's scene before anything runs (throws SceneError naming the point).
  void check(const std::vector<study::SweepPoint>& points) const;
  // What a point's final record (run now or reused; an undecided point that is extended gives
  // its extension's) asks to run next: the points are added to this call as a core frees, so a
  // search that needs one point after another never waits for the others' slow points.
  using FollowUp = std::function<std::vector<study::SweepPoint>(const study::PointRecord&)>;
  // Runs (or reuses) every point, and those `follow_up` adds; returns after all are done or a
  // stop request. The outcome's rows are this call's points that finished, in their order.
  SweepOutcome run(std::vector<study::SweepPoint> points, const FollowUp& follow_up = {});

 private:
  struct Prepared {
    study::SweepPoint point;
    std::string name, key, trajectory, log, record;
    double duration_s = 0;
  };
  Prepared prepare(const study::SweepPoint& p) const;
  std::vector<std::string> run_arguments(const Prepared& p) const;
  // The point's row from its file, as the classifier now reads it.
  study::PointRecord analysed(const Prepared& p, double wall_s, double stored_pile_height_m) const;
  void apply_keep(const Prepared& p, study::PointRecord& r) const;  // --keep on its files
  // The longer run `q` of the undecided point `p` continues p's end (dem/continuation.hpp)
  // when p kept one; else (or when that fails, said) q runs from t = 0. True when continued.
  bool continue_from_end(const Prepared& p, const Prepared& q) const;
  // A reused row classified again (--reanalyse): rewritten and told when it changed; the row as
  // stored when its file is not kept or cannot be read (said), or the run did not complete.
  study::PointRecord reanalysed(const Prepared& p, const study::PointRecord& was,
                                SweepOutcome& out) const;
  void keep_row(const study::PointRecord& r);  // into the table, and the table written
  void write_tables() const;
  // Says once how many finished runs an older scene-key version made (they are not reused).
  void tell_old_keys();

  SweepSettings s_;
  const std::atomic<int>* stop_;
  // Every point of every run() call, in the order first asked for, and the finished ones' rows:
  // the table (a later call, as critical's next bisection step makes, adds to it).
  std::vector<std::string> order_;
  std::map<std::string, study::PointRecord> records_;
  bool told_old_keys_ = false;
};

}  // namespace granflow::app
