/* hsurface.h: the surface encoding object and the steps that build it, shared by the files of
 * the surface stage (not public; other stages use surface/surface_internal.h).
 *
 * Who calls whom (no circles):
 *   build.c (orchestration), msurface.c, surface_file.c
 *     -> full.c, adaptive.c (extraction)  -> merge.c (merge, leaf fusion)
 *     -> polygons.c (polygons out)        -> pcache.c (rebuild cache), memo.c (merge memo)
 *     -> stats.c                          -> hsurface.c (the object, lists, node rebuild) */
#ifndef HOCT_SURFACE_HSURFACE_H
#define HOCT_SURFACE_HSURFACE_H

#include <string.h>

#include "hoct/surface.h"
#include "hoct/tree.h"
#include "surface/surface_internal.h"

#define SURF_MAX_LEVELS 64

/* One node of a per-level sparse list: integer node coordinates at its level, its terminal
 * surface node (planes in global doubled coordinates). flags: SURF_BLOCKED marks a node that
 * holds surface below it but is not a terminal surface node (merging only). */
typedef struct surf_rec {
  int64_t c[3];
  hoct_surface_node node;
  uint8_t flags;
  uint8_t cs; /* the DiscMC case of an extracted cell (node = the case scaled to it), 0 when
               * the node is not one (merged, or read from a file) */
  float err;  /* multiresolution: the recorded error of a coarse approximation (index units),
               * 0 for a leaf cell or a lossless merge */
} surf_rec;
#define SURF_BLOCKED 1
#define SURF_FUSED 2 /* a parent made by the merge during extraction, not an extracted cell */

typedef struct surf_list {
  surf_rec *r;
  size_t n, cap;
} surf_list;

struct hoct_hsurface {
  int64_t dims[3]; /* sample dims of the volume */
  int L;           /* depth */
  double iso, u;
  int mode, merged;
  int leaf_merged; /* the leaf level was merged during extraction: the merge starts above it */
  int64_t fused[HOCT_CONFIG_COUNT]; /* the leaf cells that merge replaced, never stored */
  surf_list lv[SURF_MAX_LEVELS];
  hoct_xpolygon *patches; /* explicit crack patches */
  size_t npatches, cappatches;
  hoct_surface_stats st;
};

/* ---- the object and its lists (hsurface.c) ----------------------------------------------- */

hoct_hsurface *surf_new(void);
/* a new empty encoding of t at iso (validated: tree with a decoded volume, iso not NaN) */
hoct_status surf_create(const hoct_tree *t, double iso, int mode, hoct_hsurface **out,
                       hoct_error *err);
/* room for n records; lists grow on huge pages (util.h: fresh pages are most of the cost);
 * 0 when out of memory */
int surf_list_grow(surf_list *l, size_t n);
/* (inline: the extraction's and the merge's inner loops push every record) */
static inline int surf_push(surf_list *l, const surf_rec *r) {
  if (l->n == l->cap && !surf_list_grow(l, l->cap ? 2 * l->cap : 256)) return 0;
  l->r[l->n++] = *r;
  return 1;
}
/* room for n records in all (one allocation before a join); 0 when out of memory */
static inline int surf_reserve(surf_list *l, size_t n) { return surf_list_grow(l, n); }
/* appends all of src to dst; 0 when out of memory */
int surf_append(surf_list *dst, const surf_list *src);
int surf_push_patch(hoct_hsurface *s, const hoct_xpolygon *p);
/* the lists' order: Morton (z-order) of the node coordinates */
int surf_rec_cmp(const void *a, const void *b);
void surf_sort(surf_list *l);
/* nodes per axis at a level */
static inline void surf_level_dims(const hoct_hsurface *s, int level, int64_t n[3]) {
  int64_t sz = (int64_t)1 << (s->L - level);
  for (int a = 0; a < 3; a++) n[a] = (s->dims[a] - 1 + sz - 1) / sz;
}
/* node size in cells and its doubled-coordinate box, clipped; 1 when unclipped (a cube) */
static inline int surf_box(const hoct_hsurface *s, int level, const int64_t c[3], int64_t lo[3],
                           int64_t hi[3]) {
  int64_t sz = (int64_t)1 << (s->L - level);
  int cube = 1;
  for (int a = 0; a < 3; a++) {
    lo[a] = 2 * c[a] * sz;
    hi[a] = lo[a] + 2 * sz;
    if (hi[a] > 2 * (s->dims[a] - 1)) hi[a] = 2 * (s->dims[a] - 1), cube = 0;
  }
  return cube;
}
/* rebuild of a node clipped to its box */
hoct_status surf_node_polys(const hoct_hsurface *s, int level, const int64_t c[3],
                           const hoct_surface_node *node, hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                           int *count, hoct_error *err);
