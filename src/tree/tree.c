/* The tree's geometry, per-level arrays, min/max, error lists and queries. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "tree/tree_internal.h"
#include "util/alloc.h"

size_t tree_err_size(hoct_type t) {
  if (t == HOCT_INT32 || t == HOCT_FLOAT32) return 4;
  return 2;
}

double tree_err_get(const hoct_tree *t, const void *arr, int64_t i) {
  switch (t->geom.type) {
  case HOCT_INT32: return ((const uint32_t *)arr)[i];
  case HOCT_FLOAT32: return ((const float *)arr)[i];
  default: return ((const uint16_t *)arr)[i];
  }
}

/* Errors are upper bounds: integers saturate at the type's range (no error can exceed it),
 * floats round up. */
void tree_err_set(const hoct_tree *t, void *arr, int64_t i, double v) {
  switch (t->geom.type) {
  case HOCT_INT32: ((uint32_t *)arr)[i] = v >= 4294967295.0 ? 4294967295u : (uint32_t)ceil(v); break;
  case HOCT_FLOAT32: {
    float f = (float)v;
    if ((double)f < v) f = nextafterf(f, INFINITY);
    ((float *)arr)[i] = f;
    break;
  }
  default: ((uint16_t *)arr)[i] = v >= 65535.0 ? 65535 : (uint16_t)ceil(v); break;
  }
}

void tree_init_geometry(hoct_tree *t, const hoct_volume *vol) {
  int64_t m = 1;
  for (int a = 0; a < 3; a++)
    if (vol->dims[a] - 1 > m) m = vol->dims[a] - 1;
  int L = 0;
  while (((int64_t)1 << L) < m) L++;
  tree_init_geometry_depth(t, vol, L);
}

void tree_init_geometry_depth(hoct_tree *t, const hoct_volume *vol, int L) {
  t->geom = *vol;
  t->geom.data = NULL;
  t->L = L;
  for (int k = 0; k <= L && k < TREE_MAX_DEPTH; k++) {
    tree_level *lv = &t->lv[k];
    lv->size = (int64_t)1 << (L - k);
    lv->count = 1;
    for (int a = 0; a < 3; a++) {
      lv->n[a] = (vol->dims[a] - 1 + lv->size - 1) / lv->size;
      lv->count *= lv->n[a];
    }
  }
}

hoct_status tree_alloc_levels(hoct_tree *t, hoct_error *err) {
  hoct_status st = tree_alloc_bits(t, err);
  return st ? st : tree_alloc_ranges(t, err);
}

hoct_status tree_alloc_ranges(hoct_tree *t, hoct_error *err) {
  size_t ts = hoct_type_size(t->geom.type), es = tree_err_size(t->geom.type);
  for (int k = 0; k < t->L; k++) {
    tree_level *lv = &t->lv[k];
    size_t n = (size_t)lv->count;
    if (lv->err) continue; /* allocated before */
    lv->min = util_malloc(n * ts);
    lv->max = util_malloc(n * ts);
    lv->err = util_calloc((size_t)(t->L - k), sizeof *lv->err);
    int ok = lv->min && lv->max && lv->err;
    for (int p = 0; ok && p < t->L - k; p++) ok = (lv->err[p] = util_calloc(n, es)) != NULL;
    if (!ok) { /* all of the level or none of it, so that a later call starts it again */
      for (int p = 0; lv->err && p < t->L - k; p++) free(lv->err[p]);
      free(lv->err);
      free(lv->min);
      free(lv->max);
      lv->err = NULL;
      lv->min = lv->max = NULL;
      return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory for the octree");
    }
  }
  return HOCT_OK;
}

hoct_status tree_alloc_bits(hoct_tree *t, hoct_error *err) {
  for (int k = 0; k < t->L; k++) {
    tree_level *lv = &t->lv[k];
    if (lv->active) continue;
    lv->terminal = util_calloc((size_t)lv->count / 8 + 1, 1);
    lv->active = util_calloc((size_t)lv->count / 8 + 1, 1);
    if (!lv->terminal || !lv->active)
      return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory for the octree's structure");
  }
  return HOCT_OK;
}

