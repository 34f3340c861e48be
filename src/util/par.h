/* par.h: a tiny fork-join helper over pthreads for the surface and mesh stages. Tasks write
 * their results into slots of their own (by task index) and the caller joins them in task
 * order, so results never depend on the thread count or on scheduling. */
#ifndef HOCT_PAR_H
#define HOCT_PAR_H

#include <stddef.h>

/* fn(ctx, task, worker): worker is 0 .. threads-1, for per-thread scratch. */
typedef void (*util_par_fn)(void *ctx, size_t task, int worker);

/* Runs fn for every task 0 .. ntasks-1 on up to `threads` threads, the calling thread being
 * worker 0; tasks are claimed in increasing order. When a thread cannot be started the
 * others do its share. Returns when every task is done. */
void util_par_run(int threads, size_t ntasks, util_par_fn fn, void *ctx);

/* The thread count to use for a request: <= 0 means 1; capped at 64. */
int util_par_threads(int requested);

/* Threads kept for a series of runs: a pass that runs dozens of short parallel steps would
 * otherwise start and join threads for each (tens of microseconds apiece). Created by the
 * caller and freed by it, so the library still keeps no global state. NULL (threads <= 1, or
 * no thread could start) is a valid pool of one: runs then stay on the calling thread. */
typedef struct util_par_pool util_par_pool;
util_par_pool *util_par_pool_new(int threads);
/* util_par_run on the pool's threads (the calling thread is worker 0). */
void util_par_pool_run(util_par_pool *pool, size_t ntasks, util_par_fn fn, void *ctx);
/* Workers a run may use (worker ids are below this); 1 for NULL. */
int util_par_pool_threads(const util_par_pool *pool);
void util_par_pool_free(util_par_pool *pool);

#endif
