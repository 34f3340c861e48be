/* rebuild.c: the exact surface of a terminal surface node, from its configuration, its oriented
 * planes and its crease bits, in a box of any size.
 *
 * Based on: Boada & Navazo, SCCG 2001 (terminal configurations); research.md 2.4 (the patch
 * rule). Patch i = plane i ∩ box ∩ (for each crease i-j: H_j or the closure of its complement).
 * Steps:
 *   1. plane ∩ box, exactly: the plane over the box's rectangle seen along an axis the plane's
 *      direction has (a quad in the plane, integer vertices because directions have entries in
 *      {-1, 0, 1}), clipped by the box's two faces of that axis;
 *   2. Sutherland-Hodgman clips by the crease half-spaces, in homogeneous 128-bit integers, each
 *      new point reduced at once (a vertex is the meet of three planes with entries in
 *      {-1, 0, 1}, so its denominator is at most 4 and it always fits in 64 bits);
 *   3. clean-up: repeated and collinear vertices removed; a patch left with < 3 is dropped.
 * Everything is done relative to the box's low corner, so the numbers stay small. */
#include <string.h>

#include "hoct/surface.h"

#include "surface/surface_internal.h"

typedef struct hpoly {
  int n;
  surf_hpoint v[HOCT_XPOLYGON_MAX + 8];
} hpoly;

static void hreduce(surf_hpoint *p) {
  if (p->w < 0) {
    for (int k = 0; k < 3; k++) p->x[k] = -p->x[k];
    p->w = -p->w;
  }
  __int128 g = util_gcd128(util_gcd128(p->x[0], p->x[1]), util_gcd128(p->x[2], p->w));
  if (g > 1) {
    for (int k = 0; k < 3; k++) p->x[k] /= g;
    p->w /= g;
  }
}

int surf_hpoint_reduce(const surf_hpoint *h, hoct_xpoint *out) {
  surf_hpoint p = *h;
  if (p.w == 0) return 0;
  hreduce(&p);
  const __int128 lim = (__int128)INT64_MAX;
  for (int k = 0; k < 3; k++)
    if (p.x[k] > lim || p.x[k] < -lim) return 0;
  if (p.w > lim) return 0;
  for (int k = 0; k < 3; k++) out->x[k] = (int64_t)p.x[k];
  out->w = (int64_t)p.w;
  return 1;
}

/* f(P) = m . x - e w: the clip keeps f <= 0 */
static __int128 heval(const int m[3], __int128 e, const surf_hpoint *p) {
  return m[0] * p->x[0] + m[1] * p->x[1] + m[2] * p->x[2] - e * p->w;
}

/* returns 0 when the result does not fit (never for a convex polygon that fits before) */
static int hclip(hpoly *poly, const int m[3], __int128 e) { /* step 2 */
  int all_in = 1;
  for (int i = 0; i < poly->n && all_in; i++) all_in = heval(m, e, &poly->v[i]) <= 0;
  if (all_in) return 1; /* nothing to cut (the common case when clipping to a box) */
  hpoly out;
  int fits = 1;
  out.n = 0;
  for (int i = 0; i < poly->n; i++) {
    const surf_hpoint *P = &poly->v[i], *Q = &poly->v[(i + 1) % poly->n];
    __int128 fp = heval(m, e, P), fq = heval(m, e, Q);
    if (fp <= 0) {
      if (out.n == HOCT_XPOLYGON_MAX + 8) fits = 0;
      else out.v[out.n++] = *P;
    }
    if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0)) {
      surf_hpoint R;
      for (int k = 0; k < 3; k++) R.x[k] = fq * P->x[k] - fp * Q->x[k];
      R.w = fq * P->w - fp * Q->w;
      hreduce(&R);
      if (out.n == HOCT_XPOLYGON_MAX + 8) fits = 0;
      else out.v[out.n++] = R;
    }
  }
  *poly = out;
  return fits;
}

static int heq(const surf_hpoint *a, const surf_hpoint *b) {
  return a->w == b->w && a->x[0] == b->x[0] && a->x[1] == b->x[1] && a->x[2] == b->x[2];
}

/* 1 when b lies on the line through a and c (exactly) */
static int hcollinear(const surf_hpoint *a, const surf_hpoint *b, const surf_hpoint *c) {
  __int128 u[3], v[3];
  for (int k = 0; k < 3; k++) {
    u[k] = b->x[k] * a->w - a->x[k] * b->w;
    v[k] = c->x[k] * a->w - a->x[k] * c->w;
  }
  return u[1] * v[2] - u[2] * v[1] == 0 && u[2] * v[0] - u[0] * v[2] == 0 &&
         u[0] * v[1] - u[1] * v[0] == 0;
}

