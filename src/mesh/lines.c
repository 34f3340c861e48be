/* Step 2 of hoct_mesh_build: no T-junctions. Every edge is keyed by its exact straight line
 * (primitive direction, and the moment p x dir as a reduced rational); per line, the end
 * points of its edges are sorted by their exact parameter x . dir / w, and each edge gets
 * the points strictly between its ends, in order. Then the polygons are rewritten with their
 * split edges. docs/mesh.md, step 2, says why this finds every T-junction. */
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"
#include "util/alloc.h"
#include "util/sort.h"

/* ---- sorting points along a line ------------------------------------------------------- */

typedef struct line_pt {
  uint32_t v;
  mesh_i128 num; /* x . dir */
  int64_t w;
} line_pt;

static int lp_cmp(const line_pt *a, const line_pt *b) {
  if (a->w == b->w) return a->num < b->num ? -1 : a->num > b->num; /* most points: w = 1 */
  mesh_i128 l = a->num * b->w, r = b->num * a->w;
  return l < r ? -1 : l > r;
}

static void lp_sort(line_pt *a, line_pt *tmp, size_t n) {
  if (n < 16) {
    for (size_t i = 1; i < n; i++) {
      line_pt x = a[i];
      size_t j = i;
      while (j > 0 && lp_cmp(&a[j - 1], &x) > 0) {
        a[j] = a[j - 1];
        j--;
      }
      a[j] = x;
    }
    return;
  }
  size_t h = n / 2;
  lp_sort(a, tmp, h);
  lp_sort(a + h, tmp, n - h);
  size_t i = 0, j = h, k = 0;
  while (i < h && j < n) tmp[k++] = lp_cmp(&a[j], &a[i]) < 0 ? a[j++] : a[i++];
  while (i < h) tmp[k++] = a[i++];
  while (j < n) tmp[k++] = a[j++];
  memcpy(a, tmp, n * sizeof *a);
}
/* ---- the lines of the half-edges ----------------------------------------------------- */

static inline uint64_t uabs64(int64_t a) { return a < 0 ? 0 - (uint64_t)a : (uint64_t)a; }

/* The key of the straight line through half-edge a -> b: its primitive direction (first
 * non-zero component positive), the moment a x dir and a's weight, reduced by their gcd.
 * Returns 0 when a and b are the same point. */
__attribute__((always_inline)) static inline int line_key(const mesh_state *B, uint32_t ia,
                                                            uint32_t ib, int64_t key[7]) {
  const hoct_xpoint *a = mesh_vx(B, ia), *b = mesh_vx(B, ib);
  if (B->vsmall[ia] & B->vsmall[ib]) {
    /* integer points below 2^21 (nearly all): no overflow, no reduction of the moment (its
       weight is 1), and the direction's gcd is mostly a power of two (doubled coordinates) */
    int64_t d[3] = {b->x[0] - a->x[0], b->x[1] - a->x[1], b->x[2] - a->x[2]};
    uint64_t u0 = uabs64(d[0]), u1 = uabs64(d[1]), u2 = uabs64(d[2]), any = u0 | u1 | u2;
    if (!any) return 0;
    /* the gcd's power of two is the lowest bit set in any component */
    int sh = __builtin_ctzll(any);
    for (int c = 0; c < 3; c++) d[c] >>= sh; /* exact: gcc shifts negatives arithmetically */
    u0 >>= sh, u1 >>= sh, u2 >>= sh;
    if (u0 != 1 && u1 != 1 && u2 != 1) { /* else the odd part is 1: nearly every edge */
      uint64_t g = util_gcd_u64(util_gcd_u64(u0, u1), u2);
      if (g > 1)
        for (int c = 0; c < 3; c++) d[c] /= (int64_t)g;
    }
    int c0 = d[0] ? 0 : d[1] ? 1 : 2;
    if (d[c0] < 0)
      for (int c = 0; c < 3; c++) d[c] = -d[c];
    key[0] = d[0], key[1] = d[1], key[2] = d[2];
    key[3] = a->x[1] * d[2] - a->x[2] * d[1];
    key[4] = a->x[2] * d[0] - a->x[0] * d[2];
    key[5] = a->x[0] * d[1] - a->x[1] * d[0];
    key[6] = 1;
    return 1;
  }
  int64_t g = 0;
  for (int c = 0; c < 3; c++) {
    key[c] = b->x[c] * a->w - a->x[c] * b->w;
    g = util_gcd64(g, key[c]);
  }
  if (g == 0) return 0;
  if (g > 1)
    for (int c = 0; c < 3; c++) key[c] /= g;
  int c0 = key[0] ? 0 : key[1] ? 1 : 2;
  if (key[c0] < 0)
    for (int c = 0; c < 3; c++) key[c] = -key[c];
  key[3] = a->x[1] * key[2] - a->x[2] * key[1];
  key[4] = a->x[2] * key[0] - a->x[0] * key[2];
  key[5] = a->x[0] * key[1] - a->x[1] * key[0];
  key[6] = a->w;
  g = util_gcd64(util_gcd64(util_gcd64(key[3], key[4]), key[5]), key[6]);
  if (g > 1)
    for (int c = 3; c < 7; c++) key[c] /= g;
  return 1;
}

