/* closed.c: exact open-edge count for large polygon sets, and the sampled Hausdorff distance.
 *
 * Open edges: every directed polygon edge is put on its supporting line, keyed exactly by the
 * line's reduced direction D and its moment P x D (rational, reduced); along a line, edges are
 * intervals of the parameter t = P . D with a direction +-1. Sweeping the sorted endpoints of a
 * line gives the net directed multiplicity on each elementary interval; a closed, consistently
 * oriented surface has 0 everywhere. This is compare.c's rule (split every edge at every vertex
 * on it, cancel opposite edges) in O(E log E), so T-junctions between merged and fine polygons
 * are handled. Intervals in a face of the given box are not counted.
 *
 * Hausdorff: points sampled on one set (vertices, centroids and a barycentric grid per fan
 * triangle), each measured against the other set's triangles through a uniform bucket grid
 * searched ring by ring until no closer triangle can exist. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hoct/surface.h"

#include "surface/surface_internal.h"
#include "util/alloc.h"

typedef struct lseg {
  uint64_t h;              /* hash of the key, compared first */
  __int128 D[3], M[3], mw; /* line key: direction, moment numerator, moment denominator */
  __int128 t0n, t0d, t1n, t1d; /* parameters t = num / den, t0 < t1 */
  int dir;
} lseg;

static int cmp128(__int128 a, __int128 b) { return a < b ? -1 : a > b; }

static int key_cmp(const lseg *a, const lseg *b) {
  if (a->h != b->h) return a->h < b->h ? -1 : 1;
  int c;
  for (int k = 0; k < 3; k++)
    if ((c = cmp128(a->D[k], b->D[k]))) return c;
  for (int k = 0; k < 3; k++)
    if ((c = cmp128(a->M[k], b->M[k]))) return c;
  return cmp128(a->mw, b->mw);
}

static int seg_cmp(const void *pa, const void *pb) { return key_cmp(pa, pb); }

typedef struct ev {
  __int128 n, d;
  int delta;
} ev;

static int ev_cmp(const void *pa, const void *pb) {
  const ev *a = pa, *b = pb;
  return cmp128(a->n * b->d, b->n * a->d);
}

