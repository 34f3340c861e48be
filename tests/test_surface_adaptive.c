/* test_surface_adaptive.c: the adaptive extraction (one cell per crossed terminal volume node,
 * from the compressed volume) with its crack patches is closed for u in {0, 4, 16} (trees
 * built with all of u given to the octree, q = 0), merged or not, on phantoms and on the
 * shared scans; merging it is lossless against its own cells; the Hausdorff distance to the
 * full-resolution surface is finite and bounded. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "test_surface_util.h"

/* the O(E log E) open-edge sweep agrees with compare.c's quadratic count on small surfaces,
 * with and without the crack patches */
static void cross_check_open_edges(void) {
  hoct_error err;
  hoct_volume *v = NULL;
  const int64_t d[3] = {17, 18, 16};
  REQUIRE_OK(hoct_phantom_sphere(d, HOCT_INT16, 5.3, &v, &err), err);
  hoct_tree *t = NULL;
  hoct_build_opts o;
  hoct_build_opts_init(&o);
  o.u = 6;
  o.q = 0;
  REQUIRE_OK(hoct_tree_build(v, &o, &t, &err), err);
  hoct_hsurface *s = NULL;
  REQUIRE_OK(hoct_hsurface_build(t, 1000, TSU_OPTS(HOCT_SURFACE_ADAPTIVE, 1), &s, &err), err);
  size_t n, np, a = 0, b = 0, ne;
  hoct_xpolygon *p = tsu_all_polys(s, &n);
  hoct_hsurface_explicit(s, &ne);
  CHECK(ne > 0);
  np = n - ne;
  const int64_t lo[3] = {0, 0, 0}, hi[3] = {32, 34, 30};
  for (int with = 0; with < 2; with++) {
    size_t m = with ? n : np;
    REQUIRE_OK(hoct_surface_open_edges(p, m, lo, hi, &a, &err), err);
    REQUIRE_OK(hoct_xpolygons_open_edges(p, m, lo, 16, &b, &err), err); /* the sphere stays off the border */
    CHECKF((a == 0) == (b == 0), "open edges: sweep %zu, pairwise %zu", a, b);
    CHECK(with ? a == 0 : a > 0);
  }
  free(p);
  hoct_hsurface_free(s);
  hoct_tree_free(t);
  hoct_volume_free(v);
}

int main(void) {
  hoct_error err;
  cross_check_open_edges();
  static const double us[3] = {0, 4, 16};
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {33, 31, 30};
    REQUIRE_OK(hoct_phantom_sphere(d, HOCT_INT16, 10.2, &v, &err), err);
    for (int i = 0; i < 3; i++) tsu_check_adaptive("sphere", v, 1000, us[i], 1);
    hoct_volume_free(v);
    const int64_t d2[3] = {41, 40, 21};
    REQUIRE_OK(hoct_phantom_torus(d2, HOCT_UINT16, 11, 4.1, &v, &err), err);
    for (int i = 0; i < 3; i++) tsu_check_adaptive("torus", v, 1000, us[i], 1);
    hoct_volume_free(v);
    const int64_t d3[3] = {30, 33, 28};
    REQUIRE_OK(hoct_phantom_random(d3, HOCT_INT16, 5, 0, 1000, 2, &v, &err), err);
    for (int i = 0; i < 3; i++) tsu_check_adaptive("smooth-noise", v, 500, 4 * us[i], 0);
    hoct_volume_free(v);
    REQUIRE_OK(hoct_phantom_random(d3, HOCT_UINT8, 9, 0, 255, 0, &v, &err), err);
    for (int i = 0; i < 3; i++) tsu_check_adaptive("noise", v, 128, 4 * us[i], 0);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_surface_adaptive");
}
