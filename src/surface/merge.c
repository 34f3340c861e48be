/* merge.c: lossless bottom-up merging of terminal surface nodes (research.md 2.5).
 *
 * Based on: Boada & Navazo, SCCG 2001 and Boada, FGCS 2004 section 4 (coplanar planes merged
 * into an upper node "when it is possible", without error); the criterion is research.md
 * 2.5's expected-child test, exact:
 *   1. U = the union of the children's oriented planes; |U| <= 4, and every crease of a child
 *      (a pair of planes with its intersection/union bit) must be a crease of the parent with
 *      the same bit (two children disagreeing on a crease block the merge);
 *   2. candidates: every terminal configuration over U whose plane order and creases respect
 *      1 (F for one plane; B2 and E for two; B3, DE with each middle and B* with each sheet
 *      for three; B4 and T with each centre for four; free crease bits both ways);
 *   3. a candidate is accepted when its rebuild in the parent's cube, clipped to each child's
 *      box, equals that child's rebuilt surface exactly (one convex patch per plane on both
 *      sides, so equality is equality of the cleaned vertex cycles), and gives nothing of
 *      positive area to an empty child. A piece lying in a face of a child's box is refused
 *      (it would belong to two children; DiscMC surfaces never put a plane on a node face
 *      between siblings, docs/surface.md). A child that holds surface but is not a terminal
 *      surface node blocks the merge, and so does its parent, up to the root.
 * The F-only case (all non-empty children F on one plane) is the |U| = 1 candidate. Levels are
 * processed from the leaves up; the per-level lists stay sparse (level + coordinates), in
 * Morton order, so that siblings are contiguous and parents come out in order. */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "surface/fastclip.h"
#include "surface/hosurface_internal.h"
#include "surface/surface_internal.h"
#include "surface/surface_par.h"
#include "util/util.h"

static int poly_same(const hoct_xpolygon *a, const hoct_xpolygon *b) {
  if (a->n != b->n || hoct_plane_cmp(&a->plane, &b->plane) != 0) return 0;
  for (int r = 0; r < b->n; r++) {
    if (!hoct_xpoint_eq(&a->v[0], &b->v[r])) continue;
    for (int q = 1; q < a->n; q++)
      if (!hoct_xpoint_eq(&a->v[q], &b->v[(r + q) % b->n])) return 0;
    return 1;
  }
  return 0;
}

typedef struct child {
  int exists;
  int64_t c[3], lo[3], hi[3];
  int n; /* polygons (0: empty) */
  hoct_xpolygon p[HOCT_SURFACE_MAX_PLANES];
} child;

/* step 3; 1 when the candidate passes */
static int test_candidate(const hoct_hsurface *s, int plevel, const int64_t pc[3],
                          const hoct_surface_node *cand, const child ch[8]) {
  int64_t sp = (int64_t)1 << (s->L - plevel);
  int64_t lo[3] = {2 * pc[0] * sp, 2 * pc[1] * sp, 2 * pc[2] * sp};
  hoct_xpolygon pp[HOCT_SURFACE_MAX_PLANES];
  int np = 0;
  if (!surf_fast_rebuild(cand, lo, sp, pp, &np) &&
      hoct_surface_rebuild(cand, lo, sp, pp, &np, NULL) != HOCT_OK)
    return 0;
  for (int q = 0; q < 8; q++) {
    if (!ch[q].exists) continue;
    int k = 0;
    hoct_xpolygon piece[HOCT_SURFACE_MAX_PLANES];
    for (int i = 0; i < np; i++) {
      hoct_xpolygon o;
      int r = surf_fast_clip_aabb(&pp[i], ch[q].lo, ch[q].hi, &o);
      if (r == -2) r = hoct_xpolygon_clip_aabb(&pp[i], ch[q].lo, ch[q].hi, &o);
      if (r < 0) return 0;
      if (r == 0) continue;
      if (o.plane.dir < 3) {
        int a = o.plane.dir;
        if (o.plane.d == ch[q].lo[a] || o.plane.d == ch[q].hi[a]) return 0; /* in a face */
      }
      piece[k++] = o;
    }
    if (k != ch[q].n) return 0;
    for (int i = 0; i < k; i++) {
      int found = 0;
      for (int j = 0; j < ch[q].n && !found; j++) found = poly_same(&piece[i], &ch[q].p[j]);
      if (!found) return 0;
    }
  }
  return 1;
}

/* Step 3 without rebuilding the parent. Within a child's box, the candidate's patch on plane P
 * is P cut by the box and by the candidate's crease half-spaces on P; the child's patch on P is
 * P cut by the same box and by the child's crease half-spaces on P, a subset of the
 * candidate's (make_candidate keeps only candidates carrying every child crease). So they are
 * equal exactly when every vertex of the child's patch lies in all the candidate's half-spaces
 * on P, and a plane the child has no patch on must give the candidate zero area there (plane
 * range over the box first; a clip only when it crosses the box). The same accept/refuse as
 * test_candidate, which remains the reference and the fallback (-1: out of bounds). */
