// Thread CPU time for the benchmarks: the machine running them is often shared, so wall time
// is not a measure of the code.
#pragma once

#include <time.h>

namespace icewatch::bench {

inline double ThreadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

}  // namespace icewatch::bench
