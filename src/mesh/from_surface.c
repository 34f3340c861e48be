/* from_surface.c: the mesh of a surface encoding without the array of all its polygons.
 *
 * hoct_hsurface_polygons gives one hoct_xpolygon (about 530 bytes, room for 16 vertices)
 * per rebuilt patch: 130 MB for the CT head's skull, and writing fresh memory costs a page
 * fault per 4 KiB, about as much as the whole mesh build on the developers' machine. Here the
 * mesh stage asks for its polygons a window at a time (mh_source) and they are rebuilt into
 * one reused buffer. A first pass counts each node's polygons and vertices, so polygon p is
 * found from its number; the polygons, their order and so the mesh are those of
 * hoct_hsurface_polygons followed by hoct_hsurface_explicit. */
#include <stdlib.h>
#include <string.h>

#include "mesh_internal.h"
#include "par.h"
#include "surface/surface_par.h"

typedef struct fsrc {
  const hoct_hsurface *s;
  size_t nnodes, nnodepolys;
  int *lv_of;          /* per node (flattened over levels): its level */
  size_t *idx_of;      /* and its index in the level's list */
  uint8_t *cnt;        /* polygons per node */
  uint32_t *nvpack;    /* their vertex counts, 5 bits each */
  size_t *poff;        /* first polygon of node k; nnodes + 1 */
  hoct_xpolygon *buf;  /* the current window */
  hos_pcache **cache;  /* per worker */
  int threads;
  int *fail;           /* per worker: set when a rebuild failed (no flag shared by threads) */
  size_t a, b;         /* the window being filled, for the tasks */
} fsrc;

#define COUNT_RUN 2048
#define FILL_RUN 2048

static int node_polys(fsrc *F, int worker, size_t k, hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                      int *n) {
  const hos_list *l = &F->s->lv[F->lv_of[k]];
  return hos_polys_cached(F->s, F->cache[worker], F->lv_of[k], &l->r[F->idx_of[k]], out, n);
}

static void count_task(void *ctx, size_t task, int worker) {
  fsrc *F = ctx;
  size_t a = task * COUNT_RUN, b = a + COUNT_RUN < F->nnodes ? a + COUNT_RUN : F->nnodes;
  for (size_t k = a; k < b; k++) {
    int n = 0;
    uint32_t pack = 0;
    const hos_list *l = &F->s->lv[F->lv_of[k]];
    if (!hos_polys_shape(F->s, F->cache[worker], F->lv_of[k], &l->r[F->idx_of[k]], &n, &pack)) {
      F->fail[worker] = 1;
      return;
    }
    F->cnt[k] = (uint8_t)n;
    F->nvpack[k] = pack;
  }
}

/* the used part only: most patches have 3 to 6 of the 16 vertex slots */
static void copy_poly(hoct_xpolygon *d, const hoct_xpolygon *p) {
  d->plane = p->plane;
  d->n = p->n;
  memcpy(d->v, p->v, (size_t)p->n * sizeof *p->v);
}

static void fill_task(void *ctx, size_t task, int worker) {
  fsrc *F = ctx;
  size_t a = F->a + task * FILL_RUN, b = a + FILL_RUN < F->b ? a + FILL_RUN : F->b;
  size_t lo = 0, hi = F->nnodes; /* the node holding polygon a: poff[k] <= a < poff[k + 1] */
  while (lo + 1 < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (F->poff[mid] <= a) lo = mid;
    else hi = mid;
  }
  for (size_t k = lo, p = a; p < b && p < F->nnodepolys; k++) {
    if (F->poff[k + 1] <= p) continue;
    hoct_xpolygon tmp[HOCT_SURFACE_MAX_PLANES];
    int n = 0;
    if (!node_polys(F, worker, k, tmp, &n) || (size_t)n != F->cnt[k]) {
      F->fail[worker] = 1;
      return;
    }
    for (; p < b && p < F->poff[k + 1]; p++) copy_poly(&F->buf[p - F->a], &tmp[p - F->poff[k]]);
  }
  size_t ne = 0;
  const hoct_xpolygon *ex = hoct_hsurface_explicit(F->s, &ne);
  for (size_t p = a > F->nnodepolys ? a : F->nnodepolys; p < b; p++)
    copy_poly(&F->buf[p - F->a], &ex[p - F->nnodepolys]);
}