static int test_candidate_fast(const hoct_surface_node *cand, const child ch[8],
                               const surf_rec *const rec[8]) {
  int np = surf_nplanes(cand->config);
  int pairs[HOCT_SURFACE_MAX_CREASES][2];
  int nc = hoct_config_creases(cand->config, pairs);
  int nh[HOCT_SURFACE_MAX_PLANES] = {0};
  int hm[HOCT_SURFACE_MAX_PLANES][HOCT_SURFACE_MAX_CREASES][3];
  int64_t he[HOCT_SURFACE_MAX_PLANES][HOCT_SURFACE_MAX_CREASES];
  for (int c = 0; c < nc; c++)
    for (int side = 0; side < 2; side++) {
      int i = pairs[c][side], j = pairs[c][!side];
      const hoct_plane *pj = &cand->planes[j];
      int u[3];
      surf_dir(pj->dir, u);
      int sg = pj->sign * (((cand->unions >> c) & 1) ? -1 : 1);
      for (int a = 0; a < 3; a++) hm[i][nh[i]][a] = sg * u[a];
      he[i][nh[i]] = sg * pj->d;
      nh[i]++;
    }
  /* the vertex tests of every child first, the clips after: a candidate that fails is
   * mostly refused by a vertex, and then no clip is made */
  int nclip = 0;
  struct { int8_t q, i; } clip[8 * HOCT_SURFACE_MAX_PLANES];
  for (int q = 0; q < 8; q++) {
    if (!ch[q].exists) continue;
    int n = rec[q] ? ch[q].n : 0;
    int matched = 0;
    for (int i = 0; i < np; i++) {
      const hoct_plane *P = &cand->planes[i];
      const hoct_xpolygon *cp = NULL;
      for (int j = 0; j < n; j++)
        if (hoct_plane_cmp(&ch[q].p[j].plane, P) == 0) {
          if (cp) return -1; /* two patches on one plane: leave it to the reference */
          cp = &ch[q].p[j];
        }
      if (cp) {
        matched++;
        if (P->dir < 3 && (P->d == ch[q].lo[P->dir] || P->d == ch[q].hi[P->dir])) return 0;
        for (int h = 0; h < nh[i]; h++)
          for (int v = 0; v < cp->n; v++) {
            const hoct_xpoint *X = &cp->v[v];
            __int128 f = (__int128)hm[i][h][0] * X->x[0] + (__int128)hm[i][h][1] * X->x[1] +
                         (__int128)hm[i][h][2] * X->x[2] - (__int128)he[i][h] * X->w;
            if (f > 0) return 0;
          }
        continue;
      }
      int u[3];
      surf_dir(P->dir, u);
      int64_t mn = 0, mx = 0;
      for (int a = 0; a < 3; a++) {
        int64_t x0 = u[a] * ch[q].lo[a], x1 = u[a] * ch[q].hi[a];
        mn += x0 < x1 ? x0 : x1;
        mx += x0 < x1 ? x1 : x0;
      }
      if (P->d < mn || P->d > mx) continue;            /* misses the box */
      if (P->dir >= 3 && (P->d == mn || P->d == mx)) continue; /* an edge or a corner */
      clip[nclip].q = (int8_t)q, clip[nclip].i = (int8_t)i, nclip++;
    }
    if (matched != n) return -1; /* a child plane outside the candidate: cannot happen */
  }
  for (int c = 0; c < nclip; c++) {
    int q = clip[c].q, i = clip[c].i;
    int r = surf_fast_patch_nonempty(&cand->planes[i], ch[q].lo, ch[q].hi, nh[i], hm[i], he[i]);
    if (r < 0) return -1;
    if (r) return 0;
  }
  return 1;
}

/* builds a candidate of config cfg with U indices idx[0..np-1] (in node order) and crease bits
 * `bits`; checks the children's crease constraints cons[a][b] (-1 free, else the bit) */
static int make_candidate(int cfg, const hoct_plane *U, const int *idx, unsigned bits,
                          const int cons[4][4], hoct_surface_node *out) {
  /* the constraints first: most candidates fail them, and need not be built */
  int pairs[HOCT_SURFACE_MAX_CREASES][2];
  int nc = hoct_config_creases(cfg, pairs);
  int covered[4][4] = {{0}};
  for (int c = 0; c < nc; c++) {
    int a = idx[pairs[c][0]], b = idx[pairs[c][1]];
    int lo = a < b ? a : b, hi = a < b ? b : a;
    int bit = (int)((bits >> c) & 1);
    if (cons[lo][hi] >= 0 && cons[lo][hi] != bit) return 0;
    covered[lo][hi] = 1;
  }
  for (int a = 0; a < 4; a++)
    for (int b = a + 1; b < 4; b++)
      if (cons[a][b] >= 0 && !covered[a][b]) return 0;
  memset(out, 0, sizeof *out);
  out->config = (uint8_t)cfg;
  out->unions = (uint8_t)bits;
  int np = surf_nplanes(cfg);
  for (int i = 0; i < np; i++) out->planes[i] = U[idx[i]];
  return 1;
}

/* Rebuilt cells, per (level, case), in the cube at the origin: a cell's surface is its case's
 * moved by 2 s c (adding multiples of w keeps every vertex reduced), so the general test does
 * not rebuild the same few hundred configurations again and again. */
typedef struct pcache {
  int done, n;
  hoct_xpolygon p[HOCT_SURFACE_MAX_PLANES];
} pcache;

/* Rebuilt merged nodes in full cubes, keyed by the node moved to the origin (level,
 * configuration, crease bits, planes), for the polygon export: a scan's merged nodes repeat
 * (cthead at 1500: 35,536 merged nodes above the leaves, 4,289 distinct). The polygons are
 * kept at the origin, their vertices in one growing array; moved back by 2 s c they are the
 * rebuild's, vertex for vertex. */
typedef struct nkey {
  int64_t d[HOCT_SURFACE_MAX_PLANES];
  uint8_t level, config, unions, dir[HOCT_SURFACE_MAX_PLANES];
  int8_t sign[HOCT_SURFACE_MAX_PLANES];
} nkey;

typedef struct nentry {
  nkey k;
  int used, np;
  hoct_plane plane[HOCT_SURFACE_MAX_PLANES];
  uint8_t nv[HOCT_SURFACE_MAX_PLANES];
  size_t voff;
} nentry;

