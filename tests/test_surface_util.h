/* test_surface_util.h: checks shared by the surface-encoding tests (header-only). */
#ifndef TEST_SURFACE_UTIL_H
#define TEST_SURFACE_UTIL_H

#include <stdlib.h>
#include <string.h>

#include "hoct/surface.h"
#include "testutil.h"

static inline int tsu_node_eq(const hoct_surface_node *a, const hoct_surface_node *b) {
  if (a->config != b->config || a->unions != b->unions) return 0;
  for (int i = 0; i < hoct_config_planes(a->config); i++)
    if (hoct_plane_cmp(&a->planes[i], &b->planes[i]) != 0) return 0;
  return 1;
}

static inline int tsu_poly_eq(const hoct_xpolygon *a, const hoct_xpolygon *b) {
  if (a->n != b->n || hoct_plane_cmp(&a->plane, &b->plane) != 0) return 0;
  for (int i = 0; i < a->n; i++)
    if (!hoct_xpoint_eq(&a->v[i], &b->v[i])) return 0;
  return 1;
}

static inline hoct_xpolygon tsu_facet_poly(const hoct_facet *f) {
  hoct_xpolygon p;
  memset(&p, 0, sizeof p);
  p.plane = f->plane;
  p.n = 3;
  for (int v = 0; v < 3; v++) p.v[v] = hoct_xpoint_int(f->v[v][0], f->v[v][1], f->v[v][2]);
  return p;
}

/* the leaf cell of a brute-force facet */
static inline void tsu_facet_cell(const hoct_facet *f, int64_t c[3]) {
  for (int a = 0; a < 3; a++) {
    int64_t m = f->v[0][a];
    for (int v = 1; v < 3; v++)
      if (f->v[v][a] < m) m = f->v[v][a];
    c[a] = m >> 1;
  }
}

/* A run of brute-force facets of one cell: [*i0, *i1). Facets come in cell order. */
static inline int tsu_next_cell(const hoct_facets *fl, size_t *i0, size_t *i1, int64_t c[3]) {
  if (*i1 >= fl->count) return 0;
  *i0 = *i1;
  tsu_facet_cell(&fl->f[*i0], c);
  size_t j = *i0 + 1;
  while (j < fl->count) {
    int64_t d[3];
    tsu_facet_cell(&fl->f[j], d);
    if (d[0] != c[0] || d[1] != c[1] || d[2] != c[2]) break;
    j++;
  }
  *i1 = j;
  return 1;
}

/* twice the area of a polygon projected along its plane's dominant axis, times 144 (common
 * denominator 12 for w in 1..4) */
static inline __int128 tsu_area(const hoct_xpolygon *p) {
  int u[3];
  hoct_dir_vector(p->plane.dir, u);
  int k = u[0] ? 0 : u[1] ? 1 : 2;
  int a = (k + 1) % 3, b = (k + 2) % 3;
  __int128 s = 0;
  for (int i = 0; i < p->n; i++) {
    const hoct_xpoint *P = &p->v[i], *Q = &p->v[(i + 1) % p->n];
    __int128 pa = (__int128)P->x[a] * (12 / P->w), pb = (__int128)P->x[b] * (12 / P->w);
    __int128 qa = (__int128)Q->x[a] * (12 / Q->w), qb = (__int128)Q->x[b] * (12 / Q->w);
    s += pa * qb - pb * qa;
  }
  return s < 0 ? -s : s;
}

/* Lossless check: every crossed leaf cell (from the brute-force facets of the decoded volume)
 * lies in exactly one terminal surface node, that node's surface clipped to the cell equals
 * the cell's facets, and the pieces over crossed cells make up each node's whole surface (by
 * exact area). With vol (the decoded volume) given, cells owned by an unmerged leaf node are
 * checked by identity with the cell's table node. Returns the number of failures. */
