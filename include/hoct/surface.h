/* hoct/surface.h: the surface encoding, first half. Discretized Marching Cubes (DiscMC) and the
 * terminal surface configurations of the Hybrid Octree.
 *
 * Based on: C. Montani, R. Scateni, R. Scopigno, "Discretized Marching Cubes", IEEE Vis 1994;
 * I. Boada, I. Navazo, "An octree isosurface codification based on discrete planes", SCCG 2001;
 * I. Boada, "An octree-based multiresolution hybrid framework", FGCS 20 (2004), 3.2-3.3.
 * docs/surface.md gives the rules, the counts and the reasons; this header is the contract.
 *
 * Coordinates. Everything here is in DOUBLED integer coordinates X = 2 * (i, j, k): samples sit
 * on even coordinates, cell-edge midpoints (the only DiscMC vertices) on integer points with
 * exactly one odd component. No floating point takes part in any decision.
 *
 * Planes. Every DiscMC facet lies in a plane u . X = d with u one of 13 directions (below) and
 * d an integer. A plane is stored oriented: sign says whether the outward normal (pointing from
 * inside, v >= iso, towards outside, smaller values) is +u or -u. The inside half-space of a
 * plane is { X : sign * (u . X - d) <= 0 }.
 *
 * Cells. Corner c (0..7) of a cell has offset (c & 1, (c >> 1) & 1, (c >> 2) & 1); the case
 * index of a cell is the sum of 1 << c over its inside corners (v >= iso). Edge e (0..11)
 * runs along axis a = e / 4; its other two coordinates are the bits of e % 4 (the lower of the
 * two other axes in bit 0). Face f (0..5) is the face of axis f / 2 at side f % 2.
 */
#ifndef HOCT_SURFACE_H
#define HOCT_SURFACE_H

#include "hoct/common.h"
#include "hoct/volume.h"
#include "hoct/tree.h"
#include "hoct/focus.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- directions and planes (geom.c) ---------------------------------------------------- */

/* The 13 directions, each with its first non-zero component positive:
 *   0..2   (1,0,0) (0,1,0) (0,0,1)
 *   3..8   (1,1,0) (1,-1,0) (1,0,1) (1,0,-1) (0,1,1) (0,1,-1)
 *   9..12  (1,1,1) (1,1,-1) (1,-1,1) (1,-1,-1)                                           */
#define HOCT_DIR_COUNT 13

/* The integer vector of direction dir (0..12). */
HOCT_API void hoct_dir_vector(int dir, int u[3]);
/* The direction of the integer vector n (any non-zero multiple of a direction, either sign):
 * returns its id and sets *sign to +1 when n points along the direction, -1 when against it.
 * Returns -1 when n is zero or outside the 13 families. */
HOCT_API int hoct_dir_of(const int64_t n[3], int *sign);

typedef struct hoct_plane {
  int64_t d;   /* offset: the plane is u . X = d, X in doubled coordinates */
  uint8_t dir; /* 0..12 */
  int8_t sign; /* +1: outward normal is +u; -1: outward normal is -u */
} hoct_plane;

/* Orders oriented planes by (dir, d, sign); returns <0, 0, >0. Equal means the same plane with
 * the same orientation: coplanarity is this test. */
HOCT_API int hoct_plane_cmp(const hoct_plane *a, const hoct_plane *b);
/* The plane moved by the doubled-coordinate vector t (d += u . t). */
HOCT_API hoct_plane hoct_plane_translate(hoct_plane p, const int64_t t[3]);

/* ---- exact points and convex polygons (geom.c; comparison in compare.c) ---------------- */

/* An exact rational point x / w in doubled coordinates: w > 0 and gcd(x0, x1, x2, w) = 1, so
 * that two points are equal exactly when their four integers are. */
typedef struct hoct_xpoint {
  int64_t x[3];
  int64_t w;
} hoct_xpoint;

/* The point of an integer position (w = 1). */
HOCT_API hoct_xpoint hoct_xpoint_int(int64_t x, int64_t y, int64_t z);
/* 1 when a and b are the same point. */
HOCT_API int hoct_xpoint_eq(const hoct_xpoint *a, const hoct_xpoint *b);

/* Most vertices a polygon of this module holds (a rebuilt patch has at most 9: a plane cut by
 * a box has at most 6, and each of at most 3 crease clips adds one; clipping a patch to a box
 * adds at most 6 more). */