#define NCACHE_SIZE 8192 /* entries; filled to half at most */

typedef struct ncache {
  nentry *e; /* NCACHE_SIZE, allocated on first use */
  size_t n;
  hoct_xpoint *v;
  size_t nv, capv;
} ncache;

struct surf_pcache {
  pcache *cache[SURF_MAX_LEVELS];
  ncache nc;
};
typedef surf_pcache mctx;

surf_pcache *surf_pcache_new(void) { return calloc(1, sizeof(surf_pcache)); }

/* frees what the cache holds, not the cache itself */
static void pcache_clear(surf_pcache *m) {
  for (int l = 0; l < SURF_MAX_LEVELS; l++) free(m->cache[l]);
  free(m->nc.e);
  free(m->nc.v);
}

void surf_pcache_free(surf_pcache *m) {
  if (!m) return;
  pcache_clear(m);
  free(m);
}

/* copies polygons at the origin to the box whose doubled low corner is lo */
/* a hash of a key compared as bytes (padding zeroed), a word at a time */
static uint64_t key_hash(const void *key, size_t n) {
  const unsigned char *b = key;
  uint64_t h = 0x9E3779B97F4A7C15ull;
  for (size_t i = 0; i < n; i += 8) {
    uint64_t w = 0;
    memcpy(&w, b + i, n - i < 8 ? n - i : 8);
    h = (h ^ w) * 0xff51afd7ed558ccdull;
    h ^= h >> 32;
  }
  return h;
}

static void polys_moved(const hoct_plane *plane, const uint8_t *nv, const hoct_xpoint *const *v,
                        int np, const int64_t lo[3], hoct_xpolygon *out) {
  for (int i = 0; i < np; i++) {
    hoct_xpolygon *o = &out[i];
    o->plane = surf_translate(plane[i], lo);
    o->n = nv[i];
    for (int q = 0; q < nv[i]; q++) {
      for (int a = 0; a < 3; a++) o->v[q].x[a] = v[i][q].x[a] + lo[a] * v[i][q].w;
      o->v[q].w = v[i][q].w;
    }
  }
}

/* a merged node in a full cube through the node cache; 1 done, 0 failed */
static int merged_polys(const hoct_hsurface *s, ncache *nc, int level, const surf_rec *r,
                        const int64_t lo[3], hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                        int *count) {
  const hoct_surface_node *nd = &r->node;
  int np = surf_nplanes(nd->config);
  nkey k;
  memset(&k, 0, sizeof k); /* the padding too: keys compare as bytes */
  k.level = (uint8_t)level, k.config = nd->config, k.unions = nd->unions;
  const int64_t back[3] = {-lo[0], -lo[1], -lo[2]};
  for (int i = 0; i < np; i++) {
    k.d[i] = surf_translate(nd->planes[i], back).d;
    k.dir[i] = nd->planes[i].dir, k.sign[i] = nd->planes[i].sign;
  }
  if (!nc->e && !(nc->e = calloc(NCACHE_SIZE, sizeof *nc->e)))
    return surf_node_polys(s, level, r->c, nd, out, count, NULL) == HOCT_OK;
  size_t slot = (size_t)(key_hash(&k, sizeof k) >> 40) & (NCACHE_SIZE - 1);
  while (nc->e[slot].used && memcmp(&nc->e[slot].k, &k, sizeof k))
    slot = (slot + 1) & (NCACHE_SIZE - 1);
  nentry *e = &nc->e[slot];
  const hoct_xpoint *vp[HOCT_SURFACE_MAX_PLANES];
  if (e->used) { /* seen: move it here */
    size_t off = e->voff;
    for (int i = 0; i < e->np; i++) vp[i] = nc->v + off, off += e->nv[i];
    polys_moved(e->plane, e->nv, vp, e->np, lo, out);
    *count = e->np;
    return 1;
  }
  if (surf_node_polys(s, level, r->c, nd, out, count, NULL) != HOCT_OK) return 0;
  size_t need = 0;
  for (int i = 0; i < *count; i++) need += (size_t)out[i].n;
  if (nc->n >= NCACHE_SIZE / 2) return 1; /* full: rebuild from now on */
  if (nc->nv + need > nc->capv) {
    size_t c = nc->capv ? 2 * nc->capv : 4096;
    while (c < nc->nv + need) c *= 2;
    hoct_xpoint *nv = realloc(nc->v, c * sizeof *nv);
    if (!nv) return 1;
    nc->v = nv, nc->capv = c;
  }
  e->k = k;
  e->used = 1;
  e->np = *count;
  e->voff = nc->nv;
  for (int i = 0; i < *count; i++) {
    e->plane[i] = surf_translate(out[i].plane, back);
    e->nv[i] = (uint8_t)out[i].n;
    for (int q = 0; q < out[i].n; q++) {
      hoct_xpoint *x = &nc->v[nc->nv++];
      for (int a = 0; a < 3; a++) x->x[a] = out[i].v[q].x[a] - lo[a] * out[i].v[q].w;
      x->w = out[i].v[q].w;
    }
  }
  nc->n++;
  return 1;
}

