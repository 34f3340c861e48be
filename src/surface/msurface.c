/* msurface.c: multiresolution surfaces (paper Fig. 5; research.md 2.6): full resolution in
 * the focus, coarse approximations with a recorded error outside, closed at the seams.
 *
 * The partition of the volume into cells is the adaptive extraction's (adaptive.c) with
 * another rule for where a cell starts: a crossed node starts one when it is a full cube
 * outside the focus whose approximation (its corners' DiscMC case, scaled) is within
 * u_surface / Imp of the full-resolution surface. adaptive.c then emits the cells and closes
 * the cracks between levels with patches in the coarser cell's faces, so the finer, more
 * interesting side keeps its surface: the focus is exactly the full-resolution surface.
 *
 * The error test reads the full-resolution facets of the node (leaf cells of an unmerged
 * FULL encoding, found by Morton range) and a bucket grid of all of them (closed.c's), and
 * stops at the first sample beyond the tolerance: most tested nodes fail early, and a node is
 * only tested when its parent failed. Results are memoised, since adaptive.c asks about the
 * same nodes from every neighbour. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* focus_ctx: the resolved focus and Imp */
#include "focus/focus_internal.h"
#include "surface/hsurface.h"
#include "util/alloc.h"

/* ---- memo: (level, c) -> accepted, error ----------------------------------------------- */

typedef struct mslot {
  int64_t c[3];
  int level; /* -1: empty */
  int ok;
  float err;
} mslot;

typedef struct memo {
  mslot *s;
  size_t cap, n; /* cap a power of two */
} memo;

static size_t mhash(int level, const int64_t c[3], size_t cap) {
  uint64_t h = (uint64_t)level * 0x9E3779B97F4A7C15ull;
  for (int a = 0; a < 3; a++) h = (h ^ (uint64_t)c[a]) * 0xFF51AFD7ED558CCDull;
  return (size_t)(h ^ (h >> 29)) & (cap - 1);
}

static mslot *memo_find(memo *m, int level, const int64_t c[3]) {
  if (!m->cap) return NULL;
  for (size_t i = mhash(level, c, m->cap);; i = (i + 1) & (m->cap - 1)) {
    mslot *q = &m->s[i];
    if (q->level < 0) return NULL;
    if (q->level == level && q->c[0] == c[0] && q->c[1] == c[1] && q->c[2] == c[2]) return q;
  }
}

static int memo_put(memo *m, int level, const int64_t c[3], int ok, float err) {
  if (2 * (m->n + 1) > m->cap) {
    size_t nc = m->cap ? 2 * m->cap : 1024;
    mslot *ns = util_malloc(nc * sizeof *ns);
    if (!ns) return 0;
    for (size_t i = 0; i < nc; i++) ns[i].level = -1;
    for (size_t i = 0; i < m->cap; i++) {
      if (m->s[i].level < 0) continue;
      size_t j = mhash(m->s[i].level, m->s[i].c, nc);
      while (ns[j].level >= 0) j = (j + 1) & (nc - 1);
      ns[j] = m->s[i];
    }
    free(m->s);
    m->s = ns;
    m->cap = nc;
  }
  size_t j = mhash(level, c, m->cap);
  while (m->s[j].level >= 0) j = (j + 1) & (m->cap - 1);
  mslot q = {{c[0], c[1], c[2]}, level, ok, err};
  m->s[j] = q;
  m->n++;
  return 1;
}

/* ---- the context ------------------------------------------------------------------------ */

typedef struct mctx {
  const hoct_tree *t;
  const hoct_volume *vol;
  double iso, u_surface;
  hoct_hsurface *s; /* being built */
  focus_ctx fc; /* the resolved focus */
  int L;
  /* full resolution: leaf cells in Morton order, their Morton keys, their facets */
  const surf_rec *leaf;
  size_t nleaf;
  uint64_t *key;
  size_t *tri0;     /* facets of leaf i: tri[tri0[i] .. tri0[i + 1]) */
  surf_dtri *tri;
  surf_dgrid grid; /* over tri */
  memo memo;
  int failed;
} mctx;

static uint64_t morton(const int64_t c[3]) {
  uint64_t k = 0;
  for (int b = 0; b < 21; b++)
    for (int a = 0; a < 3; a++) k |= (((uint64_t)c[a] >> b) & 1u) << (3 * b + a);
  return k;
}