static inline long tsu_check_lossless(const hoct_hsurface *s, const hoct_facets *fl,
                                      const hoct_volume *vol, double iso) {
  hoct_error err;
  int L = hoct_hsurface_depth(s);
  long bad = 0;
  size_t nn = 0;
  for (int l = 0; l <= L; l++) nn += hoct_hsurface_count(s, l);
  /* per node: area of its polygons minus the pieces found */
  __int128 *left = calloc(nn ? nn : 1, sizeof *left);
  size_t *base = calloc((size_t)L + 2, sizeof *base);
  if (!left || !base) exit(1);
  for (int l = 0; l <= L; l++) base[l + 1] = base[l] + hoct_hsurface_count(s, l);
  for (int l = 0; l <= L; l++)
    for (size_t i = 0; i < hoct_hsurface_count(s, l); i++) {
      hoct_xpolygon p[4];
      int n;
      REQUIRE_OK(hoct_hsurface_node_polygons(s, l, i, p, &n, &err), err);
      for (int q = 0; q < n; q++) left[base[l] + i] += tsu_area(&p[q]);
    }
  size_t i0 = 0, i1 = 0;
  int64_t c[3];
  hoct_xpolygon cellp[HOCT_DISCMC_MAX_FACETS];
  while (tsu_next_cell(fl, &i0, &i1, c)) {
    int owners = 0, ol = -1;
    int64_t oi = -1;
    for (int l = L; l >= 0; l--) {
      int64_t nc[3] = {c[0] >> (L - l), c[1] >> (L - l), c[2] >> (L - l)};
      int64_t idx = hoct_hsurface_find_node(s, l, nc);
      if (idx >= 0) owners++, ol = l, oi = idx;
    }
    if (owners != 1) {
      if (bad < 5)
        fprintf(stderr, "cell %lld %lld %lld: %d owners\n", (long long)c[0], (long long)c[1],
                (long long)c[2], owners);
      bad++;
      continue;
    }
    hoct_xpolygon p[4], piece[4];
    int n, k = 0;
    if (ol == L && vol) {
      /* an unmerged leaf: its node must be the cell's own (whose rebuild equals the table's
       * facets for every case, test_surface_rebuild); its area is then all in this cell */
      double v[8];
      for (int q = 0; q < 8; q++)
        v[q] = hoct_volume_get(vol, c[0] + (q & 1), c[1] + ((q >> 1) & 1), c[2] + ((q >> 2) & 1));
      hoct_surface_node ref = hoct_discmc_cell_node(hoct_discmc_case_index(v, iso), c), got;
      hoct_hsurface_node(s, L, (size_t)oi, NULL, &got);
      if (!tsu_node_eq(&ref, &got)) bad++;
      left[base[L] + (size_t)oi] = 0;
      continue;
    }
    REQUIRE_OK(hoct_hsurface_node_polygons(s, ol, (size_t)oi, p, &n, &err), err);
    const int64_t lo[3] = {2 * c[0], 2 * c[1], 2 * c[2]};
    for (int q = 0; q < n; q++) {
      int r = hoct_xpolygon_clip_box(&p[q], lo, 1, &piece[k]);
      if (r < 0) bad++;
      if (r > 0) left[base[ol] + (size_t)oi] -= tsu_area(&piece[k]), k++;
    }
    size_t nf = i1 - i0;
    for (size_t t = 0; t < nf; t++) cellp[t] = tsu_facet_poly(&fl->f[i0 + t]);
    int same = 0;
    REQUIRE_OK(hoct_xpolygons_same(piece, (size_t)k, cellp, nf, &same, &err), err);
    if (!same) {
      if (bad < 5)
        fprintf(stderr, "cell %lld %lld %lld: node at level %d differs from its facets\n",
                (long long)c[0], (long long)c[1], (long long)c[2], ol);
      bad++;
    }
  }
  for (size_t i = 0; i < nn; i++)
    if (left[i] != 0) {
      if (bad < 5) fprintf(stderr, "node %zu: surface outside its crossed cells\n", i);
      bad++;
    }
  free(left);
  free(base);
  return bad;
}

/* Facet for facet: the unmerged full-resolution encoding has one node per crossed cell of
 * the facet list (and no other), equal to hoct_discmc_cell_node of the cell and rebuilding
 * to the cell's facets. */
static inline long tsu_check_full(const hoct_hsurface *s, const hoct_facets *fl,
                                  const hoct_volume *vol, double iso, int rebuild) {
  hoct_error err;
  int L = hoct_hsurface_depth(s);
  long bad = 0;
  size_t i0 = 0, i1 = 0, k = 0, n = hoct_hsurface_count(s, L);
  for (int l = 0; l < L; l++) bad += hoct_hsurface_count(s, l) != 0;
  int64_t c[3];
  hoct_xpolygon cellp[HOCT_DISCMC_MAX_FACETS];
  while (tsu_next_cell(fl, &i0, &i1, c)) {
    int64_t at = hoct_hsurface_find_node(s, L, c);
    if (at < 0) {
      if (bad < 5) fprintf(stderr, "no node for cell %lld %lld %lld\n", (long long)c[0],
                           (long long)c[1], (long long)c[2]);
      bad++;
      continue;
    }
    hoct_surface_node node;
    hoct_hsurface_node(s, L, (size_t)at, NULL, &node);
    double v[8];
    for (int q = 0; q < 8; q++)
      v[q] = hoct_volume_get(vol, c[0] + (q & 1), c[1] + ((q >> 1) & 1), c[2] + ((q >> 2) & 1));
    hoct_surface_node ref = hoct_discmc_cell_node(hoct_discmc_case_index(v, iso), c);
    if (!tsu_node_eq(&ref, &node)) bad++;
    if (!rebuild) {
      k++;
      continue;
    }
    hoct_xpolygon p[4];
    int np;
    REQUIRE_OK(hoct_hsurface_node_polygons(s, L, (size_t)at, p, &np, &err), err);
    size_t nf = i1 - i0;
    for (size_t t = 0; t < nf; t++) cellp[t] = tsu_facet_poly(&fl->f[i0 + t]);
    int same = 0;
    REQUIRE_OK(hoct_xpolygons_same(p, (size_t)np, cellp, nf, &same, &err), err);
    if (!same) bad++;
    k++;
  }
  if (k != n) bad++;
  return bad;
}

/* all polygons of an encoding plus its explicit patches */
static inline hoct_xpolygon *tsu_all_polys(const hoct_hsurface *s, size_t *n) {
  hoct_error err;
  hoct_xpolygon *p;
  size_t np, ne;
  REQUIRE_OK(hoct_hsurface_polygons(s, &p, &np, &err), err);
  const hoct_xpolygon *e = hoct_hsurface_explicit(s, &ne);
  p = realloc(p, (np + ne + 1) * sizeof *p);
  if (!p) exit(1);
  if (ne) memcpy(p + np, e, ne * sizeof *p);
  *n = np + ne;
  return p;
}

static inline size_t tsu_open_edges(const hoct_hsurface *s, const int64_t dims[3]) {
  hoct_error err;
  size_t n, open = 0;
  hoct_xpolygon *p = tsu_all_polys(s, &n);
  const int64_t lo[3] = {0, 0, 0}, hi[3] = {2 * (dims[0] - 1), 2 * (dims[1] - 1), 2 * (dims[2] - 1)};
  REQUIRE_OK(hoct_surface_open_edges(p, n, lo, hi, &open, &err), err);
  free(p);
  return open;
}

#endif