static inline uint64_t line_hash(const int64_t k[7]) {
  uint64_t h = (uint64_t)k[0] * 0x9e3779b97f4a7c15ULL + (uint64_t)k[1] * 0xc2b2ae3d27d4eb4fULL +
               (uint64_t)k[2] * 0x165667b19e3779f9ULL + (uint64_t)k[3] * 0xd6e8feb86659fd93ULL +
               (uint64_t)k[4] * 0xff51afd7ed558ccdULL + (uint64_t)k[5] * 0xc4ceb9fe1a85ec53ULL +
               (uint64_t)k[6] * 0x85ebca77c2b2ae63ULL;
  return mesh_mix(h);
}

/* Half-edges are grouped by line without a table of all lines: they are scattered by the
 * top bits of their line's hash into partitions of a few hundred (stably, so each partition
 * lists its half-edges in index order), and each partition groups its own by the low 32
 * bits, then by the exact key where a group is not simply a half-edge and its twin. The
 * groups are exactly the lines of a table keyed by the exact line, so every half-edge gets
 * the same split vertices as from one pass over such a table. */
typedef struct lent {
  uint32_t h, fp; /* half-edge, low hash bits */
} lent;

/* a split: half-edge h gets ins[o .. o + n) of its task */
typedef struct lsplit {
  uint32_t h, o, n;
} lsplit;

typedef struct line_out {
  util_u32vec ins;
  lsplit *rec;
  size_t nrec, caprec;
  int fail;
} line_out;

typedef struct line_scr {
  uint32_t *slot;  /* grouping table: item + 1, 0 = free */
  uint32_t *nxt, *tail, *grp;
  int64_t *keys;
  size_t cap, scap;
  line_pt *lp, *lpt;
  size_t lcap;
  uint32_t *vpos; /* per vertex: its place on the line being split */
  uint32_t *vstamp, stamp; /* split_small: the line that last saw a vertex */
  uint64_t *kk;   /* split_small: packed ends, their ranks, the ranked vertices */
  uint32_t *pos, *uv;
  size_t kcap;
} line_scr;

#define MESH_TASKS 64

typedef struct line_job {
  const mesh_state *B;
  size_t np, ptask;    /* polygons, polygons per task (passes A and B) */
  int pbits;
  size_t nparts, qtask; /* partitions, partitions per task (pass C) */
  uint32_t *hist;      /* MESH_TASKS x nparts */
  uint32_t *pstart;    /* nparts + 1 */
  uint32_t *hend;      /* end vertex of each half-edge */
  uint64_t *hash;      /* its line's hash */
  lent *ent;
  size_t bad[MESH_TASKS]; /* first polygon repeating a vertex; SIZE_MAX: none */
  line_out *out;       /* per pass-C task */
  line_scr *scr;       /* per worker */
} line_job;

