/* hoct/mesh.h: the mesh stage. Exact surface polygons in, an indexed triangle mesh (and its
 * simple polygons) out, checked and written as PLY, OBJ or STL in world coordinates.
 *
 * docs/mesh.md gives the algorithm, the choices and the measured counts; this header is the
 * contract.
 *
 * Input. A surface given as
 *   - convex exact polygons (hoct_xpolygon, surface.h): each on one of the 13 oriented plane
 *     families, counter-clockwise seen from the tip of its outward normal, and
 *   - optionally free triangles (three hoct_xpoint each, counter-clockwise seen from outside)
 *     that lie on no family plane; they are never merged with anything.
 * Together they form a closed surface except on the volume's border box. Coordinates are
 * DOUBLED index coordinates (X = 2 * index, surface.h).
 *
 * What hoct_mesh_build does, in order:
 *   1. Caps (opts.caps, needs opts.vol): on each of the 6 faces of the volume box, the convex
 *      marching-squares pieces of the inside region (samples >= opts.iso) of that face, with
 *      vertices at sample points and edge midpoints (sep_in: the two inside corners of an
 *      ambiguous square are separated), outward normal = the box face's outward normal.
 *      These are exactly the surface's own border edges, reversed, so a surface that touches
 *      the border becomes a closed solid. Then the input polygons, the caps and the free
 *      triangles, in that order, are checked and their vertices numbered in order of first
 *      appearance.
 *   2. No T-junctions: every polygon edge is split at every vertex of the surface that lies
 *      on it (found per straight line, by sorting the edge end points along each line).
 *   3. Global coplanar merge (opts.merge, default on): polygons on the same oriented plane
 *      that share an edge (used by exactly those two polygons, once in each direction) are
 *      joined into regions. A region is grown one polygon at a time and a polygon joins only
 *      when the result stays a topological disk (it meets the region along one contiguous
 *      chain of edges and nowhere else), so every region boundary is one simple loop without
 *      holes: a maximal coplanar region with holes or pinches comes out as several simple
 *      pieces. A region stops growing at opts.max_polygon_vertices boundary vertices.
 *   4. Collinear boundary vertices are dropped only when they are a corner (non-collinear
 *      vertex) of no polygon of the surface, so no T-junction comes back.
 *   5. Each polygon is triangulated by ear clipping in the 2D projection that drops a
 *      dominant axis of its normal, with exact integer orientation tests: every triangle has
 *      strictly positive area (asserted exactly; a failure is an error, never a silent skip).
 *   6. Non-manifold edges (T|T cells, docs/surface.md: four facets along one line, an even
 *      number in general) are paired geometrically: sorted by angle around the edge, each
 *      facet that runs along the edge's direction is paired with the next facet, across the
 *      OUTSIDE wedge they bound; on a T|T line these are the two facets of one cell (each T
 *      cell's surface wraps a small outside region, and the two regions touch along the
 *      line). Vertices are then duplicated per fan (one copy per edge-connected umbrella of
 *      triangles around a vertex), so every edge of the written mesh is used by at most two
 *      triangles, once in each direction: an oriented 2-manifold away from the border.
 *      Duplicated vertices keep the same exact coordinates (two copies per T|T line).
 *   7. The mesh: both outputs are kept, the polygons (simple, no holes, counted as written)
 *      and their triangles; vertices are shared (indexed) and exact.
 */
#ifndef HOCT_MESH_H
#define HOCT_MESH_H

#include "hoct/common.h"
#include "hoct/surface.h"
#include "hoct/volume.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- building (src/mesh/build.c, one file per step: mesh/build_internal.h) ------------- */

/* Options for hoct_mesh_build; start from hoct_mesh_opts_init. NULL options mean the
 * defaults (merge on, no caps, no normals, no volume). */
typedef struct hoct_mesh_opts {
  int merge;                /* 1 (default): global coplanar merge; 0: keep the input polygons */
  int caps;                 /* 1: add caps on the volume's border (needs vol and iso) */
  int normals;              /* 1: per-vertex normals from vol's gradient (needs vol) */
  const hoct_volume *vol;   /* geometry for the files, the border box for the checks, caps
                               and normals; NULL: identity geometry, unknown space, no box */
  double iso;               /* the isovalue (caps only): inside is v >= iso */
  int relocate;             /* 1: move every vertex that is a cell-edge midpoint to the
                               interpolated crossing on that edge (DiscMC's CAGD 2000 step;
                               needs vol and iso). Only the written coordinates, areas and
                               volumes change: the exact midpoint vertices, the planes and the
                               connectivity stay, so the merge remains lossless; the relocated
                               surface is no longer planar per polygon */
  int max_polygon_vertices; /* a merged polygon stops growing at this many vertices
                               (0: default 1024; keeps ear clipping fast on huge planes) */
  int threads;              /* threads for the build (<= 1, the default: the calling thread
                               only); the mesh is the same, byte for byte, for every count */
} hoct_mesh_opts;

