/* test_surface_adaptive.c: the adaptive extraction (one cell per crossed terminal volume node,
 * from the compressed volume) with its crack patches is closed for u in {0, 4, 16} (trees
 * built with all of u given to the octree, q = 0), merged or not, on phantoms and on the
 * shared scans; merging it is lossless against its own cells; the Hausdorff distance to the
 * full-resolution surface is finite and bounded. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "test_surface_util.h"

#if defined(__SANITIZE_ADDRESS__)
#define SANITIZED 1
#else
#define SANITIZED 0
#endif

/* lossless against its own cells: the merged adaptive surface, clipped to each unmerged cell's
 * box, equals that cell's rebuild */
static long check_adaptive_lossless(const hoct_hsurface *raw, const hoct_hsurface *mer) {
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

static size_t st_patches(const hoct_hsurface *s) {
  size_t n;
  hoct_hsurface_explicit(s, &n);
  return n;
}

static void check(const char *name, const hoct_volume *vol, double iso, double u, int hausdorff) {
  hoct_error err;
  hoct_tree *t = NULL;
  hoct_build_opts o = hoct_build_defaults(u);
  o.q = 0;
  REQUIRE_OK(hoct_tree_build(vol, &o, &t, &err), err);
  hoct_hsurface *raw = NULL, *mer = NULL, *full = NULL;
  REQUIRE_OK(hoct_hsurface_build(t, iso, HOCT_SURFACE_ADAPTIVE, 0, &raw, &err), err);
  REQUIRE_OK(hoct_hsurface_build(t, iso, HOCT_SURFACE_ADAPTIVE, 1, &mer, &err), err);
  size_t o_raw = tsu_open_edges(raw, vol->dims), o_mer = tsu_open_edges(mer, vol->dims);
  CHECKF(o_raw == 0 && o_mer == 0, "%s iso %g u %g: adaptive surface has %zu / %zu open edges",
         name, iso, u, o_raw, o_mer);
  if (st_patches(raw) > 0) { /* without its patches the surface is open: they matter */
    hoct_xpolygon *p;
    size_t n, open = 0;
    REQUIRE_OK(hoct_hsurface_polygons(raw, &p, &n, &err), err);
    const int64_t lo[3] = {0, 0, 0};
    const int64_t hi[3] = {2 * (vol->dims[0] - 1), 2 * (vol->dims[1] - 1), 2 * (vol->dims[2] - 1)};
    REQUIRE_OK(hoct_surface_open_edges(p, n, lo, hi, &open, &err), err);
    CHECKF(open > 0, "%s u %g: closed even without its crack patches", name, u);
    free(p);
  }
  long bad = check_adaptive_lossless(raw, mer);
  CHECKF(bad == 0, "%s u %g: adaptive merge not lossless in %ld cells", name, u, bad);
  hoct_surface_stats st;
  hoct_hsurface_get_stats(mer, &st);
  double hab = 0, hba = 0;
  if (hausdorff) {
    REQUIRE_OK(hoct_hsurface_build(t, iso, HOCT_SURFACE_FULL, 0, &full, &err), err);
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

int main(void) {
  hoct_error err;
  static const double us[3] = {0, 4, 16};
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {33, 31, 30};
    REQUIRE_OK(hoct_phantom_sphere(&v, d, HOCT_INT16, 10.2, &err), err);
    for (int i = 0; i < 3; i++) check("sphere", v, 1000, us[i], 1);
    hoct_volume_free(v);
    const int64_t d2[3] = {41, 40, 21};
    REQUIRE_OK(hoct_phantom_torus(&v, d2, HOCT_UINT16, 11, 4.1, &err), err);
    for (int i = 0; i < 3; i++) check("torus", v, 1000, us[i], 1);
    hoct_volume_free(v);
    const int64_t d3[3] = {30, 33, 28};
    REQUIRE_OK(hoct_phantom_random(&v, d3, HOCT_INT16, 5, 0, 1000, 2, &err), err);
    for (int i = 0; i < 3; i++) check("smooth-noise", v, 500, 4 * us[i], 0);
    hoct_volume_free(v);
    REQUIRE_OK(hoct_phantom_random(&v, d3, HOCT_UINT8, 9, 0, 255, 0, &err), err);
    for (int i = 0; i < 3; i++) check("noise", v, 128, 4 * us[i], 0);
    hoct_volume_free(v);
  }
  static const struct { const char *name; double iso; } scans[] = {
      {"tooth", 600}, {"engine", 70}, {"cthead", 600}, {"stent", 156}};
  for (int i = 0; i < 4; i++) {
    char rel[64];
    snprintf(rel, sizeof rel, "%s/%s.nhdr", scans[i].name, scans[i].name);
    const char *path = hoct_test_data(rel);
    if (!path) continue;
    hoct_volume *v = NULL;
    REQUIRE_OK(hoct_volume_read(path, NULL, &v, &err), err);
    for (int k = 0; k < 3; k++)
      if (!SANITIZED || k == 2) check(scans[i].name, v, scans[i].iso, us[k], 0);
    hoct_volume_free(v);
    if (SANITIZED || getenv("HOCT_QUICK")) break;
  }
  return hoct_test_done("test_surface_adaptive");
}
