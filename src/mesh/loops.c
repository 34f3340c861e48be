/* Step 4 of hoct_mesh_build: boundary loops and collinear vertices. A region's boundary is
 * its half-edges whose twin is not in the region, chained through a per-vertex "next" entry
 * (a second use of a vertex would be a pinch, reported as an error: step 3 never makes one).
 * A vertex collinear with its two neighbours (exactly) in every loop that uses it is dropped
 * from all of them; a vertex that is a corner of any loop is kept everywhere, so no
 * T-junction comes back. */
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"
#include "util/alloc.h"
#include "util/sort.h"

/* Exact: are vertices a, b, c collinear? Packed-key vertices in 64 bits (differences below
 * 2^22, products below 2^44), the others through mesh_collinear's 128-bit cross product. */
static int collinear_v(const mesh_state *B, uint32_t a, uint32_t b, uint32_t c) {
  const hoct_xpoint *A = mesh_vx(B, a), *P = mesh_vx(B, b), *C = mesh_vx(B, c);
  if (!(B->vsmall[a] & B->vsmall[b] & B->vsmall[c])) return mesh_collinear(A, P, C);
  int64_t u0 = P->x[0] - A->x[0], u1 = P->x[1] - A->x[1], u2 = P->x[2] - A->x[2];
  int64_t e0 = C->x[0] - A->x[0], e1 = C->x[1] - A->x[1], e2 = C->x[2] - A->x[2];
  return u1 * e2 == u2 * e1 && u2 * e0 == u0 * e2 && u0 * e1 == u1 * e0;
}

/* By runs of regions: each task chains its regions' boundaries into a buffer of its own
 * (per-worker vertex stamps: regions share vertices) and marks each loop place whose vertex
 * is not collinear with its neighbours; the buffers are then joined in order. A task stops
 * at its first failing region; the first one in order is the one reported. */
typedef struct loop_out {
  util_u32vec lv;
  uint8_t *fl;  /* per place: a corner of this loop */
  size_t kept;  /* places whose vertex is kept */
  uint32_t bad_r, bad_p;
  int bad;      /* 0 ok, 1 not simple, 2 not one loop, 3 out of memory */
} loop_out;

typedef struct loop_job {
  const mesh_state *B;
  const uint32_t *region, *twin, *hend, *rstart, *rorder;
  const uint8_t *corner;
  uint32_t nreg;
  size_t rtask;
  uint32_t *lpoly, *lvout;
  size_t *loff;
  loop_out *out;
  uint32_t **bstamp, **nextb; /* per worker */
} loop_job;

static void loop_task(void *ctx, size_t t, int worker) {
  loop_job *J = ctx;
  const mesh_state *B = J->B;
  loop_out *O = &J->out[t];
  uint32_t *bstamp = J->bstamp[worker], *nextb = J->nextb[worker];
  size_t r0 = t * J->rtask, r1 = r0 + J->rtask < J->nreg ? r0 + J->rtask : J->nreg;
  O->bad = 0;
  for (size_t rr = r0; rr < r1; rr++) {
    uint32_t r = (uint32_t)rr;
    J->loff[r] = O->lv.n;
    size_t nb = 0;
    uint32_t first = UINT32_MAX;
    for (size_t q = J->rstart[r]; q < J->rstart[r + 1]; q++) {
      uint32_t p = J->rorder[q];
      J->lpoly[r] = p;
      for (size_t h = B->off[p]; h < B->off[p + 1]; h++) {
        if (J->twin[h] != UINT32_MAX && J->region[J->twin[h]] == r) continue;
        uint32_t v = B->pv[h];
        if (bstamp[v] == r) {
          O->bad = 1, O->bad_r = r, O->bad_p = p;
          return;
        }
        bstamp[v] = r;
        nextb[v] = (uint32_t)h;
        if (first == UINT32_MAX) first = (uint32_t)h;
        nb++;
      }
    }
    uint32_t h = first;
    size_t cnt = 0;
    do {
      if (!util_u32_push(&O->lv, B->pv[h])) {
        O->bad = 3, O->bad_r = r;
        return;
      }
      cnt++;
      uint32_t v = J->hend[h];
      if (bstamp[v] != r || cnt > nb) break;
      h = nextb[v];
    } while (h != first);
    if (cnt != nb || h != first) {
      O->bad = 2, O->bad_r = r, O->bad_p = J->lpoly[r];
      return;
    }
  }
  /* corners: vertices that are not collinear with their neighbours in some loop */
  O->fl = util_malloc(O->lv.n + 1);
  if (!O->fl) {
    O->bad = 3, O->bad_r = (uint32_t)r0;
    return;
  }
  for (size_t rr = r0; rr < r1; rr++) {
    size_t o = J->loff[rr], n = (rr + 1 < r1 ? J->loff[rr + 1] : O->lv.n) - o;
    const uint32_t *L = O->lv.a + o;
    for (size_t i = 0; i < n; i++) {
      uint32_t a = L[i ? i - 1 : n - 1], b = L[i], c = L[i + 1 < n ? i + 1 : 0];
      O->fl[o + i] = !collinear_v(B, a, b, c);
    }
  }
}

/* the kept places of a task's regions, counted, then written from the task's prefix (loff
 * is still per task when counting, global when writing) */
static void keep_count(void *ctx, size_t t, int worker) {
  (void)worker;
  loop_job *J = ctx;
  loop_out *O = &J->out[t];
  size_t k = 0;
  for (size_t i = 0; i < O->lv.n; i++) k += J->corner[O->lv.a[i]];
  O->kept = k;
}