static size_t lower(const uint64_t *k, size_t n, uint64_t x) {
  size_t a = 0, b = n;
  while (a < b) {
    size_t m = a + (b - a) / 2;
    if (k[m] < x) a = m + 1;
    else b = m;
  }
  return a;
}

static void to_index(const int64_t X[3], double p[3]) {
  for (int a = 0; a < 3; a++) p[a] = 0.5 * (double)X[a];
}

/* the full-resolution facets as triangles in index units */
static int fine_facets(mctx *m) {
  size_t nt = 0;
  for (size_t i = 0; i < m->nleaf; i++) nt += hoct_discmc_case_get(m->leaf[i].cs)->nfacets;
  m->key = util_malloc((m->nleaf ? m->nleaf : 1) * sizeof *m->key);
  m->tri0 = util_malloc((m->nleaf + 1) * sizeof *m->tri0);
  m->tri = util_malloc((nt ? nt : 1) * sizeof *m->tri);
  if (!m->key || !m->tri0 || !m->tri) return 0;
  size_t k = 0;
  for (size_t i = 0; i < m->nleaf; i++) {
    const surf_rec *r = &m->leaf[i];
    m->key[i] = morton(r->c);
    m->tri0[i] = k;
    const hoct_discmc_case *cs = hoct_discmc_case_get(r->cs);
    for (int f = 0; f < cs->nfacets; f++) {
      double *v[3] = {m->tri[k].a, m->tri[k].b, m->tri[k].c};
      for (int q = 0; q < 3; q++) {
        int64_t X[3];
        hoct_discmc_edge_point(cs->facets[f].e[q], X);
        for (int a = 0; a < 3; a++) X[a] += 2 * r->c[a];
        to_index(X, v[q]);
      }
      k++;
    }
  }
  m->tri0[m->nleaf] = k;
  for (size_t i = 1; i < m->nleaf; i++)
    if (m->key[i - 1] >= m->key[i]) return -1; /* the lists are in Morton order */
  if (k && !surf_dgrid_build(&m->grid, m->tri, k, surf_dgrid_cell(m->tri, k))) return 0;
  return 1;
}

/* The distance from p to the triangles t (starting with *hint, the last nearest), or any
 * value <= enough as soon as one triangle is that close: only distances above the running
 * maximum matter. */
static double dist_to(const double p[3], const surf_dtri *t, size_t n, size_t *hint,
                      double enough) {
  double best = surf_dtri_dist2(p, &t[*hint]), e2 = enough * enough;
  if (best <= e2) return sqrt(best);
  for (size_t i = 0; i < n; i++) {
    if (i == *hint) continue;
    double d = surf_dtri_dist2(p, &t[i]);
    if (d < best) {
      best = d;
      *hint = i;
      if (d <= e2) break;
    }
  }
  return sqrt(best);
}

/* The error of approximating the full-resolution surface in node (level, c) by the scaled
 * DiscMC case of its corners, or a value > tol as soon as one sample exceeds tol. */
