/* The one interpolation routine that the encoder, the decoder and the bricks share.
 *
 * A node's value at a sample is the trilinear interpolation of its 8 corner samples, in exact
 * arithmetic for integer types and rounded half up to an integer:
 *     value = floor((2 N + D) / (2 D)),   D = sx * sy * sz,
 *     N = sum over corners of (weight numerators) * corner,
 * where the node box holds sx x sy x sz cells (a clipped node's box is not a power of two).
 * Because the arithmetic is exact, any evaluation order gives the same integer; rows are
 * evaluated incrementally along x. float32 volumes use one fixed sequence of double
 * operations (built with -ffp-contract=off), rounded once to float, so that every machine
 * gives the same bits; at a corner it returns the corner exactly.
 */
#ifndef HOCT_INTERP_H
#define HOCT_INTERP_H

#include <stdint.h>

/* A node's box in sample coordinates: samples x0..x1 (inclusive) etc., x1 > x0. */
typedef struct tree_box {
  int64_t x0, y0, z0, x1, y1, z1;
} tree_box;

/* Corner values, index bit 0 = x1 side, bit 1 = y1 side, bit 2 = z1 side. */
typedef struct tree_corners_i {
  int64_t c[8];
  int64_t sx, sy, sz;
  int shift;        /* log2(2D) when 2D is a power of two, else -1 */
  int wide;         /* 1 when 2N + D may leave int64: the 128-bit path is used */
  int64_t M;        /* 2D */
} tree_corners_i;

typedef struct tree_corners_f {
  double c[8];
  double sx, sy, sz, D;
} tree_corners_f;

/* Prepares integer corners; cbits = bits of the largest corner magnitude (8, 16 or 32). */
void tree_interp_setup_i(tree_corners_i *k, const tree_box *b, const int64_t c[8], int cbits);
/* Values of row (y, z) for x = xa .. xb (absolute sample coordinates inside the box). */
void tree_interp_row_i(const tree_corners_i *k, const tree_box *b, int64_t y, int64_t z,
                       int64_t xa, int64_t xb, int32_t *out);

/* For a non-wide row: value(x) = floor((P + S (x - x0)) / M), M = 2D; with shift >= 0 that
 * is (P + S (x - x0)) >> shift. */
void tree_interp_row_start(const tree_corners_i *k, const tree_box *b, int64_t y, int64_t z,
                           int64_t *P, int64_t *S);

/* x-face values scaled by sy*sz: bilinear in (dy, dz) of the face's 4 corners */
static inline int64_t tree_interp_face(const int64_t *c, int side, int64_t sy, int64_t sz,
                                       int64_t dy, int64_t dz) {
  return (sy - dy) * ((sz - dz) * c[side] + dz * c[side + 4]) +
         dy * ((sz - dz) * c[side + 2] + dz * c[side + 6]);
}

/* One point of a non-wide node at offsets (dx, dy, dz) from its low corner, without a call:
 * the row routine's P + S dx for that row, divided once. tree_interp_point_i uses it. */
static inline int32_t tree_interp_at(const tree_corners_i *k, int64_t dx, int64_t dy,
                                     int64_t dz) {
  int64_t f0 = tree_interp_face(k->c, 0, k->sy, k->sz, dy, dz);
  int64_t f1 = tree_interp_face(k->c, 1, k->sy, k->sz, dy, dz);
  int64_t n = 2 * k->sx * f0 + k->M / 2 + 2 * (f1 - f0) * dx;
  if (k->shift >= 0) return (int32_t)(n >> k->shift);
  int64_t q = n / k->M;
  return (int32_t)(n % k->M < 0 ? q - 1 : q);
}

void tree_interp_setup_f(tree_corners_f *k, const tree_box *b, const double c[8]);
void tree_interp_row_f(const tree_corners_f *k, const tree_box *b, int64_t y, int64_t z,
                       int64_t xa, int64_t xb, float *out);

