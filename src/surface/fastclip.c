/* fastclip.c: the exact rebuild and box clip of rebuild.c in 64-bit integers.
 *
 * Same algorithm, same steps in the same order (quad, box clips, crease clips, clean-up,
 * reduction), so whenever nothing overflows the output is the same polygons, vertex for
 * vertex. Why a second copy: the merge and the polygon export call these a million times,
 * and the 128-bit divisions of the general version (gcd, __modti3) were most of their cost.
 * Two shortcuts keep it exact:
 *   - every coordinate relative to the box's low corner stays below FC_LIM, checked on every
 *     new point, so every product fits in 64 bits (products of two coordinates in 128);
 *   - a vertex is the meet of three planes with entries in {-1, 0, 1}, so its reduced
 *     denominator is 1, 2, 3 or 4: the reduction tries those (the smallest that divides
 *     is the gcd's answer) and falls back to Euclid otherwise.
 * Anything outside the bounds returns "use the general version" (never for boxes up to
 * 2^20 cells and planes within reach of them). */
#include <string.h>

#include "surface/fastclip.h"
#include "surface/surface_internal.h"

#define FC_LIM ((int64_t)1 << 25)

typedef struct fpt {
  int64_t x[3], w;
} fpt;

typedef struct fpoly {
  int n;
  fpt v[HOCT_XPOLYGON_MAX + 8];
} fpoly;

static inline int64_t iabs64(int64_t a) { return a < 0 ? -a : a; }

/* gcd reduction to w > 0; 0 when the result leaves the bounds */
static int freduce(fpt *p) {
  if (p->w < 0) {
    for (int k = 0; k < 3; k++) p->x[k] = -p->x[k];
    p->w = -p->w;
  }
  int64_t W = p->w;
  if (W == 0) return 0;
  int64_t g = 0;
  for (int64_t d = 1; d <= 4 && !g; d++) {
    if (W % d) continue;
    int64_t c = W / d;
    if (p->x[0] % c == 0 && p->x[1] % c == 0 && p->x[2] % c == 0) g = c;
  }
  if (!g) g = util_gcd64(util_gcd64(p->x[0], p->x[1]), util_gcd64(p->x[2], W));
  if (g > 1) {
    for (int k = 0; k < 3; k++) p->x[k] /= g;
    p->w /= g;
  }
  return iabs64(p->x[0]) < FC_LIM && iabs64(p->x[1]) < FC_LIM && iabs64(p->x[2]) < FC_LIM &&
         p->w <= 16;
}

static inline int64_t feval(const int m[3], int64_t e, const fpt *p) {
  return m[0] * p->x[0] + m[1] * p->x[1] + m[2] * p->x[2] - e * p->w;
}

/* rebuild.c's hclip; returns 0 on overflow or too many vertices (caller falls back) */
static int fclip(fpoly *poly, const int m[3], int64_t e) {
  int all_in = 1;
  for (int i = 0; i < poly->n && all_in; i++) all_in = feval(m, e, &poly->v[i]) <= 0;
  if (all_in) return 1;
  fpoly out;
  out.n = 0;
  for (int i = 0; i < poly->n; i++) {
    const fpt *P = &poly->v[i], *Q = &poly->v[(i + 1) % poly->n];
    int64_t fp = feval(m, e, P), fq = feval(m, e, Q);
    if (fp <= 0) {
      if (out.n == HOCT_XPOLYGON_MAX + 8) return 0;
      out.v[out.n++] = *P;
    }
    if ((fp < 0 && fq > 0) || (fp > 0 && fq < 0)) {
      fpt R;
      for (int k = 0; k < 3; k++) R.x[k] = fq * P->x[k] - fp * Q->x[k];
      R.w = fq * P->w - fp * Q->w;
      if (!freduce(&R)) return 0;
      if (out.n == HOCT_XPOLYGON_MAX + 8) return 0;
      out.v[out.n++] = R;
    }
  }
  *poly = out;
  return 1;
}

static inline int feq(const fpt *a, const fpt *b) {
  return a->w == b->w && a->x[0] == b->x[0] && a->x[1] == b->x[1] && a->x[2] == b->x[2];
}

