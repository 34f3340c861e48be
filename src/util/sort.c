/* sort.c: the stable counting sort on the pool (util/sort.h). */
#include "util/sort.h"

typedef struct psort_job {
  const uint32_t *key;
  size_t n, nkeys, step;
  uint32_t *hist; /* tasks x nkeys */
  uint32_t *order;
} psort_job;

static void psort_count(void *ctx, size_t t, int worker) {
  (void)worker;
  psort_job *J = ctx;
  uint32_t *h = J->hist + t * J->nkeys;
  size_t i0 = t * J->step, i1 = i0 + J->step < J->n ? i0 + J->step : J->n;
  for (size_t i = i0; i < i1; i++) h[J->key[i]]++;
}

static void psort_scatter(void *ctx, size_t t, int worker) {
  (void)worker;
  psort_job *J = ctx;
  uint32_t *h = J->hist + t * J->nkeys;
  size_t i0 = t * J->step, i1 = i0 + J->step < J->n ? i0 + J->step : J->n;
  for (size_t i = i0; i < i1; i++) J->order[h[J->key[i]]++] = (uint32_t)i;
}

int util_psort(util_par_pool *pool, util_blocks *bk, const uint32_t *key, size_t n, size_t nkeys,
               uint32_t *start, uint32_t *order) {
  size_t nt = (size_t)util_par_pool_threads(pool);
  if (nt > UTIL_PSORT_TASKS) nt = UTIL_PSORT_TASKS;
  if (n < 65536) nt = 1;
  psort_job J = {key, n, nkeys ? nkeys : 1, (n + nt - 1) / nt, NULL, order};
  if (!J.step) J.step = 1;
  J.hist = util_blk_calloc(bk, nt * J.nkeys, sizeof *J.hist);
  if (!J.hist) return 0;
  util_par_pool_run(pool, nt, psort_count, &J);
  uint32_t run = 0;
  for (size_t k = 0; k < nkeys; k++) {
    start[k] = run;
    for (size_t t = 0; t < nt; t++) {
      uint32_t c = J.hist[t * J.nkeys + k];
      J.hist[t * J.nkeys + k] = run;
      run += c;
    }
  }
  start[nkeys] = run;
  util_par_pool_run(pool, nt, psort_scatter, &J);
  util_blk_put(bk, J.hist);
  return 1;
}

int util_u64_cmp(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}
