/* test_mesh_small.c: hand-made surfaces through the mesh stage. A cube whose faces are cut
 * into pieces of different sizes (T-junctions on every cut edge), a tetrahedron with a free
 * (non-family) triangle whose edge carries another polygon's vertex, a region with a hole
 * (a square frame), bad input. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hoct/mesh.h"
#include "testutil.h"

static int64_t area2_sign(const hoct_xpolygon *p, const int n[3]) {
  /* Newell normal . n */
  int64_t s[3] = {0, 0, 0};
  for (int i = 0; i < p->n; i++) {
    const int64_t *a = p->v[i].x, *b = p->v[(i + 1) % p->n].x;
    s[0] += (a[1] - b[1]) * (a[2] + b[2]);
    s[1] += (a[2] - b[2]) * (a[0] + b[0]);
    s[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
  return s[0] * n[0] + s[1] * n[1] + s[2] * n[2];
}

/* An axis-plane rectangle [u0,u1] x [v0,v1] on axis a at coordinate c, outward sign sg,
 * with the given extra points inserted nowhere (convex). Vertices ordered counter-clockwise
 * around the outward normal. */
static hoct_xpolygon rect(int a, int64_t c, int sg, int64_t u0, int64_t u1, int64_t v0,
                          int64_t v1) {
  hoct_xpolygon p;
  memset(&p, 0, sizeof p);
  p.plane.dir = (uint8_t)a;
  p.plane.d = c;
  p.plane.sign = (int8_t)sg;
  int b = (a + 1) % 3, cc = (a + 2) % 3;
  int64_t uv[4][2] = {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}};
  p.n = 4;
  for (int i = 0; i < 4; i++) {
    int64_t x[3];
    x[a] = c;
    x[b] = uv[i][0];
    x[cc] = uv[i][1];
    p.v[i] = hoct_xpoint_int(x[0], x[1], x[2]);
  }
  int n[3] = {0, 0, 0};
  n[a] = sg;
  if (area2_sign(&p, n) < 0) {
    hoct_xpoint t = p.v[1];
    p.v[1] = p.v[3];
    p.v[3] = t;
  }
  return p;
}

static void good(const char *what, const hoct_mesh *m, int64_t euler) {
  hoct_mesh_stats s;
  hoct_error err;
  REQUIRE_OK(hoct_mesh_check(m, &s, &err), err);
  CHECKF(s.boundary_edges == 0, "%s: %zu boundary edges", what, s.boundary_edges);
  CHECKF(s.nonmanifold_edges == 0, "%s: %zu non-manifold edges", what, s.nonmanifold_edges);
  CHECKF(s.orientation_ok, "%s: orientation", what);
  CHECKF(s.zero_area_triangles == 0, "%s: zero-area triangles", what);
  CHECKF(s.euler == euler, "%s: Euler %lld", what, (long long)s.euler);
  printf("%s: %zu polygons, %zu triangles, %zu vertices, volume %.4f, area %.4f, split %zu, "
         "dropped %zu\n", what, m->npolys, m->ntris, m->nverts, s.volume, s.area,
         m->info.split_vertices, m->info.dropped_vertices);
}