static void line_count(void *ctx, size_t t, int worker) {
  (void)worker;
  line_job *J = ctx;
  const mesh_state *B = J->B;
  uint32_t *hist = J->hist + t * J->nparts;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  J->bad[t] = SIZE_MAX;
  for (size_t p = p0; p < p1; p++) {
    uint32_t o = B->off[p], e = B->off[p + 1];
    for (uint32_t h = o; h < e; h++) {
      uint32_t b = B->pv[h + 1 == e ? o : h + 1];
      int64_t key[7];
      if (!line_key(B, B->pv[h], b, key)) {
        J->bad[t] = p;
        return;
      }
      uint64_t hs = line_hash(key);
      J->hend[h] = b;
      J->hash[h] = hs;
      hist[hs >> (64 - J->pbits)]++;
    }
  }
}

static void line_scatter(void *ctx, size_t t, int worker) {
  (void)worker;
  line_job *J = ctx;
  const mesh_state *B = J->B;
  uint32_t *pos = J->hist + t * J->nparts;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  for (size_t p = p0; p < p1; p++)
    for (uint32_t h = B->off[p]; h < B->off[p + 1]; h++) {
      uint64_t hs = J->hash[h];
      lent *e = &J->ent[pos[hs >> (64 - J->pbits)]++];
      e->h = h;
      e->fp = (uint32_t)hs;
    }
}

static int out_split(line_out *O, uint32_t h, uint32_t o, uint32_t n) {
  lsplit *r = util_grow(O->rec, &O->caprec, O->nrec + 1, sizeof *r, 256);
  if (!r) return 0;
  O->rec = r;
  O->rec[O->nrec++] = (lsplit){h, o, n};
  return 1;
}


/* split_line for integer points (below 2^21) whose parameters x . dir are below 2^31: each
 * end as one word (parameter, its place in the list) sorted, and the places ranked. Equal
 * parameters are one vertex, so the ranks are the places in split_line's list without
 * duplicates, whatever the order of ties. Returns 1, 0 on nomem, -1 when a parameter is too
 * large. */
static int split_small(const line_job *J, line_scr *S, line_out *O, const uint32_t *hs,
                       size_t ne, const int64_t *dir) {
  const mesh_state *B = J->B;
  const int64_t lim = (int64_t)1 << 31;
  size_t n = 2 * ne;
  if (n > S->kcap) {
    free(S->kk), free(S->pos), free(S->uv);
    S->kcap = 2 * n;
    S->kk = util_malloc(S->kcap * sizeof *S->kk);
    S->pos = util_malloc(S->kcap * sizeof *S->pos);
    S->uv = util_malloc(S->kcap * sizeof *S->uv);
    if (!S->kk || !S->pos || !S->uv) {
      S->kcap = 0;
      return 0;
    }
  }
  uint64_t *kk = S->kk;
  /* the distinct vertices (most appear twice: a half-edge and its twin), each with its place
     in order of first appearance (uv), sorted by parameter */
  uint32_t stamp = ++S->stamp, nd = 0;
  for (size_t i = 0; i < n; i++) {
    uint32_t v = i & 1 ? J->hend[hs[i / 2]] : B->pv[hs[i / 2]];
    if (S->vstamp[v] == stamp) continue;
    S->vstamp[v] = stamp;
    S->uv[nd] = v;
    const hoct_xpoint *X = mesh_vx(B, v);
    int64_t t = X->x[0] * dir[0] + X->x[1] * dir[1] + X->x[2] * dir[2];
    if (t <= -lim || t >= lim) return -1;
    uint64_t x = (uint64_t)(t + lim) << 32 | nd;
    size_t j = nd++;
    if (n <= 64)
      while (j > 0 && kk[j - 1] > x) kk[j] = kk[j - 1], j--;
    kk[j] = x;
  }
  if (n > 64) qsort(kk, nd, sizeof *kk, util_u64_cmp);
  /* distinct points of one line have distinct parameters: the rank is split_line's place;
     vpos now holds each vertex's rank, pos the vertices by rank */
  for (uint32_t i = 0; i < nd; i++) {
    uint32_t v = S->uv[(uint32_t)kk[i]];
    S->vpos[v] = i;
    S->pos[i] = v;
  }
  for (size_t q = 0; q < ne; q++) {
    uint32_t ia = S->vpos[B->pv[hs[q]]], ib = S->vpos[J->hend[hs[q]]];
    if (ia + 1 == ib || ib + 1 == ia) continue;
    uint32_t o = (uint32_t)O->ins.n;
    if (ia < ib) {
      for (uint32_t i = ia + 1; i < ib; i++)
        if (!util_u32_push(&O->ins, S->pos[i])) return 0;
    } else {
      for (uint32_t i = ia - 1; i > ib; i--)
        if (!util_u32_push(&O->ins, S->pos[i])) return 0;
    }
    if (!out_split(O, hs[q], o, (uint32_t)(O->ins.n - o))) return 0;
  }
  return 1;
}