static double approx_error(mctx *m, int level, const int64_t c[3], double tol) {
  int64_t sz = (int64_t)1 << (m->L - level);
  unsigned cs = 0;
  for (int q = 0; q < 8; q++)
    if (hoct_volume_get(m->vol, (c[0] + (q & 1)) * sz, (c[1] + ((q >> 1) & 1)) * sz,
                        (c[2] + ((q >> 2) & 1)) * sz) >= m->iso)
      cs |= 1u << q;
  if (cs == 0 || cs == 255) return INFINITY; /* the node holds surface (it is crossed) */
  int64_t lo[3] = {c[0] * sz, c[1] * sz, c[2] * sz};
  hoct_surface_node node = surf_scaled_node(cs, lo, sz);
  hoct_xpolygon poly[HOCT_SURFACE_MAX_PLANES];
  int np = 0;
  if (surf_node_polys(m->s, level, c, &node, poly, &np, NULL) != HOCT_OK || np == 0) return INFINITY;
  surf_dtri at[HOCT_SURFACE_MAX_PLANES * HOCT_XPOLYGON_MAX];
  size_t nat = 0;
  for (int i = 0; i < np; i++)
    for (int j = 1; j + 1 < poly[i].n; j++) {
      const hoct_xpoint *v[3] = {&poly[i].v[0], &poly[i].v[j], &poly[i].v[j + 1]};
      double *o[3] = {at[nat].a, at[nat].b, at[nat].c};
      for (int q = 0; q < 3; q++)
        for (int a = 0; a < 3; a++) o[q][a] = 0.5 * (double)v[q]->x[a] / (double)v[q]->w;
      nat++;
    }
  double e = 0;
  size_t hint = 0;
  /* full resolution -> approximation: facet vertices and centroids */
  uint64_t k0 = morton(c) << (3 * (m->L - level)), k1 = (morton(c) + 1) << (3 * (m->L - level));
  size_t i0 = lower(m->key, m->nleaf, k0), i1 = lower(m->key, m->nleaf, k1);
  if (i0 == i1) return INFINITY;
  for (size_t f = m->tri0[i0]; f < m->tri0[i1]; f++) {
    const surf_dtri *t = &m->tri[f];
    double g[3];
    for (int a = 0; a < 3; a++) g[a] = (t->a[a] + t->b[a] + t->c[a]) / 3;
    const double *p[4] = {t->a, t->b, t->c, g};
    for (int q = 0; q < 4; q++) {
      double d = dist_to(p[q], at, nat, &hint, e);
      if (d > e) e = d;
      if (e > tol) return e;
    }
  }
  /* approximation -> full resolution: a barycentric grid of about one point per unit area */
  for (size_t i = 0; i < nat; i++) {
    const surf_dtri *t = &at[i];
    double ab[3], ac[3], cr[3];
    for (int a = 0; a < 3; a++) ab[a] = t->b[a] - t->a[a], ac[a] = t->c[a] - t->a[a];
    cr[0] = ab[1] * ac[2] - ab[2] * ac[1], cr[1] = ab[2] * ac[0] - ab[0] * ac[2];
    cr[2] = ab[0] * ac[1] - ab[1] * ac[0];
    double mm = ceil(sqrt(0.5 * sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2])));
    int n = mm >= 256 ? 256 : mm >= 1 ? (int)mm : 1;
    for (int u = 0; u <= n; u++)
      for (int v = 0; u + v <= n; v++) {
        double p[3];
        for (int a = 0; a < 3; a++) p[a] = t->a[a] + (u * ab[a] + v * ac[a]) / n;
        double d = surf_dgrid_dist(&m->grid, p, e);
        if (d > e) e = d;
        if (e > tol) return e;
      }
  }
  return e;
}

static int starts_cell(void *vp, int level, const int64_t c[3]) {
  mctx *m = vp;
  if (m->failed) return 1;
  double mn = hoct_tree_node_min(m->t, level, c[0], c[1], c[2]);
  double mx = hoct_tree_node_max(m->t, level, c[0], c[1], c[2]);
  if (mx < m->iso || mn >= m->iso) return 1; /* no surface at any resolution */
  int64_t lo[3], hi[3];
  if (!surf_box(m->s, level, c, lo, hi)) return 0;
  double imp = focus_imp(&m->fc, level, c[0], c[1], c[2]);
  if (imp >= 1) return 0;
  mslot *q = memo_find(&m->memo, level, c);
  if (q) return q->ok;
  double tol = m->u_surface / imp;
  double e = approx_error(m, level, c, tol);
  int ok = e <= tol;
  if (!memo_put(&m->memo, level, c, ok, (float)e)) m->failed = 1;
  return ok;
}

void hoct_msurface_opts_init(hoct_msurface_opts *o) {
  memset(o, 0, sizeof *o);
  o->u_surface = 1;
  o->merge = 1;
}

/* the recorded error of every node: its own as a coarse cell, the largest of the cells it
 * was merged from */
static void record_errors(mctx *m) {
  hoct_hsurface *s = m->s;
  for (size_t i = 0; i < m->memo.cap; i++) {
    const mslot *q = &m->memo.s[i];
    if (q->level < 0 || !q->ok) continue;
    for (int l = q->level; l >= 0; l--) {
      int64_t a[3] = {q->c[0] >> (q->level - l), q->c[1] >> (q->level - l), q->c[2] >> (q->level - l)};
      int64_t idx = hoct_hsurface_find_node(s, l, a);
      if (idx < 0) continue;
      surf_rec *r = &s->lv[l].r[idx];
      if (!(r->flags & SURF_BLOCKED) && q->err > r->err) r->err = q->err;
      break;
    }
  }
}