int main(void) {
  hoct_error err;
  hoct_mesh *m = NULL;
  hoct_mesh_opts o;
  hoct_mesh_opts_init(&o);

  /* cube [0,8]^3 (doubled): x=0 face in 4 squares, x=8 face in 2 strips, z=8 face in a 3 + 1
     split, the rest whole: every cut puts a vertex on a neighbour's edge */
  hoct_xpolygon c[16];
  int n = 0;
  c[n++] = rect(0, 0, -1, 0, 4, 0, 4);
  c[n++] = rect(0, 0, -1, 4, 8, 0, 4);
  c[n++] = rect(0, 0, -1, 0, 4, 4, 8);
  c[n++] = rect(0, 0, -1, 4, 8, 4, 8);
  c[n++] = rect(0, 8, 1, 0, 8, 0, 2);
  c[n++] = rect(0, 8, 1, 0, 8, 2, 8);
  c[n++] = rect(1, 0, -1, 0, 8, 0, 8);
  c[n++] = rect(1, 8, 1, 0, 8, 0, 8);
  c[n++] = rect(2, 0, -1, 0, 8, 0, 8);
  c[n++] = rect(2, 8, 1, 0, 6, 0, 8);
  c[n++] = rect(2, 8, 1, 6, 8, 0, 8);
  o.merge = 0;
  REQUIRE_OK(hoct_mesh_build(c, (size_t)n, NULL, 0, &o, &m, &err), err);
  good("cube, unmerged", m, 2);
  CHECK(m->info.split_vertices > 0);
  CHECK(m->npolys == 11);
  hoct_mesh_free(m);
  o.merge = 1;
  REQUIRE_OK(hoct_mesh_build(c, (size_t)n, NULL, 0, &o, &m, &err), err);
  good("cube, merged", m, 2);
  CHECKF(m->npolys == 6 && m->ntris == 12 && m->nverts == 8, "merged cube: %zu polygons",
         m->npolys);
  hoct_mesh_stats s;
  REQUIRE_OK(hoct_mesh_check(m, &s, &err), err);
  CHECKF(fabs(s.volume - 64.0) < 1e-9 && fabs(s.area - 96.0) < 1e-9, "cube volume %g area %g",
         s.volume, s.area);
  hoct_mesh_free(m);

  /* the same kind of cube with rational vertices (w = 2): [0,8]^3 with its x = 0 face cut at
     y = 3.5 and its y = 0 face cut at z = 2.5 */
  {
    hoct_xpolygon q[8];
    int k = 0;
    q[k++] = rect(0, 0, -1, 0, 7, 0, 16);
    q[k++] = rect(0, 0, -1, 7, 16, 0, 16);
    q[k++] = rect(0, 16, 1, 0, 16, 0, 16);
    q[k++] = rect(1, 0, -1, 0, 5, 0, 16);
    q[k++] = rect(1, 0, -1, 5, 16, 0, 16);
    q[k++] = rect(1, 16, 1, 0, 16, 0, 16);
    q[k++] = rect(2, 0, -1, 0, 16, 0, 16);
    q[k++] = rect(2, 16, 1, 0, 16, 0, 16);
    for (int i = 0; i < k; i++) {
      q[i].plane.d /= 2;
      for (int j = 0; j < q[i].n; j++) {
        hoct_xpoint *pt = &q[i].v[j];
        pt->w = 2;
        if (pt->x[0] % 2 == 0 && pt->x[1] % 2 == 0 && pt->x[2] % 2 == 0) {
          for (int c2 = 0; c2 < 3; c2++) pt->x[c2] /= 2;
          pt->w = 1;
        }
      }
    }
    for (int mg = 0; mg < 2; mg++) {
      o.merge = mg;
      REQUIRE_OK(hoct_mesh_build(q, (size_t)k, NULL, 0, &o, &m, &err), err);
      good(mg ? "rational cube, merged" : "rational cube", m, 2);
      hoct_mesh_stats rs;
      REQUIRE_OK(hoct_mesh_check(m, &rs, &err), err);
      CHECKF(fabs(rs.volume - 64.0) < 1e-9, "rational cube volume %g", rs.volume);
      CHECK(m->info.split_vertices > 0);
      if (mg) CHECKF(m->npolys == 6 && m->nverts == 8, "rational cube: %zu polygons", m->npolys);
      size_t halves = 0;
      for (size_t v = 0; v < m->nverts; v++) halves += m->verts[v].w == 2;
      if (!mg) CHECK(halves == 4);
      hoct_mesh_free(m);
    }
  }

  /* tetrahedron (0,0,0) (12,0,0) (0,8,0) (0,0,4): three axis faces, the slanted face free
     (normal (2,3,6): no family); the z=0 face cut at (6,4,0), a point of the free edge */
  hoct_xpolygon t[4];
  memset(t, 0, sizeof t);
  hoct_xpoint O = hoct_xpoint_int(0, 0, 0), X = hoct_xpoint_int(12, 0, 0),
              Y = hoct_xpoint_int(0, 8, 0), Z = hoct_xpoint_int(0, 0, 4),
              Mxy = hoct_xpoint_int(6, 4, 0);
  /* z=0, outward -z: counter-clockwise seen from below */
  t[0].plane = (hoct_plane){0, 2, -1};
  t[0].n = 3, t[0].v[0] = O, t[0].v[1] = Y, t[0].v[2] = Mxy;
  t[1].plane = (hoct_plane){0, 2, -1};
  t[1].n = 3, t[1].v[0] = O, t[1].v[1] = Mxy, t[1].v[2] = X;
  t[2].plane = (hoct_plane){0, 1, -1}; /* y=0 */
  t[2].n = 3, t[2].v[0] = O, t[2].v[1] = X, t[2].v[2] = Z;
  t[3].plane = (hoct_plane){0, 0, -1}; /* x=0 */
  t[3].n = 3, t[3].v[0] = O, t[3].v[1] = Z, t[3].v[2] = Y;
  hoct_xpoint ft[1][3] = {{X, Y, Z}};
  for (int mg = 0; mg < 2; mg++) {
    o.merge = mg;
    REQUIRE_OK(hoct_mesh_build(t, 4, (const hoct_xpoint(*)[3])ft, 1, &o, &m, &err), err);
    good(mg ? "tetrahedron with a free face, merged" : "tetrahedron with a free face", m, 2);
    REQUIRE_OK(hoct_mesh_check(m, &s, &err), err);
    CHECKF(fabs(s.volume - 6.0 * 4.0 * 2.0 / 6.0) < 1e-9, "tetra volume %g", s.volume);
    CHECK(m->info.split_vertices == 1);
    /* the free triangle keeps the point of its split edge */
    size_t freep = 0;
    for (size_t p = 0; p < m->npolys; p++)
      if (m->poly_free[p]) {
        freep++;
        /* unmerged: it keeps the split point; merged: that point is a corner nowhere */
        CHECK(m->poly_off[p + 1] - m->poly_off[p] == (mg ? 3u : 4u));
      }
    CHECK(freep == 1);
    if (mg) CHECKF(m->npolys == 4, "merged tetrahedron: %zu polygons", m->npolys);
    hoct_mesh_free(m);
  }

  /* a square frame (a plane region with a hole) on top of a box with a pit: the frame's four
     pieces cannot be one simple polygon; they come out as simple pieces */
  {
    hoct_xpolygon f[32];
    int k = 0;
    /* top z=8 of the box [0,12]x[0,12]x[0,8], with the hole [4,8]^2 */
    f[k++] = rect(2, 8, 1, 0, 12, 0, 4);
    f[k++] = rect(2, 8, 1, 0, 12, 8, 12);
    f[k++] = rect(2, 8, 1, 0, 4, 4, 8);
    f[k++] = rect(2, 8, 1, 8, 12, 4, 8);
    /* the pit: walls facing into the hole, floor at z=4 */
    f[k++] = rect(2, 4, 1, 4, 8, 4, 8);
    f[k++] = rect(0, 4, 1, 4, 8, 4, 8);  /* x=4 wall, outward +x (into the hole) */
    f[k++] = rect(0, 8, -1, 4, 8, 4, 8); /* x=8 wall, outward -x */
    f[k++] = rect(1, 4, 1, 4, 8, 4, 8);  /* y=4: axes (z, x): u = z, v = x */
    f[k++] = rect(1, 8, -1, 4, 8, 4, 8);
    /* fix the wall rectangles: rect(a, c, sg, u0,u1, v0,v1) has u on axis a+1, v on a+2 */
    f[5] = rect(0, 4, 1, 4, 8, 4, 8);  /* u = y in [4,8], v = z in [4,8] */
    f[6] = rect(0, 8, -1, 4, 8, 4, 8);
    f[7] = rect(1, 4, 1, 4, 8, 4, 8);  /* u = z, v = x */
    f[8] = rect(1, 8, -1, 4, 8, 4, 8);
    f[k++] = rect(2, 0, -1, 0, 12, 0, 12);
    f[k++] = rect(0, 0, -1, 0, 12, 0, 8);
    f[k++] = rect(0, 12, 1, 0, 12, 0, 8);
    f[k++] = rect(1, 0, -1, 0, 8, 0, 12);
    f[k++] = rect(1, 12, 1, 0, 8, 0, 12);
    o.merge = 1;
    REQUIRE_OK(hoct_mesh_build(f, (size_t)k, NULL, 0, &o, &m, &err), err);
    good("box with a pit (frame with a hole)", m, 2);
    REQUIRE_OK(hoct_mesh_check(m, &s, &err), err);
    CHECKF(fabs(s.volume - (12.0 * 12 * 8 - 4.0 * 4 * 4) / 8.0) < 1e-9, "pit volume %g",
           s.volume);
    size_t top = 0;
    for (size_t p = 0; p < m->npolys; p++)
      if (m->poly_plane[p].dir == 2 && m->poly_plane[p].d == 8) top++;
    CHECKF(top >= 2, "the frame must come out in at least 2 simple pieces, got %zu", top);
    CHECKF(m->npolys <= 6 + 5 + 1, "box with a pit: %zu polygons", m->npolys);
    hoct_mesh_free(m);
  }

  /* bad input */
  hoct_xpolygon bad = rect(2, 8, 1, 0, 4, 0, 4);
  bad.v[2].x[2] = 7; /* off its plane */
  CHECK(hoct_mesh_build(&bad, 1, NULL, 0, NULL, &m, &err) == HOCT_ERR_ARG && m == NULL);
  CHECK(strstr(err.msg, "plane") != NULL);
  bad = rect(2, 8, 1, 0, 4, 0, 4);
  bad.n = 2;
  CHECK(hoct_mesh_build(&bad, 1, NULL, 0, NULL, &m, &err) == HOCT_ERR_ARG);
  hoct_xpoint deg[1][3] = {{O, X, hoct_xpoint_int(24, 0, 0)}};
  CHECK(hoct_mesh_build(NULL, 0, (const hoct_xpoint(*)[3])deg, 1, NULL, &m, &err) ==
        HOCT_ERR_ARG);
  CHECK(strstr(err.msg, "degenerate") != NULL);
  o.caps = 1;
  o.vol = NULL;
  CHECK(hoct_mesh_build(c, (size_t)n, NULL, 0, &o, &m, &err) == HOCT_ERR_ARG);
  /* empty input: an empty mesh */
  REQUIRE_OK(hoct_mesh_build(NULL, 0, NULL, 0, NULL, &m, &err), err);
  CHECK(m->ntris == 0 && m->nverts == 0);
  hoct_mesh_free(m);
  return hoct_test_done("test_mesh_small");
}
