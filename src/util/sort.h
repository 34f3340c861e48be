/* sort.h: a stable counting sort on a thread pool, and a qsort comparator. */
#ifndef HOCT_UTIL_SORT_H
#define HOCT_UTIL_SORT_H

#include <stddef.h>
#include <stdint.h>

#include "util/array.h"
#include "util/par.h"

/* Items 0 .. n-1 by key[i] < nkeys: start[k] (nkeys + 1 entries) the first place of key k,
 * order the items grouped by key, each group in item order (so the same as one pass, for
 * every thread count). Each of up to UTIL_PSORT_TASKS tasks counts and scatters a contiguous
 * range of items with a histogram of its own (from bk). Returns 1, 0 when out of memory. */
#define UTIL_PSORT_TASKS 8
int util_psort(util_par_pool *pool, util_blocks *bk, const uint32_t *key, size_t n, size_t nkeys,
               uint32_t *start, uint32_t *order);

/* qsort comparator of uint64_t, increasing. */
int util_u64_cmp(const void *a, const void *b);

#endif