static void hclean(hpoly *p) { /* step 3 */
  int changed = 1;
  while (changed && p->n >= 3) {
    changed = 0;
    for (int i = 0; i < p->n && p->n >= 3; i++) {
      int a = (i + p->n - 1) % p->n, c = (i + 1) % p->n;
      if (heq(&p->v[i], &p->v[c]) || hcollinear(&p->v[a], &p->v[i], &p->v[c])) {
        memmove(&p->v[i], &p->v[i + 1], (size_t)(p->n - i - 1) * sizeof p->v[0]);
        p->n--;
        changed = 1;
        i--;
      }
    }
  }
  if (p->n < 3) p->n = 0;
}

hoct_status hoct_surface_rebuild(const hoct_surface_node *node, const int64_t lo[3],
                                 int64_t cells, hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                                 int *count, hoct_error *err) {
  *count = 0;
  if (!node || node->config == HOCT_CONFIG_NONE || node->config >= HOCT_CONFIG_COUNT)
    return hoct_fail(err, HOCT_ERR_ARG, "surface rebuild: bad configuration %d",
                     node ? node->config : -1);
  if (cells < 1 || cells > ((int64_t)1 << 20))
    return hoct_fail(err, HOCT_ERR_ARG, "surface rebuild: box of %lld cells", (long long)cells);
  for (int k = 0; k < 3; k++)
    if ((lo[k] & 1) != 0 || lo[k] > ((int64_t)1 << 50) || lo[k] < -((int64_t)1 << 50))
      return hoct_fail(err, HOCT_ERR_ARG, "surface rebuild: box corner %lld is not even",
                       (long long)lo[k]);
  int np = hoct_config_planes(node->config);
  int u[HOCT_SURFACE_MAX_PLANES][3];
  __int128 dl[HOCT_SURFACE_MAX_PLANES]; /* offsets relative to lo */
  for (int i = 0; i < np; i++) {
    const hoct_plane *p = &node->planes[i];
    if (p->dir >= HOCT_DIR_COUNT || (p->sign != 1 && p->sign != -1))
      return hoct_fail(err, HOCT_ERR_ARG, "surface rebuild: plane %d has direction %d sign %d",
                       i, p->dir, p->sign);
    hoct_dir_vector(p->dir, u[i]);
    dl[i] = (__int128)p->d - ((__int128)u[i][0] * lo[0] + (__int128)u[i][1] * lo[1] +
                              (__int128)u[i][2] * lo[2]);
  }
  int pairs[HOCT_SURFACE_MAX_CREASES][2];
  int nc = hoct_config_creases(node->config, pairs);
  const __int128 L = 2 * (__int128)cells;
  for (int i = 0; i < np; i++) {
    const hoct_plane *p = &node->planes[i];
    /* plane beyond the box: no patch (also keeps the quad's numbers small) */
    if (dl[i] > 3 * L || dl[i] < -3 * L) continue;
    int k = u[i][0] ? 0 : u[i][1] ? 1 : 2; /* step 1 */
    int a = (k + 1) % 3, b = (k + 2) % 3;
    static const int corner[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    hpoly poly;
    poly.n = 4;
    for (int q = 0; q < 4; q++) {
      surf_hpoint *v = &poly.v[q];
      v->x[a] = corner[q][0] * L;
      v->x[b] = corner[q][1] * L;
      v->x[k] = (dl[i] - u[i][a] * v->x[a] - u[i][b] * v->x[b]) * u[i][k];
      v->w = 1;
    }
    /* orient counter-clockwise around the outward normal sign * u */
    __int128 e1[3], e2[3];
    for (int c = 0; c < 3; c++) e1[c] = poly.v[1].x[c] - poly.v[0].x[c], e2[c] = poly.v[2].x[c] - poly.v[0].x[c];
    __int128 nrm = u[i][0] * (e1[1] * e2[2] - e1[2] * e2[1]) +
                   u[i][1] * (e1[2] * e2[0] - e1[0] * e2[2]) +
                   u[i][2] * (e1[0] * e2[1] - e1[1] * e2[0]);
    if (nrm * p->sign < 0) {
      surf_hpoint t = poly.v[1];
      poly.v[1] = poly.v[3];
      poly.v[3] = t;
    }
    int m[3] = {0, 0, 0};
    m[k] = -1;
    hclip(&poly, m, 0); /* X_k >= 0 */
    m[k] = 1;
    hclip(&poly, m, L); /* X_k <= L */
    for (int c = 0; c < nc; c++) {
      int j = pairs[c][0] == i ? pairs[c][1] : pairs[c][1] == i ? pairs[c][0] : -1;
      if (j < 0) continue;
      int s = node->planes[j].sign * (((node->unions >> c) & 1) ? -1 : 1);
      int mj[3] = {s * u[j][0], s * u[j][1], s * u[j][2]};
      hclip(&poly, mj, s * dl[j]);
    }
    hclean(&poly);
    if (poly.n == 0) continue;
    if (poly.n > HOCT_XPOLYGON_MAX)
      return hoct_fail(err, HOCT_ERR_ARG, "surface rebuild: patch with %d vertices", poly.n);
    hoct_xpolygon *o = &out[*count];
    o->plane = *p;
    o->n = poly.n;
    for (int q = 0; q < poly.n; q++) {
      surf_hpoint g = poly.v[q];
      for (int c = 0; c < 3; c++) g.x[c] += (__int128)lo[c] * g.w;
      if (!surf_hpoint_reduce(&g, &o->v[q]))
        return hoct_fail(err, HOCT_ERR_ARG, "surface rebuild: vertex out of range");
    }
    (*count)++;
  }
  return HOCT_OK;
}

int hoct_xpolygon_clip_box(const hoct_xpolygon *in, const int64_t lo[3], int64_t cells,
                           hoct_xpolygon *out) {
  if (in->n < 3 || in->n > HOCT_XPOLYGON_MAX || cells < 1 || cells > ((int64_t)1 << 20))
    return -1;
  hpoly poly;
  poly.n = in->n;
  for (int q = 0; q < in->n; q++) { /* relative to lo, as in the rebuild */
    for (int c = 0; c < 3; c++)
      poly.v[q].x[c] = (__int128)in->v[q].x[c] - (__int128)lo[c] * in->v[q].w;
    poly.v[q].w = in->v[q].w;
  }
  const __int128 L = 2 * (__int128)cells;
  for (int c = 0; c < 3; c++) {
    int m[3] = {0, 0, 0};
    m[c] = -1;
    if (!hclip(&poly, m, 0)) return -1;
    m[c] = 1;
    if (!hclip(&poly, m, L)) return -1;
  }
  hclean(&poly);
  if (poly.n > HOCT_XPOLYGON_MAX) return -1;
  if (poly.n == 0) return 0;
  out->plane = in->plane;
  out->n = poly.n;
  for (int q = 0; q < poly.n; q++) {
    surf_hpoint g = poly.v[q];
    for (int c = 0; c < 3; c++) g.x[c] += (__int128)lo[c] * g.w;
    if (!surf_hpoint_reduce(&g, &out->v[q])) return -1;
  }
  return 1;
}

/* 1 when every vertex of in lies in the closed box [lo, hi] */
static int inside_box(const hoct_xpolygon *in, const int64_t lo[3], const int64_t hi[3]) {
  for (int q = 0; q < in->n; q++)
    for (int c = 0; c < 3; c++) {
      __int128 x = in->v[q].x[c], w = in->v[q].w;
      if (x < (__int128)lo[c] * w || x > (__int128)hi[c] * w) return 0;
    }
  return 1;
}

int hoct_xpolygon_clip_aabb(const hoct_xpolygon *in, const int64_t lo[3], const int64_t hi[3],
                            hoct_xpolygon *out) {
  if (in->n < 3 || in->n > HOCT_XPOLYGON_MAX) return -1;
  for (int c = 0; c < 3; c++)
    if (hi[c] <= lo[c] || hi[c] - lo[c] > ((int64_t)1 << 21)) return -1;
  if (inside_box(in, lo, hi)) { /* a valid polygon of this module: already clean */
    if (out != in) *out = *in;
    return 1;
  }
  /* wholly beyond one face plane: nothing */
  for (int c = 0; c < 3; c++) {
    int below = 1, above = 1;
    for (int q = 0; q < in->n && (below || above); q++) {
      __int128 x = in->v[q].x[c], w = in->v[q].w;
      if (x >= (__int128)lo[c] * w) below = 0; /* strictly beyond: a polygon lying in a */
      if (x <= (__int128)hi[c] * w) above = 0; /* face of the closed box is kept */
    }
    if (below || above) return 0;
  }
  hpoly poly;
  poly.n = in->n;
  for (int q = 0; q < in->n; q++) { /* relative to lo */
    for (int c = 0; c < 3; c++)
      poly.v[q].x[c] = (__int128)in->v[q].x[c] - (__int128)lo[c] * in->v[q].w;
    poly.v[q].w = in->v[q].w;
  }
  for (int c = 0; c < 3; c++) {
    int m[3] = {0, 0, 0};
    m[c] = -1;
    if (!hclip(&poly, m, 0)) return -1;
    m[c] = 1;
    if (!hclip(&poly, m, (__int128)hi[c] - lo[c])) return -1;
  }
  hclean(&poly);
  if (poly.n > HOCT_XPOLYGON_MAX) return -1;
  if (poly.n == 0) return 0;
  out->plane = in->plane;
  out->n = poly.n;
  for (int q = 0; q < poly.n; q++) {
    surf_hpoint g = poly.v[q];
    for (int c = 0; c < 3; c++) g.x[c] += (__int128)lo[c] * g.w;
    if (!surf_hpoint_reduce(&g, &out->v[q])) return -1;
  }
  return 1;
}
