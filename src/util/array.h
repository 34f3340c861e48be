/* array.h: growable arrays and a cache of large scratch blocks, for passes that make many
 * arrays of sizes known only as they go (the mesh build's steps). */
#ifndef HOCT_UTIL_ARRAY_H
#define HOCT_UTIL_ARRAY_H

#include <stddef.h>
#include <stdint.h>

/* p grown (doubling, from `first` elements) to hold at least `need` elements of `elem`
 * bytes, through util_big_realloc; p itself when it already does. NULL when out of memory:
 * p is then still valid and *cap unchanged. */
void *util_grow_slow(void *p, size_t *cap, size_t need, size_t elem, size_t first);
static inline void *util_grow(void *p, size_t *cap, size_t need, size_t elem, size_t first) {
  if (need <= *cap) return p;
  return util_grow_slow(p, cap, need, elem, first);
}

/* A growable array of uint32_t; {0} is empty. Release a with free. */
typedef struct util_u32vec {
  uint32_t *a;
  size_t n, cap;
} util_u32vec;

/* Appends x; 0 when out of memory (v unchanged). */
static inline int util_u32_push(util_u32vec *v, uint32_t x) {
  uint32_t *a = util_grow(v->a, &v->cap, v->n + 1, sizeof *a, 1024);
  if (!a) return 0;
  v->a = a;
  v->a[v->n++] = x;
  return 1;
}

/* A cache of large blocks: a block given back (util_blk_put) is handed out again by a later
 * util_blk_get that fits in it, so a series of passes touches about its peak of fresh memory
 * instead of the sum of its arrays (fresh memory costs its page faults and the kernel's
 * zeroing). Requests below UTIL_BLK_MIN are plain malloc; at most UTIL_BLK_MAX blocks are
 * kept. {0} is empty. Not thread-safe: one owner thread. */
#define UTIL_BLK_MAX 64
#define UTIL_BLK_MIN ((size_t)1 << 20)
typedef struct util_blocks {
  void *p[UTIL_BLK_MAX];
  size_t cap[UTIL_BLK_MAX];
  uint8_t used[UTIL_BLK_MAX];
  int n;
} util_blocks;

/* n bytes (uninitialised), or NULL when out of memory. */
void *util_blk_get(util_blocks *c, size_t n);
/* n * size zeroed bytes, or NULL (also on overflow). */
void *util_blk_calloc(util_blocks *c, size_t n, size_t size);
/* Gives q back to the cache; a pointer the cache did not make is freed; NULL is ignored. */
void util_blk_put(util_blocks *c, void *q);
/* Frees every block of the cache (those still handed out too). */
void util_blk_done(util_blocks *c);

#endif