#define HOCT_XPOLYGON_MAX 16

/* A convex planar polygon with exact vertices, in counter-clockwise order seen from the tip of
 * its plane's outward normal, without repeated or collinear vertices, n >= 3. */
typedef struct hoct_xpolygon {
  hoct_plane plane;
  int n;
  hoct_xpoint v[HOCT_XPOLYGON_MAX];
} hoct_xpolygon;

/* Compares two sets of polygons as surfaces: sets *same to 1 when, for every oriented plane,
 * the polygons of a on it and those of b on it cover the same points with the same
 * multiplicity (their boundary chains agree after every edge is split at every vertex of
 * either set lying on it and opposite edges cancel). For polygons that do not overlap each
 * other (a tiling), that is "cover the same point set". Polygons may be any simple polygons
 * given counter-clockwise around their plane's outward normal; triangles are fine. Fails with
 * HOCT_ERR_NOMEM only. */
HOCT_API hoct_status hoct_xpolygons_same(const hoct_xpolygon *a, size_t na, const hoct_xpolygon *b,
                                         size_t nb, int *same, hoct_error *err);

/* Boundary of a surface: sets *open_edges to the number of elementary edges (each polygon edge
 * split at every vertex of the set lying on it) that are left after opposite edges cancel and
 * that do not lie in a face of the box [lo, lo + 2 cells] (doubled coordinates). 0 means the
 * surface is closed against the box boundary. */
HOCT_API hoct_status hoct_xpolygons_open_edges(const hoct_xpolygon *p, size_t n,
                                               const int64_t lo[3], int64_t cells,
                                               size_t *open_edges, hoct_error *err);

/* ---- terminal surface configurations (names in geom.c, the rebuild in rebuild.c) ------- */

/* Values are stable (they go into files). */
typedef enum hoct_config {
  HOCT_CONFIG_NONE = 0, /* not crossed, or no terminal configuration */
  HOCT_CONFIG_F = 1,    /* face: one plane */
  HOCT_CONFIG_E = 2,    /* edge: two planes, one crease */
  HOCT_CONFIG_DE = 3,   /* double edge: three planes, two creases in a chain */
  HOCT_CONFIG_B2 = 4,   /* band: 2, 3 or 4 planes that do not meet inside the node */
  HOCT_CONFIG_B3 = 5,
  HOCT_CONFIG_B4 = 6,
  HOCT_CONFIG_BSTAR = 7, /* special band: an F beside an E */
  HOCT_CONFIG_T = 8,     /* triple edge (hoct's sixth): a centre plane, three creases around it */
  HOCT_CONFIG_COUNT = 9
} hoct_config;

#define HOCT_SURFACE_MAX_PLANES 4
#define HOCT_SURFACE_MAX_CREASES 3

/* A terminal surface node. Plane order and creases, per configuration:
 *   F      P0                                 no crease
 *   E      P0 < P1                            crease 0: P0-P1
 *   DE     P0 middle; P1 < P2 the outer ones  crease 0: P0-P1, crease 1: P0-P2
 *   B_n    P0 < ... < P(n-1)                  no crease
 *   B*     P0 the F sheet; P1 < P2 the E      crease 0: P1-P2
 *   T      P0 centre; P1 < P2 < P3            crease c: P0-P(c+1)
 * "<" is hoct_plane_cmp. Bit c of unions is 1 when the inside at crease c is the union of the
 * two inside half-spaces (a concave crease), 0 when it is their intersection (convex). */
typedef struct hoct_surface_node {
  uint8_t config; /* hoct_config */
  uint8_t unions; /* one bit per crease */
  hoct_plane planes[HOCT_SURFACE_MAX_PLANES];
} hoct_surface_node;

/* Short name: "none", "F", "E", "DE", "B2", "B3", "B4", "B*", "T". */
HOCT_API const char *hoct_config_name(int config);
/* Number of planes of a configuration (0 for NONE or an unknown value). */
HOCT_API int hoct_config_planes(int config);
/* Number of creases of a configuration and, when pairs is not NULL, their plane pairs. */
HOCT_API int hoct_config_creases(int config, int pairs[HOCT_SURFACE_MAX_CREASES][2]);

