/* hosurface_internal.h: the surface encoding object, shared by hosurface.c, merge.c,
 * adaptive.c and surface_file.c (not public). */
#ifndef HOCT_HOSURFACE_INTERNAL_H
#define HOCT_HOSURFACE_INTERNAL_H

#include "hoct/surface.h"
#include "hoct/tree.h"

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

int surf_push(surf_list *l, const surf_rec *r);
int surf_push_patch(hoct_hsurface *s, const hoct_xpolygon *p);
/* room for n records in all (one allocation before a join); 0 when out of memory */
int surf_reserve(surf_list *l, size_t n);
/* appends all of src to dst; 0 when out of memory */
int surf_append(surf_list *dst, const surf_list *src);
void surf_sort(surf_list *l);
/* the lists' order: Morton (z-order) of the node coordinates */
int surf_rec_cmp(const void *a, const void *b);
/* node size in cells and its doubled-coordinate box, clipped; 1 when unclipped (a cube) */
int surf_box(const hoct_hsurface *s, int level, const int64_t c[3], int64_t lo[3], int64_t hi[3]);
/* nodes per axis at a level */
void surf_level_dims(const hoct_hsurface *s, int level, int64_t n[3]);
/* rebuild of a node clipped to its box */
hoct_status surf_node_polys(const hoct_hsurface *s, int level, const int64_t c[3],
                           const hoct_surface_node *node, hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES],
                           int *count, hoct_error *err);
/* the DiscMC node of a case scaled to a cube of `cells` cells whose low sample is lo */
hoct_surface_node surf_scaled_node(unsigned case_index, const int64_t lo[3], int64_t cells);
/* the statistics before (after = 0) or after merging, in chunks on up to `threads` threads */
void surf_count_stats(hoct_hsurface *s, int after, int threads);
hoct_status surf_merge(hoct_hsurface *s, hoct_error *err);
/* Which nodes start a cell of an adaptive partition: the first node at or below one where
 * pred is 1 whose box is a full cube becomes a cell. pred must be a pure function of the node
 * (it is asked many times); leaves are always cells. */
typedef int (*surf_cell_pred)(void *ctx, int level, const int64_t c[3]);
/* cells of a partition and their crack patches (adaptive.c); pred NULL: the tree's terminal
 * volume nodes (the paper's adaptive extraction). Subtrees on up to `threads` threads, the
 * same lists in the same order; a predicate may keep state, so with one the run stays on the
 * calling thread. fuse: merge the groups of leaf cells on the way, as the full-resolution
 * extraction does (surf_fuse_group), and start the merge one level up. */
hoct_status surf_adaptive_extract(hoct_hsurface *s, const hoct_tree *t, surf_cell_pred pred,
                                 void *pctx, int threads, int fuse, hoct_error *err);
hoct_hsurface *surf_new(void);
/* a new empty encoding of t at iso (validated: tree with a decoded volume, iso not NaN) */
hoct_status surf_create(const hoct_tree *t, double iso, int mode, hoct_hsurface **out,
                       hoct_error *err);
/* after extraction (started at surf_now() = t0): timing, statistics, the merge when asked */
hoct_status surf_finish(hoct_hsurface *s, double t0, int merge, int threads, hoct_error *err);
double surf_now(void);

#endif
