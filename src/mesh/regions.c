/* Step 3 of hoct_mesh_build, second half: the regions. Grown breadth first from a seed, one
 * polygon at a time across twins (twins.c); a polygon joins only when the region stays a
 * topological disk: its shared edges with the region form one contiguous chain (not the
 * whole polygon), and none of its other vertices is already on the region's boundary (a
 * per-vertex boundary count). So every region's boundary is one simple loop. A region
 * stops growing at B->maxv boundary vertices. */
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"
#include "util/sort.h"

/* Step 3 by runs of plane buckets: in each, seeds in polygon order, regions labelled by
 * their seed polygon (renumbered after, in seed order, so as one pass over all polygons). */
typedef struct grow_job {
  const mesh_state *B;
  const uint32_t *twin, *kstart, *korder;
  uint32_t *region;
  size_t maxv, ktask;
  struct grow_scr {
    uint32_t *queue, *bcount, *bstamp;
    size_t qcap; /* worker 0's holds every half-edge (a region pushes each at most once,
                    so it never grows); the others grow theirs */
    uint8_t *shared;
  } *scr; /* per worker */
  int fail;
} grow_job;

/* room for m more entries in a worker's queue; 0 when out of memory */
static int grow_room(struct grow_scr *S, size_t qt, size_t m) {
  uint32_t *q = util_grow(S->queue, &S->qcap, qt + m, sizeof *q, 4096);
  if (!q) return 0;
  S->queue = q;
  return 1;
}

static void grow_task(void *ctx, size_t task, int worker) {
  grow_job *J = ctx;
  const mesh_state *B = J->B;
  const uint32_t *twin = J->twin;
  struct grow_scr *S = &J->scr[worker];
  uint32_t *region = J->region, *queue = S->queue;
  uint32_t *bcount = S->bcount, *bstamp = S->bstamp;
  uint8_t *shared = J->scr[worker].shared;
  size_t k0 = task * J->ktask, k1 = k0 + J->ktask < MESH_GROW_KEYS ? k0 + J->ktask : MESH_GROW_KEYS;
  const size_t maxv = J->maxv;
#define BC(v) (bstamp[v] == r ? bcount[v] : 0u)
#define BUMP(v, d)                                                  \
  do {                                                              \
    if (bstamp[v] != r) bstamp[v] = r, bcount[v] = 0;               \
    bcount[v] += (uint32_t)(d);                                     \
  } while (0)
#define ROOM(m)                                                     \
  do {                                                              \
    if (!grow_room(S, qt, m)) {                                     \
      J->fail = 1;                                                  \
      return;                                                       \
    }                                                               \
    queue = S->queue;                                               \
  } while (0)
#define PUSH(x) (queue[qt++] = (x))
  for (size_t ix = J->kstart[k0]; ix < J->kstart[k1]; ix++) {
    uint32_t seed = J->korder[ix];
    if (region[seed] != UINT32_MAX) continue;
    uint32_t r = seed;
    region[seed] = r;
    size_t qh = 0, qt = 0;
    size_t bsize = B->off[seed + 1] - B->off[seed];
    ROOM(bsize);
    for (size_t h = B->off[seed]; h < B->off[seed + 1]; h++) {
      BUMP(B->pv[h], 1);
      if (twin[h] != UINT32_MAX && region[twin[h]] == UINT32_MAX) PUSH(twin[h]);
    }
    while (qh < qt) {
      uint32_t q = queue[qh++];
      if (region[q] != UINT32_MAX) continue;
      size_t o = B->off[q], n = B->off[q + 1] - o, ns = 0;
      for (size_t i = 0; i < n; i++) {
        uint32_t t = twin[o + i];
        shared[i] = t != UINT32_MAX && region[t] == r;
        ns += shared[i];
      }
      if (ns == 0 || ns == n) continue;
      size_t runs = 0, s0 = 0;
      for (size_t i = 0; i < n; i++)
        if (shared[i] && !shared[i ? i - 1 : n - 1]) runs++, s0 = i;
      if (runs != 1) continue;
      if (bsize - ns + (n - ns) > maxv || bsize - ns + (n - ns) < 3) continue;
      /* vertices after the run's end vertex, up to the vertex before its start (no
         divisions: these indices stay below 2 n) */
      size_t e0 = s0 + ns - 1 < n ? s0 + ns - 1 : s0 + ns - 1 - n; /* last shared edge */
      int ok = 1;
      for (size_t i = e0 + 2 < n ? e0 + 2 : e0 + 2 - n; i != s0; i = i + 1 < n ? i + 1 : 0)
        if (BC(B->pv[o + i])) {
          ok = 0;
          break;
        }
      if (!ok) continue;
      region[q] = r;
      bsize = bsize - ns + (n - ns);
      ROOM(n);
      for (size_t i = 0; i < n; i++) {
        if (shared[i]) {
          BUMP(B->pv[o + (i + 1 < n ? i + 1 : 0)], -1);
        } else {
          BUMP(B->pv[o + i], 1);
          uint32_t t = twin[o + i];
          if (t != UINT32_MAX && region[t] == UINT32_MAX) PUSH(t);
        }
      }
    }
  }
#undef BC
#undef BUMP
#undef ROOM
#undef PUSH
}