/* the DiscMC node of a case scaled to a cube of `cells` cells whose low sample is lo */
hoct_surface_node surf_scaled_node(unsigned case_index, const int64_t lo[3], int64_t cells);
/* wall clock, seconds */
double surf_now(void);

/* ---- the rebuild cache (pcache.c; surf_pcache itself is in surface_internal.h) ------------ */

/* surf_node_polys of a record, through the cache for extracted cells and merged nodes in full
 * cubes (the same polygons); 1 done, 0 failed. */
int surf_polys_cached(const hoct_hsurface *s, surf_pcache *c, int level, const surf_rec *r,
                     hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count);

/* a hash of a key compared as bytes (padding zeroed), a word at a time (the caches' and the
 * memo's) */
static inline uint64_t surf_key_hash(const void *key, size_t n) {
  const unsigned char *b = key;
  uint64_t h = 0x9E3779B97F4A7C15ull;
  for (size_t i = 0; i < n; i += 8) {
    uint64_t w = 0;
    memcpy(&w, b + i, n - i < 8 ? n - i : 8);
    h = (h ^ w) * 0xff51afd7ed558ccdull;
    h ^= h >> 32;
  }
  return h;
}

/* ---- the merge memo (memo.c): process-wide, answers that are pure functions of their keys -- */

/* Remembered merges of groups of 8 leaf cells, keyed by their cases: one table for the
 * process, shared by threads, made on first use (NULL: out of memory, no memo). */
typedef struct surf_gmemo surf_gmemo;
surf_gmemo *surf_gmemo_shared(void);
/* The key of a group of leaf cells whose 8 cells all lie in the volume: case q (0 for an
 * uncrossed cell) in byte q, octant q = x | y << 1 | z << 2; 0 stands for "no key". */
static inline uint64_t surf_leaf_key(const unsigned char cs[8]) {
  uint64_t k = 0;
  for (int q = 0; q < 8; q++) k |= (uint64_t)cs[q] << (8 * q);
  return k;
}
/* A remembered answer for the group of parent pc: 1 merged (node set), 0 not merged, -1 not
 * known (or no memo, or key 0). */
int surf_gmemo_peek(surf_gmemo *g, uint64_t key, const int64_t pc[3], hoct_surface_node *node);
void surf_gmemo_put(surf_gmemo *g, uint64_t key, const int64_t pc[3], int merged,
                    const hoct_surface_node *node);

/* Groups above the leaves, keyed by the whole group moved to the parent's corner (a second
 * process-wide table). */
typedef struct surf_umemo surf_umemo;
typedef struct surf_ukey {
  uint8_t depth; /* L - l: the children are cubes of 2^depth cells */
  uint8_t config[8], unions[8];
  struct { int64_t d; uint8_t dir; int8_t sign; } plane[8][HOCT_SURFACE_MAX_PLANES];
} surf_ukey;
surf_umemo *surf_umemo_shared(void);
/* the key of the group (children at level l, rec[q] in octant q or NULL), with its hash and
 * the parent's doubled corner plo; 0 when the table does not take the group */
int surf_ukey_make(const hoct_hsurface *s, int l, const int64_t pc[3],
                   const surf_rec *const rec[8], int64_t plo[3], surf_ukey *k, uint64_t *hash);
/* 1 merged (node set, moved to the parent at plo), 0 not, -1 not known */
int surf_umemo_peek(surf_umemo *u, const surf_ukey *k, uint64_t hash, const int64_t plo[3],
                    hoct_surface_node *node);