static void keep_write(void *ctx, size_t t, int worker) {
  (void)worker;
  loop_job *J = ctx;
  loop_out *O = &J->out[t];
  size_t r0 = t * J->rtask, r1 = r0 + J->rtask < J->nreg ? r0 + J->rtask : J->nreg;
  size_t w = O->kept;
  for (size_t r = r0; r < r1; r++) {
    size_t o = J->loff[r], e = r + 1 < r1 ? J->loff[r + 1] : O->lv.n;
    J->loff[r] = w;
    for (size_t i = o; i < e; i++)
      if (J->corner[O->lv.a[i]]) J->lvout[w++] = O->lv.a[i];
  }
}


hoct_status mesh_loops(mesh_state *B) {
  hoct_error *err = B->err;
  util_blocks *bk = &B->bk;
  const size_t np = B->np, nv = B->nv;
  const uint32_t nreg = B->nreg;
  const int nthr = B->nthr;
  hoct_status st = HOCT_OK;
  uint32_t *rstart = util_blk_calloc(bk, (size_t)nreg + 2, sizeof *rstart);
  uint32_t *rorder = util_blk_get(bk, (np + 1) * sizeof *rorder);
  B->loff = util_blk_get(bk, ((size_t)nreg + 1) * sizeof *B->loff);
  B->lpoly = util_blk_get(bk, ((size_t)nreg + 1) * sizeof *B->lpoly);
  uint8_t *corner = util_blk_calloc(bk, nv + 1, 1);
  loop_job LP;
  memset(&LP, 0, sizeof LP);
  size_t nlt = 0;
  int ok = rstart && rorder && B->loff && B->lpoly && corner &&
           util_psort(B->pool, bk, B->region, np, (size_t)nreg, rstart, rorder);
  if (ok) {
    LP.B = B, LP.region = B->region, LP.twin = B->twin, LP.hend = B->hend;
    LP.rstart = rstart, LP.rorder = rorder, LP.corner = corner, LP.nreg = nreg;
    LP.rtask = nreg / MESH_TASKS + 1, LP.lpoly = B->lpoly, LP.loff = B->loff;
    nlt = ((size_t)nreg + LP.rtask - 1) / LP.rtask;
    LP.out = util_blk_calloc(bk, nlt + 1, sizeof *LP.out);
    LP.bstamp = util_blk_calloc(bk, (size_t)nthr, sizeof *LP.bstamp);
    LP.nextb = util_blk_calloc(bk, (size_t)nthr, sizeof *LP.nextb);
    ok = LP.out && LP.bstamp && LP.nextb;
  }
  for (int w = 0; ok && w < nthr; w++) {
    LP.bstamp[w] = util_blk_get(bk, (nv + 1) * sizeof **LP.bstamp);
    LP.nextb[w] = util_blk_get(bk, (nv + 1) * sizeof **LP.nextb);
    ok = LP.bstamp[w] && LP.nextb[w];
    if (ok) memset(LP.bstamp[w], 0xff, (nv + 1) * sizeof **LP.bstamp);
  }
  if (ok) util_par_pool_run(B->pool, nlt, loop_task, &LP);
  size_t total = 0;
  for (size_t t = 0; ok && t < nlt; t++) {
    loop_out *O = &LP.out[t];
    if (O->bad == 3) ok = 0;
    else if (O->bad == 1)
      st = hoct_fail(err, HOCT_ERR_ARG, "mesh: merged region of polygon %u is not simple",
                     O->bad_p);
    else if (O->bad == 2)
      st = hoct_fail(err, HOCT_ERR_ARG,
                     "mesh: boundary of polygon %u's region is not one loop", O->bad_p);
    if (O->bad) break;
    for (size_t i = 0; i < O->lv.n; i++) corner[O->lv.a[i]] |= O->fl[i];
    total += O->lv.n;
  }
  if (ok && st == HOCT_OK) {
    util_par_pool_run(B->pool, nlt, keep_count, &LP);
    size_t kept = 0;
    for (size_t t = 0; t < nlt; t++) {
      size_t k = LP.out[t].kept;
      LP.out[t].kept = kept;
      kept += k;
    }
    B->lv = LP.lvout = util_blk_get(bk, (kept + 1) * sizeof *B->lv);
    if (B->lv) {
      B->nlv = kept;
      util_par_pool_run(B->pool, nlt, keep_write, &LP);
      B->loff[nreg] = kept;
      B->info.dropped_vertices = total - kept;
    } else {
      ok = 0;
    }
  }
  for (size_t t = 0; LP.out && t < nlt; t++) free(LP.out[t].lv.a), free(LP.out[t].fl);
  for (int w = 0; w < nthr && LP.bstamp && LP.nextb; w++)
    util_blk_put(bk, LP.bstamp[w]), util_blk_put(bk, LP.nextb[w]);
  util_blk_put(bk, LP.out), util_blk_put(bk, LP.bstamp), util_blk_put(bk, LP.nextb);
  util_blk_put(bk, rstart), util_blk_put(bk, rorder), util_blk_put(bk, corner);
  /* what the later steps do not need goes back for them to reuse */
  util_blk_put(bk, B->hend), B->hend = NULL;
  util_blk_put(bk, B->twin), B->twin = NULL;
  util_blk_put(bk, B->region), B->region = NULL;
  if (!ok) st = MESH_NOMEM(err);
  return st;
}
