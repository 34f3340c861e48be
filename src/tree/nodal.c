/* Nodal errors: how far a node's samples lie from the interpolation of its corners. */
#include <math.h>
#include <string.h>
#include "tree/tree_internal.h"

#define CHUNK 512

/* The hot kernels are built twice on x86-64 with GCC, for AVX2 and for the baseline, and
 * chosen at load time (the same integers either way: only the vector width differs). */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define TREE_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define TREE_CLONES
#endif
/* kernels inlined into their (cloned) caller, so that they get its vector width */
#define KERNEL static inline __attribute__((always_inline))

int tree_type_bits(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: case HOCT_INT8: return 8;
  case HOCT_UINT16: case HOCT_INT16: return 16;
  case HOCT_INT32: return 32;
  case HOCT_FLOAT32: return 0;
  }
  return 0;
}

/* Row starts of a node's interpolation, incrementally: with the x-face values of
 * tree_interp_row_start written as f(dy) = (sy - dy) A + dy B per z plane, one row to the
 * next adds B - A; P = 2 sx f0 + D and S = 2 (f1 - f0) as there (exact integers, so the same
 * values). */
typedef struct rowgen {
  int64_t f0, f1, d0, d1, sx2, D;
} rowgen;

static inline void rowgen_plane(rowgen *g, const tree_corners_i *k, int64_t dz) {
  const int64_t *c = k->c, ez = k->sz - dz;
  int64_t a0 = ez * c[0] + dz * c[4], b0 = ez * c[2] + dz * c[6];
  int64_t a1 = ez * c[1] + dz * c[5], b1 = ez * c[3] + dz * c[7];
  g->f0 = k->sy * a0;
  g->f1 = k->sy * a1;
  g->d0 = b0 - a0;
  g->d1 = b1 - a1;
  g->sx2 = 2 * k->sx;
  g->D = k->M / 2;
}

static inline void rowgen_next(rowgen *g, int64_t *P, int64_t *S) {
  *P = g->sx2 * g->f0 + g->D;
  *S = 2 * (g->f1 - g->f0);
  g->f0 += g->d0;
  g->f1 += g->d1;
}

/* Power-of-two boxes (all but the clipped ones): the interpolation along a row is
 * (P + S dx) >> shift, fused with the comparison; the same integers as tree_interp_row_i.
 * N = s + 1 samples per row; NARROW: every 2N + D of the node fits int32 (it lies between
 * the values at the node's samples, |2N + D| <= D (2 max|c| + 1)), so the row runs in int32
 * lanes that the compiler can keep in vector registers. */
#define E0_ROWS(T, NAME, N, ACC)                                                          \
  KERNEL int64_t NAME(const T *d, int64_t nx, int64_t nxy, const tree_box *b,            \
                      const tree_corners_i *k, int64_t n) {                              \
    ACC e = 0;                                                                           \
    const int sh = k->shift;                                                             \
    const int64_t cnt = (N) ? (N) : n;                                                   \
    for (int64_t z = b->z0; z <= b->z1; z++) {                                           \
      rowgen g;                                                                          \
      rowgen_plane(&g, k, z - b->z0);                                                    \
      const T *row = d + b->x0 + nx * b->y0 + nxy * z;                                   \
      for (int64_t y = b->y0; y <= b->y1; y++, row += nx) {                              \
        int64_t P, S;                                                                    \
        rowgen_next(&g, &P, &S);                                                         \
        const ACC p = (ACC)P, st = (ACC)S;                                               \
        for (int64_t i = 0; i < cnt; i++) {                                              \
          ACC diff = (ACC)row[i] - ((p + st * (ACC)i) >> sh);                            \
          diff = diff < 0 ? -diff : diff;                                                \
          e = diff > e ? diff : e;                                                       \
        }                                                                                \
      }                                                                                  \
    }                                                                                    \
    return (int64_t)e;                                                                   \
  }

