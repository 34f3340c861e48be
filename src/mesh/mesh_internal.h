/* Internal helpers of the mesh stage: a hash table of small integer keys, exact predicates
 * on mesh_xpoints. */
#ifndef HOCT_MESH_INTERNAL_H
#define HOCT_MESH_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include "hoct/mesh.h"
#include "util/util.h"

typedef util_i128 mesh_i128;

/* Arrays that may be large come from util_big_alloc and friends (util.h: huge pages). */

/* the finaliser of the stage's hashes (a 64-bit avalanche mix) */
static inline uint64_t mesh_mix(uint64_t h) {
  h ^= h >> 31;
  h *= 0x7fb5d329728ea185ULL;
  h ^= h >> 27;
  h *= 0x81dadef4bc2dd44dULL;
  h ^= h >> 33;
  return h;
}

/* Open-addressing table from keys of L int64 each to dense ids 0, 1, 2, ... in order of
 * first insertion. Keys are kept in keys[id * L]. */
typedef struct mesh_table {
  int L;
  int64_t *keys;
  size_t count, kcap;
  uint64_t *slots; /* hash fingerprint << 32 | (id + 1), 0 = empty */
  size_t nslots;   /* power of two */
} mesh_table;

int mesh_table_init(mesh_table *t, int L, size_t expect); /* 1 ok, 0 nomem */
/* Returns the id of key, inserting it when new (*added = 1); -1 on nomem. */
int64_t mesh_table_insert(mesh_table *t, const int64_t *key, int *added);
int64_t mesh_table_find(const mesh_table *t, const int64_t *key);
/* The hash of a key, and mesh_table_insert with it given (computed ahead, e.g. on other threads). */
uint64_t mesh_table_hash(const mesh_table *t, const int64_t *key);
int64_t mesh_table_insert_h(mesh_table *t, const int64_t *key, uint64_t h, int *added);
void mesh_table_free(mesh_table *t);

/* Union-find with path halving. */
static inline uint32_t mesh_root(uint32_t *p, uint32_t a) {
  while (p[a] != a) {
    p[a] = p[p[a]];
    a = p[a];
  }
  return a;
}
static inline void mesh_union(uint32_t *p, uint32_t a, uint32_t b) {
  a = mesh_root(p, a);
  b = mesh_root(p, b);
  if (a != b) {
    if (a < b) p[b] = a;
    else p[a] = b;
  }
}

/* Exact: 1 when a, b, c are collinear (3D). */
int mesh_collinear(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c);
/* Exact cross product (b - a) x (c - a) times the positive factor wa^2 wb wc. */
void mesh_cross(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c, mesh_i128 n[3]);
/* A point as doubles, index units (X / 2w). */
static inline void mesh_index(const hoct_xpoint *p, double o[3]) {
  for (int k = 0; k < 3; k++) o[k] = (double)p->x[k] / (2.0 * (double)p->w);
}



/* A run of family-plane polygons, given either as an array of hoct_xpolygon (polys) or
 * compactly: polygon i on plane[i] with nv[i] vertices, pts holding them one polygon after
 * the other (the surface encoding's rebuilt polygons, without the 16-vertex slots). */
typedef struct mesh_chunk {
  size_t n;
  const hoct_xpolygon *polys;
  const hoct_plane *plane;
  const uint8_t *nv;
  const hoct_xpoint *pts;
  /* Optional, compact chunks only, made where the chunk is made (on the pool) so that the
   * build's one-thread vertex ids do less: the first nchecked polygons passed
   * mesh_family_ok, and vk (or NULL) holds mesh_vkey of each point. */
  size_t nchecked;
  const uint64_t *vk;
} mesh_chunk;

/* Vertices with integer coordinates (w = 1) in [0, 2^21), every sample point and edge
 * midpoint of a volume up to a million samples a side, are keyed by one packed word;
 * MESH_VK_NONE for the others. */
#define MESH_VK_BITS 21
#define MESH_VK_NONE UINT64_MAX
static inline uint64_t mesh_vkey(const hoct_xpoint *p) {
  const uint64_t lim = (uint64_t)1 << MESH_VK_BITS;
  if (p->w == 1 && (uint64_t)p->x[0] < lim && (uint64_t)p->x[1] < lim &&
      (uint64_t)p->x[2] < lim)
    return (uint64_t)p->x[0] | (uint64_t)p->x[1] << MESH_VK_BITS |
           (uint64_t)p->x[2] << (2 * MESH_VK_BITS);
  return MESH_VK_NONE;
}

/* 1 when family-plane polygon (pl, n, pts) passes the build's input checks: 3 .. 16
 * vertices, a valid plane, every vertex on it (exactly) with w > 0. */
int mesh_family_ok(const hoct_plane *pl, int n, const hoct_xpoint *pts);

struct util_par_pool;

/* Where hoct_mesh_build's family-plane polygons come from: a caller's array, or polygons
 * made on demand (a surface encoding's, without an array of all of them). next gives the
 * following polygons as *nchunks chunks, in order (*nchunks = 0: no more); it may use the
 * pool. It also runs side(side_ctx) once, when side is not NULL, on one of the pool's threads
 * while it makes the new chunks: the build consumes the previous call's chunks there, so
 * those stay valid until the call after the one that returned them ends. est_polys /
 * est_verts: expected totals, for sizing only. */
typedef struct mesh_source {
  size_t est_polys, est_verts;
  hoct_status (*next)(void *ctx, struct util_par_pool *pool, const mesh_chunk **chunks,
                      size_t *nchunks, void (*side)(void *), void *side_ctx, hoct_error *err);
  void *ctx;
} mesh_source;

/* hoct_mesh_build from a source: the same mesh as from an array of the same polygons. */
hoct_status mesh_build_source(const mesh_source *src, const hoct_xpoint (*tris)[3],
                                   size_t ntris, const hoct_mesh_opts *opts, hoct_mesh **out,
                                   hoct_error *err);

/* Fills mesh->normals from vol's gradient (normals.c). */
hoct_status mesh_gradient_normals(hoct_mesh *mesh, const hoct_volume *vol,
                                       hoct_error *err);
/* The 3x3 index-to-world matrix D * diag(spacing) of a mesh and its determinant (mesh.c). */
double mesh_matrix(const hoct_mesh *mesh, double M[3][3]);

/* 1 when a VTK file of nfaces faces with ncorners corners in all needs 64-bit cell arrays
 * (write.c): a .vtp when an offset (up to ncorners) passes INT32_MAX, a legacy .vtk when its
 * POLYGONS size (nfaces + ncorners) does. Vertex indices always fit: hoct_mesh_write refuses
 * more than INT32_MAX vertices. */
int mesh_vtk_wide(hoct_mesh_format fmt, uint64_t nfaces, uint64_t ncorners);
/* hoct_mesh_write with wide = 1: the VTK formats written with 64-bit cell arrays whatever
 * the counts (the tests read a small mesh written so back in VTK). */
hoct_status mesh_write(const hoct_mesh *mesh, const char *path,
                       const hoct_mesh_write_opts *opts, int wide, hoct_error *err);
#endif