/* Sets the defaults: merge = 1, everything else 0 / NULL. */
HOCT_API void hoct_mesh_opts_init(hoct_mesh_opts *opts);

/* What the build did (counts). */
typedef struct hoct_mesh_info {
  size_t in_polygons;     /* family-plane polygons given */
  size_t in_triangles;    /* free triangles given */
  size_t cap_polygons;    /* marching-squares pieces added as caps */
  size_t split_vertices;  /* vertices inserted into edges (T-junctions removed) */
  size_t dropped_vertices;/* collinear vertices dropped from merged boundaries */
  size_t nonmanifold_edges; /* edges used by more than two polygons before pairing */
  size_t duplicated_vertices; /* vertex copies made to separate non-manifold fans */
} hoct_mesh_info;

/* The mesh. Read the fields; do not change them; free with hoct_mesh_free. */
typedef struct hoct_mesh {
  size_t nverts;
  hoct_xpoint *verts;      /* exact, doubled index coordinates */
  float (*normals)[3];     /* unit outward normals in WORLD space, or NULL */
  double (*pos)[3];        /* relocated positions in index units (opts.relocate), or NULL:
                              then positions are the exact verts */
  size_t ntris;
  uint32_t (*tris)[3];     /* counter-clockwise seen from outside (in index space) */
  uint32_t *tri_poly;      /* the polygon each triangle comes from */
  size_t npolys;
  size_t *poly_off;        /* polygon p has vertices poly_verts[poly_off[p] .. poly_off[p+1]) */
  uint32_t *poly_verts;
  hoct_plane *poly_plane;  /* its oriented plane (meaningless where poly_free[p]) */
  uint8_t *poly_free;      /* 1: comes from a free triangle */
  /* geometry: world = origin + D * (index o spacing), index = X / 2 */
  double origin[3], spacing[3], direction[3][3];
  hoct_space space;
  int has_box;             /* 1 when built with a volume: the border box is known */
  int64_t box_lo[3], box_hi[3]; /* doubled coordinates: 0 and 2 * (dims - 1) */
  hoct_mesh_info info;
} hoct_mesh;

/* Builds the mesh of a surface (the steps above). polys: npolys convex family-plane polygons
 * (may be NULL when npolys is 0); tris: ntris free triangles, 3 points each, or NULL. Fails
 * with HOCT_ERR_ARG on a malformed input polygon (n < 3, bad plane, w <= 0, a degenerate free
 * triangle), an input that is not a surface the steps can handle (a merged loop that is not
 * simple, an ear clipping that finds no ear: the message says which polygon), and
 * HOCT_ERR_NOMEM. On failure *out is NULL. */
HOCT_API hoct_status hoct_mesh_build(const hoct_xpolygon *polys, size_t npolys,
                                     const hoct_xpoint (*tris)[3], size_t ntris,
                                     const hoct_mesh_opts *opts, hoct_mesh **out, hoct_error *err);

/* The mesh of a surface encoding: the same mesh, byte for byte, as hoct_mesh_build of
 * hoct_hsurface_polygons(s) (the nodes' polygons, then the crack patches), without making that
 * array (the polygons are rebuilt a window at a time into one buffer, on opts->threads
 * threads): the fastest way from an encoding to triangles. Fails as hoct_mesh_build does,
 * and with HOCT_ERR_ARG when a node's rebuild fails. */
HOCT_API hoct_status hoct_mesh_build_hsurface(const hoct_hsurface *s, const hoct_mesh_opts *opts,
                                              hoct_mesh **out, hoct_error *err);

/* Frees a mesh; NULL is ignored. */
HOCT_API void hoct_mesh_free(hoct_mesh *mesh);

/* World coordinates of vertex v (index = X / 2, then the volume's geometry). */
HOCT_API void hoct_mesh_vertex_world(const hoct_mesh *mesh, size_t v, double world[3]);

