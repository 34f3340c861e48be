/* Step 3 of hoct_mesh_build, first half: the half-edges and their twins. Half-edges are
 * sorted by their smaller vertex (a counting sort) and each vertex's few grouped by the
 * larger one: an edge used by exactly two polygons, once in each direction, on the same
 * oriented plane and neither free, joins its two polygons' half-edges as twins (the merge
 * grows regions across them, regions.c). Edges used more than twice are counted. */
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"
#include "util/sort.h"

/* The half-edge arrays, by runs of polygons: polygon, end vertex, and the smaller vertex
 * (the key of the sort by vertex); and each polygon's plane bucket. */
typedef struct hedge_job {
  const mesh_state *B;
  uint32_t *hpoly, *hend, *hkey;
  size_t np, ptask;
  uint32_t *pkey; /* per polygon: its step 3 bucket (grow_key) */
} hedge_job;

/* the plane bucket of polygon p (MESH_GROW_KEYS) */
static inline uint32_t grow_key(const mesh_state *B, size_t p) {
  if (B->isfree[p]) return 2 * HOCT_DIR_COUNT * MESH_GROW_MOD;
  const hoct_plane *pl = &B->plane[p];
  return (uint32_t)(2 * pl->dir + (pl->sign > 0)) * MESH_GROW_MOD +
         (uint32_t)((uint64_t)pl->d % MESH_GROW_MOD);
}

static void hedge_task(void *ctx, size_t t, int worker) {
  (void)worker;
  hedge_job *J = ctx;
  const mesh_state *B = J->B;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  for (size_t p = p0; p < p1; p++) {
    uint32_t o = B->off[p], e = B->off[p + 1];
    J->pkey[p] = grow_key(B, p);
    for (uint32_t h = o; h < e; h++) {
      uint32_t a = B->pv[h], b = B->pv[h + 1 == e ? o : h + 1];
      J->hpoly[h] = (uint32_t)p;
      J->hend[h] = b;
      J->hkey[h] = a < b ? a : b;
    }
  }
}


/* the bucket's half-edges as (larger vertex << 32 | half-edge), sorted: groups of one edge,
 * each in increasing half-edge order */

static void pair_group(const uint32_t *ord, size_t k, const uint32_t *start,
                       const uint32_t *end, uint64_t *g) {
  for (size_t i = 0; i < k; i++) {
    uint32_t h = ord[i], m = start[h] > end[h] ? start[h] : end[h];
    uint64_t x = (uint64_t)m << 32 | h;
    size_t j = i;
    if (k > 32) { /* a vertex of high degree */
      g[i] = x;
      continue;
    }
    while (j > 0 && g[j - 1] > x) g[j] = g[j - 1], j--;
    g[j] = x;
  }
  if (k > 32) qsort(g, k, sizeof *g, util_u64_cmp);
}

typedef struct twin_job {
  const mesh_state *B;
  const uint32_t *hpoly, *hend, *vend, *ord;
  uint32_t *twin;  /* per half-edge: its twin's polygon (UINT32_MAX: none) */
  size_t nv, vtask;
  int merge;
  size_t nonmanifold[MESH_TASKS];
  uint64_t **g;   /* per worker */
  size_t *gcap;
  int fail;
} twin_job;

