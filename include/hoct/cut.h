/* hoct/cut.h: the volume half of multiresolution (paper section 5.2 and Fig. 4): the cut of
 * the octree under a focus (hoct/focus.h), a brick capacity and a texture budget, and the
 * texture bricks of a cut.
 *
 * Vocabulary (see docs/multiresolution.md for the reasoning and the measured figures).
 *
 *   focus f, Imp(n, f)   the focus and the importance of a node (hoct/focus.h).
 *   e*(n)        the tolerated error: Imp * u_focus + (1 - Imp) * u_context.
 *   E(n, p)      the error of representing n by its descendants p levels down: the tree's
 *                e_p(n), an upper bound against the ORIGINAL samples, with the build u as a
 *                floor (E = max(e_p, u); at p = depth - level the samples are the decoded
 *                ones, within u).
 *   p*(n)        the optimal representation: the smallest p with E(n, p) <= e*(n).
 *   brick        a node represented at p is a vertex-centred grid of native-type texels on
 *                the stride-2^(depth-level-p) lattice of the node's samples, plus b border
 *                texels per side: (2^p + 1 + 2b)^3 for a full node. A node clipped by the
 *                volume's far edge has fewer texels: its last layer is the volume's last
 *                sample (closer than one stride). It fits the capacity N when every side,
 *                borders included, is <= N.
 *   cut          a set of nodes, each with its p, such that every leaf cell of the volume has
 *                exactly one ancestor-or-self in the cut; no cut node is narrower than
 *                min_cells cells (default 8: fewer, larger bricks, a bounded selection).
 *
 * Selection.
 *   No budget (paper): top-down, a node joins the cut when its optimal representation fits
 *     the capacity, else the traversal descends. Every cut node then has E <= e*.
 *   A budget B (bytes of texels, borders included): minimise max over cut nodes of
 *     Imp * E(n, p) subject to total bytes <= B and the capacity. e* plays no part.
 *     HOCT_CUT_SWEEP (default, fast): the exact minimum-bytes programme (below) kept up to
 *       date while the threshold falls through the candidate values in decreasing order;
 *       it stops at the first value where the cut no longer fits B. Exact.
 *     HOCT_CUT_EXACT (reference): bisection on the weighted-error threshold with the exact
 *       bottom-up minimum-bytes programme over the whole tree (63 passes). The sweep is tested
 *       to give the same error. (A greedy refinement that re-solved one node at a time was
 *       tried and dropped: 1.3x the exact error at 2 MiB on the tooth scan, and 19.8
 *       against 0 at 8 MiB; docs/multiresolution.md.)
 *
 * Bricks. Texels are the decoded samples on the node's lattice (x fastest, native type),
 * reading only those samples and the neighbours' texels at the brick's shell. Seams: where
 * a point of a brick's shell (its faces and border texels) also lies in a cut node of a
 * coarser stride, the texel is that coarsest node's interpolation there (the shared
 * hoct_interp_* routine, of that node's own final texels; for border texels, among the
 * coarser nodes that touch the brick); otherwise it is the decoded sample (the border
 * replicates the neighbour's sample; clamped at the volume's border).
 * The guarantee, tested on phantoms and scans: the interpolation of each brick is within
 * E(n, p) + seam(n) of every original sample it covers, where seam(n) (reported per brick)
 * is the largest change a coarser neighbour made to the brick's face texels; seam(n) = 0
 * for a brick without coarser face neighbours, and such a brick is within E (<= e*).
 *
 * The library never prints; everything is returned. Nothing here is thread-global.
 */
#ifndef HOCT_CUT_H
#define HOCT_CUT_H

#include "hoct/focus.h"
#include "hoct/tree.h"
#include "hoct/volume.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- cut selection (src/cut/select.c) ------------------------------------------------- */

typedef enum hoct_cut_method {
  HOCT_CUT_SWEEP = 0, /* the shipped budget method (exact) */
  HOCT_CUT_EXACT = 1  /* the exact reference by bisection (slower) */
} hoct_cut_method;