hoct_status hoct_surface_open_edges(const hoct_xpolygon *p, size_t n, const int64_t lo[3],
                                    const int64_t hi[3], size_t *open_edges, hoct_error *err) {
  *open_edges = 0;
  size_t ne = 0;
  for (size_t i = 0; i < n; i++) ne += (size_t)p[i].n;
  lseg *s = util_malloc((ne ? ne : 1) * sizeof *s);
  ev *evs = util_malloc((2 * ne + 2) * sizeof *evs);
  if (!s || !evs) {
    free(s);
    free(evs);
    return hoct_fail(err, HOCT_ERR_NOMEM, "open edges: out of memory");
  }
  size_t m = 0;
  for (size_t i = 0; i < n; i++)
    for (int k = 0; k < p[i].n; k++) {
      const hoct_xpoint *a = &p[i].v[k], *b = &p[i].v[(k + 1) % p[i].n];
      __int128 D[3], g = 0;
      for (int c = 0; c < 3; c++) D[c] = (__int128)b->x[c] * a->w - (__int128)a->x[c] * b->w;
      for (int c = 0; c < 3; c++) g = util_gcd128(g, D[c]);
      if (g == 0) continue;
      int sg = 1;
      for (int c = 0; c < 3; c++)
        if (D[c] != 0) {
          sg = D[c] > 0 ? 1 : -1;
          break;
        }
      lseg *e = &s[m++];
      for (int c = 0; c < 3; c++) e->D[c] = D[c] / g * sg;
      /* moment of a: (a.x / a.w) x D */
      __int128 Mx[3] = {(__int128)a->x[1] * e->D[2] - (__int128)a->x[2] * e->D[1],
                        (__int128)a->x[2] * e->D[0] - (__int128)a->x[0] * e->D[2],
                        (__int128)a->x[0] * e->D[1] - (__int128)a->x[1] * e->D[0]};
      __int128 gm = util_gcd128(util_gcd128(util_gcd128(Mx[0], Mx[1]), Mx[2]), a->w);
      for (int c = 0; c < 3; c++) e->M[c] = Mx[c] / gm;
      e->mw = a->w / gm;
      uint64_t h = 1469598103934665603ull;
      const __int128 *kk[7] = {&e->D[0], &e->D[1], &e->D[2], &e->M[0], &e->M[1], &e->M[2], &e->mw};
      for (int q = 0; q < 7; q++) {
        h ^= (uint64_t)*kk[q] ^ (uint64_t)(*kk[q] >> 64);
        h *= 1099511628211ull;
        h ^= h >> 29;
      }
      e->h = h;
      __int128 ta = 0, tb = 0;
      for (int c = 0; c < 3; c++) ta += (__int128)a->x[c] * e->D[c], tb += (__int128)b->x[c] * e->D[c];
      /* ta / a.w < tb / b.w along +D exactly when the edge runs along +D */
      e->dir = sg;
      if (sg > 0) e->t0n = ta, e->t0d = a->w, e->t1n = tb, e->t1d = b->w;
      else e->t0n = tb, e->t0d = b->w, e->t1n = ta, e->t1d = a->w;
    }
  if (m > 1) qsort(s, m, sizeof *s, seg_cmp);
  size_t open = 0;
  for (size_t g0 = 0; g0 < m;) {
    size_t g1 = g0 + 1;
    while (g1 < m && key_cmp(&s[g1], &s[g0]) == 0) g1++;
    size_t k = 0;
    for (size_t i = g0; i < g1; i++) {
      evs[k].n = s[i].t0n, evs[k].d = s[i].t0d, evs[k++].delta = s[i].dir;
      evs[k].n = s[i].t1n, evs[k].d = s[i].t1d, evs[k++].delta = -s[i].dir;
    }
    qsort(evs, k, sizeof *evs, ev_cmp);
    /* a line in a box face: D_a = 0 and the point's coordinate a on the bound. The moment
     * does not give the point directly; take the first edge's start point instead */
    int in_face = 0;
    {
      const lseg *e = &s[g0];
      /* point on the line at parameter t0: P = (D x M + t D) / |D|^2, coordinates rational */
      __int128 DD = e->D[0] * e->D[0] + e->D[1] * e->D[1] + e->D[2] * e->D[2];
      __int128 DxM[3] = {e->D[1] * e->M[2] - e->D[2] * e->M[1], e->D[2] * e->M[0] - e->D[0] * e->M[2],
                         e->D[0] * e->M[1] - e->D[1] * e->M[0]};
      for (int a = 0; a < 3 && !in_face; a++) {
        if (e->D[a] != 0) continue;
        /* coordinate a = DxM[a] / (mw * DD) */
        __int128 num = DxM[a], den = e->mw * DD;
        if (num == (__int128)lo[a] * den || num == (__int128)hi[a] * den) in_face = 1;
      }
    }
    int run = 0;
    for (size_t i = 0; i < k;) {
      size_t j = i;
      while (j < k && ev_cmp(&evs[j], &evs[i]) == 0) run += evs[j++].delta;
      if (j < k && run != 0 && !in_face) open++;
      i = j;
    }
    g0 = g1;
  }
  free(s);
  free(evs);
  *open_edges = open;
  return HOCT_OK;
}

/* ---- Hausdorff ------------------------------------------------------------------------ */

typedef surf_dtri tri;
typedef surf_dgrid grid;

static void xp_to_d(const hoct_xpoint *p, double out[3]) {
  for (int c = 0; c < 3; c++) out[c] = 0.5 * (double)p->x[c] / (double)p->w; /* index units */
}

static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* squared distance from p to triangle (a, b, c) (Ericson, Real-Time Collision Detection 5.1.5,
 * re-derived: the Voronoi regions of the vertices, edges and face) */
double surf_dtri_dist2(const double p[3], const tri *t) {
  double ab[3], ac[3], ap[3], q[3];
  for (int k = 0; k < 3; k++) ab[k] = t->b[k] - t->a[k], ac[k] = t->c[k] - t->a[k], ap[k] = p[k] - t->a[k];
  double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0 && d2 <= 0) { memcpy(q, t->a, sizeof q); goto out; }
  double bp[3];
  for (int k = 0; k < 3; k++) bp[k] = p[k] - t->b[k];
  double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  if (d3 >= 0 && d4 <= d3) { memcpy(q, t->b, sizeof q); goto out; }
  double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    double v = d1 / (d1 - d3);
    for (int k = 0; k < 3; k++) q[k] = t->a[k] + v * ab[k];
    goto out;
  }
  double cp[3];
  for (int k = 0; k < 3; k++) cp[k] = p[k] - t->c[k];
  double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
  if (d6 >= 0 && d5 <= d6) { memcpy(q, t->c, sizeof q); goto out; }
  double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    double w = d2 / (d2 - d6);
    for (int k = 0; k < 3; k++) q[k] = t->a[k] + w * ac[k];
    goto out;
  }
  double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    for (int k = 0; k < 3; k++) q[k] = t->b[k] + w * (t->c[k] - t->b[k]);
    goto out;
  }
  {
    double den = 1.0 / (va + vb + vc), v = vb * den, w = vc * den;
    for (int k = 0; k < 3; k++) q[k] = t->a[k] + ab[k] * v + ac[k] * w;
  }
