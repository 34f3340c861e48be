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
  int written_vm;     /* written is reserved address space (an opened file's boxes) */
  int64_t stored_samples, from_nonleaf;
  int corners_exact;  /* the corners were coded as indices of the values present (codec.c):
                         with u_nodal = 0 the decoded volume is the original */
  int64_t file_bytes;
  int64_t section_bytes[8];
};

/* Element i of an array of the sample type, as a double; and set to v (a value of the type). */
double tree_typed_get(hoct_type type, const void *arr, int64_t i);
void tree_typed_set(hoct_type type, void *arr, int64_t i, double v);
/* The rule for coding the indices of the values present (codec.c): an 8- or 16-bit type whose
 * values, marked nonzero in map (by value - type minimum, 2^bits entries), are few for their
 * range, at most half the integers between the least and the largest (as stent's are). Then
 * the count, the values in vals (increasing; room for 2^bits) and map turned into each
 * value's index; else 0. */
int64_t tree_values_few(hoct_type type, uint16_t *map, int64_t *vals);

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
/* Only the active and terminal bits of every level (a bounded build's tree, an opened
 * file's), and the rest (min, max, error lists: a decoded one's); each skips what is there. */
hoct_status tree_alloc_bits(hoct_tree *t, hoct_error *err);
hoct_status tree_alloc_ranges(hoct_tree *t, hoct_error *err);
/* Frees t->written, however it was allocated. */
void tree_written_free(hoct_tree *t);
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

/* Whether the samples of `part` (a box of the volume whose first sample is at off) are all
 * within u of the interpolation of node box b (which holds the part) from its corner values:
 * e0 <= u as tree_node_e0 measures it, over that part of the node. */
int tree_part_within(const hoct_volume *part, const int64_t off[3], const tree_box *b,
                     const double corners[8], double u);
/* The split of the build's u into t->u_nodal and t->u_quant (build.c). */
void tree_split_u(hoct_tree *t, const hoct_build_opts *o);
/* The terminal cut of t from vol (build.c): active and terminal bits of every node, e0 of
 * the active ones. */
hoct_status tree_select_cut(hoct_tree *t, const hoct_volume *vol, const hoct_build_opts *o,
                            hoct_error *err);
/* Sets depth and level sizes for dims with the depth L given (a chunk's own tree: the
 * levels of the whole tree's below the chunk level). */
void tree_init_geometry_depth(hoct_tree *t, const hoct_volume *vol, int L);
/* Saves a tree whose corner section goes on in a scratch file (bounded.c). */
hoct_status tree_save_tail(const hoct_tree *t, const char *path, const file_tail *tail,
                           hoct_error *err);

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
/* What a bounded build (bounded.c) gives the corner coder: the predictor flags of the levels
 * below the chunks (from its first pass), a window loader (row -1: the samples chunk 0 codes;
 * else the row r = j + n[1] k of chunks, into the arrays the coder was given), a hook for a
 * row that is done (its window may go), and two scratch files: the tokens, and the records
 * (rec_bytes of them, CRC-32 rec_crc, written after the section's head). */
typedef struct tree_enc_io {
  void *ctx;
  uint64_t cubic, facex;
  hoct_status (*load)(void *ctx, int64_t row, hoct_error *err);
  void (*done)(void *ctx, int64_t row);
  int spill_fd, rec_fd;
  uint64_t spill_at, rec_bytes;
  uint32_t rec_crc;
  /* Several processes (sum set; hoct-mpi): this one codes rows [row0, row1) (whole slabs of
   * chunks), and chunk 0 where rank0; plane >= 0: the slab of chunks above them,
   * whose low plane's edges and faces it decodes first (load_plane fills that slice), as the
   * process that codes them will; sum adds arrays over the processes. The records go to
   * rec_fd in order, the section's head is the same on every process. */
  int64_t row0, row1, plane;
  int rank0;
  hoct_status (*load_plane)(void *ctx, int64_t z, hoct_error *err);
  hoct_status (*sum)(void *ctx, uint64_t *v, size_t n, hoct_error *err);
} tree_enc_io;
/* Codes t's corners from orig (coding type ct: the sample type, or with vals the indices of
 * the nvals values present) with dec and t->written as the coder's arrays, the head of the
 * section into out and the records into io->rec_fd. */
hoct_status tree_codec_encode_io(hoct_tree *t, hoct_type ct, const void *orig, void *dec,
                                 int threads, const int64_t *vals, int64_t nvals,
                                 tree_enc_io *io, file_wbuf *out, int64_t *count,
                                 hoct_error *err);
/* The chunk level: nodes of 64 cells, or the root where the tree is not deeper than that. */
int tree_chunk_level(const hoct_tree *t);

/* A bounded build shared by `size` processes (hoct-mpi; mpi/): each reads and codes its own
 * slabs of chunks, and these collective steps, called by every process in the same order,
 * join what they found. NULL for one process. */
typedef struct tree_comm {
  void *ctx;
  int rank, size;
  hoct_status (*sum)(void *ctx, uint64_t *v, size_t n, hoct_error *err); /* in place, all */
  hoct_status (*bor)(void *ctx, uint8_t *v, size_t n, hoct_error *err);  /* bitwise or */
  /* every process's n bytes, in rank order, into all (size * n bytes) */
  hoct_status (*gather)(void *ctx, const void *mine, void *all, size_t n, hoct_error *err);
  /* the status of the first process that failed (and its message in err), for all. A
   * failure met between these points (in the corner coder) is the process's alone: its
   * caller stops the others (MPI_Abort). */
  hoct_status (*agree)(void *ctx, hoct_status st, hoct_error *err);
} tree_comm;
hoct_status tree_build_file_comm(const char *in, const hoct_read_opts *ropts,
                                 const hoct_build_opts *opts, const char *out,
                                 const tree_comm *cm, struct hoct_tree_info *info,
                                 hoct_error *err);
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

/* The predictor choice's cost sums of level l (>= the chunk level, integer coding type ct)
 * over the box [lo, hi] of t's volume orig (codec_tmpl.h, prefer_box), added to cost; and
 * the flags they pick. A build sums them over the chunks it codes. */
void tree_prefer_box(const hoct_tree *t, hoct_type ct, const void *orig, int l,
                     const int64_t lo[3], const int64_t hi[3], uint64_t cost[4]);
int tree_prefer_pick(const uint64_t cost[4]);

/* Serialises geometry, cut and errors into the sections (tree_file.c). */
hoct_status tree_encode_sections(hoct_tree *t, int level, hoct_error *err);

#endif
