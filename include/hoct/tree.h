/* hoct/tree.h: the Hybrid Octree's volume encoding (paper sections 3.1 and 4, first phase).
 *
 * Geometry. With L = ceil(log2(max(nx-1, ny-1, nz-1))), the root (level 0) covers 2^L cells
 * per axis; a node at level k covers s = 2^(L-k) cells per axis and the (s+1)^3 samples of
 * that block, clipped to the volume. Leaves (level L) are single cells. Level k has
 * ceil((n-1)/s) nodes per axis; a node is named by (level, i, j, k), never by a pointer.
 *
 * Per node (levels 0 .. L-1; leaf cells are implicit):
 *   min, max   of the node's samples in the decoded volume (what isosurfaces are cut from;
 *              at u = 0 the original's)
 *   e0         the nodal error: the largest |v - T_n(v)| over the node's samples, where T_n is
 *              the shared interpolation of the node's 8 (clipped) corner samples, rounded to
 *              the sample type (hoct_interp_*). Exact, from the original samples, for nodes at
 *              or above the terminal cut; below it, e0 of the decoded volume plus the build u,
 *              an upper bound that the loaded file can recompute.
 *   e_p        p = 0 .. L-k: the error of representing the node by its descendants p levels
 *              down, e_p(n) = max over children c of e_(p-1)(c), e_(L-k) = 0. Not monotone
 *              in p.
 * Terminal volume nodes for the nodal threshold u_n: the first node on each root-to-leaf path
 * with e0 <= u_n; they cover every leaf cell exactly once.
 *
 * The guarantee: the build splits u into u_n (nodal) + q (quantization of the stored corner
 * samples); every decoded sample, in the volume's own type, is within u of the original.
 * u = 0 is lossless (bit-exact for float32).
 */
#ifndef HOCT_TREE_H
#define HOCT_TREE_H

#include "hoct/volume.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct hoct_tree hoct_tree; /* opaque */

typedef struct hoct_build_opts {
  double u;            /* largest error allowed on any sample, in data units; >= 0 */
  double q;            /* the part of u given to corner quantization, in data units,
                          0 <= q <= u (integer types use floor(q)); < 0: the default, all
                          of u (the smallest files on every scan measured) */
  int level;           /* entropy coder effort, 1 (fast) .. 19; 0 = default */
  hoct_progress_fn progress;
  void *progress_ctx;
  int threads;         /* corner coding on up to this many threads (<= 1: the calling
                          thread); the file is the same bytes for every count */
  int64_t memory;      /* hoct_tree_build_file: build within about this many bytes, reading
                          the input a window at a time (<= 0: read it whole) */
} hoct_build_opts;

/* Fills o with the defaults: u = 0 (lossless), q = all of u, the default coder level, no
 * progress. A NULL opts to hoct_tree_build means the same. */
HOCT_API void hoct_build_opts_init(hoct_build_opts *o);

/* Encodes a volume. The tree keeps its own copy of everything it needs. */
HOCT_API hoct_status hoct_tree_build(const hoct_volume *vol, const hoct_build_opts *opts,
                                     hoct_tree **out, hoct_error *err);
HOCT_API void hoct_tree_free(hoct_tree *t);

struct hoct_tree_info; /* below, with hoct_tree_get_info */
/* Builds the .hoct file `out` from the volume file `in` (read as hoct_volume_read reads it,
 * ropts as there), the same bytes as hoct_tree_build and hoct_tree_save. With opts->memory
 * > 0 the volume is never held whole: it is read three times, a row of 64^3 chunks at a time
 * (a gzip input is first copied to a plain scratch file beside out), and the tokens and
 * records wait in scratch files beside out, so that memory stays near the structure's bits
 * (about one byte per 28 samples) plus one row of chunks, whatever the volume's size
 * (docs/large-scans.md); a bound below that need is refused, naming it. info (may be NULL)
 * gets the built file's figures (samples_from_nonleaf stays 0 in bounded memory). */
HOCT_API hoct_status hoct_tree_build_file(const char *in, const hoct_read_opts *ropts,
                                          const hoct_build_opts *opts, const char *out,
                                          struct hoct_tree_info *info, hoct_error *err);

/* Reconstructs the volume from the tree (type, dims and geometry of the original). */
HOCT_API hoct_status hoct_tree_decode(const hoct_tree *t, hoct_volume **out, hoct_error *err);

/* The decoded volume the tree holds (owned by the tree, valid until hoct_tree_free): what
 * isosurfaces and bricks are cut from. */
HOCT_API const hoct_volume *hoct_tree_volume(const hoct_tree *t);

/* Saves to / loads from a .hoct file (see docs/file-format.md for the layout). Saving is
 * atomic. */
HOCT_API hoct_status hoct_tree_save(const hoct_tree *t, const char *path, hoct_error *err);
HOCT_API hoct_status hoct_tree_load(const char *path, hoct_tree **out, hoct_error *err);

