/* test_mesh.c: the mesh stage over full-resolution DiscMC surfaces of a sphere, a torus and
 * random fields. The merged mesh is closed (no boundary edge off the border box; none at all
 * with caps), every edge in exactly two triangles, consistently oriented, every triangle of
 * positive exact area, the Euler characteristic the same before and after merging (sphere 2,
 * torus 0), the triangles cover exactly the facets' point set (hoct_xpolygons_same), volume
 * and area near the analytic values, far fewer polygons than facets. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hoct/mesh.h"
#include "hoct/surface.h"
#include "testutil.h"

static double now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static hoct_xpolygon *facets_to_polys(const hoct_facets *fl) {
  hoct_xpolygon *p = calloc(fl->count + 1, sizeof *p);
  if (!p) exit(1);
  for (size_t i = 0; i < fl->count; i++) {
    p[i].plane = fl->f[i].plane;
    p[i].n = 3;
    for (int k = 0; k < 3; k++)
      p[i].v[k] = hoct_xpoint_int(fl->f[i].v[k][0], fl->f[i].v[k][1], fl->f[i].v[k][2]);
  }
  return p;
}

/* The mesh's triangles as exact polygons on their polygons' planes. */
static hoct_xpolygon *mesh_tris(const hoct_mesh *m) {
  hoct_xpolygon *p = calloc(m->ntris + 1, sizeof *p);
  if (!p) exit(1);
  for (size_t t = 0; t < m->ntris; t++) {
    p[t].plane = m->poly_plane[m->tri_poly[t]];
    p[t].n = 3;
    for (int k = 0; k < 3; k++) p[t].v[k] = m->verts[m->tris[t][k]];
  }
  return p;
}

static void check_good(const char *what, const hoct_mesh_stats *s, int closed) {
  CHECKF(s->boundary_off_box == 0, "%s: %zu boundary edges off the border box", what,
         s->boundary_off_box);
  if (closed) CHECKF(s->boundary_edges == 0, "%s: %zu boundary edges", what, s->boundary_edges);
  CHECKF(s->nonmanifold_edges == 0, "%s: %zu edges in more than two triangles", what,
         s->nonmanifold_edges);
  CHECKF(s->orientation_ok && s->misoriented_edges == 0, "%s: %zu misoriented edges", what,
         s->misoriented_edges);
  CHECKF(s->zero_area_triangles == 0 && s->min_area > 0, "%s: %zu zero-area triangles", what,
         s->zero_area_triangles);
}

typedef struct case_result {
  hoct_mesh_stats unmerged, merged, capped;
  size_t facets;
} case_result;

