/* The Hybrid Octree's volume part in memory (see include/hoct/tree.h for the definitions). */
#ifndef HOCT_TREE_INTERNAL_H
#define HOCT_TREE_INTERNAL_H

#include "hoct/tree.h"
#include "tree/interp.h"
#include "file/container.h"

#define TREE_MAX_DEPTH 40

/* Names in the type-generic templates (tree/..._tmpl.h): TREE_CAT(f, uint8_t) is f_uint8_t,
 * after T and the like have been replaced. */
#define TREE_CAT_(a, b) a##_##b
#define TREE_CAT(a, b) TREE_CAT_(a, b)

typedef struct tree_chunks tree_chunks; /* the corner chunks of an opened file (codec.c) */

/* One level of per-node arrays, nodes in raster order (i fastest). */
typedef struct tree_level {
  int64_t n[3];       /* nodes per axis */
  int64_t count;
  int64_t size;       /* cells per axis of a full node: 2^(L - k) */
  void *min, *max;    /* sample type */
  void **err;         /* err[p], p = 0 .. L-k-1, of the error type; e_(L-k) = 0 implied */
  uint8_t *terminal;  /* bit set: terminal volume node */
  uint8_t *active;    /* bit set: at or above the terminal cut */
} tree_level;

struct hoct_tree {
  hoct_volume geom;   /* dims, type, geometry; data is NULL */
  int L;              /* depth: leaves at level L */
  tree_level lv[TREE_MAX_DEPTH];
  double u, u_nodal, u_quant;
  double vmin, vmax;  /* of the original */
  hoct_volume *decoded; /* every sample, once decoded (a build, a load, decode_all) */
  tree_chunks *ck;      /* an opened file's corner chunks and what is decoded of them */
  int threads;          /* for decoding */
  file_wbuf sec_meta, sec_struct, sec_corners, sec_errors; /* the payload, as saved */
  uint8_t *written;   /* during encode/decode: one byte per sample, 1 once coded, 2 filled */
  int64_t stored_samples, from_nonleaf;
  int corners_exact;  /* the corners were coded as indices of the values present (codec.c):
                         with u_nodal = 0 the decoded volume is the original */
  int64_t file_bytes;
  int64_t section_bytes[8];
};

/* Element i of an array of the sample type, as a double. */
double tree_typed_get(hoct_type type, const void *arr, int64_t i);

/* error element: uint16 for 8- and 16-bit types, uint32 for int32, float for float32 */
size_t tree_err_size(hoct_type t);
double tree_err_get(const hoct_tree *t, const void *arr, int64_t idx);
void tree_err_set(const hoct_tree *t, void *arr, int64_t idx, double v);

static inline int tree_bit(const uint8_t *s, int64_t i) { return (s[i >> 3] >> (i & 7)) & 1; }
static inline void tree_bit_set(uint8_t *s, int64_t i) { s[i >> 3] |= (uint8_t)(1u << (i & 7)); }

static inline int64_t tree_node_index(const tree_level *lv, int64_t i, int64_t j, int64_t k) {
  return i + lv->n[0] * (j + lv->n[1] * k);
}
/* The node's sample box, clipped to the volume. */
void tree_node_box(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k, tree_box *b);

/* Allocates the per-level arrays for a tree whose geom and L are set. */
hoct_status tree_alloc_levels(hoct_tree *t, hoct_error *err);
/* Computes the depth and level sizes from the dims. */
void tree_init_geometry(hoct_tree *t, const hoct_volume *vol);

/* Bits of the largest magnitude of a type's values (8, 16 or 32); 0 for float32. */
int tree_type_bits(hoct_type t);

/* Nodal error of one node against a volume, with the node's own corners from that volume:
 * max |v - interp(v)| in the type (float32: with -0 != +0, so that u = 0 is bit-exact). */
double tree_node_e0(const hoct_volume *vol, const tree_box *b);
/* The same for the full size-2 nodes (i0 + n, j, k), n < count, all in one pass (8- and
 * 16-bit types; returns 0 for others): requires 2 (i0 + count) <= nx - 1, 2j + 2 <= ny - 1,
 * 2k + 2 <= nz - 1. */
int tree_e0_s2_row(const hoct_volume *vol, int64_t i0, int64_t count, int64_t j, int64_t k,
                   uint32_t *out);

/* Fills min/max of every node from a volume, bottom-up. */
void tree_minmax(hoct_tree *t, const hoct_volume *vol);
/* Completes e0 below the cut (from the decoded volume, + u) and the error lists e_p. */
hoct_status tree_finish_errors(hoct_tree *t, hoct_error *err);

/* Corner coding (codec.c). encode: fills t->decoded's corner samples, the sec_corners
 * payload and stored_samples, given the cut, on up to `threads` threads (the same bytes for
 * any count). open: reads the section's header and chunk table (data must outlive t); then
 * decode_all decodes every chunk (on t->threads) into t->decoded, or box decodes the chunks
 * a box [lo, hi] needs and fills that box of tree_codec_partial. */
hoct_status tree_codec_encode(hoct_tree *t, const hoct_volume *vol, int threads, hoct_error *err);
hoct_status tree_codec_open(hoct_tree *t, const unsigned char *data, size_t n, const char *what,
                            hoct_error *err);
hoct_status tree_codec_decode_all(hoct_tree *t, hoct_error *err);
hoct_status tree_codec_box(hoct_tree *t, const int64_t lo[3], const int64_t hi[3],
                           hoct_error *err);
const hoct_volume *tree_codec_partial(const hoct_tree *t);
/* The file an opened tree came from (NULL for a built one). */
const char *tree_codec_path(const hoct_tree *t);
/* Forgets every decoded chunk (after a decode that could not be finished). */
void tree_codec_reset(hoct_tree *t);
/* The error naming record x of the corner chunks (0: the levels above them) and its damage. */
hoct_status tree_chunk_fail(const hoct_tree *t, int64_t x, hoct_error *err);
void tree_chunks_free(tree_chunks *ck);
/* Fills every sample of t->decoded not coded from its terminal node, on up to `threads`
 * threads; frees t->written. */
hoct_status tree_fill(hoct_tree *t, int threads, hoct_error *err);

/* Whether the decoded volume is the original: an exact octree (u_nodal = 0) over exact
 * corners (u = 0, float32, or the indices of the values present). */
static inline int tree_decoded_exact(const hoct_tree *t) {
  return t->u_nodal == 0 && (t->u_quant == 0 || t->corners_exact);
}
/* Whether ERRS holds e0 (format version 2: never; the nodal errors of the active nodes are
 * recomputed from the decoded volume, tree_exact_active_errors). */
static inline int tree_errs_stored(const hoct_tree *t) {
  (void)t;
  return 0;
}
/* e0 of every active node from the decoded volume: its nodal error there, plus u where the
 * decoded volume is not the original (every decoded sample is within u of it, so that is an
 * upper bound on the error against the original, as below the cut); at most u_nodal +
 * u_quant at terminal nodes, above it at the others. */
void tree_exact_active_errors(hoct_tree *t);

/* Serialises geometry, cut and errors into the sections (tree_file.c). */
hoct_status tree_encode_sections(hoct_tree *t, int level, hoct_error *err);

#endif
