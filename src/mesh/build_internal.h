/* build_internal.h: the state the steps of hoct_mesh_build share, and the steps.
 *
 * build.c runs the steps in the order of include/hoct/mesh.h and docs/mesh.md, one file
 * each:
 *   1. caps.c     the caps (marching squares on the box faces);
 *      input.c    the input: vertex ids and the polygons (the source's, the caps, the free
 *                 triangles);
 *   2. lines.c    no T-junctions: every edge split at the vertices on it, line by line;
 *   3. twins.c    the global coplanar merge: half-edges and their twins,
 *      regions.c  and the regions grown as disks;
 *   4. loops.c    the regions' boundary loops, without their collinear vertices;
 *   5. ears.c     ear clipping;
 *   6. fans.c     the pairing of the triangles' edges, one output vertex per fan;
 *   7. output.c   the mesh.
 * A step allocates, and frees before it returns, whatever only it uses (per-worker scratch
 * included); what it hands to later steps is in mesh_state, below, with the step that makes
 * it and the steps that read it. Large arrays come from the state's block cache (S->bk) and
 * go back to it as soon as no later step needs them, so that later steps reuse their pages.
 * On failure a step frees its own scratch and returns the error; mesh_state_free releases
 * the rest. Every step's result is the same for every thread count. */
#ifndef HOCT_MESH_BUILD_INTERNAL_H
#define HOCT_MESH_BUILD_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "mesh/mesh_internal.h"
#include "util/array.h"
#include "util/par.h"

#define MESH_NOMEM(err) hoct_fail(err, HOCT_ERR_NOMEM, "mesh: out of memory")

/* Tasks per pass on the pool (runs of polygons, vertices, regions, corners). */
#define MESH_TASKS 64

/* Regions never leave their oriented plane, so polygons on different planes grow
 * independently: step 3 runs buckets of planes (family, side, d mod MESH_GROW_MOD; free
 * triangles, never merged, apart) on the pool. */
#define MESH_GROW_MOD 64
#define MESH_GROW_KEYS ((2 * HOCT_DIR_COUNT + 1) * MESH_GROW_MOD)

typedef struct mesh_state {
  hoct_error *err;
  util_par_pool *pool; /* one set of threads for every pass (and the source's) */
  int nthr;            /* util_par_pool_threads(pool): per-worker scratch is nthr wide */
  util_blocks bk;      /* the cache of large scratch blocks */
  int merge;           /* opts.merge */
  size_t maxv;         /* opts.max_polygon_vertices, defaulted and at least 3 */

  /* vertices (input.c): X[id] exact, ids in order of first appearance */
  hoct_xpoint *X;
  size_t nv, xcap;
  uint8_t *vsmall; /* 1: a packed-key vertex (mesh_vkey), so 64-bit arithmetic on it is exact */

  /* polygons (input.c; step 2 rewrites off and pv with the split edges): the source's, then
   * the caps, then the free triangles. Polygon p has vertex ids pv[off[p] .. off[p + 1]);
   * half-edge h runs from pv[h] to the next vertex of its polygon. */
  size_t np, pcap;
  uint32_t *off;     /* np + 1 */
  uint32_t *pv;
  size_t pvcap;
  size_t nh;         /* half-edges: off[np] */
  hoct_plane *plane; /* per polygon (meaningless where isfree) */
  uint8_t *isfree;   /* 1: a free triangle */
  uint8_t *axis;     /* projection: the dropped axis */
  int8_t *psign;     /* the sign of the normal along that axis */

  /* step 3, twins.c (read by regions.c, loops.c) */
  uint32_t *hend;    /* per half-edge: its end vertex */
  uint32_t *twin;    /* per half-edge: its twin's polygon when the two may merge, else
                        UINT32_MAX */
  uint32_t *pkey;    /* per polygon: its plane bucket for the region growth */

  /* step 3, regions.c (read by loops.c) */
  uint32_t *region;  /* per polygon: its region, numbered in seed order */
  uint32_t nreg;

  /* step 4, loops.c (read by ears.c, output.c): region r's loop is lv[loff[r] .. loff[r+1]) */
  uint32_t *lv;
  size_t nlv;
  size_t *loff;      /* nreg + 1 */
  uint32_t *lpoly;   /* per region: a polygon of it (for its plane, projection, messages) */

  /* step 5, ears.c (read by fans.c, output.c): region r's triangles are toff[r] ..
   * toff[r + 1], triangle t's corners tri[3 t .. 3 t + 2] (vertex ids) */
  size_t nt;
  size_t *toff;      /* nreg + 1 */
  uint32_t *tri;     /* 3 nt */
  uint32_t *tpoly;   /* per triangle: its region */

  /* step 6, fans.c (read by output.c): output vertices, one per class of corners */
  size_t nov;
  uint32_t *croot;   /* per corner: the smallest corner of its class */
  uint32_t *newid;   /* per class root corner: its output vertex */
  uint32_t *src;     /* per output vertex: its vertex id */

  /* the counts, each filled by the step that finds it */
  hoct_mesh_info info;
} mesh_state;

/* the exact point of vertex id v */
static inline const hoct_xpoint *mesh_vx(const mesh_state *S, uint32_t v) { return &S->X[v]; }

/* Step 1: the convex marching-squares pieces (sep_in) of every border face of vol at iso,
 * in *caps (free it), *ncaps of them. 1, or 0 when out of memory (*caps NULL). */
int mesh_caps(const hoct_volume *vol, double iso, hoct_xpolygon **caps, size_t *ncaps);

/* The input: the source's polygons (checked), then the caps, then the free triangles, with
 * vertex ids in order of first appearance; sets the vertices, the polygons, info.in_polygons,
 * info.in_triangles and info.cap_polygons. */
hoct_status mesh_input(mesh_state *S, const mesh_source *src, const hoct_xpolygon *caps,
                       size_t ncaps, const hoct_xpoint (*tris)[3], size_t ntris);

/* Step 2: every edge split at the vertices lying inside it (off, pv, nh rewritten;
 * info.split_vertices). */
hoct_status mesh_split_lines(mesh_state *S);

/* Step 3: the half-edges' ends and twins, the polygons' plane buckets
 * (info.nonmanifold_edges); then the regions. */
hoct_status mesh_twins(mesh_state *S);
hoct_status mesh_regions(mesh_state *S);

/* Step 4: each region's boundary as one loop, collinear vertices that are no polygon's corner
 * dropped (info.dropped_vertices). Releases hend, twin, region. */
hoct_status mesh_loops(mesh_state *S);

/* Step 5: the loops' triangles. */
hoct_status mesh_ears(mesh_state *S);

/* Step 6: the triangles' edges paired, non-manifold ones around their line; the output
 * vertices (info.duplicated_vertices). */
hoct_status mesh_fans(mesh_state *S);

/* Step 7: the mesh's arrays, geometry (vol's, or the identity when NULL) and counts. */
hoct_status mesh_output(mesh_state *S, const hoct_volume *vol, hoct_mesh **out);
/* Step 7, opts.relocate: m->pos, cell-edge midpoints moved to the interpolated crossing. */
hoct_status mesh_relocate(hoct_mesh *m, const hoct_volume *vol, double iso, hoct_error *err);

/* Everything the state still holds; the block cache last. */
void mesh_state_free(mesh_state *S);

#endif
