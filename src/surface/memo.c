/* memo.c: the surface merge memo, the library's one process-wide object (CODING.md, "State").
 *
 * It is a cache of answers that are pure functions of their keys: the merge of a sibling group
 * depends only on the group (its children's nodes moved to the parent's corner, and their
 * size), never on the scan, the isovalue or the thread count, so a remembered answer is the
 * answer the merge would find again. It changes speed and never output. Two tables: groups of
 * 8 leaf cells keyed by their DiscMC cases, and groups above the leaves keyed by the whole
 * moved group. Both are made on first use, shared by every thread and every surface of the
 * process, and dropped by hoct_hsurface_forget_merges. */
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "surface/hsurface.h"
#include "util/util.h"

/* ---- a process-wide table ------------------------------------------------------------- */

/* What both tables start with: their array of entries, written before they are published. */
typedef struct table_head {
  void *e;
} table_head;

static void table_free(table_head *t) {
  if (t) free(t->e);
  free(t);
}

/* a zeroed table of `size` bytes with `ebytes` bytes of entries; NULL when out of memory */
static table_head *table_make(size_t size, size_t ebytes) {
  table_head *t = util_big_calloc(1, size);
  if (t && !(t->e = util_big_alloc(ebytes))) {
    free(t);
    t = NULL;
  }
  return t;
}

/* the table of *process, made on first use (NULL when out of memory: no memo) */
static table_head *table_shared(_Atomic(table_head *) *process, size_t size, size_t ebytes) {
  table_head *t = atomic_load_explicit(process, memory_order_acquire), *none = NULL;
  if (t) return t;
  table_head *fresh = table_make(size, ebytes);
  if (!fresh) return NULL;
  if (atomic_compare_exchange_strong_explicit(process, &none, fresh, memory_order_acq_rel,
                                              memory_order_acquire))
    return fresh;
  table_free(fresh); /* another thread made it first */
  return none;
}

static void table_forget(_Atomic(table_head *) *process) {
  table_free(atomic_exchange_explicit(process, NULL, memory_order_acq_rel));
}

static void node_move(hoct_surface_node *n, const int64_t t[3], int sign) {
  const int64_t v[3] = {sign * t[0], sign * t[1], sign * t[2]};
  for (int i = 0; i < surf_nplanes(n->config); i++)
    n->planes[i] = surf_translate(n->planes[i], v);
}

/* ---- groups of leaf cells --------------------------------------------------------------- */

/* The merge of 8 sibling leaf cells is a function of their 8 DiscMC cases alone (every test
 * is exact and moves with the parent's corner), and scans repeat a few thousand such groups
 * hundreds of thousands of times: the answers are remembered, the parent's node kept relative
 * to its corner. Since the answers hold for any scan and isovalue, one table serves the whole
 * process (a user exploring isovalues pays for a group once), and the threads share it.
 * Open addressing on the 8 case bytes (0 = no child, so key 0 is never a group): a slot's key
 * is claimed once (compare-and-swap), its answer written to the next free entry and published
 * by the entry's number; a reader that finds a claimed slot not yet published decides for
 * itself. The answers are a dense array written as they come, so a cold start clears only
 * the keys (about 1.5 MiB); when the entries run out, further groups are decided as before. */
#define GMEMO_BITS 17
#define GMEMO_SIZE (1u << GMEMO_BITS)
#define GMEMO_ENTRIES (GMEMO_SIZE / 2)
typedef struct gentry {
  int8_t merged;
  hoct_surface_node node;
} gentry;
struct surf_gmemo {
  table_head h; /* GMEMO_ENTRIES gentry */
  _Atomic uint64_t key[GMEMO_SIZE];
  _Atomic uint32_t entry[GMEMO_SIZE]; /* 0: not published, else the entry's index + 1 */
  atomic_size_t n;
};
static _Atomic(table_head *) gmemo_process;

surf_gmemo *surf_gmemo_shared(void) {
  return (surf_gmemo *)table_shared(&gmemo_process, sizeof(surf_gmemo),
                                    GMEMO_ENTRIES * sizeof(gentry));
}

