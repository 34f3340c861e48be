/* test_surface_threads: the threaded surface and mesh paths give the one-thread results,
 * exactly: the same records in the same order, the same statistics (timings aside), the same
 * polygons, the same mesh arrays, for 1, 2, 3 and 8 threads, and whether the leaf level is
 * merged during extraction (a build that merges) or after it; and hoct_mesh_build_hsurface
 * (no polygon array) gives the mesh of the polygon array, on every thread count. Phantoms (smooth, noisy, clipped
 * by the border, adaptive with crack patches) and, when present, the CT head at both README
 * isovalues. */
#include <string.h>

#include "testutil.h"

static int poly_eq(const hoct_xpolygon *a, const hoct_xpolygon *b) {
  if (a->n != b->n || hoct_plane_cmp(&a->plane, &b->plane)) return 0;
  for (int i = 0; i < a->n; i++)
    if (!hoct_xpoint_eq(&a->v[i], &b->v[i])) return 0;
  return 1;
}

typedef struct run {
  hoct_hsurface *s;
  hoct_xpolygon *p;
  size_t np;
  hoct_mesh *m, *m2; /* from the array, and straight from the encoding */
} run;

/* fused: merged by the build (which merges the leaf level during extraction), otherwise
 * built unmerged and merged afterwards */
static void make(const hoct_tree *t, double iso, hoct_surface_mode mode, int threads, int fused,
                 run *r) {
  hoct_error err;
  hoct_surface_opts so;
  hoct_surface_opts_init(&so);
  so.mode = mode;
  so.merge = fused;
  so.threads = threads;
  REQUIRE_OK(hoct_hsurface_build(t, iso, &so, &r->s, &err), err);
  if (!fused) REQUIRE_OK(hoct_hsurface_merge(r->s, &so, &err), err);
  REQUIRE_OK(hoct_hsurface_polygons(r->s, &so, &r->p, &r->np, &err), err);
  hoct_mesh_opts mo;
  hoct_mesh_opts_init(&mo);
  mo.threads = threads;
  REQUIRE_OK(hoct_mesh_build(r->p, r->np, NULL, 0, &mo, &r->m, &err), err);
  REQUIRE_OK(hoct_mesh_build_hsurface(r->s, &mo, &r->m2, &err), err);
}

static void drop(run *r) {
  hoct_mesh_free(r->m);
  hoct_mesh_free(r->m2);
  free(r->p);
  hoct_hsurface_free(r->s);
}

static int mesh_same(const hoct_mesh *x, const hoct_mesh *y) {
  int same = x->nverts == y->nverts && x->ntris == y->ntris && x->npolys == y->npolys;
  if (same)
    same = !memcmp(x->verts, y->verts, x->nverts * sizeof *x->verts) &&
           !memcmp(x->tris, y->tris, x->ntris * sizeof *x->tris) &&
           !memcmp(x->tri_poly, y->tri_poly, x->ntris * sizeof *x->tri_poly) &&
           !memcmp(x->poly_off, y->poly_off, (x->npolys + 1) * sizeof *x->poly_off) &&
           !memcmp(x->poly_verts, y->poly_verts, x->poly_off[x->npolys] * sizeof *x->poly_verts) &&
           !memcmp(x->poly_free, y->poly_free, x->npolys) &&
           !memcmp(&x->info, &y->info, sizeof x->info);
  for (size_t i = 0; same && i < x->npolys; i++)
    same = !hoct_plane_cmp(&x->poly_plane[i], &y->poly_plane[i]);
  return same;
}

static void compare(const run *a, const run *b, const char *what, int threads) {
  hoct_surface_stats sa, sb;
  hoct_hsurface_get_stats(a->s, &sa);
  hoct_hsurface_get_stats(b->s, &sb);
  sa.seconds_extract = sb.seconds_extract = sa.seconds_merge = sb.seconds_merge = 0;
  CHECKF(!memcmp(&sa, &sb, sizeof sa), "%s, %d threads: statistics differ", what, threads);
  int depth = hoct_hsurface_depth(a->s);
  for (int l = 0; l <= depth; l++) {
    size_t n = hoct_hsurface_count(a->s, l);
    CHECKF(n == hoct_hsurface_count(b->s, l), "%s, %d threads: level %d count", what, threads, l);
    if (n != hoct_hsurface_count(b->s, l)) continue;
    size_t bad = 0;
    for (size_t i = 0; i < n; i++) {
      int64_t ca[3], cb[3];
      hoct_surface_node na, nb;
      hoct_hsurface_node(a->s, l, i, ca, &na);
      hoct_hsurface_node(b->s, l, i, cb, &nb);
      int same = !memcmp(ca, cb, sizeof ca) && na.config == nb.config && na.unions == nb.unions;
      for (int k = 0; same && k < hoct_config_planes(na.config); k++)
        same = !hoct_plane_cmp(&na.planes[k], &nb.planes[k]);
      bad += !same;
    }
    CHECKF(bad == 0, "%s, %d threads: %zu records differ at level %d", what, threads, bad, l);
  }
  CHECKF(a->np == b->np, "%s, %d threads: %zu polygons against %zu", what, threads, b->np, a->np);
  size_t bad = 0;
  for (size_t i = 0; i < a->np && i < b->np; i++) bad += !poly_eq(&a->p[i], &b->p[i]);
  CHECKF(bad == 0, "%s, %d threads: %zu polygons differ", what, threads, bad);
  CHECKF(mesh_same(a->m, b->m), "%s, %d threads: the mesh differs", what, threads);
  CHECKF(mesh_same(a->m, b->m2), "%s, %d threads: the mesh from the encoding differs", what,
         threads);
}