static void run_case(const char *name, const hoct_volume *vol, double iso, int euler,
                     double vol_exact, double area_exact, case_result *res) {
  hoct_error err;
  hoct_facets fl = {0};
  REQUIRE_OK(hoct_discmc_extract(vol, iso, &fl, &err), err);
  hoct_xpolygon *in = facets_to_polys(&fl);
  res->facets = fl.count;
  hoct_mesh_opts o;
  hoct_mesh_opts_init(&o);
  o.vol = vol;
  o.iso = iso;
  hoct_mesh *m0 = NULL, *m1 = NULL, *m2 = NULL;
  o.merge = 0;
  REQUIRE_OK(hoct_mesh_build(in, fl.count, NULL, 0, &o, &m0, &err), err);
  o.merge = 1;
  double t0 = now();
  REQUIRE_OK(hoct_mesh_build(in, fl.count, NULL, 0, &o, &m1, &err), err);
  double t1 = now();
  o.caps = 1;
  REQUIRE_OK(hoct_mesh_build(in, fl.count, NULL, 0, &o, &m2, &err), err);
  REQUIRE_OK(hoct_mesh_check(m0, &res->unmerged, &err), err);
  REQUIRE_OK(hoct_mesh_check(m1, &res->merged, &err), err);
  REQUIRE_OK(hoct_mesh_check(m2, &res->capped, &err), err);
  char what[128];
  snprintf(what, sizeof what, "%s unmerged", name);
  check_good(what, &res->unmerged, 0);
  snprintf(what, sizeof what, "%s merged", name);
  check_good(what, &res->merged, 0);
  snprintf(what, sizeof what, "%s capped", name);
  check_good(what, &res->capped, 1);
  CHECKF(res->unmerged.euler == res->merged.euler, "%s: Euler %lld unmerged, %lld merged", name,
         (long long)res->unmerged.euler, (long long)res->merged.euler);
  CHECKF(res->unmerged.components == res->merged.components, "%s: components %zu vs %zu", name,
         res->unmerged.components, res->merged.components);
  if (euler != 1000)
    CHECKF(res->merged.euler == euler, "%s: Euler %lld, expected %d", name,
           (long long)res->merged.euler, euler);
  CHECKF(m1->npolys < fl.count, "%s: %zu polygons from %zu facets", name, m1->npolys, fl.count);
  /* the same point set, exactly */
  hoct_xpolygon *t1p = mesh_tris(m1), *t0p = mesh_tris(m0);
  int same = 0;
  double t2 = now();
  REQUIRE_OK(hoct_xpolygons_same(in, fl.count, t1p, m1->ntris, &same, &err), err);
  printf("%s: hoct_xpolygons_same %.3f s\n", name, now() - t2);
  CHECKF(same, "%s: merged triangles do not cover the facets' point set", name);
  if (vol_exact > 0) {
    double ev = fabs(res->merged.volume - vol_exact) / vol_exact;
    double ea = fabs(res->merged.area - area_exact) / area_exact;
    CHECKF(ev < 0.02, "%s: volume %.1f vs %.1f (%.2f %%)", name, res->merged.volume, vol_exact,
           100 * ev);
    CHECKF(ea < 0.10, "%s: area %.1f vs %.1f (%.2f %%)", name, res->merged.area, area_exact,
           100 * ea);
    printf("%s: volume %.1f (exact %.1f, %+.2f %%), area %.1f (exact %.1f, %+.2f %%)\n", name,
           res->merged.volume, vol_exact, 100 * (res->merged.volume - vol_exact) / vol_exact,
           res->merged.area, area_exact, 100 * (res->merged.area - area_exact) / area_exact);
  }
  CHECKF(fabs(res->capped.volume - res->merged.volume) <= 1e-9 * fabs(res->merged.volume) ||
             res->merged.boundary_edges > 0,
         "%s: closed surface, caps changed the volume", name);
  printf("%s: %zu facets -> %zu polygons (%.1fx fewer), %zu triangles, %zu vertices; "
         "unmerged %zu polygons / %zu triangles; Euler %lld, %zu components, %zu border edges; "
         "capped: %zu polygons (%zu cap pieces), Euler %lld; split %zu, dropped %zu, "
         "non-manifold %zu, duplicated %zu; merged build %.3f s\n",
         name, fl.count, m1->npolys, (double)fl.count / (double)(m1->npolys ? m1->npolys : 1),
         m1->ntris, m1->nverts, m0->npolys, m0->ntris, (long long)res->merged.euler,
         res->merged.components, res->merged.boundary_edges, m2->npolys, m2->info.cap_polygons,
         (long long)res->capped.euler, m1->info.split_vertices, m1->info.dropped_vertices,
         m1->info.nonmanifold_edges, m1->info.duplicated_vertices, t1 - t0);
  free(t1p);
  free(t0p);
  free(in);
  hoct_mesh_free(m0);
  hoct_mesh_free(m1);
  hoct_mesh_free(m2);
  hoct_facets_free(&fl);
}

