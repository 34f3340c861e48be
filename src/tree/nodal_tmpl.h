/* The nodal-error kernels of one integer sample type, included by nodal.c once per type.
 * Placeholders (#defined by the includer; #undef'd at the end): T, the sample type; ACC, the
 * accumulator of the size-2 path (int32_t where the sums of 8 corners fit, else int64_t);
 * NAME(f), f suffixed with the type. Uses nodal.c's KERNEL, TREE_CLONES, CHUNK, rowgen and
 * clip_ok. */

#define LANES 4
#define VNAME NAME(e0_vec4)
#include "tree/nodal_vec_tmpl.h"
#define LANES 8
#define VNAME NAME(e0_vec8)
#include "tree/nodal_vec_tmpl.h"

/* Power-of-two boxes (all but the clipped ones): the interpolation along a row is
 * (P + S dx) >> shift, fused with the comparison; the same integers as tree_interp_row_i.
 * n = s + 1 samples per row; narrow: every 2N + D of the node fits int32 (it lies between
 * the values at the node's samples, |2N + D| <= D (2 max|c| + 1)), so the row runs in int32
 * lanes that the compiler can keep in vector registers. */
KERNEL int64_t NAME(e0_rows64)(const T *d, int64_t nx, int64_t nxy, const tree_box *b,
                               const tree_corners_i *k, int64_t n) {
  int64_t e = 0;
  const int sh = k->shift;
  const int64_t cnt = n;
  for (int64_t z = b->z0; z <= b->z1; z++) {
    rowgen g;
    rowgen_plane(&g, k, z - b->z0);
    const T *row = d + b->x0 + nx * b->y0 + nxy * z;
    for (int64_t y = b->y0; y <= b->y1; y++, row += nx) {
      int64_t P, S;
      rowgen_next(&g, &P, &S);
      const int64_t p = P, st = S;
      for (int64_t i = 0; i < cnt; i++) {
        int64_t diff = (int64_t)row[i] - ((p + st * i) >> sh);
        diff = diff < 0 ? -diff : diff;
        e = diff > e ? diff : e;
      }
    }
  }
  return e;
}

/* Clipped boxes (2D not a power of two): value = floor(n / M), n = 2N + D, M = 2D, taken as
 * floor((n + 1/2) r + K) - K with r = 1/M and K = 2^20 in double lanes. n + 1/2 is exact (a
 * half-integer below 2^46); the product is off by at most |n / M| 2^-52 < 2^-20 / M and
 * adding K by at most 2^-33, while (n + 1/2) / M lies at least 1/(2M) > 2^-31 inside
 * (floor(n / M), floor(n / M) + 1): so the truncation gives floor(n / M) + K exactly.
 * Requires M < 2^30, |n| < 2^45 and |value| < 2^19. */
KERNEL int64_t NAME(e0_clip)(const T *d, int64_t nx, int64_t nxy, const tree_box *b,
                             const tree_corners_i *k) {
  typedef double vd __attribute__((vector_size(32)));
  typedef int32_t vi __attribute__((vector_size(16)));
  typedef T vt __attribute__((vector_size(sizeof(T) * 4)));
  const double r = 1.0 / (double)k->M, K = 1048576.0;
  const int64_t n = b->x1 - b->x0 + 1;
  vi emax = {0};
  int64_t e = 0;
  for (int64_t z = b->z0; z <= b->z1; z++) {
    rowgen g;
    rowgen_plane(&g, k, z - b->z0);
    const T *row = d + b->x0 + nx * b->y0 + nxy * z;
    for (int64_t y = b->y0; y <= b->y1; y++, row += nx) {
      int64_t P, S;
      rowgen_next(&g, &P, &S);
      const double Ph = (double)P + 0.5, Sd = (double)S;
      vd nv = {Ph, Ph + Sd, Ph + 2 * Sd, Ph + 3 * Sd};
      const vd step = {4 * Sd, 4 * Sd, 4 * Sd, 4 * Sd};
      int64_t i = 0;
      for (; i + 4 <= n; i += 4, nv += step) {
        vi q = __builtin_convertvector(nv * r + K, vi) - (int32_t)K;
        vt x;
        memcpy(&x, row + i, sizeof x);
        vi df = __builtin_convertvector(x, vi) - q;
        vi m = df >> 31;
        df = (df ^ m) - m;
        vi gt = df > emax;
        emax = (emax & ~gt) | (df & gt);
      }
      for (; i < n; i++) {
        int64_t q = (int64_t)(((Ph + Sd * (double)i) * r) + K) - (int64_t)K;
        int64_t df = (int64_t)row[i] - q;
        df = df < 0 ? -df : df;
        e = df > e ? df : e;
      }
    }
  }
  for (int i = 0; i < 4; i++) e = emax[i] > e ? emax[i] : e;
  return e;
}