static void check_tree(const hoct_tree *t, double iso, hoct_surface_mode mode, const char *what) {
  static const int counts[] = {2, 3, 8};
  run one;
  /* the reference from a cold start; the runs after it find its merges remembered (the
   * process-wide tables), and must give the same records, polygons and meshes */
  hoct_hsurface_forget_merges();
  make(t, iso, mode, 1, 1, &one);
  CHECKF(one.m->ntris > 0, "%s: empty mesh", what);
  CHECKF(mesh_same(one.m, one.m2), "%s: the mesh from the encoding differs", what);
  for (int c = 0; c < 3; c++) {
    run r;
    make(t, iso, mode, counts[c], 1, &r);
    compare(&one, &r, what, counts[c]);
    drop(&r);
  }
  for (int threads = 1; threads <= 2; threads++) { /* merged on the way = merged after */
    run r;
    make(t, iso, mode, threads, 0, &r);
    char name[300];
    snprintf(name, sizeof name, "%s, merged after extraction", what);
    compare(&one, &r, name, threads);
    drop(&r);
  }
  printf("%s: %zu polygons, %zu triangles, identical on 2, 3 and 8 threads, when merged "
         "after extraction, and with the merges remembered\n", what, one.np, one.m->ntris);
  drop(&one);
}

static void check_volume(const hoct_volume *v, double u, int q0, double iso, const char *what) {
  hoct_error err;
  hoct_build_opts bo;
  hoct_build_opts_init(&bo);
  bo.u = u;
  if (q0) bo.q = 0;
  hoct_tree *t = NULL;
  REQUIRE_OK(hoct_tree_build(v, &bo, &t, &err), err);
  char name[256];
  snprintf(name, sizeof name, "%s, full resolution", what);
  check_tree(t, iso, HOCT_SURFACE_FULL, name);
  snprintf(name, sizeof name, "%s, adaptive", what);
  check_tree(t, iso, HOCT_SURFACE_ADAPTIVE, name);
  hoct_tree_free(t);
}

int main(void) {
  hoct_error err;
  hoct_volume *v = NULL;
  const int64_t d1[3] = {72, 70, 68};
  REQUIRE_OK(hoct_phantom_sphere(d1, HOCT_FLOAT32, 30, &v, &err), err);
  check_volume(v, 0, 0, 1000, "sphere r = 30");
  hoct_volume_free(v);
  const int64_t d2[3] = {64, 64, 40};
  REQUIRE_OK(hoct_phantom_torus(d2, HOCT_UINT16, 20, 8, &v, &err), err);
  check_volume(v, 0, 0, 1000, "torus");
  hoct_volume_free(v);
  const int64_t d3[3] = {70, 75, 66};
  REQUIRE_OK(hoct_phantom_random(d3, HOCT_UINT16, 7, 0, 1000, 2, &v, &err), err);
  check_volume(v, 0, 0, 500, "smooth noise");
  check_volume(v, 16, 1, 500, "smooth noise, u = 16, q = 0");
  hoct_volume_free(v);
  const int64_t d4[3] = {40, 43, 38};
  REQUIRE_OK(hoct_phantom_random(d4, HOCT_UINT8, 3, 0, 255, 0, &v, &err), err);
  check_volume(v, 0, 0, 128, "white noise");
  hoct_volume_free(v);
  const char *ct = hoct_test_data("cthead/cthead.nhdr");
  if (ct) {
    REQUIRE_OK(hoct_volume_read(ct, NULL, &v, &err), err);
    check_volume(v, 0, 0, 600, "cthead 600");
    check_volume(v, 16, 1, 1500, "cthead 1500, u = 16, q = 0");
    hoct_volume_free(v);
  }
  return hoct_test_done("test_surface_threads");
}