/* The exact surface of a node in the box [lo, lo + 2 * cells] (doubled coordinates, lo even,
 * 1 <= cells <= 2^20). Patch i is plane i cut by the box and by the half-space of each plane
 * it shares a crease with: that plane's inside half-space when the crease is an intersection,
 * its outside half-space when it is a union. Patches of zero area are dropped. Writes
 * *count <= HOCT_SURFACE_MAX_PLANES polygons to out, in plane order (out[k].plane says which).
 * Fails with HOCT_ERR_ARG on a bad configuration, direction, sign or box. */
HOCT_API hoct_status hoct_surface_rebuild(const hoct_surface_node *node, const int64_t lo[3],
                                          int64_t cells, hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                                          int *count, hoct_error *err);

/* The part of polygon in inside the box [lo, lo + 2 * cells] (doubled coordinates,
 * 1 <= cells <= 2^20), exactly: sets *out (same plane, same orientation, no repeated or
 * collinear vertices) and returns 1; returns 0 when the part has zero area, -1 when in is not
 * a valid polygon or the part would need more than HOCT_XPOLYGON_MAX vertices (never for in
 * with at most 10). in must be convex (as this module's polygons are). The box is closed: a
 * polygon lying in one of its faces is kept whole, so a parent's axis-plane polygon on the
 * face between two children goes to both (the caller decides whose it is). For the merge test
 * "the parent's surface clipped to each child's cube equals the child's surface". */
HOCT_API int hoct_xpolygon_clip_box(const hoct_xpolygon *in, const int64_t lo[3], int64_t cells,
                                    hoct_xpolygon *out);

/* ---- the DiscMC case table (discmc.c, table generated at build time) ------------------- */

#define HOCT_DISCMC_MAX_FACETS 12
#define HOCT_DISCMC_MAX_LOOPS 4

/* A facet: a triangle of edge midpoints, counter-clockwise seen from the outward normal. */
typedef struct hoct_discmc_facet {
  uint8_t e[3];   /* edge ids 0..11 */
  uint8_t region; /* index into the case's regions (= node plane index) */
  uint8_t loop;   /* the connected piece it belongs to */
} hoct_discmc_facet;

/* A crease: an edge shared by two regions, from edge midpoint e0 to e1. */
typedef struct hoct_discmc_crease {
  uint8_t a, b;     /* the regions (node planes) it joins, a < b */
  uint8_t e0, e1;   /* its end points, as edge ids */
  uint8_t is_union; /* 1: inside is the union of the two half-spaces there */
} hoct_discmc_crease;

typedef struct hoct_discmc_case {
  uint8_t nfacets, nloops, nregions, ncreases;
  uint8_t loop_len[HOCT_DISCMC_MAX_LOOPS];  /* vertices per loop */
  uint8_t loops[HOCT_DISCMC_MAX_LOOPS][12]; /* the loops, as edge ids, in facet orientation */
  hoct_discmc_facet facets[HOCT_DISCMC_MAX_FACETS];
  hoct_discmc_crease creases[HOCT_SURFACE_MAX_CREASES];
  /* The terminal node of the cell whose origin corner is at X = 0 (its regions are its planes:
   * region r lies on node.planes[r]). Cases 0 and 255: config NONE, no facets. */
  hoct_surface_node node;
} hoct_discmc_case;

/* The table entry of a case index (0..255). */
HOCT_API const hoct_discmc_case *hoct_discmc_case_get(unsigned case_index);
/* Doubled local coordinates of the midpoint of edge e (0..11) in a cell at X = 0. */
HOCT_API void hoct_discmc_edge_point(int e, int64_t p[3]);
/* The case index of 8 corner values (v[c] for corner c) at isovalue iso (inside: v >= iso). */
HOCT_API unsigned hoct_discmc_case_index(const double v[8], double iso);
/* The terminal surface node of the leaf cell whose lowest sample is at index cell[] with
 * the given case: the table's node with its planes moved to the cell (d += u . 2 cell).
 * Cases 0 and 255 give config NONE. */
HOCT_API hoct_surface_node hoct_discmc_cell_node(unsigned case_index, const int64_t cell[3]);

/* ---- full-resolution extraction (extract.c) -------------------------------------------- */