int surf_polys_cached(const hoct_hsurface *s, surf_pcache *m, int level, const surf_rec *r,
                     hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count) {
  int64_t lo[3], hi[3];
  int cube = surf_box(s, level, r->c, lo, hi);
  if (!r->cs && cube && r->node.config != HOCT_CONFIG_NONE && r->node.config < HOCT_CONFIG_COUNT)
    return merged_polys(s, &m->nc, level, r, lo, out, count);
  if (!r->cs || !cube)
    return surf_node_polys(s, level, r->c, &r->node, out, count, NULL) == HOCT_OK;
  if (!m->cache[level] && !(m->cache[level] = calloc(256, sizeof(pcache))))
    return surf_node_polys(s, level, r->c, &r->node, out, count, NULL) == HOCT_OK;
  pcache *pc = &m->cache[level][r->cs];
  int64_t sz = (int64_t)1 << (s->L - level);
  if (!pc->done) {
    const int64_t zero[3] = {0, 0, 0};
    hoct_surface_node nd = surf_scaled_node(r->cs, zero, sz);
    if (!surf_fast_rebuild(&nd, zero, sz, pc->p, &pc->n) &&
        hoct_surface_rebuild(&nd, zero, sz, pc->p, &pc->n, NULL) != HOCT_OK)
      return 0;
    pc->done = 1;
  }
  *count = pc->n;
  hoct_plane pl[HOCT_SURFACE_MAX_PLANES];
  uint8_t nv[HOCT_SURFACE_MAX_PLANES];
  const hoct_xpoint *vp[HOCT_SURFACE_MAX_PLANES];
  for (int i = 0; i < pc->n; i++) pl[i] = pc->p[i].plane, nv[i] = (uint8_t)pc->p[i].n, vp[i] = pc->p[i].v;
  polys_moved(pl, nv, vp, pc->n, lo, out); /* lo: doubled box corner */
  return 1;
}

int surf_polys_shape(const hoct_hsurface *s, surf_pcache *m, int level, const surf_rec *r,
                    int *count, uint32_t *nvpack) {
  int64_t lo[3], hi[3];
  const hoct_xpolygon *p;
  hoct_xpolygon tmp[HOCT_SURFACE_MAX_PLANES];
  if (r->cs && surf_box(s, level, r->c, lo, hi) &&
      (m->cache[level] || (m->cache[level] = calloc(256, sizeof(pcache))))) {
    pcache *pc = &m->cache[level][r->cs];
    if (!pc->done && !surf_polys_cached(s, m, level, r, tmp, count)) return 0;
    *count = pc->n;
    p = pc->p;
  } else {
    if (surf_node_polys(s, level, r->c, &r->node, tmp, count, NULL) != HOCT_OK) return 0;
    p = tmp;
  }
  *nvpack = 0;
  for (int i = 0; i < *count; i++) *nvpack |= (uint32_t)(p[i].n & 31) << (5 * i);
  return 1;
}

static int child_polys(const hoct_hsurface *s, mctx *m, int level, const surf_rec *r, child *ch) {
  return surf_polys_cached(s, m, level, r, ch->p, &ch->n);
}

static int try_merge(const hoct_hsurface *s, mctx *m, int plevel, const int64_t pc[3], child ch[8],
                     const surf_rec *const rec[8], hoct_surface_node *res) {
  hoct_plane U[HOCT_SURFACE_MAX_PLANES];
  int nu = 0;
  for (int q = 0; q < 8; q++) { /* step 1 */
    if (!rec[q]) continue;
    for (int i = 0; i < surf_nplanes(rec[q]->node.config); i++) {
      const hoct_plane *p = &rec[q]->node.planes[i];
      int j = 0;
      while (j < nu && hoct_plane_cmp(&U[j], p) < 0) j++;
      if (j < nu && hoct_plane_cmp(&U[j], p) == 0) continue;
      if (nu == HOCT_SURFACE_MAX_PLANES) return 0;
      memmove(&U[j + 1], &U[j], (size_t)(nu - j) * sizeof U[0]);
      U[j] = *p;
      nu++;
    }
  }
  if (nu == 0) return 0;
  int cons[4][4];
  for (int a = 0; a < 4; a++)
    for (int b = 0; b < 4; b++) cons[a][b] = -1;
  for (int q = 0; q < 8; q++) {
    if (!rec[q]) continue;
    int pairs[HOCT_SURFACE_MAX_CREASES][2];
    int nc = hoct_config_creases(rec[q]->node.config, pairs);
    for (int c = 0; c < nc; c++) {
      int ia = -1, ib = -1;
      for (int j = 0; j < nu; j++) {
        if (!hoct_plane_cmp(&U[j], &rec[q]->node.planes[pairs[c][0]])) ia = j;
        if (!hoct_plane_cmp(&U[j], &rec[q]->node.planes[pairs[c][1]])) ib = j;
      }
      int lo = ia < ib ? ia : ib, hi = ia < ib ? ib : ia;
      int bit = (rec[q]->node.unions >> c) & 1;
      if (cons[lo][hi] >= 0 && cons[lo][hi] != bit) return 0;
      cons[lo][hi] = bit;
    }
  }
  hoct_surface_node cand;
  int idx[4];
  if (nu == 1) { /* the F-only case: every non-empty child is F(P); the parent F(P) clipped to
                   * a child is P cut by the child's box, which is that child's surface, so
                   * the test reduces to: P crosses the interior of exactly the non-empty
                   * children, and lies in no child's face */
    idx[0] = 0;
    make_candidate(HOCT_CONFIG_F, U, idx, 0, cons, res);
    int u[3];
    surf_dir(U[0].dir, u);
    for (int q = 0; q < 8; q++) {
      if (!ch[q].exists) continue;
      __int128 mn = 0, mx = 0;
      for (int a = 0; a < 3; a++) {
        __int128 x0 = (__int128)u[a] * ch[q].lo[a], x1 = (__int128)u[a] * ch[q].hi[a];
        mn += x0 < x1 ? x0 : x1;
        mx += x0 < x1 ? x1 : x0;
      }
      int crosses = mn < U[0].d && U[0].d < mx;
      if (U[0].dir < 3 && (U[0].d == mn || U[0].d == mx)) return 0; /* in a face */
      if (crosses != (rec[q] != NULL)) return 0;
    }
    return 1;
  }
  for (int q = 0; q < 8; q++) /* the children's surfaces, for the general test */
    if (rec[q] && !child_polys(s, m, plevel + 1, rec[q], &ch[q])) return -1;
  /* step 2: all orders where a distinguished plane comes first, the rest in U order */
  for (int first = -1; first < nu; first++) {
    int k = 0;
    if (first >= 0) idx[k++] = first;
    for (int j = 0; j < nu; j++)
      if (j != first) idx[k++] = j;
    static const int by_n[5][3] = {{0}, {0}, {HOCT_CONFIG_B2, HOCT_CONFIG_E, 0},
                                   {HOCT_CONFIG_B3, HOCT_CONFIG_DE, HOCT_CONFIG_BSTAR},
                                   {HOCT_CONFIG_B4, HOCT_CONFIG_T, 0}};
    for (int ci = 0; ci < 3; ci++) {
      int cfg = by_n[nu][ci];
      if (!cfg) continue;
      int ordered = cfg == HOCT_CONFIG_B2 || cfg == HOCT_CONFIG_B3 || cfg == HOCT_CONFIG_B4 ||
                    cfg == HOCT_CONFIG_E;
      if (ordered != (first < 0)) continue;
      int nc = hoct_config_creases(cfg, NULL);
      for (unsigned bits = 0; bits < (1u << nc); bits++) {
        if (!make_candidate(cfg, U, idx, bits, cons, &cand)) continue;
        int ok = test_candidate_fast(&cand, ch, rec);
        if (ok < 0) ok = test_candidate(s, plevel, pc, &cand, ch);
#ifdef SURF_MERGE_CHECK /* -DHOS_MERGE_CHECK: every shortcut decision against the reference */
        if (ok != test_candidate(s, plevel, pc, &cand, ch)) abort();
#endif
        if (ok) {
          *res = cand;
          return 1;
        }
      }
    }
  }
  return 0;
}

