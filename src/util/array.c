/* array.c: growable arrays and the block cache (util/array.h). */
#include <stdlib.h>
#include <string.h>

#include "util/alloc.h"
#include "util/array.h"
#include "util/util.h"

void *util_grow_slow(void *p, size_t *cap, size_t need, size_t elem, size_t first) {
  if (need <= *cap) return p;
  size_t nc = *cap ? 2 * *cap : first;
  while (nc < need) nc *= 2;
  void *q = util_big_realloc(p, *cap * elem, nc * elem);
  if (q) *cap = nc;
  return q;
}

void *util_blk_get(util_blocks *c, size_t n) {
  if (n < UTIL_BLK_MIN) return util_malloc(n ? n : 1);
  int best = -1;
  for (int i = 0; i < c->n; i++)
    if (!c->used[i] && c->cap[i] >= n && (best < 0 || c->cap[i] < c->cap[best])) best = i;
  if (best >= 0) {
    c->used[best] = 1;
    return c->p[best];
  }
  size_t cap = (n + UTIL_BLK_MIN - 1) & ~(UTIL_BLK_MIN - 1); /* whole megabytes */
  void *q = util_big_alloc(cap);
  if (!q || c->n == UTIL_BLK_MAX) return q;
  c->p[c->n] = q;
  c->cap[c->n] = cap;
  c->used[c->n++] = 1;
  return q;
}

void *util_blk_calloc(util_blocks *c, size_t n, size_t size) {
  if (size && n > SIZE_MAX / size) return NULL;
  void *q = util_blk_get(c, n * size);
  if (q) memset(q, 0, n * size);
  return q;
}

void util_blk_put(util_blocks *c, void *q) {
  if (!q) return;
  for (int i = 0; i < c->n; i++)
    if (c->p[i] == q) {
      c->used[i] = 0;
      return;
    }
  free(q);
}

void util_blk_done(util_blocks *c) {
  for (int i = 0; i < c->n; i++) free(c->p[i]);
  c->n = 0;
}
