/* test_surface_rebuild.c: the exact rebuild of terminal surface nodes. For every case, the
 * rebuild from the stored (configuration, planes, crease bits) on the unit cell equals the
 * table's facets exactly (same point set, plane by plane); on boxes of 2 and 4 cells, and moved
 * away from the origin, it equals the scaled facets and is closed against the box boundary;
 * a parent's surface cut into its 8 children is each child's rebuild; and the comparison
 * itself tells different surfaces apart. */
#include <string.h>

#include "hoct/surface.h"
#include "testutil.h"

/* the table's facets of a case, scaled by s and moved by lo, as exact triangles */
static int case_triangles(unsigned cs, int64_t s, const int64_t lo[3], hoct_xpolygon *out) {
  const hoct_discmc_case *C = hoct_discmc_case_get(cs);
  for (int t = 0; t < C->nfacets; t++) {
    hoct_xpolygon *p = &out[t];
    memset(p, 0, sizeof *p);
    p->plane = C->node.planes[C->facets[t].region];
    p->plane.d *= s;
    p->plane = hoct_plane_translate(p->plane, lo);
    p->n = 3;
    for (int v = 0; v < 3; v++) {
      int64_t q[3];
      hoct_discmc_edge_point(C->facets[t].e[v], q);
      p->v[v] = hoct_xpoint_int(lo[0] + s * q[0], lo[1] + s * q[1], lo[2] + s * q[2]);
    }
  }
  return C->nfacets;
}

static hoct_surface_node scaled_node(const hoct_surface_node *n, int64_t s, const int64_t lo[3]) {
  hoct_surface_node m = *n;
  for (int i = 0; i < hoct_config_planes(n->config); i++) {
    m.planes[i].d *= s;
    m.planes[i] = hoct_plane_translate(m.planes[i], lo);
  }
  return m;
}

static void test_all_cases(void) {
  static const int64_t sizes[] = {1, 2, 4};
  static const int64_t offsets[2][3] = {{0, 0, 0}, {6, -10, 14}};
  int checked = 0, max_verts = 0;
  for (unsigned cs = 1; cs < 255; cs++) {
    const hoct_discmc_case *C = hoct_discmc_case_get(cs);
    for (int si = 0; si < 3; si++) {
      for (int oi = 0; oi < 2; oi++) {
        int64_t s = sizes[si];
        const int64_t *lo = offsets[oi];
        hoct_surface_node node = scaled_node(&C->node, s, lo);
        hoct_xpolygon rebuilt[HOCT_SURFACE_MAX_PLANES], tris[HOCT_DISCMC_MAX_FACETS];
        int nr = -1;
        hoct_error err;
        hoct_status st = hoct_surface_rebuild(&node, lo, s, rebuilt, &nr, &err);
        CHECKF(st == HOCT_OK, "case %u: %s", cs, err.msg);
        if (st != HOCT_OK) continue;
        CHECKF(nr == hoct_config_planes(C->node.config), "case %u s %lld: %d patches for %s",
               cs, (long long)s, nr, hoct_config_name(C->node.config));
        for (int i = 0; i < nr; i++) {
          CHECKF(hoct_plane_cmp(&rebuilt[i].plane, &node.planes[i]) == 0, "case %u patch %d", cs, i);
          if (rebuilt[i].n > max_verts) max_verts = rebuilt[i].n;
          /* every vertex inside the box and on its plane */
          int u[3];
          hoct_dir_vector(rebuilt[i].plane.dir, u);
          for (int k = 0; k < rebuilt[i].n; k++) {
            const hoct_xpoint *v = &rebuilt[i].v[k];
            CHECK(v->w > 0);
            CHECK(u[0] * v->x[0] + u[1] * v->x[1] + u[2] * v->x[2] == rebuilt[i].plane.d * v->w);
            for (int a = 0; a < 3; a++)
              CHECK(v->x[a] >= lo[a] * v->w && v->x[a] <= (lo[a] + 2 * s) * v->w);
          }
        }
        int nt = case_triangles(cs, s, lo, tris);
        int same = 0;
        st = hoct_xpolygons_same(rebuilt, (size_t)nr, tris, (size_t)nt, &same, &err);
        CHECKF(st == HOCT_OK && same, "case %u (%s) s %lld at (%lld,%lld,%lld): rebuild differs "
               "from the table's facets", cs, hoct_config_name(C->node.config), (long long)s,
               (long long)lo[0], (long long)lo[1], (long long)lo[2]);
        size_t open = 99;
        st = hoct_xpolygons_open_edges(rebuilt, (size_t)nr, lo, s, &open, &err);
        CHECKF(st == HOCT_OK && open == 0, "case %u s %lld: %zu open edges inside the box", cs,
               (long long)s, open);
        checked++;
      }
    }
  }
  CHECKF(checked == 254 * 6, "%d rebuilds checked", checked);
  printf("rebuilds checked: %d, largest patch: %d vertices\n", checked, max_verts);
}

