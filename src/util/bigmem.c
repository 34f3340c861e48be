/* bigmem.c: large arrays on transparent huge pages (see util.h). */
#define _DEFAULT_SOURCE /* MADV_HUGEPAGE */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "util/alloc.h"
#include "util/util.h"

#define BIG ((size_t)2 << 20)

static void huge_hint(void *p, size_t n) {
#ifdef MADV_HUGEPAGE
  uintptr_t a = ((uintptr_t)p + BIG - 1) & ~(uintptr_t)(BIG - 1);
  uintptr_t b = ((uintptr_t)p + n) & ~(uintptr_t)(BIG - 1);
  if (b > a) (void)madvise((void *)a, b - a, MADV_HUGEPAGE);
#else
  (void)p, (void)n;
#endif
}

void *util_big_alloc(size_t n) {
  if (n < BIG / 2) return util_malloc(n ? n : 1);
  if (n > SIZE_MAX - BIG) return NULL;
  size_t r = (n + BIG - 1) & ~(BIG - 1);
  void *p = NULL;
  if (util_memalign(&p, BIG, r)) return NULL;
  huge_hint(p, r);
  return p;
}

void *util_big_calloc(size_t n, size_t size) {
  if (size && n > SIZE_MAX / size) return NULL;
  void *p = util_big_alloc(n * size);
  if (p) memset(p, 0, n * size);
  return p;
}

/* a large block is moved by hand: realloc would copy it into pages not yet hinted */
void *util_big_realloc(void *p, size_t old, size_t n) {
  if (n < BIG / 2) return util_realloc(p, n ? n : 1);
  void *q = util_big_alloc(n);
  if (!q) return NULL;
  if (p) memcpy(q, p, old < n ? old : n);
  free(p);
  return q;
}