/* Written out, without loops, so that a caller's 27 values can live in registers. Every value
 * is a rounded sum of corners (built from the corner sums, never from rounded values). */
#define TREE_INTERP_S2(ACC, c, out)                                                          \
  do {                                                                                       \
    const ACC c0_ = (c)[0], c1_ = (c)[1], c2_ = (c)[2], c3_ = (c)[3];                        \
    const ACC c4_ = (c)[4], c5_ = (c)[5], c6_ = (c)[6], c7_ = (c)[7];                        \
    (out)[0] = c0_;                                                                          \
    (out)[1] = (c0_ + c1_ + 1) >> 1;                                                         \
    (out)[2] = c1_;                                                                          \
    (out)[3] = (c0_ + c2_ + 1) >> 1;                                                         \
    (out)[4] = (c0_ + c1_ + c2_ + c3_ + 2) >> 2;                                             \
    (out)[5] = (c1_ + c3_ + 1) >> 1;                                                         \
    (out)[6] = c2_;                                                                          \
    (out)[7] = (c2_ + c3_ + 1) >> 1;                                                         \
    (out)[8] = c3_;                                                                          \
    (out)[9] = (c0_ + c4_ + 1) >> 1;                                                         \
    (out)[10] = (c0_ + c1_ + c4_ + c5_ + 2) >> 2;                                            \
    (out)[11] = (c1_ + c5_ + 1) >> 1;                                                        \
    (out)[12] = (c0_ + c2_ + c4_ + c6_ + 2) >> 2;                                            \
    (out)[13] = (c0_ + c1_ + c2_ + c3_ + c4_ + c5_ + c6_ + c7_ + 4) >> 3;                    \
    (out)[14] = (c1_ + c3_ + c5_ + c7_ + 2) >> 2;                                            \
    (out)[15] = (c2_ + c6_ + 1) >> 1;                                                        \
    (out)[16] = (c2_ + c3_ + c6_ + c7_ + 2) >> 2;                                            \
    (out)[17] = (c3_ + c7_ + 1) >> 1;                                                        \
    (out)[18] = c4_;                                                                         \
    (out)[19] = (c4_ + c5_ + 1) >> 1;                                                        \
    (out)[20] = c5_;                                                                         \
    (out)[21] = (c4_ + c6_ + 1) >> 1;                                                        \
    (out)[22] = (c4_ + c5_ + c6_ + c7_ + 2) >> 2;                                            \
    (out)[23] = (c5_ + c7_ + 1) >> 1;                                                        \
    (out)[24] = c6_;                                                                         \
    (out)[25] = (c6_ + c7_ + 1) >> 1;                                                        \
    (out)[26] = c7_;                                                                         \
  } while (0)

/* The 27 values (x fastest) of a full size-2 node (2 x 2 x 2 cells), the common case: the
 * same integers as the general routine (edge midpoints floor((a + b + 1) / 2), face centres
 * floor((a + b + c + d + 2) / 4), the centre floor((sum + 4) / 8)), without its setup cost.
 * One body (TREE_INTERP_S2) for two accumulator widths: int64 for any corners, int32 where
 * |corners| < 2^27 (8- and 16-bit types), so that hot loops keep everything in registers. */
static inline void tree_interp_s2_i(const int64_t c[8], int64_t out[27]) {
  TREE_INTERP_S2(int64_t, c, out);
}
static inline void tree_interp_s2_i32(const int32_t c[8], int32_t out[27]) {
  TREE_INTERP_S2(int32_t, c, out);
}

/* One point (for predictions): same result as the row routine. */
int32_t tree_interp_point_i(const tree_corners_i *k, const tree_box *b, int64_t x, int64_t y,
                            int64_t z);
float tree_interp_point_f(const tree_corners_f *k, const tree_box *b, int64_t x, int64_t y,
                          int64_t z);

#endif