/* One line's half-edges hs (increasing), dir its direction: the split of each. 0: nomem */
static int split_line(const line_job *J, line_scr *S, line_out *O, const uint32_t *hs,
                      size_t ne, const int64_t *dir) {
  const mesh_state *B = J->B;
  if (ne <= 2) {
    /* two half-edges: the usual pair; nothing to split unless their ends differ */
    if (ne == 1) return 1;
    uint32_t a0 = B->pv[hs[0]], b0 = J->hend[hs[0]], a1 = B->pv[hs[1]], b1 = J->hend[hs[1]];
    if ((a0 == b1 && b0 == a1) || (a0 == a1 && b0 == b1)) return 1;
  }
  if (2 * ne > S->lcap) {
    S->lcap = 4 * ne;
    free(S->lp);
    free(S->lpt);
    S->lp = util_big_alloc(S->lcap * sizeof *S->lp);
    S->lpt = util_big_alloc(S->lcap * sizeof *S->lpt);
    if (!S->lp || !S->lpt) {
      S->lcap = 0;
      return 0;
    }
  }
  int small = 1;
  for (size_t q = 0; q < ne && small; q++)
    small = B->vsmall[B->pv[hs[q]]] & B->vsmall[J->hend[hs[q]]] & B->vsmall[B->pv[hs[0]]];
  if (small) {
    int rc = split_small(J, S, O, hs, ne, dir);
    if (rc >= 0) return rc;
  }
  line_pt *lp = S->lp;
  size_t n = 0;
  for (size_t q = 0; q < ne; q++) {
    uint32_t hv[2] = {B->pv[hs[q]], J->hend[hs[q]]};
    for (int t = 0; t < 2; t++) {
      const hoct_xpoint *X = mesh_vx(B, hv[t]);
      lp[n].v = hv[t];
      lp[n].num = (mesh_i128)X->x[0] * dir[0] + (mesh_i128)X->x[1] * dir[1] +
                  (mesh_i128)X->x[2] * dir[2];
      lp[n].w = X->w;
      n++;
    }
  }
  lp_sort(lp, S->lpt, n);
  size_t u = 0;
  for (size_t i = 0; i < n; i++)
    if (u == 0 || lp[u - 1].v != lp[i].v) lp[u++] = lp[i];
  /* a vertex's place in the sorted list: equal parameters are the same vertex, so this is
   * what a binary search for its parameter finds */
  for (size_t i = 0; i < u; i++) S->vpos[lp[i].v] = (uint32_t)i;
  for (size_t q = 0; q < ne; q++) {
    uint32_t h = hs[q];
    size_t ia = S->vpos[B->pv[h]], ib = S->vpos[J->hend[h]];
    if (ia + 1 == ib || ib + 1 == ia) continue;
    uint32_t o = (uint32_t)O->ins.n;
    if (ia < ib) {
      for (size_t i = ia + 1; i < ib; i++)
        if (!util_u32_push(&O->ins, lp[i].v)) return 0;
    } else {
      for (size_t i = ia - 1; i > ib; i--)
        if (!util_u32_push(&O->ins, lp[i].v)) return 0;
    }
    if (!out_split(O, h, o, (uint32_t)(O->ins.n - o))) return 0;
  }
  return 1;
}