void tree_node_box(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k, tree_box *b) {
  int64_t s = (int64_t)1 << (t->L - level);
  const int64_t *d = t->geom.dims;
  b->x0 = i * s; b->x1 = b->x0 + s < d[0] - 1 ? b->x0 + s : d[0] - 1;
  b->y0 = j * s; b->y1 = b->y0 + s < d[1] - 1 ? b->y0 + s : d[1] - 1;
  b->z0 = k * s; b->z1 = b->z0 + s < d[2] - 1 ? b->z0 + s : d[2] - 1;
}

/* ---- min / max, bottom-up ------------------------------------------------------------ */

/* minmax_T of each type (tree/minmax_tmpl.h) */
#define NAME(f) TREE_CAT(f, T)
#define T uint8_t
#include "tree/minmax_tmpl.h"
#define T int8_t
#include "tree/minmax_tmpl.h"
#define T uint16_t
#include "tree/minmax_tmpl.h"
#define T int16_t
#include "tree/minmax_tmpl.h"
#define T int32_t
#include "tree/minmax_tmpl.h"
#define T float
#include "tree/minmax_tmpl.h"

/* Integer types (where the order of comparisons cannot matter, unlike -0 and +0 in float):
 * the size-2 nodes' 3 x 3 x 3 boxes separably, planes z0..z1 into one plane, its rows y0..y1
 * into one row, then x0..x1 per node, the first two steps in the compiler's generic vectors
 * (16 bytes of samples; tree/minmax_fast_tmpl.h). The levels above are as in minmax_T. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define MINMAX_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define MINMAX_CLONES
#endif
#define VMIN(a, b) (((a) & (vt)((a) < (b))) | ((b) & (vt)((a) >= (b))))
#define VMAX(a, b) (((a) & (vt)((a) > (b))) | ((b) & (vt)((a) <= (b))))
#define SMIN(a, b) ((a) < (b) ? (a) : (b))
#define SMAX(a, b) ((a) > (b) ? (a) : (b))
#define T uint8_t
#include "tree/minmax_fast_tmpl.h"
#define T int8_t
#include "tree/minmax_fast_tmpl.h"
#define T uint16_t
#include "tree/minmax_fast_tmpl.h"
#define T int16_t
#include "tree/minmax_fast_tmpl.h"
#define T int32_t
#include "tree/minmax_fast_tmpl.h"

void tree_minmax(hoct_tree *t, const hoct_volume *vol) {
  if (t->L == 0) return;
  switch (t->geom.type) {
  case HOCT_UINT8: minmax_uint8_t(t, vol, minmax_fast_uint8_t(t, vol)); break;
  case HOCT_INT8: minmax_int8_t(t, vol, minmax_fast_int8_t(t, vol)); break;
  case HOCT_UINT16: minmax_uint16_t(t, vol, minmax_fast_uint16_t(t, vol)); break;
  case HOCT_INT16: minmax_int16_t(t, vol, minmax_fast_int16_t(t, vol)); break;
  case HOCT_INT32: minmax_int32_t(t, vol, minmax_fast_int32_t(t, vol)); break;
  case HOCT_FLOAT32: minmax_float(t, vol, 0); break;
  }
}

double tree_typed_get(hoct_type type, const void *arr, int64_t i) {
  switch (type) {
  case HOCT_UINT8: return ((const uint8_t *)arr)[i];
  case HOCT_INT8: return ((const int8_t *)arr)[i];
  case HOCT_UINT16: return ((const uint16_t *)arr)[i];
  case HOCT_INT16: return ((const int16_t *)arr)[i];
  case HOCT_INT32: return ((const int32_t *)arr)[i];
  case HOCT_FLOAT32: return ((const float *)arr)[i];
  }
  return 0;
}

void tree_typed_set(hoct_type type, void *arr, int64_t i, double v) {
  switch (type) {
  case HOCT_UINT8: ((uint8_t *)arr)[i] = (uint8_t)v; break;
  case HOCT_INT8: ((int8_t *)arr)[i] = (int8_t)v; break;
  case HOCT_UINT16: ((uint16_t *)arr)[i] = (uint16_t)v; break;
  case HOCT_INT16: ((int16_t *)arr)[i] = (int16_t)v; break;
  case HOCT_INT32: ((int32_t *)arr)[i] = (int32_t)v; break;
  case HOCT_FLOAT32: ((float *)arr)[i] = (float)v; break;
  }
}

/* ---- error lists ----------------------------------------------------------------------- */

