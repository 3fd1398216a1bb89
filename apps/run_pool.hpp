// Where a sweep's runs go (`granflow run` as child processes of this program, apps/
// child_process.hpp): this machine's cores, or, under mpirun, the MPI ranks, each starting the
// runs it is handed on its own node (apps/mpi_runs.hpp). The sweep asks for runs and polls for
// finished ones in the same way either way, so a table does not depend on where its runs ran.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace granflow::app {

struct FinishedRun {
  long ticket;        // as given to start()
  int code;           // the exit status; 128 + the signal that ended it
  std::string where;  // "rank 1" under MPI; empty here
  // CPU seconds the run's process used (user + system, all its threads): its cost whatever
  // else ran beside it, where its wall time grows with the machine's load.
  double cpu_s = 0;
};

class RunPool {
 public:
  virtual ~RunPool() = default;
  virtual int slots() const = 0;  // runs at a time
  // Starts `granflow ARGS` with its output appended to `log`.
  virtual void start(long ticket, const std::vector<std::string>& args, const std::string& log) = 0;
  // A run that has ended since the last call, if any (never blocks).
  virtual std::optional<FinishedRun> poll() = 0;
  // Asks every running run to stop: SIGTERM, on which a run writes its checkpoint.
  virtual void stop_all() = 0;
  virtual std::string describe() const = 0;  // for the sweep's first line
};

// Child processes of this process.
class LocalPool : public RunPool {
 public:
  explicit LocalPool(int slots) : slots_(slots) {}
  int slots() const override { return slots_; }
  void start(long ticket, const std::vector<std::string>& args, const std::string& log) override;
  std::optional<FinishedRun> poll() override;
  void stop_all() override;
  std::string describe() const override;
  std::size_t running() const { return tickets_.size(); }

 private:
  int slots_;
  std::map<pid_t, long> tickets_;
};

// The pool of this invocation: over the MPI ranks when this is rank 0 of several (`jobs` runs
// on each rank), else `jobs` child processes here.
std::unique_ptr<RunPool> make_run_pool(int jobs);

}  // namespace granflow::app