/* One run of whole sibling groups of a level: parents (merged or blocked markers) and the
 * children kept, in list order. Runs are independent, so threads take runs and the results
 * are joined in run order: the same lists as one thread makes. */
typedef struct mrun {
  size_t a, b;         /* records [a, b) of the level, whole groups */
  surf_list par, kept;
  int fail;            /* 1 out of memory, 2 a child's rebuild failed */
} mrun;

/* The merge of 8 sibling leaf cells is a function of their 8 DiscMC cases alone (every test
 * is exact and moves with the parent's corner), and scans repeat a few thousand such groups
 * hundreds of thousands of times: the answers are remembered, the parent's node kept relative
 * to its corner. Since the answers hold for any scan and isovalue, one table serves the whole
 * process (a user exploring isovalues pays for a group once), and the threads share it.
 * Open addressing on the 8 case bytes (0 = no child, so key 0 is never a group): a slot's key
 * is claimed once (compare-and-swap), its answer written to the next free entry and published
 * by the entry's number; a reader that finds a claimed slot not yet published decides for
 * itself. The answers are a dense array written as they come, so a cold start clears only
 * the keys (about 1.5 MiB); when the entries run out, further groups are decided as before. */
#define GMEMO_BITS 17
#define GMEMO_SIZE (1u << GMEMO_BITS)
#define GMEMO_ENTRIES (GMEMO_SIZE / 2)
typedef struct gentry {
  int8_t merged;
  hoct_surface_node node;
} gentry;
struct surf_gmemo {
  _Atomic uint64_t key[GMEMO_SIZE];
  _Atomic uint32_t entry[GMEMO_SIZE]; /* 0: not published, else the entry's index + 1 */
  atomic_size_t n;
  gentry *e; /* GMEMO_ENTRIES, written before they are published */
};

/* A process-wide table `type` (fields e, an array of `entries` entry_type written before
 * they are published, and zeroed slots), made on first use by name_shared() (NULL when out
 * of memory: no memo) and freed by name_forget(). */
#define SHARED_TABLE(name, type, entry_type, entries)                                          \
  static void name##_free(type *t) {                                                           \
    if (t) free(t->e);                                                                         \
    free(t);                                                                                   \
  }                                                                                            \
  static type *name##_make(void) {                                                             \
    type *t = util_big_calloc(1, sizeof(type));                                                \
    if (t && !(t->e = util_big_alloc((entries) * sizeof(entry_type)))) {                       \
      free(t);                                                                                 \
      t = NULL;                                                                                \
    }                                                                                          \
    return t;                                                                                  \
  }                                                                                            \
  static _Atomic(type *) name##_process;                                                       \
  static type *name##_shared(void) {                                                           \
    type *t = atomic_load_explicit(&name##_process, memory_order_acquire), *none = NULL;       \
    if (t) return t;                                                                           \
    type *fresh = name##_make();                                                               \
    if (!fresh) return NULL;                                                                   \
    if (atomic_compare_exchange_strong_explicit(&name##_process, &none, fresh,                 \
                                                memory_order_acq_rel, memory_order_acquire))   \
      return fresh;                                                                            \
    name##_free(fresh); /* another thread made it first */                                     \
    return none;                                                                               \
  }                                                                                            \
  static void name##_forget(void) {                                                            \
    name##_free(atomic_exchange_explicit(&name##_process, NULL, memory_order_acq_rel));        \
  }

SHARED_TABLE(gmemo, surf_gmemo, gentry, GMEMO_ENTRIES)
surf_gmemo *surf_gmemo_shared(void) { return gmemo_shared(); }

