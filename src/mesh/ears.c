/* Step 5 of hoct_mesh_build: ear clipping, per loop, in the projection that drops a dominant
 * axis of the normal (B->axis, B->psign), with exact orientation tests. An ear is a strictly
 * convex vertex whose closed triangle holds no other vertex of the loop; such an ear always
 * exists in a simple loop, so a loop without one is an error naming its input polygon. A
 * loop of n vertices gives n - 2 triangles, each of strictly positive area. */
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"

/* Loops whose coordinates and weights are all below 2^19 in magnitude take the 64-bit
 * orientation test: each of its three products is below 2^58, so the sum is exact and the
 * sign the same as the 128-bit one's. */
#define ORIENT_SMALL ((int64_t)1 << 19)

static inline int orient2_small(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c,
                                int k, int s) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  int64_t ax = a->x[i], ay = a->x[j], aw = a->w;
  int64_t bx = b->x[i], by = b->x[j], bw = b->w;
  int64_t cx = c->x[i], cy = c->x[j], cw = c->w;
  int64_t d = ax * (by * cw - bw * cy) - ay * (bx * cw - bw * cx) + aw * (bx * cy - by * cx);
  int r = d > 0 ? 1 : d < 0 ? -1 : 0;
  return r * s;
}

static int orient2_wide(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c, int k,
                        int s) {
  int i = (k + 1) % 3, j = (k + 2) % 3;
  mesh_i128 ax = a->x[i], ay = a->x[j], aw = a->w;
  mesh_i128 bx = b->x[i], by = b->x[j], bw = b->w;
  mesh_i128 cx = c->x[i], cy = c->x[j], cw = c->w;
  mesh_i128 d = ax * (by * cw - bw * cy) - ay * (bx * cw - bw * cx) + aw * (bx * cy - by * cx);
  int r = d > 0 ? 1 : d < 0 ? -1 : 0;
  return r * s;
}

/* s carries the orientation sign; |s| = 2 marks a loop of small numbers (ORIENT_SMALL) */
static inline int orient2(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c,
                          int k, int s) {
  if (s == 2 || s == -2) return orient2_small(a, b, c, k, s / 2);
  return orient2_wide(a, b, c, k, s);
}

/* The loop being clipped: its vertex ids, and the projection. Loops of integer points
 * (w = 1) below ORIENT_SMALL, nearly all, are clipped on a copy of their projected
 * coordinates (xy, the second axis negated when s < 0 so that every test is a plain 2D cross
 * product of the same sign as orient2's); the others through orient2 on the exact points. */
typedef struct ear_loop {
  const mesh_state *B;
  const uint32_t *v;
  int k, s;
  const int32_t *xy; /* 2 per vertex */
} ear_loop;

__attribute__((always_inline)) static inline int ear_orient(const ear_loop *E, int a, int b,
                                                             int c, int flat) {
  if (flat) {
    const int32_t *A = E->xy + 2 * a, *P = E->xy + 2 * b, *C = E->xy + 2 * c;
    int64_t d = (int64_t)(P[0] - A[0]) * (C[1] - A[1]) - (int64_t)(P[1] - A[1]) * (C[0] - A[0]);
    return d > 0 ? 1 : d < 0 ? -1 : 0;
  }
  return orient2(mesh_vx(E->B, E->v[a]), mesh_vx(E->B, E->v[b]), mesh_vx(E->B, E->v[c]), E->k, E->s);
}

