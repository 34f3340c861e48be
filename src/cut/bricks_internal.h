/* What the files of the brick build share (bricks.c builds the bricks, lookup.c the leaf cell
 * -> cut node lookup that bricks.c probes); private to src/cut/. */
#ifndef HOCT_CUT_BRICKS_INTERNAL_H
#define HOCT_CUT_BRICKS_INTERNAL_H

#include "cut/cut_internal.h"

/* (level, node) -> cut index, open addressing. */
typedef struct cut_map {
  uint64_t *key; /* level << 58 | linear index, + 1; 0 = empty */
  int64_t *val;
  uint64_t mask;
} cut_map;

static inline uint64_t cut_map_hash(uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdULL;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ULL;
  return x ^ (x >> 33);
}

static inline uint64_t cut_map_key(const cut_ctx *c, int l, int64_t i, int64_t j, int64_t k) {
  return ((uint64_t)l << 58 | (uint64_t)(i + c->ln[l][0] * (j + c->ln[l][1] * k))) + 1;
}

/* The cut index of a key, -1 when the key is not in the map. */
static inline int64_t cut_map_get(const cut_map *m, uint64_t key) {
  for (uint64_t h = cut_map_hash(key) & m->mask;; h = (h + 1) & m->mask) {
    if (m->key[h] == key) return m->val[h];
    if (!m->key[h]) return -1;
  }
}

/* Leaf cell -> cut index. A dense grid of blocks as wide as the finest cut node where it is
 * small enough (one load per probe; the probes of the shell were most of the cost of small
 * bricks), else the hash map above (bricks.c adds a small cache). */
typedef struct cut_grid {
  int32_t *id; /* -1: no node (not reached for a cut that covers the volume) */
  int gb;      /* log2 of the block side, in cells */
  int64_t gd[3];
} cut_grid;

/* One of the two: grid.id != NULL for the grid, else the map. */
typedef struct cut_lookup {
  cut_grid grid;
  cut_map map;
} cut_lookup;

/* Builds the lookup of a cut over the decoded volume dec; on failure (out of memory) what
 * was allocated stays in l for cut_lookup_free. l starts zeroed. */
hoct_status cut_lookup_init(cut_lookup *l, const cut_ctx *c, const hoct_cut *cut,
                            const hoct_volume *dec, hoct_error *err);
void cut_lookup_free(cut_lookup *l);

#endif