/* the slot holding key, or the empty slot where it would go */
static size_t gmemo_slot(surf_gmemo *g, uint64_t key) {
  uint64_t h = key * 0x9E3779B97F4A7C15ull;
  size_t i = (size_t)(h >> (64 - GMEMO_BITS));
  for (;;) {
    uint64_t k = atomic_load_explicit(&g->key[i], memory_order_relaxed);
    if (!k || k == key) return i;
    i = (i + 1) & (GMEMO_SIZE - 1);
  }
}

static void node_move(hoct_surface_node *n, const int64_t t[3], int sign) {
  const int64_t v[3] = {sign * t[0], sign * t[1], sign * t[2]};
  for (int i = 0; i < surf_nplanes(n->config); i++)
    n->planes[i] = surf_translate(n->planes[i], v);
}

/* the doubled-coordinate corner of a parent of leaf cells (2 cells a side) */
static void leaf_parent_lo(const int64_t pc[3], int64_t lo[3]) {
  for (int a = 0; a < 3; a++) lo[a] = 4 * pc[a];
}

int surf_gmemo_peek(surf_gmemo *g, uint64_t key, const int64_t pc[3], hoct_surface_node *node) {
  if (!g || !key) return -1;
  size_t slot = gmemo_slot(g, key);
  if (atomic_load_explicit(&g->key[slot], memory_order_relaxed) != key) return -1;
  uint32_t e = atomic_load_explicit(&g->entry[slot], memory_order_acquire);
  if (!e) return -1;
  if (!g->e[e - 1].merged) return 0;
  int64_t lo[3];
  leaf_parent_lo(pc, lo);
  *node = g->e[e - 1].node;
  node_move(node, lo, 1);
  return 1;
}

static void gmemo_put(surf_gmemo *g, uint64_t key, const int64_t pc[3], int merged,
                      const hoct_surface_node *node) {
  if (atomic_load_explicit(&g->n, memory_order_relaxed) >= GMEMO_ENTRIES) return;
  size_t slot;
  for (;;) { /* claim an empty slot, unless another worker has the key already */
    slot = gmemo_slot(g, key);
    uint64_t empty = 0;
    if (atomic_load_explicit(&g->key[slot], memory_order_relaxed) == key) return;
    if (atomic_compare_exchange_strong_explicit(&g->key[slot], &empty, key,
                                                memory_order_relaxed, memory_order_relaxed))
      break;
  }
  size_t e = atomic_fetch_add_explicit(&g->n, 1, memory_order_relaxed);
  if (e >= GMEMO_ENTRIES) return; /* full: the key stays unpublished */
  g->e[e].merged = (int8_t)merged;
  memset(&g->e[e].node, 0, sizeof g->e[e].node);
  if (merged) {
    int64_t lo[3];
    leaf_parent_lo(pc, lo);
    g->e[e].node = *node;
    node_move(&g->e[e].node, lo, -1);
  }
  atomic_store_explicit(&g->entry[slot], (uint32_t)e + 1, memory_order_release);
}

/* Above the leaves, a group's merge is a function of its 8 children's nodes moved to the
 * parent's corner and of their size, as long as the parent is a whole cube inside the volume
 * (at the far faces boxes are clipped). Those groups repeat too (cthead at 1500: 35,536
 * merged nodes above the leaves, 4,289 distinct), so they are remembered the same way, in a
 * second process-wide table keyed by the whole moved group: slots hold the key's hash
 * (claimed by compare-and-swap) and, once published, its entry, whose full key is compared.
 * An answer found by two workers at once is stored twice, harmlessly. */
typedef struct ukey {
  uint8_t depth; /* L - l: the children are cubes of 2^depth cells */
  uint8_t config[8], unions[8];
  struct { int64_t d; uint8_t dir; int8_t sign; } plane[8][HOCT_SURFACE_MAX_PLANES];
} ukey;

#define UMEMO_BITS 14
#define UMEMO_SIZE (1u << UMEMO_BITS)
#define UMEMO_ENTRIES (UMEMO_SIZE / 2)
typedef struct uentry {
  ukey key;
  int8_t merged;
  hoct_surface_node node; /* relative to the parent's corner */
} uentry;
typedef struct umemo {
  _Atomic uint64_t hash[UMEMO_SIZE];
  _Atomic uint32_t entry[UMEMO_SIZE];
  atomic_size_t n;
  uentry *e;
} umemo;

SHARED_TABLE(umemo, umemo, uentry, UMEMO_ENTRIES)

void hoct_hsurface_forget_merges(void) {
  gmemo_forget();
  umemo_forget();
}

/* the key of the group, with its hash; 0 when the table does not take the group */
static int ukey_make(const hoct_hsurface *s, int l, const int64_t pc[3],
                     const surf_rec *const rec[8], int64_t plo[3], ukey *k, uint64_t *hash) {
  int64_t phi[3];
  if (l >= s->L || !surf_box(s, l - 1, pc, plo, phi)) return 0; /* a clipped parent */
  memset(k, 0, sizeof *k); /* padding too: the key is hashed and compared as bytes */
  k->depth = (uint8_t)(s->L - l);
  for (int q = 0; q < 8; q++) {
    if (!rec[q]) continue;
    hoct_surface_node n = rec[q]->node;
    node_move(&n, plo, -1);
    k->config[q] = n.config;
    k->unions[q] = n.unions;
    for (int i = 0; i < surf_nplanes(n.config); i++)
      k->plane[q][i].d = n.planes[i].d, k->plane[q][i].dir = n.planes[i].dir,
      k->plane[q][i].sign = n.planes[i].sign;
  }
  *hash = key_hash(k, sizeof *k) | 1; /* never 0 */
  return 1;
}

