/* test_surface_util.h: checks shared by the surface-encoding tests (header-only). */
#ifndef TEST_SURFACE_UTIL_H
#define TEST_SURFACE_UTIL_H

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hoct/surface.h"
#include "testutil.h"

#if defined(__SANITIZE_ADDRESS__)
#define TSU_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TSU_SANITIZED 1
#endif
#endif
#ifndef TSU_SANITIZED
#define TSU_SANITIZED 0
#endif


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

/* all polygons of an encoding: its nodes' and its explicit patches */
static inline hoct_xpolygon *tsu_all_polys(const hoct_hsurface *s, size_t *n) {
  hoct_error err;
  hoct_xpolygon *p;
  REQUIRE_OK(hoct_hsurface_polygons(s, NULL, &p, n, &err), err);
  return p;
}

/* build options: the defaults with this mode and merge (the storage lives in the caller's
 * block) */
static inline const hoct_surface_opts *tsu_opts(hoct_surface_opts *o, hoct_surface_mode mode,
                                                int merge) {
  hoct_surface_opts_init(o);
  o->mode = mode;
  o->merge = merge;
  return o;
}
#define TSU_OPTS(mode, merge) tsu_opts(&(hoct_surface_opts){0}, (mode), (merge))

static inline size_t tsu_open_edges(const hoct_hsurface *s, const int64_t dims[3]) {
  hoct_error err;
  size_t n, open = 0;
  hoct_xpolygon *p = tsu_all_polys(s, &n);
  const int64_t lo[3] = {0, 0, 0}, hi[3] = {2 * (dims[0] - 1), 2 * (dims[1] - 1), 2 * (dims[2] - 1)};
  REQUIRE_OK(hoct_surface_open_edges(p, n, lo, hi, &open, &err), err);
  free(p);
  return open;
}

static inline void tsu_check_volume(const char *name, const hoct_volume *vol, double iso, int global) {
  hoct_error err;
  hoct_tree *t = NULL;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  REQUIRE_OK(hoct_tree_build(vol, &o, &t, &err), err);
  hoct_facets fl = {0};
  REQUIRE_OK(hoct_discmc_extract(vol, iso, &fl, &err), err);
  hoct_hsurface *raw = NULL, *mer = NULL;
  REQUIRE_OK(hoct_hsurface_build(t, iso, TSU_OPTS(HOCT_SURFACE_FULL, 0), &raw, &err), err);
  long bad = tsu_check_full(raw, &fl, vol, iso, global);
  CHECKF(bad == 0, "%s iso %g: octree extraction differs from brute force in %ld places", name, iso, bad);
  int64_t counts[HOCT_CONFIG_COUNT];
  REQUIRE_OK(hoct_discmc_count_configs(vol, iso, counts, &err), err);
  hoct_surface_stats st;
  hoct_hsurface_get_stats(raw, &st);
  for (int c = 1; c < HOCT_CONFIG_COUNT; c++)
    CHECKF(st.nodes_before[c] == counts[c], "%s: %s %lld vs %lld", name, hoct_config_name(c),
           (long long)st.nodes_before[c], (long long)counts[c]);
  REQUIRE_OK(hoct_hsurface_build(t, iso, NULL, &mer, &err), err);
  bad = tsu_check_lossless(mer, &fl, global ? NULL : vol, iso);
  CHECKF(bad == 0, "%s iso %g: merge is not lossless in %ld places", name, iso, bad);
  hoct_surface_stats sm;
  hoct_hsurface_get_stats(mer, &sm);
  CHECK(sm.total_before == st.total_before);
  CHECK(sm.total_after <= sm.total_before);
  CHECK(sm.polygons_after <= sm.polygons_before);
  /* the unmerged full-resolution surface is closed by the table's construction
   * (test_surface_extract); check it on the phantoms, the merged one everywhere */
  size_t open_raw = global ? tsu_open_edges(raw, vol->dims) : 0;
  size_t open_mer = tsu_open_edges(mer, vol->dims);
  CHECKF(open_raw == 0 && open_mer == 0, "%s: open edges %zu unmerged, %zu merged", name,
         open_raw, open_mer);
  if (global) { /* the same point set, compared globally */
    size_t na, nb;
    hoct_xpolygon *a = tsu_all_polys(raw, &na), *b = tsu_all_polys(mer, &nb);
    int same = 0;
    REQUIRE_OK(hoct_xpolygons_same(a, na, b, nb, &same, &err), err);
    CHECKF(same, "%s: merged and unmerged surfaces differ", name);
    free(a);
    free(b);
  }
  printf("%-14s iso %7g: %8lld cells -> %8lld nodes (%.1f %% nodes, %.1f %% polygons), "
         "extract %.3f s, merge %.3f s, F %lld -> %lld\n",
         name, iso, (long long)sm.total_before, (long long)sm.total_after, 100 * sm.rate_nodes,
         100 * sm.rate_polygons, sm.seconds_extract, sm.seconds_merge,
         (long long)sm.nodes_before[HOCT_CONFIG_F], (long long)sm.nodes_after[HOCT_CONFIG_F]);
  hoct_hsurface_free(raw);
  hoct_hsurface_free(mer);
  hoct_facets_free(&fl);
  hoct_tree_free(t);
}

