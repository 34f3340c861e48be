/* The compressed volume: the corner samples that terminal nodes need, each stored once.
 *
 * Levels are coded top-down (run_levels). Each new corner is predicted by the shared
 * interpolation of its parent's (already decoded) corners; the residual is
 * quantized with step 2q + 1 (q = u_quant, integer types), so the stored corner is within q of
 * the original, and the decoder repeats the same steps. Residuals go through zigzag coding
 * into one byte each (255 escapes to a varint side stream), then zstd.
 * float32 uses q = 0: the residual is the difference of order-preserving bit patterns, so
 * corners are bit-exact. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "tree/tree_internal.h"
#include "util/alloc.h"

typedef struct coder {
  hoct_tree *t;
  const hoct_volume *orig; /* NULL when decoding */
  file_wbuf bytes, esc;    /* encoding */
  const unsigned char *bp, *ep; /* decoding */
  size_t bn, en, bi, ei;
  int64_t step;
  double tmin, tmax;
  int failed;
  int counting;   /* only count the points */
  int64_t count;
} coder;

static uint32_t f_ord(float f) {
  uint32_t b;
  memcpy(&b, &f, 4);
  return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}
static float f_unord(uint32_t o) {
  uint32_t b = (o & 0x80000000u) ? (o & 0x7fffffffu) : ~o;
  float f;
  memcpy(&f, &b, 4);
  return f;
}

static void put_residual(coder *c, int64_t r) {
  uint64_t z = ((uint64_t)r << 1) ^ (uint64_t)(r >> 63);
  if (z < 255) {
    file_wbuf_u8(&c->bytes, (uint8_t)z);
    return;
  }
  file_wbuf_u8(&c->bytes, 255);
  z -= 255;
  while (z >= 0x80) {
    file_wbuf_u8(&c->esc, (uint8_t)(z | 0x80));
    z >>= 7;
  }
  file_wbuf_u8(&c->esc, (uint8_t)z);
}

static int64_t get_residual(coder *c) {
  if (c->bi >= c->bn) { c->failed = 1; return 0; }
  uint64_t z = c->bp[c->bi++];
  if (z == 255) {
    uint64_t v = 0;
    int shift = 0;
    for (;;) {
      if (c->ei >= c->en || shift > 63) { c->failed = 1; return 0; }
      uint8_t b = c->ep[c->ei++];
      v |= (uint64_t)(b & 0x7f) << shift;
      shift += 7;
      if (!(b & 0x80)) break;
    }
    z = v + 255;
  }
  return (int64_t)(z >> 1) ^ -(int64_t)(z & 1);
}



static void sample_set(hoct_volume *v, int64_t idx, double x) {
  switch (v->type) {
  case HOCT_UINT8: ((uint8_t *)v->data)[idx] = (uint8_t)x; break;
  case HOCT_INT8: ((int8_t *)v->data)[idx] = (int8_t)x; break;
  case HOCT_UINT16: ((uint16_t *)v->data)[idx] = (uint16_t)x; break;
  case HOCT_INT16: ((int16_t *)v->data)[idx] = (int16_t)x; break;
  case HOCT_INT32: ((int32_t *)v->data)[idx] = (int32_t)x; break;
  case HOCT_FLOAT32: ((float *)v->data)[idx] = (float)x; break;
  }
}

/* A node's interpolation over its decoded corners, set up once per node. */
typedef struct node_interp {
  tree_box b;
  int isfloat;
  tree_corners_i ki;
  tree_corners_f kf;
} node_interp;

