/* Building the volume encoding: nodal errors, the terminal cut, the compressed corners. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "tree/tree_internal.h"
#include "util/alloc.h"

void hoct_build_opts_init(hoct_build_opts *o) {
  memset(o, 0, sizeof *o);
  o->q = -1;
}

static int progress(const hoct_build_opts *o, const char *step, double done) {
  return o && o->progress ? o->progress(o->progress_ctx, step, done) : 0;
}

static hoct_status check_finite(const hoct_volume *v, hoct_error *err) {
  if (v->type != HOCT_FLOAT32) return HOCT_OK;
  const float *p = (const float *)v->data;
  int64_t n = hoct_volume_count(v), bad = 0, first = -1;
  for (int64_t i = 0; i < n; i++)
    if (!isfinite(p[i])) {
      if (first < 0) first = i;
      bad++;
    }
  if (!bad) return HOCT_OK;
  int64_t nx = v->dims[0], ny = v->dims[1];
  return hoct_fail(err, HOCT_ERR_DATA,
                   "volume holds %lld NaN or Inf samples, the first at (%lld, %lld, %lld)",
                   (long long)bad, (long long)(first % nx), (long long)(first / nx % ny),
                   (long long)(first / nx / ny));
}

/* The split of u between the octree (u_nodal) and corner quantization (u_quant). Integer
 * errors are integers, so only floor(u) matters there. */
void tree_split_u(hoct_tree *t, const hoct_build_opts *o) {
  t->u = o->u;
  if (t->geom.type == HOCT_FLOAT32) {
    t->u_quant = 0; /* corners are stored bit-exact; see codec.c */
    t->u_nodal = o->u;
    return;
  }
  double u = floor(o->u);
  /* measured on the shared CT scans: every share moved from quantization to the octree makes
   * the file larger (noise costs more bits to skip than to quantize), so by default all of u
   * goes to quantization and the octree prunes only exactly trilinear regions */
  double q = o->q >= 0 ? floor(o->q) : u;
  if (q > u) q = u;
  t->u_quant = q;
  t->u_nodal = u - q;
}

/* Whether a node's min equals its max. Integers: equal bytes; float32 by value, where -0
 * equals +0 (as typed_get would compare them). */
static inline int node_constant(hoct_type type, const tree_level *lv, int64_t i) {
  switch (type) {
  case HOCT_UINT8: case HOCT_INT8: return ((const uint8_t *)lv->min)[i] == ((const uint8_t *)lv->max)[i];
  case HOCT_UINT16: case HOCT_INT16: return ((const uint16_t *)lv->min)[i] == ((const uint16_t *)lv->max)[i];
  case HOCT_INT32: return ((const uint32_t *)lv->min)[i] == ((const uint32_t *)lv->max)[i];
  case HOCT_FLOAT32: return ((const float *)lv->min)[i] == ((const float *)lv->max)[i];
  }
  return 0;
}

/* Top-down: a node is active when its parent is active and not terminal; an active node is
 * terminal when its nodal error is within u_nodal. Only active nodes need exact e0. */
