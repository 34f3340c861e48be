/* alloc.c: the library's allocator and its failure injection (util/alloc.h). */
#include <errno.h>
#include <stdatomic.h>
#include <string.h>

#include "util/alloc.h"

/* The hook's state: static, so no global is visible even inside the library; the functions are
 * hidden like every util_ one, so none is exported from libhoct.so. */
static _Atomic int64_t fail_at; /* 0: off; > 0: the allocation to fail; < 0: count only */
static _Atomic int64_t count;

void util_alloc_fail_at(int64_t k) {
  atomic_store(&fail_at, 0);
  atomic_store(&count, 0);
  atomic_store(&fail_at, k);
}

int64_t util_alloc_count(void) { return atomic_load(&count); }

int util_alloc_failed(void) {
  int64_t k = atomic_load(&fail_at);
  return k > 0 && atomic_load(&count) >= k;
}

/* Called on the allocation made to fail: a place for a debugger's breakpoint. */
__attribute__((noinline)) static int failing(void) {
  __asm__ volatile("");
  return 1;
}

int util_alloc_fail_now(void) {
  int64_t k = atomic_load_explicit(&fail_at, memory_order_relaxed);
  if (__builtin_expect(k == 0, 1)) return 0;
  int64_t c = atomic_fetch_add_explicit(&count, 1, memory_order_relaxed) + 1;
  return c == k ? failing() : 0;
}

void *util_malloc(size_t n) {
  if (util_alloc_fail_now()) return errno = ENOMEM, NULL;
  return malloc(n);
}

void *util_calloc(size_t n, size_t size) {
  if (util_alloc_fail_now()) return errno = ENOMEM, NULL;
  return calloc(n, size);
}

void *util_realloc(void *p, size_t n) {
  if (util_alloc_fail_now()) return errno = ENOMEM, NULL;
  return realloc(p, n);
}

char *util_strdup(const char *s) {
  size_t n = strlen(s) + 1;
  char *d = util_malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

int util_memalign(void **p, size_t align, size_t n) {
  if (util_alloc_fail_now()) return ENOMEM;
  return posix_memalign(p, align, n);
}
