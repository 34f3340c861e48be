/* test_discmc.c: the generated DiscMC case table, exhaustively: loops, facet planes, outward
 * orientation against the corner signs, no facet in a cell face, regions and creases, the
 * terminal configuration counts, and a closed surface across every pair of face-adjacent
 * cells (all 256 x 256 sign pairs that agree on the shared face, 3 axes), and invariance
 * under the 48 cube symmetries (all but the mirror choice of DE). */
#include <string.h>

#include "hoct/surface.h"
#include "testutil.h"

static void pt(int e, int64_t p[3]) { hoct_discmc_edge_point(e, p); }

static void cross(const int64_t a[3], const int64_t b[3], const int64_t c[3], int64_t n[3]) {
  int64_t u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  int64_t v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  n[0] = u[1] * v[2] - u[2] * v[1];
  n[1] = u[2] * v[0] - u[0] * v[2];
  n[2] = u[0] * v[1] - u[1] * v[0];
}

static int edge_cut(unsigned cs, int e) {
  int a = e / 4, lo = a == 0 ? 1 : 0, hi = a == 2 ? 1 : 2;
  int c0 = (((e & 1)) << lo) | (((e >> 1) & 1) << hi), c1 = c0 | (1 << a);
  return ((cs >> c0) & 1) != ((cs >> c1) & 1);
}

/* directed integer edges, for closedness by cancellation */
typedef struct dedge {
  int64_t a[3], b[3];
} dedge;

static int dedge_match(dedge *e, int n) { /* every edge has a distinct reverse partner */
  int used[512] = {0};
  for (int i = 0; i < n; i++) {
    if (used[i]) continue;
    int found = 0;
    for (int j = 0; j < n && !found; j++) {
      if (j == i || used[j]) continue;
      if (!memcmp(e[i].a, e[j].b, sizeof e[i].a) && !memcmp(e[i].b, e[j].a, sizeof e[i].b))
        used[i] = used[j] = found = 1;
    }
    if (!found) return 0;
  }
  return 1;
}

/* The inside part of each cell face from the corner signs alone, as polygons oriented
 * counter-clockwise around the face's outward normal: each maximal run of consecutive inside
 * corners, closed by the midpoints before and after it (sep_in); the whole face when all four
 * are inside. Returns the number of polygons written (each up to 6 points). */
static int face_inside_polygons(unsigned cs, int64_t poly[12][6][3], int len[12]) {
  int np = 0;
  for (int f = 0; f < 6; f++) {
    int a = f / 2, side = f % 2, b = (a + 1) % 3, c = (a + 2) % 3;
    static const int cyc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    int q[4], in[4], nin = 0;
    for (int i = 0; i < 4; i++) {
      q[i] = (side << a) | (cyc[i][0] << b) | (cyc[i][1] << c);
      in[i] = (cs >> q[i]) & 1;
      nin += in[i];
    }
    for (int i = 0; i < 4; i++) {
      int n = 0;
      if (nin == 4) {
        if (i) break;
        for (int k = 0; k < 4; k++, n++)
          for (int x = 0; x < 3; x++) poly[np][n][x] = 2 * ((q[k] >> x) & 1);
      } else {
        if (!in[i] || in[(i + 3) % 4]) continue;
        int qa = q[(i + 3) % 4], qb = q[i];
        for (int x = 0; x < 3; x++) poly[np][n][x] = ((qa >> x) & 1) + ((qb >> x) & 1);
        n++;
        int j = i;
        for (;;) {
          for (int x = 0; x < 3; x++) poly[np][n][x] = 2 * ((q[j] >> x) & 1);
          n++;
          if (!in[(j + 1) % 4]) break;
          j = (j + 1) % 4;
        }
        qa = q[j], qb = q[(j + 1) % 4];
        for (int x = 0; x < 3; x++) poly[np][n][x] = ((qa >> x) & 1) + ((qb >> x) & 1);
        n++;
      }
      /* orient around the outward normal N = +-e_a (Newell's sum, exact) */
      int64_t nrm = 0;
      for (int k = 0; k < n; k++) {
        const int64_t *p0 = poly[np][k], *p1 = poly[np][(k + 1) % n];
        nrm += p0[b] * p1[c] - p1[b] * p0[c];
      }
      if ((nrm > 0) != (side == 1)) {
        for (int k = 0; k < n / 2; k++) {
          int64_t t[3];
          memcpy(t, poly[np][k], sizeof t);
          memcpy(poly[np][k], poly[np][n - 1 - k], sizeof t);
          memcpy(poly[np][n - 1 - k], t, sizeof t);
        }
      }
      len[np++] = n;
    }
  }
  return np;
}