typedef struct hoct_cut_opts {
  hoct_focus focus;         /* zero: no focus (Imp = 1) */
  double u_focus;           /* < 0: the build u. Below the build u: refused */
  double u_context;         /* < 0: u_focus + (value_max - value_min) / 16. < u_focus: refused */
  int brick;                /* capacity N, texels per side, borders included; 0: 256 */
  int border;               /* b, border texels per side; < 0: 1 */
  int min_cells;            /* smallest cut node, cells per side (a power of two): fewer,
                               larger bricks and a faster selection. 0: 8, or less where the
                               capacity cannot hold 8 + 1 cells plus borders; 1: down to
                               single cells. Larger than the capacity allows: refused */
  int64_t budget;           /* bytes of texels; 0: no budget (the paper's rule) */
  hoct_cut_method method;   /* with a budget */
  const hoct_tree_info *info; /* NULL, or the tree's hoct_tree_get_info (which walks every
                                 leaf cell: pass it when selecting many cuts of one tree) */
} hoct_cut_opts;

/* Fills o with the defaults: no focus, u_focus = build u, default u_context, N = 256, b = 1,
 * no budget. A NULL opts to hoct_cut_select means the same. */
HOCT_API void hoct_cut_opts_init(hoct_cut_opts *o);

typedef struct hoct_cut_node {
  int level;                /* 0 .. depth */
  int64_t i, j, k;          /* node coordinates at that level */
  int p;                    /* levels below the node that the brick samples */
  int64_t box[6];           /* the node's samples, clipped: x0, y0, z0, x1, y1, z1 */
  int64_t stride;           /* 2^(depth - level - p): samples between texels */
  int64_t texels[3];        /* brick size per axis, borders included */
  int64_t bytes;            /* texels[0] * texels[1] * texels[2] * sample size */
  double imp;               /* Imp(n, f) */
  double error;             /* E(n, p) */
  double tolerated;         /* e*(n) */
} hoct_cut_node;

typedef struct hoct_cut {
  hoct_cut_node *nodes;     /* count nodes, in octree (depth-first, child 0..7) order */
  int64_t count;
  int64_t bytes, texels;    /* totals */
  double max_error;         /* max E over the cut */
  double max_weighted;      /* max Imp * E over the cut (what a budget minimises) */
  int64_t over_tolerance;   /* nodes with E > e* (0 without a budget) */
  /* the settings used, resolved */
  double u_build, u_focus, u_context;
  int brick, border, depth, min_cells;
  int64_t budget;
  hoct_cut_method method;
  int have_focus;
  hoct_focus focus;         /* box in index coordinates after conversion and clamping */
  char note[256];           /* what was adjusted (a clamped box), or "" */
  struct {                  /* the volume's geometry, so that a cut file stands on its own */
    int64_t dims[3];
    hoct_type type;
    double spacing[3], origin[3];
    double direction[3][3]; /* as hoct_volume's: column c is index axis c's direction */
    hoct_space space;
  } volume;
} hoct_cut;

/* Selects a cut. Fails (HOCT_ERR_ARG) on: u_focus below the build u (the message gives the
 * build u), u_context below u_focus, a focus box that is inverted, NaN or wholly outside the
 * volume, an empty value range, a capacity below 2 + 2b, a negative budget, and a budget
 * below the coarsest cut (the message gives the minimum in bytes). A box partly outside the
 * volume is clamped and said so in cut->note. *out is NULL on failure; free with
 * hoct_cut_free. */
HOCT_API hoct_status hoct_cut_select(const hoct_tree *t, const hoct_cut_opts *opts, hoct_cut **out,
                                     hoct_error *err);
HOCT_API void hoct_cut_free(hoct_cut *cut);

/* Imp(n, f) of one node for the resolved focus of a cut (cut->focus); 1 without a focus. */
HOCT_API double hoct_cut_importance(const hoct_tree *t, const hoct_cut *cut, int level, int64_t i,
                                    int64_t j, int64_t k);

/* The fewest texel bytes of any cut whose every node has Imp * E <= tau under the cut's
 * settings (the exact programme); INT64_MAX when none. For tests and benchmarks. */
HOCT_API int64_t hoct_cut_min_bytes(const hoct_tree *t, const hoct_cut *cut, double tau);

/* ---- bricks (src/cut/bricks.c; writing: write.c, json.c) ----------------------------- */