out:;
  double d = 0;
  for (int k = 0; k < 3; k++) d += (p[k] - q[k]) * (p[k] - q[k]);
  return d;
}


static size_t fan(const hoct_xpolygon *p, size_t np, tri **out) {
  size_t nt = 0;
  for (size_t i = 0; i < np; i++) nt += (size_t)(p[i].n - 2);
  tri *t = util_malloc((nt ? nt : 1) * sizeof *t);
  if (!t) return (size_t)-1;
  size_t k = 0;
  for (size_t i = 0; i < np; i++)
    for (int j = 1; j + 1 < p[i].n; j++) {
      xp_to_d(&p[i].v[0], t[k].a);
      xp_to_d(&p[i].v[j], t[k].b);
      xp_to_d(&p[i].v[j + 1], t[k].c);
      k++;
    }
  *out = t;
  return nt;
}

static int64_t gi(const grid *g, double x, int a) {
  int64_t i = (int64_t)floor((x - g->lo[a]) / g->cell);
  return i < 0 ? 0 : i >= g->n[a] ? g->n[a] - 1 : i;
}

int surf_dgrid_build(grid *g, tri *t, size_t nt, double cell) {
  memset(g, 0, sizeof *g);
  g->t = t, g->nt = nt, g->cell = cell;
  double hi[3];
  for (int a = 0; a < 3; a++) g->lo[a] = INFINITY, hi[a] = -INFINITY;
  for (size_t i = 0; i < nt; i++)
    for (int a = 0; a < 3; a++) {
      double m0 = fmin(t[i].a[a], fmin(t[i].b[a], t[i].c[a])), m1 = fmax(t[i].a[a], fmax(t[i].b[a], t[i].c[a]));
      g->lo[a] = fmin(g->lo[a], m0), hi[a] = fmax(hi[a], m1);
    }
  for (int a = 0; a < 3; a++) g->n[a] = (int64_t)((hi[a] - g->lo[a]) / cell) + 1;
  size_t ncell = (size_t)(g->n[0] * g->n[1] * g->n[2]);
  g->start = util_calloc(ncell + 1, sizeof *g->start);
  if (!g->start) return 0;
  for (int pass = 0; pass < 2; pass++) {
    for (size_t i = 0; i < nt; i++) {
      int64_t b0[3], b1[3];
      for (int a = 0; a < 3; a++) {
        b0[a] = gi(g, fmin(t[i].a[a], fmin(t[i].b[a], t[i].c[a])), a);
        b1[a] = gi(g, fmax(t[i].a[a], fmax(t[i].b[a], t[i].c[a])), a);
      }
      for (int64_t z = b0[2]; z <= b1[2]; z++)
        for (int64_t y = b0[1]; y <= b1[1]; y++)
          for (int64_t x = b0[0]; x <= b1[0]; x++) {
            size_t c = (size_t)(x + g->n[0] * (y + g->n[1] * z));
            if (pass == 0) g->start[c + 1]++;
            else g->idx[g->start[c]++] = i;
          }
    }
    if (pass == 0) {
      for (size_t c = 0; c < ncell; c++) g->start[c + 1] += g->start[c];
      g->idx = util_malloc((g->start[ncell] ? g->start[ncell] : 1) * sizeof *g->idx);
      if (!g->idx) return 0;
    } else {
      for (size_t c = ncell; c > 0; c--) g->start[c] = g->start[c - 1];
      g->start[0] = 0;
    }
  }
  return 1;
}

void surf_dgrid_free(grid *g) {
  free(g->start);
  free(g->idx);
  g->start = g->idx = NULL;
}