/* Exact: is vertex v on the line through a and b (direction dir, from its key)? */
__attribute__((always_inline)) static inline int on_line(const mesh_state *B, uint32_t a, uint32_t b,
                                                          const int64_t *dir, uint32_t v) {
  if (v == a || v == b) return 1;
  if (B->vsmall[a] & B->vsmall[b] & B->vsmall[v]) {
    const hoct_xpoint *A = mesh_vx(B, a), *P = mesh_vx(B, v);
    int64_t e0 = P->x[0] - A->x[0], e1 = P->x[1] - A->x[1], e2 = P->x[2] - A->x[2];
    return e1 * dir[2] == e2 * dir[1] && e2 * dir[0] == e0 * dir[2] &&
           e0 * dir[1] == e1 * dir[0];
  }
  return mesh_collinear(mesh_vx(B, a), mesh_vx(B, b), mesh_vx(B, v));
}
/* One hash group (members g[0 .. k), increasing): its exact lines. 0: nomem */
static int split_group(const line_job *J, line_scr *S, line_out *O, uint32_t *g, size_t k) {
  const mesh_state *B = J->B;
  if (k == 1) return 1;
  if (k == 2) {
    uint32_t a0 = B->pv[g[0]], b0 = J->hend[g[0]], a1 = B->pv[g[1]], b1 = J->hend[g[1]];
    if ((a0 == b1 && b0 == a1) || (a0 == a1 && b0 == b1)) return 1; /* one line, no split */
  }
  if (k > S->scap) {
    S->scap = 2 * k;
    free(S->keys);
    S->keys = util_big_alloc(S->scap * 7 * sizeof *S->keys);
    if (!S->keys) {
      S->scap = 0;
      return 0;
    }
  }
  int64_t *K = S->keys;
  /* nearly always one line: every member's ends on the first member's line */
  uint32_t a0 = B->pv[g[0]], b0 = J->hend[g[0]];
  line_key(B, a0, b0, K);
  int same = 1;
  for (size_t i = 1; i < k && same; i++)
    same = on_line(B, a0, b0, K, B->pv[g[i]]) && on_line(B, a0, b0, K, J->hend[g[i]]);
  if (same) return split_line(J, S, O, g, k, K);
  for (size_t i = 1; i < k; i++) line_key(B, B->pv[g[i]], J->hend[g[i]], K + 7 * i);
  /* a collision of 42 hash bits: the exact lines, each in increasing order */
  size_t done = 0;
  while (done < k) {
    size_t m = done + 1;
    for (size_t i = done + 1; i < k; i++)
      if (!memcmp(K + 7 * i, K + 7 * done, 7 * sizeof *K)) {
        /* move member i to position m, keeping both parts in order */
        uint32_t gi = g[i];
        int64_t ki[7];
        memcpy(ki, K + 7 * i, sizeof ki);
        memmove(g + m + 1, g + m, (i - m) * sizeof *g);
        memmove(K + 7 * (m + 1), K + 7 * m, (i - m) * 7 * sizeof *K);
        g[m] = gi;
        memcpy(K + 7 * m, ki, sizeof ki);
        m++;
      }
    if (!split_line(J, S, O, g + done, m - done, K + 7 * done)) return 0;
    done = m;
  }
  return 1;
}