static int fcollinear(const fpt *a, const fpt *b, const fpt *c) {
  int64_t u[3], v[3];
  for (int k = 0; k < 3; k++) {
    u[k] = b->x[k] * a->w - a->x[k] * b->w;
    v[k] = c->x[k] * a->w - a->x[k] * c->w;
  }
  return (__int128)u[1] * v[2] == (__int128)u[2] * v[1] &&
         (__int128)u[2] * v[0] == (__int128)u[0] * v[2] &&
         (__int128)u[0] * v[1] == (__int128)u[1] * v[0];
}

static void fclean(fpoly *p) { /* rebuild.c's hclean */
  int changed = 1;
  while (changed && p->n >= 3) {
    changed = 0;
    for (int i = 0; i < p->n && p->n >= 3; i++) {
      int a = (i + p->n - 1) % p->n, c = (i + 1) % p->n;
      if (feq(&p->v[i], &p->v[c]) || fcollinear(&p->v[a], &p->v[i], &p->v[c])) {
        memmove(&p->v[i], &p->v[i + 1], (size_t)(p->n - i - 1) * sizeof p->v[0]);
        p->n--;
        changed = 1;
        i--;
      }
    }
  }
  if (p->n < 3) p->n = 0;
}

/* back to global coordinates: adding lo * w keeps the point reduced */
static int fout(const fpoly *poly, const hoct_plane *pl, const int64_t lo[3], hoct_xpolygon *o) {
  if (poly->n > HOCT_XPOLYGON_MAX) return 0;
  o->plane = *pl;
  o->n = poly->n;
  for (int q = 0; q < poly->n; q++) {
    for (int c = 0; c < 3; c++) o->v[q].x[c] = poly->v[q].x[c] + lo[c] * poly->v[q].w;
    o->v[q].w = poly->v[q].w;
  }
  return 1;
}

static const int dirv[HOCT_DIR_COUNT][3] = {
    {1, 0, 0}, {0, 1, 0}, {0, 0, 1},  {1, 1, 0},  {1, -1, 0},  {1, 0, 1},  {1, 0, -1},
    {0, 1, 1}, {0, 1, -1}, {1, 1, 1}, {1, 1, -1}, {1, -1, 1}, {1, -1, -1}};