/* a cap on the polygon size: still closed, still the same point set, no polygon larger */
static void run_capped_size(const hoct_volume *vol, double iso, int maxv) {
  hoct_error err;
  hoct_facets fl = {0};
  REQUIRE_OK(hoct_discmc_extract(vol, iso, &fl, &err), err);
  hoct_xpolygon *in = facets_to_polys(&fl);
  hoct_mesh_opts o;
  hoct_mesh_opts_init(&o);
  o.vol = vol;
  o.max_polygon_vertices = maxv;
  hoct_mesh *m = NULL;
  REQUIRE_OK(hoct_mesh_build(in, fl.count, NULL, 0, &o, &m, &err), err);
  hoct_mesh_stats s;
  REQUIRE_OK(hoct_mesh_check(m, &s, &err), err);
  check_good("size-capped merge", &s, 0);
  size_t big = 0;
  for (size_t p = 0; p < m->npolys; p++)
    if (m->poly_off[p + 1] - m->poly_off[p] > (size_t)maxv) big++;
  CHECKF(big == 0, "%zu polygons above %d vertices", big, maxv);
  hoct_xpolygon *t = mesh_tris(m);
  int same = 0;
  REQUIRE_OK(hoct_xpolygons_same(in, fl.count, t, m->ntris, &same, &err), err);
  CHECK(same);
  printf("merge capped at %d vertices: %zu facets -> %zu polygons\n", maxv, fl.count, m->npolys);
  free(t);
  free(in);
  hoct_mesh_free(m);
  hoct_facets_free(&fl);
}

int main(void) {
  hoct_error err;
  hoct_volume *v = NULL;
  case_result r;
  const double pi = 3.14159265358979323846;

  /* sphere, radius 30 */
  int64_t ds[3] = {72, 72, 72};
  REQUIRE_OK(hoct_phantom_sphere(ds, HOCT_FLOAT32, 30.0, &v, &err), err);
  run_case("sphere r=30", v, 1000.0, 2, 4.0 / 3.0 * pi * 30 * 30 * 30, 4 * pi * 30 * 30, &r);
  CHECK(r.merged.components == 1 && r.merged.boundary_edges == 0);
  run_capped_size(v, 1000.0, 6);
  hoct_volume_free(v);

  /* torus, R = 22, r = 9 */
  int64_t dt[3] = {68, 68, 28};
  REQUIRE_OK(hoct_phantom_torus(dt, HOCT_FLOAT32, 22.0, 9.0, &v, &err), err);
  run_case("torus R=22 r=9", v, 1000.0, 0, 2 * pi * pi * 22 * 9 * 9, 4 * pi * pi * 22 * 9, &r);
  CHECK(r.merged.components == 1);
  hoct_volume_free(v);

  /* a sphere cut by the border: open there, closed by the caps */
  REQUIRE_OK(hoct_phantom_sphere(ds, HOCT_FLOAT32, 40.0, &v, &err), err);
  run_case("sphere r=40 cut by the box", v, 1000.0, 1000, 0, 0, &r);
  CHECK(r.merged.boundary_edges > 0 && r.capped.boundary_edges == 0);
  CHECKF(r.capped.euler == 2, "capped cut sphere: Euler %lld", (long long)r.capped.euler);
  hoct_volume_free(v);

  /* random smooth fields, and noise (T|T lines: non-manifold before pairing) */
  struct { int64_t n; int smooth; uint64_t seed; } rc[] = {
      {40, 3, 1}, {32, 2, 7}, {24, 1, 3}, {20, 0, 5}};
  for (size_t i = 0; i < sizeof rc / sizeof rc[0]; i++) {
    int64_t d[3] = {rc[i].n, rc[i].n + 3, rc[i].n - 2};
    REQUIRE_OK(hoct_phantom_random(d, HOCT_FLOAT32, rc[i].seed, 0.0, 1000.0, rc[i].smooth,
                                   &v, &err), err);
    char name[96];
    snprintf(name, sizeof name, "random %lldx%lldx%lld smooth %d seed %llu", (long long)d[0],
             (long long)d[1], (long long)d[2], rc[i].smooth, (unsigned long long)rc[i].seed);
    run_case(name, v, 500.0, 1000, 0, 0, &r);
    hoct_volume_free(v);
  }
  return hoct_test_done("test_mesh");
}