static int64_t det3(const int64_t a[3], const int64_t b[3], const int64_t c[3]) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

static void test_cases(int counts[HOCT_CONFIG_COUNT]) {
  for (unsigned cs = 0; cs < 256; cs++) {
    const hoct_discmc_case *C = hoct_discmc_case_get(cs);
    counts[C->node.config]++;
    int ncut = 0;
    for (int e = 0; e < 12; e++) ncut += edge_cut(cs, e);
    if (cs == 0 || cs == 255) {
      CHECKF(C->nfacets == 0 && C->nloops == 0 && C->node.config == HOCT_CONFIG_NONE, "case %u", cs);
      continue;
    }
    CHECKF(C->node.config != HOCT_CONFIG_NONE, "case %u has no configuration", cs);
    /* loops: every cut edge exactly once, consecutive vertices on a common cell face */
    int seen[12] = {0}, total = 0;
    for (int L = 0; L < C->nloops; L++) {
      for (int i = 0; i < C->loop_len[L]; i++) {
        int e = C->loops[L][i], e2 = C->loops[L][(i + 1) % C->loop_len[L]];
        seen[e]++;
        total++;
        int64_t p[3], q[3];
        pt(e, p);
        pt(e2, q);
        int common = 0;
        for (int k = 0; k < 3; k++)
          common |= p[k] == q[k] && (p[k] == 0 || p[k] == 2);
        CHECKF(common, "case %u loop %d: step %d-%d leaves the cell faces", cs, L, e, e2);
      }
    }
    CHECKF(total == ncut, "case %u: loops hold %d vertices, %d edges are cut", cs, total, ncut);
    for (int e = 0; e < 12; e++)
      CHECKF(seen[e] == edge_cut(cs, e), "case %u edge %d in loops %d times", cs, e, seen[e]);
    /* facets: planes, orientation, not in a cell face */
    dedge edges[256];
    int ne = 0;
    int64_t vol6 = 0;
    for (int t = 0; t < C->nfacets; t++) {
      const hoct_discmc_facet *F = &C->facets[t];
      int64_t P[3][3], n[3];
      for (int v = 0; v < 3; v++) {
        CHECKF(edge_cut(cs, F->e[v]), "case %u facet %d on an uncut edge", cs, t);
        pt(F->e[v], P[v]);
      }
      cross(P[0], P[1], P[2], n);
      int sign, dir = hoct_dir_of(n, &sign);
      CHECKF(dir >= 0, "case %u facet %d: normal (%lld,%lld,%lld) outside the 13 families", cs,
             t, (long long)n[0], (long long)n[1], (long long)n[2]);
      for (int k = 0; k < 3; k++)
        CHECKF(!(P[0][k] == P[1][k] && P[1][k] == P[2][k] && (P[0][k] == 0 || P[0][k] == 2)),
               "case %u facet %d lies in a cell face", cs, t);
      CHECKF(F->region < C->nregions, "case %u facet %d region", cs, t);
      const hoct_plane *pl = &C->node.planes[F->region];
      int u[3];
      hoct_dir_vector(pl->dir, u);
      CHECKF(dir == pl->dir && sign == pl->sign && u[0] * P[0][0] + u[1] * P[0][1] + u[2] * P[0][2] == pl->d,
             "case %u facet %d is not on its region's plane", cs, t);
      for (int v = 0; v < 3 && ne < 256; v++, ne++) {
        memcpy(edges[ne].a, P[v], sizeof edges[ne].a);
        memcpy(edges[ne].b, P[(v + 1) % 3], sizeof edges[ne].b);
      }
      vol6 += det3(P[0], P[1], P[2]);
    }
    /* outward orientation against the corner signs: the facets plus the inside parts of the
     * cell faces (from the signs alone) must close up, and enclose a positive volume */
    int64_t fp[12][6][3];
    int flen[12];
    int nf = face_inside_polygons(cs, fp, flen);
    for (int i = 0; i < nf; i++) {
      for (int k = 1; k + 1 < flen[i]; k++) vol6 += det3(fp[i][0], fp[i][k], fp[i][k + 1]);
      for (int k = 0; k < flen[i] && ne < 256; k++, ne++) {
        memcpy(edges[ne].a, fp[i][k], sizeof edges[ne].a);
        memcpy(edges[ne].b, fp[i][(k + 1) % flen[i]], sizeof edges[ne].b);
      }
    }
    /* the cell edges between corners cancel with the neighbouring face; the polygons of the
     * faces are split at the midpoints, so runs must be split consistently: split every face
     * polygon edge corner-to-corner at its midpoint first */
    dedge split[512];
    int ns = 0;
    for (int i = 0; i < ne; i++) {
      int corner_edge = 1;
      for (int k = 0; k < 3; k++)
        corner_edge &= (edges[i].a[k] % 2 == 0) && (edges[i].b[k] % 2 == 0);
      if (corner_edge) {
        int64_t m[3];
        for (int k = 0; k < 3; k++) m[k] = (edges[i].a[k] + edges[i].b[k]) / 2;
        split[ns] = edges[i];
        memcpy(split[ns].b, m, sizeof m);
        ns++;
        memcpy(split[ns].a, m, sizeof m);
        memcpy(split[ns].b, edges[i].b, sizeof m);
        ns++;
      } else {
        split[ns++] = edges[i];
      }
    }
    CHECKF(dedge_match(split, ns), "case %u: facets do not close up with the inside faces "
                                   "(wrong orientation or a hole)", cs);
    CHECKF(vol6 > 0, "case %u: inside volume %lld/6 is not positive", cs, (long long)vol6);
    /* regions: one plane each, all distinct; creases on shared facet edges with the right bit */
    CHECKF(C->nregions == hoct_config_planes(C->node.config), "case %u: %d regions for %s", cs,
           C->nregions, hoct_config_name(C->node.config));
    for (int r = 0; r < C->nregions; r++)
      for (int s = r + 1; s < C->nregions; s++)
        CHECKF(hoct_plane_cmp(&C->node.planes[r], &C->node.planes[s]) != 0, "case %u: planes %d %d equal", cs, r, s);
    int pairs[HOCT_SURFACE_MAX_CREASES][2];
    int nc = hoct_config_creases(C->node.config, pairs);
    CHECKF(C->ncreases == nc, "case %u: %d creases", cs, C->ncreases);
    for (int c = 0; c < nc && c < C->ncreases; c++) {
      const hoct_discmc_crease *K = &C->creases[c];
      CHECKF(K->a == pairs[c][0] && K->b == pairs[c][1], "case %u crease %d pair", cs, c);
      CHECKF(((C->node.unions >> c) & 1) == K->is_union, "case %u crease %d bit", cs, c);
      /* a facet of b off the crease line lies inside (intersection) or outside (union) of a */
      int64_t A[3], B[3];
      pt(K->e0, A);
      pt(K->e1, B);
      int tested = 0;
      for (int t = 0; t < C->nfacets; t++) {
        if (C->facets[t].region != K->b) continue;
        for (int v = 0; v < 3; v++) {
          int64_t Q[3], n[3];
          pt(C->facets[t].e[v], Q);
          cross(A, B, Q, n);
          if (!n[0] && !n[1] && !n[2]) continue;
          const hoct_plane *pa = &C->node.planes[K->a];
          int u[3];
          hoct_dir_vector(pa->dir, u);
          int64_t f = pa->sign * (u[0] * Q[0] + u[1] * Q[1] + u[2] * Q[2] - pa->d);
          CHECKF(f != 0 && (f > 0) == (K->is_union != 0), "case %u crease %d side", cs, c);
          tested++;
        }
      }
      CHECKF(tested > 0, "case %u crease %d untested", cs, c);
    }
    /* plane order of the node */
    const hoct_plane *P = C->node.planes;
    switch (C->node.config) {
      case HOCT_CONFIG_E: CHECK(hoct_plane_cmp(&P[0], &P[1]) < 0); break;
      case HOCT_CONFIG_DE:
      case HOCT_CONFIG_BSTAR: CHECK(hoct_plane_cmp(&P[1], &P[2]) < 0); break;
      case HOCT_CONFIG_T:
        CHECK(hoct_plane_cmp(&P[1], &P[2]) < 0 && hoct_plane_cmp(&P[2], &P[3]) < 0);
        CHECKF(__builtin_popcount(cs) == 5, "T case %u has %d inside corners", cs, __builtin_popcount(cs));
        break;
      case HOCT_CONFIG_B2:
      case HOCT_CONFIG_B3:
      case HOCT_CONFIG_B4:
        for (int i = 0; i + 1 < hoct_config_planes(C->node.config); i++)
          CHECK(hoct_plane_cmp(&P[i], &P[i + 1]) < 0);
        CHECKF(C->nloops == hoct_config_planes(C->node.config), "case %u", cs);
        break;
      default: break;
    }
  }
}

