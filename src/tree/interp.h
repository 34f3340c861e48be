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
typedef struct hoct_box {
  int64_t x0, y0, z0, x1, y1, z1;
} hoct_box;

/* Corner values, index bit 0 = x1 side, bit 1 = y1 side, bit 2 = z1 side. */
typedef struct hoct_corners_i {
  int64_t c[8];
  int64_t sx, sy, sz;
  int shift;        /* log2(2D) when 2D is a power of two, else -1 */
  int wide;         /* 1 when 2N + D may leave int64: the 128-bit path is used */
  int64_t M;        /* 2D */
} hoct_corners_i;

typedef struct hoct_corners_f {
  double c[8];
  double sx, sy, sz, D;
} hoct_corners_f;

/* Prepares integer corners; cbits = bits of the largest corner magnitude (8, 16 or 32). */
void hoct_interp_setup_i(hoct_corners_i *k, const hoct_box *b, const int64_t c[8], int cbits);
/* Values of row (y, z) for x = xa .. xb (absolute sample coordinates inside the box). */
void hoct_interp_row_i(const hoct_corners_i *k, const hoct_box *b, int64_t y, int64_t z,
                       int64_t xa, int64_t xb, int32_t *out);

void hoct_interp_setup_f(hoct_corners_f *k, const hoct_box *b, const double c[8]);
void hoct_interp_row_f(const hoct_corners_f *k, const hoct_box *b, int64_t y, int64_t z,
                       int64_t xa, int64_t xb, float *out);
/* One point (for predictions): same result as the row routine. */
int32_t hoct_interp_point_i(const hoct_corners_i *k, const hoct_box *b, int64_t x, int64_t y,
                            int64_t z);
float hoct_interp_point_f(const hoct_corners_f *k, const hoct_box *b, int64_t x, int64_t y,
                          int64_t z);

#endif