/* One facet of an extracted surface: vertices in doubled coordinates (global), plane global. */
typedef struct hoct_facet {
  int64_t v[3][3];
  hoct_plane plane;
} hoct_facet;

/* A growable facet list owned by the caller: zero-initialise it, free with
 * hoct_facets_free. */
typedef struct hoct_facets {
  hoct_facet *f;
  size_t count, cap;
} hoct_facets;

HOCT_API void hoct_facets_free(hoct_facets *fl);

/* DiscMC over every cell of vol at iso, brute force (no octree): appends the facets of every
 * crossed cell to out. Fails with HOCT_ERR_NOMEM (out keeps what it had) or HOCT_ERR_ARG. */
HOCT_API hoct_status hoct_discmc_extract(const hoct_volume *vol, double iso, hoct_facets *out,
                                         hoct_error *err);

/* Counts the leaf cells of vol in each terminal configuration at iso (counts[HOCT_CONFIG_NONE]
 * gets the cells that are not crossed), brute force. Fails with HOCT_ERR_ARG only. */
HOCT_API hoct_status hoct_discmc_count_configs(const hoct_volume *vol, double iso,
                                               int64_t counts[HOCT_CONFIG_COUNT], hoct_error *err);

/* ==== the surface encoding on the Hybrid Octree (hsurface.c, build.c, full.c, adaptive.c,
 *      merge.c, memo.c, pcache.c, polygons.c, stats.c, surface_file.c) ================ */

/* How the cells of an encoding are chosen.
 *   FULL      every crossed leaf cell of the decoded volume (hoct_tree_volume), the min/max
 *             octree skipping uncrossed nodes; at u = 0 facet for facet the DiscMC surface of
 *             the original.
 *   ADAPTIVE  the paper's extraction from the compressed volume: one cell per crossed
 *             terminal volume node at its own level (a terminal node clipped by the volume's
 *             border is replaced by its largest unclipped descendants), its DiscMC case from
 *             its 8 decoded corners scaled to its box. Cracks between cells of different
 *             levels are closed by explicit crack patches (docs/surface.md). */
typedef enum hoct_surface_mode {
  HOCT_SURFACE_FULL = 0,
  HOCT_SURFACE_ADAPTIVE = 1,
  HOCT_SURFACE_MULTIRES = 2 /* leaf cells in a focus, coarse approximations outside, with the
                               same crack patches (hoct_hsurface_build_focus, below);
                               never stored in a file: it depends on the focus */
} hoct_surface_mode;

typedef struct hoct_hsurface hoct_hsurface; /* opaque */

/* The paper's Tables 1 and 2 for one encoding. "before": the cells as extracted; "after": the
 * terminal surface nodes once merged. Rates are 1 - after / before: rate_nodes counts nodes,
 * rate_polygons counts rebuilt patches (one per plane and node: F = 1, E = 2, DE = 3, ...),
 * the reading that matches the paper's 44/15/30 % (research.md 2.5). */
typedef struct hoct_surface_stats {
  double iso;
  int mode;                              /* hoct_surface_mode */
  int merged;                            /* 1 when the merge ran */
  int64_t nodes_before[HOCT_CONFIG_COUNT]; /* per configuration; [NONE] unused (0) */
  int64_t nodes_after[HOCT_CONFIG_COUNT];
  int64_t total_before, total_after;     /* terminal surface nodes */
  int64_t polygons_before, polygons_after; /* rebuilt patches */
  double rate_nodes, rate_polygons;      /* 0..1 */
  int64_t nodes_per_level[64];           /* after merging, by level */
  int64_t cells_per_level[64];           /* crossed cells as extracted, by level (adaptive) */
  int64_t explicit_polygons;             /* crack patches (adaptive; excluded from merging) */
  int64_t stitched_faces;                /* coarse/fine face pieces that needed a patch */
  int64_t visited_nodes;                 /* octree nodes the extraction looked at */
  /* multiresolution only (0 otherwise) */
  int64_t focus_cells;                   /* leaf cells that meet the focus (Imp = 1) */
  int64_t approx_cells;                  /* coarse cells standing for finer surface */
  double max_approx_error;               /* their largest recorded error, index units */
  double u_surface;                      /* the tolerated error is u_surface / Imp */
  double seconds_extract, seconds_merge; /* wall clock; a build that merges merges the leaf
                                          * level during extraction, in seconds_extract */
} hoct_surface_stats;

