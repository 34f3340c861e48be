/* test_surface_hos.c: the surface encoding on the Hybrid Octree, full resolution and merging.
 * At u = 0 the octree extraction equals the brute-force DiscMC facet for facet (phantoms and
 * every shared scan at its README isovalues); merging is lossless (the merged surface clipped
 * to every crossed leaf cell equals that cell's facets exactly, and nothing lies elsewhere);
 * merged and unmerged surfaces are the same point set and closed; empty and NaN isovalues. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "test_surface_util.h"

#if defined(__SANITIZE_ADDRESS__)
#define SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SANITIZED 1
#endif
#endif
#ifndef SANITIZED
#define SANITIZED 0
#endif

static void check_volume(const char *name, const hoct_volume *vol, double iso, int global) {
  hoct_error err;
  hoct_tree *t = NULL;
  hoct_build_opts o = hoct_build_defaults(0);
  REQUIRE_OK(hoct_tree_build(vol, &o, &t, &err), err);
  hoct_facets fl = {0};
  REQUIRE_OK(hoct_discmc_extract(vol, iso, &fl, &err), err);
  hoct_hsurface *raw = NULL, *mer = NULL;
  REQUIRE_OK(hoct_hsurface_build(t, iso, HOCT_SURFACE_FULL, 0, &raw, &err), err);
  long bad = tsu_check_full(raw, &fl, vol, iso, global);
  CHECKF(bad == 0, "%s iso %g: octree extraction differs from brute force in %ld places", name, iso, bad);
  int64_t counts[HOCT_CONFIG_COUNT];
  REQUIRE_OK(hoct_discmc_count_configs(vol, iso, counts, &err), err);
  hoct_surface_stats st;
  hoct_hsurface_get_stats(raw, &st);
  for (int c = 1; c < HOCT_CONFIG_COUNT; c++)
    CHECKF(st.nodes_before[c] == counts[c], "%s: %s %lld vs %lld", name, hoct_config_name(c),
           (long long)st.nodes_before[c], (long long)counts[c]);
  REQUIRE_OK(hoct_hsurface_build(t, iso, HOCT_SURFACE_FULL, 1, &mer, &err), err);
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

static void check_empty(void) {
  hoct_error err;
  hoct_volume *v = NULL;
  const int64_t d[3] = {20, 18, 17};
  REQUIRE_OK(hoct_phantom_sphere(&v, d, HOCT_UINT16, 6.5, &err), err);
  hoct_tree *t = NULL;
  hoct_build_opts o = hoct_build_defaults(0);
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  double mn, mx;
  hoct_volume_range(v, &mn, &mx);
  const double isos[3] = {mx + 1, mn - 1, mn}; /* iso = min: everything inside, no crossing */
  for (int m = 0; m < 2; m++)
    for (int i = 0; i < 3; i++) {
      hoct_hsurface *s = NULL;
      REQUIRE_OK(hoct_hsurface_build(t, isos[i], (hoct_surface_mode)m, 1, &s, &err), err);
      hoct_surface_stats st;
      hoct_hsurface_get_stats(s, &st);
      CHECK(st.total_before == 0 && st.total_after == 0 && st.explicit_polygons == 0);
      hoct_xpolygon *p;
      size_t n;
      REQUIRE_OK(hoct_hsurface_polygons(s, &p, &n, &err), err);
      CHECK(n == 0);
      free(p);
      hoct_hsurface_free(s);
    }
  hoct_hsurface *s = NULL;
  CHECK(hoct_hsurface_build(t, NAN, HOCT_SURFACE_FULL, 1, &s, &err) == HOCT_ERR_ARG && !s);
  CHECK(strstr(err.msg, "NaN") != NULL);
  hoct_tree_free(t);
  hoct_volume_free(v);
}

int main(void) {
  hoct_error err;
  check_empty();
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {32, 31, 30};
    REQUIRE_OK(hoct_phantom_sphere(&v, d, HOCT_FLOAT32, 10.2, &err), err);
    check_volume("sphere", v, 1000, 1);
    hoct_volume_free(v);
    REQUIRE_OK(hoct_phantom_sphere(&v, d, HOCT_UINT16, 12.7, &err), err);
    check_volume("sphere-u16", v, 1000, 1);
    hoct_volume_free(v);
  }
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {40, 40, 20};
    REQUIRE_OK(hoct_phantom_torus(&v, d, HOCT_INT16, 11, 4.1, &err), err);
    check_volume("torus", v, 1000, 1);
    hoct_volume_free(v);
  }
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {24, 23, 25};
    REQUIRE_OK(hoct_phantom_random(&v, d, HOCT_UINT8, 7, 0, 255, 0, &err), err);
    check_volume("noise", v, 128, 1);
    hoct_volume_free(v);
    const int64_t d2[3] = {33, 40, 29};
    REQUIRE_OK(hoct_phantom_random(&v, d2, HOCT_INT16, 11, -500, 1500, 2, &err), err);
    check_volume("smooth-noise", v, 500, 1);
    hoct_volume_free(v);
  }
  static const struct { const char *name; double iso[2]; } scans[] = {
      {"cthead", {600, 1500}}, {"tooth", {600, 1000}}, {"engine", {70, 190}}, {"stent", {156, 656}}};
  for (int i = 0; i < 4; i++) {
    char rel[64];
    snprintf(rel, sizeof rel, "%s/%s.nhdr", scans[i].name, scans[i].name);
    const char *path = hoct_test_data(rel);
    if (!path) continue;
    hoct_volume *v = NULL;
    REQUIRE_OK(hoct_volume_read(path, NULL, &v, &err), err);
    for (int k = 0; k < (SANITIZED ? 1 : 2); k++) check_volume(scans[i].name, v, scans[i].iso[k], 0);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_surface_hos");
}
