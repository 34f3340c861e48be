/* test_surface_adaptive.c: the adaptive extraction (one cell per crossed terminal volume node,
 * from the compressed volume) with its crack patches is closed for u in {0, 4, 16} (trees
 * built with all of u given to the octree, q = 0), merged or not, on phantoms and on the
 * shared scans; merging it is lossless against its own cells; the Hausdorff distance to the
 * full-resolution surface is finite and bounded. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "test_surface_util.h"

int main(void) {
  hoct_error err;
  static const double us[3] = {0, 4, 16};
  {
    hoct_volume *v = NULL;
    const int64_t d[3] = {33, 31, 30};
    REQUIRE_OK(hoct_phantom_sphere(&v, d, HOCT_INT16, 10.2, &err), err);
    for (int i = 0; i < 3; i++) tsu_check_adaptive("sphere", v, 1000, us[i], 1);
    hoct_volume_free(v);
    const int64_t d2[3] = {41, 40, 21};
    REQUIRE_OK(hoct_phantom_torus(&v, d2, HOCT_UINT16, 11, 4.1, &err), err);
    for (int i = 0; i < 3; i++) tsu_check_adaptive("torus", v, 1000, us[i], 1);
    hoct_volume_free(v);
    const int64_t d3[3] = {30, 33, 28};
    REQUIRE_OK(hoct_phantom_random(&v, d3, HOCT_INT16, 5, 0, 1000, 2, &err), err);
    for (int i = 0; i < 3; i++) tsu_check_adaptive("smooth-noise", v, 500, 4 * us[i], 0);
    hoct_volume_free(v);
    REQUIRE_OK(hoct_phantom_random(&v, d3, HOCT_UINT8, 9, 0, 255, 0, &err), err);
    for (int i = 0; i < 3; i++) tsu_check_adaptive("noise", v, 128, 4 * us[i], 0);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_surface_adaptive");
}