static void twin_task(void *ctx, size_t t, int worker) {
  twin_job *J = ctx;
  const mesh_state *B = J->B;
  size_t v0 = t * J->vtask, v1 = v0 + J->vtask < J->nv ? v0 + J->vtask : J->nv, nm = 0;
  for (size_t v = v0; v < v1; v++) {
    size_t s = v ? J->vend[v - 1] : 0, k = J->vend[v] - s;
    if (k > J->gcap[worker]) {
      free(J->g[worker]);
      J->gcap[worker] = 2 * k;
      J->g[worker] = util_big_alloc(J->gcap[worker] * sizeof **J->g);
      if (!J->g[worker]) {
        J->gcap[worker] = 0;
        J->fail = 1;
        return;
      }
    }
    uint64_t *g = J->g[worker];
    pair_group(J->ord + s, k, B->pv, J->hend, g);
    for (size_t i = 0; i < k;) {
      size_t j = i + 1;
      while (j < k && g[j] >> 32 == g[i] >> 32) j++;
      /* one edge: [fwd count, bwd count] and one half-edge of each direction */
      uint32_t c[2] = {0, 0}, hh[2] = {0, 0};
      for (size_t q = i; q < j; q++) {
        uint32_t h = (uint32_t)g[q];
        int f = B->pv[h] < J->hend[h] ? 0 : 1;
        c[f]++;
        hh[f] = h;
      }
      if (c[0] + c[1] > 2) nm++;
      for (size_t q = i; q < j; q++) J->twin[(uint32_t)g[q]] = UINT32_MAX;
      if (c[0] == 1 && c[1] == 1) {
        uint32_t p = J->hpoly[hh[0]], q = J->hpoly[hh[1]];
        if (J->merge && !B->isfree[p] && !B->isfree[q] &&
            hoct_plane_cmp(&B->plane[p], &B->plane[q]) == 0)
          J->twin[hh[0]] = q, J->twin[hh[1]] = p; /* each one's twin's polygon */
      }
      i = j;
    }
  }
  J->nonmanifold[t] = nm;
}


hoct_status mesh_twins(mesh_state *B) {
  hoct_error *err = B->err;
  util_blocks *bk = &B->bk;
  const size_t np = B->np, nv = B->nv, nh = B->nh;
  const int nthr = B->nthr;
  hoct_status st = HOCT_OK;
  twin_job TJ;
  memset(&TJ, 0, sizeof TJ);
  uint32_t *hpoly = util_blk_get(bk, (nh + 1) * sizeof *hpoly);
  B->hend = util_blk_get(bk, (nh + 1) * sizeof *B->hend);
  B->twin = util_blk_get(bk, (nh + 1) * sizeof *B->twin);
  uint32_t *ord = util_blk_get(bk, (nh + 1) * sizeof *ord);
  uint32_t *vstart = util_blk_get(bk, (nv + 1) * sizeof *vstart);
  TJ.g = util_blk_calloc(bk, (size_t)nthr, sizeof *TJ.g);
  TJ.gcap = util_blk_calloc(bk, (size_t)nthr, sizeof *TJ.gcap);
  B->pkey = util_blk_get(bk, (np + 1) * sizeof *B->pkey);
  if (!hpoly || !B->hend || !B->twin || !ord || !vstart || !TJ.g || !TJ.gcap || !B->pkey) {
    st = MESH_NOMEM(err);
    goto done;
  }
  /* twin holds the sort keys until the twins are found */
  hedge_job HJ = {B, hpoly, B->hend, B->twin, np, np / MESH_TASKS + 1, B->pkey};
  util_par_pool_run(B->pool, (np + HJ.ptask - 1) / HJ.ptask, hedge_task, &HJ);
  if (!util_psort(B->pool, bk, B->twin, nh, nv, vstart, ord)) {
    st = MESH_NOMEM(err);
    goto done;
  }
  TJ.B = B;
  TJ.hpoly = hpoly;
  TJ.hend = B->hend;
  TJ.vend = vstart + 1; /* the end of each vertex's bucket */
  TJ.ord = ord;
  TJ.twin = B->twin;
  TJ.nv = nv;
  TJ.vtask = nv / MESH_TASKS + 1;
  TJ.merge = B->merge;
  size_t ntt = (nv + TJ.vtask - 1) / TJ.vtask;
  util_par_pool_run(B->pool, ntt, twin_task, &TJ);
  if (TJ.fail) {
    st = MESH_NOMEM(err);
    goto done;
  }
  size_t nonmanifold = 0;
  for (size_t t = 0; t < ntt; t++) nonmanifold += TJ.nonmanifold[t];
  B->info.nonmanifold_edges = nonmanifold;
done:
  if (TJ.g)
    for (int w = 0; w < nthr; w++) util_blk_put(bk, TJ.g[w]);
  util_blk_put(bk, TJ.g), util_blk_put(bk, TJ.gcap);
  util_blk_put(bk, hpoly), util_blk_put(bk, ord), util_blk_put(bk, vstart);
  return st;
}