/* Writes the paper's Table 1 / Table 2 layout for one or two encodings side by side (full
 * resolution and adaptive; either may be NULL) as a Markdown table into buf (at most n bytes,
 * always terminated when n > 0): rows F E DE B2 B3 B4 B* T, nodes, polygons, the rate by node
 * count and the rate by polygons (labelled), crack patches; columns before / after merging.
 * Returns the length the whole table needs, like snprintf. */
HOCT_API size_t hoct_surface_stats_table(const hoct_surface_stats *full,
                                         const hoct_surface_stats *adaptive, char *buf, size_t n);

/* Options of a build (hoct_hsurface_build, hoct_hsurface_get), of the merge and of the
 * polygons out; start from hoct_surface_opts_init. NULL options mean the defaults. */
typedef struct hoct_surface_opts {
  hoct_surface_mode mode; /* FULL (the default) or ADAPTIVE; a MULTIRES surface is
                             hoct_hsurface_build_focus's */
  int merge;              /* 1 (the default): merge bottom-up, losslessly; 0: the cells as
                             extracted (hoct_hsurface_merge can merge them later) */
  int threads;            /* <= 1 (the default): the calling thread only; else up to `threads`
                             threads (at most 64) for the full-resolution extraction (subtrees of
                             the octree), the adaptive one (subtrees too, its crack patches
                             joined in order), the merge (sibling groups of a level) and the
                             polygons out (nodes). The results are the same for every thread
                             count: the same records in the same order, the same polygons in the
                             same order. A thread that cannot be started is not an error: the
                             others do its share. */
} hoct_surface_opts;

/* Defaults: FULL, merge on, one thread. */
HOCT_API void hoct_surface_opts_init(hoct_surface_opts *o);

/* Builds the surface encoding of t at iso in o->mode and, when o->merge is set, merges it
 * bottom-up (lossless; the leaf level during extraction, the levels above after). An
 * isovalue outside the data range gives an empty encoding; NaN and an unknown mode are
 * refused (HOCT_ERR_ARG). The encoding does not keep t. */
HOCT_API hoct_status hoct_hsurface_build(const hoct_tree *t, double iso, const hoct_surface_opts *o,
                                         hoct_hsurface **out, hoct_error *err);
/* Merges an encoding that was built without merging (no-op when already merged), on
 * o->threads threads (o's mode and merge are not used). */
HOCT_API hoct_status hoct_hsurface_merge(hoct_hsurface *s, const hoct_surface_opts *o,
                                         hoct_error *err);
/* The merge memo. The merge of a sibling group depends on the group alone (its children's
 * nodes moved to the parent's corner), so its answers are remembered for the whole process
 * (about 10 MiB at most, made on first use, shared by threads): a second surface, of any tree
 * and isovalue, reuses the groups the first one decided. It is the library's one
 * process-wide object, and a cache of answers that are pure functions of their keys: it
 * changes speed and never output. This frees that memory and forgets them (for a cold start
 * in a benchmark); not while a surface is being built or merged. */
HOCT_API void hoct_hsurface_forget_merges(void);
/* Every polygon of the encoding, for the mesh stage and for tools: the rebuilt patches of
 * every terminal surface node (one per plane, in level and list order) followed by the
 * explicit crack patches of an adaptive or multiresolution encoding (the last
 * hoct_hsurface_explicit ones), in a new array the caller frees with free(). Exact, convex,
 * oriented; the surface they make is closed except on the volume's border. On o->threads
 * threads (o's mode and merge are not used). */
HOCT_API hoct_status hoct_hsurface_polygons(const hoct_hsurface *s, const hoct_surface_opts *o,
                                            hoct_xpolygon **polys, size_t *n, hoct_error *err);
HOCT_API void hoct_hsurface_free(hoct_hsurface *s);

HOCT_API double hoct_hsurface_iso(const hoct_hsurface *s);
HOCT_API hoct_surface_mode hoct_hsurface_mode(const hoct_hsurface *s);
/* Depth L of the tree it was built on (levels 0 .. L, leaf cells at L). */
HOCT_API int hoct_hsurface_depth(const hoct_hsurface *s);
HOCT_API void hoct_hsurface_get_stats(const hoct_hsurface *s, hoct_surface_stats *st);