/* Ear clipping on loop places 0 .. n-1 (n >= 4); see ear_clip. */
__attribute__((always_inline)) static inline int ear_core(const ear_loop *E, size_t n,
                                                           uint32_t *out, int *prev, int *next,
                                                           uint8_t *convex, int flat) {
  const uint32_t *v = E->v;
  for (size_t i = 0; i < n; i++) {
    prev[i] = (int)(i ? i - 1 : n - 1);
    next[i] = (int)(i + 1 < n ? i + 1 : 0);
  }
  int allconvex = 1;
  for (size_t i = 0; i < n; i++) {
    convex[i] = ear_orient(E, prev[i], (int)i, next[i], flat) > 0;
    allconvex &= convex[i];
  }
  if (allconvex) {
    /* Every turn left and v[1 .. n-1] strictly increasing in angle around v[0] inside the
       half-plane left of v[0] -> v[1]: a simple, strictly convex loop (no three vertices
       collinear). No vertex then lies in the closed triangle of three others, so the clipping
       below takes the first ear it tries every time: (n-1, 0, 1), then (i-1, i, 1) for
       i = n-1 down to 3, the fan written here at O(n) tests instead of O(n^2). */
    int fan = 1;
    for (size_t i = 2; i < n && fan; i++)
      fan = ear_orient(E, 0, (int)i - 1, (int)i, flat) > 0 &&
            (i == 2 || ear_orient(E, 0, 1, (int)i, flat) > 0);
    if (fan) {
      out[0] = v[n - 1], out[1] = v[0], out[2] = v[1];
      out += 3;
      for (size_t i = n - 1; i >= 3; i--) {
        out[0] = v[i - 1], out[1] = v[i], out[2] = v[1];
        out += 3;
      }
      return 1;
    }
  }
  size_t left = n;
  int i = 0;
  size_t fails = 0;
  while (left > 3) {
    int p = prev[i], q = next[i];
    int ear = convex[i];
    if (ear) {
      /* every other vertex: a non-convex one inside, or any vertex on the diagonal p-q (a
         convex vertex can touch it from the far side), would leave a pinched remainder.
         The closed triangle p, i, q; the diagonal q-p first: most vertices lie beyond it */
      for (int j = next[q]; j != p; j = next[j]) {
        if (ear_orient(E, q, p, j, flat) >= 0 && ear_orient(E, p, i, j, flat) >= 0 &&
            ear_orient(E, i, q, j, flat) >= 0) {
          ear = 0;
          break;
        }
      }
    }
    if (!ear) {
      i = next[i];
      if (++fails > left) return -1;
      continue;
    }
    out[0] = v[p], out[1] = v[i], out[2] = v[q];
    out += 3;
    next[p] = q;
    prev[q] = p;
    left--;
    fails = 0;
    convex[p] = ear_orient(E, prev[p], p, q, flat) > 0;
    convex[q] = ear_orient(E, p, q, next[q], flat) > 0;
    i = p;
  }
  int p = prev[i], q = next[i];
  if (ear_orient(E, p, i, q, flat) <= 0) return -1;
  out[0] = v[p], out[1] = v[i], out[2] = v[q];
  return 1;
}

/* Ear clipping of one simple loop (counter-clockwise around the normal). Writes its n - 2
 * triangles to out. Returns 1, -1 when no ear is found. xy: room for 2 n coordinates. */
static int ear_clip(const mesh_state *B, const uint32_t *v, size_t n, int k, int s, uint32_t *out,
                    int *prev, int *next, uint8_t *convex, int32_t *xy) {
  int small = 1, unit = 1;
  for (size_t i = 0; i < n && small; i++) {
    const hoct_xpoint *X = mesh_vx(B, v[i]);
    for (int c = 0; c < 3; c++)
      if (X->x[c] >= ORIENT_SMALL || X->x[c] <= -ORIENT_SMALL) small = 0;
    if (X->w >= ORIENT_SMALL) small = 0;
    unit &= X->w == 1;
  }
  if (small) s *= 2;
  if (n == 3) {
    if (orient2(mesh_vx(B, v[0]), mesh_vx(B, v[1]), mesh_vx(B, v[2]), k, s) <= 0) return -1;
    out[0] = v[0], out[1] = v[1], out[2] = v[2];
    return 1;
  }
  ear_loop E = {B, v, k, s, xy};
  if (small && unit) {
    int a = (k + 1) % 3, b = (k + 2) % 3;
    for (size_t i = 0; i < n; i++) {
      const hoct_xpoint *X = mesh_vx(B, v[i]);
      xy[2 * i] = (int32_t)X->x[a];
      xy[2 * i + 1] = (int32_t)(s > 0 ? X->x[b] : -X->x[b]);
    }
    return ear_core(&E, n, out, prev, next, convex, 1);
  }
  return ear_core(&E, n, out, prev, next, convex, 0);
}

/* ---- in runs of regions -------------------------------------------------------------- */

/* Runs of regions clip straight into the triangle array (each region's first triangle is
 * known from the loop sizes); a run stops at its first failing region, and the first failing
 * run in order names the region one pass would have named. */
typedef struct ear_run {
  uint32_t r0, r1;
  int rc;           /* 1 ok, -1 no ear */
  size_t bad_n;
  uint32_t bad_p;
} ear_run;

typedef struct ear_job {
  const mesh_state *B;
  const uint32_t *lv;
  const size_t *loff;
  const uint32_t *lpoly;
  const size_t *toff; /* first triangle of each region */
  uint32_t *tri, *tpoly;
  size_t maxn;
  ear_run *runs;
  struct ear_scratch {
    int *prev, *next;
    uint8_t *convex;
    int32_t *xy;
  } *scr;
} ear_job;