/* parent err[q] = max over the children's err[q - 1], in the error type itself: the maximum
 * of values already stored is stored exactly (what tree_err_set would do to it) */
#define T uint16_t
#include "tree/err_max_tmpl.h"
#define T uint32_t
#include "tree/err_max_tmpl.h"
#define T float
#include "tree/err_max_tmpl.h"
#undef NAME

hoct_status tree_finish_errors(hoct_tree *t, hoct_error *err) {
  (void)err;
  /* below the cut, e0 is the decoded volume's nodal error plus u: an upper bound on the error
   * against the original that the loaded file can recompute */
  for (int l = 0; l < t->L; l++) {
    tree_level *lv = &t->lv[l];
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          int64_t idx = tree_node_index(lv, i, j, k);
          if (tree_bit(lv->active, idx)) continue;
          double e = 0;
          if (tree_typed_get(t->geom.type, lv->min, idx) != tree_typed_get(t->geom.type, lv->max, idx)) {
            tree_box b;
            tree_node_box(t, l, i, j, k, &b);
            e = tree_node_e0(t->decoded, &b);
          }
          tree_err_set(t, lv->err[0], idx, e + t->u);
        }
  }
  /* e_p(n) = max over children of e_(p-1)(c), bottom-up; leaf cells have e_0 = 0 */
  for (int l = t->L - 2; l >= 0; l--) {
    tree_level *p = &t->lv[l], *c = &t->lv[l + 1];
    for (int q = 1; q < t->L - l; q++) {
      switch (t->geom.type) {
      case HOCT_INT32: err_max_uint32_t(p, c, q); break;
      case HOCT_FLOAT32: err_max_float(p, c, q); break;
      default: err_max_uint16_t(p, c, q); break;
      }
    }
  }
  return HOCT_OK;
}

/* ---- queries --------------------------------------------------------------------------- */

void hoct_tree_level_dims(const hoct_tree *t, int level, int64_t n[3]) {
  if (level < 0 || level > t->L) { n[0] = n[1] = n[2] = 0; return; }
  memcpy(n, t->lv[level].n, 3 * sizeof *n);
}

static int node_ok(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k) {
  if (level < 0 || level > t->L) return 0;
  const tree_level *lv = &t->lv[level];
  return i >= 0 && j >= 0 && k >= 0 && i < lv->n[0] && j < lv->n[1] && k < lv->n[2];
}

double hoct_tree_node_min(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k) {
  if (!node_ok(t, level, i, j, k) || !t->decoded) return 0;
  if (level == t->L) {
    tree_box b;
    tree_node_box(t, level, i, j, k, &b);
    double m = INFINITY;
    for (int q = 0; q < 8; q++) {
      double v = hoct_volume_get(t->decoded, q & 1 ? b.x1 : b.x0, q & 2 ? b.y1 : b.y0, q & 4 ? b.z1 : b.z0);
      if (v < m) m = v;
    }
    return m;
  }
  const tree_level *lv = &t->lv[level];
  return tree_typed_get(t->geom.type, lv->min, tree_node_index(lv, i, j, k));
}

double hoct_tree_node_max(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k) {
  if (!node_ok(t, level, i, j, k) || !t->decoded) return 0;
  if (level == t->L) {
    tree_box b;
    tree_node_box(t, level, i, j, k, &b);
    double m = -INFINITY;
    for (int q = 0; q < 8; q++) {
      double v = hoct_volume_get(t->decoded, q & 1 ? b.x1 : b.x0, q & 2 ? b.y1 : b.y0, q & 4 ? b.z1 : b.z0);
      if (v > m) m = v;
    }
    return m;
  }
  const tree_level *lv = &t->lv[level];
  return tree_typed_get(t->geom.type, lv->max, tree_node_index(lv, i, j, k));
}