static hoct_status fsrc_view(void *ctx, size_t a, size_t b, int threads,
                             const hoct_xpolygon **out, hoct_error *err) {
  fsrc *F = ctx;
  (void)threads; /* the source's own count, fixed when its caches were made */
  F->a = a;
  F->b = b;
  hoct_par_run(F->threads, (b - a + FILL_RUN - 1) / FILL_RUN, fill_task, F);
  for (int w = 0; w < F->threads; w++)
    if (F->fail[w]) return hoct_fail(err, HOCT_ERR_ARG, "surface polygons: a rebuild failed");
  *out = F->buf;
  return HOCT_OK;
}

hoct_status hoct_mesh_build_hsurface(const hoct_hsurface *s, const hoct_mesh_opts *opts,
                                     hoct_mesh **out, hoct_error *err) {
  *out = NULL;
  fsrc F;
  memset(&F, 0, sizeof F);
  F.s = s;
  F.threads = hoct_par_threads(opts ? opts->threads : 1);
  hoct_status st = HOCT_OK;
  uint8_t *nv = NULL;
  int depth = hoct_hsurface_depth(s);
  for (int l = 0; l <= depth; l++) F.nnodes += s->lv[l].n;
  size_t ne = 0;
  const hoct_xpolygon *ex = hoct_hsurface_explicit(s, &ne);
  F.lv_of = malloc((F.nnodes + 1) * sizeof *F.lv_of);
  F.idx_of = malloc((F.nnodes + 1) * sizeof *F.idx_of);
  F.cnt = malloc(F.nnodes + 1);
  F.nvpack = malloc((F.nnodes + 1) * sizeof *F.nvpack);
  F.poff = malloc((F.nnodes + 2) * sizeof *F.poff);
  F.buf = malloc(MH_VIEW_MAX * sizeof *F.buf);
  F.cache = calloc((size_t)F.threads, sizeof *F.cache);
  F.fail = calloc((size_t)F.threads, sizeof *F.fail);
  if (!F.lv_of || !F.idx_of || !F.cnt || !F.nvpack || !F.poff || !F.buf || !F.cache || !F.fail)
    goto nomem;
  for (int w = 0; w < F.threads; w++)
    if (!(F.cache[w] = hos_pcache_new())) goto nomem;
  {
    size_t k = 0;
    for (int l = 0; l <= depth; l++)
      for (size_t i = 0; i < s->lv[l].n; i++, k++) F.lv_of[k] = l, F.idx_of[k] = i;
  }
  hoct_par_run(F.threads, (F.nnodes + COUNT_RUN - 1) / COUNT_RUN, count_task, &F);
  for (int w = 0; w < F.threads; w++)
    if (F.fail[w]) {
      st = hoct_fail(err, HOCT_ERR_ARG, "surface polygons: a rebuild failed");
      goto done;
    }
  F.poff[0] = 0;
  for (size_t k = 0; k < F.nnodes; k++) F.poff[k + 1] = F.poff[k] + F.cnt[k];
  F.poff[F.nnodes + 1] = F.poff[F.nnodes]; /* a sentinel for the fill's scan */
  F.nnodepolys = F.poff[F.nnodes];
  size_t npolys = F.nnodepolys + ne, nverts = 0;
  nv = malloc(npolys + 1);
  if (!nv) goto nomem;
  for (size_t k = 0, p = 0; k < F.nnodes; k++)
    for (int i = 0; i < F.cnt[k]; i++, p++) nv[p] = (uint8_t)((F.nvpack[k] >> (5 * i)) & 31);
  for (size_t i = 0; i < ne; i++) {
    if (ex[i].n < 3 || ex[i].n > HOCT_XPOLYGON_MAX) {
      st = hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu has %d vertices", F.nnodepolys + i,
                     ex[i].n);
      goto done;
    }
    nv[F.nnodepolys + i] = (uint8_t)ex[i].n;
  }
  for (size_t p = 0; p < npolys; p++) nverts += nv[p];
  {
    mh_source src = {npolys, nverts, nv, fsrc_view, &F};
    st = hoct_mesh_build_source(&src, NULL, 0, opts, out, err);
  }
  goto done;
nomem:
  st = hoct_fail(err, HOCT_ERR_NOMEM, "mesh: out of memory");
done:
  if (F.cache)
    for (int w = 0; w < F.threads; w++) hos_pcache_free(F.cache[w]);
  free(F.cache);
  free(F.fail);
  free(F.lv_of), free(F.idx_of), free(F.cnt), free(F.nvpack), free(F.poff), free(F.buf);
  free(nv);
  return st;
}