/* 1 when edges e0-e1 are consecutive in a loop of the case */
static int loop_step(const hoct_discmc_case *C, int e0, int e1) {
  for (int L = 0; L < C->nloops; L++)
    for (int i = 0; i < C->loop_len[L]; i++) {
      int x = C->loops[L][i], y = C->loops[L][(i + 1) % C->loop_len[L]];
      if ((x == e0 && y == e1) || (x == e1 && y == e0)) return 1;
    }
  return 0;
}

/* facet edges of a case lying in the plane X_axis = at, translated by off along the axis:
 * loop steps (the surface's boundary on the face) to seg, diagonals lying in the face
 * (only T has them, see docs/surface.md) to chord */
static void face_edges(unsigned cs, int axis, int64_t at, int64_t off, dedge *seg, int *nseg,
                       dedge *chord, int *nchord) {
  const hoct_discmc_case *C = hoct_discmc_case_get(cs);
  for (int t = 0; t < C->nfacets; t++) {
    int64_t P[3][3];
    for (int v = 0; v < 3; v++) {
      pt(C->facets[t].e[v], P[v]);
      P[v][axis] += off;
    }
    for (int v = 0; v < 3; v++) {
      const int64_t *a = P[v], *b = P[(v + 1) % 3];
      if (a[axis] != at || b[axis] != at) continue;
      int step = loop_step(C, C->facets[t].e[v], C->facets[t].e[(v + 1) % 3]);
      dedge *d = step ? &seg[(*nseg)++] : &chord[(*nchord)++];
      memcpy(d->a, a, sizeof d->a);
      memcpy(d->b, b, sizeof d->b);
    }
  }
}