/* The terminal surface nodes, as per-level sparse lists (level + integer node coordinates,
 * in Morton (z-) order, x lowest): their number at a level, and one of them. */
HOCT_API size_t hoct_hsurface_count(const hoct_hsurface *s, int level);
HOCT_API void hoct_hsurface_node(const hoct_hsurface *s, int level, size_t idx, int64_t c[3],
                                 hoct_surface_node *node);
/* Index of the node at (level, c) or -1. */
HOCT_API int64_t hoct_hsurface_find_node(const hoct_hsurface *s, int level, const int64_t c[3]);
/* The box of a node in doubled coordinates, clipped to the volume: [lo, hi]. */
HOCT_API void hoct_hsurface_node_box(const hoct_hsurface *s, int level, const int64_t c[3],
                                     int64_t lo[3], int64_t hi[3]);
/* The rebuilt surface of one node (rebuild in its cube, clipped to the volume). */
HOCT_API hoct_status hoct_hsurface_node_polygons(const hoct_hsurface *s, int level, size_t idx,
                                                 hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                                                 int *count, hoct_error *err);

/* The explicit crack patches of an adaptive or multiresolution encoding (exact convex
 * polygons lying in node faces; they are not terminal surface nodes and take no part in
 * merging), also the last ones hoct_hsurface_polygons gives. Owned by s. */
HOCT_API const hoct_xpolygon *hoct_hsurface_explicit(const hoct_hsurface *s, size_t *n);

/* The part of convex polygon in inside the axis-aligned box [lo, hi] (doubled coordinates,
 * hi > lo on every axis, extents up to 2^21): like hoct_xpolygon_clip_box for any box. */
HOCT_API int hoct_xpolygon_clip_aabb(const hoct_xpolygon *in, const int64_t lo[3],
                                     const int64_t hi[3], hoct_xpolygon *out);

/* Exact boundary of a large polygon set, in O(E log E): sets *open_edges to the number of line
 * intervals (every edge split at every endpoint of the set on its line) whose directed
 * multiplicities do not cancel, leaving out those lying in a face of the box [lo, hi]. */
HOCT_API hoct_status hoct_surface_open_edges(const hoct_xpolygon *p, size_t n, const int64_t lo[3],
                                             const int64_t hi[3], size_t *open_edges,
                                             hoct_error *err);

/* Symmetric Hausdorff distance between two polygon sets, sampled: points on every polygon of
 * one set (vertices, centroid, and a grid of about `density` points per unit of area), the
 * distance of each to the nearest polygon of the other set, exact point-triangle distances in
 * double; results in index units (half the doubled coordinates). */
HOCT_API hoct_status hoct_surface_hausdorff(const hoct_xpolygon *a, size_t na,
                                            const hoct_xpolygon *b, size_t nb, double density,
                                            double *a_to_b, double *b_to_a, hoct_error *err);

/* ---- multiresolution surfaces (msurface.c; paper Fig. 5) ------------------------------ *
 *
 * A surface at full resolution where the user looks and coarser elsewhere, closed.
 *   Inside the focus (Imp = 1): every crossed leaf cell of the decoded volume, exactly the
 *     full-resolution encoding's cells (so, once merged, the same surface there).
 *   Outside: the coarsest crossed node n whose approximation has error <= u_surface / Imp(n).
 *     The approximation of n is the DiscMC case of its 8 decoded corner samples scaled to its
 *     cube (configuration and planes in the 13 families, as in the paper's adaptive
 *     extraction). Its error, recorded with it, is the larger of two sampled one-sided
 *     distances (index units) between it and the full-resolution surface: from every vertex
 *     and centroid of the full-resolution facets inside n to the approximation, and from
 *     points on the approximation (about one per unit of area, and its vertices) to the
 *     nearest full-resolution facet. A node whose approximation is empty while the
 *     full-resolution surface in it is not is never used (dropping a piece is not an error
 *     that a distance bounds).
 *   Seams: the lower-interest side adapts. Where a coarse cell meets finer cells, explicit
 *     crack patches in the coarse cell's face (the adaptive extraction's exact rule) close the
 *     surface; the finer side keeps its polygons unchanged.
 * The result is closed except on the volume's border, in both merged and unmerged form. */

