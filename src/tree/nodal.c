/* Nodal errors: how far a node's samples lie from the interpolation of its corners. */
#include <math.h>
#include <string.h>
#include "tree_internal.h"

#define CHUNK 512

int hoct_type_bits(hoct_type t) {
  switch (t) {
  case HOCT_UINT8: case HOCT_INT8: return 8;
  case HOCT_UINT16: case HOCT_INT16: return 16;
  case HOCT_INT32: return 32;
  case HOCT_FLOAT32: return 0;
  }
  return 0;
}

/* Power-of-two boxes (all but the clipped ones): the interpolation along a row is
 * (P + S dx) >> shift, fused with the comparison; the same integers as hoct_interp_row_i. */
#define E0_SHIFT(T)                                                                     \
  static double e0_shift_##T(const T *d, int64_t nx, int64_t nxy, const hoct_box *b,    \
                             const hoct_corners_i *k) {                                 \
    int64_t e = 0, n = b->x1 - b->x0 + 1;                                               \
    int sh = k->shift;                                                                  \
    for (int64_t z = b->z0; z <= b->z1; z++)                                            \
      for (int64_t y = b->y0; y <= b->y1; y++) {                                        \
        const T *row = d + b->x0 + nx * y + nxy * z;                                    \
        int64_t P, S;                                                                   \
        hoct_interp_row_start(k, b, y, z, &P, &S);                                      \
        for (int64_t i = 0; i < n; i++) {                                               \
          int64_t diff = (int64_t)row[i] - ((P + S * i) >> sh);                         \
          diff = diff < 0 ? -diff : diff;                                               \
          e = diff > e ? diff : e;                                                      \
        }                                                                               \
      }                                                                                 \
    return (double)e;                                                                   \
  }

E0_SHIFT(uint8_t)
E0_SHIFT(int8_t)
E0_SHIFT(uint16_t)
E0_SHIFT(int16_t)
E0_SHIFT(int32_t)

#define E0_INT(T)                                                                       \
  static double e0_##T(const hoct_volume *vol, const hoct_box *b, int cbits) {          \
    const T *d = (const T *)vol->data;                                                  \
    int64_t nx = vol->dims[0], nxy = nx * vol->dims[1];                                 \
    int64_t c[8];                                                                       \
    for (int q = 0; q < 8; q++)                                                         \
      c[q] = d[((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +             \
               nxy * ((q & 4) ? b->z1 : b->z0)];                                        \
    if (b->x1 - b->x0 == 2 && b->y1 - b->y0 == 2 && b->z1 - b->z0 == 2) {               \
      int64_t v[27], e = 0;                                                             \
      hoct_interp_s2_i(c, v);                                                           \
      for (int z = 0; z < 3; z++)                                                       \
        for (int y = 0; y < 3; y++) {                                                   \
          const T *row = d + b->x0 + nx * (b->y0 + y) + nxy * (b->z0 + z);              \
          for (int x = 0; x < 3; x++) {                                                 \
            int64_t diff = (int64_t)row[x] - v[x + 3 * y + 9 * z];                      \
            if (diff < 0) diff = -diff;                                                 \
            if (diff > e) e = diff;                                                     \
          }                                                                             \
        }                                                                               \
      return (double)e;                                                                 \
    }                                                                                   \
    hoct_corners_i k;                                                                   \
    hoct_interp_setup_i(&k, b, c, cbits);                                               \
    if (k.shift >= 0) return e0_shift_##T(d, nx, nxy, b, &k);                           \
    int32_t buf[CHUNK];                                                                 \
    int64_t e = 0;                                                                      \
    for (int64_t z = b->z0; z <= b->z1; z++)                                            \
      for (int64_t y = b->y0; y <= b->y1; y++) {                                        \
        const T *row = d + nx * y + nxy * z;                                            \
        for (int64_t xa = b->x0; xa <= b->x1; xa += CHUNK) {                            \
          int64_t xb = xa + CHUNK - 1 < b->x1 ? xa + CHUNK - 1 : b->x1;                 \
          hoct_interp_row_i(&k, b, y, z, xa, xb, buf);                                  \
          for (int64_t x = xa; x <= xb; x++) {                                          \
            int64_t diff = (int64_t)row[x] - buf[x - xa];                               \
            if (diff < 0) diff = -diff;                                                 \
            if (diff > e) e = diff;                                                     \
          }                                                                             \
        }                                                                               \
      }                                                                                 \
    return (double)e;                                                                   \
  }

E0_INT(uint8_t)
E0_INT(int8_t)
E0_INT(uint16_t)
E0_INT(int16_t)
E0_INT(int32_t)

/* |a - b| for floats, where differing bits with equal values (-0 vs +0) still count, so that
 * a threshold of 0 means bit-exact */
static inline double fdiff(float a, float b) {
  double d = fabs((double)a - (double)b);
  if (d == 0 && memcmp(&a, &b, sizeof a) != 0) d = 4.9406564584124654e-324;
  return d;
}

static double e0_float(const hoct_volume *vol, const hoct_box *b) {
  const float *d = (const float *)vol->data;
  int64_t nx = vol->dims[0], nxy = nx * vol->dims[1];
  double c[8];
  for (int q = 0; q < 8; q++)
    c[q] = d[((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +
             nxy * ((q & 4) ? b->z1 : b->z0)];
  hoct_corners_f k;
  hoct_interp_setup_f(&k, b, c);
  float buf[CHUNK];
  double e = 0;
  for (int64_t z = b->z0; z <= b->z1; z++)
    for (int64_t y = b->y0; y <= b->y1; y++) {
      const float *row = d + nx * y + nxy * z;
      for (int64_t xa = b->x0; xa <= b->x1; xa += CHUNK) {
        int64_t xb = xa + CHUNK - 1 < b->x1 ? xa + CHUNK - 1 : b->x1;
        hoct_interp_row_f(&k, b, y, z, xa, xb, buf);
        for (int64_t x = xa; x <= xb; x++) {
          double diff = fdiff(row[x], buf[x - xa]);
          if (diff > e) e = diff;
        }
      }
    }
  return e;
}

double hoct_node_e0(const hoct_volume *vol, const hoct_box *b) {
  int cb = hoct_type_bits(vol->type);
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
