/* Step 6 of hoct_mesh_build: non-manifold edges and vertex duplication. The triangles'
 * edges are paired: an edge used twice, once each way, pairs its two triangles; an edge used
 * 2k times (T|T lines, docs/surface.md) is paired geometrically, each facet running along
 * the edge's direction with the next one around it, across the outside wedge they bound.
 * Corners (triangle, vertex) joined through paired edges form classes, and each class is one
 * output vertex: a vertex gets one copy per edge-connected fan of triangles. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"
#include "util/alloc.h"
#include "util/sort.h"


/* angle of the facet of half-edge (tri t, corner i) around its edge; used to pair
 * non-manifold edges */
typedef struct fan_item {
  double theta;
  uint32_t h;  /* half-edge = 3 t + i */
  int fwd;     /* runs from the smaller to the larger vertex id */
} fan_item;

static int fan_cmp(const void *a, const void *b) {
  double x = ((const fan_item *)a)->theta, y = ((const fan_item *)b)->theta;
  return x < y ? -1 : x > y;
}

/* Every union of step 6 joins two corners of one vertex (the corners at v of the two
 * triangles paired along an edge at v), and every triangle using an edge {v, w} has a corner
 * at v. So each vertex's classes follow from its own corners alone: its edge ends grouped by
 * the other vertex give each edge's use count and directions, and the facets of an edge used
 * 2k times are sorted around it from its smaller vertex, the same computation from either
 * end. The classes, and so their smallest corners (croot), are those of a union-find over
 * all corners; vertices are shared out among tasks. */
typedef struct fan_job {
  const mesh_state *B;
  const uint32_t *tri, *cstart, *cord;
  uint32_t *croot;
  size_t nv, vtask;
  struct fan_scr {
    uint64_t *g;
    uint32_t *par;
    size_t cap;
    fan_item *fan;
    size_t fancap;
  } *scr;
  size_t used[MESH_TASKS]; /* vertices with a corner */
  int fail;
} fan_job;

#define HEND3(h) ((h) - (h) % 3 + ((h) % 3 + 1) % 3)

/* the corner at vertex v of the triangle of half-edge h (which starts or ends at v) */
static inline uint32_t corner_at(const uint32_t *tri, uint32_t h, uint32_t v) {
  return tri[h] == v ? h : HEND3(h);
}

/* local index of corner c in the bucket cs[0 .. k) (increasing) */
static inline uint32_t local_of(const uint32_t *cs, size_t k, uint32_t c) {
  size_t lo = 0, hi = k;
  while (hi - lo > 1) {
    size_t mid = (lo + hi) / 2;
    if (cs[mid] <= c) lo = mid;
    else hi = mid;
  }
  return (uint32_t)lo;
}

static inline uint32_t lroot(uint32_t *p, uint32_t a) {
  while (p[a] != a) a = p[a] = p[p[a]];
  return a;
}

static inline void lunion(uint32_t *p, uint32_t a, uint32_t b) {
  a = lroot(p, a), b = lroot(p, b);
  if (a < b) p[b] = a;
  else if (b < a) p[a] = b;
}

/* Pairs the facets of non-manifold edge {va, vb} (half-edges hs, increasing) around it;
 * calls back with each pair (forward half-edge, the next backward one). Returns the number
 * of pairs written to pairs (0: left unpaired). */
