/* fastclip.h: 64-bit versions of the exact rebuild and box clip (fastclip.c), for the hot
 * paths of merging and polygon export. Same results as hoct_surface_rebuild and
 * hoct_xpolygon_clip_aabb whenever they succeed; they refuse (rather than risk overflow)
 * anything outside their bounds, and the caller then uses the general versions. */
#ifndef HOCT_FASTCLIP_H
#define HOCT_FASTCLIP_H

#include "hoct/surface.h"

/* hoct_surface_rebuild without the error message: 1 done (same output), 0 use the general
 * version (bounds, or an input it would refuse). */
int surf_fast_rebuild(const hoct_surface_node *node, const int64_t lo[3], int64_t cells,
                     hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count);
/* hoct_xpolygon_clip_aabb: 1, 0 or -1 as it returns them, or -2: use the general version. */
int surf_fast_clip_aabb(const hoct_xpolygon *in, const int64_t lo[3], const int64_t hi[3],
                       hoct_xpolygon *out);
/* 1 when plane p cut by the box [lo, hi] and by the half-spaces m[h] . X <= e[h] w
 * (h < nh) has positive area, 0 when it has none, -1 out of bounds (decide otherwise). */
int surf_fast_patch_nonempty(const hoct_plane *p, const int64_t lo[3], const int64_t hi[3], int nh,
                            const int m[][3], const int64_t e[]);

#endif