static void interp_node(const hoct_tree *t, const tree_box *b, node_interp *ni) {
  const hoct_volume *d = t->decoded;
  int64_t nx = d->dims[0], nxy = nx * d->dims[1];
  ni->b = *b;
  ni->isfloat = d->type == HOCT_FLOAT32;
  if (ni->isfloat) {
    double c[8];
    for (int q = 0; q < 8; q++)
      c[q] = ((const float *)d->data)[((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +
                                      nxy * ((q & 4) ? b->z1 : b->z0)];
    tree_interp_setup_f(&ni->kf, b, c);
    return;
  }
  int64_t c[8];
  for (int q = 0; q < 8; q++)
    c[q] = (int64_t)tree_typed_get(d->type, d->data, ((q & 1) ? b->x1 : b->x0) + nx * ((q & 2) ? b->y1 : b->y0) +
                                      nxy * ((q & 4) ? b->z1 : b->z0));
  tree_interp_setup_i(&ni->ki, b, c, tree_type_bits(d->type));
}

/* Not one ?: expression: its type would be float, and an int32 prediction beyond 2^24 would
 * lose its low bits (the decoder then disagreed with the encoder's integer prediction). */
static double interp_at(const node_interp *ni, int64_t x, int64_t y, int64_t z) {
  if (ni->isfloat) return tree_interp_point_f(&ni->kf, &ni->b, x, y, z);
  return tree_interp_point_i(&ni->ki, &ni->b, x, y, z);
}

/* Codes (or decodes) one point, predicted by pred; skips points already coded. */
static void code_point(coder *c, int64_t x, int64_t y, int64_t z, double pred) {
  hoct_tree *t = c->t;
  const int64_t *dims = t->geom.dims;
  int64_t idx = x + dims[0] * (y + dims[1] * z);
  if (t->written[idx]) return;
  t->written[idx] = 1;
  if (c->counting) {
    c->count++;
    return;
  }
  hoct_volume *d = t->decoded;
  double rec;
  if (d->type == HOCT_FLOAT32) {
    int64_t po = f_ord((float)pred);
    int64_t r;
    if (c->orig) {
      r = (int64_t)f_ord(((const float *)c->orig->data)[idx]) - po;
      put_residual(c, r);
    } else {
      r = get_residual(c);
      if (po + r < 0 || po + r > 0xffffffffLL) { c->failed = 1; r = 0; }
    }
    rec = f_unord((uint32_t)(po + r));
  } else {
    int64_t p = (int64_t)pred, qr;
    if (c->orig) {
      int64_t r = (int64_t)tree_typed_get(c->orig->type, c->orig->data, idx) - p;
      int64_t h = (c->step - 1) / 2;
      qr = r >= 0 ? (r + h) / c->step : -((-r + h) / c->step);
      put_residual(c, qr);
    } else {
      qr = get_residual(c);
      if (qr > ((int64_t)1 << 40) || qr < -((int64_t)1 << 40)) { c->failed = 1; qr = 0; }
    }
    rec = (double)(p + qr * c->step);
    if (rec < c->tmin) rec = c->tmin;
    if (rec > c->tmax) rec = c->tmax;
  }
  sample_set(d, idx, rec);
  t->stored_samples++;
}

/* The root's corners, then level by level: every active, non-terminal node codes the corners
 * of its children (the 3 x 3 x 3 lattice of the child boxes, fewer where clipped) that are not
 * coded yet, each predicted by that node's interpolation. The children of such a node are
 * exactly the active nodes one level down, so this stores every corner of every active node,
 * and nothing else, once. */
static void run_levels(coder *c) {
  hoct_tree *t = c->t;
  tree_box r;
  tree_node_box(t, 0, 0, 0, 0, &r);
  for (int q = 0; q < 8; q++)
    code_point(c, q & 1 ? r.x1 : r.x0, q & 2 ? r.y1 : r.y0, q & 4 ? r.z1 : r.z0, 0);
  for (int l = 0; l < t->L && !c->failed; l++) {
    const tree_level *lv = &t->lv[l];
    int64_t half = lv->size / 2;
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          int64_t idx = tree_node_index(lv, i, j, k);
          if (!tree_bit(lv->active, idx) || tree_bit(lv->terminal, idx)) continue;
          tree_box b;
          tree_node_box(t, l, i, j, k, &b);
          node_interp ni;
          if (!c->counting) interp_node(t, &b, &ni);
          if (!ni.isfloat && !c->counting && lv->size == 2 && b.x1 - b.x0 == 2 &&
              b.y1 - b.y0 == 2 && b.z1 - b.z0 == 2) {
            /* the common case: the 19 new points of a full size-2 node. Only at size 2, as in
             * the encoder (codec_enc_tmpl.h): a larger node clipped to 2 cells per axis (the
             * last one on every axis when each n - 1 is 2 mod 4) has no lattice points of its
             * own (half >= its extent); its size-2 child codes them, one level later, after
             * the neighbours that come before it in raster order at that level. */
            static const signed char pts[19] = {1, 3, 4, 5, 7, 9, 10, 11, 12, 13,
                                                14, 15, 16, 17, 19, 21, 22, 23, 25};
            int64_t v[27];
            tree_interp_s2_i(ni.ki.c, v);
            const int64_t nx = t->geom.dims[0], nxy = nx * t->geom.dims[1];
            const int64_t base = b.x0 + nx * b.y0 + nxy * b.z0;
            for (int q = 0; q < 19; q++) {
              int p = pts[q];
              int64_t idx = base + p % 3 + nx * (p / 3 % 3) + nxy * (p / 9);
              if (!t->written[idx])
                code_point(c, b.x0 + p % 3, b.y0 + p / 3 % 3, b.z0 + p / 9, (double)v[p]);
            }
            if (c->failed) return;
            continue;
          }
          int64_t xs[3] = {b.x0, b.x0 + half, b.x1}, ys[3] = {b.y0, b.y0 + half, b.y1},
                  zs[3] = {b.z0, b.z0 + half, b.z1};
          for (int cz = 0; cz < 3; cz++) {
            if (cz == 1 && zs[1] >= b.z1) continue;
            for (int cy = 0; cy < 3; cy++) {
              if (cy == 1 && ys[1] >= b.y1) continue;
              for (int cx = 0; cx < 3; cx++) {
                if (cx == 1 && xs[1] >= b.x1) continue;
                if (cx != 1 && cy != 1 && cz != 1) continue; /* the node's own corners */
                double pred = c->counting ? 0 : interp_at(&ni, xs[cx], ys[cy], zs[cz]);
                code_point(c, xs[cx], ys[cy], zs[cz], pred);
              }
            }
          }
          if (c->failed) return;
        }
  }
}

/* ---- the encoder for integer types, specialised per sample type -------------------------
 * The same points in the same order with the same residuals as run_levels (the decoder, which
 * stays generic, checks it on every load), without a call, a type switch or a double per
 * point: residual bytes go into a buffer reserved for one byte per sample. */
typedef struct iquant {
  int64_t step, h;  /* quantization: (|r| + h) / step, h = (step - 1) / 2 */
  uint64_t mul;     /* with fast: (a * mul) >> ksh == a / step for 0 <= a < 2^24 */
  int ksh, fast;
  int64_t tmin, tmax;
} iquant;

static void iquant_init(iquant *e, const coder *c) {
  e->step = c->step;
  e->h = (c->step - 1) / 2;
  e->tmin = (int64_t)c->tmin;
  e->tmax = (int64_t)c->tmax;
  /* With k = 24 + ceil(log2 step) and mul = ceil(2^k / step), mul * step = 2^k + r, r < step
   * <= 2^(k-24), so a * mul / 2^k = a / step + a r / (step 2^k) stays below the next
   * integer for a < 2^24; a * mul < 2^49 */
  e->fast = e->step <= ((int64_t)1 << 20);
  e->ksh = 0;
  e->mul = 0;
  if (e->fast) {
    int lg = 0;
    while (((int64_t)1 << lg) < e->step) lg++;
    e->ksh = 24 + lg;
    e->mul = (((uint64_t)1 << e->ksh) + (uint64_t)e->step - 1) / (uint64_t)e->step;
  }
}

/* Codes sample o against prediction p into bytes[*nb] (escapes into esc); returns the
 * reconstructed sample. The state lives in the caller's locals: every byte stored may alias
 * anything the compiler would otherwise have to reload. */
/* mode 0: step 1 (lossless); 1: the multiply always applies (8- and 16-bit samples, where
 * a < 2^16 + 2^20); 2: the multiply where it applies, else a division */
static inline __attribute__((always_inline)) int64_t ienc_put(const iquant *e, int mode,
                                                              uint8_t *bytes, size_t *nb,
                                                              file_wbuf *esc, int64_t o,
                                                              int64_t p) {
  int64_t r = o - p, q = r, rec = o;
  if (mode != 0) {
    int64_t a = (r < 0 ? -r : r) + e->h;
    /* |r| <= 2^32 for every integer type */
    if (mode == 1 || (e->fast && a < ((int64_t)1 << 24)))
      q = (int64_t)(((uint64_t)a * e->mul) >> e->ksh);
    else
      q = a / e->step;
    if (r < 0) q = -q;
    rec = p + q * e->step;
    rec = rec < e->tmin ? e->tmin : rec > e->tmax ? e->tmax : rec;
  }
  uint64_t z = ((uint64_t)q << 1) ^ (uint64_t)(q >> 63);
  if (z < 255) bytes[(*nb)++] = (uint8_t)z;
  else {
    bytes[(*nb)++] = 255;
    for (z -= 255; z >= 0x80; z >>= 7) file_wbuf_u8(esc, (uint8_t)(z | 0x80));
    file_wbuf_u8(esc, (uint8_t)z);
  }
  return rec;
}

/* a prediction on the lattice of a node's children */
static inline int64_t predict(const tree_corners_i *k, const tree_box *b, int64_t x, int64_t y,
                              int64_t z) {
  return k->wide ? tree_interp_point_i(k, b, x, y, z)
                 : tree_interp_at(k, x - b->x0, y - b->y0, z - b->z0);
}

/* enc_levels_T of each integer type (tree/codec_tmpl.h) */
#define NAME(f) TREE_CAT(f, T)
#define T uint8_t
#define ACC int32_t
#include "tree/codec_tmpl.h"
#define T int8_t
#define ACC int32_t
#include "tree/codec_tmpl.h"
#define T uint16_t
#define ACC int32_t
#include "tree/codec_tmpl.h"
#define T int16_t
#define ACC int32_t
#include "tree/codec_tmpl.h"
#define T int32_t
#define ACC int64_t
#include "tree/codec_tmpl.h"

static hoct_status coder_init(coder *c, hoct_tree *t, hoct_error *err) {
  memset(c, 0, sizeof *c);
  c->t = t;
  c->step = 2 * (int64_t)t->u_quant + 1;
  c->tmin = hoct_type_min(t->geom.type);
  c->tmax = hoct_type_max(t->geom.type);
  int64_t n = hoct_volume_count(&t->geom);
  t->written = util_calloc((size_t)n, 1);
  if (!t->written) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  hoct_status st = hoct_volume_create(t->geom.dims, t->geom.type, &t->decoded, err);
  if (st) return st;
  hoct_volume_copy_geometry(t->decoded, &t->geom);
  t->stored_samples = 0;
  return HOCT_OK;
}

hoct_status tree_codec_encode(hoct_tree *t, const hoct_volume *vol, int level, hoct_error *err) {
  coder c;
  hoct_status st = coder_init(&c, t, err);
  if (st) return st;
  c.orig = vol;
  const unsigned char *bytes;
  size_t nbytes;
  unsigned char *ibytes = NULL;
  if (vol->type != HOCT_FLOAT32) {
    iquant q;
    iquant_init(&q, &c);
    ibytes = util_malloc((size_t)hoct_volume_count(vol));
    if (!ibytes) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
    switch (vol->type) {
    case HOCT_UINT8: nbytes = enc_levels_uint8_t(t, vol->data, &q, ibytes, &c.esc); break;
    case HOCT_INT8: nbytes = enc_levels_int8_t(t, vol->data, &q, ibytes, &c.esc); break;
    case HOCT_UINT16: nbytes = enc_levels_uint16_t(t, vol->data, &q, ibytes, &c.esc); break;
    case HOCT_INT16: nbytes = enc_levels_int16_t(t, vol->data, &q, ibytes, &c.esc); break;
    default: nbytes = enc_levels_int32_t(t, vol->data, &q, ibytes, &c.esc); break;
    }
    t->stored_samples = (int64_t)nbytes;
    bytes = ibytes;
  } else {
    run_levels(&c);
    bytes = c.bytes.data;
    nbytes = c.bytes.len;
  }
  file_wbuf *out = &t->sec_corners;
  file_wbuf_u64(out, (uint64_t)t->stored_samples);
  file_wbuf_u64(out, (uint64_t)c.esc.len);
  file_wbuf tmp = {0};
  st = file_zstd_compress(&tmp, bytes, nbytes, level, err);
  if (!st) {
    file_wbuf_u64(out, (uint64_t)tmp.len);
    file_wbuf_bytes(out, tmp.data, tmp.len);
    tmp.len = 0;
    st = file_zstd_compress(&tmp, c.esc.data, c.esc.len, level, err);
  }
  if (!st) {
    file_wbuf_u64(out, (uint64_t)tmp.len);
    file_wbuf_bytes(out, tmp.data, tmp.len);
  }
  int failed = c.bytes.failed || c.esc.failed || out->failed;
  file_wbuf_free(&tmp);
  file_wbuf_free(&c.bytes);
  file_wbuf_free(&c.esc);
  free(ibytes);
  if (st) return st;
  if (failed) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  return HOCT_OK;
}

/* The decoder knows how many corners the structure implies before it reads them. */
static int64_t count_corners(hoct_tree *t) {
  coder c;
  memset(&c, 0, sizeof c);
  c.t = t;
  c.counting = 1;
  int64_t n = hoct_volume_count(&t->geom);
  t->written = util_calloc((size_t)n, 1);
  if (!t->written) return -1;
  run_levels(&c);
  free(t->written);
  t->written = NULL;
  return c.count;
}

hoct_status tree_codec_decode(hoct_tree *t, const unsigned char *data, size_t n,
                              const char *what, hoct_error *err) {
  file_rbuf r;
  file_rbuf_init(&r, data, n);
  uint64_t count = file_rbuf_u64(&r), esc_len = file_rbuf_u64(&r);
  uint64_t blen = file_rbuf_u64(&r);
  const unsigned char *bz = file_rbuf_bytes(&r, r.failed ? 0 : (size_t)(blen <= n ? blen : n + 1));
  uint64_t elen = file_rbuf_u64(&r);
  const unsigned char *ez = file_rbuf_bytes(&r, r.failed ? 0 : (size_t)(elen <= n ? elen : n + 1));
  if (r.failed || !bz || !ez || r.pos != n)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner section is malformed", what);
  int64_t expect = count_corners(t);
  if (expect < 0) return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  if ((int64_t)count != expect)
    return hoct_fail(err, HOCT_ERR_CORRUPT,
                     "%s: corner section holds %llu samples, the structure needs %lld", what,
                     (unsigned long long)count, (long long)expect);
  if (esc_len > 10 * count)
    return hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner escape stream too long", what);
  coder c;
  hoct_status st = coder_init(&c, t, err);
  if (st) return st;
  unsigned char *bytes = util_malloc(count ? count : 1), *esc = util_malloc(esc_len ? esc_len : 1);
  if (!bytes || !esc) {
    free(bytes);
    free(esc);
    return hoct_fail(err, HOCT_ERR_NOMEM, "out of memory");
  }
  st = file_zstd_decompress(bz, blen, bytes, count, what, err);
  if (!st) st = file_zstd_decompress(ez, elen, esc, esc_len, what, err);
  if (!st) {
    c.bp = bytes; c.bn = count; c.ep = esc; c.en = esc_len;
    run_levels(&c);
    if (c.failed || c.bi != c.bn || c.ei != c.en)
      st = hoct_fail(err, HOCT_ERR_CORRUPT, "%s: corner samples do not decode", what);
  }
  free(bytes);
  free(esc);
  return st;
}

/* ---- filling the rest: each terminal node interpolates its samples ------------------- */

/* fill_T of each type (tree/codec_fill_tmpl.h) */
#define T uint8_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T int8_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T uint16_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T int16_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T int32_t
#define ROWT int32_t
#define CTYPE int64_t
#define FILL_FLOAT 0
#include "tree/codec_fill_tmpl.h"
#define T float
#define ROWT float
#define CTYPE double
#define FILL_FLOAT 1
#include "tree/codec_fill_tmpl.h"
#undef NAME

hoct_status tree_fill(hoct_tree *t, hoct_error *err) {
  (void)err;
  int64_t n = 0;
  /* finest first: a sample on a face shared by terminal nodes of different levels takes the
   * finer node's value */
  for (int l = t->L - 1; l >= 0; l--) {
    const tree_level *lv = &t->lv[l];
    for (int64_t k = 0; k < lv->n[2]; k++)
      for (int64_t j = 0; j < lv->n[1]; j++)
        for (int64_t i = 0; i < lv->n[0]; i++) {
          if (!tree_bit(lv->terminal, tree_node_index(lv, i, j, k))) continue;
          switch (t->geom.type) {
          case HOCT_UINT8: n += fill_uint8_t(t, l, i, j, k); break;
          case HOCT_INT8: n += fill_int8_t(t, l, i, j, k); break;
          case HOCT_UINT16: n += fill_uint16_t(t, l, i, j, k); break;
          case HOCT_INT16: n += fill_int16_t(t, l, i, j, k); break;
          case HOCT_INT32: n += fill_int32_t(t, l, i, j, k); break;
          case HOCT_FLOAT32: n += fill_float(t, l, i, j, k); break;
          }
        }
  }
  t->from_nonleaf = n;
  free(t->written);
  t->written = NULL;
  return HOCT_OK;
}
