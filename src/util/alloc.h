/* alloc.h: the library's allocator. Every allocation of hoct's own memory goes through these,
 * so that a test can make the k-th one fail (util_alloc_fail_at) and check that each failure
 * gives a clean error and leaks nothing. Off by default, and then the cost is one relaxed
 * atomic load per call. The memory is plain malloc memory: release it with free (or
 * util_free). Memory handed to or taken from Teem, niftilib, zlib or zstd stays with their
 * allocators, not these. */
#ifndef HOCT_UTIL_ALLOC_H
#define HOCT_UTIL_ALLOC_H

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

void *util_malloc(size_t n);
void *util_calloc(size_t n, size_t size);
void *util_realloc(void *p, size_t n);
char *util_strdup(const char *s);
/* posix_memalign's contract: 0, or an error number (ENOMEM) with *p unset. */
int util_memalign(void **p, size_t align, size_t n);
static inline void util_free(void *p) { free(p); }

/* For tests, process-wide, safe from any thread. util_alloc_fail_at(k), k > 0: the k-th
 * allocation from now fails (once; the ones after succeed); k < 0: count only; 0: off (the
 * default). Either way the count restarts at 0. */
void util_alloc_fail_at(int64_t k);
/* The allocations since the last util_alloc_fail_at (0 while off). */
int64_t util_alloc_count(void);
/* 1 when the failure asked for by the last util_alloc_fail_at has happened. */
int util_alloc_failed(void);
/* The check every allocation makes: 1 when this one is to fail. */
int util_alloc_fail_now(void);

#endif
