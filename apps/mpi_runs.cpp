#include "apps/mpi_runs.hpp"

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "apps/run_pool.hpp"
#include "apps/stop_signals.hpp"

#ifdef GRANFLOW_HAVE_MPI
#include <mpi.h>
#endif

namespace granflow::app {

namespace {

// The ranks mpirun (Open MPI, or a PMI launcher such as srun or MPICH's) says this job has.
int launched_ranks() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE"})
    if (const char* s = std::getenv(v)) return std::max(1, std::atoi(s));
  return 1;
}

bool g_active = false;  // MPI started by this process's MpiRuns

}  // namespace

int mpi_ranks() {
  return g_active ? launched_ranks() : 1;
}

#ifdef GRANFLOW_HAVE_MPI

namespace {

enum Tag : int { kRun = 1, kStop = 2, kQuit = 3, kDone = 4 };

// A run handed to a rank: ticket, log, then the arguments, each ended by a NUL.
std::vector<char> pack(long ticket, const std::string& log, const std::vector<std::string>& args) {
  std::vector<char> b;
  auto put = [&](const std::string& s) {
    b.insert(b.end(), s.begin(), s.end());
    b.push_back('\0');
  };
  put(std::to_string(ticket));
  put(log);
  for (const auto& a : args) put(a);
  return b;
}

std::vector<std::string> unpack(const std::vector<char>& b) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : b) {
    if (c == '\0') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  return parts;
}

void pause_briefly() {
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

// Rank 0's pool: its own `jobs` slots and `jobs` on every other rank; a run goes to the first
// free slot, here first.
class MpiPool : public RunPool {
 public:
  MpiPool(int jobs, int ranks) : jobs_(jobs), local_(jobs), busy_(ranks, 0) {}
  int slots() const override { return jobs_ * static_cast<int>(busy_.size()); }
  void start(long ticket, const std::vector<std::string>& args, const std::string& log) override {
    if (static_cast<int>(local_.running()) < jobs_) {
      local_.start(ticket, args, log);
      return;
    }
    for (std::size_t r = 1; r < busy_.size(); ++r) {
      if (busy_[r] >= jobs_) continue;
      std::vector<char> b = pack(ticket, log, args);
      MPI_Send(b.data(), static_cast<int>(b.size()), MPI_CHAR, static_cast<int>(r), kRun,
               MPI_COMM_WORLD);
      ++busy_[r];
      return;
    }
    throw std::logic_error("MpiPool::start with every slot busy");
  }
  std::optional<FinishedRun> poll() override {
    if (auto f = local_.poll()) {
      f->where = "rank 0";
      return f;
    }
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, kDone, MPI_COMM_WORLD, &flag, &st);
    if (!flag) return std::nullopt;
    long long msg[3];  // ticket, exit code, CPU microseconds
    MPI_Recv(msg, 3, MPI_LONG_LONG, st.MPI_SOURCE, kDone, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    --busy_[st.MPI_SOURCE];
    return FinishedRun{static_cast<long>(msg[0]), static_cast<int>(msg[1]),
                       "rank " + std::to_string(st.MPI_SOURCE), 1e-6 * static_cast<double>(msg[2])};
  }
  void stop_all() override {
    local_.stop_all();
    for (std::size_t r = 1; r < busy_.size(); ++r)
      MPI_Send(nullptr, 0, MPI_CHAR, static_cast<int>(r), kStop, MPI_COMM_WORLD);
  }
  std::string describe() const override {
    return "up to " + std::to_string(slots()) + " at a time over " + std::to_string(busy_.size()) +
           " MPI ranks (" + std::to_string(jobs_) + " per rank), one thread each";
  }

 private:
  int jobs_;
  LocalPool local_;
  std::vector<int> busy_;  // runs handed to each rank (index 0 unused: local_)
};

}  // namespace

MpiRuns::MpiRuns() {
  if (launched_ranks() <= 1 || g_active) return;
  MPI_Init(nullptr, nullptr);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  active_ = g_active = true;
}

MpiRuns::~MpiRuns() {
  if (!active_) return;
  if (rank_ == 0) {
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    for (int r = 1; r < size; ++r) MPI_Send(nullptr, 0, MPI_CHAR, r, kQuit, MPI_COMM_WORLD);
  }
  MPI_Finalize();
  g_active = false;
}

int MpiRuns::serve() {
  const std::atomic<int>& stop = install_stop_signals();
  LocalPool local(1 << 20);  // rank 0 decides how many run here
  bool stopped = false, quit = false;
  while (!quit || local.running() > 0) {
    bool busy = false;
    if (stop.load() != 0 && !stopped) {
      local.stop_all();  // this rank was signalled itself (mpirun forwards SIGTERM)
      stopped = true;
    }
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) {
      busy = true;
      int count = 0;
      MPI_Get_count(&st, MPI_CHAR, &count);
      std::vector<char> b(static_cast<std::size_t>(count));
      MPI_Recv(b.data(), count, MPI_CHAR, 0, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (st.MPI_TAG == kRun) {
        std::vector<std::string> parts = unpack(b);
        const long ticket = std::stol(parts.at(0));
        const std::string log = parts.at(1);
        parts.erase(parts.begin(), parts.begin() + 2);
        local.start(ticket, parts, log);
      } else if (st.MPI_TAG == kStop) {
        local.stop_all();
      } else if (st.MPI_TAG == kQuit) {
        quit = true;
        local.stop_all();  // none should be left; if rank 0 gave up, they checkpoint
      }
    }
    if (const auto f = local.poll()) {
      busy = true;
      const long long msg[3] = {f->ticket, f->code, std::llround(1e6 * f->cpu_s)};
      if (!quit) MPI_Send(msg, 3, MPI_LONG_LONG, 0, kDone, MPI_COMM_WORLD);
    }
    if (!busy) pause_briefly();
  }
  return 0;
}

void abort_other_ranks(int code) {
  if (g_active) MPI_Abort(MPI_COMM_WORLD, code);
}

std::unique_ptr<RunPool> make_run_pool(int jobs) {
  if (g_active) {
    int size = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &size);
    if (size > 1) return std::make_unique<MpiPool>(jobs, size);
  }
  return std::make_unique<LocalPool>(jobs);
}

#else  // built without MPI

MpiRuns::MpiRuns() {
  if (launched_ranks() > 1)
    throw std::runtime_error(
        "launched as one of " + std::to_string(launched_ranks()) +
        " MPI ranks, but this granflow was built without MPI, so every rank would run the whole "
        "sweep into the same directory; install Open MPI (libopenmpi-dev) and build again, or "
        "run without mpirun");
}

MpiRuns::~MpiRuns() = default;

int MpiRuns::serve() {
  return 0;
}

void abort_other_ranks(int) {}

std::unique_ptr<RunPool> make_run_pool(int jobs) {
  return std::make_unique<LocalPool>(jobs);
}

#endif

}  // namespace granflow::app