static void line_split(void *ctx, size_t t, int worker) {
  line_job *J = ctx;
  line_scr *S = &J->scr[worker];
  line_out *O = &J->out[t];
  size_t q0 = t * J->qtask, q1 = q0 + J->qtask < J->nparts ? q0 + J->qtask : J->nparts;
  for (size_t q = q0; q < q1; q++) {
    const lent *e = J->ent + J->pstart[q];
    size_t k = J->pstart[q + 1] - J->pstart[q];
    if (k == 0) continue;
    if (2 * k > S->cap) {
      size_t nc = 1024;
      while (nc < 2 * k) nc *= 2;
      free(S->slot), free(S->nxt), free(S->tail), free(S->grp);
      S->slot = util_big_calloc(nc, sizeof *S->slot);
      S->nxt = util_big_alloc(nc * sizeof *S->nxt);
      S->tail = util_big_alloc(nc * sizeof *S->tail);
      S->grp = util_big_alloc(nc * sizeof *S->grp);
      S->cap = nc;
      if (!S->slot || !S->nxt || !S->tail || !S->grp) {
        S->cap = 0;
        O->fail = 1;
        return;
      }
    }
    size_t mask = 1;
    while (mask < 2 * k) mask *= 2;
    mask--;
    /* groups by fp, members chained in order; heads marked by tail != UINT32_MAX */
    for (size_t i = 0; i < k; i++) {
      size_t j = e[i].fp & mask;
      while (S->slot[j] && e[S->slot[j] - 1].fp != e[i].fp) j = (j + 1) & mask;
      S->nxt[i] = UINT32_MAX;
      if (!S->slot[j]) {
        S->slot[j] = (uint32_t)i + 1;
        S->tail[i] = (uint32_t)i;
      } else {
        uint32_t hd = S->slot[j] - 1;
        S->nxt[S->tail[hd]] = (uint32_t)i;
        S->tail[hd] = (uint32_t)i;
        S->tail[i] = UINT32_MAX;
      }
    }
    for (size_t i = 0; i < k && !O->fail; i++) {
      if (S->tail[i] == UINT32_MAX) continue;
      size_t n = 0;
      for (uint32_t j = (uint32_t)i; j != UINT32_MAX; j = S->nxt[j]) S->grp[n++] = e[j].h;
      if (!split_group(J, S, O, S->grp, n)) O->fail = 1;
    }
    for (size_t i = 0; i < k; i++) { /* clear the slots used */
      size_t j = e[i].fp & mask;
      while (S->slot[j]) S->slot[j] = 0, j = (j + 1) & mask;
    }
  }
}

/* The splits in half-edge order: an LSD radix sort on h (< nh, 11 bits a pass), linear where
 * a qsort on the one thread was 2 % of the build. Half-edges are distinct, so any sort gives
 * this order. Returns the sorted array (a or tmp). */
static lsplit *lsplit_sort(lsplit *a, lsplit *tmp, size_t n, size_t nh) {
  uint32_t cnt[1 << 11];
  for (int sh = 0; sh < 32 && (nh - 1) >> sh; sh += 11) {
    memset(cnt, 0, sizeof cnt);
    for (size_t i = 0; i < n; i++) cnt[(a[i].h >> sh) & 2047]++;
    uint32_t s = 0;
    for (int d = 0; d < 2048; d++) {
      uint32_t c = cnt[d];
      cnt[d] = s;
      s += c;
    }
    for (size_t i = 0; i < n; i++) tmp[cnt[(a[i].h >> sh) & 2047]++] = a[i];
    lsplit *t = a;
    a = tmp;
    tmp = t;
  }
  return a;
}

/* The polygons with their split edges, by runs of polygons: each run counts its vertices
 * (its half-edges and their splits, found by binary search in the sorted splits), then
 * writes them from its prefix. */
typedef struct respl_job {
  const mesh_state *B;
  const lsplit *rec;
  const uint32_t *ins;
  size_t nrec, np, ptask;
  uint32_t *noff, *npv;
  size_t base[MESH_TASKS];
} respl_job;