/* lossless against its own cells: the merged adaptive surface, clipped to each unmerged cell's
 * box, equals that cell's rebuild */
static inline long tsu_adaptive_lossless(const hoct_hsurface *raw, const hoct_hsurface *mer) {
  hoct_error err;
  int L = hoct_hsurface_depth(raw);
  long bad = 0;
  for (int l = 0; l <= L; l++)
    for (size_t i = 0; i < hoct_hsurface_count(raw, l); i++) {
      int64_t c[3], lo[3], hi[3];
      hoct_hsurface_node(raw, l, i, c, NULL);
      hoct_hsurface_node_box(raw, l, c, lo, hi);
      int owners = 0, ol = -1;
      int64_t oi = -1;
      for (int m = l; m >= 0; m--) {
        int64_t nc[3] = {c[0] >> (l - m), c[1] >> (l - m), c[2] >> (l - m)};
        int64_t idx = hoct_hsurface_find_node(mer, m, nc);
        if (idx >= 0) owners++, ol = m, oi = idx;
      }
      if (owners != 1) {
        bad++;
        continue;
      }
      if (ol == l) { /* not merged: the same node */
        hoct_surface_node x, y;
        hoct_hsurface_node(raw, l, i, NULL, &x);
        hoct_hsurface_node(mer, ol, (size_t)oi, NULL, &y);
        if (!tsu_node_eq(&x, &y)) bad++;
        continue;
      }
      hoct_xpolygon a[4], b[4], piece[4];
      int na, nb, k = 0;
      REQUIRE_OK(hoct_hsurface_node_polygons(raw, l, i, a, &na, &err), err);
      REQUIRE_OK(hoct_hsurface_node_polygons(mer, ol, (size_t)oi, b, &nb, &err), err);
      for (int q = 0; q < nb; q++) {
        int r = hoct_xpolygon_clip_aabb(&b[q], lo, hi, &piece[k]);
        if (r < 0) bad++;
        if (r > 0) k++;
      }
      int same = 0;
      REQUIRE_OK(hoct_xpolygons_same(a, (size_t)na, piece, (size_t)k, &same, &err), err);
      if (!same) bad++;
    }
  return bad;
}

static inline size_t tsu_patches(const hoct_hsurface *s) {
  size_t n;
  hoct_hsurface_explicit(s, &n);
  return n;
}