static gentry *gentries(const surf_gmemo *g) { return g->h.e; }

/* the slot holding key, or the empty slot where it would go */
static size_t gmemo_slot(surf_gmemo *g, uint64_t key) {
  uint64_t h = key * 0x9E3779B97F4A7C15ull;
  size_t i = (size_t)(h >> (64 - GMEMO_BITS));
  for (;;) {
    uint64_t k = atomic_load_explicit(&g->key[i], memory_order_relaxed);
    if (!k || k == key) return i;
    i = (i + 1) & (GMEMO_SIZE - 1);
  }
}

/* the doubled-coordinate corner of a parent of leaf cells (2 cells a side) */
static void leaf_parent_lo(const int64_t pc[3], int64_t lo[3]) {
  for (int a = 0; a < 3; a++) lo[a] = 4 * pc[a];
}

int surf_gmemo_peek(surf_gmemo *g, uint64_t key, const int64_t pc[3], hoct_surface_node *node) {
  if (!g || !key) return -1;
  size_t slot = gmemo_slot(g, key);
  if (atomic_load_explicit(&g->key[slot], memory_order_relaxed) != key) return -1;
  uint32_t e = atomic_load_explicit(&g->entry[slot], memory_order_acquire);
  if (!e) return -1;
  if (!gentries(g)[e - 1].merged) return 0;
  int64_t lo[3];
  leaf_parent_lo(pc, lo);
  *node = gentries(g)[e - 1].node;
  node_move(node, lo, 1);
  return 1;
}

void surf_gmemo_put(surf_gmemo *g, uint64_t key, const int64_t pc[3], int merged,
                    const hoct_surface_node *node) {
  if (atomic_load_explicit(&g->n, memory_order_relaxed) >= GMEMO_ENTRIES) return;
  size_t slot;
  for (;;) { /* claim an empty slot, unless another worker has the key already */
    slot = gmemo_slot(g, key);
    uint64_t empty = 0;
    if (atomic_load_explicit(&g->key[slot], memory_order_relaxed) == key) return;
    if (atomic_compare_exchange_strong_explicit(&g->key[slot], &empty, key,
                                                memory_order_relaxed, memory_order_relaxed))
      break;
  }
  size_t e = atomic_fetch_add_explicit(&g->n, 1, memory_order_relaxed);
  if (e >= GMEMO_ENTRIES) return; /* full: the key stays unpublished */
  gentries(g)[e].merged = (int8_t)merged;
  memset(&gentries(g)[e].node, 0, sizeof gentries(g)[e].node);
  if (merged) {
    int64_t lo[3];
    leaf_parent_lo(pc, lo);
    gentries(g)[e].node = *node;
    node_move(&gentries(g)[e].node, lo, -1);
  }
  atomic_store_explicit(&g->entry[slot], (uint32_t)e + 1, memory_order_release);
}

/* ---- groups above the leaves ------------------------------------------------------------ */

/* Above the leaves, a group's merge is a function of its 8 children's nodes moved to the
 * parent's corner and of their size, as long as the parent is a whole cube inside the volume
 * (at the far faces boxes are clipped). Those groups repeat too (cthead at 1500: 35,536
 * merged nodes above the leaves, 4,289 distinct), so they are remembered the same way, in a
 * second process-wide table keyed by the whole moved group: slots hold the key's hash
 * (claimed by compare-and-swap) and, once published, its entry, whose full key is compared.
 * An answer found by two workers at once is stored twice, harmlessly. */
#define UMEMO_BITS 14
#define UMEMO_SIZE (1u << UMEMO_BITS)
#define UMEMO_ENTRIES (UMEMO_SIZE / 2)
typedef struct uentry {
  surf_ukey key;
  int8_t merged;
  hoct_surface_node node; /* relative to the parent's corner */
} uentry;
struct surf_umemo {
  table_head h; /* UMEMO_ENTRIES uentry */
  _Atomic uint64_t hash[UMEMO_SIZE];
  _Atomic uint32_t entry[UMEMO_SIZE];
  atomic_size_t n;
};
static _Atomic(table_head *) umemo_process;