static size_t fan_pairs(const mesh_state *B, const uint32_t *tri, uint32_t va, uint32_t vb,
                        const uint64_t *hs, size_t nf, fan_item *fan, uint32_t *pairs) {
  double A[3], Bv[3], E[3], a1[3], b1[3];
  mesh_index(mesh_vx(B, va), A);
  mesh_index(mesh_vx(B, vb), Bv);
  for (int k = 0; k < 3; k++) E[k] = Bv[k] - A[k];
  double el = sqrt(E[0] * E[0] + E[1] * E[1] + E[2] * E[2]);
  for (int k = 0; k < 3; k++) E[k] /= el;
  int mk = fabs(E[0]) < fabs(E[1]) ? (fabs(E[0]) < fabs(E[2]) ? 0 : 2)
                                    : (fabs(E[1]) < fabs(E[2]) ? 1 : 2);
  double t[3] = {0, 0, 0};
  t[mk] = 1;
  double dt = t[0] * E[0] + t[1] * E[1] + t[2] * E[2];
  for (int k = 0; k < 3; k++) a1[k] = t[k] - dt * E[k];
  double al = sqrt(a1[0] * a1[0] + a1[1] * a1[1] + a1[2] * a1[2]);
  for (int k = 0; k < 3; k++) a1[k] /= al;
  b1[0] = E[1] * a1[2] - E[2] * a1[1];
  b1[1] = E[2] * a1[0] - E[0] * a1[2];
  b1[2] = E[0] * a1[1] - E[1] * a1[0];
  size_t nfw = 0;
  for (size_t q = 0; q < nf; q++) {
    uint32_t h = (uint32_t)hs[q];
    uint32_t third = tri[h - h % 3 + (h % 3 + 2) % 3];
    double C[3], d[3];
    mesh_index(mesh_vx(B, third), C);
    for (int k = 0; k < 3; k++) d[k] = C[k] - A[k];
    fan[q].theta = atan2(d[0] * b1[0] + d[1] * b1[1] + d[2] * b1[2],
                         d[0] * a1[0] + d[1] * a1[1] + d[2] * a1[2]);
    fan[q].h = h;
    fan[q].fwd = tri[h] == va;
    nfw += (size_t)fan[q].fwd;
  }
  if (2 * nfw != nf) return 0;
  qsort(fan, nf, sizeof *fan, fan_cmp);
  for (size_t i = 0; i < nf; i++)
    if (fan[i].fwd == fan[(i + 1) % nf].fwd) return 0;
  size_t np = 0;
  for (size_t i = 0; i < nf; i++) {
    if (!fan[i].fwd) continue;
    /* a forward facet and the next (backward) one bound an outside wedge: for T|T lines
       these are the two facets of one cell, and pairing them lets the fans separate */
    pairs[2 * np] = fan[i].h, pairs[2 * np + 1] = fan[(i + 1) % nf].h;
    np++;
  }
  return np;
}

#define FAN_SMALL 32 /* a bit mask of corners */

/* The unions at v for non-manifold edge {v, w}, its half-edges hs (increasing): the facets
 * sorted around the edge from its smaller vertex. 0: out of memory. */
static int fan_union(fan_job *J, struct fan_scr *S, uint32_t v, uint32_t w, const uint64_t *hs,
                     size_t cnt, const uint32_t *cs, size_t k, uint32_t *par) {
  if (cnt > S->fancap) {
    free(S->fan);
    S->fancap = 2 * cnt;
    S->fan = util_malloc(S->fancap * (sizeof *S->fan + 2 * sizeof(uint32_t)));
    if (!S->fan) {
      S->fancap = 0;
      J->fail = 1;
      return 0;
    }
  }
  uint32_t *pairs = (uint32_t *)(S->fan + S->fancap);
  size_t np = fan_pairs(J->B, J->tri, v < w ? v : w, v < w ? w : v, hs, cnt, S->fan, pairs);
  for (size_t q = 0; q < np; q++)
    lunion(par, local_of(cs, k, corner_at(J->tri, pairs[2 * q], v)),
           local_of(cs, k, corner_at(J->tri, pairs[2 * q + 1], v)));
  return 1;
}

