/* polygons.c: the polygons of an encoding, out: every rebuilt patch of every terminal
 * surface node (in level, list order), then the explicit crack patches. Runs of nodes are
 * rebuilt into buffers of their own on the threads, then copied to their places; extracted
 * cells and merged nodes go through the rebuild cache (pcache.c). */
#include <stdlib.h>
#include <string.h>

#include "surface/hsurface.h"
#include "util/alloc.h"
#include "util/par.h"

/* one run of nodes, rebuilt into a buffer of its own */
typedef struct prun {
  int level;
  size_t a, b;      /* nodes [a, b) of the level */
  hoct_xpolygon *p; /* up to 4 per node */
  size_t n, off;
  int fail;
} prun;

typedef struct pjob {
  const hoct_hsurface *s;
  prun *runs;
  surf_pcache **cache; /* per worker */
  hoct_xpolygon *out;
} pjob;

static void polys_run(void *ctx, size_t task, int worker) {
  pjob *J = ctx;
  prun *R = &J->runs[task];
  const surf_list *l = &J->s->lv[R->level];
  R->p = util_malloc((R->b - R->a) * HOCT_SURFACE_MAX_PLANES * sizeof *R->p);
  if (!R->p) {
    R->fail = 1;
    return;
  }
  for (size_t i = R->a; i < R->b; i++) {
    int k = 0;
    if (!surf_polys_cached(J->s, J->cache[worker], R->level, &l->r[i], R->p + R->n, &k)) {
      R->fail = 2;
      return;
    }
    R->n += (size_t)k;
  }
}

static void polys_copy(void *ctx, size_t task, int worker) {
  (void)worker;
  pjob *J = ctx;
  prun *R = &J->runs[task];
  if (R->n) memcpy(J->out + R->off, R->p, R->n * sizeof *R->p);
}

#define POLY_RUN 2048

hoct_status hoct_hsurface_polygons(const hoct_hsurface *s, const hoct_surface_opts *o,
                                   hoct_xpolygon **polys, size_t *n, hoct_error *err) {
  *polys = NULL;
  *n = 0;
  int threads = util_par_threads(o ? o->threads : 1);
  const size_t ne = s->npatches; /* the crack patches go last */
  size_t nruns = 0;
  for (int l = 0; l <= s->L; l++) nruns += (s->lv[l].n + POLY_RUN - 1) / POLY_RUN;
  prun *runs = util_calloc(nruns + 1, sizeof *runs);
  surf_pcache **cache = util_calloc((size_t)threads, sizeof *cache);
  hoct_status st = HOCT_OK;
  hoct_xpolygon *p = NULL;
  if (!runs || !cache) goto nomem;
  for (int w = 0; w < threads; w++)
    if (!(cache[w] = surf_pcache_new())) goto nomem;
  {
    size_t r = 0;
    for (int l = 0; l <= s->L; l++)
      for (size_t a = 0; a < s->lv[l].n; a += POLY_RUN) {
        runs[r].level = l;
        runs[r].a = a;
        runs[r].b = a + POLY_RUN < s->lv[l].n ? a + POLY_RUN : s->lv[l].n;
        r++;
      }
  }
  if (threads == 1) { /* straight into the result: no run buffers, no copy */
    size_t cap = ne, cnt = 0;
    for (int l = 0; l <= s->L; l++) cap += s->lv[l].n * HOCT_SURFACE_MAX_PLANES;
    p = util_malloc((cap ? cap : 1) * sizeof *p);
    if (!p) goto nomem;
    for (int l = 0; l <= s->L && st == HOCT_OK; l++)
      for (size_t i = 0; i < s->lv[l].n; i++) {
        int k = 0;
        const surf_rec *rec = &s->lv[l].r[i];
        if (!surf_polys_cached(s, cache[0], l, rec, p + cnt, &k)) {
          st = surf_node_polys(s, l, rec->c, &rec->node, p + cnt, &k, err);
          if (st == HOCT_OK) st = hoct_fail(err, HOCT_ERR_ARG, "surface polygons: a rebuild failed");
          break;
        }
        cnt += (size_t)k;
      }
    if (st != HOCT_OK) {
      free(p);
      goto done;
    }
    if (ne) memcpy(p + cnt, s->patches, ne * sizeof *p);
    *polys = p;
    *n = cnt + ne;
    goto done;
  }
  pjob J = {s, runs, cache, NULL};
  util_par_run(threads, nruns, polys_run, &J);
  size_t total = 0;
  for (size_t r = 0; r < nruns; r++) {
    if (runs[r].fail == 1) goto nomem;
    if (runs[r].fail) {
      /* the general path, for its message */
      const prun *R = &runs[r];
      for (size_t i = R->a; i < R->b && st == HOCT_OK; i++) {
        hoct_xpolygon tmp[HOCT_SURFACE_MAX_PLANES];
        int k = 0;
        const surf_rec *rec = &s->lv[R->level].r[i];
        st = surf_node_polys(s, R->level, rec->c, &rec->node, tmp, &k, err);
      }
      if (st == HOCT_OK) st = hoct_fail(err, HOCT_ERR_ARG, "surface polygons: a rebuild failed");
      goto done;
    }
    runs[r].off = total;
    total += runs[r].n;
  }
  p = util_malloc((total + ne ? total + ne : 1) * sizeof *p);
  if (!p) goto nomem;
  J.out = p;
  util_par_run(threads, nruns, polys_copy, &J);
  if (ne) memcpy(p + total, s->patches, ne * sizeof *p);
  *polys = p;
  *n = total + ne;
  goto done;
nomem:
  st = hoct_fail(err, HOCT_ERR_NOMEM, "surface polygons: out of memory");
done:
  if (runs)
    for (size_t r = 0; r < nruns; r++) free(runs[r].p);
  free(runs);
  if (cache)
    for (int w = 0; w < threads; w++) surf_pcache_free(cache[w]);
  free(cache);
  return st;
}
