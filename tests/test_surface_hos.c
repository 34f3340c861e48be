/* test_surface_hos.c: the surface encoding on the Hybrid Octree, full resolution and merging.
 * At u = 0 the octree extraction equals the brute-force DiscMC facet for facet (phantoms
 * here; every shared scan at its README isovalues in test_surface_scan_*.c); merging is lossless (the merged surface clipped
 * to every crossed leaf cell equals that cell's facets exactly, and nothing lies elsewhere);
 * merged and unmerged surfaces are the same point set and closed; empty and NaN isovalues. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "test_surface_util.h"

static void check_empty(void) {
  hoct_error err;
  hoct_volume *v = NULL;
  const int64_t d[3] = {20, 18, 17};
  REQUIRE_OK(hoct_phantom_sphere(d, HOCT_UINT16, 6.5, &v, &err), err);
  hoct_tree *t = NULL;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  double mn, mx;
  hoct_volume_range(v, &mn, &mx);
  const double isos[3] = {mx + 1, mn - 1, mn}; /* iso = min: everything inside, no crossing */
  for (int m = 0; m < 2; m++)
    for (int i = 0; i < 3; i++) {
      hoct_hsurface *s = NULL;
      REQUIRE_OK(hoct_hsurface_build(t, isos[i], TSU_OPTS((hoct_surface_mode)m, 1), &s, &err), err);
      hoct_surface_stats st;
      hoct_hsurface_get_stats(s, &st);
      CHECK(st.total_before == 0 && st.total_after == 0 && st.explicit_polygons == 0);
      hoct_xpolygon *p;
      size_t n;
      REQUIRE_OK(hoct_hsurface_polygons(s, NULL, &p, &n, &err), err);
      CHECK(n == 0);
      free(p);
      hoct_hsurface_free(s);
    }
  {
    hoct_hsurface *a = NULL;
    REQUIRE_OK(hoct_hsurface_build(t, 1000, NULL, &a, &err), err);
    hoct_surface_stats st;
    hoct_hsurface_get_stats(a, &st);
    char small[16], big[4096];
    size_t need = hoct_surface_stats_table(&st, &st, small, sizeof small);
    CHECK(need > sizeof small && strlen(small) == sizeof small - 1);
    CHECK(hoct_surface_stats_table(&st, &st, big, sizeof big) == need && strlen(big) == need);
    CHECK(strstr(big, "| F |") && strstr(big, "node count") && strstr(big, "weighted by polygons"));
    CHECK(hoct_surface_stats_table(&st, NULL, NULL, 0) < need);
    hoct_hsurface_free(a);
  }
  hoct_hsurface *s = NULL;
  CHECK(hoct_hsurface_build(t, NAN, NULL, &s, &err) == HOCT_ERR_ARG && !s);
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
    REQUIRE_OK(hoct_phantom_sphere(d, HOCT_FLOAT32, 10.2, &v, &err), err);
    tsu_check_volume("sphere", v, 1000, 1);
    hoct_volume_free(v);
    REQUIRE_OK(hoct_phantom_sphere(d, HOCT_UINT16, 12.7, &v, &err), err);
    tsu_check_volume("sphere-u16", v, 1000, 1);
    hoct_volume_free(v);
  }
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {40, 40, 20};
    REQUIRE_OK(hoct_phantom_torus(d, HOCT_INT16, 11, 4.1, &v, &err), err);
    tsu_check_volume("torus", v, 1000, 1);
    hoct_volume_free(v);
  }
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {24, 23, 25};
    REQUIRE_OK(hoct_phantom_random(d, HOCT_UINT8, 7, 0, 255, 0, &v, &err), err);
    tsu_check_volume("noise", v, 128, 1);
    hoct_volume_free(v);
    const int64_t d2[3] = {33, 40, 29};
    REQUIRE_OK(hoct_phantom_random(d2, HOCT_INT16, 11, -500, 1500, 2, &v, &err), err);
    tsu_check_volume("smooth-noise", v, 500, 1);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_surface_hos");
}
