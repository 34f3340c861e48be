/* test_mesh_cthead.c: the mesh stage at scale, on the shared CT head (cthead.nhdr, iso 1500,
 * bone): build times, counts, and the same closedness checks as test_mesh. Skipped when the
 * scan is absent (a failure under HOCT_REQUIRE_DATA=1). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hoct/mesh.h"
#include "testutil.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
static double cpu(void) { return (double)clock() / CLOCKS_PER_SEC; }

int main(void) {
  const char *path = hoct_test_data("cthead/cthead.nhdr");
  if (!path) {
    printf("cthead/cthead.nhdr absent: skipped\n");
    return hoct_test_failures ? 1 : 77;
  }
  hoct_error err;
  hoct_volume *vol = NULL;
  REQUIRE_OK(hoct_volume_read(path, NULL, &vol, &err), err);
  double iso = 1500;
  hoct_facets fl = {0};
  double t0 = now();
  REQUIRE_OK(hoct_discmc_extract(vol, iso, &fl, &err), err);
  double t1 = now();
  hoct_xpolygon *in = calloc(fl.count + 1, sizeof *in);
  if (!in) return 1;
  for (size_t i = 0; i < fl.count; i++) {
    in[i].plane = fl.f[i].plane;
    in[i].n = 3;
    for (int k = 0; k < 3; k++)
      in[i].v[k] = hoct_xpoint_int(fl.f[i].v[k][0], fl.f[i].v[k][1], fl.f[i].v[k][2]);
  }
  hoct_mesh_opts o;
  hoct_mesh_opts_init(&o);
  o.vol = vol;
  o.iso = iso;
  hoct_mesh *m = NULL, *mc = NULL, *m0 = NULL;
  double c0 = cpu(), t2 = now();
  REQUIRE_OK(hoct_mesh_build(in, fl.count, NULL, 0, &o, &m, &err), err);
  double t3 = now(), c1 = cpu();
  o.merge = 0;
  REQUIRE_OK(hoct_mesh_build(in, fl.count, NULL, 0, &o, &m0, &err), err);
  o.merge = 1;
  o.caps = 1;
  o.normals = 1;
  double t4 = now();
  REQUIRE_OK(hoct_mesh_build(in, fl.count, NULL, 0, &o, &mc, &err), err);
  double t5 = now();
  hoct_mesh_stats s, s0, sc;
  REQUIRE_OK(hoct_mesh_check(m, &s, &err), err);
  REQUIRE_OK(hoct_mesh_check(m0, &s0, &err), err);
  REQUIRE_OK(hoct_mesh_check(mc, &sc, &err), err);
  double t6 = now();
  char out[1024];
  snprintf(out, sizeof out, "%s", hoct_test_path("cthead.ply"));
  REQUIRE_OK(hoct_mesh_write(mc, out, NULL, &err), err);
  double t7 = now();
  CHECKF(s.boundary_off_box == 0, "%zu boundary edges off the box", s.boundary_off_box);
  CHECKF(sc.boundary_edges == 0, "capped: %zu boundary edges", sc.boundary_edges);
  CHECK(s.nonmanifold_edges == 0 && sc.nonmanifold_edges == 0);
  CHECK(s.orientation_ok && sc.orientation_ok);
  CHECK(s.zero_area_triangles == 0 && sc.zero_area_triangles == 0);
  CHECKF(s.euler == s0.euler, "Euler %lld merged, %lld unmerged", (long long)s.euler,
         (long long)s0.euler);
  CHECK(m->npolys < fl.count / 3);
  printf("cthead %lldx%lldx%lld iso %g: %zu facets (DiscMC %.2f s) -> %zu polygons (%.1fx "
         "fewer), %zu triangles, %zu vertices; merged build %.2f s wall, %.2f s CPU; capped "
         "with normals %zu polygons, %zu triangles, %.2f s; checks %.2f s; PLY write %.2f s; "
         "Euler %lld, %zu components, %zu border edges, non-manifold lines %zu, duplicated "
         "vertices %zu; world volume %.0f mm^3, area %.0f mm^2\n",
         (long long)vol->dims[0], (long long)vol->dims[1], (long long)vol->dims[2], iso, fl.count,
         t1 - t0, m->npolys, (double)fl.count / (double)m->npolys, m->ntris, m->nverts, t3 - t2,
         c1 - c0, mc->npolys, mc->ntris, t5 - t4, t6 - t5, t7 - t6, (long long)s.euler,
         s.components, s.boundary_edges, m->info.nonmanifold_edges,
         m->info.duplicated_vertices, sc.world_volume, s.world_area);
  hoct_mesh_free(m);
  hoct_mesh_free(m0);
  hoct_mesh_free(mc);
  free(in);
  hoct_facets_free(&fl);
  hoct_volume_free(vol);
  return hoct_test_done("test_mesh_cthead");
}