/* The power-of-two boxes: the vector kernels where their bounds hold, else the int64 rows. */
KERNEL double NAME(e0_shift)(const T *d, int64_t nx, int64_t nxy, const tree_box *b,
                             const tree_corners_i *k) {
  int64_t n = b->x1 - b->x0 + 1, cmax = 0;
  for (int q = 0; q < 8; q++) {
    int64_t a = k->c[q] < 0 ? -k->c[q] : k->c[q];
    cmax = a > cmax ? a : cmax;
  }
  int64_t D = k->M / 2, s = n - 1;
  int narrow = D < ((int64_t)1 << 29) && D * (2 * cmax + 1) < ((int64_t)1 << 29);
  if (narrow && s <= 64 && s % 8 == 0) return (double)NAME(e0_vec8)(d, nx, nxy, b, k);
  if (narrow && s == 4) return (double)NAME(e0_vec4)(d, nx, nxy, b, k);
  return (double)NAME(e0_rows64)(d, nx, nxy, b, k, n);
}

/* e = max(e, |sample - value|): a statement, not a function, because an inline function
 * here costs the baseline clone of e0 a few spills (measured on the object code) */
#define E0_AT(SAMPLE, VALUE)                 \
  do {                                       \
    ACC diff_ = (ACC)(SAMPLE) - (VALUE);     \
    diff_ = diff_ < 0 ? -diff_ : diff_;      \
    e = diff_ > e ? diff_ : e;               \
  } while (0)

/* e0 of one node: the size-2 nodes written out, the others by the kernels above or, for
 * clipped boxes outside e0_clip's bounds, the shared row interpolation. */
TREE_CLONES static double NAME(e0)(const hoct_volume *vol, const tree_box *b, int cbits) {
  const T *d = (const T *)vol->data;
  int64_t nx = vol->dims[0], nxy = nx * vol->dims[1];
  if (b->x1 - b->x0 == 2 && b->y1 - b->y0 == 2 && b->z1 - b->z0 == 2) {
    const T *r0 = d + b->x0 + nx * b->y0 + nxy * b->z0;
    const T *r1 = r0 + nx, *r2 = r0 + 2 * nx;
    ACC c[8] = {r0[0], r0[2], r2[0], r2[2],
                r0[2 * nxy], r0[2 * nxy + 2], r2[2 * nxy], r2[2 * nxy + 2]};
    ACC v[27], e = 0;
    TREE_INTERP_S2(ACC, c, v);
    /* the corners are exact; the other 19 samples, written out so that the offsets and
     * the values stay in registers */
    const T *s0 = r0, *s1 = r0 + nxy, *s2 = r0 + 2 * nxy;
    E0_AT(s0[1], v[1]);
    E0_AT(r1[0], v[3]);
    E0_AT(r1[1], v[4]);
    E0_AT(r1[2], v[5]);
    E0_AT(r2[1], v[7]);
    E0_AT(s1[0], v[9]);
    E0_AT(s1[1], v[10]);
    E0_AT(s1[2], v[11]);
    E0_AT(s1[nx], v[12]);
    E0_AT(s1[nx + 1], v[13]);
    E0_AT(s1[nx + 2], v[14]);
    E0_AT(s1[2 * nx], v[15]);
    E0_AT(s1[2 * nx + 1], v[16]);
    E0_AT(s1[2 * nx + 2], v[17]);
    E0_AT(s2[1], v[19]);
    E0_AT(s2[nx], v[21]);
    E0_AT(s2[nx + 1], v[22]);
    E0_AT(s2[nx + 2], v[23]);
    E0_AT(s2[2 * nx + 1], v[25]);
    return (double)e;
  }
  int64_t c[8];
  for (int q = 0; q < 8; q++)
    c[q] = d[((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +
             nxy * ((q & 4) ? b->z1 : b->z0)];
  tree_corners_i k;
  tree_interp_setup_i(&k, b, c, cbits);
  if (k.shift >= 0) return NAME(e0_shift)(d, nx, nxy, b, &k);
  if (clip_ok(&k)) return (double)NAME(e0_clip)(d, nx, nxy, b, &k);
  int32_t buf[CHUNK];
  int64_t e = 0;
  for (int64_t z = b->z0; z <= b->z1; z++)
    for (int64_t y = b->y0; y <= b->y1; y++) {
      const T *row = d + nx * y + nxy * z;
      for (int64_t xa = b->x0; xa <= b->x1; xa += CHUNK) {
        int64_t xb = xa + CHUNK - 1 < b->x1 ? xa + CHUNK - 1 : b->x1;
        tree_interp_row_i(&k, b, y, z, xa, xb, buf);
        for (int64_t x = xa; x <= xb; x++) {
          int64_t diff = (int64_t)row[x] - buf[x - xa];
          if (diff < 0) diff = -diff;
          if (diff > e) e = diff;
        }
      }
    }
  return (double)e;
}
#undef E0_AT
#undef ACC
#undef T
