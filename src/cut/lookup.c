/* The lookup that the brick build probes: leaf cell -> cut node, as a dense grid of blocks
 * where that costs little next to the cut itself, else a hash map of (level, node). */
#include <stdlib.h>
#include <string.h>
#include "cut/bricks_internal.h"
#include "util/alloc.h"

static void map_put(cut_map *m, uint64_t key, int64_t v) {
  uint64_t h = cut_map_hash(key) & m->mask;
  while (m->key[h]) h = (h + 1) & m->mask;
  m->key[h] = key;
  m->val[h] = v;
}

/* The dense grid when it costs little next to the cut itself; 0 when the hash map is used. */
static int grid_init(cut_grid *g, const hoct_cut *cut, const hoct_volume *dec) {
  int lmax = 0;
  for (int64_t q = 0; q < cut->count; q++)
    if (cut->nodes[q].level > lmax) lmax = cut->nodes[q].level;
  g->gb = cut->depth - lmax;
  int64_t blocks = 1;
  for (int a = 0; a < 3; a++) {
    g->gd[a] = ((dec->dims[a] - 1) + ((int64_t)1 << g->gb) - 1) >> g->gb;
    blocks *= g->gd[a];
  }
  if (cut->count > INT32_MAX || (blocks > ((int64_t)1 << 22) && blocks > 16 * cut->count))
    return 0;
  g->id = util_malloc((size_t)blocks * sizeof *g->id);
  if (!g->id) return 0;
  memset(g->id, 0xff, (size_t)blocks * sizeof *g->id);
  for (int64_t q = 0; q < cut->count; q++) {
    const int64_t *bx = cut->nodes[q].box;
    int64_t lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
      lo[a] = bx[a] >> g->gb;
      hi[a] = bx[a + 3] > bx[a] ? (bx[a + 3] - 1) >> g->gb : lo[a] - 1;
    }
    for (int64_t k = lo[2]; k <= hi[2]; k++)
      for (int64_t j = lo[1]; j <= hi[1]; j++)
        for (int64_t i = lo[0]; i <= hi[0]; i++)
          g->id[i + g->gd[0] * (j + g->gd[1] * k)] = (int32_t)q;
  }
  return 1;
}

hoct_status cut_lookup_init(cut_lookup *l, const cut_ctx *c, const hoct_cut *cut,
                            const hoct_volume *dec, hoct_error *err) {
  if (grid_init(&l->grid, cut, dec)) return HOCT_OK;
  int64_t n = cut->count;
  uint64_t cap = 16;
  while (cap < 2 * (uint64_t)n) cap <<= 1;
  l->map.key = util_calloc(cap, sizeof *l->map.key);
  l->map.val = util_malloc(cap * sizeof *l->map.val);
  if (!l->map.key || !l->map.val)
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory (%lld bricks)", (long long)n);
  l->map.mask = cap - 1;
  for (int64_t q = 0; q < n; q++) {
    const hoct_cut_node *nd = &cut->nodes[q];
    map_put(&l->map, cut_map_key(c, nd->level, nd->i, nd->j, nd->k), q);
  }
  return HOCT_OK;
}

void cut_lookup_free(cut_lookup *l) {
  free(l->grid.id);
  free(l->map.key);
  free(l->map.val);
}
