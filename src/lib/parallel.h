/* parallel.h - run a job over tiles on a few threads.  Tiles are the unit
 * of parallel work; results never depend on the thread count. */
#ifndef SRSW_PARALLEL_H
#define SRSW_PARALLEL_H
#include <stdint.h>

#define SRSW_MAX_THREADS 64

/* Threads to use for `requested` (0 = all cores) and `jobs` jobs. */
int srsw_worker_count(int requested, uint32_t jobs);
/* Calls fn(arg, i, worker) for i in 0..n-1 on `workers` threads (worker in
 * 0..workers-1); returns the first nonzero result (remaining jobs are
 * skipped once one fails). */
int srsw_parallel_for(int workers, uint32_t n, int (*fn)(void *arg, uint32_t i, int worker), void *arg);
#endif