static void fan_task(void *ctx, size_t t, int worker) {
  fan_job *J = ctx;
  const uint32_t *tri = J->tri;
  struct fan_scr *S = &J->scr[worker];
  size_t v0 = t * J->vtask, v1 = v0 + J->vtask < J->nv ? v0 + J->vtask : J->nv, used = 0;
  for (size_t v = v0; v < v1; v++) {
    const uint32_t *cs = J->cord + J->cstart[v];
    size_t k = J->cstart[v + 1] - J->cstart[v];
    if (!k) continue;
    used++;
    if (2 * k > S->cap) {
      free(S->g), free(S->par);
      S->cap = 4 * k;
      S->g = util_malloc(S->cap * sizeof *S->g);
      S->par = util_malloc(S->cap * sizeof *S->par);
      if (!S->g || !S->par) {
        S->cap = 0;
        J->fail = 1;
        return;
      }
    }
    uint64_t *g = S->g;
    uint32_t *par = S->par;
    if (k <= FAN_SMALL) {
      /* a vertex of usual degree: each out-edge v -> w matched against every corner's
         in-edge and out-edge to w directly, cheaper than sorting its 2k ends */
      uint32_t ow[FAN_SMALL], iw[FAN_SMALL], match[FAN_SMALL], taken = 0;
      for (size_t i = 0; i < k; i++) {
        uint32_t c = cs[i], b = c - c % 3;
        ow[i] = tri[b + (c % 3 + 1) % 3];
        iw[i] = tri[b + (c % 3 + 2) % 3];
      }
      /* Nearly always every edge at v is used twice, once each way: then the first in-edge
         matching each out-edge is a different corner for each (the in-edges are the
         out-edges' ends, without repeats), and conversely a repeat on either side makes two
         out-edges find one in-edge, or one find none. */
      size_t i = 0;
      for (; i < k; i++) {
        size_t j = 0;
        while (j < k && iw[j] != ow[i]) j++;
        if (j == k || (taken >> j & 1)) break;
        taken |= 1u << j;
        match[i] = (uint32_t)j;
      }
      if (i == k) {
        /* the classes are the cycles of the matching, each found first at its smallest */
        uint32_t seen = 0;
        for (i = 0; i < k; i++) {
          if (seen >> i & 1) continue;
          uint32_t j = (uint32_t)i;
          do {
            seen |= 1u << j;
            J->croot[cs[j]] = cs[i];
            j = match[j];
          } while (j != i);
        }
        continue;
      }
      for (size_t i = 0; i < k; i++) par[i] = (uint32_t)i;
      for (size_t i = 0; i < k; i++) {
        uint32_t w = ow[i], co = 0, ci = 0, jin = 0, first = 1;
        for (size_t j = 0; j < k; j++) {
          co += ow[j] == w;
          if (ow[j] == w && j < i) first = 0;
          if (iw[j] == w) ci++, jin = (uint32_t)j;
        }
        if (co == 1 && ci == 1) {
          lunion(par, (uint32_t)i, jin); /* used twice, once each way */
          continue;
        }
        if (co + ci <= 2 || !first) continue; /* twice the same way; or done */
        /* non-manifold: its half-edges in increasing order, as the sorted path has them */
        size_t cnt = 0;
        for (size_t j = 0; j < k; j++) {
          uint32_t c = cs[j];
          if (ow[j] == w) g[cnt++] = (uint64_t)w << 32 | c;
          if (iw[j] == w) g[cnt++] = (uint64_t)w << 32 | (c - c % 3 + (c % 3 + 2) % 3);
        }
        for (size_t a = 1; a < cnt; a++) {
          uint64_t x = g[a];
          size_t j = a;
          while (j > 0 && g[j - 1] > x) g[j] = g[j - 1], j--;
          g[j] = x;
        }
        if (!fan_union(J, S, (uint32_t)v, w, g, cnt, cs, k, par)) return;
      }
      for (size_t i = 0; i < k; i++) J->croot[cs[i]] = cs[lroot(par, (uint32_t)i)];
      continue;
    }
    /* the edge ends at v: (other vertex << 32 | half-edge), sorted */
    size_t n = 2 * k;
    for (size_t i = 0; i < k; i++) {
      uint32_t c = cs[i], b = c - c % 3, nx = b + (c % 3 + 1) % 3, pv = b + (c % 3 + 2) % 3;
      g[2 * i] = (uint64_t)tri[nx] << 32 | c;
      g[2 * i + 1] = (uint64_t)tri[pv] << 32 | pv;
      par[i] = (uint32_t)i;
    }
    if (n <= 64) {
      for (size_t i = 1; i < n; i++) {
        uint64_t x = g[i];
        size_t j = i;
        while (j > 0 && g[j - 1] > x) g[j] = g[j - 1], j--;
        g[j] = x;
      }
    } else {
      qsort(g, n, sizeof *g, util_u64_cmp);
    }
    for (size_t i = 0, j; i < n; i = j) {
      j = i + 1;
      while (j < n && g[j] >> 32 == g[i] >> 32) j++;
      size_t cnt = j - i;
      if (cnt < 2) continue;
      if (cnt == 2) {
        uint32_t h1 = (uint32_t)g[i], h2 = (uint32_t)g[i + 1];
        if (tri[h1] != tri[HEND3(h2)]) continue; /* same direction: leave unpaired */
        lunion(par, local_of(cs, k, corner_at(tri, h1, (uint32_t)v)),
               local_of(cs, k, corner_at(tri, h2, (uint32_t)v)));
        continue;
      }
      if (!fan_union(J, S, (uint32_t)v, (uint32_t)(g[i] >> 32), g + i, cnt, cs, k, par)) return;
    }
    for (size_t i = 0; i < k; i++) J->croot[cs[i]] = cs[lroot(par, (uint32_t)i)];
  }
  J->used[t] = used;
}

