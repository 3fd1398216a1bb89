// `granflow bench --case busy-core` (issue 17): a run's throughput on one thread, two threads
// and the adaptive team (run.threads = 0, io/adaptive_team.hpp), first with the machine as it
// is, then beside a process spinning on CPU 1.
#pragma once

namespace granflow::app {
int bench_busy_core(double duration_s);
}