/* The same rows in vector lanes, for full nodes with s a multiple of L (L = 4 or 8): lane i
 * of vector v holds 2N + D at dx = v L + i; one row to the next adds a constant per lane, so
 * the row loop is loads, adds, a shift and the error, in the compiler's generic vectors
 * (SSE2 on baseline x86-64, NEON on arm64). The last sample of a row (dx = s) goes scalar.
 * Requires B = D (2 max|c| + 1) < 2^29: every lane value is some 2N + D (|.| <= B), every
 * increment the difference of two (<= 2B), and the one step past the last row stays within
 * 3B < 2^31. */
#define E0_VEC(T, NAME, L)                                                                \
  KERNEL int64_t NAME(const T *d, int64_t nx, int64_t nxy, const tree_box *b,            \
                      const tree_corners_i *k) {                                         \
    typedef int32_t vi __attribute__((vector_size(4 * (L))));                            \
    typedef T vt __attribute__((vector_size(sizeof(T) * (L))));                          \
    const int sh = k->shift;                                                             \
    const int64_t s = b->x1 - b->x0;                                                     \
    const int nv = (int)(s / (L));                                                       \
    vi W[64 / (L)] = {{0}}, dW[64 / (L)] = {{0}}, emax = {0};                              \
    int64_t e = 0;                                                                       \
    for (int64_t z = b->z0; z <= b->z1; z++) {                                           \
      rowgen g;                                                                          \
      rowgen_plane(&g, k, z - b->z0);                                                    \
      const int64_t P = g.sx2 * g.f0 + g.D, S = 2 * (g.f1 - g.f0);                       \
      const int64_t dP = g.sx2 * g.d0, dS = 2 * (g.d1 - g.d0);                           \
      for (int v = 0; v < nv; v++) {                                                     \
        int32_t w_[L], dw_[L]; /* whole-vector stores: element writes read the vector */ \
        for (int i = 0; i < (L); i++) {                                                  \
          int64_t dx = v * (L) + i;                                                      \
          w_[i] = (int32_t)(P + S * dx);                                                 \
          dw_[i] = (int32_t)(dP + dS * dx);                                              \
        }                                                                                \
        memcpy(&W[v], w_, sizeof w_);                                                    \
        memcpy(&dW[v], dw_, sizeof dw_);                                                 \
      }                                                                                  \
      int64_t Wl = P + S * s, dWl = dP + dS * s;                                         \
      const T *row = d + b->x0 + nx * b->y0 + nxy * z;                                   \
      for (int64_t y = b->y0; y <= b->y1; y++, row += nx) {                              \
        for (int v = 0; v < nv; v++) {                                                   \
          vt x;                                                                          \
          memcpy(&x, row + v * (L), sizeof x);                                           \
          vi df = __builtin_convertvector(x, vi) - (W[v] >> sh);                         \
          vi m = df >> 31;                                                               \
          df = (df ^ m) - m;                                                             \
          vi gt = df > emax;                                                             \
          emax = (emax & ~gt) | (df & gt);                                               \
          W[v] += dW[v];                                                                 \
        }                                                                                \
        int64_t dl = (int64_t)row[s] - (Wl >> sh);                                       \
        dl = dl < 0 ? -dl : dl;                                                          \
        e = dl > e ? dl : e;                                                             \
        Wl += dWl;                                                                       \
      }                                                                                  \
    }                                                                                    \
    for (int i = 0; i < (L); i++) e = emax[i] > e ? emax[i] : e;                         \
    return e;                                                                            \
  }

/* Clipped boxes (2D not a power of two): value = floor(n / M), n = 2N + D, M = 2D, taken as
 * floor((n + 1/2) r + K) - K with r = 1/M and K = 2^20 in double lanes. n + 1/2 is exact (a
 * half-integer below 2^46); the product is off by at most |n / M| 2^-52 < 2^-20 / M and
 * adding K by at most 2^-33, while (n + 1/2) / M lies at least 1/(2M) > 2^-31 inside
 * (floor(n / M), floor(n / M) + 1): so the truncation gives floor(n / M) + K exactly.
 * Requires M < 2^30, |n| < 2^45 and |value| < 2^19. */