/* Output vertices are the classes in order of their smallest corner: each task counts the
 * class roots in its range of corners, then numbers them from its prefix. */
typedef struct root_job {
  const uint32_t *croot, *tri;
  uint32_t *newid, *src;
  size_t nc, ctask;
  size_t cnt[MESH_TASKS];
} root_job;

static void root_count(void *ctx, size_t t, int worker) {
  (void)worker;
  root_job *J = ctx;
  size_t c0 = t * J->ctask, c1 = c0 + J->ctask < J->nc ? c0 + J->ctask : J->nc, n = 0;
  for (size_t c = c0; c < c1; c++) n += J->croot[c] == c;
  J->cnt[t] = n;
}

static void root_number(void *ctx, size_t t, int worker) {
  (void)worker;
  root_job *J = ctx;
  size_t c0 = t * J->ctask, c1 = c0 + J->ctask < J->nc ? c0 + J->ctask : J->nc;
  uint32_t id = (uint32_t)J->cnt[t];
  for (size_t c = c0; c < c1; c++)
    if (J->croot[c] == c) {
      J->newid[c] = id;
      J->src[id++] = J->tri[c];
    }
}


hoct_status mesh_fans(mesh_state *B) {
  util_blocks *bk = &B->bk;
  const size_t nv = B->nv, nth = 3 * B->nt;
  const int nthr = B->nthr;
  const uint32_t *tri = B->tri;
  size_t nov = 0, distinct = 0;
  /* the corners by vertex (cstart: each vertex's first), their classes (croot: the smallest
     corner of each) */
  uint32_t *cord = util_blk_get(bk, (nth + 1) * sizeof *cord);
  uint32_t *cstart = util_blk_get(bk, (nv + 1) * sizeof *cstart);
  B->croot = util_blk_get(bk, (nth + 1) * sizeof *B->croot);
  B->newid = util_blk_get(bk, (nth + 1) * sizeof *B->newid);
  B->src = util_blk_get(bk, (nth + 1) * sizeof *B->src);
  fan_job FJ;
  memset(&FJ, 0, sizeof FJ);
  int ok = cord && cstart && B->croot && B->newid && B->src &&
           util_psort(B->pool, bk, tri, nth, nv, cstart, cord);
  if (ok) {
    FJ.B = B, FJ.tri = tri, FJ.cstart = cstart, FJ.cord = cord, FJ.croot = B->croot, FJ.nv = nv;
    FJ.vtask = nv / MESH_TASKS + 1;
    FJ.scr = util_blk_calloc(bk, (size_t)nthr, sizeof *FJ.scr);
    if (FJ.scr) util_par_pool_run(B->pool, (nv + FJ.vtask - 1) / FJ.vtask, fan_task, &FJ);
    if (FJ.scr)
      for (int w = 0; w < nthr; w++) free(FJ.scr[w].g), free(FJ.scr[w].par), free(FJ.scr[w].fan);
    ok = FJ.scr && !FJ.fail;
    util_blk_put(bk, FJ.scr);
  }
  util_blk_put(bk, cord), util_blk_put(bk, cstart);
  if (!ok) return MESH_NOMEM(B->err);
  for (size_t t = 0; t < MESH_TASKS; t++) distinct += FJ.used[t];
  /* one output vertex per (vertex, umbrella) */
  root_job RJ;
  memset(&RJ, 0, sizeof RJ);
  RJ.croot = B->croot, RJ.tri = tri, RJ.newid = B->newid, RJ.src = B->src, RJ.nc = nth;
  RJ.ctask = nth / MESH_TASKS + 1;
  size_t nrt = (nth + RJ.ctask - 1) / RJ.ctask;
  util_par_pool_run(B->pool, nrt, root_count, &RJ);
  for (size_t t = 0; t < nrt; t++) {
    size_t c = RJ.cnt[t];
    RJ.cnt[t] = nov;
    nov += c;
  }
  util_par_pool_run(B->pool, nrt, root_number, &RJ);
  B->nov = nov;
  B->info.duplicated_vertices = nov - distinct;
  return HOCT_OK;
}
