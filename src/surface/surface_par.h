/* surface_par.h: the threaded steps of the surface encoding (merge.c, hosurface.c). */
#ifndef HOCT_SURFACE_PAR_H
#define HOCT_SURFACE_PAR_H

#include "surface/hosurface_internal.h"
#include "util/par.h"

/* surf_merge on up to `threads` threads; the same lists as one thread. */
hoct_status surf_merge_threads(hoct_hsurface *s, int threads, hoct_error *err);

/* A per-thread cache of rebuilt extracted cells per (level, case). */
typedef struct surf_pcache surf_pcache;
surf_pcache *surf_pcache_new(void);
void surf_pcache_free(surf_pcache *c);
/* surf_node_polys of a record, through the cache for extracted cells in full cubes (the same
 * polygons); 1 done, 0 failed. */
int surf_polys_cached(const hoct_hsurface *s, surf_pcache *c, int level, const surf_rec *r,
                     hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count);

/* How many polygons surf_polys_cached gives for r and their vertex counts (5 bits each, the
 * first in the lowest bits), without making them where the cache knows; 1 done, 0 failed. */
int surf_polys_shape(const hoct_hsurface *s, surf_pcache *c, int level, const surf_rec *r,
                    int *count, uint32_t *nvpack);

/* Remembered merges of groups of 8 leaf cells, keyed by their cases (merge.c): one table for
 * the process, shared by threads, made on first use (NULL: out of memory, no memo). */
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

#endif