double surf_dgrid_dist(const grid *g, const double p[3], double enough) {
  double e2 = enough * enough;
  int64_t c0[3];
  for (int a = 0; a < 3; a++) c0[a] = gi(g, p[a], a);
  double best = INFINITY;
  int64_t maxr = g->n[0] + g->n[1] + g->n[2];
  for (int64_t r = 0; r <= maxr; r++) {
    /* every triangle not yet seen is at least (r - 1) cells away (outside box ring r-1) */
    double lim = (double)(r - 1) * g->cell;
    if (r > 0 && lim > 0 && lim * lim > best) break;
    for (int64_t z = c0[2] - r; z <= c0[2] + r; z++) {
      if (z < 0 || z >= g->n[2]) continue;
      for (int64_t y = c0[1] - r; y <= c0[1] + r; y++) {
        if (y < 0 || y >= g->n[1]) continue;
        for (int64_t x = c0[0] - r; x <= c0[0] + r; x++) {
          if (x < 0 || x >= g->n[0]) continue;
          if (llabs(x - c0[0]) != r && llabs(y - c0[1]) != r && llabs(z - c0[2]) != r) continue;
          size_t c = (size_t)(x + g->n[0] * (y + g->n[1] * z));
          for (size_t q = g->start[c]; q < g->start[c + 1]; q++) {
            double d = surf_dtri_dist2(p, &g->t[g->idx[q]]);
            if (d <= e2) return sqrt(d); /* close enough: the caller keeps a maximum */
            if (d < best) best = d;
          }
        }
      }
    }
  }
  return sqrt(best);
}

static double one_way(const tri *ta, size_t na, const grid *g, double density) {
  double h = 0;
  for (size_t i = 0; i < na; i++) {
    const tri *t = &ta[i];
    double ab[3], ac[3], cr[3];
    for (int k = 0; k < 3; k++) ab[k] = t->b[k] - t->a[k], ac[k] = t->c[k] - t->a[k];
    cr[0] = ab[1] * ac[2] - ab[2] * ac[1], cr[1] = ab[2] * ac[0] - ab[0] * ac[2], cr[2] = ab[0] * ac[1] - ab[1] * ac[0];
    double area = 0.5 * sqrt(dot3(cr, cr));
    /* samples per edge, 1 .. 64, clamped in double so that no huge or NaN value is
     * converted to int */
    double mm = ceil(sqrt(area * density));
    int m = mm >= 64 ? 64 : mm >= 1 ? (int)mm : 1;
    for (int u = 0; u <= m; u++)
      for (int v = 0; u + v <= m; v++) {
        double p[3], fu = (double)u / m, fv = (double)v / m;
        for (int k = 0; k < 3; k++) p[k] = t->a[k] + fu * ab[k] + fv * ac[k];
        double d = surf_dgrid_dist(g, p, h);
        if (d > h) h = d;
      }
  }
  return h;
}

/* about 2 triangles per bucket on average, buckets at least 1 index unit */
double surf_dgrid_cell(const tri *t, size_t nt) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < nt; i++)
    for (int a = 0; a < 3; a++) {
      lo[a] = fmin(lo[a], fmin(t[i].a[a], fmin(t[i].b[a], t[i].c[a])));
      hi[a] = fmax(hi[a], fmax(t[i].a[a], fmax(t[i].b[a], t[i].c[a])));
    }
  double vol = 1;
  for (int a = 0; a < 3; a++) vol *= fmax(hi[a] - lo[a], 1.0);
  double c = cbrt(vol / (0.5 * (double)(nt ? nt : 1)));
  return c < 1.0 ? 1.0 : c > 8.0 ? 8.0 : c;
}

hoct_status hoct_surface_hausdorff(const hoct_xpolygon *a, size_t na, const hoct_xpolygon *b,
                                   size_t nb, double density, double *a_to_b, double *b_to_a,
                                   hoct_error *err) {
  *a_to_b = *b_to_a = 0;
  if (na == 0 && nb == 0) return HOCT_OK;
  if (na == 0 || nb == 0) {
    *a_to_b = *b_to_a = INFINITY;
    return HOCT_OK;
  }
  tri *ta = NULL, *tb = NULL;
  size_t nta = fan(a, na, &ta), ntb = fan(b, nb, &tb);
  grid ga, gb;
  memset(&ga, 0, sizeof ga);
  memset(&gb, 0, sizeof gb);
  hoct_status st = HOCT_OK;
  if (nta == (size_t)-1 || ntb == (size_t)-1 || !surf_dgrid_build(&ga, ta, nta, surf_dgrid_cell(ta, nta)) ||
      !surf_dgrid_build(&gb, tb, ntb, surf_dgrid_cell(tb, ntb))) {
    st = hoct_fail(err, HOCT_ERR_NOMEM, "Hausdorff distance: out of memory");
  } else {
    *a_to_b = one_way(ta, nta, &gb, density);
    *b_to_a = one_way(tb, ntb, &ga, density);
  }
  surf_dgrid_free(&ga);
  surf_dgrid_free(&gb);
  if (nta != (size_t)-1) free(ta);
  if (ntb != (size_t)-1) free(tb);
  return st;
}
