/* surface_internal.h: the surface stage's one door for later stages (the mesh), and helpers
 * shared by the files of the stage (not public). The encoding object itself and the steps
 * that build it are the stage's own (surface/hsurface.h). */
#ifndef HOCT_SURFACE_INTERNAL_H
#define HOCT_SURFACE_INTERNAL_H

#include "hoct/surface.h"
#include "util/exact.h"

/* Inline twins of hoct_config_planes, hoct_plane_translate and hoct_dir_vector (the same results) for the
 * extraction's and the merge's inner loops, where a call per plane was a tenth of the work. */
extern const int surf_dir_vec[HOCT_DIR_COUNT][3];
extern const int surf_config_nplanes[HOCT_CONFIG_COUNT];
static inline int surf_nplanes(int config) {
  return config >= 0 && config < HOCT_CONFIG_COUNT ? surf_config_nplanes[config] : 0;
}
static inline void surf_dir(int dir, int u[3]) {
  for (int a = 0; a < 3; a++) u[a] = dir >= 0 && dir < HOCT_DIR_COUNT ? surf_dir_vec[dir][a] : 0;
}
static inline hoct_plane surf_translate(hoct_plane p, const int64_t t[3]) {
  if (p.dir < HOCT_DIR_COUNT) {
    const int *u = surf_dir_vec[p.dir];
    p.d += u[0] * t[0] + u[1] * t[1] + u[2] * t[2];
  }
  return p;
}

/* The generated table (discmc_table.c in the build folder, written by gen/discmc_gen.c). */
extern const hoct_discmc_case surf_discmc_table[256];

/* A point in homogeneous 128-bit form, for the exact intermediate steps of clipping. */
typedef struct surf_hpoint {
  __int128 x[3];
  __int128 w;
} surf_hpoint;

/* Reduces a homogeneous point (w != 0) to w > 0 and gcd 1; returns 0 when it does not fit in
 * 64 bits. */
int surf_hpoint_reduce(const surf_hpoint *h, hoct_xpoint *out);

/* Distances in index units (closed.c): a triangle, and a uniform bucket grid over triangles
 * (the Hausdorff distance's, shared with the multiresolution surface's error test). */
typedef struct surf_dtri {
  double a[3], b[3], c[3];
} surf_dtri;
typedef struct surf_dgrid {
  double lo[3], cell;
  int64_t n[3];
  size_t *start, *idx;
  surf_dtri *t; /* not owned */
  size_t nt;
} surf_dgrid;
/* squared distance from p to t */
double surf_dtri_dist2(const double p[3], const surf_dtri *t);
/* a good bucket size for t (about 2 triangles a bucket, 1 to 8 index units) */
double surf_dgrid_cell(const surf_dtri *t, size_t nt);
/* 1 on success, 0 out of memory (free with surf_dgrid_free either way); nt >= 1 */
int surf_dgrid_build(surf_dgrid *g, surf_dtri *t, size_t nt, double cell);
void surf_dgrid_free(surf_dgrid *g);
/* distance from p to the nearest triangle of g, or any distance <= enough as soon as one
 * triangle is that close (for callers that keep a running maximum; 0: always the nearest) */
double surf_dgrid_dist(const surf_dgrid *g, const double p[3], double enough);

/* ---- the nodes' polygons through a rebuild cache (pcache.c), for the mesh ----------------- */

/* A per-thread cache of rebuilt extracted cells per (level, case) and of merged nodes in full
 * cubes: the same polygons as rebuilding, made once. */
typedef struct surf_pcache surf_pcache;
surf_pcache *surf_pcache_new(void);
void surf_pcache_free(surf_pcache *c);
/* the rebuilt polygons of terminal surface node idx at level (hoct_hsurface_node_polygons,
 * through the cache); 1 done, 0 failed */
int surf_node_polys_cached(const hoct_hsurface *s, surf_pcache *c, int level, size_t idx,
                           hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count);
/* how many polygons that gives and their vertex counts (5 bits each, the first in the lowest
 * bits), without making them where the cache knows; 1 done, 0 failed */
int surf_node_polys_shape(const hoct_hsurface *s, surf_pcache *c, int level, size_t idx,
                          int *count, uint32_t *nvpack);

#endif
