// Sweeps over MPI (issue 14): `mpirun -np N granflow sweep|critical|study ...` runs the command
// on rank 0, which hands each point to the next rank with a free slot (dynamic assignment, as
// LAMMPS's multi-partition runs take the next `uloop` value) and writes the one table; every
// other rank starts the runs it is handed as child processes on its own node and reports their
// exit status. The runs write into the sweep's directory, so it must be on a file system every
// rank sees (as a cluster's home or scratch is). Without mpirun, or built without Open MPI, a
// sweep runs on one machine as before.
#pragma once

namespace granflow::app {

// Ranks of this job (1 when not launched by mpirun with several ranks).
int mpi_ranks();

// For the duration of one sweep command. Starts MPI when mpirun launched this process with
// more than one rank; refuses (throws std::runtime_error) when it did and this build has no MPI,
// since every rank would then run the whole sweep into the same directory.
class MpiRuns {
 public:
  MpiRuns();
  ~MpiRuns();  // rank 0: tells the other ranks to finish; then MPI_Finalize
  MpiRuns(const MpiRuns&) = delete;
  MpiRuns& operator=(const MpiRuns&) = delete;
  bool serves_runs() const { return rank_ > 0; }
  // A rank other than 0: starts the runs rank 0 hands it until rank 0 is done; the exit status.
  int serve();

 private:
  int rank_ = 0;
  bool active_ = false;
};

// An output failure on rank 0 ends the process at once (app_util.hpp): the other ranks are
// ended with it, with the same status.
void abort_other_ranks(int code);

}  // namespace granflow::app