/* ---- opening a file without decoding it ----------------------------------------------- */

/* Reads a .hoct file's header, structure and corner-chunk table (every check of
 * hoct_tree_load but the decoding): shape, info, sections and saving work at once, and the
 * samples are decoded on demand. Until hoct_tree_decode_all, the tree holds no decoded
 * volume (hoct_tree_volume is NULL, and surfaces, cuts and node ranges are not available:
 * hoct_tree_node_min/max give 0, hoct_tree_node_error -1; the per-node arrays are made by
 * decode_all, so an opened tree holds only the file and 2 bits per node).
 * hoct_tree_load is hoct_tree_open and hoct_tree_decode_all. */
HOCT_API hoct_status hoct_tree_open(const char *path, hoct_tree **out, hoct_error *err);
/* Threads for decoding an opened tree's chunks (<= 1: the calling thread). */
HOCT_API void hoct_tree_set_threads(hoct_tree *t, int threads);
/* Decodes the rest of an opened tree's chunks (on its threads) and finishes it as a loaded
 * one: the decoded volume, node ranges and errors. Nothing to do for a built or loaded tree.
 * A damaged chunk fails with its number and sample box. */
HOCT_API hoct_status hoct_tree_decode_all(hoct_tree *t, hoct_error *err);
/* 1 when the tree holds its decoded volume (built, loaded, or decoded_all). */
HOCT_API int hoct_tree_decoded(const hoct_tree *t);
/* The samples of the box [lo, hi] (inclusive, index units, at least 2 samples per axis) as a
 * new volume whose origin is the box's first sample. On an opened tree only the chunks that
 * the box touches are decoded (and kept for later boxes); the samples equal those of a whole
 * decode. The decode's arrays (the volume, one byte per sample, and for a file of few values
 * their indices) are reserved address space: memory goes to the pages of the chunks decoded,
 * not to the volume, and stays until the tree is freed (no bound, no eviction yet). Not safe
 * to call on one tree from two threads at once. */
HOCT_API hoct_status hoct_tree_decode_box(hoct_tree *t, const int64_t lo[3], const int64_t hi[3],
                                          hoct_volume **out, hoct_error *err);

/* ---- inspection ---------------------------------------------------------------------- */

typedef struct hoct_tree_info {
  int64_t dims[3];
  hoct_type type;
  double spacing[3], origin[3], direction[3][3];
  hoct_space space;
  int depth;                  /* L: levels are 0 .. L, leaves at L */
  double u, u_nodal, u_quant; /* the build threshold and its split */
  double value_min, value_max;/* of the original volume */
  int64_t nodes[64];          /* nodes per level (leaf cells at index depth) */
  int64_t terminal[64];       /* terminal nodes per level */
  int64_t stored_samples;     /* corner samples stored, each once */
  int64_t samples_from_nonleaf; /* samples decoded from a terminal node above the leaves */
  int64_t compressed_bytes;   /* the whole .hoct file */
  int64_t section_bytes[8];   /* by section; names from hoct_tree_section_name */
  int64_t metadata_bytes;     /* per-node arrays in memory */
} hoct_tree_info;

HOCT_API void hoct_tree_get_info(const hoct_tree *t, hoct_tree_info *info);
/* The tree's shape at no cost (hoct_tree_get_info walks every leaf cell to count the terminal
 * ones): sample dims, depth L and the build u; any pointer may be NULL. */
HOCT_API void hoct_tree_shape(const hoct_tree *t, int64_t dims[3], int *depth, double *u);
/* The name of section_bytes[i] ("header+table", "meta", "structure", "errors", "corners",
 * and for a loaded file "surfaces" (the stored surface encodings, hoct_hsurface_list) and
 * "other" (sections of tags this version does not know)), or NULL for an unused slot. The
 * volume encoding is compressed_bytes less the last two. */
HOCT_API const char *hoct_tree_section_name(int i);

/* Nodes per axis at a level; level 0 .. depth. */
HOCT_API void hoct_tree_level_dims(const hoct_tree *t, int level, int64_t n[3]);
/* Per-node queries (level < depth). Out-of-range nodes return 0 / -1. */
HOCT_API double hoct_tree_node_min(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k);
HOCT_API double hoct_tree_node_max(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k);
/* Both at once (the extraction's test at every node it visits): min and max of the node's
 * samples, or 0 and 0 for an out-of-range node. */
HOCT_API void hoct_tree_node_range(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k,
                                   double *min, double *max);
/* e_p(n) for p = 0 .. depth - level. */
HOCT_API double hoct_tree_node_error(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k,
                                     int p);
/* 1 when the node is a terminal volume node, 0 when above or below the cut. Leaf cells
 * (level == depth) are terminal unless an ancestor is. */
HOCT_API int hoct_tree_node_terminal(const hoct_tree *t, int level, int64_t i, int64_t j,
                                     int64_t k);

#ifdef __cplusplus
}
#endif
#endif