hoct_status tree_select_cut(hoct_tree *t, const hoct_volume *vol, const hoct_build_opts *o,
                            hoct_error *err) {
  const int64_t *dims = vol->dims;
  const int err16 = tree_err_size(vol->type) == 2 && vol->type != HOCT_FLOAT32;
  /* size-2 nodes, a row at a time (tree_e0_s2_row): e0 of the row's full nodes */
  uint32_t *row_e0 = NULL;
  int rows = t->L > 0 && tree_type_bits(vol->type) <= 16 && tree_type_bits(vol->type) > 0;
  if (rows && !(row_e0 = util_malloc((size_t)t->lv[t->L - 1].n[0] * sizeof *row_e0)))
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  for (int l = 0; l < t->L; l++) {
    tree_level *lv = &t->lv[l];
    const tree_level *p = l > 0 ? &t->lv[l - 1] : NULL;
    const int64_t s = lv->size;
    if (progress(o, "nodal errors", (double)l / t->L)) {
      free(row_e0);
      return hoct_fail(err, HOCT_ERR_ARG, "cancelled");
    }
    int64_t idx = 0;
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++) {
        /* the nodes of this row that need e0 and are full: [ia, ib) gets the row kernel */
        int64_t ia = 0, ib = 0;
        if (rows && s == 2 && 2 * j + 2 <= dims[1] - 1 && 2 * k + 2 <= dims[2] - 1) {
          int64_t nfull = (dims[0] - 1) / 2;
          int64_t need = 0;
          ia = -1;
          for (int64_t i = 0; i < nfull; i++) {
            int64_t ix = idx + i;
            /* level 0 has no parent: its nodes are always active. That level has size-2
             * nodes only when the volume is at most 3 samples along every axis (L = 1). */
            if (p) {
              int64_t pi = tree_node_index(p, i >> 1, j >> 1, k >> 1);
              if (!tree_bit(p->active, pi) || tree_bit(p->terminal, pi)) continue;
            }
            if (node_constant(vol->type, lv, ix)) continue;
            if (ia < 0) ia = i;
            ib = i + 1;
            need++;
          }
          if (ia < 0) ia = 0;
          /* worth it where the row's needed nodes are dense */
          if (3 * need < ib - ia) ib = ia;
          if (ib > ia) tree_e0_s2_row(vol, ia, ib - ia, j, k, row_e0);
        }
        for (int64_t i = 0; i < lv->n[0]; i++, idx++) {
          if (p) {
            int64_t pi = tree_node_index(p, i >> 1, j >> 1, k >> 1);
            if (!tree_bit(p->active, pi) || tree_bit(p->terminal, pi)) continue;
          }
          tree_bit_set(lv->active, idx);
          double e = 0;
          if (!node_constant(vol->type, lv, idx)) {
            if (i >= ia && i < ib) e = row_e0[i - ia];
            else {
              tree_box b; /* tree_node_box, inline */
              b.x0 = i * s; b.x1 = b.x0 + s < dims[0] - 1 ? b.x0 + s : dims[0] - 1;
              b.y0 = j * s; b.y1 = b.y0 + s < dims[1] - 1 ? b.y0 + s : dims[1] - 1;
              b.z0 = k * s; b.z1 = b.z0 + s < dims[2] - 1 ? b.z0 + s : dims[2] - 1;
              e = tree_node_e0(vol, &b);
            }
          }
          int terminal = e <= t->u_nodal;
          if (terminal) tree_bit_set(lv->terminal, idx);
          /* Above the cut an integer e0 is kept to a grid of step q + 1: the decoded samples
           * are only known within q anyway, and the coarser value costs far fewer bits in
           * the file. Rounded up, it stays an upper bound. */
          double g = t->u_quant + 1;
          if (!terminal && vol->type != HOCT_FLOAT32) e = g * ceil(e / g);
          /* what is stored is the error of the node's decoded corners: e0 + u_quant
           * (8- and 16-bit types: integers, saturated, as tree_err_set stores them) */
          if (err16) {
            double v = e + t->u_quant;
            ((uint16_t *)lv->err[0])[idx] = v >= 65535.0 ? 65535 : (uint16_t)v;
          } else
            tree_err_set(t, lv->err[0], idx, e + t->u_quant);
        }
      }
  }
  free(row_e0);
  return HOCT_OK;
}