void surf_umemo_put(surf_umemo *u, const surf_ukey *k, uint64_t hash, const int64_t plo[3],
                    int merged, const hoct_surface_node *node);

/* ---- the merge and the leaf fusion (merge.c) --------------------------------------------- */

/* the lossless bottom-up merge on up to `threads` threads; the same lists as one thread */
hoct_status surf_merge(hoct_hsurface *s, int threads, hoct_error *err);
/* The merge of one sibling group at level l (children at l, parent pc at l - 1): rec[q] the
 * child in octant q or NULL. Sets *parent to the merged node, or to a blocked marker, and
 * returns 1 merged, 0 not, -1 when a child's rebuild failed. key: surf_leaf_key of a leaf
 * group, or 0; with a memo g the answer is remembered. */
int surf_merge_group(const hoct_hsurface *s, surf_pcache *m, surf_gmemo *g, int l,
                    const int64_t pc[3], const surf_rec *const rec[8], uint64_t key,
                    surf_rec *parent);
/* The merge of a group of leaf cells as an extraction finds it (parent pc at level L - 1;
 * bit x + 3y + 9z of in: 1 where sample 2 pc + (x, y, z) is inside; nb[a]: 3 samples along axis a,
 * or 2 where the volume ends after the first cell): the parent (merged, or a blocked marker;
 * flagged SURF_FUSED) goes to par, the cells to kept when they do not merge, and the cells
 * merged away are counted per configuration in consumed. The same records as extracting the
 * cells and merging them after. Returns 0, 1 out of memory, 2 a rebuild failed. */
int surf_fuse_group(const hoct_hsurface *s, surf_pcache *m, surf_gmemo *g, const int64_t pc[3],
                   uint32_t in, const int nb[3], surf_list *kept, surf_list *par,
                   int64_t consumed[HOCT_CONFIG_COUNT]);
/* The DiscMC case of the cell at (x, y, z) of a 3 x 3 x 3 block of inside bits (bit
 * x + 3y + 9z): its 8 corners are bits b, b + 1, b + 3, b + 4, b + 9, ... with b its own. */
static inline unsigned surf_block_case(uint32_t in, int x, int y, int z) {
  uint32_t t = in >> (x + 3 * y + 9 * z);
  return (t & 3u) | ((t >> 1) & 0xCu) | ((t >> 5) & 0x30u) | ((t >> 6) & 0xC0u);
}

/* ---- extraction (full.c, adaptive.c) ----------------------------------------------------- */

/* every crossed leaf cell of the decoded volume, subtrees on up to `threads` threads; fuse:
 * merge the groups of leaf cells on the way (surf_fuse_group) */
hoct_status surf_full_extract(hoct_hsurface *s, const hoct_tree *t, int threads, int fuse,
                              hoct_error *err);
/* Which nodes start a cell of an adaptive partition: the first node at or below one where
 * pred is 1 whose box is a full cube becomes a cell. pred must be a pure function of the node
 * (it is asked many times); leaves are always cells. */
typedef int (*surf_cell_pred)(void *ctx, int level, const int64_t c[3]);
/* cells of a partition and their crack patches; pred NULL: the tree's terminal volume nodes
 * (the paper's adaptive extraction). Subtrees on up to `threads` threads, the same lists in
 * the same order; a predicate may keep state, so with one the run stays on the calling
 * thread. fuse: merge the groups of leaf cells on the way, as the full-resolution extraction
 * does, and start the merge one level up. */
hoct_status surf_adaptive_extract(hoct_hsurface *s, const hoct_tree *t, surf_cell_pred pred,
                                 void *pctx, int threads, int fuse, hoct_error *err);

/* ---- statistics (stats.c) and orchestration (build.c) ------------------------------------ */

/* the statistics before (after = 0) or after merging, in chunks on up to `threads` threads */
void surf_count_stats(hoct_hsurface *s, int after, int threads);
/* after extraction (started at surf_now() = t0): timing and statistics */
void surf_finish(hoct_hsurface *s, double t0, int threads);
/* the merge with its timing and statistics (no-op when merged) */
hoct_status surf_merge_timed(hoct_hsurface *s, int threads, hoct_error *err);

#endif
