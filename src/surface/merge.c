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
 * Morton order, so that siblings are contiguous and parents come out in order.
 * Leaf fusion (surf_fuse_group): the extractions hand each group of 8 leaf cells to the merge
 * as they find it, so that the cells a merge replaces are never stored. Answers are
 * remembered in the process-wide memo (memo.c); the children's rebuilt surfaces come from the
 * rebuild cache (pcache.c). */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "surface/fastclip.h"
#include "surface/hsurface.h"
#include "util/alloc.h"
#include "util/par.h"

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

static int child_polys(const hoct_hsurface *s, surf_pcache *m, int level, const surf_rec *r, child *ch) {
  return surf_polys_cached(s, m, level, r, ch->p, &ch->n);
}

static int try_merge(const hoct_hsurface *s, surf_pcache *m, int plevel, const int64_t pc[3], child ch[8],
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
#ifdef SURF_MERGE_CHECK /* -DSURF_MERGE_CHECK: every shortcut decision against the reference */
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
  surf_umemo *um = key ? NULL : surf_umemo_shared(); /* above the leaves */
  surf_ukey uk;
  uint64_t uh = 0;
  int64_t plo[3] = {0, 0, 0};
  if (um && surf_ukey_make(s, l, pc, rec, plo, &uk, &uh))
    merged = surf_umemo_peek(um, &uk, uh, plo, &parent->node);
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
    if (key) surf_gmemo_put(g, key, pc, merged, &parent->node);
    if (um) surf_umemo_put(um, &uk, uh, plo, merged, &parent->node);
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

int surf_fuse_group(const hoct_hsurface *s, surf_pcache *m, surf_gmemo *g, const int64_t pc[3],
                   uint32_t in, const int nb[3], surf_list *kept, surf_list *par,
                   int64_t consumed[HOCT_CONFIG_COUNT]) {
  unsigned char cs[8] = {0};
  int any = 0, whole = nb[0] == 3 && nb[1] == 3 && nb[2] == 3;
  for (int q = 0; q < 8; q++) {
    int x = q & 1, y = (q >> 1) & 1, z = (q >> 2) & 1;
    if (x + 1 >= nb[0] || y + 1 >= nb[1] || z + 1 >= nb[2]) continue;
    unsigned c = surf_block_case(in, x, y, z);
    if (c != 0 && c != 255) cs[q] = (unsigned char)c, any = 1;
  }
  if (!any) return 0;
  uint64_t key = whole ? surf_leaf_key(cs) : 0;
  surf_rec parent;
  memset(&parent, 0, sizeof parent);
  memcpy(parent.c, pc, sizeof parent.c);
  int merged = -1;
#ifndef SURF_MERGE_CHECK /* (the check wants every group through surf_merge_group) */
  merged = surf_gmemo_peek(g, key, pc, &parent.node); /* merged: no cells made */
  if (merged == 0) parent.flags = SURF_BLOCKED; /* surf_merge_group's marker */
#endif
  surf_rec cells[8];
  const surf_rec *rec[8] = {0};
  if (merged != 1) {
    for (int q = 0; q < 8; q++) {
      if (!cs[q]) continue;
      memset(&cells[q], 0, sizeof cells[q]);
      cells[q].c[0] = 2 * pc[0] + (q & 1), cells[q].c[1] = 2 * pc[1] + ((q >> 1) & 1);
      cells[q].c[2] = 2 * pc[2] + ((q >> 2) & 1);
      cells[q].node = hoct_discmc_cell_node(cs[q], cells[q].c);
      cells[q].cs = cs[q];
      rec[q] = &cells[q];
    }
  }
  if (merged < 0 && (merged = surf_merge_group(s, m, g, s->L, pc, rec, key, &parent)) < 0) return 2;
  for (int q = 0; q < 8; q++) {
    if (!cs[q]) continue;
    if (merged) consumed[hoct_discmc_case_get(cs[q])->node.config]++;
    else if (!surf_push(kept, rec[q])) return 1; /* octant order is Morton order */
  }
  parent.flags |= SURF_FUSED;
  return surf_push(par, &parent) ? 0 : 1;
}

typedef struct mjob {
  const hoct_hsurface *s;
  const surf_list *cur;
  int l;
  int64_t n[3];
  mrun *runs;
  surf_pcache **m;  /* one per worker: the rebuilt-cell caches */
  surf_gmemo *memo;  /* shared by the workers (NULL: none), leaf level only */
} mjob;

static void merge_run(void *ctx, size_t task, int worker) {
  mjob *J = ctx;
  const hoct_hsurface *s = J->s;
  const surf_list *cur = J->cur;
  mrun *R = &J->runs[task];
  surf_pcache *m = J->m[worker];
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

hoct_status surf_merge(hoct_hsurface *s, int threads, hoct_error *err) {
  threads = util_par_threads(threads);
  surf_pcache **m = util_calloc((size_t)threads, sizeof *m); /* one cache per worker */
  for (int w = 0; m && w < threads; w++)
    if (!(m[w] = surf_pcache_new())) {
      for (int v = 0; v < w; v++) surf_pcache_free(m[v]);
      free(m);
      m = NULL;
    }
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
        mrun *nr = util_realloc(runs, nc * sizeof *nr);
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
  for (int w = 0; w < threads; w++) surf_pcache_free(m[w]);
  free(m);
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
