/* par.c: see par.h. Tasks are claimed through one mutex-protected counter: tasks here are
 * coarse (thousands of nodes or polygons each), so the lock is never contended. */
#include <pthread.h>
#include <stdlib.h>

#include "util/alloc.h"
#include "util/par.h"

typedef struct par_state {
  pthread_mutex_t mu;
  size_t next, ntasks;
  util_par_fn fn;
  void *ctx;
} par_state;

typedef struct par_worker {
  par_state *st;
  int id;
} par_worker;

static void work(par_state *st, int id) {
  for (;;) {
    pthread_mutex_lock(&st->mu);
    size_t t = st->next < st->ntasks ? st->next++ : st->ntasks;
    pthread_mutex_unlock(&st->mu);
    if (t >= st->ntasks) return;
    st->fn(st->ctx, t, id);
  }
}

static void *thread_main(void *arg) {
  par_worker *w = arg;
  work(w->st, w->id);
  return NULL;
}

int util_par_threads(int requested) {
  if (requested <= 1) return 1;
  return requested > 64 ? 64 : requested;
}

void util_par_run(int threads, size_t ntasks, util_par_fn fn, void *ctx) {
  threads = util_par_threads(threads);
  if ((size_t)threads > ntasks) threads = ntasks ? (int)ntasks : 1;
  if (threads == 1) {
    for (size_t t = 0; t < ntasks; t++) fn(ctx, t, 0);
    return;
  }
  par_state st = {PTHREAD_MUTEX_INITIALIZER, 0, ntasks, fn, ctx};
  pthread_t tid[64];
  par_worker w[64];
  int started = 0;
  for (int i = 1; i < threads; i++) {
    w[i].st = &st;
    w[i].id = i;
    if (pthread_create(&tid[i], NULL, thread_main, &w[i]) != 0) break;
    started = i;
  }
  work(&st, 0);
  for (int i = 1; i <= started; i++) pthread_join(tid[i], NULL);
  pthread_mutex_destroy(&st.mu);
}

/* ---- the pool ---------------------------------------------------------------------------- */

typedef struct pool_worker {
  util_par_pool *p;
  int id;
} pool_worker;

struct util_par_pool {
  pthread_mutex_t mu;
  pthread_cond_t go, done;
  unsigned long gen; /* one per run: a worker joins each run once */
  int quit, started, busy;
  size_t next, ntasks;
  util_par_fn fn;
  void *ctx;
  pthread_t tid[64];
  pool_worker w[64];
};

/* claims and runs the current run's tasks; called and returns with mu held */
static void pool_work(util_par_pool *p, int id) {
  while (p->next < p->ntasks) {
    size_t t = p->next++;
    pthread_mutex_unlock(&p->mu);
    p->fn(p->ctx, t, id);
    pthread_mutex_lock(&p->mu);
  }
}

static void *pool_main(void *arg) {
  pool_worker *w = arg;
  util_par_pool *p = w->p;
  unsigned long seen = 0;
  pthread_mutex_lock(&p->mu);
  for (;;) {
    while (!p->quit && p->gen == seen) pthread_cond_wait(&p->go, &p->mu);
    if (p->quit) break;
    seen = p->gen;
    pool_work(p, w->id);
    if (--p->busy == 0) pthread_cond_signal(&p->done);
  }
  pthread_mutex_unlock(&p->mu);
  return NULL;
}

util_par_pool *util_par_pool_new(int threads) {
  threads = util_par_threads(threads);
  if (threads == 1) return NULL;
  util_par_pool *p = util_calloc(1, sizeof *p);
  if (!p) return NULL;
  if (pthread_mutex_init(&p->mu, NULL)) goto fail_mu;
  if (pthread_cond_init(&p->go, NULL)) goto fail_go;
  if (pthread_cond_init(&p->done, NULL)) goto fail_done;
  for (int i = 1; i < threads; i++) {
    p->w[i].p = p;
    p->w[i].id = i;
    if (pthread_create(&p->tid[i], NULL, pool_main, &p->w[i]) != 0) break;
    p->started = i;
  }
  if (p->started) return p;
  pthread_cond_destroy(&p->done);
fail_done:
  pthread_cond_destroy(&p->go);
fail_go:
  pthread_mutex_destroy(&p->mu);
fail_mu:
  free(p);
  return NULL;
}

int util_par_pool_threads(const util_par_pool *p) { return p ? p->started + 1 : 1; }

void util_par_pool_run(util_par_pool *p, size_t ntasks, util_par_fn fn, void *ctx) {
  if (!p || ntasks <= 1) {
    for (size_t t = 0; t < ntasks; t++) fn(ctx, t, 0);
    return;
  }
  pthread_mutex_lock(&p->mu);
  p->fn = fn;
  p->ctx = ctx;
  p->next = 0;
  p->ntasks = ntasks;
  p->busy = p->started;
  p->gen++;
  pthread_cond_broadcast(&p->go);
  pool_work(p, 0);
  while (p->busy) pthread_cond_wait(&p->done, &p->mu);
  pthread_mutex_unlock(&p->mu);
}

void util_par_pool_free(util_par_pool *p) {
  if (!p) return;
  pthread_mutex_lock(&p->mu);
  p->quit = 1;
  pthread_cond_broadcast(&p->go);
  pthread_mutex_unlock(&p->mu);
  for (int i = 1; i <= p->started; i++) pthread_join(p->tid[i], NULL);
  pthread_cond_destroy(&p->done);
  pthread_cond_destroy(&p->go);
  pthread_mutex_destroy(&p->mu);
  free(p);
}
