/* test_surface_merge_small.c: the octree merge stays lossless on small random volumes that
 * once lost it (found by fuzzing; fuzz/crashers/README.md "merge-open-edges"). The merged and
 * unmerged surfaces of the same tree must both mesh closed against the volume's border.
 * The cause: the merge's fast candidate test (surf_fast_patch_nonempty) read a crease of two
 * coincident, opposite planes (one plane, both orientations: a zero-thickness sheet) as
 * cutting the plane away entirely, where the rebuild keeps the whole plane; a candidate that
 * put a patch into a child without one was accepted. */
#include <string.h>

#include "hoct/mesh.h"
#include "hoct/surface.h"
#include "hoct/tree.h"
#include "surface/fastclip.h"
#include "testutil.h"

static size_t off_box(const hoct_tree *t, double iso, int merge) {
  hoct_error err;
  hoct_surface_opts so;
  hoct_surface_opts_init(&so);
  so.mode = HOCT_SURFACE_FULL;
  so.merge = merge;
  hoct_hsurface *s = NULL;
  CHECK(hoct_hsurface_build(t, iso, &so, &s, &err) == HOCT_OK);
  if (!s) return (size_t)-1;
  hoct_mesh_opts mo;
  hoct_mesh_opts_init(&mo);
  mo.vol = hoct_tree_volume(t);
  hoct_mesh *m = NULL;
  CHECK(hoct_mesh_build_hsurface(s, &mo, &m, &err) == HOCT_OK);
  hoct_mesh_stats st;
  memset(&st, 0, sizeof st);
  if (m) CHECK(hoct_mesh_check(m, &st, &err) == HOCT_OK);
  CHECK(st.nonmanifold_edges == 0 && st.misoriented_edges == 0);
  hoct_mesh_free(m);
  hoct_hsurface_free(s);
  return st.boundary_off_box;
}

static void closed_both(const char *what, const int64_t dims[3], hoct_type type,
                        const int32_t *samples, double u, const double *isos, int niso) {
  hoct_error err;
  hoct_volume *v = NULL;
  CHECK(hoct_volume_create(dims, type, &v, &err) == HOCT_OK);
  if (!v) return;
  int64_t n = hoct_volume_count(v);
  for (int64_t i = 0; i < n; i++) {
    if (type == HOCT_UINT8) ((uint8_t *)v->data)[i] = (uint8_t)samples[i];
    else ((int32_t *)v->data)[i] = samples[i];
  }
  hoct_build_opts bo;
  hoct_build_opts_init(&bo);
  bo.u = u;
  bo.level = 1;
  hoct_tree *t = NULL;
  CHECK(hoct_tree_build(v, &bo, &t, &err) == HOCT_OK);
  for (int k = 0; t && k < niso; k++) {
    size_t um = off_box(t, isos[k], 0), mg = off_box(t, isos[k], 1);
    CHECKF(um == 0, "%s iso %g: unmerged: %zu boundary edges off the border", what, isos[k], um);
    CHECKF(mg == 0, "%s iso %g: merged: %zu boundary edges off the border", what, isos[k], mg);
  }
  hoct_tree_free(t);
  hoct_volume_free(v);
}

int main(void) {
  /* the fast test itself: plane x + y + z = 7 (doubled coordinates) over the box
   * [4,8]x[0,2]x[0,2], cut by the half-space of the same plane, either way round: all of it
   * is kept (f = 0 on the plane), so the patch has positive area */
  hoct_plane p = {7, 9, 1};
  int64_t lo[3] = {4, 0, 0}, hi[3] = {8, 2, 2};
  for (int sg = -1; sg <= 1; sg += 2) {
    int m[1][3] = {{sg, sg, sg}};
    int64_t e[1] = {sg * 7};
    CHECKF(surf_fast_patch_nonempty(&p, lo, hi, 1, m, e) == 1, "coincident half-space %d", sg);
    e[0] = sg * 7 - 1; /* parallel, just off the plane on its outer side: none of it */
    CHECKF(surf_fast_patch_nonempty(&p, lo, hi, 1, m, e) == 0, "parallel half-space %d", sg);
  }

  /* 7x2x2 uint8, u = 96: merged had 1 open edge at both isovalues */
  static const int32_t a[28] = {54,  114, 83,  201, 132, 131, 249, 178, 35,  234,
                                138, 106, 164, 112, 81,  136, 5,   228, 40,  249,
                                54,  178, 69,  242, 137, 49,  135, 63};
  const int64_t da[3] = {7, 2, 2};
  const double ia[2] = {197.5, 214.5};
  closed_both("7x2x2", da, HOCT_UINT8, a, 96, ia, 2);

  /* 6x6x2 int32, u = 2: merged had 2 open edges */
  static const int32_t b[72] = {
      308, 664, 290, 314, 308, 12,  990, 233, 599, 264, 400, 866, 590, 86,  17,  26,  958, 77,
      665, 990, 736, 789, 233, 162, 192, 892, 78,  757, 43,  263, 802, 212, 466, 467, 763, 484,
      24,  84,  475, 783, 229, 866, 17,  497, 209, 958, 86,  555, 664, 157, 120, 549, 476, 176,
      80,  9,   168, 253, 320, 995, 865, 638, 14,  943, 934, 803, 495, 731, 819, 285, 703, 20};
  const int64_t db[3] = {6, 6, 2};
  const double ib[1] = {951.5};
  closed_both("6x6x2", db, HOCT_INT32, b, 2, ib, 1);
  return hoct_test_done("test_surface_merge_small");
}