static void test_neighbours(void) {
  long pairs = 0, bad = 0, touching = 0;
  for (int axis = 0; axis < 3; axis++) {
    for (unsigned ca = 0; ca < 256; ca++) {
      for (unsigned cb = 0; cb < 256; cb++) {
        int agree = 1;
        for (int c = 0; c < 8 && agree; c++)
          if ((c >> axis) & 1) agree = ((ca >> c) & 1) == ((cb >> (c & ~(1 << axis))) & 1);
        if (!agree) continue;
        pairs++;
        dedge seg[64], chord[2][16];
        int ns = 0, nch[2] = {0, 0};
        face_edges(ca, axis, 2, 0, seg, &ns, chord[0], &nch[0]);
        int na = ns;
        face_edges(cb, axis, 2, 2, seg, &ns, chord[1], &nch[1]);
        /* the shared face's boundary segments must cancel exactly: same segments, opposite
         * directions */
        if (!dedge_match(seg, ns) || 2 * na != ns) {
          if (bad < 10)
            fprintf(stderr, "axis %d cases %u | %u: %d and %d face segments do not match\n",
                    axis, ca, cb, na, ns - na);
          bad++;
        }
        /* diagonals in the face: each cancels inside its own cell (two facets), checked per
         * case; when both cells have one on the same line, four facets meet there */
        for (int i = 0; i < nch[0]; i++)
          for (int j = 0; j < nch[1]; j++)
            if (!memcmp(chord[0][i].a, chord[1][j].b, sizeof chord[0][i].a) &&
                !memcmp(chord[0][i].b, chord[1][j].a, sizeof chord[0][i].b)) {
              touching++;
              CHECKF(hoct_discmc_case_get(ca)->node.config == HOCT_CONFIG_T &&
                         hoct_discmc_case_get(cb)->node.config == HOCT_CONFIG_T,
                     "cases %u | %u touch along a line", ca, cb);
            }
      }
    }
  }
  CHECKF(pairs == 3 * 256 * 16, "%ld pairs", pairs);
  CHECKF(bad == 0, "%ld of %ld neighbour pairs open on the shared face", bad, pairs);
  /* T meets a face along a diagonal; a mirrored T across that face shares the line: each of
   * the 24 T cases has one mirror partner, and each pair is counted once (per its axis) */
  /* each line is met twice: both facets of each cell run along it, once each way */
  printf("neighbour pairs: %ld, touching along a line (T | mirrored T): %ld\n", pairs,
         touching / 2);
  CHECKF(touching == 24, "%ld T | T pairs touch along a line, expected 12", touching / 2);
}

/* The table's facets of case cs mapped by a cube symmetry: X'[a] = X[perm[a]], reflected
 * (2 - X') on the axes in flip; orientation kept (triangles reversed when the map reverses
 * it). Returns the facet count. */