typedef struct hoct_bricks {
  int64_t count;            /* = cut->count, same order */
  hoct_volume **brick;      /* brick[c]: texels of cut node c, with world geometry: origin =
                               the position of texel (0, 0, 0), spacing = stride * spacing */
  double *seam;             /* seam[c]: largest |texel - decoded sample| on the brick's faces */
  int64_t seam_texels;      /* face texels that a coarser neighbour changed, all bricks */
  int64_t texels;           /* all texels */
} hoct_bricks;

/* Builds every brick of the cut from the tree's decoded volume. */
HOCT_API hoct_status hoct_cut_build_bricks(const hoct_tree *t, const hoct_cut *cut,
                                           hoct_bricks **out, hoct_error *err);
HOCT_API void hoct_bricks_free(hoct_bricks *b);

/* Sample position (index units, along axis a) of brick texel index ti (0 .. texels[a]-1,
 * borders included) of cut node n: the lattice, clamped to the node box inside and to the
 * volume outside. */
HOCT_API int64_t hoct_cut_texel_position(const hoct_cut_node *n, int border, const int64_t dims[3],
                                         int a, int64_t ti);

/* Writes the bricks as NRRD files brick_000000.nrrd ... into the folder dir, atomically:
 * they are written into a temporary sibling folder which is then renamed to dir (an
 * existing dir is replaced only after the new one is complete). */
HOCT_API hoct_status hoct_bricks_write(const hoct_bricks *b, const char *dir, hoct_error *err);

/* Writes the bricks as a VTK XML multiblock that ParaView and VTK's readers open as they are:
 * dir/cut.vtm listing dir/brick_000000.vti ... (the cut's order), written atomically as one
 * folder like hoct_bricks_write. Each .vti is an ImageData in world coordinates: its extent
 * runs from -border, so that point (0, 0, 0) is the node box's low corner, at Origin; Spacing
 * is stride * the volume's spacing; Direction is the volume's. The texels are PointData
 * "samples" in the volume's type (vertex-centred, raw appended, UInt64 headers, the host's
 * byte order as declared), and FieldData holds the node: "node" (its index in the cut),
 * "level", "ijk", "p", "stride", "box", "error", "imp", "tolerated", "seam", and
 * "sample_i", "sample_j", "sample_k": the volume index each texel layer was taken from
 * (hoct_cut_texel_position). ImageData is a uniform lattice: a texel clamped to the volume
 * (a border layer past the volume's edge, or the last layer of a node clipped by the far
 * edge, closer than one stride) is drawn at its lattice place, up to one stride off; the
 * sample_* arrays and the cut JSON say where it was taken. */
HOCT_API hoct_status hoct_bricks_write_vtk(const hoct_cut *cut, const hoct_bricks *b,
                                           const char *dir, hoct_error *err);

/* Writes the cut as JSON (atomically; "-" for standard output): settings, totals, the
 * volume's geometry ("volume": dims, type, spacing, origin, direction as rows, space) and per
 * node level, i, j, k, p, box, stride, texels, bytes, imp, error, tolerated, the world
 * "origin" of texel (0, 0, 0) and "spacing" of its lattice, and, when bricks is not NULL,
 * seam and the brick file name. */
HOCT_API hoct_status hoct_cut_write_json(const hoct_cut *cut, const hoct_bricks *bricks,
                                         const char *path, hoct_error *err);

/* Where the cut's bricks were written, for the JSON: a renderer then needs nothing else. */
typedef struct hoct_cut_json_opts {
  const char *bricks_dir;   /* NULL, or the folder of hoct_bricks_write */
  const char *vtk_dir;      /* NULL, or the folder of hoct_bricks_write_vtk */
} hoct_cut_json_opts;
HOCT_API void hoct_cut_json_opts_init(hoct_cut_json_opts *o);
/* hoct_cut_write_json, adding "bricks_dir" and per node "file" (the NRRD bricks), "vtk" (the
 * .vtm) and per node "vtk_file", the folders as paths from the JSON file's folder (as given
 * for "-", standard output), so that they can move together. The folders must exist. */
HOCT_API hoct_status hoct_cut_write_json_opts(const hoct_cut *cut, const hoct_bricks *bricks,
                                              const hoct_cut_json_opts *opts, const char *path,
                                              hoct_error *err);

#ifdef __cplusplus
}
#endif
#endif
