#include "tree/interp.h"

/* floor(a / m) for m > 0, any sign of a; also returns the remainder in [0, m). */
static inline int64_t floordiv(int64_t a, int64_t m, int64_t *r) {
  int64_t q = a / m, rem = a % m;
  if (rem < 0) { rem += m; q--; }
  *r = rem;
  return q;
}

void tree_interp_setup_i(tree_corners_i *k, const tree_box *b, const int64_t c[8], int cbits) {
  for (int i = 0; i < 8; i++) k->c[i] = c[i];
  k->sx = b->x1 - b->x0;
  k->sy = b->y1 - b->y0;
  k->sz = b->z1 - b->z0;
  /* D < 2^(61 - cbits - 1) keeps |2N + D| below 2^62 */
  double D = (double)k->sx * (double)k->sy * (double)k->sz;
  k->wide = D >= (double)((int64_t)1 << (60 - cbits));
  k->M = k->wide ? 0 : 2 * k->sx * k->sy * k->sz;
  k->shift = -1;
  if (!k->wide && (k->M & (k->M - 1)) == 0) {
    int s = 0;
    while (((int64_t)1 << s) < k->M) s++;
    k->shift = s;
  }
}

#define face tree_interp_face

__extension__ typedef __int128 i128;

static void row_wide(const tree_corners_i *k, int64_t dy, int64_t dz, int64_t dxa, int64_t n,
                     int32_t *out) {
  const int64_t *c = k->c;
  i128 sy = k->sy, sz = k->sz, sx = k->sx;
  i128 D = sx * sy * sz, M = 2 * D;
  i128 f0 = (sy - dy) * ((sz - dz) * (i128)c[0] + dz * (i128)c[4]) +
            (i128)dy * ((sz - dz) * (i128)c[2] + dz * (i128)c[6]);
  i128 f1 = (sy - dy) * ((sz - dz) * (i128)c[1] + dz * (i128)c[5]) +
            (i128)dy * ((sz - dz) * (i128)c[3] + dz * (i128)c[7]);
  for (int64_t i = 0; i < n; i++) {
    i128 dx = dxa + i;
    i128 P = 2 * ((sx - dx) * f0 + dx * f1) + D;
    i128 q = P / M;
    if (P % M < 0) q--;
    out[i] = (int32_t)q;
  }
}

void tree_interp_row_start(const tree_corners_i *k, const tree_box *b, int64_t y, int64_t z,
                           int64_t *P, int64_t *S) {
  int64_t dy = y - b->y0, dz = z - b->z0;
  int64_t f0 = face(k->c, 0, k->sy, k->sz, dy, dz);
  int64_t f1 = face(k->c, 1, k->sy, k->sz, dy, dz);
  /* P(dx) = 2 (sx f0 + dx (f1 - f0)) + D */
  *P = 2 * k->sx * f0 + k->M / 2;
  *S = 2 * (f1 - f0);
}

void tree_interp_row_i(const tree_corners_i *k, const tree_box *b, int64_t y, int64_t z,
                       int64_t xa, int64_t xb, int32_t *out) {
  int64_t dy = y - b->y0, dz = z - b->z0, dxa = xa - b->x0, n = xb - xa + 1;
  if (k->wide) {
    row_wide(k, dy, dz, dxa, n, out);
    return;
  }
  int64_t P, S;
  tree_interp_row_start(k, b, y, z, &P, &S);
  P += S * dxa;
  if (k->shift >= 0) {
    /* arithmetic right shift is floor division (gcc and clang guarantee it) */
    for (int64_t i = 0; i < n; i++) out[i] = (int32_t)((P + S * i) >> k->shift);
    return;
  }
  int64_t r, rs;
  int64_t q = floordiv(P, k->M, &r);
  int64_t qs = floordiv(S, k->M, &rs);
  for (int64_t i = 0; i < n; i++) {
    out[i] = (int32_t)q;
    q += qs;
    r += rs;
    if (r >= k->M) { r -= k->M; q++; }
  }
}

int32_t tree_interp_point_i(const tree_corners_i *k, const tree_box *b, int64_t x, int64_t y,
                            int64_t z) {
  if (!k->wide) return tree_interp_at(k, x - b->x0, y - b->y0, z - b->z0);
  int32_t v;
  tree_interp_row_i(k, b, y, z, x, x, &v);
  return v;
}

void tree_interp_setup_f(tree_corners_f *k, const tree_box *b, const double c[8]) {
  for (int i = 0; i < 8; i++) k->c[i] = c[i];
  k->sx = (double)(b->x1 - b->x0);
  k->sy = (double)(b->y1 - b->y0);
  k->sz = (double)(b->z1 - b->z0);
  k->D = k->sx * k->sy * k->sz;
}

void tree_interp_row_f(const tree_corners_f *k, const tree_box *b, int64_t y, int64_t z,
                       int64_t xa, int64_t xb, float *out) {
  const double *c = k->c;
  double dy = (double)(y - b->y0), dz = (double)(z - b->z0);
  double ey = k->sy - dy, ez = k->sz - dz;
  double f0 = ey * (ez * c[0] + dz * c[4]) + dy * (ez * c[2] + dz * c[6]);
  double f1 = ey * (ez * c[1] + dz * c[5]) + dy * (ez * c[3] + dz * c[7]);
  for (int64_t x = xa; x <= xb; x++) {
    double dx = (double)(x - b->x0);
    out[x - xa] = (float)(((k->sx - dx) * f0 + dx * f1) / k->D);
  }
}

float tree_interp_point_f(const tree_corners_f *k, const tree_box *b, int64_t x, int64_t y,
                          int64_t z) {
  float v;
  tree_interp_row_f(k, b, y, z, x, x, &v);
  return v;
}