static inline void tsu_check_adaptive(const char *name, const hoct_volume *vol, double iso, double u, int hausdorff) {
  hoct_error err;
  hoct_tree *t = NULL;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = u;
  o.q = 0;
  REQUIRE_OK(hoct_tree_build(vol, &o, &t, &err), err);
  hoct_hsurface *raw = NULL, *mer = NULL, *full = NULL;
  REQUIRE_OK(hoct_hsurface_build(t, iso, TSU_OPTS(HOCT_SURFACE_ADAPTIVE, 0), &raw, &err), err);
  REQUIRE_OK(hoct_hsurface_build(t, iso, TSU_OPTS(HOCT_SURFACE_ADAPTIVE, 1), &mer, &err), err);
  /* phantoms (hausdorff set): both surfaces; scans: the merged one (its union is the
   * unmerged one's, checked lossless below) */
  size_t o_raw = hausdorff ? tsu_open_edges(raw, vol->dims) : 0;
  size_t o_mer = tsu_open_edges(mer, vol->dims);
  CHECKF(o_raw == 0 && o_mer == 0, "%s iso %g u %g: adaptive surface has %zu / %zu open edges",
         name, iso, u, o_raw, o_mer);
  if (hausdorff && tsu_patches(raw) > 0) { /* without its patches the surface is open: they matter */
    hoct_xpolygon *p;
    size_t n, open = 0;
    REQUIRE_OK(hoct_hsurface_polygons(raw, NULL, &p, &n, &err), err);
    n -= tsu_patches(raw); /* the nodes' polygons alone: the patches come last */
    const int64_t lo[3] = {0, 0, 0};
    const int64_t hi[3] = {2 * (vol->dims[0] - 1), 2 * (vol->dims[1] - 1), 2 * (vol->dims[2] - 1)};
    REQUIRE_OK(hoct_surface_open_edges(p, n, lo, hi, &open, &err), err);
    CHECKF(open > 0, "%s u %g: closed even without its crack patches", name, u);
    free(p);
  }
  long bad = tsu_adaptive_lossless(raw, mer);
  CHECKF(bad == 0, "%s u %g: adaptive merge not lossless in %ld cells", name, u, bad);
  hoct_surface_stats st;
  hoct_hsurface_get_stats(mer, &st);
  double hab = 0, hba = 0;
  if (hausdorff) {
    REQUIRE_OK(hoct_hsurface_build(t, iso, TSU_OPTS(HOCT_SURFACE_FULL, 0), &full, &err), err);
    size_t na, nb;
    hoct_xpolygon *a = tsu_all_polys(mer, &na), *b = tsu_all_polys(full, &nb);
    REQUIRE_OK(hoct_surface_hausdorff(a, na, b, nb, 1.0, &hab, &hba, &err), err);
    CHECKF(isfinite(hab) && isfinite(hba), "%s: Hausdorff %g %g", name, hab, hba);
    if (u == 0 && st.total_before > 0) CHECKF(hab < 64 && hba < 64, "%s: Hausdorff %g %g", name, hab, hba);
    free(a);
    free(b);
    hoct_hsurface_free(full);
  }
  printf("%-12s iso %6g u %3g: %7lld cells -> %7lld nodes (%.1f %% nodes, %.1f %% polygons), "
         "%lld crack patches on %lld faces, Hausdorff %.2f / %.2f, %.3f s + %.3f s\n",
         name, iso, u, (long long)st.total_before, (long long)st.total_after, 100 * st.rate_nodes,
         100 * st.rate_polygons, (long long)st.explicit_polygons, (long long)st.stitched_faces,
         hab, hba, st.seconds_extract, st.seconds_merge);
  hoct_hsurface_free(raw);
  hoct_hsurface_free(mer);
  hoct_tree_free(t);
}

/* Every check on one shared scan: at u = 0 the octree extraction equals brute force and the
 * merge is lossless at both README isovalues (one under the sanitizers); the adaptive
 * extraction is closed for u in {0, 4, 16} at the first (u = 16 only under the sanitizers). */
static inline int tsu_scan_main(const char *name, double iso0, double iso1) {
  hoct_error err;
  char rel[64];
  const char *scan = strrchr(name, '_') ? strrchr(name, '_') + 1 : name;
  snprintf(rel, sizeof rel, "%s/%s.nhdr", scan, scan);
  const char *path = hoct_test_data(rel);
  if (!path) {
    int rc = hoct_test_done(name);
    return rc ? rc : 77;
  }
  hoct_volume *v = NULL;
  REQUIRE_OK(hoct_volume_read(path, NULL, &v, &err), err);
  tsu_check_volume(name, v, iso0, 0);
  if (!TSU_SANITIZED) tsu_check_volume(name, v, iso1, 0);
  static const double us[3] = {0, 4, 16};
  for (int k = TSU_SANITIZED ? 2 : 0; k < 3; k++) tsu_check_adaptive(name, v, iso0, us[k], 0);
  hoct_volume_free(v);
  return hoct_test_done(name);
}

#endif
