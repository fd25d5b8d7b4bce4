/* parallel.h - run a job over tiles on a few threads.  Tiles are the unit
 * of parallel work; results never depend on the thread count. */
#ifndef SRSW_PARALLEL_H
#define SRSW_PARALLEL_H
#include <stdint.h>
#include "common.h"

#define SRSW_MAX_THREADS 64

/* Threads to use for `requested` (0 = all cores) and `jobs` jobs. */
int srsw_worker_count(int requested, uint32_t jobs);
/* Calls fn(arg, i, worker) for i in 0..n-1 on `workers` threads (worker in
 * 0..workers-1); returns the first nonzero result (remaining jobs are
 * skipped once one fails). */
int srsw_parallel_for(int workers, uint32_t n, int (*fn)(void *arg, uint32_t i, int worker), void *arg);

/* A pool of threads owned by one decoder, started once and reused for every
 * render.  Each thread's stack (SRSW_POOL_STACK) is charged to mem, so the
 * memory limit counts it. */
#define SRSW_POOL_STACK ((size_t)1 << 20)
typedef struct srsw_pool srsw_pool;
/* A pool of `workers`; fewer when threads cannot be had.  NULL *out for
 * one worker.  With caller_helps, the calling thread is worker 0 (it runs
 * items while it waits in srsw_pool_finish) and the pool has workers - 1
 * threads; without, `workers` threads are workers 0 .. workers - 1 and the
 * caller only waits: a caller with work of its own between the waits (a
 * decoder writing the rows of one tile row while the next one renders)
 * then delays no item. */
int srsw_pool_create(srsw_pool **out, int workers, int caller_helps, srsw_mem *mem);
int srsw_pool_size(const srsw_pool *p);   /* workers, 1 for NULL */
/* srsw_parallel_for on the pool's threads, at most `workers` of them. */
int srsw_pool_run(srsw_pool *p, int workers, uint32_t n, int (*fn)(void *arg, uint32_t i, int worker), void *arg);
/* The same in two steps, so that the caller can do other work while the
 * pool's threads start on the items: srsw_pool_start
 * returns at once (1 when the job was started, 0 when the pool cannot
 * take it: then run it with srsw_pool_run or srsw_parallel_for),
 * srsw_pool_finish works on the items left as worker 0 (when the caller
 * helps) and returns the
 * oldest started job's result once every item of it is done.  Up to
 * SRSW_POOL_JOBS jobs may be started at a time: threads take the items of
 * the oldest job that has some left, so a second job keeps the threads
 * busy while the first one's last items finish.  srsw_pool_run needs no
 * job pending. */
#define SRSW_POOL_JOBS 2
int srsw_pool_start(srsw_pool *p, int workers, uint32_t n, int (*fn)(void *arg, uint32_t i, int worker), void *arg);
int srsw_pool_finish(srsw_pool *p);
void srsw_pool_destroy(srsw_pool *p);
#endif