/* 1 merged (node set, moved to the parent at plo), 0 not, -1 not known */
static int umemo_peek(umemo *u, const ukey *k, uint64_t hash, const int64_t plo[3],
                      hoct_surface_node *node) {
  for (size_t i = (size_t)(hash >> (64 - UMEMO_BITS)), tries = 0; tries < UMEMO_SIZE;
       i = (i + 1) & (UMEMO_SIZE - 1), tries++) {
    uint64_t h = atomic_load_explicit(&u->hash[i], memory_order_relaxed);
    if (!h) return -1;
    if (h != hash) continue;
    uint32_t e = atomic_load_explicit(&u->entry[i], memory_order_acquire);
    if (!e || memcmp(&u->e[e - 1].key, k, sizeof *k)) continue; /* being written, or a collision */
    if (!u->e[e - 1].merged) return 0;
    *node = u->e[e - 1].node;
    node_move(node, plo, 1);
    return 1;
  }
  return -1;
}

static void umemo_put(umemo *u, const ukey *k, uint64_t hash, const int64_t plo[3], int merged,
                      const hoct_surface_node *node) {
  if (atomic_load_explicit(&u->n, memory_order_relaxed) >= UMEMO_ENTRIES) return;
  size_t i = (size_t)(hash >> (64 - UMEMO_BITS));
  for (;; i = (i + 1) & (UMEMO_SIZE - 1)) {
    uint64_t empty = 0;
    if (atomic_compare_exchange_strong_explicit(&u->hash[i], &empty, hash, memory_order_relaxed,
                                                memory_order_relaxed))
      break;
  }
  size_t e = atomic_fetch_add_explicit(&u->n, 1, memory_order_relaxed);
  if (e >= UMEMO_ENTRIES) return;
  uentry *x = &u->e[e];
  memcpy(&x->key, k, sizeof *k); /* padding included: keys are compared as bytes */
  x->merged = (int8_t)merged;
  memset(&x->node, 0, sizeof x->node);
  if (merged) {
    x->node = *node;
    node_move(&x->node, plo, -1);
  }
  atomic_store_explicit(&u->entry[i], (uint32_t)e + 1, memory_order_release);
}

int surf_merge_group(const hoct_hsurface *s, surf_pcache *m, surf_gmemo *g, int l,
                    const int64_t pc[3], const surf_rec *const rec[8], uint64_t key,
                    surf_rec *parent) {
  memset(parent, 0, sizeof *parent);
  memcpy(parent->c, pc, sizeof parent->c);
  parent->flags = SURF_BLOCKED;
  for (int q = 0; q < 8; q++)
    if (rec[q] && (rec[q]->flags & SURF_BLOCKED)) return 0;
  if (!g) key = 0;
  int merged = surf_gmemo_peek(g, key, pc, &parent->node);
  umemo *um = key ? NULL : umemo_shared(); /* above the leaves */
  ukey uk;
  uint64_t uh = 0;
  int64_t plo[3] = {0, 0, 0};
  if (um && ukey_make(s, l, pc, rec, plo, &uk, &uh)) merged = umemo_peek(um, &uk, uh, plo, &parent->node);
  else um = NULL;
#ifdef SURF_MERGE_CHECK /* every remembered answer against a fresh one */
  int known = merged;
  hoct_surface_node kept = parent->node;
  merged = -1;
#endif
  if (merged < 0) {
    int64_t n[3];
    surf_level_dims(s, l, n);
    child ch[8];
    for (int q = 0; q < 8; q++) {
      int64_t cc[3] = {2 * pc[0] + (q & 1), 2 * pc[1] + ((q >> 1) & 1), 2 * pc[2] + ((q >> 2) & 1)};
      ch[q].exists = cc[0] < n[0] && cc[1] < n[1] && cc[2] < n[2];
      ch[q].n = 0;
      if (!ch[q].exists) continue;
      memcpy(ch[q].c, cc, sizeof cc);
      surf_box(s, l, cc, ch[q].lo, ch[q].hi);
    }
    merged = try_merge(s, m, l - 1, pc, ch, rec, &parent->node);
    if (merged < 0) return -1;
    if (key) gmemo_put(g, key, pc, merged, &parent->node);
    if (um) umemo_put(um, &uk, uh, plo, merged, &parent->node);
  }
#ifdef SURF_MERGE_CHECK
  if (known >= 0) {
    if (known != merged) abort();
    if (merged && (kept.config != parent->node.config || kept.unions != parent->node.unions))
      abort();
    for (int i = 0; merged && i < surf_nplanes(kept.config); i++)
      if (hoct_plane_cmp(&kept.planes[i], &parent->node.planes[i])) abort();
  }
#endif
  if (merged) parent->flags = 0;
  else memset(&parent->node, 0, sizeof parent->node);
  return merged;
}

typedef struct mjob {
  const hoct_hsurface *s;
  const surf_list *cur;
  int l;
  int64_t n[3];
  mrun *runs;
  mctx *m;          /* one per worker: the rebuilt-cell caches */
  surf_gmemo *memo;  /* shared by the workers (NULL: none), leaf level only */
} mjob;