typedef struct hoct_msurface_opts {
  hoct_focus focus;         /* a box and/or a value range (required) */
  double u_surface;         /* tolerated surface error of a coarse node, index units (cells),
                               divided by its Imp: u_surface / Imp (the focus itself, Imp = 1,
                               is at full resolution). < 0: 1 */
  int merge;                /* 1 (default): merge bottom-up, losslessly */
  int threads;              /* for the full-resolution encoding it measures against and the
                               merge (<= 1, the default: the calling thread); the choice of
                               cells runs on the calling thread. Same result for any count */
} hoct_msurface_opts;

/* Defaults: no focus (must be set), u_surface 1, merge on, one thread. */
HOCT_API void hoct_msurface_opts_init(hoct_msurface_opts *o);

/* Builds the multiresolution surface encoding of t at iso (mode HOCT_SURFACE_MULTIRES); NULL
 * options are the defaults, which have no focus and are refused. The
 * focus is validated as for hoct_cut_select (inverted or outside box, empty range: HOCT_ERR_ARG);
 * a box partly outside the volume is clamped and note (when not NULL, 256 bytes) says so, else
 * it gets "". NaN iso or u_surface: HOCT_ERR_ARG. Free with hoct_hsurface_free. */
HOCT_API hoct_status hoct_hsurface_build_focus(const hoct_tree *t, double iso,
                                               const hoct_msurface_opts *o, hoct_hsurface **out,
                                               char *note, hoct_error *err);

/* The recorded error (index units) of terminal surface node idx at level: for a coarse
 * approximation its error, for a node merged from several the largest of theirs, 0 for a
 * full-resolution node. */
HOCT_API double hoct_hsurface_node_error(const hoct_hsurface *s, int level, size_t idx);

/* ---- stored encodings (surface_file.c) ----------------------------------------------- */

/* Adds the encoding to an existing .hoct file (saved from the tree it was built on) as a
 * checksummed 'SURF' section, atomically; one section per (isovalue, mode, merged): a stored
 * one with the same key is replaced. */
HOCT_API hoct_status hoct_hsurface_save(const hoct_hsurface *s, const char *path, hoct_error *err);
/* Finds the stored encoding for (iso, mode) in path: *out is NULL (and HOCT_OK) when none is
 * stored. When t is not NULL, the stored one must match its dimensions, depth and u. A damaged
 * or hostile section is refused with a message naming the file (HOCT_ERR_CORRUPT). */
HOCT_API hoct_status hoct_hsurface_load(const char *path, const hoct_tree *t, double iso,
                                        hoct_surface_mode mode, hoct_hsurface **out,
                                        hoct_error *err);
/* The stored encoding for (iso, o->mode) when there is one, else built from t (merged,
 * whatever o->merge says: what is stored is merged; on o->threads threads) and saved into
 * path; *reused says which. */
HOCT_API hoct_status hoct_hsurface_get(const hoct_tree *t, const char *path, double iso,
                                       const hoct_surface_opts *o, hoct_hsurface **out, int *reused,
                                       hoct_error *err);
/* What a .hoct file stores: one entry per surface section, in file order. */
typedef struct hoct_hsurface_stored {
  double iso;
  hoct_surface_mode mode;   /* HOCT_SURFACE_FULL or HOCT_SURFACE_ADAPTIVE */
  int merged;
  int64_t bytes;            /* the section in the file (compressed) */
  int64_t body_bytes;       /* its body unpacked */
} hoct_hsurface_stored;
/* Lists the stored surface encodings of path from their headers (the bodies are not decoded);
 * *out is NULL when *count is 0. A damaged header is refused naming the file and the
 * section. Free *out with hoct_hsurface_list_free. */
HOCT_API hoct_status hoct_hsurface_list(const char *path, hoct_hsurface_stored **out, int *count,
                                        hoct_error *err);
HOCT_API void hoct_hsurface_list_free(hoct_hsurface_stored *list);
/* Serialised form (what the section holds) and its parser, for tests and tools. */
HOCT_API hoct_status hoct_hsurface_encode(const hoct_hsurface *s, unsigned char **buf, size_t *len,
                                          hoct_error *err);
HOCT_API hoct_status hoct_hsurface_decode(const unsigned char *buf, size_t len, const char *what,
                                          hoct_hsurface **out, hoct_error *err);

#ifdef __cplusplus
}
#endif
#endif