int surf_fast_rebuild(const hoct_surface_node *node, const int64_t lo[3], int64_t cells,
                     hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count) {
  *count = 0;
  if (!node || node->config == HOCT_CONFIG_NONE || node->config >= HOCT_CONFIG_COUNT) return 0;
  if (cells < 1 || cells > ((int64_t)1 << 20)) return 0;
  for (int k = 0; k < 3; k++)
    if ((lo[k] & 1) != 0 || lo[k] > ((int64_t)1 << 50) || lo[k] < -((int64_t)1 << 50)) return 0;
  int np = surf_nplanes(node->config);
  const int *u[HOCT_SURFACE_MAX_PLANES];
  int64_t dl[HOCT_SURFACE_MAX_PLANES];
  for (int i = 0; i < np; i++) {
    const hoct_plane *p = &node->planes[i];
    if (p->dir >= HOCT_DIR_COUNT || (p->sign != 1 && p->sign != -1)) return 0;
    u[i] = dirv[p->dir];
    if (p->d > ((int64_t)1 << 55) || p->d < -((int64_t)1 << 55)) return 0;
    dl[i] = p->d - (u[i][0] * lo[0] + u[i][1] * lo[1] + u[i][2] * lo[2]);
  }
  int pairs[HOCT_SURFACE_MAX_CREASES][2];
  int nc = hoct_config_creases(node->config, pairs);
  const int64_t L = 2 * cells;
  for (int i = 0; i < np; i++) {
    const hoct_plane *p = &node->planes[i];
    if (dl[i] > 3 * L || dl[i] < -3 * L) continue;
    int k = u[i][0] ? 0 : u[i][1] ? 1 : 2;
    int a = (k + 1) % 3, b = (k + 2) % 3;
    static const int corner[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    fpoly poly;
    poly.n = 4;
    for (int q = 0; q < 4; q++) {
      fpt *v = &poly.v[q];
      v->x[a] = corner[q][0] * L;
      v->x[b] = corner[q][1] * L;
      v->x[k] = (dl[i] - u[i][a] * v->x[a] - u[i][b] * v->x[b]) * u[i][k];
      v->w = 1;
    }
    int64_t e1[3], e2[3];
    for (int c = 0; c < 3; c++)
      e1[c] = poly.v[1].x[c] - poly.v[0].x[c], e2[c] = poly.v[2].x[c] - poly.v[0].x[c];
    int64_t nrm = u[i][0] * (e1[1] * e2[2] - e1[2] * e2[1]) +
                  u[i][1] * (e1[2] * e2[0] - e1[0] * e2[2]) +
                  u[i][2] * (e1[0] * e2[1] - e1[1] * e2[0]);
    if (nrm * p->sign < 0) {
      fpt t = poly.v[1];
      poly.v[1] = poly.v[3];
      poly.v[3] = t;
    }
    int m[3] = {0, 0, 0};
    m[k] = -1;
    if (!fclip(&poly, m, 0)) return 0;
    m[k] = 1;
    if (!fclip(&poly, m, L)) return 0;
    for (int c = 0; c < nc; c++) {
      int j = pairs[c][0] == i ? pairs[c][1] : pairs[c][1] == i ? pairs[c][0] : -1;
      if (j < 0) continue;
      if (dl[j] >= FC_LIM || dl[j] <= -FC_LIM) return 0;
      int s = node->planes[j].sign * (((node->unions >> c) & 1) ? -1 : 1);
      int mj[3] = {s * u[j][0], s * u[j][1], s * u[j][2]};
      if (!fclip(&poly, mj, s * dl[j])) return 0;
    }
    fclean(&poly);
    if (poly.n == 0) continue;
    if (!fout(&poly, p, lo, &out[*count])) return 0;
    (*count)++;
  }
  return 1;
}

int surf_fast_clip_aabb(const hoct_xpolygon *in, const int64_t lo[3], const int64_t hi[3],
                       hoct_xpolygon *out) {
  if (in->n < 3 || in->n > HOCT_XPOLYGON_MAX) return -1;
  for (int c = 0; c < 3; c++) {
    if (hi[c] <= lo[c] || hi[c] - lo[c] > ((int64_t)1 << 21)) return -1;
    if (lo[c] > ((int64_t)1 << 50) || lo[c] < -((int64_t)1 << 50)) return -2;
  }
  /* relative coordinates first: every test below is then on small numbers */
  fpoly poly;
  poly.n = in->n;
  int inside = 1;
  for (int q = 0; q < in->n; q++) {
    int64_t w = in->v[q].w;
    if (w <= 0 || w > 16) return -2;
    for (int c = 0; c < 3; c++) {
      int64_t x = in->v[q].x[c];
      if (x > ((int64_t)1 << 56) || x < -((int64_t)1 << 56)) return -2;
      int64_t r = x - lo[c] * w;
      if (r >= FC_LIM || r <= -FC_LIM) return -2;
      poly.v[q].x[c] = r;
      if (r < 0 || r > (hi[c] - lo[c]) * w) inside = 0;
    }
    poly.v[q].w = w;
  }
  if (inside) { /* a valid polygon of this module: already clean */
    if (out != in) *out = *in;
    return 1;
  }
  for (int c = 0; c < 3; c++) {
    int64_t ext = hi[c] - lo[c];
    int below = 1, above = 1;
    for (int q = 0; q < in->n && (below || above); q++) {
      if (poly.v[q].x[c] >= 0) below = 0;
      if (poly.v[q].x[c] <= ext * poly.v[q].w) above = 0;
    }
    if (below || above) return 0;
  }
  for (int c = 0; c < 3; c++) {
    int m[3] = {0, 0, 0};
    m[c] = -1;
    if (!fclip(&poly, m, 0)) return -2;
    m[c] = 1;
    if (!fclip(&poly, m, hi[c] - lo[c])) return -2;
  }
  fclean(&poly);
  if (poly.n > HOCT_XPOLYGON_MAX) return -2;
  if (poly.n == 0) return 0;
  hoct_plane pl = in->plane;
  if (!fout(&poly, &pl, lo, out)) return -2;
  return 1;
}

int surf_fast_patch_nonempty(const hoct_plane *p, const int64_t lo[3], const int64_t hi[3], int nh,
                            const int m[][3], const int64_t e[]) {
  if (p->dir >= HOCT_DIR_COUNT) return -1;
  const int *u = dirv[p->dir];
  int64_t ext[3];
  for (int c = 0; c < 3; c++) {
    ext[c] = hi[c] - lo[c];
    if (ext[c] <= 0 || ext[c] > ((int64_t)1 << 21)) return -1;
    if (lo[c] > ((int64_t)1 << 50) || lo[c] < -((int64_t)1 << 50)) return -1;
  }
  int64_t dl = p->d - (u[0] * lo[0] + u[1] * lo[1] + u[2] * lo[2]);
  if (dl >= FC_LIM / 8 || dl <= -FC_LIM / 8) return -1;
  /* Half-spaces first, over the whole box: one that holds everywhere cuts nothing; one that
   * fails everywhere (f >= 0 on the box) leaves at most a line of p, unless its plane is
   * parallel to p (then it is constant on p: all of p or none). */
  int keep[HOCT_SURFACE_MAX_CREASES + 1], nk = 0;
  int64_t er[HOCT_SURFACE_MAX_CREASES + 1];
  for (int h = 0; h < nh; h++) {
    int64_t r = e[h] - (m[h][0] * lo[0] + m[h][1] * lo[1] + m[h][2] * lo[2]);
    if (r >= FC_LIM || r <= -FC_LIM) return -1;
    int64_t fmin = -r, fmax = -r;
    for (int c = 0; c < 3; c++) {
      int64_t x = m[h][c] * ext[c];
      if (x < 0) fmin += x;
      else fmax += x;
    }
    if (fmax <= 0) continue; /* holds on the whole box */
    int same = m[h][0] == u[0] && m[h][1] == u[1] && m[h][2] == u[2];
    if (same || (m[h][0] == -u[0] && m[h][1] == -u[1] && m[h][2] == -u[2])) {
      /* constant on p: it keeps all of p (f <= 0; f = 0 when its plane is p itself, the
       * crease of two coincident opposite planes, as the rebuild's closed clip keeps it) or
       * none. Never left to the last-half-space test below, which reads f = 0 as no area. */
      if ((same ? dl : -dl) - r <= 0) continue;
      return 0;
    }
    if (fmin >= 0) return 0;
    er[nk] = r;
    keep[nk++] = h;
  }
  /* p cut by the box alone has positive area exactly when p crosses the box's interior or
   * is an axis plane on one of its faces */
  int64_t pmin = 0, pmax = 0;
  for (int c = 0; c < 3; c++) {
    int64_t x = u[c] * ext[c];
    if (x < 0) pmin += x;
    else pmax += x;
  }
  int cross = (pmin < dl && dl < pmax) || (p->dir < 3 && (dl == pmin || dl == pmax));
  if (!cross) return 0;
  if (nk == 0) return 1;
  int k = u[0] ? 0 : u[1] ? 1 : 2, a = (k + 1) % 3, b = (k + 2) % 3;
  static const int corner[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  fpoly poly;
  poly.n = 4;
  for (int q = 0; q < 4; q++) { /* the plane over the box's rectangle along axis k */
    fpt *v = &poly.v[q];
    v->x[a] = corner[q][0] * ext[a];
    v->x[b] = corner[q][1] * ext[b];
    v->x[k] = (dl - u[a] * v->x[a] - u[b] * v->x[b]) * u[k];
    v->w = 1;
  }
  int mk[3] = {0, 0, 0};
  mk[k] = -1;
  if (!fclip(&poly, mk, 0)) return -1;
  mk[k] = 1;
  if (!fclip(&poly, mk, ext[k])) return -1;
  if (nk > 1) { /* rare: all but the last, then its area */
    for (int h = 0; h + 1 < nk; h++)
      if (!fclip(&poly, m[keep[h]], er[h])) return -1;
    fclean(&poly);
    if (poly.n < 3) return 0;
  }
  /* the last half-space: a convex polygon of positive area keeps positive area exactly when
   * one of its vertices lies strictly inside */
  const int *ml = m[keep[nk - 1]];
  for (int q = 0; q < poly.n; q++)
    if (feval(ml, er[nk - 1], &poly.v[q]) < 0) return 1;
  return 0;
}
