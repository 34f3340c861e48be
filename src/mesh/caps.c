/* Step 1 of hoct_mesh_build: the caps. On each of the six faces of the volume box, marching
 * squares over that face's samples: every square gives the convex pieces of its inside region
 * (v >= iso), vertices at samples and edge midpoints; an ambiguous square gives two corner
 * triangles (sep_in), so the pieces' outer edges are the surface's own border edges,
 * reversed. */
#include <stdlib.h>
#include <string.h>

#include "mesh/build_internal.h"

typedef struct xpvec {
  hoct_xpolygon *a;
  size_t n, cap;
} xpvec;

static int xp_push(xpvec *v, const hoct_xpolygon *p) {
  hoct_xpolygon *a = util_grow(v->a, &v->cap, v->n + 1, sizeof *a, 256);
  if (!a) return 0;
  v->a = a;
  v->a[v->n++] = *p;
  return 1;
}

/* appends the midpoint of square corners i and j, or corner i, to polygon P */
static void add_mid(hoct_xpolygon *P, int64_t q[4][3], int i, int j) {
  hoct_xpoint *pt = &P->v[P->n++];
  for (int k = 0; k < 3; k++) pt->x[k] = (q[i][k] + q[j][k]) / 2;
  pt->w = 1;
}

static void add_corner(hoct_xpolygon *P, int64_t q[4][3], int i) {
  hoct_xpoint *pt = &P->v[P->n++];
  for (int k = 0; k < 3; k++) pt->x[k] = q[i][k];
  pt->w = 1;
}

static int make_caps(const hoct_volume *vol, double iso, xpvec *out) {
  for (int a = 0; a < 3; a++) {
    int b = (a + 1) % 3, c = (a + 2) % 3;
    for (int side = 0; side < 2; side++) {
      int64_t fa = side ? vol->dims[a] - 1 : 0;
      for (int64_t jc = 0; jc + 1 < vol->dims[c]; jc++)
        for (int64_t jb = 0; jb + 1 < vol->dims[b]; jb++) {
          /* corners counter-clockwise in (b, c), i.e. seen from +a */
          int64_t q[4][3];
          int in[4], nin = 0;
          static const int ob[4] = {0, 1, 1, 0}, oc[4] = {0, 0, 1, 1};
          for (int i = 0; i < 4; i++) {
            int64_t idx[3];
            idx[a] = fa;
            idx[b] = jb + ob[i];
            idx[c] = jc + oc[i];
            in[i] = hoct_volume_get(vol, idx[0], idx[1], idx[2]) >= iso;
            nin += in[i];
            for (int k = 0; k < 3; k++) q[i][k] = 2 * idx[k];
          }
          if (nin == 0) continue;
          hoct_xpolygon p[2];
          int np = 0;
          for (int t = 0; t < 2; t++) {
            memset(&p[t], 0, sizeof p[t]);
            p[t].plane.dir = (uint8_t)a;
            p[t].plane.d = 2 * fa;
            p[t].plane.sign = side ? 1 : -1;
          }
          if (nin == 2 && in[0] == in[2]) {
            /* ambiguous square, sep_in: each inside corner is cut off on its own */
            for (int i = 0; i < 4; i++) {
              if (!in[i]) continue;
              hoct_xpolygon *P = &p[np++];
              add_mid(P, q, (i + 3) % 4, i);
              add_corner(P, q, i);
              add_mid(P, q, i, (i + 1) % 4);
            }
          } else {
            hoct_xpolygon *P = &p[np++];
            for (int i = 0; i < 4; i++) {
              if (in[i]) add_corner(P, q, i);
              if (in[i] != in[(i + 1) % 4]) add_mid(P, q, i, (i + 1) % 4);
            }
          }
          for (int t = 0; t < np; t++) {
            if (!side) { /* outward -a: reverse to stay counter-clockwise */
              for (int i = 0, j = p[t].n - 1; i < j; i++, j--) {
                hoct_xpoint tmp = p[t].v[i];
                p[t].v[i] = p[t].v[j];
                p[t].v[j] = tmp;
              }
            }
            if (!xp_push(out, &p[t])) return 0;
          }
        }
    }
  }
  return 1;
}

int mesh_caps(const hoct_volume *vol, double iso, hoct_xpolygon **caps, size_t *ncaps) {
  xpvec v = {0};
  if (!make_caps(vol, iso, &v)) {
    free(v.a);
    *caps = NULL, *ncaps = 0;
    return 0;
  }
  *caps = v.a, *ncaps = v.n;
  return 1;
}