void hoct_tree_node_range(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k,
                          double *min, double *max) {
  if (!node_ok(t, level, i, j, k) || level == t->L || !t->decoded) {
    *min = hoct_tree_node_min(t, level, i, j, k), *max = hoct_tree_node_max(t, level, i, j, k);
    return;
  }
  const tree_level *lv = &t->lv[level];
  const int64_t at = tree_node_index(lv, i, j, k);
  *min = tree_typed_get(t->geom.type, lv->min, at);
  *max = tree_typed_get(t->geom.type, lv->max, at);
}

double hoct_tree_node_error(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k,
                            int p) {
  if (!node_ok(t, level, i, j, k) || p < 0 || p > t->L - level || !t->decoded) return -1;
  if (p == t->L - level) return 0;
  const tree_level *lv = &t->lv[level];
  return tree_err_get(t, lv->err[p], tree_node_index(lv, i, j, k));
}

int hoct_tree_node_terminal(const hoct_tree *t, int level, int64_t i, int64_t j, int64_t k) {
  if (!node_ok(t, level, i, j, k)) return 0;
  if (level == t->L) {
    if (t->L == 0) return 1;
    const tree_level *p = &t->lv[t->L - 1];
    int64_t pi = tree_node_index(p, i >> 1, j >> 1, k >> 1);
    return tree_bit(p->active, pi) && !tree_bit(p->terminal, pi);
  }
  const tree_level *lv = &t->lv[level];
  return tree_bit(lv->terminal, tree_node_index(lv, i, j, k));
}

void hoct_tree_shape(const hoct_tree *t, int64_t dims[3], int *depth, double *u) {
  if (dims) memcpy(dims, t->geom.dims, 3 * sizeof *dims);
  if (depth) *depth = t->L;
  if (u) *u = t->u;
}

void hoct_tree_get_info(const hoct_tree *t, hoct_tree_info *in) {
  memset(in, 0, sizeof *in);
  memcpy(in->dims, t->geom.dims, sizeof in->dims);
  in->type = t->geom.type;
  memcpy(in->spacing, t->geom.spacing, sizeof in->spacing);
  memcpy(in->origin, t->geom.origin, sizeof in->origin);
  memcpy(in->direction, t->geom.direction, sizeof in->direction);
  in->space = t->geom.space;
  in->depth = t->L;
  in->u = t->u;
  in->u_nodal = t->u_nodal;
  in->u_quant = t->u_quant;
  in->value_min = t->vmin;
  in->value_max = t->vmax;
  size_t ts = hoct_type_size(t->geom.type), es = tree_err_size(t->geom.type);
  for (int l = 0; l <= t->L && l < 64; l++) {
    const tree_level *lv = &t->lv[l];
    in->nodes[l] = lv->count;
    int64_t nt = 0;
    if (l < t->L) {
      for (int64_t i = 0; i < lv->count; i++) nt += tree_bit(lv->terminal, i);
      in->metadata_bytes += lv->count * (int64_t)(2 * ts + (size_t)(t->L - l) * es) +
                            2 * (lv->count / 8 + 1);
    } else if (l == 0)
      nt = 1;
    else {
      /* the leaf cells of the active nodes above that are not terminal: their children */
      const tree_level *p = &t->lv[l - 1];
      for (int64_t k = 0; k < p->n[2]; k++)
        for (int64_t j = 0; j < p->n[1]; j++)
          for (int64_t i = 0; i < p->n[0]; i++) {
            int64_t pi = tree_node_index(p, i, j, k);
            if (!tree_bit(p->active, pi) || tree_bit(p->terminal, pi)) continue;
            nt += (2 * i + 1 < lv->n[0] ? 2 : 1) * (2 * j + 1 < lv->n[1] ? 2 : 1) *
                  (2 * k + 1 < lv->n[2] ? 2 : 1);
          }
    }
    in->terminal[l] = nt;
  }
  in->stored_samples = t->stored_samples;
  in->samples_from_nonleaf = t->from_nonleaf;
  in->compressed_bytes = t->file_bytes;
  memcpy(in->section_bytes, t->section_bytes, sizeof in->section_bytes);
}
