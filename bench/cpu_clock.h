#pragma once
// CPU time of the whole process (all threads), s: the benches' timer, so their tables do not
// depend on what else a shared machine runs.
#include <ctime>

namespace tumbler::bench {

inline double CpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace tumbler::bench