/* ---- checks (src/mesh/check.c) --------------------------------------------------------- */

typedef struct hoct_mesh_stats {
  size_t vertices, edges, triangles, polygons;
  size_t boundary_edges;        /* edges used by one triangle */
  size_t boundary_off_box;      /* of those, the ones not in a face of the border box (all of
                                   them when the mesh has no box) */
  size_t nonmanifold_edges;     /* edges used by more than two triangles */
  size_t misoriented_edges;     /* edges used twice in the same direction */
  int orientation_ok;           /* every edge used twice is used once in each direction */
  size_t zero_area_triangles;   /* exact test; 0 for a good mesh */
  double min_area;              /* smallest triangle area, index units (exact positions) */
  int64_t euler;                /* V - E + F over the triangles (referenced vertices) */
  size_t components;            /* edge-connected components of triangles */
  double volume;                /* enclosed volume, index units (divergence theorem), of
                                   the positions written: relocated ones when relocated */
  double area;                  /* index units, the same positions */
  double world_volume, world_area; /* the same in world units */
} hoct_mesh_stats;

/* Computes the statistics of a mesh. Fails with HOCT_ERR_NOMEM only. */
HOCT_API hoct_status hoct_mesh_check(const hoct_mesh *mesh, hoct_mesh_stats *st, hoct_error *err);

/* ---- files (src/mesh/write.c) ---------------------------------------------------------- */

typedef enum hoct_mesh_format {
  HOCT_MESH_AUTO = 0, /* from the file name (hoct_mesh_format_from_name); a name with another
                         extension is refused (HOCT_ERR_ARG), one without any is PLY (a
                         device such as /dev/null, standard output) */
  HOCT_MESH_PLY = 1,  /* binary little-endian PLY, float32 coordinates; faces: a uchar count
                         for triangles, a uint count for polygons (VTK's PLY reader keeps
                         only 8 bits of any count: polygons over 255 vertices need .vtp, .vtk
                         or .obj there) */
  HOCT_MESH_OBJ = 2,  /* Wavefront OBJ, text */
  HOCT_MESH_STL = 3,  /* binary STL (triangles only, per-face normals, no shared vertices) */
  HOCT_MESH_VTK = 4,  /* VTK legacy POLYDATA, binary (big-endian, file version 4.2) */
  HOCT_MESH_VTP = 5   /* VTK XML PolyData (.vtp), raw appended little-endian arrays */
} hoct_mesh_format;

/* The format a file name asks for, case-insensitively: .ply, .obj, .stl, .vtk, .vtp;
 * HOCT_MESH_AUTO when the name ends in none of them. */
HOCT_API hoct_mesh_format hoct_mesh_format_from_name(const char *path);
/* "ply", "obj", "stl", "vtk", "vtp"; NULL for another value. */
HOCT_API const char *hoct_mesh_format_name(hoct_mesh_format f);

typedef struct hoct_mesh_write_opts {
  hoct_mesh_format format;
  int polygons;   /* PLY, OBJ, VTK, VTP: write the merged polygons as faces instead of
                     triangles (STL: refused, HOCT_ERR_ARG) */
  int no_normals; /* do not write the vertex normals even when the mesh has them */
} hoct_mesh_write_opts;

/* Writes the mesh in world coordinates, atomically (a temporary beside the target, fsync,
 * rename): on failure no new file appears and an existing one is unchanged; the message
 * names the file and the reason. The file says which space the coordinates are in with a
 * SPACE=RAS or SPACE=LPS tag, as 3D Slicer reads it (a PLY comment, an OBJ comment, the STL
 * header, the VTK title line, a VTP comment); an unknown space gets no tag (Slicer then
 * assumes LPS) and says so in words. When the index-to-world matrix D * diag(spacing)
 * has a negative determinant, faces are written with reversed winding so that they stay
 * counter-clockwise around the outward normal in world space. VTK files get 64-bit cell
 * arrays where 32-bit offsets would overflow (.vtp Int64, .vtk version 5.1); more than
 * INT32_MAX vertices is refused (HOCT_ERR_UNSUPPORTED). opts may be NULL (triangles,
 * normals when present, format from the name). */
HOCT_API hoct_status hoct_mesh_write(const hoct_mesh *mesh, const char *path,
                                     const hoct_mesh_write_opts *opts, hoct_error *err);

#ifdef __cplusplus
}
#endif
#endif