static int mapped_triangles(unsigned cs, const int perm[3], int flip, hoct_xpolygon *out) {
  const hoct_discmc_case *C = hoct_discmc_case_get(cs);
  int par = (perm[0] > perm[1]) + (perm[0] > perm[2]) + (perm[1] > perm[2]);
  int reverses = (par + __builtin_popcount((unsigned)flip)) & 1;
  for (int t = 0; t < C->nfacets; t++) {
    int64_t P[3][3], q[3];
    for (int v = 0; v < 3; v++) {
      pt(C->facets[t].e[reverses && v ? 3 - v : v], q);
      for (int a = 0; a < 3; a++) P[v][a] = ((flip >> a) & 1) ? 2 - q[perm[a]] : q[perm[a]];
    }
    int64_t n[3];
    cross(P[0], P[1], P[2], n);
    int sign, dir = hoct_dir_of(n, &sign), u[3];
    hoct_dir_vector(dir, u);
    out[t].plane.dir = (uint8_t)dir;
    out[t].plane.sign = (int8_t)sign;
    out[t].plane.d = u[0] * P[0][0] + u[1] * P[0][1] + u[2] * P[0][2];
    out[t].n = 3;
    for (int v = 0; v < 3; v++) out[t].v[v] = hoct_xpoint_int(P[v][0], P[v][1], P[v][2]);
  }
  return C->nfacets;
}

/* sep_in depends on nothing but the signs, so the surface of a case mapped by any of the 48
 * cube symmetries is the surface of the mapped case, except where the rule has to choose
 * between mirror images: the DE (skewed hexagon) has two 3-plane splits, swapped by the
 * symmetries that fix its case, so every DE case is asymmetric under 24 of the 48 */
static void test_symmetry(void) {
  static const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  static const int ident[3] = {0, 1, 2};
  int asym[HOCT_CONFIG_COUNT] = {0};
  for (unsigned cs = 1; cs < 255; cs++) {
    for (int p = 0; p < 6; p++) {
      for (int f = 0; f < 8; f++) {
        unsigned img = 0;
        for (int c = 0; c < 8; c++) {
          if (!((cs >> c) & 1)) continue;
          int r = 0;
          for (int a = 0; a < 3; a++) r |= (((c >> perms[p][a]) & 1) ^ ((f >> a) & 1)) << a;
          img |= 1u << r;
        }
        hoct_xpolygon A[HOCT_DISCMC_MAX_FACETS], B[HOCT_DISCMC_MAX_FACETS];
        int na = mapped_triangles(cs, perms[p], f, A), nb = mapped_triangles(img, ident, 0, B);
        int same = 0;
        hoct_error err;
        REQUIRE_OK(hoct_xpolygons_same(A, (size_t)na, B, (size_t)nb, &same, &err), err);
        CHECKF(hoct_discmc_case_get(img)->node.config == hoct_discmc_case_get(cs)->node.config,
               "case %u and its image %u differ in configuration", cs, img);
        if (!same) asym[hoct_discmc_case_get(cs)->node.config]++;
      }
    }
  }
  for (int k = 0; k < HOCT_CONFIG_COUNT; k++)
    CHECKF(asym[k] == (k == HOCT_CONFIG_DE ? 24 * 24 : 0), "%s: %d asymmetric (case, symmetry)"
           " pairs", hoct_config_name(k), asym[k]);
}

int main(void) {
  int counts[HOCT_CONFIG_COUNT] = {0};
  test_cases(counts);
  /* research.md 2.2, sep_in: F 54, E 60, DE 24, B2 58, B3 8, B4 2, B* 24, T 24 (+ 2 empty) */
  static const int expect[HOCT_CONFIG_COUNT] = {2, 54, 60, 24, 58, 8, 2, 24, 24};
  for (int k = 0; k < HOCT_CONFIG_COUNT; k++)
    CHECKF(counts[k] == expect[k], "%s: %d cases, expected %d", hoct_config_name(k), counts[k],
           expect[k]);
  int unions[2] = {0, 0};
  for (unsigned cs = 0; cs < 256; cs++) {
    const hoct_discmc_case *C = hoct_discmc_case_get(cs);
    if (C->node.config == HOCT_CONFIG_E) unions[C->node.unions & 1]++;
  }
  /* research.md 2.3: E is an intersection in 24 cells and a union in 36 */
  CHECKF(unions[0] == 24 && unions[1] == 36, "E: %d intersections, %d unions", unions[0], unions[1]);
  test_neighbours();
  test_symmetry();
  /* the case index */
  double v[8];
  for (int c = 0; c < 8; c++) v[c] = c;
  CHECK(hoct_discmc_case_index(v, 4.0) == 0xF0);
  CHECK(hoct_discmc_case_index(v, 0.0) == 0xFF);
  return hoct_test_done("test_discmc");
}