#define E0_CLIP(T, NAME)                                                                  \
  KERNEL int64_t NAME(const T *d, int64_t nx, int64_t nxy, const tree_box *b,            \
                      const tree_corners_i *k) {                                         \
    typedef double vd __attribute__((vector_size(32)));                                  \
    typedef int32_t vi __attribute__((vector_size(16)));                                 \
    typedef T vt __attribute__((vector_size(sizeof(T) * 4)));                            \
    const double r = 1.0 / (double)k->M, K = 1048576.0;                                  \
    const int64_t n = b->x1 - b->x0 + 1;                                                 \
    vi emax = {0};                                                                       \
    int64_t e = 0;                                                                       \
    for (int64_t z = b->z0; z <= b->z1; z++) {                                           \
      rowgen g;                                                                          \
      rowgen_plane(&g, k, z - b->z0);                                                    \
      const T *row = d + b->x0 + nx * b->y0 + nxy * z;                                   \
      for (int64_t y = b->y0; y <= b->y1; y++, row += nx) {                              \
        int64_t P, S;                                                                    \
        rowgen_next(&g, &P, &S);                                                         \
        const double Ph = (double)P + 0.5, Sd = (double)S;                               \
        vd nv = {Ph, Ph + Sd, Ph + 2 * Sd, Ph + 3 * Sd};                                 \
        const vd step = {4 * Sd, 4 * Sd, 4 * Sd, 4 * Sd};                                \
        int64_t i = 0;                                                                   \
        for (; i + 4 <= n; i += 4, nv += step) {                                         \
          vi q = __builtin_convertvector(nv * r + K, vi) - (int32_t)K;                   \
          vt x;                                                                          \
          memcpy(&x, row + i, sizeof x);                                                 \
          vi df = __builtin_convertvector(x, vi) - q;                                    \
          vi m = df >> 31;                                                               \
          df = (df ^ m) - m;                                                             \
          vi gt = df > emax;                                                             \
          emax = (emax & ~gt) | (df & gt);                                               \
        }                                                                                \
        for (; i < n; i++) {                                                             \
          int64_t q = (int64_t)(((Ph + Sd * (double)i) * r) + K) - (int64_t)K;           \
          int64_t df = (int64_t)row[i] - q;                                              \
          df = df < 0 ? -df : df;                                                        \
          e = df > e ? df : e;                                                           \
        }                                                                                \
      }                                                                                  \
    }                                                                                    \
    for (int i = 0; i < 4; i++) e = emax[i] > e ? emax[i] : e;                           \
    return e;                                                                            \
  }

/* Whether e0_clip's bounds hold for a box (see there). */
static int clip_ok(const tree_corners_i *k) {
  if (k->wide || k->M >= ((int64_t)1 << 30)) return 0;
  int64_t cmax = 0;
  for (int q = 0; q < 8; q++) {
    int64_t a = k->c[q] < 0 ? -k->c[q] : k->c[q];
    cmax = a > cmax ? a : cmax;
  }
  return cmax < ((int64_t)1 << 19) && (k->M / 2) * (2 * cmax + 1) < ((int64_t)1 << 45);
}

