/* par.c: see par.h. Tasks are claimed through one mutex-protected counter: tasks here are
 * coarse (thousands of nodes or polygons each), so the lock is never contended. */
#include <pthread.h>

#include "par.h"

typedef struct par_state {
  pthread_mutex_t mu;
  size_t next, ntasks;
  hoct_par_fn fn;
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

int hoct_par_threads(int requested) {
  if (requested <= 1) return 1;
  return requested > 64 ? 64 : requested;
}

void hoct_par_run(int threads, size_t ntasks, hoct_par_fn fn, void *ctx) {
  threads = hoct_par_threads(threads);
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