static void merge_run(void *ctx, size_t task, int worker) {
  mjob *J = ctx;
  const hoct_hsurface *s = J->s;
  const surf_list *cur = J->cur;
  mrun *R = &J->runs[task];
  mctx *m = &J->m[worker];
  int l = J->l;
  for (size_t g0 = R->a; g0 < R->b;) {
    size_t g1 = g0 + 1;
    int64_t pc[3] = {cur->r[g0].c[0] >> 1, cur->r[g0].c[1] >> 1, cur->r[g0].c[2] >> 1};
    while (g1 < R->b && (cur->r[g1].c[0] >> 1) == pc[0] && (cur->r[g1].c[1] >> 1) == pc[1] &&
           (cur->r[g1].c[2] >> 1) == pc[2])
      g1++;
    const surf_rec *rec[8] = {0};
    for (size_t i = g0; i < g1; i++) {
      const surf_rec *r = &cur->r[i];
      rec[(r->c[0] & 1) | ((r->c[1] & 1) << 1) | ((r->c[2] & 1) << 2)] = r;
    }
    /* the key of a group of leaf cells that all lie inside the volume */
    uint64_t key = 0;
    if (l == s->L) {
      for (int q = 0; q < 8; q++) {
        int64_t cc[3] = {2 * pc[0] + (q & 1), 2 * pc[1] + ((q >> 1) & 1), 2 * pc[2] + ((q >> 2) & 1)};
        if (cc[0] >= J->n[0] || cc[1] >= J->n[1] || cc[2] >= J->n[2] || (rec[q] && !rec[q]->cs)) {
          key = 0;
          break;
        }
        if (rec[q]) key |= (uint64_t)rec[q]->cs << (8 * q);
      }
    }
    surf_rec parent;
    int merged = surf_merge_group(s, m, J->memo, l, pc, rec, key, &parent);
    if (merged < 0) {
      R->fail = 2;
      return;
    }
    if (!merged)
      for (size_t i = g0; i < g1; i++)
        if (!(cur->r[i].flags & SURF_BLOCKED) && !surf_push(&R->kept, &cur->r[i])) {
          R->fail = 1;
          return;
        }
    if (!surf_push(&R->par, &parent)) {
      R->fail = 1;
      return;
    }
    g0 = g1;
  }
}


/* records per run: large enough that a run is real work, small enough to balance threads */
#define MERGE_RUN 4096

hoct_status surf_merge_threads(hoct_hsurface *s, int threads, hoct_error *err) {
  threads = util_par_threads(threads);
  mctx *m = calloc((size_t)threads, sizeof *m); /* one cache per worker */
  if (!m) return hoct_fail(err, HOCT_ERR_NOMEM, "surface merge: out of memory");
  hoct_status st = HOCT_OK;
  mrun *runs = NULL;
  size_t capruns = 0;
  /* for the leaf level (none when it merged during extraction, or out of memory: every group
   * is then decided afresh) */
  surf_gmemo *memo = s->leaf_merged ? NULL : surf_gmemo_shared();
  for (int l = s->leaf_merged ? s->L - 1 : s->L; l >= 1 && st == HOCT_OK; l--) {
    surf_list *cur = &s->lv[l], kept = {0};
    surf_sort(cur); /* Morton order: siblings are contiguous */
    /* cut the level into runs at group boundaries */
    size_t nruns = 0;
    for (size_t a = 0; a < cur->n;) {
      size_t b = a + MERGE_RUN < cur->n ? a + MERGE_RUN : cur->n;
      while (b < cur->n && (cur->r[b].c[0] >> 1) == (cur->r[b - 1].c[0] >> 1) &&
             (cur->r[b].c[1] >> 1) == (cur->r[b - 1].c[1] >> 1) &&
             (cur->r[b].c[2] >> 1) == (cur->r[b - 1].c[2] >> 1))
        b++;
      if (nruns == capruns) {
        size_t nc = capruns ? 2 * capruns : 64;
        mrun *nr = realloc(runs, nc * sizeof *nr);
        if (!nr) {
          st = hoct_fail(err, HOCT_ERR_NOMEM, "surface merge: out of memory");
          break;
        }
        runs = nr;
        capruns = nc;
      }
      memset(&runs[nruns], 0, sizeof runs[nruns]);
      runs[nruns].a = a;
      runs[nruns].b = b;
      nruns++;
      a = b;
    }
    if (st != HOCT_OK) break;
    mjob J = {s, cur, l, {0, 0, 0}, runs, m, l == s->L ? memo : NULL};
    surf_level_dims(s, l, J.n);
    util_par_run(threads, nruns, merge_run, &J);
    for (size_t r = 0; r < nruns && st == HOCT_OK; r++) {
      if (runs[r].fail == 2)
        st = hoct_fail(err, HOCT_ERR_ARG, "surface merge: a child's rebuild failed");
      else if (runs[r].fail || !surf_append(&s->lv[l - 1], &runs[r].par) ||
               !surf_append(&kept, &runs[r].kept))
        st = hoct_fail(err, HOCT_ERR_NOMEM, "surface merge: out of memory");
    }
    for (size_t r = 0; r < nruns; r++) free(runs[r].par.r), free(runs[r].kept.r);
    if (st != HOCT_OK) {
      free(kept.r);
      break;
    }
    free(cur->r);
    *cur = kept;
    surf_sort(cur);
  }
  free(runs);
  for (int w = 0; w < threads; w++) pcache_clear(&m[w]);
  free(m); /* the array itself, not surf_pcache_free: the caches were allocated inline */
  if (st != HOCT_OK) return st;
  /* the root level keeps no blocked markers */
  surf_list *r0 = &s->lv[0];
  size_t k = 0;
  for (size_t i = 0; i < r0->n; i++)
    if (!(r0->r[i].flags & SURF_BLOCKED)) r0->r[k++] = r0->r[i];
  r0->n = k;
  surf_sort(r0);
  return HOCT_OK;
}

hoct_status surf_merge(hoct_hsurface *s, hoct_error *err) { return surf_merge_threads(s, 1, err); }