#define E0_SHIFT(T)                                                                      \
  E0_VEC(T, e0_vec4_##T, 4)                                                              \
  E0_VEC(T, e0_vec8_##T, 8)                                                              \
  E0_ROWS(T, e0_rows64_##T, 0, int64_t)                                                  \
  E0_CLIP(T, e0_clip_##T)                                                                \
  KERNEL double e0_shift_##T(const T *d, int64_t nx, int64_t nxy, const tree_box *b,     \
                             const tree_corners_i *k) {                                  \
    int64_t n = b->x1 - b->x0 + 1, cmax = 0;                                             \
    for (int q = 0; q < 8; q++) {                                                        \
      int64_t a = k->c[q] < 0 ? -k->c[q] : k->c[q];                                      \
      cmax = a > cmax ? a : cmax;                                                        \
    }                                                                                    \
    int64_t D = k->M / 2, s = n - 1;                                                     \
    int narrow = D < ((int64_t)1 << 29) && D * (2 * cmax + 1) < ((int64_t)1 << 29);      \
    if (narrow && s <= 64 && s % 8 == 0) return (double)e0_vec8_##T(d, nx, nxy, b, k);   \
    if (narrow && s == 4) return (double)e0_vec4_##T(d, nx, nxy, b, k);                  \
    return (double)e0_rows64_##T(d, nx, nxy, b, k, n);                                   \
  }

E0_SHIFT(uint8_t)
E0_SHIFT(int8_t)
E0_SHIFT(uint16_t)
E0_SHIFT(int16_t)
E0_SHIFT(int32_t)

#define E0_S2_AT(SAMPLE, VALUE)                                                          \
  do {                                                                                   \
    acc_t diff_ = (acc_t)(SAMPLE) - (VALUE);                                             \
    diff_ = diff_ < 0 ? -diff_ : diff_;                                                  \
    e = diff_ > e ? diff_ : e;                                                           \
  } while (0)

#define E0_INT(T, ACC)                                                                   \
  TREE_CLONES static double e0_##T(const hoct_volume *vol, const tree_box *b, int cbits) { \
    typedef ACC acc_t;                                                                  \
    const T *d = (const T *)vol->data;                                                  \
    int64_t nx = vol->dims[0], nxy = nx * vol->dims[1];                                 \
    if (b->x1 - b->x0 == 2 && b->y1 - b->y0 == 2 && b->z1 - b->z0 == 2) {               \
      const T *r0 = d + b->x0 + nx * b->y0 + nxy * b->z0;                               \
      const T *r1 = r0 + nx, *r2 = r0 + 2 * nx;                                         \
      ACC c[8] = {r0[0], r0[2], r2[0], r2[2],                                           \
                  r0[2 * nxy], r0[2 * nxy + 2], r2[2 * nxy], r2[2 * nxy + 2]};          \
      ACC v[27], e = 0;                                                                 \
      TREE_INTERP_S2(ACC, c, v);                                                        \
      /* the corners are exact; the other 19 samples, written out so that the offsets and \
       * the values stay in registers */                                                \
      const T *s0 = r0, *s1 = r0 + nxy, *s2 = r0 + 2 * nxy;                             \
      E0_S2_AT(s0[1], v[1]); E0_S2_AT(r1[0], v[3]); E0_S2_AT(r1[1], v[4]);              \
      E0_S2_AT(r1[2], v[5]); E0_S2_AT(r2[1], v[7]);                                     \
      E0_S2_AT(s1[0], v[9]); E0_S2_AT(s1[1], v[10]); E0_S2_AT(s1[2], v[11]);            \
      E0_S2_AT(s1[nx], v[12]); E0_S2_AT(s1[nx + 1], v[13]); E0_S2_AT(s1[nx + 2], v[14]); \
      E0_S2_AT(s1[2 * nx], v[15]); E0_S2_AT(s1[2 * nx + 1], v[16]);                     \
      E0_S2_AT(s1[2 * nx + 2], v[17]);                                                  \
      E0_S2_AT(s2[1], v[19]); E0_S2_AT(s2[nx], v[21]); E0_S2_AT(s2[nx + 1], v[22]);     \
      E0_S2_AT(s2[nx + 2], v[23]); E0_S2_AT(s2[2 * nx + 1], v[25]);                     \
      return (double)e;                                                                 \
    }                                                                                   \
    int64_t c[8];                                                                       \
    for (int q = 0; q < 8; q++)                                                         \
      c[q] = d[((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +             \
               nxy * ((q & 4) ? b->z1 : b->z0)];                                        \
    tree_corners_i k;                                                                   \
    tree_interp_setup_i(&k, b, c, cbits);                                               \
    if (k.shift >= 0) return e0_shift_##T(d, nx, nxy, b, &k);                           \
    if (clip_ok(&k)) return (double)e0_clip_##T(d, nx, nxy, b, &k);                     \
    int32_t buf[CHUNK];                                                                 \
    int64_t e = 0;                                                                      \
    for (int64_t z = b->z0; z <= b->z1; z++)                                            \
      for (int64_t y = b->y0; y <= b->y1; y++) {                                        \
        const T *row = d + nx * y + nxy * z;                                            \
        for (int64_t xa = b->x0; xa <= b->x1; xa += CHUNK) {                            \
          int64_t xb = xa + CHUNK - 1 < b->x1 ? xa + CHUNK - 1 : b->x1;                 \
          tree_interp_row_i(&k, b, y, z, xa, xb, buf);                                  \
          for (int64_t x = xa; x <= xb; x++) {                                          \
            int64_t diff = (int64_t)row[x] - buf[x - xa];                               \
            if (diff < 0) diff = -diff;                                                 \
            if (diff > e) e = diff;                                                     \
          }                                                                             \
        }                                                                               \
      }                                                                                 \
    return (double)e;                                                                   \
  }

E0_INT(uint8_t, int32_t)
E0_INT(int8_t, int32_t)
E0_INT(uint16_t, int32_t)
E0_INT(int16_t, int32_t)
E0_INT(int32_t, int64_t)

/* |a - b| for floats, where differing bits with equal values (-0 vs +0) still count, so that
 * a threshold of 0 means bit-exact */
static inline double fdiff(float a, float b) {
  double d = fabs((double)a - (double)b);
  if (d == 0 && memcmp(&a, &b, sizeof a) != 0) d = 4.9406564584124654e-324;
  return d;
}

static double e0_float(const hoct_volume *vol, const tree_box *b) {
  const float *d = (const float *)vol->data;
  int64_t nx = vol->dims[0], nxy = nx * vol->dims[1];
  double c[8];
  for (int q = 0; q < 8; q++)
    c[q] = d[((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +
             nxy * ((q & 4) ? b->z1 : b->z0)];
  tree_corners_f k;
  tree_interp_setup_f(&k, b, c);
  float buf[CHUNK];
  double e = 0;
  for (int64_t z = b->z0; z <= b->z1; z++)
    for (int64_t y = b->y0; y <= b->y1; y++) {
      const float *row = d + nx * y + nxy * z;
      for (int64_t xa = b->x0; xa <= b->x1; xa += CHUNK) {
        int64_t xb = xa + CHUNK - 1 < b->x1 ? xa + CHUNK - 1 : b->x1;
        tree_interp_row_f(&k, b, y, z, xa, xb, buf);
        for (int64_t x = xa; x <= xb; x++) {
          double diff = fdiff(row[x], buf[x - xa]);
          if (diff > e) e = diff;
        }
      }
    }
  return e;
}

double tree_node_e0(const hoct_volume *vol, const tree_box *b) {
  int cb = tree_type_bits(vol->type);
  switch (vol->type) {
  case HOCT_UINT8: return e0_uint8_t(vol, b, cb);
  case HOCT_INT8: return e0_int8_t(vol, b, cb);
  case HOCT_UINT16: return e0_uint16_t(vol, b, cb);
  case HOCT_INT16: return e0_int16_t(vol, b, cb);
  case HOCT_INT32: return e0_int32_t(vol, b, cb);
  case HOCT_FLOAT32: return e0_float(vol, b);
  }
  return 0;
}

/* ---- a row of full size-2 nodes at once ------------------------------------------------
 * The 27 samples of node (i, j, k) lie on the 9 sample rows (2j + y, 2k + z), y, z in 0..2,
 * at x = 2i .. 2i + 2. On a shared face or edge both nodes interpolate the same corners, so
 * each sample has one error whichever node it is seen from: E(x) is computed once per sample
 * of the 9 rows, along x in vector lanes (even x: lattice x of the corners, odd x: midpoints),
 * with the formulas of TREE_INTERP_S2 (pair sums of corners, rounded once), and
 * e0(i) = max of max_rows E at x = 2i, 2i + 1, 2i + 2. */
#define S2_CHUNK 256 /* samples of x per pass, even */

#define E0_S2ROW(T)                                                                       \
  /* E over the 9 rows at x (scalar; for the ends of a row) */                           \
  static inline int32_t s2_err_at_##T(const T *const r[3][3], int64_t x) {               \
    int32_t c[2][2], s[2][2], e = 0, m;                                                  \
    int odd = (int)(x & 1);                                                              \
    for (int z = 0; z < 2; z++)                                                          \
      for (int y = 0; y < 2; y++) {                                                      \
        const T *row = r[2 * z][2 * y];                                                  \
        c[z][y] = row[x];                                                                \
        s[z][y] = odd ? (int32_t)row[x - 1] + row[x + 1] : 0;                            \
        if (odd) {                                                                       \
          m = c[z][y] - ((s[z][y] + 1) >> 1);                                            \
          m = m < 0 ? -m : m;                                                            \
          e = m > e ? m : e;                                                             \
        }                                                                                \
      }                                                                                  \
    /* rows (y, z) = (1, 0), (1, 2), (0, 1), (2, 1), (1, 1) */                           \
    int32_t p[5];                                                                        \
    if (!odd) {                                                                          \
      p[0] = (c[0][0] + c[0][1] + 1) >> 1;                                               \
      p[1] = (c[1][0] + c[1][1] + 1) >> 1;                                               \
      p[2] = (c[0][0] + c[1][0] + 1) >> 1;                                               \
      p[3] = (c[0][1] + c[1][1] + 1) >> 1;                                               \
      p[4] = (c[0][0] + c[0][1] + c[1][0] + c[1][1] + 2) >> 2;                           \
    } else {                                                                             \
      p[0] = (s[0][0] + s[0][1] + 2) >> 2;                                               \
      p[1] = (s[1][0] + s[1][1] + 2) >> 2;                                               \
      p[2] = (s[0][0] + s[1][0] + 2) >> 2;                                               \
      p[3] = (s[0][1] + s[1][1] + 2) >> 2;                                               \
      p[4] = (s[0][0] + s[0][1] + s[1][0] + s[1][1] + 4) >> 3;                           \
    }                                                                                    \
    const T *mid[5] = {r[0][1], r[2][1], r[1][0], r[1][2], r[1][1]};                     \
    for (int q = 0; q < 5; q++) {                                                        \
      m = (int32_t)mid[q][x] - p[q];                                                     \
      m = m < 0 ? -m : m;                                                                \
      e = m > e ? m : e;                                                                 \
    }                                                                                    \
    return e;                                                                            \
  }                                                                                      \
  TREE_CLONES static void e0_s2row_##T(const hoct_volume *vol, int64_t i0, int64_t count, \
                                       int64_t j, int64_t k, uint32_t *out) {            \
    typedef int32_t vi __attribute__((vector_size(32)));                                 \
    typedef T vt __attribute__((vector_size(sizeof(T) * 8)));                            \
    const T *d = (const T *)vol->data;                                                   \
    const int64_t nx = vol->dims[0], nxy = nx * vol->dims[1];                            \
    const T *r[3][3]; /* r[z][y] */                                                      \
    for (int z = 0; z < 3; z++)                                                          \
      for (int y = 0; y < 3; y++) r[z][y] = d + nx * (2 * j + y) + nxy * (2 * k + z);     \
    const vi odd = {0, -1, 0, -1, 0, -1, 0, -1};                                         \
    int32_t E[S2_CHUNK + 9]; /* + lanes past xe that the last vector computes */         \
    for (int64_t n0 = 0; n0 < count; n0 += S2_CHUNK / 2) {                               \
      const int64_t nn = count - n0 < S2_CHUNK / 2 ? count - n0 : S2_CHUNK / 2;          \
      const int64_t xa = 2 * (i0 + n0), xe = xa + 2 * nn; /* E at xa .. xe */            \
      int64_t x = xa;                                                                    \
      if (x == 0) {                                                                      \
        E[0] = s2_err_at_##T(r, 0);                                                      \
        x = 1;                                                                           \
      }                                                                                  \
      if (x & 1) {                                                                       \
        E[x - xa] = s2_err_at_##T(r, x);                                                 \
        x++;                                                                             \
      }                                                                                  \
      /* lanes x .. x + 7 read x - 1 .. x + 8, inside the row; lanes past xe are        \
       * computed and not used */                                                        \
      for (; x <= xe && x + 8 <= nx - 1; x += 8) {                                       \
        vi cc[2][2], ss[2][2], e = {0}, m, mk;                                           \
        for (int z = 0; z < 2; z++)                                                      \
          for (int y = 0; y < 2; y++) {                                                  \
            const T *row = r[2 * z][2 * y] + x;                                          \
            vt a, b, c;                                                                  \
            memcpy(&a, row - 1, sizeof a);                                               \
            memcpy(&c, row, sizeof c);                                                   \
            memcpy(&b, row + 1, sizeof b);                                               \
            cc[z][y] = __builtin_convertvector(c, vi);                                   \
            ss[z][y] = __builtin_convertvector(a, vi) + __builtin_convertvector(b, vi);  \
            m = cc[z][y] - ((ss[z][y] + 1) >> 1);                                        \
            mk = m >> 31;                                                                \
            m = ((m ^ mk) - mk) & odd;                                                   \
            mk = m > e;                                                                  \
            e = (e & ~mk) | (m & mk);                                                    \
          }                                                                              \
        vi pe[5], po[5];                                                                 \
        pe[0] = (cc[0][0] + cc[0][1] + 1) >> 1;                                          \
        pe[1] = (cc[1][0] + cc[1][1] + 1) >> 1;                                          \
        pe[2] = (cc[0][0] + cc[1][0] + 1) >> 1;                                          \
        pe[3] = (cc[0][1] + cc[1][1] + 1) >> 1;                                          \
        pe[4] = (cc[0][0] + cc[0][1] + cc[1][0] + cc[1][1] + 2) >> 2;                    \
        po[0] = (ss[0][0] + ss[0][1] + 2) >> 2;                                          \
        po[1] = (ss[1][0] + ss[1][1] + 2) >> 2;                                          \
        po[2] = (ss[0][0] + ss[1][0] + 2) >> 2;                                          \
        po[3] = (ss[0][1] + ss[1][1] + 2) >> 2;                                          \
        po[4] = (ss[0][0] + ss[0][1] + ss[1][0] + ss[1][1] + 4) >> 3;                    \
        const T *mid[5] = {r[0][1], r[2][1], r[1][0], r[1][2], r[1][1]};                 \
        for (int q = 0; q < 5; q++) {                                                    \
          vt a;                                                                          \
          memcpy(&a, mid[q] + x, sizeof a);                                              \
          m = __builtin_convertvector(a, vi) - ((po[q] & odd) | (pe[q] & ~odd));         \
          mk = m >> 31;                                                                  \
          m = (m ^ mk) - mk;                                                             \
          mk = m > e;                                                                    \
          e = (e & ~mk) | (m & mk);                                                      \
        }                                                                                \
        memcpy(E + (x - xa), &e, sizeof e);                                              \
      }                                                                                  \
      for (; x <= xe; x++) E[x - xa] = s2_err_at_##T(r, x);                              \
      for (int64_t i = 0; i < nn; i++) {                                                 \
        int32_t a = E[2 * i], b = E[2 * i + 1], c = E[2 * i + 2];                        \
        a = a > b ? a : b;                                                               \
        out[n0 + i] = (uint32_t)(a > c ? a : c);                                         \
      }                                                                                  \
    }                                                                                    \
  }

E0_S2ROW(uint8_t)
E0_S2ROW(int8_t)
E0_S2ROW(uint16_t)
E0_S2ROW(int16_t)

int tree_e0_s2_row(const hoct_volume *vol, int64_t i0, int64_t count, int64_t j, int64_t k,
                   uint32_t *out) {
  switch (vol->type) {
  case HOCT_UINT8: e0_s2row_uint8_t(vol, i0, count, j, k, out); return 1;
  case HOCT_INT8: e0_s2row_int8_t(vol, i0, count, j, k, out); return 1;
  case HOCT_UINT16: e0_s2row_uint16_t(vol, i0, count, j, k, out); return 1;
  case HOCT_INT16: e0_s2row_int16_t(vol, i0, count, j, k, out); return 1;
  default: return 0;
  }
}
