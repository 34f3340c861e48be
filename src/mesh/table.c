/* The mesh stage's hash table (ids for exact keys) and exact predicates. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "mesh/mesh_internal.h"


/* One multiply per word and one final mix: ids depend only on insertion order, never on the
 * hash, so a cheaper hash changes nothing but the time (the per-word mix was a fifth of the
 * mesh stage). */
static inline __attribute__((always_inline)) uint64_t hash_key(const int64_t *k, int L) {
  static const uint64_t C[8] = {0x9e3779b97f4a7c15ULL, 0xc2b2ae3d27d4eb4fULL, 0x165667b19e3779f9ULL,
                                0xd6e8feb86659fd93ULL, 0xff51afd7ed558ccdULL, 0xc4ceb9fe1a85ec53ULL,
                                0x85ebca77c2b2ae63ULL, 0x27d4eb2f165667c5ULL};
  uint64_t h = (uint64_t)L;
  for (int i = 0; i < L; i++) h += (uint64_t)k[i] * C[i & 7] + (h << 7 | h >> 57);
  return mesh_mix(h);
}

static inline int key_eq(const int64_t *a, const int64_t *b, int L) {
  for (int i = 0; i < L; i++)
    if (a[i] != b[i]) return 0;
  return 1;
}

/* a slot holds (fingerprint << 32) | (id + 1); 0 is empty */
#define SLOT_ID(s) ((size_t)((s) & 0xffffffffu) - 1)
#define SLOT_FP(s) ((uint32_t)((s) >> 32))

int mesh_table_init(mesh_table *t, int L, size_t expect) {
  memset(t, 0, sizeof *t);
  t->L = L;
  size_t n = 16;
  while (n < 2 * expect + 16) n *= 2;
  t->nslots = n;
  t->slots = util_big_calloc(n, sizeof *t->slots);
  t->kcap = expect + 16;
  t->keys = util_big_alloc(t->kcap * (size_t)L * sizeof *t->keys);
  if (!t->slots || !t->keys) {
    mesh_table_free(t);
    return 0;
  }
  return 1;
}

void mesh_table_free(mesh_table *t) {
  free(t->slots);
  free(t->keys);
  memset(t, 0, sizeof *t);
}

static int grow(mesh_table *t) {
  size_t n = t->nslots * 2;
  uint64_t *s = util_big_calloc(n, sizeof *s);
  if (!s) return 0;
  for (size_t j = 0; j < t->nslots; j++) {
    uint64_t v = t->slots[j];
    if (!v) continue;
    uint64_t h = hash_key(t->keys + SLOT_ID(v) * (size_t)t->L, t->L);
    size_t i = h & (n - 1);
    while (s[i]) i = (i + 1) & (n - 1);
    s[i] = v;
  }
  free(t->slots);
  t->slots = s;
  t->nslots = n;
  return 1;
}

int64_t mesh_table_find(const mesh_table *t, const int64_t *key) {
  uint64_t h = hash_key(key, t->L);
  uint32_t fp = (uint32_t)(h >> 32);
  size_t i = h & (t->nslots - 1);
  while (t->slots[i]) {
    uint64_t v = t->slots[i];
    if (SLOT_FP(v) == fp && key_eq(t->keys + SLOT_ID(v) * (size_t)t->L, key, t->L))
      return (int64_t)SLOT_ID(v);
    i = (i + 1) & (t->nslots - 1);
  }
  return -1;
}

uint64_t mesh_table_hash(const mesh_table *t, const int64_t *key) {
  switch (t->L) { /* constant lengths: the loop unrolls */
    case 2: return hash_key(key, 2);
    case 4: return hash_key(key, 4);
    case 7: return hash_key(key, 7);
    default: return hash_key(key, t->L);
  }
}

int64_t mesh_table_insert(mesh_table *t, const int64_t *key, int *added) {
  return mesh_table_insert_h(t, key, hash_key(key, t->L), added);
}

/* The body, for a key length known at compile time (the three the mesh uses) or not. */
static inline __attribute__((always_inline)) int64_t insert_l(mesh_table *t, const int64_t *key,
                                                              uint64_t h, int *added, int L) {
  *added = 0;
  uint32_t fp = (uint32_t)(h >> 32);
  size_t i = h & (t->nslots - 1);
  while (t->slots[i]) {
    uint64_t v = t->slots[i];
    if (SLOT_FP(v) == fp && key_eq(t->keys + SLOT_ID(v) * (size_t)L, key, L))
      return (int64_t)SLOT_ID(v);
    i = (i + 1) & (t->nslots - 1);
  }
  if (t->count >= UINT32_MAX - 1) return -1;
  if (t->count == t->kcap) {
    size_t nc = t->kcap * 2;
    int64_t *k = util_big_realloc(t->keys, t->kcap * (size_t)L * sizeof *k, nc * (size_t)L * sizeof *k);
    if (!k) return -1;
    t->keys = k;
    t->kcap = nc;
  }
  int64_t *dst = t->keys + t->count * (size_t)L;
  for (int q = 0; q < L; q++) dst[q] = key[q];
  t->slots[i] = (uint64_t)fp << 32 | (uint64_t)(t->count + 1);
  t->count++;
  *added = 1;
  if (2 * t->count > t->nslots && !grow(t)) return -1;
  return (int64_t)(t->count - 1);
}

int64_t mesh_table_insert_h(mesh_table *t, const int64_t *key, uint64_t h, int *added) {
  switch (t->L) { /* constant lengths: the compare and copy unroll */
    case 2: return insert_l(t, key, h, added, 2);
    case 4: return insert_l(t, key, h, added, 4);
    case 7: return insert_l(t, key, h, added, 7);
    default: return insert_l(t, key, h, added, t->L);
  }
}

void mesh_cross(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c, mesh_i128 n[3]) {
  mesh_i128 e[3], f[3];
  for (int k = 0; k < 3; k++) {
    e[k] = (mesh_i128)b->x[k] * a->w - (mesh_i128)a->x[k] * b->w;
    f[k] = (mesh_i128)c->x[k] * a->w - (mesh_i128)a->x[k] * c->w;
  }
  n[0] = e[1] * f[2] - e[2] * f[1];
  n[1] = e[2] * f[0] - e[0] * f[2];
  n[2] = e[0] * f[1] - e[1] * f[0];
}

int mesh_collinear(const hoct_xpoint *a, const hoct_xpoint *b, const hoct_xpoint *c) {
  mesh_i128 n[3];
  mesh_cross(a, b, c, n);
  return n[0] == 0 && n[1] == 0 && n[2] == 0;
}