surf_umemo *surf_umemo_shared(void) {
  return (surf_umemo *)table_shared(&umemo_process, sizeof(surf_umemo),
                                    UMEMO_ENTRIES * sizeof(uentry));
}

static uentry *uentries(const surf_umemo *u) { return u->h.e; }

void hoct_hsurface_forget_merges(void) {
  table_forget(&gmemo_process);
  table_forget(&umemo_process);
}

/* the key of the group, with its hash; 0 when the table does not take the group */
int surf_ukey_make(const hoct_hsurface *s, int l, const int64_t pc[3],
                   const surf_rec *const rec[8], int64_t plo[3], surf_ukey *k, uint64_t *hash) {
  int64_t phi[3];
  if (l >= s->L || !surf_box(s, l - 1, pc, plo, phi)) return 0; /* a clipped parent */
  memset(k, 0, sizeof *k); /* padding too: the key is hashed and compared as bytes */
  k->depth = (uint8_t)(s->L - l);
  for (int q = 0; q < 8; q++) {
    if (!rec[q]) continue;
    hoct_surface_node n = rec[q]->node;
    node_move(&n, plo, -1);
    k->config[q] = n.config;
    k->unions[q] = n.unions;
    for (int i = 0; i < surf_nplanes(n.config); i++)
      k->plane[q][i].d = n.planes[i].d, k->plane[q][i].dir = n.planes[i].dir,
      k->plane[q][i].sign = n.planes[i].sign;
  }
  *hash = surf_key_hash(k, sizeof *k) | 1; /* never 0 */
  return 1;
}

/* 1 merged (node set, moved to the parent at plo), 0 not, -1 not known */
int surf_umemo_peek(surf_umemo *u, const surf_ukey *k, uint64_t hash, const int64_t plo[3],
                    hoct_surface_node *node) {
  for (size_t i = (size_t)(hash >> (64 - UMEMO_BITS)), tries = 0; tries < UMEMO_SIZE;
       i = (i + 1) & (UMEMO_SIZE - 1), tries++) {
    uint64_t h = atomic_load_explicit(&u->hash[i], memory_order_relaxed);
    if (!h) return -1;
    if (h != hash) continue;
    uint32_t e = atomic_load_explicit(&u->entry[i], memory_order_acquire);
    if (!e || memcmp(&uentries(u)[e - 1].key, k, sizeof *k)) continue; /* being written, or a collision */
    if (!uentries(u)[e - 1].merged) return 0;
    *node = uentries(u)[e - 1].node;
    node_move(node, plo, 1);
    return 1;
  }
  return -1;
}

void surf_umemo_put(surf_umemo *u, const surf_ukey *k, uint64_t hash, const int64_t plo[3],
                    int merged, const hoct_surface_node *node) {
  if (atomic_load_explicit(&u->n, memory_order_relaxed) >= UMEMO_ENTRIES) return;
  size_t i = (size_t)(hash >> (64 - UMEMO_BITS));
  for (;; i = (i + 1) & (UMEMO_SIZE - 1)) {
    uint64_t empty = 0;
    if (atomic_compare_exchange_strong_explicit(&u->hash[i], &empty, hash, memory_order_relaxed,
                                                memory_order_relaxed))
      break;
  }
  size_t e = atomic_fetch_add_explicit(&u->n, 1, memory_order_relaxed);
  if (e >= UMEMO_ENTRIES) return;
  uentry *x = &uentries(u)[e];
  memcpy(&x->key, k, sizeof *k); /* padding included: keys are compared as bytes */
  x->merged = (int8_t)merged;
  memset(&x->node, 0, sizeof x->node);
  if (merged) {
    x->node = *node;
    node_move(&x->node, plo, -1);
  }
  atomic_store_explicit(&u->entry[i], (uint32_t)e + 1, memory_order_release);
}