hoct_status mesh_regions(mesh_state *B) {
  util_blocks *bk = &B->bk;
  const size_t np = B->np, nv = B->nv, nh = B->nh;
  const int nthr = B->nthr;
  B->region = util_blk_get(bk, (np + 1) * sizeof *B->region);
  uint32_t *queue = util_blk_get(bk, (nh + 1) * sizeof *queue);
  uint32_t *bcount = util_blk_calloc(bk, nv + 1, sizeof *bcount);
  uint32_t *bstamp = util_blk_get(bk, (nv + 1) * sizeof *bstamp);
  size_t maxpn = 0;
  for (size_t p = 0; p < np; p++)
    if (B->off[p + 1] - B->off[p] > maxpn) maxpn = B->off[p + 1] - B->off[p];
  uint8_t *shared = util_blk_get(bk, maxpn + 1);
  uint32_t *region = B->region, nreg = 0;
  grow_job GJ;
  memset(&GJ, 0, sizeof GJ);
  uint32_t *kstart = NULL, *korder = NULL;
  int ok = region && queue && bcount && bstamp && shared;
  if (ok) {
    for (size_t p = 0; p < np; p++) region[p] = UINT32_MAX;
    GJ.B = B, GJ.twin = B->twin, GJ.region = region, GJ.maxv = B->maxv;
    GJ.ktask = MESH_GROW_KEYS / MESH_TASKS + 1;
    kstart = util_blk_get(bk, (MESH_GROW_KEYS + 1) * sizeof *kstart);
    korder = util_blk_get(bk, (np + 1) * sizeof *korder);
    GJ.scr = util_blk_calloc(bk, (size_t)nthr, sizeof *GJ.scr);
    ok = kstart && korder && GJ.scr &&
         util_psort(B->pool, bk, B->pkey, np, MESH_GROW_KEYS, kstart, korder);
  }
  for (int w = 0; ok && w < nthr; w++) {
    /* worker 0 takes the arrays above; its queue holds every half-edge */
    struct grow_scr *S = &GJ.scr[w];
    S->queue = w ? NULL : queue;
    S->qcap = w ? 0 : nh + 1;
    S->bcount = w ? util_blk_get(bk, (nv + 1) * sizeof *S->bcount) : bcount;
    S->bstamp = w ? util_blk_get(bk, (nv + 1) * sizeof *S->bstamp) : bstamp;
    S->shared = w ? util_blk_get(bk, maxpn + 1) : shared;
    ok = (S->queue || w) && S->bcount && S->bstamp && S->shared;
    if (ok) memset(S->bstamp, 0xff, (nv + 1) * sizeof *S->bstamp);
  }
  GJ.kstart = kstart, GJ.korder = korder;
  if (ok) util_par_pool_run(B->pool, (MESH_GROW_KEYS + GJ.ktask - 1) / GJ.ktask, grow_task, &GJ);
  for (int w = 1; w < nthr && GJ.scr; w++) {
    struct grow_scr *S = &GJ.scr[w];
    free(S->queue), util_blk_put(bk, S->bcount), util_blk_put(bk, S->bstamp);
    util_blk_put(bk, S->shared);
  }
  util_blk_put(bk, GJ.scr), util_blk_put(bk, kstart), util_blk_put(bk, korder);
  util_blk_put(bk, queue), util_blk_put(bk, bcount), util_blk_put(bk, bstamp);
  util_blk_put(bk, shared);
  util_blk_put(bk, B->pkey), B->pkey = NULL;
  if (!ok || GJ.fail) return MESH_NOMEM(B->err);
  /* regions numbered in seed order; a member's seed comes before it */
  for (size_t p = 0; p < np; p++)
    region[p] = region[p] == p ? nreg++ : region[region[p]];
  B->nreg = nreg;
  return HOCT_OK;
}
