/* bigmem.c: large arrays on transparent huge pages (see util.h). */
#define _GNU_SOURCE /* MADV_HUGEPAGE, O_TMPFILE */
#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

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

void *util_vm_reserve(size_t n) {
  void *p = mmap(NULL, n ? n : 1, PROT_READ | PROT_WRITE,
                 MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  return p == MAP_FAILED ? NULL : p;
}

void util_vm_drop(void *p, size_t off, size_t len) {
  const uintptr_t pg = (uintptr_t)sysconf(_SC_PAGESIZE);
  uintptr_t a = ((uintptr_t)p + off + pg - 1) & ~(pg - 1), b = ((uintptr_t)p + off + len) & ~(pg - 1);
  if (b > a) (void)madvise((void *)a, b - a, MADV_DONTNEED);
}

void util_vm_free(void *p, size_t n) {
  if (p) munmap(p, n ? n : 1);
}

int util_scratch_open(const char *near) {
  char dir[4096];
  const char *slash = near ? strrchr(near, '/') : NULL;
  if (!slash) snprintf(dir, sizeof dir, ".");
  else if (slash == near) snprintf(dir, sizeof dir, "/");
  else snprintf(dir, sizeof dir, "%.*s", (int)(slash - near), near);
  int fd = -1;
#ifdef O_TMPFILE
  fd = open(dir, O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
  if (fd >= 0) return fd;
#endif
  char path[4200];
  snprintf(path, sizeof path, "%s/.hoct-scratch-XXXXXX", dir);
  fd = mkstemp(path);
  if (fd >= 0) unlink(path);
  return fd;
}