/* the comparison must tell surfaces apart: a missing facet, a flipped one, a moved one */
static void test_compare_detects(void) {
  hoct_xpolygon tris[HOCT_DISCMC_MAX_FACETS], rebuilt[HOCT_SURFACE_MAX_PLANES];
  int64_t lo[3] = {0, 0, 0};
  hoct_error err;
  int nr, same, wrong = 0;
  for (unsigned cs = 1; cs < 255; cs++) {
    const hoct_discmc_case *C = hoct_discmc_case_get(cs);
    REQUIRE_OK(hoct_surface_rebuild(&C->node, lo, 1, rebuilt, &nr, &err), err);
    int nt = case_triangles(cs, 1, lo, tris);
    REQUIRE_OK(hoct_xpolygons_same(rebuilt, (size_t)nr, tris, (size_t)nt - 1, &same, &err), err);
    wrong += same;
    hoct_xpolygon flipped = tris[0];
    flipped.v[1] = tris[0].v[2];
    flipped.v[2] = tris[0].v[1];
    hoct_xpolygon keep = tris[0];
    tris[0] = flipped;
    REQUIRE_OK(hoct_xpolygons_same(rebuilt, (size_t)nr, tris, (size_t)nt, &same, &err), err);
    wrong += same;
    tris[0] = keep;
    /* the other crease bit: a different surface (or an empty patch) */
    if (hoct_config_creases(C->node.config, NULL) > 0) {
      hoct_surface_node n = C->node;
      n.unions ^= 1;
      hoct_xpolygon other[HOCT_SURFACE_MAX_PLANES];
      int no;
      REQUIRE_OK(hoct_surface_rebuild(&n, lo, 1, other, &no, &err), err);
      REQUIRE_OK(hoct_xpolygons_same(other, (size_t)no, tris, (size_t)nt, &same, &err), err);
      wrong += same;
    }
  }
  CHECKF(wrong == 0, "%d altered surfaces compared equal", wrong);
}

/* The parent's surface cut into its 8 children (hoct_xpolygon_clip_box): together the pieces
 * are the parent's surface, each child's pieces are closed against the child's box, and they
 * equal the rebuild of the same node in the child's box. */
static void test_children(void) {
  static const int64_t sizes[] = {2, 4};
  int checked = 0, shared_face = 0;
  for (unsigned cs = 1; cs < 255; cs++) {
    const hoct_discmc_case *C = hoct_discmc_case_get(cs);
    for (int si = 0; si < 2; si++) {
      int64_t s = sizes[si], half = s / 2;
      int64_t lo[3] = {4, 8, -12};
      hoct_surface_node node = scaled_node(&C->node, s, lo);
      hoct_xpolygon parent[HOCT_SURFACE_MAX_PLANES], pieces[8 * HOCT_SURFACE_MAX_PLANES];
      int np, total = 0;
      hoct_error err;
      REQUIRE_OK(hoct_surface_rebuild(&node, lo, s, parent, &np, &err), err);
      for (int ch = 0; ch < 8; ch++) {
        int64_t clo[3];
        for (int a = 0; a < 3; a++) clo[a] = lo[a] + ((ch >> a) & 1) * 2 * half;
        int first = total;
        for (int i = 0; i < np; i++) {
          int r = hoct_xpolygon_clip_box(&parent[i], clo, half, &pieces[total]);
          CHECKF(r >= 0, "case %u child %d: clip failed", cs, ch);
          if (r == 1) total++;
        }
        /* an axis plane of the scaled configuration can lie on the face between two children
         * (d = 1 scaled by 2): both children then hold it; for the union below it counts in
         * the lower child only */
        int kept = total;
        size_t open = 99;
        REQUIRE_OK(hoct_xpolygons_open_edges(pieces + first, (size_t)(total - first), clo, half,
                                             &open, &err), err);
        CHECKF(open == 0, "case %u s %lld child %d: %zu open edges", cs, (long long)s, ch, open);
        hoct_xpolygon own[HOCT_SURFACE_MAX_PLANES];
        int no, same = 0;
        REQUIRE_OK(hoct_surface_rebuild(&node, clo, half, own, &no, &err), err);
        REQUIRE_OK(hoct_xpolygons_same(own, (size_t)no, pieces + first, (size_t)(total - first),
                                       &same, &err), err);
        CHECKF(same, "case %u s %lld child %d: clipped parent differs from the child's rebuild",
               cs, (long long)s, ch);
        for (int i = first; i < kept; i++) {
          const hoct_plane *pl = &pieces[i].plane;
          if (pl->dir < 3 && pl->d == clo[pl->dir] && clo[pl->dir] > lo[pl->dir]) {
            pieces[i] = pieces[--kept];
            i--;
            shared_face++;
          }
        }
        total = kept;
      }
      int same = 0;
      REQUIRE_OK(hoct_xpolygons_same(parent, (size_t)np, pieces, (size_t)total, &same, &err), err);
      CHECKF(same, "case %u s %lld: the children's pieces do not make up the parent", cs,
             (long long)s);
      checked++;
    }
  }
  CHECK(checked == 2 * 254);
  printf("children: %d parents cut, %d pieces on a face between children\n", checked,
         shared_face);
  CHECK(shared_face > 0);
  /* a polygon wholly outside a box gives nothing; a bad polygon is refused */
  hoct_xpolygon out[1], tri;
  memset(&tri, 0, sizeof tri);
  tri.n = 3;
  tri.v[0] = hoct_xpoint_int(1, 0, 0);
  tri.v[1] = hoct_xpoint_int(0, 1, 0);
  tri.v[2] = hoct_xpoint_int(0, 0, 1);
  tri.plane.dir = 9, tri.plane.d = 1, tri.plane.sign = 1;
  int64_t far[3] = {10, 10, 10}, org[3] = {0, 0, 0};
  CHECK(hoct_xpolygon_clip_box(&tri, far, 1, out) == 0);
  CHECK(hoct_xpolygon_clip_box(&tri, org, 1, out) == 1 && out[0].n == 3);
  tri.n = 2;
  CHECK(hoct_xpolygon_clip_box(&tri, org, 1, out) == -1);
}

