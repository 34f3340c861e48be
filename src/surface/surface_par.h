/* surface_par.h: the threaded steps of the surface encoding (merge.c, hosurface.c). */
#ifndef HOCT_SURFACE_PAR_H
#define HOCT_SURFACE_PAR_H

#include "hosurface_internal.h"
#include "par.h"

/* hos_merge on up to `threads` threads; the same lists as one thread. */
hoct_status hos_merge_threads(hoct_hsurface *s, int threads, hoct_error *err);

/* A per-thread cache of rebuilt extracted cells per (level, case). */
typedef struct hos_pcache hos_pcache;
hos_pcache *hos_pcache_new(void);
void hos_pcache_free(hos_pcache *c);
/* hos_node_polys of a record, through the cache for extracted cells in full cubes (the same
 * polygons); 1 done, 0 failed. */
int hos_polys_cached(const hoct_hsurface *s, hos_pcache *c, int level, const hos_rec *r,
                     hoct_xpolygon out[HOCT_SURFACE_MAX_PLANES], int *count);

/* How many polygons hos_polys_cached gives for r and their vertex counts (5 bits each, the
 * first in the lowest bits), without making them where the cache knows; 1 done, 0 failed. */
int hos_polys_shape(const hoct_hsurface *s, hos_pcache *c, int level, const hos_rec *r,
                    int *count, uint32_t *nvpack);

#endif