hoct_status hoct_hsurface_build_focus(const hoct_tree *t, double iso, const hoct_msurface_opts *opts,
                                      hoct_hsurface **out, char *note, hoct_error *err) {
  if (note) note[0] = 0;
  if (out) *out = NULL;
  if (!out) return hoct_fail(err, HOCT_ERR_ARG, "multiresolution surface: no output");
  hoct_msurface_opts defaults;
  hoct_msurface_opts_init(&defaults);
  const hoct_msurface_opts *o = opts ? opts : &defaults;
  if (!o->focus.has_box && !o->focus.has_range)
    return hoct_fail(err, HOCT_ERR_ARG, "multiresolution surface: no focus (give a box or a value range)");
  double us = o->u_surface < 0 ? 1 : o->u_surface;
  if (!isfinite(us))
    return hoct_fail(err, HOCT_ERR_ARG, "u_surface %g: want a finite number >= 0", o->u_surface);
  mctx m;
  memset(&m, 0, sizeof m);
  m.t = t;
  m.iso = iso;
  m.u_surface = us;
  hoct_status st = surf_create(t, iso, HOCT_SURFACE_MULTIRES, &m.s, err);
  if (st) return st;
  hoct_tree_info info;
  hoct_tree_get_info(t, &info);
  char resolved_note[256] = "";
  st = focus_resolve(&m.fc, t, &info, &o->focus, resolved_note, err);
  if (st) {
    hoct_hsurface_free(m.s);
    return st;
  }
  if (note) memcpy(note, resolved_note, sizeof resolved_note);
  m.vol = hoct_tree_volume(t);
  m.L = m.s->L;
  double t0 = surf_now();
  hoct_hsurface *full = NULL;
  hoct_surface_opts fo;
  hoct_surface_opts_init(&fo);
  fo.merge = 0;
  fo.threads = o->threads;
  st = hoct_hsurface_build(t, iso, &fo, &full, err);
  if (!st) {
    m.leaf = full->lv[m.L].r;
    m.nleaf = full->lv[m.L].n;
    int r = fine_facets(&m);
    if (r == 0) st = hoct_fail(err, HOCT_ERR_NOMEM, "multiresolution surface: out of memory");
    if (r < 0) st = hoct_fail(err, HOCT_ERR_ARG, "multiresolution surface: leaf cells out of order");
  }
  if (!st && m.nleaf) st = surf_adaptive_extract(m.s, t, starts_cell, &m, 1, 0, err);
  if (!st && m.failed) st = hoct_fail(err, HOCT_ERR_NOMEM, "multiresolution surface: out of memory");
  if (!st) {
    hoct_surface_stats *ss = &m.s->st;
    ss->u_surface = us;
    for (int l = 0; l < m.L; l++) ss->approx_cells += (int64_t)m.s->lv[l].n;
    for (size_t i = 0; i < m.s->lv[m.L].n; i++) {
      const int64_t *c = m.s->lv[m.L].r[i].c;
      if (focus_imp(&m.fc, m.L, c[0], c[1], c[2]) >= 1) ss->focus_cells++;
    }
    for (size_t i = 0; i < m.memo.cap; i++)
      if (m.memo.s[i].level >= 0 && m.memo.s[i].ok && m.memo.s[i].err > ss->max_approx_error)
        ss->max_approx_error = m.memo.s[i].err;
    surf_finish(m.s, t0, 1);
    if (o->merge) st = surf_merge_timed(m.s, o->threads, err);
    if (!st) record_errors(&m); /* on each cell, or the node it was merged into */
  }
  hoct_hsurface_free(full);
  free(m.key);
  free(m.tri0);
  free(m.tri);
  surf_dgrid_free(&m.grid);
  free(m.memo.s);
  if (st) {
    hoct_hsurface_free(m.s);
    return st;
  }
  *out = m.s;
  return HOCT_OK;
}