static void test_errors(void) {
  hoct_surface_node n;
  memset(&n, 0, sizeof n);
  hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES];
  int count;
  int64_t lo[3] = {0, 0, 0}, odd[3] = {1, 0, 0};
  hoct_error err;
  CHECK(hoct_surface_rebuild(&n, lo, 1, out, &count, &err) == HOCT_ERR_ARG);
  n = hoct_discmc_case_get(1)->node;
  CHECK(hoct_surface_rebuild(&n, lo, 0, out, &count, &err) == HOCT_ERR_ARG);
  CHECK(hoct_surface_rebuild(&n, odd, 1, out, &count, &err) == HOCT_ERR_ARG);
  n.planes[0].dir = 13;
  CHECK(hoct_surface_rebuild(&n, lo, 1, out, &count, &err) == HOCT_ERR_ARG);
  n = hoct_discmc_case_get(1)->node;
  n.planes[0].sign = 0;
  CHECK(hoct_surface_rebuild(&n, lo, 1, out, &count, &err) == HOCT_ERR_ARG);
  /* a plane that misses the box gives no patch */
  n = hoct_discmc_case_get(1)->node;
  n.planes[0].d += 100;
  CHECK(hoct_surface_rebuild(&n, lo, 1, out, &count, &err) == HOCT_OK && count == 0);
  CHECK(strcmp(hoct_config_name(HOCT_CONFIG_BSTAR), "B*") == 0);
  CHECK(hoct_config_planes(HOCT_CONFIG_T) == 4 && hoct_config_creases(HOCT_CONFIG_T, NULL) == 3);
}

/* Known polygons: in a box of 4 cells ([0, 8]^3 doubled) the plane x + y + z = 3 is the corner
 * triangle and x + y + z = 12 the mid hexagon; an E whose crease meets the box at half-integer
 * points gives exact vertices with denominator 2. */
static void test_known_polygon(void) {
  hoct_surface_node n;
  memset(&n, 0, sizeof n);
  n.config = HOCT_CONFIG_F;
  n.planes[0].dir = 9;
  n.planes[0].d = 3;
  n.planes[0].sign = 1;
  int64_t lo[3] = {0, 0, 0};
  hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES];
  int count;
  hoct_error err;
  REQUIRE_OK(hoct_surface_rebuild(&n, lo, 4, out, &count, &err), err);
  CHECK(count == 1 && out[0].n == 3);
  /* the mid hexagon: x + y + z = 12 in [0, 8]^3 */
  n.planes[0].d = 12;
  REQUIRE_OK(hoct_surface_rebuild(&n, lo, 4, out, &count, &err), err);
  CHECK(count == 1 && out[0].n == 6);
  /* E: x - y = 0 and x + y + z = 3 in [0, 2]^3 meet along x = y, z = 3 - 2x, which leaves
   * the box at (3/2, 3/2, 0) and (1/2, 1/2, 2) */
  n.config = HOCT_CONFIG_E;
  n.planes[0].dir = 4; /* (1,-1,0) */
  n.planes[0].d = 0;
  n.planes[0].sign = 1;
  n.planes[1].dir = 9; /* (1,1,1) */
  n.planes[1].d = 3;
  n.planes[1].sign = 1;
  n.unions = 0;
  REQUIRE_OK(hoct_surface_rebuild(&n, lo, 1, out, &count, &err), err);
  int has_fraction = 0;
  hoct_xpoint half = {{3, 3, 0}, 2};
  for (int i = 0; i < count; i++)
    for (int k = 0; k < out[i].n; k++) has_fraction += hoct_xpoint_eq(&out[i].v[k], &half);
  CHECKF(count == 2 && has_fraction == 2, "%d patches, (3/2,3/2,0) in %d", count, has_fraction);
}

int main(void) {
  test_all_cases();
  test_compare_detects();
  test_children();
  test_errors();
  test_known_polygon();
  return hoct_test_done("test_surface_rebuild");
}
