/* The benchmarks' clocks, in seconds as doubles (POSIX clock_gettime; the targets define
 * _POSIX_C_SOURCE=200809L). */
#ifndef HOCT_BENCH_CLOCK_H
#define HOCT_BENCH_CLOCK_H
#include <time.h>

/* Wall time, monotonic: what a user waits. */
static inline double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* CPU time of this process, all its threads: unlike the wall clock, it does not count the
 * time other programs on a busy machine hold the cores. */
static inline double cpu_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
#endif