/* One build; exact: with the octree of u = 0 (u_nodal = 0), whatever u is. */
static hoct_status build_once(const hoct_volume *vol, const hoct_build_opts *o, int exact,
                              hoct_tree **out, hoct_error *err) {
  hoct_tree *t = util_calloc(1, sizeof *t);
  if (!t) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  tree_init_geometry(t, vol);
  if (t->L >= TREE_MAX_DEPTH) {
    free(t);
    return hoct_fail(err, HOCT_ERR_ARG, "volume too large for the octree");
  }
  tree_split_u(t, o);
  if (exact) t->u_nodal = 0;
  hoct_status st = tree_alloc_levels(t, err);
  if (!st) {
    tree_minmax(t, vol); /* of the original: constant nodes need no error pass */
    /* the root holds every sample: its range is the volume's (float32 asks the volume, where
     * the order of comparisons decides between -0 and +0) */
    if (t->L > 0 && vol->type != HOCT_FLOAT32) {
      t->vmin = tree_typed_get(vol->type, t->lv[0].min, 0);
      t->vmax = tree_typed_get(vol->type, t->lv[0].max, 0);
    } else hoct_volume_range(vol, &t->vmin, &t->vmax);
    st = tree_select_cut(t, vol, o, err);
  }
  if (!st && progress(o, "corner samples", 0)) st = hoct_fail(err, HOCT_ERR_ARG, "cancelled");
  if (!st) st = tree_codec_encode(t, vol, o->threads, err);
  if (!st) st = tree_fill(t, o->threads, err);
  if (!st) {
    /* the tree describes what it decodes to; at u = 0 that is the original (corners stored
     * exactly, terminal nodes reproduce their samples bit for bit), whose min/max are known */
    if (t->u_nodal != 0 || t->u_quant != 0) tree_minmax(t, t->decoded);
    /* e0 of the active nodes is what the loader recomputes from the decoded volume */
    if (!tree_errs_stored(t)) tree_exact_active_errors(t);
    if (progress(o, "error lists", 0)) st = hoct_fail(err, HOCT_ERR_ARG, "cancelled");
  }
  if (!st) st = tree_finish_errors(t, err);
  if (!st) st = tree_encode_sections(t, o->level, err);
  if (st) {
    hoct_tree_free(t);
    return st;
  }
  progress(o, "done", 1);
  *out = t;
  return HOCT_OK;
}

hoct_status hoct_tree_build(const hoct_volume *vol, const hoct_build_opts *opts,
                            hoct_tree **out, hoct_error *err) {
  *out = NULL;
  hoct_build_opts o;
  if (opts) o = *opts;
  else hoct_build_opts_init(&o);
  if (!(o.u >= 0) || !isfinite(o.u))
    return hoct_fail(err, HOCT_ERR_ARG, "threshold u = %g: must be a finite number >= 0", o.u);
  if (o.q == o.q && o.q > o.u)
    return hoct_fail(err, HOCT_ERR_ARG, "quantization share %g exceeds u = %g", o.q, o.u);
  if (o.level <= 0) o.level = 1; /* higher zstd levels gain under 1 % here, at many times the time */
  if (!hoct_type_size(vol->type))
    return hoct_fail(err, HOCT_ERR_ARG, "unknown sample type %d", (int)vol->type);
  for (int a = 0; a < 3; a++)
    if (vol->dims[a] < 2)
      return hoct_fail(err, HOCT_ERR_ARG, "dimensions below 2 cannot be encoded");
  hoct_status st = check_finite(vol, err);
  if (st) return st;

  hoct_tree *t = NULL;
  st = build_once(vol, &o, 0, &t, err);
  /* float32 corners are exact: at u > 0 only the octree prunes, and where what it prunes
   * saves less than the nodal errors it then has to store, the exact octree (no error
   * section: the decoded volume is the original) makes the smaller file at this u too */
  if (!st && vol->type == HOCT_FLOAT32 && o.u > 0) {
    hoct_tree *x = NULL;
    st = build_once(vol, &o, 1, &x, err);
    if (!st && x->file_bytes < t->file_bytes) {
      hoct_tree_free(t);
      t = x;
    } else
      hoct_tree_free(x);
    if (st) {
      hoct_tree_free(t);
      t = NULL;
    }
  }
  *out = t;
  return st;
}

hoct_status hoct_tree_decode(const hoct_tree *t, hoct_volume **out, hoct_error *err) {
  *out = NULL;
  hoct_volume *v;
  hoct_status st = hoct_volume_create(t->geom.dims, t->geom.type, &v, err);
  if (st) return st;
  hoct_volume_copy_geometry(v, &t->geom);
  memcpy(v->data, t->decoded->data,
         (size_t)hoct_volume_count(v) * hoct_type_size(v->type));
  *out = v;
  return HOCT_OK;
}