/* the first split at half-edge h or after it */
static size_t rec_lower(const lsplit *rec, size_t n, uint32_t h) {
  size_t lo = 0, hi = n;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (rec[mid].h < h) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

static void respl_count(void *ctx, size_t t, int worker) {
  (void)worker;
  respl_job *J = ctx;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  uint32_t h0 = J->B->off[p0], h1 = J->B->off[p1];
  size_t n = h1 - h0;
  for (size_t ri = rec_lower(J->rec, J->nrec, h0); ri < J->nrec && J->rec[ri].h < h1; ri++)
    n += J->rec[ri].n;
  J->base[t] = n;
}

static void respl_write(void *ctx, size_t t, int worker) {
  (void)worker;
  respl_job *J = ctx;
  const mesh_state *B = J->B;
  size_t p0 = t * J->ptask, p1 = p0 + J->ptask < J->np ? p0 + J->ptask : J->np;
  uint32_t pos = (uint32_t)J->base[t];
  size_t ri = rec_lower(J->rec, J->nrec, B->off[p0]);
  for (size_t p = p0; p < p1; p++) {
    J->noff[p] = pos;
    for (uint32_t h = B->off[p]; h < B->off[p + 1]; h++) {
      J->npv[pos++] = B->pv[h];
      if (ri < J->nrec && J->rec[ri].h == h) {
        const uint32_t *a = J->ins + J->rec[ri].o;
        for (uint32_t i = 0; i < J->rec[ri].n; i++) J->npv[pos++] = a[i];
        ri++;
      }
    }
  }
}

static void free_line_job(line_job *J, util_blocks *bk, int nthr) {
  if (J->out) {
    size_t nct = (J->nparts + J->qtask - 1) / (J->qtask ? J->qtask : 1);
    for (size_t t = 0; t < nct; t++) free(J->out[t].ins.a), free(J->out[t].rec);
  }
  if (J->scr)
    for (int w = 0; w < nthr; w++) {
      line_scr *S = &J->scr[w];
      free(S->slot), free(S->nxt), free(S->tail), free(S->grp), free(S->keys);
      free(S->lp), free(S->lpt), util_blk_put(bk, S->vpos), util_blk_put(bk, S->vstamp);
      free(S->kk), free(S->pos), free(S->uv);
    }
  util_blk_put(bk, J->out), util_blk_put(bk, J->scr), util_blk_put(bk, J->hist);
  util_blk_put(bk, J->pstart);
  util_blk_put(bk, J->hend), util_blk_put(bk, J->ent), util_blk_put(bk, J->hash);
  J->out = NULL, J->scr = NULL, J->hist = J->pstart = J->hend = NULL, J->ent = NULL;
  J->hash = NULL;
}

/* The splits gathered from the tasks, in half-edge order, and the polygons rewritten with
 * them (B->off, B->pv, B->nh). */
static hoct_status rewrite(mesh_state *B, line_job *LJ, size_t nct) {
  hoct_error *err = B->err;
  util_blocks *bk = &B->bk;
  const size_t np = B->np, nh = B->nh;
  size_t nrec = 0, nins = 0;
  for (size_t t = 0; t < nct; t++) {
    if (LJ->out[t].fail) return MESH_NOMEM(err);
    nrec += LJ->out[t].nrec;
    nins += LJ->out[t].ins.n;
  }
  B->info.split_vertices = nins;
  hoct_status st = HOCT_OK;
  lsplit *rec = util_blk_get(bk, (nrec + 1) * sizeof *rec), *rtmp = NULL;
  uint32_t *ins = util_blk_get(bk, (nins + 1) * sizeof *ins), *noff = NULL, *npv = NULL;
  if (!rec || !ins || nh + nins >= UINT32_MAX) {
    st = MESH_NOMEM(err);
    goto done;
  }
  for (size_t t = 0, r = 0, base = 0; t < nct; t++) {
    line_out *O = &LJ->out[t];
    for (size_t i = 0; i < O->nrec; i++, r++) {
      rec[r] = O->rec[i];
      rec[r].o += (uint32_t)base;
    }
    if (O->ins.n) memcpy(ins + base, O->ins.a, O->ins.n * sizeof *ins);
    base += O->ins.n;
  }
  rtmp = util_blk_get(bk, (nrec + 1) * sizeof *rtmp);
  if (!rtmp) {
    st = MESH_NOMEM(err);
    goto done;
  }
  lsplit *rs = lsplit_sort(rec, rtmp, nrec, nh);
  if (rs != rec) rtmp = rec, rec = rs;
  util_blk_put(bk, rtmp), rtmp = NULL;
  /* the polygons with their split edges */
  size_t nh2 = nh + nins;
  noff = util_big_alloc((np + 1) * sizeof *noff);
  npv = util_big_alloc((nh2 + 1) * sizeof *npv);
  if (!noff || !npv) {
    free(noff), free(npv);
    st = MESH_NOMEM(err);
    goto done;
  }
  respl_job RJ = {B, rec, ins, nrec, np, np / MESH_TASKS + 1, noff, npv, {0}};
  size_t nrt = (np + RJ.ptask - 1) / RJ.ptask;
  util_par_pool_run(B->pool, nrt, respl_count, &RJ);
  uint32_t pos = 0;
  for (size_t t = 0; t < nrt; t++) {
    size_t c = RJ.base[t];
    RJ.base[t] = pos;
    pos += (uint32_t)c;
  }
  util_par_pool_run(B->pool, nrt, respl_write, &RJ);
  noff[np] = pos;
  free(B->off);
  free(B->pv);
  B->off = noff;
  B->pv = npv;
  B->nh = pos;
done:
  util_blk_put(bk, rec), util_blk_put(bk, ins), util_blk_put(bk, rtmp);
  return st;
}

hoct_status mesh_split_lines(mesh_state *B) {
  hoct_error *err = B->err;
  util_blocks *bk = &B->bk;
  const size_t np = B->np, nv = B->nv, nh = B->nh;
  const int nthr = B->nthr;
  hoct_status st = HOCT_OK;
  line_job LJ;
  memset(&LJ, 0, sizeof LJ);
  LJ.B = B;
  LJ.np = np;
  LJ.ptask = np / MESH_TASKS + 1;
  size_t nltasks = (np + LJ.ptask - 1) / LJ.ptask;
  LJ.pbits = 1;
  while (LJ.pbits < 16 && ((size_t)1 << LJ.pbits) * 256 < nh) LJ.pbits++;
  LJ.nparts = (size_t)1 << LJ.pbits;
  LJ.hist = util_blk_calloc(bk, MESH_TASKS * LJ.nparts, sizeof *LJ.hist);
  LJ.pstart = util_blk_get(bk, (LJ.nparts + 1) * sizeof *LJ.pstart);
  LJ.hend = util_blk_get(bk, (nh + 1) * sizeof *LJ.hend);
  LJ.hash = util_blk_get(bk, (nh + 1) * sizeof *LJ.hash);
  LJ.ent = util_blk_get(bk, (nh + 1) * sizeof *LJ.ent);
  size_t nct = LJ.nparts < 256 ? LJ.nparts : 256;
  LJ.qtask = (LJ.nparts + nct - 1) / nct;
  nct = (LJ.nparts + LJ.qtask - 1) / LJ.qtask;
  LJ.out = util_blk_calloc(bk, nct, sizeof *LJ.out);
  LJ.scr = util_blk_calloc(bk, (size_t)nthr, sizeof *LJ.scr);
  if (!LJ.hist || !LJ.pstart || !LJ.hend || !LJ.hash || !LJ.ent || !LJ.out || !LJ.scr) {
    st = MESH_NOMEM(err);
    goto done;
  }
  for (int w = 0; w < nthr; w++)
    if (!(LJ.scr[w].vpos = util_blk_get(bk, (nv + 1) * sizeof *LJ.scr[w].vpos)) ||
        !(LJ.scr[w].vstamp = util_blk_calloc(bk, nv + 1, sizeof *LJ.scr[w].vstamp))) {
      st = MESH_NOMEM(err);
      goto done;
    }
  util_par_pool_run(B->pool, nltasks, line_count, &LJ);
  for (size_t t = 0; t < nltasks; t++)
    if (LJ.bad[t] != SIZE_MAX) {
      st = hoct_fail(err, HOCT_ERR_ARG, "mesh: polygon %zu repeats a vertex", LJ.bad[t]);
      goto done;
    }
  uint32_t run = 0;
  for (size_t q = 0; q < LJ.nparts; q++) {
    LJ.pstart[q] = run;
    for (size_t t = 0; t < nltasks; t++) {
      uint32_t c = LJ.hist[t * LJ.nparts + q];
      LJ.hist[t * LJ.nparts + q] = run;
      run += c;
    }
  }
  LJ.pstart[LJ.nparts] = run;
  util_par_pool_run(B->pool, nltasks, line_scatter, &LJ);
  util_par_pool_run(B->pool, nct, line_split, &LJ);
  st = rewrite(B, &LJ, nct);
done:
  free_line_job(&LJ, bk, nthr);
  return st;
}
