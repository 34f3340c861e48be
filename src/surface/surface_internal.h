/* surface_internal.h: helpers shared by the files of the surface stage (not public). */
#ifndef HOCT_SURFACE_INTERNAL_H
#define HOCT_SURFACE_INTERNAL_H

#include "hoct/surface.h"

/* Inline twins of hoct_config_planes, hoct_plane_translate and hoct_dir_vector (the same results) for the
 * extraction's and the merge's inner loops, where a call per plane was a tenth of the work. */
extern const int hoct_dir_vec_[HOCT_DIR_COUNT][3];
extern const int hoct_config_nplanes_[HOCT_CONFIG_COUNT];
static inline int hos_nplanes(int config) {
  return config >= 0 && config < HOCT_CONFIG_COUNT ? hoct_config_nplanes_[config] : 0;
}
static inline void hos_dir(int dir, int u[3]) {
  for (int a = 0; a < 3; a++) u[a] = dir >= 0 && dir < HOCT_DIR_COUNT ? hoct_dir_vec_[dir][a] : 0;
}
static inline hoct_plane hos_translate(hoct_plane p, const int64_t t[3]) {
  if (p.dir < HOCT_DIR_COUNT) {
    const int *u = hoct_dir_vec_[p.dir];
    p.d += u[0] * t[0] + u[1] * t[1] + u[2] * t[2];
  }
  return p;
}

/* gcd of |a| and |b| (0 when both are 0). */
int64_t hoct_gcd64_(int64_t a, int64_t b);

/* gcd of |a| and |b| in 128 bits (0 when both are 0). */
static inline __int128 hoct_gcd128_(__int128 a, __int128 b) {
  if (a < 0) a = -a;
  if (b < 0) b = -b;
  while (b) {
    __int128 t = a % b;
    a = b;
    b = t;
  }
  return a;
}

/* The generated table (discmc_table.c in the build folder, written by gen/discmc_gen.c). */
extern const hoct_discmc_case hoct_discmc_table_[256];

/* A point in homogeneous 128-bit form, for the exact intermediate steps of clipping. */
typedef struct hoct_hpoint_ {
  __int128 x[3];
  __int128 w;
} hoct_hpoint_;

/* Reduces a homogeneous point (w != 0) to w > 0 and gcd 1; returns 0 when it does not fit in
 * 64 bits. */
int hoct_hpoint_reduce_(const hoct_hpoint_ *h, hoct_xpoint *out);

/* Distances in index units (closed.c): a triangle, and a uniform bucket grid over triangles
 * (the Hausdorff distance's, shared with the multiresolution surface's error test). */
typedef struct hoct_dtri_ {
  double a[3], b[3], c[3];
} hoct_dtri_;
typedef struct hoct_dgrid_ {
  double lo[3], cell;
  int64_t n[3];
  size_t *start, *idx;
  hoct_dtri_ *t; /* not owned */
  size_t nt;
} hoct_dgrid_;
/* squared distance from p to t */
double hoct_dtri_dist2_(const double p[3], const hoct_dtri_ *t);
/* a good bucket size for t (about 2 triangles a bucket, 1 to 8 index units) */
double hoct_dgrid_cell_(const hoct_dtri_ *t, size_t nt);
/* 1 on success, 0 out of memory (free with hoct_dgrid_free_ either way); nt >= 1 */
int hoct_dgrid_build_(hoct_dgrid_ *g, hoct_dtri_ *t, size_t nt, double cell);
void hoct_dgrid_free_(hoct_dgrid_ *g);
/* distance from p to the nearest triangle of g, or any distance <= enough as soon as one
 * triangle is that close (for callers that keep a running maximum; 0: always the nearest) */
double hoct_dgrid_dist_(const hoct_dgrid_ *g, const double p[3], double enough);

#endif
