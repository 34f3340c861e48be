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

/* The kernels and e0_T of each integer type T (tree/nodal_tmpl.h). */
#define NAME(f) TREE_CAT(f, T)
#define T uint8_t
#define ACC int32_t
#include "tree/nodal_tmpl.h"
#define T int8_t
#define ACC int32_t
#include "tree/nodal_tmpl.h"
#define T uint16_t
#define ACC int32_t
#include "tree/nodal_tmpl.h"
#define T int16_t
#define ACC int32_t
#include "tree/nodal_tmpl.h"
#define T int32_t
#define ACC int64_t
#include "tree/nodal_tmpl.h"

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

/* e0_s2row_T of each 8- and 16-bit type (tree/nodal_s2_tmpl.h) */
#define T uint8_t
#include "tree/nodal_s2_tmpl.h"
#undef T
#define T int8_t
#include "tree/nodal_s2_tmpl.h"
#undef T
#define T uint16_t
#include "tree/nodal_s2_tmpl.h"
#undef T
#define T int16_t
#include "tree/nodal_s2_tmpl.h"
#undef T
#undef NAME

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

/* tree_typed_get, which this file cannot call: tree.c calls into it (ctest layout) */
static double sample_at(hoct_type type, const void *d, int64_t i) {
  switch (type) {
  case HOCT_UINT8: return ((const uint8_t *)d)[i];
  case HOCT_INT8: return ((const int8_t *)d)[i];
  case HOCT_UINT16: return ((const uint16_t *)d)[i];
  case HOCT_INT16: return ((const int16_t *)d)[i];
  case HOCT_INT32: return ((const int32_t *)d)[i];
  case HOCT_FLOAT32: return ((const float *)d)[i];
  }
  return 0;
}

int tree_part_within(const hoct_volume *part, const int64_t off[3], const tree_box *b,
                     const double corners[8], double u) {
  const int64_t ex = part->dims[0], exy = ex * part->dims[1];
  const int64_t x0 = off[0], x1 = off[0] + part->dims[0] - 1;
  if (part->type == HOCT_FLOAT32) {
    const float *d = (const float *)part->data;
    tree_corners_f k;
    tree_interp_setup_f(&k, b, corners);
    float buf[CHUNK];
    for (int64_t z = 0; z < part->dims[2]; z++)
      for (int64_t y = 0; y < part->dims[1]; y++)
        for (int64_t xa = x0; xa <= x1; xa += CHUNK) {
          int64_t xb = xa + CHUNK - 1 < x1 ? xa + CHUNK - 1 : x1;
          tree_interp_row_f(&k, b, off[1] + y, off[2] + z, xa, xb, buf);
          const float *row = d + exy * z + ex * y - x0;
          for (int64_t x = xa; x <= xb; x++)
            if (fdiff(row[x], buf[x - xa]) > u) return 0;
        }
    return 1;
  }
  int64_t c[8];
  for (int q = 0; q < 8; q++) c[q] = (int64_t)corners[q];
  tree_corners_i k;
  tree_interp_setup_i(&k, b, c, tree_type_bits(part->type));
  int32_t buf[CHUNK];
  for (int64_t z = 0; z < part->dims[2]; z++)
    for (int64_t y = 0; y < part->dims[1]; y++)
      for (int64_t xa = x0; xa <= x1; xa += CHUNK) {
        int64_t xb = xa + CHUNK - 1 < x1 ? xa + CHUNK - 1 : x1;
        tree_interp_row_i(&k, b, off[1] + y, off[2] + z, xa, xb, buf);
        const int64_t at = exy * z + ex * y - x0;
        for (int64_t x = xa; x <= xb; x++) {
          double v = sample_at(part->type, part->data, at + x);
          if (fabs(v - (double)buf[x - xa]) > u) return 0;
        }
      }
  return 1;
}
