/* roundtrip.c: the smallest program over the installed library. It encodes a volume (a file
 * given on the command line, or a generated sphere) with a largest error u, saves and loads the
 * .hoct, decodes it, checks every sample against u, and extracts the isosurface as a mesh.
 *
 *   roundtrip [VOLUME] [-u U] [--iso V] [-o OUT.hoct] [--mesh OUT.ply]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "hoct.h"

int main(int argc, char **argv) {
  const char *in = NULL, *out = "roundtrip.hoct", *mesh_path = NULL;
  double u = 2, iso = NAN;
  for (int a = 1; a < argc; a++) {
    if (!strcmp(argv[a], "-u") && a + 1 < argc) u = atof(argv[++a]);
    else if (!strcmp(argv[a], "--iso") && a + 1 < argc) iso = atof(argv[++a]);
    else if (!strcmp(argv[a], "-o") && a + 1 < argc) out = argv[++a];
    else if (!strcmp(argv[a], "--mesh") && a + 1 < argc) mesh_path = argv[++a];
    else if (argv[a][0] != '-' && !in) in = argv[a];
    else {
      fprintf(stderr, "usage: roundtrip [VOLUME] [-u U] [--iso V] [-o OUT.hoct] [--mesh OUT.ply]\n");
      return 2;
    }
  }
  hoct_error err;
  hoct_volume *vol = NULL, *dec = NULL;
  hoct_tree *tree = NULL, *loaded = NULL;
  int rc = 1;
  if (in) {
    if (hoct_volume_read(in, NULL, &vol, &err)) goto fail;
  } else {
    const int64_t dims[3] = {48, 40, 32};
    if (hoct_phantom_sphere(dims, HOCT_UINT16, 0.4, &vol, &err)) goto fail;
  }
  hoct_build_opts bo;
  hoct_build_opts_init(&bo);
  bo.u = u;
  if (hoct_tree_build(vol, &bo, &tree, &err) || hoct_tree_save(tree, out, &err) ||
      hoct_tree_load(out, &loaded, &err) || hoct_tree_decode(loaded, &dec, &err))
    goto fail;

  double worst = 0;
  for (int64_t k = 0; k < vol->dims[2]; k++)
    for (int64_t j = 0; j < vol->dims[1]; j++)
      for (int64_t i = 0; i < vol->dims[0]; i++) {
        double d = fabs(hoct_volume_get(vol, i, j, k) - hoct_volume_get(dec, i, j, k));
        if (d > worst) worst = d;
      }
  hoct_tree_info info;
  hoct_tree_get_info(loaded, &info);
  double raw = (double)hoct_volume_count(vol) * (double)hoct_type_size(vol->type);
  printf("%s: %lld x %lld x %lld %s, u = %g: %lld bytes (ratio %.2f), largest error %g\n", out,
         (long long)vol->dims[0], (long long)vol->dims[1], (long long)vol->dims[2],
         hoct_type_name(vol->type), u, (long long)info.compressed_bytes,
         raw / (double)info.compressed_bytes, worst);
  if (worst > u) {
    fprintf(stderr, "roundtrip: a sample is %g from the original, more than u = %g\n", worst, u);
    goto done;
  }
  if (mesh_path) {
    double lo, hi;
    hoct_volume_range(vol, &lo, &hi);
    if (isnan(iso)) iso = (lo + hi) / 2;
    /* The isosurface of the decoded volume, merged losslessly in the octree, then across it
     * for the file: a closed mesh in world coordinates. */
    hoct_surface_opts so;
    hoct_surface_opts_init(&so);
    hoct_hsurface *surf = NULL;
    hoct_mesh_opts mo;
    hoct_mesh_opts_init(&mo);
    mo.vol = hoct_tree_volume(loaded);
    hoct_mesh *mesh = NULL;
    hoct_status st = hoct_hsurface_build(loaded, iso, &so, &surf, &err);
    if (!st) st = hoct_mesh_build_hsurface(surf, &mo, &mesh, &err);
    hoct_mesh_stats ms;
    if (!st) st = hoct_mesh_check(mesh, &ms, &err);
    if (!st) st = hoct_mesh_write(mesh, mesh_path, NULL, &err);
    int closed = !st && ms.boundary_off_box == 0 && ms.nonmanifold_edges == 0 &&
                 ms.orientation_ok;
    if (!st)
      printf("%s: isovalue %g, %zu triangles, %s\n", mesh_path, iso, ms.triangles,
             closed ? "closed and consistently oriented" : "NOT closed");
    if (!st && !closed) st = hoct_fail(&err, HOCT_ERR_DATA, "%s: the mesh is not closed", mesh_path);
    hoct_mesh_free(mesh);
    hoct_hsurface_free(surf);
    if (st) goto fail;
  }
  rc = 0;
  goto done;
fail:
  fprintf(stderr, "roundtrip: %s\n", err.msg);
done:
  hoct_volume_free(dec);
  hoct_volume_free(vol);
  hoct_tree_free(loaded);
  hoct_tree_free(tree);
  return rc;
}