static void ear_run_fn(void *ctx, size_t task, int worker) {
  ear_job *J = ctx;
  ear_run *R = &J->runs[task];
  struct ear_scratch *S = &J->scr[worker];
  R->rc = 1;
  for (uint32_t r = R->r0; r < R->r1; r++) {
    size_t o = J->loff[r], n = J->loff[r + 1] - o;
    uint32_t p = J->lpoly[r];
    int rc = n < 3 ? -1 : ear_clip(J->B, J->lv + o, n, J->B->axis[p], J->B->psign[p],
                                   J->tri + 3 * J->toff[r], S->prev, S->next, S->convex, S->xy);
    if (rc <= 0) {
      R->rc = rc;
      R->bad_n = n;
      R->bad_p = p;
      return;
    }
    for (size_t t = J->toff[r]; t < J->toff[r + 1]; t++) J->tpoly[t] = r;
  }
}

#define EAR_RUN 4096

static int ear_all(ear_job *J, uint32_t nreg, util_par_pool *pool, size_t *bad_n,
                   uint32_t *bad_p) {
  int threads = util_par_pool_threads(pool);
  size_t nruns = ((size_t)nreg + EAR_RUN - 1) / EAR_RUN;
  int rc = 1;
  J->runs = util_big_calloc(nruns + 1, sizeof *J->runs);
  J->scr = util_big_calloc((size_t)threads, sizeof *J->scr);
  if (!J->runs || !J->scr) rc = 0;
  for (int w = 0; rc && w < threads; w++) {
    J->scr[w].prev = util_big_alloc(J->maxn * sizeof(int));
    J->scr[w].next = util_big_alloc(J->maxn * sizeof(int));
    J->scr[w].convex = util_big_alloc(J->maxn);
    J->scr[w].xy = util_big_alloc(2 * J->maxn * sizeof(int32_t));
    if (!J->scr[w].prev || !J->scr[w].next || !J->scr[w].convex || !J->scr[w].xy) rc = 0;
  }
  if (rc) {
    for (size_t r = 0; r < nruns; r++) {
      J->runs[r].r0 = (uint32_t)(r * EAR_RUN);
      J->runs[r].r1 = (uint32_t)((r + 1) * EAR_RUN < nreg ? (r + 1) * EAR_RUN : nreg);
    }
    util_par_pool_run(pool, nruns, ear_run_fn, J);
    for (size_t r = 0; r < nruns; r++) {
      ear_run *R = &J->runs[r];
      if (R->rc != 1) {
        rc = R->rc;
        *bad_n = R->bad_n;
        *bad_p = R->bad_p;
        break;
      }
    }
  }
  if (J->scr)
    for (int w = 0; w < threads; w++)
      free(J->scr[w].prev), free(J->scr[w].next), free(J->scr[w].convex), free(J->scr[w].xy);
  free(J->runs);
  free(J->scr);
  return rc;
}

hoct_status mesh_ears(mesh_state *B) {
  hoct_error *err = B->err;
  util_blocks *bk = &B->bk;
  const uint32_t nreg = B->nreg;
  const size_t *loff = B->loff;
  size_t maxn = 3;
  size_t *toff = B->toff = util_blk_get(bk, ((size_t)nreg + 1) * sizeof *toff);
  if (!toff) return MESH_NOMEM(err);
  size_t nt = 0;
  for (uint32_t r = 0; r < nreg; r++) {
    size_t n = loff[r + 1] - loff[r];
    if (n > maxn) maxn = n;
    toff[r] = nt;
    if (n >= 3) nt += n - 2;
  }
  toff[nreg] = nt;
  B->nt = nt;
  B->tri = util_blk_get(bk, (3 * nt + 1) * sizeof *B->tri);
  B->tpoly = util_blk_get(bk, (nt + 1) * sizeof *B->tpoly);
  if (!B->tri || !B->tpoly) return MESH_NOMEM(err);
  ear_job J = {B, B->lv, loff, B->lpoly, toff, B->tri, B->tpoly, maxn, NULL, NULL};
  size_t bad_n = 0;
  uint32_t bad_p = 0;
  int rc = ear_all(&J, nreg, B->pool, &bad_n, &bad_p);
  if (rc == 0) return MESH_NOMEM(err);
  if (rc < 0)
    return hoct_fail(err, HOCT_ERR_ARG,
                     "mesh: no ear in the %zu-vertex polygon of input polygon %u "
                     "(not a simple planar loop)", bad_n, bad_p);
  return HOCT_OK;
}
